//! `[randomize]`: a seeded, randomised world for any scenario.
//!
//! A scenario names ranges; [`draw`] picks one world from them with a seed (the
//! `[randomize] seed`, else the sensing seed, so one `--set sensing.seed=K` gives run K its
//! sensors and its world). The scenario loader writes the draw into the scenario (the surface's
//! pose and motion, the contact's friction, the tracker's calibration and occlusions:
//! `scenario::apply_world`); the
//! rest reaches the runner as [`World`]'s fields (the model the simulated arm differs from,
//! the start posture, each execution's phase of the surface's motion, the one look at an
//! unknown surface).
//!
//! Every field is a range `[lo, hi]`, drawn uniformly, per axis or joint where it has
//! several; a field left out is not randomised. `preset = "standard"` fills every field with
//! the ranges below, each with its source or reason ([`RandomizeConfig::standard`]); the
//! default, `preset = "none"`, fills none, so a scenario without the table runs the exact
//! world it describes, bit for bit as before the table existed.

use controllers::field::{FieldError, Problem};
use serde::{Deserialize, Serialize};

pub use crate::preset::PresetTableError;
use crate::rng::Rng;

/// A closed range `[lo, hi]` of a drawn quantity.
pub type Range = [f64; 2];

/// Coulomb friction of a Franka Emika Panda's seven joints (N m): half the span `phi_1` of
/// the sigmoid friction model identified by Gaz, Cognetti, Oliva, Robuffo Giordano and De
/// Luca, "Dynamic identification of the Franka Emika Panda robot with retrieval of
/// feasible parameters using penalty-based optimization", IEEE RA-L 4(4), 2019 (the
/// sigmoid rises by `phi_1` across zero velocity: a Coulomb level of `phi_1 / 2` either
/// way). `phi_1` = 0.546, 0.872, 0.641, 1.279, 0.839, 0.303, 0.565 N m.
pub const PANDA_COULOMB_NM: [f64; 7] = [0.273, 0.436, 0.320, 0.640, 0.420, 0.152, 0.282];

/// The `[randomize]` table: the ranges a world is drawn from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomizeConfig {
    /// The world's seed; the sensing seed (`sensing.seed`) when absent.
    pub seed: Option<u64>,
    /// Added to the surface's tilt (deg). Standard ±2: a surface placed by hand and
    /// levelled by eye.
    pub tilt_offset_deg: Option<Range>,
    /// Added to the surface's offset along its normal (m). Standard ±5 mm: its height as
    /// placed.
    pub shift_offset_m: Option<Range>,
    /// Added to the rig's hinge position, per axis (m). Standard ±1 cm: the fixture's
    /// placement against the robot's base.
    pub pivot_offset_m: Option<Range>,
    /// The pad-surface friction coefficient, drawn where the scenario's `[scene]` names
    /// none (a friction study keeps its own). Standard 0.3-0.8: a wet to a dry sponge on a
    /// smooth surface (the scene's 0.3 is the wet end).
    pub friction: Option<Range>,
    /// Factor on the pad's stiffness. Standard 0.8-1.2: a foam's tolerance, ±20 %.
    pub pad_stiffness_scale: Option<Range>,
    /// Added to each joint of the start posture (rad). Standard ±0.05 (about 3 degrees): a
    /// robot parked by hand.
    pub posture_offset_rad: Option<Range>,
    /// Factor on each arm link's mass and inertia in the simulated arm; the controller's
    /// model keeps the MJCF's. Standard 0.9-1.1: an identified model within ±10 %, a stated
    /// assumption (the MJCF's masses are themselves one identification).
    pub link_mass_scale: Option<Range>,
    /// Factor on the tool's mass and inertia in the simulated arm (the controller's load
    /// configuration keeps the MJCF's). Standard 0.9-1.1: a tool weighed to ±10 %.
    pub tool_mass_scale: Option<Range>,
    /// Shift of the tool's centre of mass in the simulated arm, per axis (m). Standard ±5
    /// mm: about 10 % of its distance from the wrist.
    pub tool_com_shift_m: Option<Range>,
    /// Coulomb friction of the simulated arm's joints, as a factor on the Panda's identified
    /// figures ([`PANDA_COULOMB_NM`]); the controllers do not compensate it. Standard
    /// 0.5-1: between half of and the identified friction.
    pub joint_coulomb_scale: Option<Range>,
    /// Factor on the simulated joints' viscous damping (the MJCF's 0.5 / 0.2 N m s/rad, our
    /// choice, not identified). Standard 0.5-2.
    pub joint_damping_scale: Option<Range>,
    /// The tracker's calibration error (mm, in a direction drawn from the seed). Standard
    /// 0-2: a hand-eye calibration.
    pub tracker_bias_mm: Option<Range>,
    /// The rotation of that error (degrees). Standard 0-1.
    pub tracker_bias_deg: Option<Range>,
    /// The tracker's occlusions per second (each 100-300 ms, `sensing.perception`'s
    /// `dropout_min_ms`/`dropout_max_ms`). Standard 0-0.2: up to one every 5 s (a hand or
    /// the arm crossing the markers).
    pub tracker_dropout_rate_hz: Option<Range>,
    /// Factor on the surface motion's amplitudes (tilt and shift). Standard 0.8-1.2: no
    /// two breaths alike.
    pub motion_amplitude_scale: Option<Range>,
    /// Factor on the surface motion's frequencies. Standard 0.8-1.2.
    pub motion_frequency_scale: Option<Range>,
    /// Each execution meets the surface's motion at a phase of its own (uniform over the
    /// cycle, tilt and shift apart), so no two executions meet the same motion at the same
    /// instant. Standard on.
    pub motion_phase: bool,
    /// A surface the controller does not perceive is believed where one look through the
    /// tracker put it (its calibration error and one sample's noise), not at the exact
    /// trained pose. Standard on.
    pub believed_pose_from_tracker: bool,
}

/// The presets a `[randomize]` table starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RandomizePreset {
    /// Nothing randomised: the default.
    None,
    /// [`RandomizeConfig::standard`].
    Standard,
}

impl RandomizeConfig {
    /// The standard ranges (each field's documentation gives its reason).
    pub fn standard() -> RandomizeConfig {
        RandomizeConfig {
            seed: None,
            tilt_offset_deg: Some([-2.0, 2.0]),
            shift_offset_m: Some([-0.005, 0.005]),
            pivot_offset_m: Some([-0.01, 0.01]),
            friction: Some([0.3, 0.8]),
            pad_stiffness_scale: Some([0.8, 1.2]),
            posture_offset_rad: Some([-0.05, 0.05]),
            link_mass_scale: Some([0.9, 1.1]),
            tool_mass_scale: Some([0.9, 1.1]),
            tool_com_shift_m: Some([-0.005, 0.005]),
            joint_coulomb_scale: Some([0.5, 1.0]),
            joint_damping_scale: Some([0.5, 2.0]),
            tracker_bias_mm: Some([0.0, 2.0]),
            tracker_bias_deg: Some([0.0, 1.0]),
            tracker_dropout_rate_hz: Some([0.0, 0.2]),
            motion_amplitude_scale: Some([0.8, 1.2]),
            motion_frequency_scale: Some([0.8, 1.2]),
            motion_phase: true,
            believed_pose_from_tracker: true,
        }
    }

    /// Whether anything is randomised.
    pub fn is_active(&self) -> bool {
        *self
            != RandomizeConfig {
                seed: self.seed,
                ..RandomizeConfig::default()
            }
    }

    /// Every range with its field name and the interval its ends must lie in.
    fn ranges(&self) -> [(&'static str, Option<Range>, Range); 16] {
        [
            ("tilt_offset_deg", self.tilt_offset_deg, [-30.0, 30.0]),
            ("shift_offset_m", self.shift_offset_m, [-0.05, 0.05]),
            ("pivot_offset_m", self.pivot_offset_m, [-0.2, 0.2]),
            ("friction", self.friction, [1e-6, 5.0]),
            ("pad_stiffness_scale", self.pad_stiffness_scale, [0.1, 10.0]),
            ("posture_offset_rad", self.posture_offset_rad, [-0.5, 0.5]),
            ("link_mass_scale", self.link_mass_scale, [0.1, 10.0]),
            ("tool_mass_scale", self.tool_mass_scale, [0.1, 10.0]),
            ("tool_com_shift_m", self.tool_com_shift_m, [-0.05, 0.05]),
            ("joint_coulomb_scale", self.joint_coulomb_scale, [0.0, 10.0]),
            ("joint_damping_scale", self.joint_damping_scale, [0.0, 10.0]),
            ("tracker_bias_mm", self.tracker_bias_mm, [0.0, 50.0]),
            ("tracker_bias_deg", self.tracker_bias_deg, [0.0, 10.0]),
            (
                "tracker_dropout_rate_hz",
                self.tracker_dropout_rate_hz,
                [0.0, 10.0],
            ),
            (
                "motion_amplitude_scale",
                self.motion_amplitude_scale,
                [0.0, 10.0],
            ),
            (
                "motion_frequency_scale",
                self.motion_frequency_scale,
                [0.0, 10.0],
            ),
        ]
    }

    /// Checks every range: finite, `lo <= hi`, both ends within the field's limits. The
    /// error names the field (`randomize.friction`).
    pub fn validate(&self) -> Result<(), FieldError> {
        for (name, range, [min, max]) in self.ranges() {
            let Some([lo, hi]) = range else { continue };
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) || lo < min || hi > max {
                return Err(FieldError::new(
                    format!("randomize.{name}"),
                    Problem::Conflict(format!(
                        "must be a range [lo, hi] with lo <= hi, both within [{min}, {max}] (got [{lo}, {hi}])"
                    )),
                ));
            }
        }
        Ok(())
    }
}

/// The `[randomize]` table as written: its preset, with the table's other fields laid over
/// it, then checked; unknown fields are refused with their name.
pub fn from_table(table: toml::Table) -> Result<RandomizeConfig, PresetTableError> {
    crate::preset::decode(
        table,
        ("randomize", "randomize.preset"),
        |preset| match preset.unwrap_or(RandomizePreset::None) {
            RandomizePreset::None => RandomizeConfig::default(),
            RandomizePreset::Standard => RandomizeConfig::standard(),
        },
        RandomizeConfig::validate,
    )
}

/// One drawn world: what the scenario loader writes into the scenario, and what the
/// runner takes from here.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// The seed it was drawn with.
    pub seed: u64,
    /// Added to the surface's tilt (deg).
    pub tilt_offset_deg: f64,
    /// Added to the surface's normal offset (m).
    pub shift_offset_m: f64,
    /// Factors on the motion's amplitudes and frequencies.
    pub motion_scale: (f64, f64),
    /// The contact's friction coefficient, when drawn.
    pub friction: Option<f64>,
    /// The tracker's calibration error (mm, degrees) and occlusion rate (Hz), when drawn.
    pub tracker: (Option<f64>, Option<f64>, Option<f64>),
    /// The model changes of the simulated arm and the scene (the runner lays them over the
    /// scenario's `[scene]`).
    pub model: world_model::ModelOverrides,
    /// Added to the start posture (rad).
    pub posture_offset_rad: [f64; 7],
    /// The seed of each execution's motion phase, when drawn per execution.
    pub motion_phase_seed: Option<u64>,
    /// Whether an unperceived surface's believed pose is one look through the tracker.
    pub believed_pose_from_tracker: bool,
}

/// Stream offset of the world's draws from its seed (the sensors draw from the seed
/// itself).
const WORLD_STREAM: u64 = 0x3017_d0c5_0f1d_0001;

/// Draws the world of `config` with `seed`. The draws come in a fixed order, one per
/// drawn number whether its range is given or not, so a field's draw does not move when
/// another field is added or left out.
pub fn draw(config: &RandomizeConfig, seed: u64) -> World {
    let mut rng = Rng::seeded(seed ^ WORLD_STREAM);
    let mut one = |r: Option<Range>, none: f64| {
        let x = rng.within(r.unwrap_or([none, none]));
        r.map(|_| x)
    };
    let tilt = one(config.tilt_offset_deg, 0.0).unwrap_or(0.0);
    let shift = one(config.shift_offset_m, 0.0).unwrap_or(0.0);
    let pivot = [(); 3].map(|_| one(config.pivot_offset_m, 0.0));
    let friction = one(config.friction, 0.0);
    let pad = one(config.pad_stiffness_scale, 1.0);
    let posture = [(); 7].map(|_| one(config.posture_offset_rad, 0.0).unwrap_or(0.0));
    let links = [(); 7].map(|_| one(config.link_mass_scale, 1.0));
    let tool = one(config.tool_mass_scale, 1.0);
    let com = [(); 3].map(|_| one(config.tool_com_shift_m, 0.0));
    let coulomb = one(config.joint_coulomb_scale, 0.0);
    let damping = one(config.joint_damping_scale, 1.0);
    let bias_mm = one(config.tracker_bias_mm, 0.0);
    let bias_deg = one(config.tracker_bias_deg, 0.0);
    let dropouts = one(config.tracker_dropout_rate_hz, 0.0);
    let amplitude = one(config.motion_amplitude_scale, 1.0).unwrap_or(1.0);
    let frequency = one(config.motion_frequency_scale, 1.0).unwrap_or(1.0);
    let phase_seed = rng.next_u64();
    let mismatched = links.iter().any(Option::is_some) || tool.is_some() || com[0].is_some();
    let mismatch = mismatched.then(|| world_model::ModelMismatch {
        link_mass_scale: links.map(|k| k.unwrap_or(1.0)),
        tool_mass_scale: tool.unwrap_or(1.0),
        tool_com_shift_m: com.map(|c| c.unwrap_or(0.0)),
    });
    World {
        seed,
        tilt_offset_deg: tilt,
        shift_offset_m: shift,
        motion_scale: (amplitude, frequency),
        friction,
        tracker: (bias_mm, bias_deg, dropouts),
        model: world_model::ModelOverrides {
            pad_stiffness_scale: pad,
            rig_pivot_offset_m: pivot[0].map(|_| pivot.map(|p| p.unwrap_or(0.0))),
            mismatch,
            joint_frictionloss_nm: coulomb.map(|k| PANDA_COULOMB_NM.map(|f| f * k)),
            joint_damping_scale: damping,
            ..Default::default()
        },
        posture_offset_rad: posture,
        motion_phase_seed: config.motion_phase.then_some(phase_seed),
        believed_pose_from_tracker: config.believed_pose_from_tracker,
    }
}

impl World {
    /// The phases (rad) at which execution `execution` meets the surface's tilt and shift
    /// motion: zero unless drawn per execution.
    pub fn motion_phase(&self, execution: usize) -> crate::rig::MotionPhase {
        let Some(seed) = self.motion_phase_seed else {
            return crate::rig::MotionPhase::default();
        };
        let mut rng = Rng::seeded(seed ^ (execution as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let tau = std::f64::consts::TAU;
        crate::rig::MotionPhase {
            tilt_rad: tau * rng.uniform(),
            shift_rad: tau * rng.uniform(),
        }
    }
}
