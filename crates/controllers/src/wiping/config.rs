//! The `[wiping]` table of a scenario: the task, the method that performs it, and the
//! method's parameters.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::pi_depth::DepthRates;

/// How dF of eq. 6 is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceRate {
    /// A filtered finite difference of the force over time (time constant 20 ms).
    Filtered,
    /// The paper's 2-D radial-basis interpolation of force over contact positions: dF is
    /// the change against the force interpolated at the same contact position in the
    /// previous pass (the same point is not revisited within a pass).
    Interpolated,
}

/// The method that performs the wiping task. All run on the same arm, scenes, sensors and
/// metrics; see each controller's documentation for its reference and parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, PartialOrd, Ord, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The paper's method as published (Sec. IV-V): two-layer CC-DMP on the surface leader,
    /// eq. 6 force control, the coupling learned over the contact position by one LWPR
    /// across executions, configured as the reference library configures it (distance-metric
    /// adaptation on).
    CcdmpLwpr,
    /// This project's extension of the paper's method: the same, with the coupling learned
    /// by two LWPR models (a trend and a narrow detail model on its residual; see
    /// [`crate::wiping::memory::CouplingModel`]).
    CcdmpLwprDetail,
    /// The same CC-DMP with eq. 6 and no learning across executions: every execution
    /// starts cold.
    Ccdmp,
    /// What a practitioner builds without CC-DMP: the pattern re-expressed every tick in the
    /// live, Kalman-filtered tracker frame, Cartesian impedance and a PI normal-force loop
    /// with anti-windup along a normal blended from the tracker's and the wrist force's
    /// directions (after Villani and De Schutter, "Force control", Springer Handbook of
    /// Robotics, 2016).
    ImpedancePi,
    /// The pattern and the setting-point motion as world-frame DMPs placed once on the
    /// surface perceived at the start, with a PI force loop along that initial normal.
    WorldDmpForce,
    /// The ablation between the two: `world_dmp_force`'s world-frame motion (placed once on
    /// the surface perceived at the start) with the paper's coupling, eq. 6 and LWPR over
    /// the contact position.
    WorldDmpLwpr,
    /// The CC-DMP with the coupling learned over the pattern's phase across executions by
    /// iterative learning control (Gams, Nemec, Ijspeert and Ude, IEEE T-RO 2014; Bristow,
    /// Tharayil and Alleyne, IEEE Control Systems 2006).
    PhaseIlc,
    /// The CC-DMP pattern pressed a fixed, calibrated depth into the believed surface; no
    /// force feedback.
    FixedOffset,
}

impl Method {
    /// Every method, in the order of the report.
    pub const ALL: [Method; 8] = [
        Method::CcdmpLwpr,
        Method::CcdmpLwprDetail,
        Method::Ccdmp,
        Method::ImpedancePi,
        Method::WorldDmpForce,
        Method::WorldDmpLwpr,
        Method::PhaseIlc,
        Method::FixedOffset,
    ];

    /// The name used in scenario files and results (`ccdmp_lwpr`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Method::CcdmpLwpr => "ccdmp_lwpr",
            Method::CcdmpLwprDetail => "ccdmp_lwpr_detail",
            Method::Ccdmp => "ccdmp",
            Method::ImpedancePi => "impedance_pi",
            Method::WorldDmpForce => "world_dmp_force",
            Method::WorldDmpLwpr => "world_dmp_lwpr",
            Method::PhaseIlc => "phase_ilc",
            Method::FixedOffset => "fixed_offset",
        }
    }

    /// The method named `name`, if any.
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Whether it learns across executions (what it keeps can be saved and loaded).
    pub fn learns(self) -> bool {
        matches!(
            self,
            Method::CcdmpLwpr | Method::CcdmpLwprDetail | Method::WorldDmpLwpr | Method::PhaseIlc
        )
    }

    /// Whether it presses through the coupling term C of eq. 4-6 (the CC-DMP family and
    /// the ablation); `impedance_pi` and `world_dmp_force` press through a PI depth.
    pub fn has_coupling(self) -> bool {
        !matches!(self, Method::ImpedancePi | Method::WorldDmpForce)
    }

    /// Whether it follows the tracked surface every tick through a virtual leader (eq. 3):
    /// the CC-DMP methods, whose leader's time constant is theirs to tune.
    pub fn has_virtual_leader(self) -> bool {
        self.has_coupling() && self != Method::WorldDmpLwpr
    }

    /// Whether what it learns is an LWPR model over the contact position.
    pub fn learns_lwpr(self) -> bool {
        matches!(
            self,
            Method::CcdmpLwpr | Method::CcdmpLwprDetail | Method::WorldDmpLwpr
        )
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The force-adaptive wiping task: a two-layer CC-DMP in the surface (leader) frame, a
/// discrete setting-point motion across the surface carrying the periodic pattern learned
/// from a demonstration, and the coupling term along the normal adjusted by the force
/// controller of eq. 6 and learned over the contact position by LWPR across executions.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct WipingConfig {
    /// The method that wipes (see [`Method`]); the paper's by default.
    pub method: Method,
    /// Target normal force F_g (N). Typical 2-20. Range (0, 50] N.
    pub force_target_n: f64,
    /// Safety limit on the wrist sensor's normal force (N): above it the execution stops
    /// and the reason is recorded, as a real robot's safety layer would. Default 4 F_g.
    /// Range (0, 200] N.
    pub force_limit_n: Option<f64>,
    /// Demonstration CSV `t,x,y,z` (s, m), relative to the scenario file; default the
    /// shipped `scenarios/demos/wiping_circles.csv`.
    pub demonstration: Option<PathBuf>,
    /// Executions (the first cold, the later ones start from the learned coupling). Range
    /// [1, 100].
    pub executions: usize,
    /// Counted wiping periods per execution, after the touch-down period (period 0) in
    /// which the pad comes into contact. Range [3, 10000].
    pub periods: usize,
    /// Period of the pattern when executed (s); the demonstration's is time-scaled to it.
    /// Range [0.2, 20] s.
    pub period_s: f64,
    /// RMS radius of the pattern when executed (m); the demonstration's amplitude is
    /// rescaled to it. Range (0, 0.1] m.
    pub amplitude_m: f64,
    /// Start of the setting-point path in the surface frame (m). Range [-0.15, 0.15] m
    /// each.
    pub path_start_m: [f64; 2],
    /// End of the setting-point path in the surface frame (m). Range [-0.15, 0.15] m each.
    pub path_end_m: [f64; 2],
    /// Height above the (believed) surface where each execution starts (m). The default,
    /// 2.5 cm, is one value for the whole class of task, known or not: the pattern's
    /// amplitude (2.5 cm) times the steepest unknown incline the class covers (20 degrees)
    /// is 9 mm of height change across one pattern circle, plus the 12 mm of the largest
    /// unknown bump, rounded up; a surface anywhere in that range above the believed plane
    /// is met during the touch-down, not during the approach. Range [0, 0.1] m.
    pub hover_m: f64,
    /// During the touch-down period (period 0, before the counted periods) the coupling
    /// term may move the tool toward the surface no faster than this (m/s); away from it,
    /// eq. 6 is not limited. Range (0, 0.5] m/s.
    pub touchdown_speed_m_s: f64,
    /// k_C of eq. 6: coupling change per unit of controller output per tick (K·m per N): at
    /// K = 100 the default 0.002 moves the pressing depth 20 µm per tick per newton of
    /// error, at any period. Range [0, 1].
    pub k_c: f64,
    /// k_F of eq. 6: proportional gain on the force error. Range [0, 100] 1/N.
    pub k_f: f64,
    /// d_F of eq. 6: derivative gain on the force rate (s). Range [0, 10] s/N.
    pub d_f: f64,
    /// How dF of eq. 6 is estimated.
    pub force_rate: ForceRate,
    /// scale_C^L of eq. 4 (per execution; 1 by default). Range (0, 100].
    pub coupling_scale: f64,
    /// Learn the coupling term with LWPR across executions.
    pub learn: bool,
    /// LWPR's initial distance metric init_D (in inputs normalised by
    /// `lwpr_input_range_m`): of the single model of `ccdmp_lwpr` and `world_dmp_lwpr`, and
    /// of the trend model of `ccdmp_lwpr_detail` (see
    /// [`crate::wiping::memory::CouplingModel`]). The default, 44, gives new receptive
    /// fields a width (sigma) of half the pad's radius, 1.5 cm = 0.1 m / sqrt(44); the
    /// reference library's 25 is 2 cm. The tuned value of each method is in
    /// `scenarios/tuned/`. Range (0, 100000] 1/m^2.
    pub lwpr_init_d: f64,
    /// `ccdmp_lwpr_detail` (this project's extension) only: the initial distance metric of
    /// the detail model's receptive fields ([`crate::wiping::memory::CouplingModel`]), in
    /// the trend's normalised inputs. The default, 300, gives a width of 5.8 mm, so the
    /// pattern's passes of neighbouring periods (1.6 cm apart as the setting point
    /// advances) fall in different fields. Range [0, 100000] 1/m^2.
    pub lwpr_detail_d: f64,
    /// `ccdmp_lwpr_detail` only: the detail model's forgetting factor (LWPR's lambda, held
    /// constant): 0.9999 averages each field's residual over several executions, so that
    /// only what repeats stays. Range (0, 1].
    pub lwpr_detail_lambda: f64,
    /// Whether LWPR adapts its receptive fields' distance metrics (the reference library's
    /// `update_D`). Unset, each method's own: on for the paper's method and the ablation
    /// (`ccdmp_lwpr`, `world_dmp_lwpr`), as the reference library; off for this project's
    /// extension (`ccdmp_lwpr_detail`): with it on, the extension and the paper's method
    /// stop on the force limit in the learned execution's touch-down on the fast
    /// translating surface at sensor seeds 4, 6 and 7 of 8 (2 executions of 3 periods),
    /// where with it off they run (learned first period 0.65 N). That is a scene the report
    /// judges, so the choice was checked on the tuning set (`scenarios/tuning/`, the
    /// extension's tuned values): the objective is 0.099 N with it off against 0.116 N on
    /// (the wide cylinder's converged 0.067 against 0.278 N; no scene worse by more than
    /// 0.013 N).
    pub lwpr_update_d: Option<bool>,
    /// The virtual leader's time constant (s): every CC-DMP method's leader (eq. 3, a
    /// critically damped PD attractor with K = 100) follows a step of the perceived surface
    /// pose with this time constant, τ/√K. The paper leaves the leader's gains open; 0.1 s
    /// (τ = 1) is the library's default, and each CC-DMP method's tuning chooses its own.
    /// A shorter one follows a moving surface closer and passes more of the tracker's noise
    /// into the motion. Range [0.005, 2] s.
    pub leader_time_constant_s: f64,
    /// Half-width of the contact-position range LWPR normalises its input by (m). Range
    /// [0.001, 1] m.
    pub lwpr_input_range_m: f64,
    /// LWPR's initial forgetting factor; the reference library's default, 0.999.
    /// Range (0, 1].
    pub lwpr_init_lambda: f64,
    /// LWPR's final forgetting factor; the reference library's default, 0.99999. Range (0, 1].
    pub lwpr_final_lambda: f64,
    /// Load a learned coupling model (LWPR JSON, relative to the scenario file) before the
    /// first execution.
    pub coupling_model_in: Option<PathBuf>,
    /// Save the learned coupling model into the results folder (`coupling_model.json`).
    pub save_coupling_model: bool,
    /// Pad alignment (every CC-DMP method and `world_dmp_force`): turn rate of the pad per
    /// metre of contact offset sensed from the wrist torque (rad/(s m); 0 keeps the pad
    /// parallel to the believed surface). See `controllers::align`. Range [0, 100]. The
    /// default, 5, was chosen once for the class of unknown surfaces (0, 5, 10 and 20
    /// compared on the inclines, the bump, the cylinder and the dome together): it turns a
    /// pad that touches at its rim at 0.15 rad/s, fast enough to settle on an unknown plane
    /// within the first period, slow enough not to chase a hill narrower than the pad.
    pub align_gain: f64,
    /// The largest alignment correction (deg). Range [0, 45] deg.
    pub align_limit_deg: f64,
    /// Cutoff of the low-pass on the sensed moment (Hz). Range [0.1, 50] Hz.
    pub align_cutoff_hz: f64,
    /// `phase_ilc`: phase bins per period of the pattern's coupling table. Range [1,
    /// 10000].
    pub ilc_bins_per_period: usize,
    /// `phase_ilc`: learning gain L of the ILC update (0-1; 1 takes the last execution's
    /// applied coupling). Range (0, 1].
    pub ilc_gain: f64,
    /// `phase_ilc`: half-width of the zero-phase moving average Q (bins). Range [0, 1000].
    pub ilc_smoothing_bins: usize,
    /// `phase_ilc`: the lead of the learning update (s): the correction eq. 6 made at time
    /// t is learned for time t - lead, so the next execution's feedforward acts ahead of
    /// the loop's delay (wrist filter, fieldbus and the impedance's lag; Bristow et al.
    /// 2006, Sec. "Design"). Range [0, 1] s.
    pub ilc_lead_s: f64,
    /// `world_dmp_force`: proportional gain of the PI force loop (m/N). Range [0, 1] m/N.
    pub world_kp_m_per_n: f64,
    /// `world_dmp_force`: integral gain of the PI force loop (m/(N s)). Range [0, 10] m/(N
    /// s).
    pub world_ki_m_per_ns: f64,
    /// `world_dmp_force`: the largest rate of the PI loop's integral depth after the
    /// touch-down period (m/s); during it the whole commanded depth presses no faster than
    /// `touchdown_speed_m_s` and retreats at this limit or that speed, the faster. Range
    /// (0, 1] m/s.
    pub world_rate_limit_m_s: f64,
    /// `impedance_pi`: proportional gain of the normal-force PI loop (m/N). Range [0, 1]
    /// m/N.
    pub impedance_pi_kp_m_per_n: f64,
    /// `impedance_pi`: integral gain (m/(N s)). Range [0, 10] m/(N s).
    pub impedance_pi_ki_m_per_ns: f64,
    /// `impedance_pi`: the largest rate of the integral depth after the touch-down period
    /// (m/s); during it the whole commanded depth presses no faster than
    /// `touchdown_speed_m_s` and retreats at this limit or that speed, the faster. Range
    /// (0, 1] m/s.
    pub impedance_pi_rate_limit_m_s: f64,
    /// `impedance_pi`: the weight of the wrist force's direction in the pressing normal
    /// while in contact (0: the tracker's normal alone; 1: the force's alone). Range [0,
    /// 1].
    pub impedance_pi_normal_blend: f64,
    /// `impedance_pi`: the acceleration the tracker's constant-velocity Kalman filter
    /// expects of the surface (m/s², the process noise's standard deviation); the angular
    /// one is this per 0.1 m. Range (0, 1000] m/s^2.
    pub impedance_pi_filter_accel_m_s2: f64,
    /// `fixed_offset`: depth the pattern is pressed into the believed surface (m),
    /// calibrated once so that the perceived flat plane gives the target force. Range [0,
    /// 0.05] m.
    pub fixed_offset_depth_m: f64,
}

impl Default for WipingConfig {
    fn default() -> Self {
        WipingConfig {
            method: Method::CcdmpLwpr,
            force_target_n: 5.0,
            force_limit_n: None,
            demonstration: None,
            executions: 4,
            periods: 6,
            period_s: 2.0,
            amplitude_m: 0.025,
            path_start_m: [-0.04, 0.0],
            path_end_m: [0.04, 0.0],
            hover_m: 0.025,
            touchdown_speed_m_s: 0.02,
            k_c: 0.002,
            k_f: 1.0,
            d_f: 0.05,
            force_rate: ForceRate::Filtered,
            coupling_scale: 1.0,
            learn: true,
            lwpr_init_d: 44.0,
            lwpr_update_d: None,
            lwpr_detail_d: 300.0,
            lwpr_detail_lambda: 0.9999,
            leader_time_constant_s: 0.1,
            lwpr_input_range_m: 0.1,
            lwpr_init_lambda: 0.999,
            lwpr_final_lambda: 0.99999,
            coupling_model_in: None,
            save_coupling_model: true,
            align_gain: ALIGN_GAIN,
            align_limit_deg: 30.0,
            align_cutoff_hz: 5.0,
            ilc_bins_per_period: 50,
            ilc_gain: 1.0,
            ilc_smoothing_bins: 2,
            ilc_lead_s: 0.03,
            world_kp_m_per_n: 2.0e-3,
            world_ki_m_per_ns: 0.08,
            world_rate_limit_m_s: 0.15,
            impedance_pi_kp_m_per_n: 2.0e-3,
            impedance_pi_ki_m_per_ns: 0.08,
            impedance_pi_rate_limit_m_s: 0.15,
            impedance_pi_normal_blend: 0.3,
            impedance_pi_filter_accel_m_s2: 2.0,
            fixed_offset_depth_m: 0.0065,
        }
    }
}

/// The default pad-alignment gain (rad/(s m)).
pub const ALIGN_GAIN: f64 = 5.0;

impl WipingConfig {
    /// The pad-alignment gains.
    pub fn alignment(&self) -> crate::align::AlignmentGains {
        crate::align::AlignmentGains {
            gain: self.align_gain,
            limit: self.align_limit_deg.to_radians(),
            max_rate: 2.0,
            moment_cutoff_hz: self.align_cutoff_hz,
        }
    }

    /// Whether LWPR adapts its distance metrics: `lwpr_update_d`, or the method's own
    /// default.
    pub fn lwpr_update_d(&self) -> bool {
        self.lwpr_update_d
            .unwrap_or(self.method != Method::CcdmpLwprDetail)
    }

    /// The rate limits of a PI depth loop ([`DepthRates`]) whose own limit is `own` (m/s):
    /// in the touch-down period (`period` 0) its depth's ceiling and its integral press no
    /// faster than the touch-down speed, and the integral retreats at its own limit or that
    /// speed, whichever is faster (a retreat is never the unsafe direction); after it, its
    /// own limit both ways.
    pub fn depth_rate_limits(&self, period: u32, own: f64) -> DepthRates {
        if period == 0 {
            DepthRates {
                retreat: own.max(self.touchdown_speed_m_s),
                press: self.touchdown_speed_m_s,
            }
        } else {
            DepthRates {
                retreat: own,
                press: own,
            }
        }
    }

    /// The table with every field that defaults to its method's or its target's value
    /// resolved (`lwpr_update_d`, `force_limit_n`): the same run, written out in full.
    pub fn resolved(&self) -> WipingConfig {
        WipingConfig {
            lwpr_update_d: Some(self.lwpr_update_d()),
            force_limit_n: Some(self.force_limit()),
            ..self.clone()
        }
    }

    /// The force limit (N).
    pub fn force_limit(&self) -> f64 {
        self.force_limit_n.unwrap_or(4.0 * self.force_target_n)
    }
}
