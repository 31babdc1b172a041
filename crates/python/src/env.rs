//! The Gymnasium environment's native part: one execution of a scenario per episode,
//! stepped through the episode driver's own loop ([`harness::episode::Stepper`]) with the
//! scenario's sensor models, fieldbus delay, randomised world and safety layer.
//!
//! **Observation**: what a Rust controller sees ([`crate::obs::PyObservation::as_dict`]).
//! **Action**: `torque` mode, the seven joint torques scaled to [-1, 1] by the arm's
//! torque limits (gravity compensation is the policy's: the observation holds the bias
//! torques); `impedance` mode, the target of the harness's Cartesian impedance law in the
//! perceived surface frame, `[x, y, z]` scaled to ±[`IMPEDANCE_REACH_M`] along the surface
//! and ±[`IMPEDANCE_DEPTH_M`] along its normal (negative presses in), the pad aligned with
//! the perceived normal. **Reward**: `-((F - F_g) / F_g)^2`, with F MuJoCo's normal
//! contact force on the pad after the action and F_g the scenario's target. **End**:
//! `terminated` when the safety layer or the physics stops the run, `truncated` at the
//! execution's last tick.

use controllers::{CartesianImpedance, Command, PoseTarget};
use harness::episode::{Stepped, Stepper};
use harness::metrics::{self, Accumulator};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::obs::{self, PyObservation, PyRobotInfo, TaskInfo};
use crate::telemetry::ClockTelemetry;

/// Impedance mode: the target's reach along the surface from its frame's origin (m).
pub const IMPEDANCE_REACH_M: f64 = 0.1;
/// Impedance mode: the target's reach along the surface's normal (m).
pub const IMPEDANCE_DEPTH_M: f64 = 0.02;

/// How the action is read.
#[derive(Clone, Copy, PartialEq)]
enum Mode {
    Torque,
    Impedance,
}

/// One world (a scenario with its overrides and seed), ready, and the episode in it.
struct Episode {
    ready: harness::Ready,
    /// The scenario's name, settle time (s) and impedance gains, read once.
    name: String,
    settle_time_s: f64,
    gains: controllers::ImpedanceGains,
    stepper: Stepper,
    clock: ClockTelemetry,
    acc: Option<Accumulator>,
    execution: usize,
    ticks: usize,
    /// Impedance mode: the law and the pad's orientation for this execution.
    impedance: Option<(CartesianImpedance, UnitQuaternion<f64>)>,
    done: bool,
    wall: std::time::Instant,
}

/// A scenario as a Gymnasium environment's native part (see the module).
#[pyclass(module = "ccdmp_bench", unsendable)]
pub struct Env {
    scenario: String,
    overrides: Vec<String>,
    world: Option<String>,
    mode: Mode,
    limits: [f64; 7],
    /// The robot's and the task's facts (set by `new`).
    robot: Option<PyRobotInfo>,
    task: Option<TaskInfo>,
    episode: Option<Episode>,
    /// Where a reset without a seed draws the next world's seed.
    rng: u64,
}

/// splitmix64: the next world's seed from a reset without one.
fn next_seed(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) >> 1
}

impl Env {
    /// The world of `seed`: the overrides, then the sensing seed and the world preset.
    fn ready(&self, seed: Option<u64>) -> PyResult<harness::Ready> {
        let mut sets = self.overrides.clone();
        if let Some(s) = seed {
            sets.push(format!("sensing.seed={s}"));
            if let Some(w) = &self.world {
                sets.push(format!("randomize.preset=\"{w}\""));
            }
        }
        let (ls, _) = crate::scenarios::load(&self.scenario, &sets)?;
        harness::Ready::new(ls).map_err(crate::scenarios::harness_error)
    }

    /// Starts execution `execution` of `ep` and returns its first observation.
    fn start(&self, ep: &mut Episode, execution: usize) -> controllers::Observation {
        let (sim, plan) = ep.ready.parts();
        let first = ep.stepper.start_execution(sim, &plan, execution).clone();
        ep.clock.reset();
        ep.acc = Some(Accumulator::new(ep.settle_time_s, sim.pad_radius()));
        ep.execution = execution;
        ep.ticks = 0;
        ep.done = false;
        ep.wall = std::time::Instant::now();
        ep.impedance = (self.mode == Mode::Impedance).then(|| {
            let law = CartesianImpedance::new(ep.gains, first.q);
            let rotation = controllers::approach::aligned_orientation(
                &first.tcp.rotation,
                &first.surface.normal(),
            );
            (law, rotation)
        });
        ep.stepper.observe(sim, &plan).clone()
    }

    /// The command of `action` in the observation `obs`.
    fn command(
        &self,
        ep: &Episode,
        obs: &controllers::Observation,
        action: &[f64],
    ) -> PyResult<Command> {
        let mut command = Command::default();
        let a = |i: usize| action[i].clamp(-1.0, 1.0);
        match &ep.impedance {
            None => {
                if action.len() != 7 {
                    return Err(PyValueError::new_err(format!(
                        "a torque action has 7 numbers, got {}",
                        action.len()
                    )));
                }
                for i in 0..7 {
                    command.torques[i] = a(i) * self.limits[i];
                }
            }
            Some((law, rotation)) => {
                if action.len() != 3 {
                    return Err(PyValueError::new_err(format!(
                        "an impedance action has 3 numbers, got {}",
                        action.len()
                    )));
                }
                let local = Point3::new(
                    a(0) * IMPEDANCE_REACH_M,
                    a(1) * IMPEDANCE_REACH_M,
                    a(2) * IMPEDANCE_DEPTH_M,
                );
                let p = obs.surface.pose * local;
                let target = PoseTarget::at_rest(Isometry3::from_parts(
                    Translation3::from(p.coords),
                    *rotation,
                ));
                law.torques_into(obs, &target, &mut command.torques);
            }
        }
        Ok(command)
    }
}

/// One step's outcome, before it becomes Python objects.
struct Outcome {
    obs: controllers::Observation,
    reward: f64,
    terminated: bool,
    truncated: bool,
    normal_force: f64,
    period: u32,
    execution: usize,
    stopped: Option<String>,
    /// The execution's figures, when it ended: the summary and the periods (JSON).
    metrics: Option<(String, String)>,
}

impl Env {
    fn step_rust(&mut self, action: &[f64]) -> PyResult<Outcome> {
        let mut ep = self
            .episode
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("step() before reset()"))?;
        let result = self.step_episode(&mut ep, action);
        self.episode = Some(ep);
        result
    }

    fn step_episode(&self, ep: &mut Episode, action: &[f64]) -> PyResult<Outcome> {
        if ep.done {
            return Err(PyRuntimeError::new_err(
                "step() after the episode ended: call reset()",
            ));
        }
        let obs = ep.stepper.observation().clone();
        let command = self.command(ep, &obs, action)?;
        let telemetry = *ep.clock.tick(&obs);
        let target = ep.ready.task.force_target_n;
        let (sim, plan) = ep.ready.parts();
        let acc = ep.acc.as_mut().expect("an execution has started");
        let stepped = ep.stepper.apply(sim, &plan, &command, &telemetry, acc);
        ep.ticks += 1;
        let (obs, force, stopped) = match &stepped {
            Stepped::Running => {
                let o = ep.stepper.observe(sim, &plan).clone();
                let f = ep.stepper.truth().map_or(0.0, |t| t.normal_force);
                (o, f, None)
            }
            Stepped::Ended | Stepped::Stopped(_) => {
                let f = sim.contact_truth(Point3::origin()).normal_force;
                let why = match &stepped {
                    Stepped::Stopped(r) => Some(r.clone()),
                    _ => None,
                };
                (obs, f, why)
            }
        };
        let ended = stepped != Stepped::Running;
        let metrics = if ended {
            ep.done = true;
            let acc = ep.acc.take().expect("an execution has started");
            let figures = acc.finish(metrics::RunInfo {
                scenario: &ep.name,
                settle_time_s: ep.settle_time_s,
                steps: ep.ticks * sim.substeps(),
                sim_time_s: sim.time(),
                wall_time_s: ep.wall.elapsed().as_secs_f64(),
                stopped: stopped.clone(),
                pad_radius_m: sim.pad_radius(),
            });
            Some((json(&figures.summary), json(&figures.periods)))
        } else {
            None
        };
        let e = (force - target) / target;
        Ok(Outcome {
            obs,
            reward: -e * e,
            terminated: stopped.is_some(),
            truncated: stepped == Stepped::Ended,
            normal_force: force,
            period: ep.clock.last().period,
            execution: ep.execution,
            stopped: stopped.map(|r| r.to_string()),
            metrics,
        })
    }
}

/// `v` as JSON (the figures are plain numbers and strings: it cannot fail).
fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|e| format!("\"unserialisable: {e}\""))
}

/// `outcome`'s info dict: the execution, its period, MuJoCo's normal force (for logging,
/// not for the policy), why it stopped, and at the end the execution's figures.
fn info<'py>(py: Python<'py>, o: &Outcome) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("execution", o.execution)?;
    d.set_item("period", o.period)?;
    d.set_item("normal_force", o.normal_force)?;
    if let Some(s) = &o.stopped {
        d.set_item("stopped", s)?;
    }
    if let Some((summary, periods)) = &o.metrics {
        d.set_item("metrics_json", summary)?;
        d.set_item("periods_json", periods)?;
    }
    Ok(d)
}

#[pymethods]
impl Env {
    /// The scenario `scenario` (a shipped name or a file) with `overrides` (`path=value`),
    /// actions read in `action` mode (`"torque"` or `"impedance"`), and at each seeded
    /// reset the world drawn from the `[randomize]` preset `world` (`None`: the
    /// scenario's own world).
    #[new]
    #[pyo3(signature = (scenario, overrides = Vec::new(), action = "torque", world = Some("standard".to_string())))]
    fn new(
        scenario: &str,
        overrides: Vec<String>,
        action: &str,
        world: Option<String>,
    ) -> PyResult<Env> {
        let mode = match action {
            "torque" => Mode::Torque,
            "impedance" => Mode::Impedance,
            other => {
                return Err(PyValueError::new_err(format!(
                    "action mode `{other}`: \"torque\" or \"impedance\""
                )))
            }
        };
        let mut env = Env {
            scenario: scenario.to_string(),
            overrides,
            world,
            mode,
            limits: [0.0; 7],
            robot: None,
            task: None,
            episode: None,
            rng: 0,
        };
        // The world of seed 0 for the facts: a bad scenario or override fails here.
        let ready = env.ready(Some(0))?;
        env.limits = ready.sim.ids().torque_limits;
        env.robot = Some(PyRobotInfo::new(&ready.robot, env.limits));
        env.task = Some(TaskInfo::new(&ready));
        Ok(env)
    }

    /// The robot's facts.
    #[getter]
    fn robot(&self) -> PyRobotInfo {
        self.robot.clone().expect("set by new")
    }

    /// The task's facts.
    #[getter]
    fn task(&self) -> TaskInfo {
        self.task.clone().expect("set by new")
    }

    /// The action's length: 7 (torque) or 3 (impedance).
    #[getter]
    fn action_size(&self) -> usize {
        match self.mode {
            Mode::Torque => 7,
            Mode::Impedance => 3,
        }
    }

    /// Starts an episode and returns its first observation. `seed`: the world of that
    /// seed (its sensing seed and its drawn world), execution 0. No seed and
    /// `next_execution`: the next execution of the present world, its sensor streams going
    /// on as in the driver. No seed otherwise: a new world, its seed drawn from the last.
    #[pyo3(signature = (seed = None, next_execution = false))]
    fn reset(&mut self, seed: Option<u64>, next_execution: bool) -> PyResult<PyObservation> {
        if let (None, true, Some(mut ep)) = (seed, next_execution, self.episode.take()) {
            let next = ep.execution + 1;
            let first = self.start(&mut ep, next);
            self.episode = Some(ep);
            return Ok(PyObservation(first));
        }
        let seed = match seed {
            Some(s) => {
                self.rng = s;
                s
            }
            None => next_seed(&mut self.rng),
        };
        let mut ready = self.ready(Some(seed))?;
        let name = ready.scenario.name.clone();
        let settle_time_s = ready.scenario.scenario.settle_time_s;
        let gains = ready.scenario.scenario.impedance.gains();
        let (sim, plan) = ready.parts();
        let stepper = Stepper::new(sim, &plan);
        let clock = ClockTelemetry::new(&ready);
        let mut ep = Episode {
            ready,
            name,
            settle_time_s,
            gains,
            stepper,
            clock,
            acc: None,
            execution: 0,
            ticks: 0,
            impedance: None,
            done: false,
            wall: std::time::Instant::now(),
        };
        let first = self.start(&mut ep, 0);
        self.episode = Some(ep);
        Ok(PyObservation(first))
    }

    /// One control tick: `(observation, reward, terminated, truncated, info)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(PyObservation, f64, bool, bool, Bound<'py, PyDict>)> {
        let mut a = [0.0; 7];
        let n = self.action_size();
        if n == 7 {
            a = obs::floats::<7>(action, "a torque action")?;
        } else {
            a[..3].copy_from_slice(&obs::floats::<3>(action, "an impedance action")?);
        }
        let o = self.step_rust(&a[..n])?;
        let info = info(py, &o)?;
        Ok((
            PyObservation(o.obs),
            o.reward,
            o.terminated,
            o.truncated,
            info,
        ))
    }
}

/// N environments stepped in one call from Rust (`gymnasium.make_vec`'s native form):
/// the observations stacked along a first axis of N, and each environment reset on the
/// step after its episode ended (Gymnasium's next-step autoreset: that step's action is
/// ignored, its reward 0 and its flags false).
#[pyclass(module = "ccdmp_bench", unsendable)]
pub struct VecEnv {
    envs: Vec<Env>,
    needs_reset: Vec<bool>,
}

/// A vector step: the stacked observations, rewards, terminated and truncated flags, infos.
type VecStep<'py> = (
    Bound<'py, PyDict>,
    Vec<f64>,
    Vec<bool>,
    Vec<bool>,
    Vec<Bound<'py, PyDict>>,
);

/// Observations stacked: each key's arrays along a new first axis.
fn stacked<'py>(py: Python<'py>, all: &[controllers::Observation]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let mut keys: Vec<(&'static str, Vec<usize>, Vec<f64>)> = Vec::new();
    for (i, o) in all.iter().enumerate() {
        let mut k = 0;
        obs::each_part(o, |key, shape, values| {
            if i == 0 {
                let mut s = vec![all.len()];
                s.extend_from_slice(shape);
                keys.push((key, s, Vec::with_capacity(all.len() * values.len())));
            }
            keys[k].2.extend_from_slice(values);
            k += 1;
        });
    }
    for (key, shape, flat) in keys {
        d.set_item(key, PyArray1::from_vec(py, flat).reshape(shape)?)?;
    }
    Ok(d)
}

#[pymethods]
impl VecEnv {
    /// `n` environments of `scenario` as [`Env`] takes them.
    #[new]
    #[pyo3(signature = (n, scenario, overrides = Vec::new(), action = "torque", world = Some("standard".to_string())))]
    fn new(
        n: usize,
        scenario: &str,
        overrides: Vec<String>,
        action: &str,
        world: Option<String>,
    ) -> PyResult<VecEnv> {
        if n == 0 {
            return Err(PyValueError::new_err(
                "a vector environment has at least one environment",
            ));
        }
        let envs = (0..n)
            .map(|_| Env::new(scenario, overrides.clone(), action, world.clone()))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(VecEnv {
            envs,
            needs_reset: vec![false; n],
        })
    }

    /// The robot's facts.
    #[getter]
    fn robot(&self) -> PyRobotInfo {
        self.envs[0].robot()
    }

    /// The task's facts.
    #[getter]
    fn task(&self) -> TaskInfo {
        self.envs[0].task()
    }

    /// Resets every environment: environment i gets `seed + i` (a new world each without
    /// a seed). Returns the stacked observations.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyDict>> {
        let mut all = Vec::with_capacity(self.envs.len());
        for (i, env) in self.envs.iter_mut().enumerate() {
            all.push(env.reset(seed.map(|s| s + i as u64), false)?.0);
        }
        self.needs_reset.fill(false);
        stacked(py, &all)
    }

    /// One tick of every environment: `actions` is N×A; returns the stacked observations,
    /// rewards, terminated and truncated flags (N each) and a list of N info dicts.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<VecStep<'py>> {
        let a = actions.as_array();
        if a.nrows() != self.envs.len() {
            return Err(PyValueError::new_err(format!(
                "{} actions for {} environments",
                a.nrows(),
                self.envs.len()
            )));
        }
        let width = self.envs[0].action_size();
        if a.ncols() != width {
            return Err(PyValueError::new_err(format!(
                "each environment's action has {width} numbers, got {}",
                a.ncols()
            )));
        }
        let n = self.envs.len();
        let (mut all, mut rewards, mut terminated, mut truncated, mut infos) = (
            Vec::with_capacity(n),
            vec![0.0; n],
            vec![false; n],
            vec![false; n],
            Vec::with_capacity(n),
        );
        for (i, env) in self.envs.iter_mut().enumerate() {
            if self.needs_reset[i] {
                all.push(env.reset(None, false)?.0);
                infos.push(PyDict::new(py));
                self.needs_reset[i] = false;
                continue;
            }
            let mut row = [0.0; 7];
            for (k, x) in row.iter_mut().take(width).enumerate() {
                *x = a[(i, k)];
            }
            let o = env.step_rust(&row[..width])?;
            rewards[i] = o.reward;
            terminated[i] = o.terminated;
            truncated[i] = o.truncated;
            self.needs_reset[i] = o.terminated || o.truncated;
            infos.push(info(py, &o)?);
            all.push(o.obs);
        }
        Ok((stacked(py, &all)?, rewards, terminated, truncated, infos))
    }
}
