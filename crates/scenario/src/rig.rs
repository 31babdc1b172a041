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
