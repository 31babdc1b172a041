//! The wiping task's controllers: the paper's method and the baselines beside it.
//!
//! Every method learns the same primitives from the demonstration ([`WipingPrimitives`]),
//! runs on the same impedance law and wrist processing, and reports the same
//! [`Telemetry`](crate::Telemetry). What differs is how the pattern is placed on the surface
//! and how the force along the normal is produced.

pub mod ccdmp;
pub mod config;
pub mod impedance_pi;
mod lead_in;
pub mod memory;
pub mod pattern;
pub mod pi_depth;
pub mod primitives;
pub mod tunable;
pub mod world_dmp;

pub use ccdmp::CcDmpWiping;
pub use ccdmp::LeaderFrame;
pub use config::{ForceRate, Method, WipingConfig};
pub use impedance_pi::ImpedancePi;
pub use memory::{CouplingMemory, PhaseTable};
pub use pi_depth::{DepthRates, PiDepth};
pub use primitives::{DemoPeriod, WipingPrimitives};
pub use tunable::{Scale, Tunable};
pub use world_dmp::WorldDmpForce;

use cc_dmp::{PeriodicDmp, TwoLayerCcDmp};
use nalgebra::{DVector, Vector3};

use crate::{ImpedanceGains, RobotInfo};

/// What every wiping controller is built from: the task, the arm's impedance, the wrist
/// filter and the primitives learned from the demonstration.
#[derive(Debug, Clone)]
pub struct WipingSetup {
    /// The `[wiping]` table.
    pub config: WipingConfig,
    /// Cartesian impedance of the tool-centre point.
    pub impedance: ImpedanceGains,
    /// Time from the start pose to above the pattern's first point (s).
    pub approach_time_s: f64,
    /// Cutoff of the wrist force filter (Hz; 0 = none).
    pub lowpass_hz: f64,
    /// The robot's fixed facts.
    pub robot: RobotInfo,
    /// The primitives learned from the demonstration.
    pub primitives: WipingPrimitives,
    /// The leader's demonstrated DMP (the two-arm task's board, in this arm's frame),
    /// where the leader's movement was demonstrated and the method's leader runs it (eq. 3
    /// with its forcing term); `None`: the zero-forcing virtual leader.
    pub leader: Option<cc_dmp::PoseDmp>,
}

impl WipingSetup {
    /// Control ticks of the approach.
    pub fn approach_ticks(&self) -> usize {
        run_ticks(&self.config, self.approach_time_s, self.robot.control_dt).0
    }

    /// Oscillations per execution: the touch-down period plus the counted periods.
    pub fn oscillations(&self) -> usize {
        self.config.periods + 1
    }

    /// Metres of normal offset per unit of coupling at steady state (m per K·m): eq. 4 adds
    /// `scale_C * C` to the pattern's scaled-velocity equation, whose attractor answers with
    /// `K` per metre, so the offset is `scale_C * C / K` whatever the period (derived in
    /// `cc_dmp::ccdmp`).
    pub fn metres_per_coupling(&self) -> f64 {
        let stiffness = self.primitives.pattern.config().gains.stiffness;
        self.config.coupling_scale / stiffness
    }

    /// The two-layer motion of one execution, in the surface frame: the setting-point DMP
    /// from `path_start_m` to `path_end_m` over the whole execution, carrying the pattern
    /// whose normal attractor and first point sit `pattern_height_m` above the surface.
    pub fn motion(&self, pattern_height_m: f64) -> TwoLayerCcDmp<PeriodicDmp> {
        let w = &self.config;
        let p = &self.primitives;
        let path_start = DVector::from_vec(vec![w.path_start_m[0], w.path_start_m[1], 0.0]);
        let path_end = DVector::from_vec(vec![w.path_end_m[0], w.path_end_m[1], 0.0]);
        let mut anchor = p.setting_point(
            &Vector3::new(path_start[0], path_start[1], 0.0),
            &Vector3::new(path_end[0], path_end[1], 0.0),
        );
        anchor.reset(&path_start, &DVector::zeros(3), &path_end);
        anchor.set_tau(self.oscillations() as f64 * w.period_s);
        let mut pattern = p.pattern.clone();
        let height = Vector3::new(0.0, 0.0, pattern_height_m);
        pattern.set_anchor(&DVector::from_column_slice(height.as_slice()));
        pattern.reset(
            &DVector::from_column_slice((p.pattern_start + height).as_slice()),
            &DVector::from_column_slice(p.pattern_start_velocity.as_slice()),
            0.0,
        );
        let mut motion = TwoLayerCcDmp::new(anchor, pattern);
        motion.set_coupling_scale(w.coupling_scale);
        motion
    }

    /// Where the approach ends, in the surface frame: above the pattern's first point at
    /// the hover height.
    pub fn approach_end(&self) -> Vector3<f64> {
        let w = &self.config;
        Vector3::new(w.path_start_m[0], w.path_start_m[1], 0.0)
            + self.primitives.pattern_start
            + Vector3::new(0.0, 0.0, w.hover_m)
    }

    /// Control ticks of the wiping part of an execution (touch-down and counted periods).
    pub fn wiping_ticks(&self) -> usize {
        run_ticks(&self.config, self.approach_time_s, self.robot.control_dt).1
    }
}

/// Control ticks of one execution at `control_dt` s per tick, the one place they are
/// counted: the approach's, and the oscillations' (the touch-down period and the counted
/// periods), each rounded.
pub fn run_ticks(config: &WipingConfig, approach_time_s: f64, control_dt: f64) -> (usize, usize) {
    let approach = (approach_time_s / control_dt).round() as usize;
    let oscillations =
        ((config.periods + 1) as f64 * config.period_s / control_dt).round() as usize;
    (approach, oscillations)
}
