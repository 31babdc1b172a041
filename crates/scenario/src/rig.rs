//! The surface rig as the driver moves it: its placement and its sinusoidal tilt and shift,
//! in plain units (rad, m, Hz), free of the scenario file's schema.

use std::f64::consts::TAU;

/// The rig's motion: a sinusoidal tilt about the world y axis and a sinusoidal shift along
/// the surface normal, about a fixed placement, and a step of the shift (the loop's step
/// response: `bench bandwidth`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SurfaceMotion {
    /// Mean inclination about the world y axis (rad).
    pub tilt_rad: f64,
    /// Mean offset along the surface normal (m).
    pub shift_m: f64,
    /// Amplitude of the tilt's sine (rad).
    pub tilt_amplitude_rad: f64,
    /// Frequency of the tilt's sine (Hz).
    pub tilt_frequency_hz: f64,
    /// Amplitude of the shift's sine (m).
    pub shift_amplitude_m: f64,
    /// Frequency of the shift's sine (Hz).
    pub shift_frequency_hz: f64,
    /// A step of the shift along the normal (m, + outward: toward the pad), taken at
    /// `shift_step_time_s` into every execution; 0: none.
    pub shift_step_m: f64,
    /// When the step is taken (s after the execution's start).
    pub shift_step_time_s: f64,
    /// A relief the rig realises under the pad: the plane moved along its normal by the
    /// relief's height at the pad's centre ([`Relief`]).
    pub relief: Relief,
}

/// A relief of the surface realised by the rig, as a shaker table would: the flat plate is
/// moved along its normal by the relief's height h(x, y) at the pad's centre (x, y in the
/// surface frame), so the pad meets exactly the height change a relief of that shape would
/// give under its centre, on a plane's clean contact. What it leaves out, stated: the
/// relief's slope (the plate stays parallel; the ribs' steepest is atan(π H / λ): 7° on
/// `wipe_ribs_unknown`, 27° on `wipe_ribs_fast_unknown`), and the pad's footprint (a disc
/// 6 cm across bridges a trough narrower than itself; here the centre's height is the
/// pad's). Why not a MuJoCo height field: a disc on one meets more than MuJoCo's 50
/// contacts per geom pair and the contact force spikes (a *flat* height field wiped at
/// 0.5 s: 2.5-3.0 N RMS and 26-33 N peaks against the box plane's 1.2 N and 7.5 N;
/// `docs/scenarios.md#reliefs`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Relief {
    /// No relief: the plate follows the motion alone.
    #[default]
    None,
    /// Ribs across the frame's x axis: h = H (1 + cos(2π x / λ)) / 2, crests H high, one on
    /// the frame's origin, troughs on the believed plane.
    Ribs {
        /// H: crest height (m).
        height_m: f64,
        /// λ: crest to crest (m).
        wavelength_m: f64,
    },
    /// A Gaussian hill on the frame's origin: h = H exp(-(x² + y²) / (2 σ²)).
    Hill {
        /// H: its height (m).
        height_m: f64,
        /// σ: its width (m).
        sigma_m: f64,
    },
}

impl Relief {
    /// The relief's height at (x, y) of the surface frame (m).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        match *self {
            Relief::None => 0.0,
            Relief::Ribs {
                height_m,
                wavelength_m,
            } => 0.5 * height_m * (1.0 + (TAU * x / wavelength_m).cos()),
            Relief::Hill { height_m, sigma_m } => {
                height_m * (-(x * x + y * y) / (2.0 * sigma_m * sigma_m)).exp()
            }
        }
    }
}

/// Where each sine starts (rad): an execution of a randomised world meets the motion at a
/// phase of its own ([`crate::randomize::World::motion_phase`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotionPhase {
    /// The tilt's phase at the execution's start (rad).
    pub tilt_rad: f64,
    /// The shift's phase at the execution's start (rad).
    pub shift_rad: f64,
}

/// The rig's pose and rates at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceState {
    /// Inclination (rad).
    pub tilt_rad: f64,
    /// Offset along the normal (m).
    pub shift_m: f64,
    /// Rate of the inclination (rad/s).
    pub tilt_rate_rad_s: f64,
    /// Rate of the offset (m/s).
    pub shift_rate_m_s: f64,
}

impl SurfaceMotion {
    /// The rig at `t` s into an execution that started at `phase`.
    pub fn at(&self, t: f64, phase: MotionPhase) -> SurfaceState {
        let (wt, ws) = (TAU * self.tilt_frequency_hz, TAU * self.shift_frequency_hz);
        let a = self.tilt_amplitude_rad;
        let step = if t >= self.shift_step_time_s {
            self.shift_step_m
        } else {
            0.0
        };
        SurfaceState {
            tilt_rad: self.tilt_rad + a * (wt * t + phase.tilt_rad).sin(),
            shift_m: self.shift_m
                + self.shift_amplitude_m * (ws * t + phase.shift_rad).sin()
                + step,
            tilt_rate_rad_s: a * wt * (wt * t + phase.tilt_rad).cos(),
            shift_rate_m_s: self.shift_amplitude_m * ws * (ws * t + phase.shift_rad).cos(),
        }
    }

    /// Whether the rig moves during a run.
    pub fn moves(&self) -> bool {
        (self.tilt_amplitude_rad != 0.0 && self.tilt_frequency_hz != 0.0)
            || (self.shift_amplitude_m != 0.0 && self.shift_frequency_hz != 0.0)
            || self.shift_step_m != 0.0
            || self.relief != Relief::None
    }
}

/// The surface as the driver runs it: its motion, and what the controller knows of it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SurfacePlan {
    /// How the rig moves.
    pub motion: SurfaceMotion,
    /// Whether the controller perceives the surface (its leader frame follows the tracker).
    /// When not, the controller believes it where the motion was trained.
    pub perceived: bool,
    /// Inclination of the surface the motion was trained on (rad), shift 0.
    pub trained_tilt_rad: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rates are the derivatives of the pose (a central difference, to 1e-6 of the
    /// amplitude's rate), and a still rig does not move.
    #[test]
    fn the_rates_are_the_poses_derivatives() {
        let m = SurfaceMotion {
            tilt_rad: 0.2,
            shift_m: 0.01,
            tilt_amplitude_rad: 0.3,
            tilt_frequency_hz: 0.7,
            shift_amplitude_m: 0.02,
            shift_frequency_hz: 1.3,
            ..SurfaceMotion::default()
        };
        let phase = MotionPhase {
            tilt_rad: 1.0,
            shift_rad: -2.0,
        };
        let h = 1e-6;
        for t in [0.0, 0.37, 2.5] {
            let (a, b, c) = (m.at(t - h, phase), m.at(t, phase), m.at(t + h, phase));
            assert!(((c.tilt_rad - a.tilt_rad) / (2.0 * h) - b.tilt_rate_rad_s).abs() < 1e-6);
            assert!(((c.shift_m - a.shift_m) / (2.0 * h) - b.shift_rate_m_s).abs() < 1e-7);
        }
        assert!(m.moves());
        let still = SurfaceMotion {
            tilt_frequency_hz: 0.0,
            shift_amplitude_m: 0.0,
            ..m
        };
        assert!(!still.moves());
        let still = SurfaceMotion {
            tilt_amplitude_rad: 0.0,
            ..still
        };
        assert_eq!(still.at(3.0, phase).tilt_rad, 0.2);
        assert_eq!(still.at(3.0, phase).shift_m, 0.01);
    }

    /// The ribs' crests are H high and λ apart with troughs at 0; the hill is H on its
    /// centre and H e^{-1/2} at σ; no relief is flat.
    #[test]
    fn the_reliefs_have_their_stated_shapes() {
        let ribs = Relief::Ribs {
            height_m: 0.004,
            wavelength_m: 0.1,
        };
        assert_eq!(ribs.height(0.0, 0.3), 0.004);
        assert!((ribs.height(0.1, -0.2) - 0.004).abs() < 1e-15);
        assert!(ribs.height(0.05, 0.0).abs() < 1e-15);
        assert!((ribs.height(0.025, 0.0) - 0.002).abs() < 1e-15);
        let hill = Relief::Hill {
            height_m: 0.012,
            sigma_m: 0.025,
        };
        assert_eq!(hill.height(0.0, 0.0), 0.012);
        assert!((hill.height(0.0, 0.025) - 0.012 * (-0.5f64).exp()).abs() < 1e-15);
        assert_eq!(Relief::None.height(0.1, 0.1), 0.0);
        let m = SurfaceMotion {
            relief: ribs,
            ..SurfaceMotion::default()
        };
        assert!(m.moves());
    }

    /// A step adds its height from its time on, in every execution (time is the
    /// execution's), and only the height: a still rig with a step moves.
    #[test]
    fn a_step_adds_its_height_from_its_time_on() {
        let m = SurfaceMotion {
            shift_m: 0.01,
            shift_step_m: 0.002,
            shift_step_time_s: 3.0,
            ..SurfaceMotion::default()
        };
        let phase = MotionPhase::default();
        assert!(m.moves());
        assert_eq!(m.at(2.999, phase).shift_m, 0.01);
        assert_eq!(m.at(3.0, phase).shift_m, 0.012);
        assert_eq!(m.at(40.0, phase).shift_m, 0.012);
        assert_eq!(m.at(40.0, phase).shift_rate_m_s, 0.0);
        assert_eq!(m.at(40.0, phase).tilt_rad, 0.0);
    }
}
