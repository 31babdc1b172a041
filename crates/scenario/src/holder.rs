//! `[holder]`: the two-arm task. A second arm of the same robot file holds the board
//! (`models/bimanual_scene.xml`) and moves it along the leader's demonstrated motion under
//! its own Cartesian impedance, so the wiping force pushes it off its plan and the board
//! yields under the pad. The wiping arm knows the board's pose through the holding arm's
//! joint encoders and forward kinematics, with a stated error in the calibration between
//! the two arms' bases, or through the tracker (the on-the-fly form); and the CC-DMP's
//! leader runs the leader's demonstrated DMP (eq. 3 with its forcing term) or the
//! zero-forcing virtual leader.

use std::f64::consts::TAU;

use controllers::field::{self, Bound, FieldError, Interval, Problem};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::rng::Rng;

/// Where the wiping arm's knowledge of the board comes from.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum BoardPoseSource {
    /// The holding arm's joint encoders through its forward kinematics, carried into the
    /// wiping arm's frame by the calibrated transform between the two bases (with its
    /// error).
    #[default]
    Encoders,
    /// The tracker, with its noise, latency and occlusions (as every other scenario's
    /// surface).
    Tracker,
}

/// The `[holder]` table.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct HolderConfig {
    /// The sway of the leader's demonstrated motion: the board's tilt about the world y
    /// axis through its frame's origin (deg). Default 8. Range [0, 20] deg.
    pub sway_amplitude_deg: f64,
    /// Its frequency (Hz). Default 0.1. Range [0, 1] Hz.
    pub sway_frequency_hz: f64,
    /// The shift of the demonstrated motion: the board carried along the world y axis by a
    /// minimum-jerk move (m). Default 0.04. Range [-0.08, 0.08] m.
    pub shift_m: f64,
    /// When the shift starts (s after each execution's start). Default 3. Range [0, 600] s.
    pub shift_start_s: f64,
    /// How long it takes (s). Default 6. Range [0.05, 600] s.
    pub shift_duration_s: f64,
    /// The holding arm's translational stiffness toward its plan (N/m), the same on every
    /// axis: a 5 N push moves the board 2.5 mm at the default. Default 2000 (a Franka's
    /// Cartesian impedance examples use 200-3000). Range [200, 10000] N/m.
    pub stiffness_n_per_m: f64,
    /// Its rotational stiffness (N m/rad). Default 150. Range [10, 1000] N m/rad.
    pub rotational_stiffness_nm_per_rad: f64,
    /// Its translational damping (N s/m): about critical for the arm's 2-3 kg of
    /// Cartesian inertia at the hand with the board. Default 120. Range [10, 1000] N s/m.
    pub damping_n_s_per_m: f64,
    /// Its rotational damping (N m s/rad). Default 6. Range [0.5, 100] N m s/rad.
    pub rotational_damping_nm_s_per_rad: f64,
    /// The error of the calibrated transform between the two arms' bases, as the wiping arm
    /// believes it: a translation of this length (mm), in a direction drawn from the
    /// world's seed (in the nominal world, along (1, 1, 1)/√3). Default 2, a hand-eye
    /// calibration's typical error. The rotation part below turns about the wiping arm's
    /// base, so at the board (0.78 m from it) 0.3° adds about 4 mm. Range [0, 20] mm.
    pub base_calibration_error_mm: f64,
    /// The rotation part of that error (deg), about an axis drawn the same way. Default 0.3.
    /// Range [0, 5] deg.
    pub base_calibration_error_deg: f64,
    /// Where the wiping arm's knowledge of the board comes from: `"encoders"` (default)
    /// or `"tracker"`.
    pub board_pose_from: BoardPoseSource,
    /// Whether a CC-DMP's leader runs the leader's demonstrated DMP (eq. 3 with its
    /// forcing term, corrected toward the board's pose as known) or the zero-forcing
    /// virtual leader (the on-the-fly form). Default true; methods without a leader
    /// frame ignore it.
    pub leader_dmp: bool,
}

impl Default for HolderConfig {
    fn default() -> Self {
        HolderConfig {
            sway_amplitude_deg: 8.0,
            sway_frequency_hz: 0.1,
            shift_m: 0.04,
            shift_start_s: 3.0,
            shift_duration_s: 6.0,
            stiffness_n_per_m: 2000.0,
            rotational_stiffness_nm_per_rad: 150.0,
            damping_n_s_per_m: 120.0,
            rotational_damping_nm_s_per_rad: 6.0,
            base_calibration_error_mm: 2.0,
            base_calibration_error_deg: 0.3,
            board_pose_from: BoardPoseSource::Encoders,
            leader_dmp: true,
        }
    }
}

/// The ranges of the `[holder]` table's fields.
pub const HOLDER_BOUNDS: &[Bound<HolderConfig>] = &[
    Bound {
        field: "holder.sway_amplitude_deg",
        value: |h| Some(h.sway_amplitude_deg),
        range: Interval::closed(0.0, 20.0, "deg"),
        why: "within the wiping arm's reach of the tilted board",
    },
    Bound {
        field: "holder.sway_frequency_hz",
        value: |h| Some(h.sway_frequency_hz),
        range: Interval::closed(0.0, 1.0, "Hz"),
        why: "a person's or an arm's slow sway",
    },
    Bound {
        field: "holder.shift_m",
        value: |h| Some(h.shift_m),
        range: Interval::closed(-0.08, 0.08, "m"),
        why: "within both arms' reach",
    },
    Bound {
        field: "holder.shift_start_s",
        value: |h| Some(h.shift_start_s),
        range: Interval::closed(0.0, 600.0, "s"),
        why: "within an execution",
    },
    Bound {
        field: "holder.shift_duration_s",
        value: |h| Some(h.shift_duration_s),
        range: Interval::closed(0.05, 600.0, "s"),
        why: "from a sudden move (the holding arm moves as fast as its impedance lets it) to a slow one",
    },
    Bound {
        field: "holder.stiffness_n_per_m",
        value: |h| Some(h.stiffness_n_per_m),
        range: Interval::closed(200.0, 10000.0, "N/m"),
        why: "a Cartesian impedance stable at 1 kHz",
    },
    Bound {
        field: "holder.rotational_stiffness_nm_per_rad",
        value: |h| Some(h.rotational_stiffness_nm_per_rad),
        range: Interval::closed(10.0, 1000.0, "N m/rad"),
        why: "a Cartesian impedance stable at 1 kHz",
    },
    Bound {
        field: "holder.damping_n_s_per_m",
        value: |h| Some(h.damping_n_s_per_m),
        range: Interval::closed(10.0, 1000.0, "N s/m"),
        why: "",
    },
    Bound {
        field: "holder.rotational_damping_nm_s_per_rad",
        value: |h| Some(h.rotational_damping_nm_s_per_rad),
        range: Interval::closed(0.5, 100.0, "N m s/rad"),
        why: "",
    },
    Bound {
        field: "holder.base_calibration_error_mm",
        value: |h| Some(h.base_calibration_error_mm),
        range: Interval::closed(0.0, 20.0, "mm"),
        why: "from a perfect calibration to a poor one",
    },
    Bound {
        field: "holder.base_calibration_error_deg",
        value: |h| Some(h.base_calibration_error_deg),
        range: Interval::closed(0.0, 5.0, "deg"),
        why: "from a perfect calibration to a poor one",
    },
];

/// Stream offset of the calibration error's directions from the world's seed (a stream of
/// its own: no draw of the standard world moves).
const HOLDER_STREAM: u64 = 0x3017_b1a4_0a12_0002;

/// The gap between the leader's demonstrated samples (s): 100 Hz.
pub const DEMONSTRATION_STEP_S: f64 = 0.01;

/// Basis functions of the leader's DMP per second of its movement (the sway's slowest
/// cycle of 1 s needs about 5).
pub const BASIS_PER_S: f64 = 5.0;

/// Basis functions per duration of the shift: a shift shorter than the movement's other
/// detail (a sudden move of the hand) gets 4 of them over its own duration.
pub const BASIS_PER_SHIFT: f64 = 4.0;

/// The most basis functions of the leader's DMP (its regression over the demonstration's
/// samples stays a fraction of a second): a sudden shift in a long execution is smoothed
/// to fit.
pub const MAX_BASIS: usize = 400;

/// The two-arm task as the driver runs it, in plain units.
#[derive(Debug, Clone, PartialEq)]
pub struct HolderPlan {
    /// The table.
    pub config: HolderConfig,
    /// The wiping arm's belief of the holding arm's base, relative to the truth: the
    /// board as known = `calibration_error` × the board from the encoders.
    pub calibration_error: Isometry3<f64>,
}

impl HolderConfig {
    /// Checks every range.
    pub fn validate(&self) -> Result<(), FieldError> {
        field::check(self, HOLDER_BOUNDS)
    }

    /// The plan of the world with `seed` (`None`: the nominal world).
    pub fn plan(&self, seed: Option<u64>) -> HolderPlan {
        let (direction, axis) = match seed {
            None => {
                let d = Vector3::new(1.0, 1.0, 1.0).normalize();
                (d, d)
            }
            Some(seed) => {
                let mut rng = Rng::seeded(seed ^ HOLDER_STREAM);
                let mut unit = || loop {
                    let v = Vector3::new(
                        rng.within([-1.0, 1.0]),
                        rng.within([-1.0, 1.0]),
                        rng.within([-1.0, 1.0]),
                    );
                    let n = v.norm();
                    if n > 0.1 && n <= 1.0 {
                        break v / n;
                    }
                };
                (unit(), unit())
            }
        };
        HolderPlan {
            config: self.clone(),
            calibration_error: Isometry3::from_parts(
                Translation3::from(direction * self.base_calibration_error_mm * 1e-3),
                UnitQuaternion::from_axis_angle(
                    &Unit::new_normalize(axis),
                    self.base_calibration_error_deg.to_radians(),
                ),
            ),
        }
    }
}

impl HolderPlan {
    /// The leader's demonstrated motion: the board's pose `t` s into an execution, from its
    /// pose at home `home` (the sway about the world y axis through the board's frame, the
    /// shift along the world y axis).
    pub fn demonstrated(&self, home: &Isometry3<f64>, t: f64) -> Isometry3<f64> {
        let c = &self.config;
        let s = ((t - c.shift_start_s) / c.shift_duration_s).clamp(0.0, 1.0);
        let shift = c.shift_m * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        let sway = c.sway_amplitude_deg.to_radians() * (TAU * c.sway_frequency_hz * t).sin();
        Isometry3::from_parts(
            Translation3::from(home.translation.vector + Vector3::new(0.0, shift, 0.0)),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), sway) * home.rotation,
        )
    }

    /// The demonstration's samples over `duration_s` (every [`DEMONSTRATION_STEP_S`]), each
    /// pose premultiplied by `frame` (the identity for the holding arm's own plan, the
    /// calibration error for the wiping arm's copy), and the basis count for its DMP.
    pub fn samples(
        &self,
        home: &Isometry3<f64>,
        duration_s: f64,
        frame: &Isometry3<f64>,
    ) -> (Vec<f64>, Vec<Isometry3<f64>>, usize) {
        let n = (duration_s / DEMONSTRATION_STEP_S).ceil().max(2.0) as usize;
        let times: Vec<f64> = (0..=n).map(|k| k as f64 * DEMONSTRATION_STEP_S).collect();
        let poses = times
            .iter()
            .map(|&t| frame * self.demonstrated(home, t))
            .collect();
        let per_shift = BASIS_PER_SHIFT * duration_s / self.config.shift_duration_s;
        let basis = (BASIS_PER_S * duration_s)
            .max(per_shift)
            .ceil()
            .clamp(10.0, MAX_BASIS as f64) as usize;
        (times, poses, basis)
    }
}

/// A scenario with `[holder]` needs the two-arm scene, and no rig motion (the holding arm
/// moves the board): the conflict's field and reason.
pub fn conflicting_rig(surface: &crate::SurfaceConfig) -> Option<FieldError> {
    let d = crate::SurfaceConfig::default();
    let moved = [
        ("surface.tilt_deg", surface.tilt_deg != d.tilt_deg),
        ("surface.shift_m", surface.shift_m != d.shift_m),
        (
            "surface.tilt_amplitude_deg",
            surface.tilt_amplitude_deg != d.tilt_amplitude_deg,
        ),
        (
            "surface.shift_amplitude_m",
            surface.shift_amplitude_m != d.shift_amplitude_m,
        ),
        (
            "surface.shift_step_m",
            surface.shift_step_m != d.shift_step_m,
        ),
        ("surface.relief", surface.relief != d.relief),
        ("surface.perceived", surface.perceived != d.perceived),
    ];
    moved.iter().find(|(_, m)| *m).map(|(f, _)| {
        FieldError::new(
            *f,
            Problem::Conflict(
                "must keep its default with a [holder] table: the holding arm moves the board (there is no rig)".into(),
            ),
        )
    })
}
