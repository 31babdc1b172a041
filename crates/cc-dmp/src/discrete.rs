//! Discrete (point-to-point) DMP in any number of dimensions, eq. 1 and 2 of the paper.
//!
//! State (y, v) with v = τ ẏ and the decaying phase x:
//!
//! ```text
//! τ v̇ = K (g − y) + D (τ ġ − v) + scale ⊙ f(x) + scale_C · C     (eq. 1/2, eq. 4 local form)
//! τ ẏ = v
//! τ ẋ = −α_x x
//! f_j(x) = x · Σ_i ψ_i(x) w_ij / Σ_i ψ_i(x)
//! ```
//!
//! `τ ġ` is eq. 2's goal-velocity term written in the scaled velocity of eq. 1 (ġ in units/s),
//! so a moving goal is tracked without lag. The last term is the coupling of eq. 4 in the
//! follower's local frame: a constant C settles at `scale_C · C / K` from the attractor whatever
//! τ is (derived in [`crate::ccdmp`]). It is zero for [`DiscreteDmp::step`].

use crate::canonical::{
    forcing_term_into, locally_weighted_regression, quadrature_weights, DecayingPhase,
    ForcingWeights, GaussianBasis,
};
use crate::demonstration::Demonstration;
use crate::integrator::{
    FlatDynamics, Integrator, IntegratorWorkspace, StepParts, SteppedPrimitive,
};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Spring–damper gains of the transformation system (K and D of eq. 1, K_p and K_d of eq. 2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpringDamper {
    /// Spring constant K (dimensionless in phase time, i.e. s⁻² at τ = 1 s; typical 25–400).
    pub stiffness: f64,
    /// Damping D (dimensionless in phase time, i.e. s⁻¹ at τ = 1 s; typical 2√K, critical
    /// damping).
    pub damping: f64,
}

impl SpringDamper {
    /// Critically damped gains D = 2√K.
    pub fn critically_damped(stiffness: f64) -> Self {
        Self {
            stiffness,
            damping: 2.0 * stiffness.sqrt(),
        }
    }
}

impl Default for SpringDamper {
    /// K = 100, D = 20 (critically damped).
    fn default() -> Self {
        Self::critically_damped(100.0)
    }
}

/// How the learned forcing term is scaled to a new start/goal (the `scale` of eq. 1).
///
/// The scale is computed when a movement is (re)started ([`DiscreteDmp::reset`] or
/// [`DiscreteDmp::rescale`]) and then **frozen**: a goal that moves during execution
/// ([`DiscreteDmp::set_goal`]) shifts the attractor but does not re-scale the shape. This is the
/// guard against the classic failure where a goal moving back toward the start drives
/// `g − y0` through zero mid-motion, making the shape vanish and then flip sign.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub enum SpatialScaling {
    /// scale = 1: the demonstrated forcing term is replayed unchanged.
    None,
    /// Per dimension scale_j = (g_j − y0_j) / (G_j − Y0_j) (Ijspeert et al.), with (Y0, G) the
    /// demonstration's start and goal. Guards: a dimension whose demonstrated offset
    /// |G_j − Y0_j| is below `min_offset` keeps scale 1 (the ratio is meaningless there); the
    /// ratio is clamped to ±`max_scale`. A new offset near zero gives a scale near zero (the
    /// DMP then moves like the plain spring, with no blow-up); a new offset of opposite sign
    /// mirrors the shape in that dimension, by design, but only as decided at start.
    #[default]
    GoalOffset,
    /// One non-negative scale for all dimensions, ‖g − y0‖ / ‖G − Y0‖ (amplitude ratio of the
    /// whole movement); never flips sign. Falls back to 1 when ‖G − Y0‖ < `min_offset`;
    /// clamped to `max_scale`.
    DemoAmplitude,
}

/// Configuration of a [`DiscreteDmp`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiscreteDmpConfig {
    /// Transformation-system gains.
    pub gains: SpringDamper,
    /// Canonical system (phase decay).
    pub phase: DecayingPhase,
    /// Number of Gaussian basis functions (typical 20–100).
    pub num_basis: usize,
    /// Basis width relative to centre spacing (typical 0.5–2).
    pub basis_overlap: f64,
    /// Spatial scaling policy.
    pub scaling: SpatialScaling,
    /// Smallest demonstrated offset (position units) for which a scale ratio is formed.
    pub min_offset: f64,
    /// Largest magnitude of the spatial scale.
    pub max_scale: f64,
    /// Integrator used by the step functions.
    pub integrator: Integrator,
}

impl Default for DiscreteDmpConfig {
    fn default() -> Self {
        Self {
            gains: SpringDamper::default(),
            phase: DecayingPhase::default(),
            num_basis: 50,
            basis_overlap: 1.0,
            scaling: SpatialScaling::GoalOffset,
            min_offset: 1e-6,
            max_scale: 10.0,
            integrator: Integrator::Rk4,
        }
    }
}

/// Discrete DMP (eq. 1/2) over `dims` dimensions, with moving goal, temporal scaling τ,
/// spatial scaling ([`SpatialScaling`]) and an optional per-step coupling term (eq. 4).
#[derive(Debug, Clone)]
pub struct DiscreteDmp {
    config: DiscreteDmpConfig,
    basis: GaussianBasis,
    /// `num_basis × dims` forcing-term weights.
    weights: ForcingWeights,
    demo_start: DVector<f64>,
    demo_goal: DVector<f64>,
    tau: f64,
    start: DVector<f64>,
    goal: DVector<f64>,
    goal_velocity: DVector<f64>,
    scale: DVector<f64>,
    /// Flat state `[y (dims) | v (dims) | x]`.
    state: DVector<f64>,
    acceleration: DVector<f64>,
    coupling: DVector<f64>,
    time: f64,
    workspace: IntegratorWorkspace,
}

/// Everything the right-hand side needs, borrowed so that the integrator closure does not
/// alias the mutable state.
pub(crate) struct Dynamics<'a> {
    gains: SpringDamper,
    alpha: f64,
    tau: f64,
    basis: &'a GaussianBasis,
    weights: &'a ForcingWeights,
    goal: &'a DVector<f64>,
    goal_velocity: &'a DVector<f64>,
    scale: &'a DVector<f64>,
    /// Coupling term scale_C·C of the scaled-velocity equation (already multiplied).
    coupling: &'a DVector<f64>,
}

impl FlatDynamics for Dynamics<'_> {
    /// Writes d/dt of `[y | v | x]` at time offset `s` into `out` (eq. 1/2 with the goal
    /// moving at ġ within the step, eq. 4's coupling, and the decaying phase).
    fn derivative(&self, s: f64, state: &[f64], out: &mut [f64]) {
        let n = self.goal.len();
        let x = state[2 * n];
        let (dy, rest) = out.split_at_mut(n);
        let (dv, dx) = rest.split_at_mut(n);
        forcing_term_into(self.weights, x, |i| self.basis.exponent(i, x), dv);
        for j in 0..n {
            let y = state[j];
            let v = state[n + j];
            let g = self.goal[j] + self.goal_velocity[j] * s;
            dy[j] = v / self.tau;
            dv[j] = (self.gains.stiffness * (g - y)
                + self.gains.damping * (self.tau * self.goal_velocity[j] - v)
                + self.scale[j] * dv[j]
                + self.coupling[j])
                / self.tau;
        }
        dx[0] = -self.alpha * x / self.tau;
    }

    /// Writes ÿ = v̇/τ at the start of a step (s = 0) into `out`.
    fn acceleration_into(&self, state: &[f64], out: &mut [f64]) {
        let n = self.goal.len();
        let x = state[2 * n];
        forcing_term_into(self.weights, x, |i| self.basis.exponent(i, x), out);
        for j in 0..n {
            let dv = (self.gains.stiffness * (self.goal[j] - state[j])
                + self.gains.damping * (self.tau * self.goal_velocity[j] - state[n + j])
                + self.scale[j] * out[j]
                + self.coupling[j])
                / self.tau;
            out[j] = dv / self.tau;
        }
    }
}

impl SteppedPrimitive for DiscreteDmp {
    type Dynamics<'a> = Dynamics<'a>;

    fn parts(&mut self) -> StepParts<'_, Dynamics<'_>> {
        let num_positions = self.dims();
        StepParts {
            dynamics: Dynamics {
                gains: self.config.gains,
                alpha: self.config.phase.alpha,
                tau: self.tau,
                basis: &self.basis,
                weights: &self.weights,
                goal: &self.goal,
                goal_velocity: &self.goal_velocity,
                scale: &self.scale,
                coupling: &self.coupling,
            },
            integrator: self.config.integrator,
            num_positions,
            state: &mut self.state,
            workspace: &mut self.workspace,
            acceleration: self.acceleration.as_mut_slice(),
            time: &mut self.time,
        }
    }

    fn coupling_mut(&mut self) -> &mut [f64] {
        self.coupling.as_mut_slice()
    }

    /// The goal moves on at its velocity ġ (eq. 2).
    fn finish_step(&mut self, dt: f64) {
        for j in 0..self.dims() {
            self.goal[j] += self.goal_velocity[j] * dt;
        }
    }
}

impl DiscreteDmp {
    /// A DMP with zero forcing term (a critically damped point attractor by default), start and
    /// goal at the origin, τ = 1 s.
    pub fn new(dims: usize, config: DiscreteDmpConfig) -> Self {
        let basis = GaussianBasis::new(config.num_basis, config.phase.alpha, config.basis_overlap);
        let mut state = DVector::zeros(2 * dims + 1);
        state[2 * dims] = 1.0;
        Self {
            config,
            weights: ForcingWeights::new(DMatrix::zeros(basis.len(), dims)),
            basis,
            demo_start: DVector::zeros(dims),
            demo_goal: DVector::zeros(dims),
            tau: 1.0,
            start: DVector::zeros(dims),
            goal: DVector::zeros(dims),
            goal_velocity: DVector::zeros(dims),
            scale: DVector::from_element(dims, 1.0),
            state,
            acceleration: DVector::zeros(dims),
            coupling: DVector::zeros(dims),
            time: 0.0,
            workspace: IntegratorWorkspace::new(2 * dims + 1),
        }
    }

    /// Learns a DMP from one demonstration (see [`DiscreteDmp::learn`]).
    pub fn from_demonstration(demo: &Demonstration, config: DiscreteDmpConfig) -> Self {
        let mut dmp = Self::new(demo.dims(), config);
        dmp.learn(demo);
        dmp
    }

    /// Learns the forcing-term weights from one demonstration by locally weighted regression
    /// (requirement 4), inverting eq. 1 with the demonstration's own velocities and
    /// accelerations (non-uniform time stamps allowed):
    /// `f_target = τ² ÿ − K (G − y) + D τ ẏ`, with τ = demo duration, G the last sample, and
    /// scale = 1. Samples are weighted by the time they represent. Afterwards τ is the demo
    /// duration and the DMP is reset to the demonstration's start, start velocity and goal.
    pub fn learn(&mut self, demo: &Demonstration) {
        assert_eq!(demo.dims(), self.dims(), "demonstration dimension mismatch");
        let tau = demo.duration();
        let (vel, acc) = demo.derivatives();
        let pos = demo.positions();
        let n = demo.len();
        let t0 = demo.times()[0];
        let goal = pos.column(n - 1).into_owned();
        let phases: Vec<f64> = demo
            .times()
            .iter()
            .map(|&t| self.config.phase.at_time(t - t0, tau))
            .collect();
        let mut activations = DMatrix::zeros(self.basis.len(), n);
        let mut targets = DMatrix::zeros(self.dims(), n);
        let SpringDamper {
            stiffness: k,
            damping: d,
        } = self.config.gains;
        for s in 0..n {
            for i in 0..self.basis.len() {
                activations[(i, s)] = self.basis.activation(i, phases[s]);
            }
            for j in 0..self.dims() {
                targets[(j, s)] =
                    tau * tau * acc[(j, s)] - k * (goal[j] - pos[(j, s)]) + d * tau * vel[(j, s)];
            }
        }
        self.weights = ForcingWeights::new(locally_weighted_regression(
            &activations,
            &phases,
            &targets,
            &quadrature_weights(demo.times()),
        ));
        self.demo_start = pos.column(0).into_owned();
        self.demo_goal = goal.clone();
        self.tau = tau;
        let start = self.demo_start.clone();
        let start_vel = vel.column(0).into_owned();
        self.reset(&start, &start_vel, &goal);
    }

    /// Restarts the movement: y = `start`, ẏ = `start_velocity` (units/s), goal = `goal`
    /// (static), phase x = 1, time 0, and recomputes the spatial scale (see
    /// [`SpatialScaling`]).
    pub fn reset(
        &mut self,
        start: &DVector<f64>,
        start_velocity: &DVector<f64>,
        goal: &DVector<f64>,
    ) {
        let n = self.dims();
        self.start.copy_from(start);
        self.goal.copy_from(goal);
        self.goal_velocity.fill(0.0);
        for j in 0..n {
            self.state[j] = start[j];
            self.state[n + j] = self.tau * start_velocity[j];
        }
        self.state[2 * n] = 1.0;
        self.time = 0.0;
        self.rescale();
        self.update_acceleration();
    }

    /// Recomputes the spatial scale from the current start and goal (normally done by
    /// [`DiscreteDmp::reset`]; call it explicitly to accept a new goal's scale mid-motion).
    pub fn rescale(&mut self) {
        let cfg = &self.config;
        let n = self.dims();
        match cfg.scaling {
            SpatialScaling::None => self.scale.fill(1.0),
            SpatialScaling::GoalOffset => {
                for j in 0..n {
                    let demo_offset = self.demo_goal[j] - self.demo_start[j];
                    self.scale[j] = if demo_offset.abs() < cfg.min_offset {
                        1.0
                    } else {
                        ((self.goal[j] - self.start[j]) / demo_offset)
                            .clamp(-cfg.max_scale, cfg.max_scale)
                    };
                }
            }
            SpatialScaling::DemoAmplitude => {
                let demo_norm = (&self.demo_goal - &self.demo_start).norm();
                let s = if demo_norm < cfg.min_offset {
                    1.0
                } else {
                    ((&self.goal - &self.start).norm() / demo_norm).min(cfg.max_scale)
                };
                self.scale.fill(s);
            }
        }
    }

    /// Moves the goal during execution: position `goal` and goal velocity `goal_velocity`
    /// (units/s; ġ of eq. 2, extrapolated linearly within a step). The spatial scale stays
    /// frozen.
    pub fn set_goal(&mut self, goal: &DVector<f64>, goal_velocity: &DVector<f64>) {
        self.goal.copy_from(goal);
        self.goal_velocity.copy_from(goal_velocity);
    }

    /// Sets the temporal scaling τ (s; the movement's duration). The current velocity ẏ is
    /// preserved (v = τ ẏ is rescaled).
    pub fn set_tau(&mut self, tau: f64) {
        assert!(tau > 0.0, "tau must be positive");
        let n = self.dims();
        for j in 0..n {
            self.state[n + j] *= tau / self.tau;
        }
        self.tau = tau;
        self.update_acceleration();
    }

    /// Advances by `dt` seconds (no coupling). Allocation-free.
    pub fn step(&mut self, dt: f64) {
        self.step_uncoupled(dt);
    }

    /// Advances by `dt` seconds with a local coupling term C (eq. 4/5 in the DMP's own frame):
    /// `scale_C·C` is added to `τ v̇` (eq. 4), so a constant C offsets the attractor by
    /// `scale_C·C/K` independently of τ. Allocation-free.
    pub fn step_with_coupling(&mut self, dt: f64, coupling: &[f64], coupling_scale: f64) {
        self.step_coupled(dt, coupling, coupling_scale);
    }

    /// Number of dimensions.
    pub fn dims(&self) -> usize {
        self.goal.len()
    }

    /// Current position y.
    pub fn position(&self) -> nalgebra::DVectorView<'_, f64> {
        self.state.rows(0, self.dims())
    }

    /// Current velocity ẏ = v/τ (units/s) into `out`.
    pub fn velocity_into(&self, out: &mut [f64]) {
        let n = self.dims();
        for j in 0..n {
            out[j] = self.state[n + j] / self.tau;
        }
    }

    /// Current velocity ẏ (units/s). Allocates; use [`DiscreteDmp::velocity_into`] in loops.
    pub fn velocity(&self) -> DVector<f64> {
        let mut v = DVector::zeros(self.dims());
        self.velocity_into(v.as_mut_slice());
        v
    }

    /// Current acceleration ÿ (units/s²) at the current state and goal.
    pub fn acceleration(&self) -> &DVector<f64> {
        &self.acceleration
    }

    /// Current phase x ∈ (0, 1].
    pub fn phase(&self) -> f64 {
        self.state[2 * self.dims()]
    }

    /// Time since the last reset (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Temporal scaling τ (s).
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// Current goal g.
    pub fn goal(&self) -> &DVector<f64> {
        &self.goal
    }

    /// Spatial scale in use (per dimension).
    pub fn scale(&self) -> &DVector<f64> {
        &self.scale
    }

    /// Forcing-term weights (`num_basis × dims`).
    pub fn weights(&self) -> &DMatrix<f64> {
        self.weights.matrix()
    }

    /// Replaces the forcing-term weights (`num_basis × dims`); zero weights make the DMP a pure
    /// critically damped attractor (the virtual leader of Sec. III-B).
    pub fn set_weights(&mut self, weights: DMatrix<f64>) {
        assert_eq!(weights.shape(), self.weights.matrix().shape());
        self.weights = ForcingWeights::new(weights);
        self.update_acceleration();
    }

    /// Configuration.
    pub fn config(&self) -> &DiscreteDmpConfig {
        &self.config
    }

    /// Unscaled forcing term f(x) of eq. 1 at phase `x`, written into `out` (allocation-free).
    pub fn forcing_term_into(&self, x: f64, out: &mut [f64]) {
        forcing_term_into(&self.weights, x, |i| self.basis.exponent(i, x), out);
    }
}
