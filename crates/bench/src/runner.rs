//! Runs one scenario on the simulated arm and records every control tick.
//!
//! The controller sees only the [`Observation`] (robot state, wrist sensor, surface
//! perceived through the scene's frame sensors). Ground truth from MuJoCo's contact
//! forces ([`control_loop::ContactTruth`]) is recorded beside it, for the metrics.

use std::time::Instant;

use control_loop::{
    CartesianImpedance, ContactTruth, LowPass, Observation, PoseTarget, Rates, Simulation,
    WristCompensation,
};
use indicatif::ProgressBar;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::metrics::{self, Summary};
use crate::scenario::LoadedScenario;

/// One control tick, as written to `timeseries.csv`.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct TickRecord {
    /// Execution (0-based; always 0 for a press scenario).
    pub execution: u32,
    /// Wiping period within the execution: 0 during the approach and the touch-down
    /// period, then 1, 2, ... (always 0 for press).
    pub period: u32,
    /// Simulation time since the start of the execution (s).
    pub t: f64,
    /// Target normal force F_g (N).
    pub force_target: f64,
    /// Normal force from the gravity-compensated wrist sensor, unfiltered (N).
    pub force_sensor: f64,
    /// The same, low-pass filtered: what the force loop uses (N).
    pub force_sensor_filtered: f64,
    /// Ground-truth normal contact force between pad and surface, from MuJoCo (N).
    pub force_contact: f64,
    /// 1 when the pad touches the surface (ground truth), else 0.
    pub in_contact: u8,
    /// Contact point in the surface frame, x (m); the last contact point when not in contact.
    pub contact_x: f64,
    /// Contact point in the surface frame, y (m).
    pub contact_y: f64,
    /// Tool-centre point in the true surface frame, x (m).
    pub tool_x: f64,
    /// Tool-centre point in the true surface frame, y (m).
    pub tool_y: f64,
    /// Tool-centre point in the true surface frame, z (m; negative below the surface).
    pub tool_z: f64,
    /// Depth of the impedance target below the perceived surface set by the force loop (m).
    pub target_depth: f64,
    /// Coupling term C of eq. 4 along the normal, pressing positive (m/s^2; NaN for press):
    /// the learned prediction plus the force controller's correction (eq. 6).
    pub coupling: f64,
    /// The learned part of C: LWPR's prediction at the contact position (m/s^2).
    pub coupling_predicted: f64,
    /// Desired position of the pattern in the leader frame, x (m; NaN for press).
    pub desired_x: f64,
    /// Desired position, y (m).
    pub desired_y: f64,
    /// Desired position, z (m; along the believed normal, the pattern's state including the
    /// coupling's offset: negative when pressing).
    pub desired_z: f64,
    /// Tangential distance between the tool and the desired position in the leader frame (mm).
    pub path_error_mm: f64,
    /// Angle between the pad's axis and the true surface normal (deg).
    pub tilt_error_deg: f64,
    /// Height of the true contact point above the leader frame's plane (m; NaN without
    /// contact or for press): the height profile the coupling term has to learn over u.
    pub surface_height: f64,
    /// Number of joints whose torque was clipped at its limit this tick.
    pub torque_clipped: u8,
}

/// A finished (or stopped) run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Every control tick.
    pub records: Vec<TickRecord>,
    /// The metrics.
    pub summary: Summary,
    /// Per-period figures (wiping; empty for press).
    pub periods: Vec<metrics::PeriodRow>,
    /// The learned coupling model as LWPR JSON (wiping with learning).
    pub coupling_model: Option<String>,
    /// The periods found in the demonstration (wiping; empty for press).
    pub demonstration: Vec<DemoPeriod>,
}

/// One period of the demonstration, as written to `demonstration.csv`: what
/// [`crate::wiping::pattern::extract`] found (the amplitude profile of the human motion).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct DemoPeriod {
    /// Period number (1-based).
    pub period: u32,
    /// Start (s, demonstration time).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// RMS radius of the pattern in this period (m).
    pub amplitude_m: f64,
}

/// Minimum-jerk blend 0 -> 1 over `s` in [0, 1].
fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// The approach: the pose at fraction `s` (0..1, minimum jerk) of the way from `start` to
/// `end_position` with orientation `end_rotation` (position lerp, orientation slerp).
pub(crate) fn approach_pose(
    start: &Isometry3<f64>,
    end_position: &Point3<f64>,
    end_rotation: &UnitQuaternion<f64>,
    s: f64,
) -> Isometry3<f64> {
    let s = min_jerk(s);
    let pos = start.translation.vector.lerp(&end_position.coords, s);
    Isometry3::from_parts(
        Translation3::from(pos),
        start.rotation.slerp(end_rotation, s),
    )
}

/// Loads the scenario's scene at its rates, with the tool-weight compensation of its wrist.
pub(crate) fn load_simulation(
    ls: &LoadedScenario,
) -> Result<(Simulation, WristCompensation), String> {
    let rates = Rates {
        physics_hz: ls.scenario.scene.physics_hz,
        control_hz: ls.scenario.scene.control_hz,
    };
    let sim = Simulation::load(&ls.model, rates)?;
    let comp = WristCompensation {
        tool_mass: sim.ids().tool_mass,
        gravity: Vector3::new(0.0, 0.0, -9.81),
    };
    Ok((sim, comp))
}

impl TickRecord {
    /// A tick's measured part: the wrist's normal force and everything read from the
    /// ground truth (contact force and point, the tool in the true surface frame, the pad's
    /// tilt); the task's own columns are NaN (0 for execution and period) for the caller
    /// to fill in.
    pub(crate) fn measured(
        obs: &Observation,
        truth: &ContactTruth,
        force_target: f64,
        force_sensor: f64,
        force_sensor_filtered: f64,
        torque_clipped: usize,
    ) -> TickRecord {
        let contact = truth.point_in_surface();
        let tool = truth
            .surface_pose
            .inverse_transform_point(&Point3::from(obs.tcp.translation.vector));
        TickRecord {
            execution: 0,
            period: 0,
            t: obs.time,
            force_target,
            force_sensor,
            force_sensor_filtered,
            force_contact: truth.normal_force,
            in_contact: truth.in_contact as u8,
            contact_x: contact.x,
            contact_y: contact.y,
            tool_x: tool.x,
            tool_y: tool.y,
            tool_z: tool.z,
            target_depth: f64::NAN,
            coupling: f64::NAN,
            coupling_predicted: f64::NAN,
            desired_x: f64::NAN,
            desired_y: f64::NAN,
            desired_z: f64::NAN,
            path_error_mm: f64::NAN,
            tilt_error_deg: tilt_error_deg(&obs.tcp.rotation, &truth.surface_pose),
            surface_height: f64::NAN,
            torque_clipped: torque_clipped as u8,
        }
    }
}

/// Runs the scenario (press or wiping). `progress`, when given, advances once per
/// control tick.
pub fn run(ls: &LoadedScenario, progress: Option<&ProgressBar>) -> Result<RunOutput, String> {
    match (&ls.scenario.press, &ls.scenario.wiping) {
        (Some(p), _) => run_press(ls, p, progress),
        (None, Some(w)) => crate::wiping::run(ls, w, progress),
        (None, None) => Err(format!("{}: no task", ls.file.display())),
    }
}

/// Number of control ticks the scenario runs (for a progress bar).
pub fn total_ticks(ls: &LoadedScenario) -> u64 {
    let sc = &ls.scenario;
    let seconds = match &sc.wiping {
        Some(w) => {
            w.executions as f64 * (sc.scene.approach_time_s + (w.periods + 1) as f64 * w.period_s)
        }
        None => sc.duration_s,
    };
    (seconds * sc.scene.control_hz).round() as u64
}

/// The pad's axis against the surface: the smallest rotation from the tool's start
/// orientation that turns its z axis onto `-normal`.
pub fn aligned_orientation(
    tool: &UnitQuaternion<f64>,
    normal: &Vector3<f64>,
) -> UnitQuaternion<f64> {
    let axis = tool * Vector3::z();
    let align = UnitQuaternion::rotation_between(&axis, &-normal).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    align * tool
}

/// Angle between the pad's axis (tool z) and the inward true surface normal (deg).
pub fn tilt_error_deg(tool: &UnitQuaternion<f64>, surface: &nalgebra::Isometry3<f64>) -> f64 {
    let axis = tool * Vector3::z();
    let inward = -(surface.rotation * Vector3::z());
    axis.dot(&inward).clamp(-1.0, 1.0).acos().to_degrees()
}

fn run_press(
    ls: &LoadedScenario,
    p: &crate::scenario::PressConfig,
    progress: Option<&ProgressBar>,
) -> Result<RunOutput, String> {
    let sc = &ls.scenario;
    let (mut sim, comp) = load_simulation(ls)?;
    if let Some(q) = sc.scene.initial_q {
        sim.set_arm_posture(&q.into());
    }
    sim.place_surface(sc.surface.tilt_deg.to_radians(), sc.surface.shift_m);

    let dt = sim.control_dt();
    let ticks = (sc.duration_s / dt).round() as usize;
    let mut records = Vec::with_capacity(ticks);
    let mut obs = Observation::default();
    sim.observe(&mut obs);

    // Orientation relationship to the surface: the pad's axis against the normal.
    let start_pose = obs.tcp;
    let rel_rotation = obs.surface.pose.rotation.inverse()
        * aligned_orientation(&start_pose.rotation, &obs.surface.normal());
    let controller = CartesianImpedance::new(sc.impedance.gains(), obs.q);

    let (cx, cy) = (p.contact_point_m[0], p.contact_point_m[1]);
    let mut filter = LowPass::new(sc.wrist.lowpass_hz, dt);
    let mut integral_depth = -p.start_height_m;
    let mut tau = control_loop::JointVector::zeros();
    let mut last_point = Point3::origin();
    let mut stopped_reason = String::new();
    let wall = Instant::now();

    for _ in 0..ticks {
        sim.observe(&mut obs);
        let truth = sim.contact_truth(last_point);
        last_point = truth.point;
        let normal = obs.surface.normal();
        let force_sensor = comp.normal_force(&obs.wrist_force, &obs.wrist_frame, &normal);
        let force_filtered = filter.update(force_sensor);

        // Impedance target in the perceived surface frame.
        let t = obs.time;
        let target_rotation = obs.surface.pose.rotation * rel_rotation;
        let depth;
        let target = if t < sc.scene.approach_time_s {
            let above = obs.surface.pose * Point3::new(cx, cy, p.start_height_m);
            depth = -p.start_height_m;
            approach_pose(
                &start_pose,
                &above,
                &target_rotation,
                t / sc.scene.approach_time_s.max(1e-9),
            )
        } else {
            // PI force loop along the normal (rate-limited), moving the target into the surface.
            let error = p.force_target_n - force_filtered;
            let rate = (p.ki * error).clamp(-p.max_speed_m_s, p.max_speed_m_s);
            integral_depth += rate * dt;
            depth = integral_depth + p.kp * error;
            let point = obs.surface.pose * Point3::new(cx, cy, -depth);
            Isometry3::from_parts(Translation3::from(point.coords), target_rotation)
        };
        controller.torques_into(&obs, &PoseTarget::at_rest(target), &mut tau);
        let clipped = sim.apply_torques(&tau);

        records.push(TickRecord {
            target_depth: depth,
            ..TickRecord::measured(
                &obs,
                &truth,
                p.force_target_n,
                force_sensor,
                force_filtered,
                clipped,
            )
        });
        if let Some(pb) = progress {
            pb.inc(1);
        }
        if let Err(e) = sim.advance() {
            stopped_reason = e.to_string();
            break;
        }
    }
    let wall_time = wall.elapsed().as_secs_f64();
    let summary = metrics::summarize(
        &records,
        metrics::RunInfo {
            scenario: &ls.name,
            settle_time_s: sc.settle_time_s,
            steps: records.len() * sim.substeps(),
            sim_time_s: sim.time(),
            wall_time_s: wall_time,
            stopped_reason,
        },
    );
    Ok(RunOutput {
        records,
        summary,
        periods: Vec::new(),
        coupling_model: None,
        demonstration: Vec::new(),
    })
}
