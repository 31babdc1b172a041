//! The wiping task's controllers: the paper's method and the baselines beside it.
//!
//! Every method learns the same primitives from the demonstration ([`WipingPrimitives`]),
//! runs on the same impedance law and wrist processing, and reports the same
//! [`Telemetry`](crate::Telemetry). What differs is how the pattern is placed on the surface
//! and how the force along the normal is produced.

pub mod ccdmp;
pub mod config;
pub mod memory;
pub mod pattern;
pub mod primitives;
pub mod world_dmp;

pub use ccdmp::CcDmpWiping;
pub use config::{ForceRate, Method, WipingConfig};
pub use memory::{CouplingMemory, PhaseTable};
pub use primitives::{DemoPeriod, WipingPrimitives};
pub use world_dmp::WorldDmpForce;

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
}

impl WipingSetup {
    /// Control ticks of the approach.
    pub fn approach_ticks(&self) -> usize {
        (self.approach_time_s / self.robot.control_dt).round() as usize
    }

    /// Oscillations per execution: the touch-down period plus the counted periods.
    pub fn oscillations(&self) -> usize {
        self.config.periods + 1
    }

    /// Metres of normal offset per unit of coupling at steady state (m per m/s^2): the
    /// pattern's acceleration gains `scale_C * C` (eq. 4), its attractor answers with
    /// `K / tau^2` per metre, `tau = period / 2 pi`.
    pub fn metres_per_coupling(&self) -> f64 {
        let w = &self.config;
        let tau = w.period_s / std::f64::consts::TAU;
        let stiffness = self.primitives.pattern.config().gains.stiffness;
        w.coupling_scale * tau * tau / stiffness
    }

    /// Control ticks of the wiping part of an execution (touch-down and counted periods).
    pub fn wiping_ticks(&self) -> usize {
        (self.oscillations() as f64 * self.config.period_s / self.robot.control_dt).round() as usize
    }
}
