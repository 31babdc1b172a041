//! The scenario's shared tables: `[scene]`, `[surface]`, `[impedance]` and `[wrist]`, each
//! with the ranges of its fields (declared once, with the unit and the reason) and its
//! checks. The task tables are the task modules' ([`crate::task`]).

use std::path::PathBuf;

use controllers::field::{self, Bound, FieldError, Interval, Problem};
use serde::{Deserialize, Serialize};

/// Scene file and rates.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SceneConfig {
    /// MJCF scene, relative to the scenario file; the default is the project's
    /// `models/wiping_scene.xml`.
    pub model: Option<PathBuf>,
    /// Physics rate (Hz); the MuJoCo timestep is its inverse. Range [100, 100000] Hz.
    pub physics_hz: f64,
    /// Control rate (Hz); must divide `physics_hz`. Default 1000, a Franka's FCI rate (the
    /// realistic sensing applies each command one such tick late). Range [100, 10000] Hz.
    pub control_hz: f64,
    /// Start posture of the arm's seven joints (rad); the model's `home` keyframe when
    /// absent. Range [-3.1, 3.8] rad.
    pub initial_q: Option<[f64; 7]>,
    /// Seconds the arm takes to move from its start pose to above the contact point. Range
    /// [0.3, 30] s.
    pub approach_time_s: f64,
    /// Sliding friction coefficient of the pad-surface contact (the scene's 0.3, a wet
    /// sponge on a smooth surface, when absent). Typical 0.3-1.2. Range (0, 5].
    pub friction: Option<f64>,
    /// `solreffriction` of the pad-surface contact: time constant (s) and damping ratio
    /// (the scene's `[0.2, 1.0]` when absent; MuJoCo's default is `[0.02, 1.0]`). Range
    /// (0, inf) s and (0, inf).
    pub solreffriction: Option<[f64; 2]>,
    /// Stiffness of the pad's spring (N/m; the scene's 2000, a sponge, when absent; 20000
    /// is a brush). Range (0, 1000000] N/m.
    pub pad_stiffness_n_per_m: Option<f64>,
    /// Where the surface rig's hinge stands in the world (m, x y z; the scene's `[0.55,
    /// 0.0, 0.55]` when absent). A fixture placement, chosen per class of task (the
    /// rotating surfaces), never per surface. Each coordinate within -2..2 m. Range [-2, 2]
    /// m.
    pub rig_pivot_m: Option<[f64; 3]>,
}

impl SceneConfig {
    /// The changes to the loaded model this table asks for.
    pub fn model_overrides(&self) -> world_model::ModelOverrides {
        world_model::ModelOverrides {
            friction: self.friction,
            solreffriction: self.solreffriction,
            pad_stiffness_n_per_m: self.pad_stiffness_n_per_m,
            rig_pivot_m: self.rig_pivot_m,
            ..Default::default()
        }
    }
}

impl Default for SceneConfig {
    fn default() -> Self {
        SceneConfig {
            model: None,
            physics_hz: 1000.0,
            control_hz: 1000.0,
            initial_q: None,
            approach_time_s: 1.5,
            friction: None,
            solreffriction: None,
            pad_stiffness_n_per_m: None,
            rig_pivot_m: None,
        }
    }
}

/// The ranges of the `[scene]` table's fields.
pub const SCENE_BOUNDS: &[Bound<SceneConfig>] = &[
    Bound {
        field: "scene.physics_hz",
        value: |s| Some(s.physics_hz),
        range: Interval::closed(100.0, 100_000.0, "Hz"),
        why: "MuJoCo's timestep from 10 ms to 10 us",
    },
    Bound {
        field: "scene.control_hz",
        value: |s| Some(s.control_hz),
        range: Interval::closed(100.0, 10_000.0, "Hz"),
        why: "a robot's control rate",
    },
    Bound {
        field: "scene.approach_time_s",
        value: |s| Some(s.approach_time_s),
        range: Interval::closed(0.3, 30.0, "s"),
        why: "an approach the arm's torques can follow",
    },
    Bound {
        field: "scene.friction",
        value: |s| s.friction,
        range: Interval::above(0.0, 5.0, ""),
        why: "a sliding friction coefficient",
    },
    Bound {
        field: "scene.solreffriction[0]",
        value: |s| s.solreffriction.map(|r| r[0]),
        range: Interval::positive("s"),
        why: "a time constant",
    },
    Bound {
        field: "scene.solreffriction[1]",
        value: |s| s.solreffriction.map(|r| r[1]),
        range: Interval::positive(""),
        why: "a damping ratio",
    },
    Bound {
        field: "scene.pad_stiffness_n_per_m",
        value: |s| s.pad_stiffness_n_per_m,
        range: Interval::above(0.0, 1e6, "N/m"),
        why: "from a sponge to a stiff brush",
    },
    Bound {
        field: "scene.rig_pivot_m[0]",
        value: |s| s.rig_pivot_m.map(|p| p[0]),
        range: Interval::closed(-2.0, 2.0, "m"),
        why: "within the arm's workspace",
    },
    Bound {
        field: "scene.rig_pivot_m[1]",
        value: |s| s.rig_pivot_m.map(|p| p[1]),
        range: Interval::closed(-2.0, 2.0, "m"),
        why: "within the arm's workspace",
    },
    Bound {
        field: "scene.rig_pivot_m[2]",
        value: |s| s.rig_pivot_m.map(|p| p[2]),
        range: Interval::closed(-2.0, 2.0, "m"),
        why: "within the arm's workspace",
    },
    Bound {
        field: "scene.initial_q[0]",
        value: |s| s.initial_q.map(|q| q[0]),
        range: Interval::closed(-3.1, 3.8, "rad"),
        why: "beyond the Panda's widest joint range (+-2.9 rad) no arm reaches",
    },
    Bound {
        field: "scene.initial_q[1]",
        value: |s| s.initial_q.map(|q| q[1]),
        range: Interval::closed(-3.1, 3.8, "rad"),
        why: "beyond the Panda's widest joint range (+-2.9 rad) no arm reaches",
    },
    Bound {
        field: "scene.initial_q[2]",
        value: |s| s.initial_q.map(|q| q[2]),
        range: Interval::closed(-3.1, 3.8, "rad"),
        why: "beyond the Panda's widest joint range (+-2.9 rad) no arm reaches",
    },
    Bound {
        field: "scene.initial_q[3]",
        value: |s| s.initial_q.map(|q| q[3]),
        range: Interval::closed(-3.1, 3.8, "rad"),
        why: "beyond the Panda's widest joint range (+-2.9 rad) no arm reaches",
    },
    Bound {
        field: "scene.initial_q[4]",
        value: |s| s.initial_q.map(|q| q[4]),
        range: Interval::closed(-3.1, 3.8, "rad"),
        why: "beyond the Panda's widest joint range (+-2.9 rad) no arm reaches",
    },
    Bound {
        field: "scene.initial_q[5]",
        value: |s| s.initial_q.map(|q| q[5]),
        range: Interval::closed(-3.1, 3.8, "rad"),
        why: "beyond the Panda's widest joint range (+-2.9 rad) no arm reaches",
    },
    Bound {
        field: "scene.initial_q[6]",
        value: |s| s.initial_q.map(|q| q[6]),
        range: Interval::closed(-3.1, 3.8, "rad"),
        why: "beyond the Panda's widest joint range (+-2.9 rad) no arm reaches",
    },
];

impl SceneConfig {
    /// Checks every range, and that the control rate divides the physics rate.
    pub fn validate(&self) -> Result<(), FieldError> {
        field::check(self, SCENE_BOUNDS)?;
        world_model::Rates {
            physics_hz: self.physics_hz,
            control_hz: self.control_hz,
        }
        .substeps()
        .map_err(|e| FieldError::new("scene.control_hz", Problem::Conflict(e.to_string())))?;
        Ok(())
    }
}

/// Where the surface is.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SurfaceConfig {
    /// Inclination about the world y axis (deg): 0 horizontal, 90 a vertical wall facing
    /// the arm. Range [-100, 100] deg.
    pub tilt_deg: f64,
    /// Offset along the surface normal (m). Range [-0.05, 0.05] m.
    pub shift_m: f64,
    /// Rotation during the run: amplitude of a sinusoidal tilt about the same axis (deg).
    /// Range [0, 90] deg.
    pub tilt_amplitude_deg: f64,
    /// Frequency of that rotation (Hz). Range [0, 5] Hz.
    pub tilt_frequency_hz: f64,
    /// Translation during the run: amplitude of a sinusoidal motion along the normal (m),
    /// like a person's back breathing. Range [0, 0.05] m.
    pub shift_amplitude_m: f64,
    /// Frequency of that translation (Hz). Range [0, 5] Hz.
    pub shift_frequency_hz: f64,
    /// A step of the surface along its normal (m, + outward: toward the pad), taken
    /// `shift_step_time_s` into every execution: the force loop's step response (`bench
    /// bandwidth`). Range [-0.01, 0.01] m; default 0 (none).
    pub shift_step_m: f64,
    /// When the step is taken (s after each execution's start). Range [0, 600] s.
    pub shift_step_time_s: f64,
    /// A relief the rig realises under the pad (the plate moved along its normal by the
    /// relief's height at the pad's centre; `scenario::rig::Relief`): `"none"` (default),
    /// `"ribs"` (crests `relief_height_m` high and `relief_length_m` apart across x, one on
    /// the frame's origin) or `"hill"` (a Gaussian of height `relief_height_m` and sigma
    /// `relief_length_m` on the origin). Needs `perceived = false` (the tracker follows the
    /// plate, which the relief moves): unknown to every method.
    pub relief: ReliefShape,
    /// The relief's height (m). Range [0, 0.015] m.
    pub relief_height_m: f64,
    /// The ribs' wavelength or the hill's sigma (m). Range [0.01, 0.5] m.
    pub relief_length_m: f64,
    /// Whether the controller perceives the surface (its leader frame follows the
    /// surface's frame sensors). When false, the leader frame stays where the surface was
    /// during training (`trained_tilt_deg`, shift 0), as in the paper's inclined-plane
    /// experiment, and the coupling term has to learn the difference. Default true,
    /// whether the `[surface]` table is written or not.
    pub perceived: bool,
    /// Tilt of the surface the motion was trained on (deg), used when not perceived. Range
    /// [-100, 100] deg.
    pub trained_tilt_deg: f64,
}

/// The shape of `surface.relief`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum ReliefShape {
    /// No relief.
    #[default]
    None,
    /// Ribs across x.
    Ribs,
    /// A Gaussian hill.
    Hill,
}

/// The one default of every `[surface]` field, whether the table is written, empty or
/// absent: a horizontal, still, perceived plane.
impl Default for SurfaceConfig {
    fn default() -> Self {
        SurfaceConfig {
            tilt_deg: 0.0,
            shift_m: 0.0,
            tilt_amplitude_deg: 0.0,
            tilt_frequency_hz: 0.0,
            shift_amplitude_m: 0.0,
            shift_frequency_hz: 0.0,
            shift_step_m: 0.0,
            shift_step_time_s: 0.0,
            relief: ReliefShape::None,
            relief_height_m: 0.0,
            relief_length_m: 0.1,
            perceived: true,
            trained_tilt_deg: 0.0,
        }
    }
}

/// The ranges of the `[surface]` table's fields.
pub const SURFACE_BOUNDS: &[Bound<SurfaceConfig>] = &[
    Bound {
        field: "surface.tilt_deg",
        value: |s| Some(s.tilt_deg),
        range: Interval::closed(-100.0, 100.0, "deg"),
        why: "from flat to a wall leaning over",
    },
    Bound {
        field: "surface.shift_m",
        value: |s| Some(s.shift_m),
        range: Interval::closed(-0.05, 0.05, "m"),
        why: "the rig's slide",
    },
    Bound {
        field: "surface.tilt_amplitude_deg",
        value: |s| Some(s.tilt_amplitude_deg),
        range: Interval::closed(0.0, 90.0, "deg"),
        why: "",
    },
    Bound {
        field: "surface.tilt_frequency_hz",
        value: |s| Some(s.tilt_frequency_hz),
        range: Interval::closed(0.0, 5.0, "Hz"),
        why: "the rig's servo",
    },
    Bound {
        field: "surface.shift_amplitude_m",
        value: |s| Some(s.shift_amplitude_m),
        range: Interval::closed(0.0, 0.05, "m"),
        why: "the rig's slide",
    },
    Bound {
        field: "surface.shift_frequency_hz",
        value: |s| Some(s.shift_frequency_hz),
        range: Interval::closed(0.0, 5.0, "Hz"),
        why: "the rig's servo",
    },
    Bound {
        field: "surface.shift_step_m",
        value: |s| Some(s.shift_step_m),
        range: Interval::closed(-0.01, 0.01, "m"),
        why: "a step the pad's 15 mm travel absorbs",
    },
    Bound {
        field: "surface.shift_step_time_s",
        value: |s| Some(s.shift_step_time_s),
        range: Interval::closed(0.0, 600.0, "s"),
        why: "within an execution",
    },
    Bound {
        field: "surface.relief_height_m",
        value: |s| Some(s.relief_height_m),
        range: Interval::closed(0.0, 0.015, "m"),
        why: "within the pad's 15 mm travel",
    },
    Bound {
        field: "surface.relief_length_m",
        value: |s| Some(s.relief_length_m),
        range: Interval::closed(0.01, 0.5, "m"),
        why: "from a rib to a hill wider than the plate",
    },
    Bound {
        field: "surface.trained_tilt_deg",
        value: |s| Some(s.trained_tilt_deg),
        range: Interval::closed(-100.0, 100.0, "deg"),
        why: "",
    },
];

impl SurfaceConfig {
    /// Checks every range, and that a relief is one: a shape with a height, unknown to the
    /// controller (the tracker follows the plate, which a realised relief moves, so a
    /// perceived one would be seen).
    pub fn validate(&self) -> Result<(), FieldError> {
        field::check(self, SURFACE_BOUNDS)?;
        let conflict = |f: &str, why: &str| Err(FieldError::new(f, Problem::Conflict(why.into())));
        match (self.relief, self.relief_height_m > 0.0) {
            (ReliefShape::None, true) => conflict(
                "surface.relief_height_m",
                "is set but `surface.relief` is \"none\": name the relief (\"ribs\" or \"hill\")",
            ),
            (ReliefShape::Ribs | ReliefShape::Hill, false) => conflict(
                "surface.relief_height_m",
                "must be above 0 for a relief",
            ),
            (ReliefShape::Ribs | ReliefShape::Hill, true) if self.perceived => conflict(
                "surface.perceived",
                "must be false with a relief: the rig realises it by moving the plate, which the tracker follows, so a perceived relief would be seen",
            ),
            _ => Ok(()),
        }
    }

    /// The surface as the driver runs it, in radians.
    pub fn plan(&self) -> crate::rig::SurfacePlan {
        crate::rig::SurfacePlan {
            motion: crate::rig::SurfaceMotion {
                tilt_rad: self.tilt_deg.to_radians(),
                shift_m: self.shift_m,
                tilt_amplitude_rad: self.tilt_amplitude_deg.to_radians(),
                tilt_frequency_hz: self.tilt_frequency_hz,
                shift_amplitude_m: self.shift_amplitude_m,
                shift_frequency_hz: self.shift_frequency_hz,
                shift_step_m: self.shift_step_m,
                shift_step_time_s: self.shift_step_time_s,
                relief: match self.relief {
                    ReliefShape::None => crate::rig::Relief::None,
                    ReliefShape::Ribs => crate::rig::Relief::Ribs {
                        height_m: self.relief_height_m,
                        wavelength_m: self.relief_length_m,
                    },
                    ReliefShape::Hill => crate::rig::Relief::Hill {
                        height_m: self.relief_height_m,
                        sigma_m: self.relief_length_m,
                    },
                },
            },
            perceived: self.perceived,
            trained_tilt_rad: self.trained_tilt_deg.to_radians(),
        }
    }
}

/// Cartesian impedance gains (see `controllers::ImpedanceGains`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ImpedanceConfig {
    /// N/m. Range (0, 10000] N/m.
    pub translational_stiffness: f64,
    /// N m/rad. Range (0, 1000] N m/rad.
    pub rotational_stiffness: f64,
    /// 1 = critical. Range [0, 5].
    pub damping_ratio: f64,
    /// N m/rad. Range [0, 1000] N m/rad.
    pub nullspace_stiffness: f64,
    /// N m s/rad. Range [0, 100] N m s/rad.
    pub nullspace_damping: f64,
}

impl Default for ImpedanceConfig {
    fn default() -> Self {
        let g = controllers::ImpedanceGains::default();
        ImpedanceConfig {
            translational_stiffness: g.translational_stiffness,
            rotational_stiffness: g.rotational_stiffness,
            damping_ratio: g.damping_ratio,
            nullspace_stiffness: g.nullspace_stiffness,
            nullspace_damping: g.nullspace_damping,
        }
    }
}

impl ImpedanceConfig {
    /// As controller gains.
    pub fn gains(&self) -> controllers::ImpedanceGains {
        controllers::ImpedanceGains {
            translational_stiffness: self.translational_stiffness,
            rotational_stiffness: self.rotational_stiffness,
            damping_ratio: self.damping_ratio,
            nullspace_stiffness: self.nullspace_stiffness,
            nullspace_damping: self.nullspace_damping,
        }
    }
}

/// The ranges of the `[impedance]` table's fields.
pub const IMPEDANCE_BOUNDS: &[Bound<ImpedanceConfig>] = &[
    Bound {
        field: "impedance.translational_stiffness",
        value: |i| Some(i.translational_stiffness),
        range: Interval::above(0.0, 10_000.0, "N/m"),
        why: "what a Panda's joint torques hold",
    },
    Bound {
        field: "impedance.rotational_stiffness",
        value: |i| Some(i.rotational_stiffness),
        range: Interval::above(0.0, 1000.0, "N m/rad"),
        why: "what a Panda's joint torques hold",
    },
    Bound {
        field: "impedance.damping_ratio",
        value: |i| Some(i.damping_ratio),
        range: Interval::closed(0.0, 5.0, ""),
        why: "1 is critical",
    },
    Bound {
        field: "impedance.nullspace_stiffness",
        value: |i| Some(i.nullspace_stiffness),
        range: Interval::closed(0.0, 1000.0, "N m/rad"),
        why: "",
    },
    Bound {
        field: "impedance.nullspace_damping",
        value: |i| Some(i.nullspace_damping),
        range: Interval::closed(0.0, 100.0, "N m s/rad"),
        why: "",
    },
];

/// Wrist force processing.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct WristConfig {
    /// Low-pass cutoff of the normal force the controller uses (Hz); 0 = no filter. Range
    /// [0, 10000] Hz.
    pub lowpass_hz: f64,
}

/// The ranges of the `[wrist]` table's fields.
pub const WRIST_BOUNDS: &[Bound<WristConfig>] = &[Bound {
    field: "wrist.lowpass_hz",
    value: |w| Some(w.lowpass_hz),
    range: Interval::closed(0.0, 10_000.0, "Hz"),
    why: "0: no filter",
}];

impl Default for WristConfig {
    fn default() -> Self {
        WristConfig { lowpass_hz: 50.0 }
    }
}
