//! The PI force loop of the two baselines that press by a depth (`impedance_pi`,
//! `world_dmp_force`): the depth of the impedance target below the surface they believe in,
//! from the error of the filtered normal force.
//!
//! The loop is the textbook one (Villani and De Schutter 2016, Sec. 9.4-9.5; Åström and
//! Hägglund, "Advanced PID Control", 2006, Sec. 3.5 for the anti-windup): `d = I + k_p e`,
//! `dI/dt = k_i e` with a rate limit on `I`, the output saturated and the integral clamped
//! to the same range.
//! What it shares with the CC-DMP methods is the touch-down: a *ceiling* on the whole
//! commanded depth, its proportional part included, starts at the depth where the approach
//! ended (the hover height) and comes down toward and into the surface at the press rate
//! (the touch-down speed in the touch-down period, as the CC-DMP methods' pattern comes
//! down from the hover height; the loop's own limit after it, so the first period starts
//! without a step). The integral moves no faster than the same rate, so it never passes
//! the ceiling: before contact both come down together and the depth is the ceiling; once
//! the force reaches its target the proportional term pulls back below it at once. The
//! loop is free below the ceiling. A ceiling rather than a limit on each tick's step: the
//! proportional term carries the force sensor's noise (12 mm/N times 0.05 N is 0.6 mm a
//! tick), and a step limit that presses slower than it retreats turns that noise into a
//! net retreat.
//!
//! Before issue 30's repair only the integral was limited: at the approach's end the
//! proportional term stepped the depth by `k_p e` (60 mm at `impedance_pi`'s tuned 0.012
//! m/N and 5 N of error), and the pad struck the surface at the arm's speed.

/// How fast the depth may move (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthRates {
    /// The fastest the integral moves away from the surface (m/s).
    pub retreat: f64,
    /// The fastest the integral and the ceiling move into it (m/s).
    pub press: f64,
}

/// The PI loop's state: its integral and the ceiling on its output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiDepth {
    /// The integral depth I (m; negative above the surface).
    pub integral: f64,
    /// The deepest the commanded depth may be this tick (m; negative above the surface).
    pub ceiling: f64,
}

impl PiDepth {
    /// At rest at `depth` (m): the integral holds it with no error, the ceiling there.
    pub fn at(depth: f64) -> PiDepth {
        PiDepth {
            integral: depth,
            ceiling: depth,
        }
    }

    /// The depth (m) for the force error `error` (N; target minus filtered force) with
    /// gains `(kp, ki)` (m/N, m/(N s)) and `rates`, saturated at `above` above the surface
    /// and at the ceiling or `below` below it, the shallower (m; infinite for none). The
    /// integral is held in the same range (integrator clamping: it cannot wind up past what
    /// the output may reach), so before contact it comes down with the ceiling.
    pub fn step(
        &mut self,
        error: f64,
        (kp, ki): (f64, f64),
        rates: DepthRates,
        (above, below): (f64, f64),
        dt: f64,
    ) -> f64 {
        self.ceiling = (self.ceiling + rates.press * dt).min(below);
        let deepest = self.ceiling.max(-above);
        let rate = (ki * error).clamp(-rates.retreat, rates.press);
        self.integral = (self.integral + rate * dt).clamp(-above, deepest);
        (self.integral + kp * error).clamp(-above, deepest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const TOUCHDOWN: DepthRates = DepthRates {
        retreat: 0.15,
        press: 0.02,
    };
    const AFTER: DepthRates = DepthRates {
        retreat: 0.15,
        press: 0.15,
    };

    /// The anti-windup: with the output saturated, a persisting error leaves the integral
    /// at the saturation, not beyond it, so one tick of the opposite error takes the output
    /// off its limit by kp e (1 cm) at once.
    #[test]
    fn the_integral_does_not_wind_up() {
        let mut pi = PiDepth::at(0.0);
        let gains = (1e-3, 0.1);
        for _ in 0..100_000 {
            assert!(pi.step(10.0, gains, AFTER, (0.025, 0.03), 0.001) <= 0.03);
        }
        assert_relative_eq!(pi.integral, 0.03, epsilon = 1e-12);
        let back = pi.step(-10.0, gains, AFTER, (0.025, 0.03), 0.001);
        assert!(back < 0.03 - 0.99e-2, "{back}");
    }

    /// In the touch-down period the whole depth, not only the integral, presses no faster
    /// than the touch-down speed: from the hover height with the full 5 N of error and a
    /// proportional step of 60 mm (`impedance_pi`'s tuned kp), the depth after k ticks is
    /// the hover height plus 0.02 m/s x k ms, where the pre-repair loop stepped the
    /// saturation's 30 mm at once; the integral has come down with it.
    #[test]
    fn the_touch_down_limits_the_proportional_step() {
        let mut pi = PiDepth::at(-0.025);
        let gains = (0.012, 0.05);
        for k in 1..=1000 {
            let d = pi.step(5.0, gains, TOUCHDOWN, (0.025, 0.03), 0.001);
            assert_relative_eq!(d, -0.025 + 0.02 * 0.001 * k as f64, epsilon = 1e-12);
        }
        assert_relative_eq!(pi.integral, -0.005, epsilon = 1e-12);
    }

    /// The sensor's noise on the proportional term does not make the loop retreat: with
    /// the error alternating 5 +- 0.5 N (6 mm a tick at kp) the depth still comes down at
    /// the touch-down speed. A limit on each tick's step (0.02 mm in, 0.15 mm out) would
    /// have moved it up by the retreats the noise causes.
    #[test]
    fn noise_does_not_lift_the_touch_down() {
        let mut pi = PiDepth::at(-0.025);
        let gains = (0.012, 0.05);
        let mut d = 0.0;
        for k in 0..1000 {
            let noise = if k % 2 == 0 { 0.5 } else { -0.5 };
            d = pi.step(5.0 + noise, gains, TOUCHDOWN, (0.025, 0.03), 0.001);
        }
        assert_relative_eq!(d, -0.005, epsilon = 1e-12);
    }

    /// At the force's target the ceiling no longer binds: the proportional term pulls back
    /// below it at once (`I + kp e` with e negative), and the integral goes on from where
    /// the ceiling brought it, not from the hover height.
    #[test]
    fn at_the_target_the_loop_pulls_back_below_the_ceiling() {
        let mut pi = PiDepth::at(-0.025);
        let gains = (0.012, 0.05);
        for _ in 0..1250 {
            pi.step(5.0, gains, TOUCHDOWN, (0.025, 0.03), 0.001);
        }
        assert_relative_eq!(pi.integral, 0.0, epsilon = 1e-12);
        let d = pi.step(-1.0, gains, TOUCHDOWN, (0.025, 0.03), 0.001);
        assert_relative_eq!(d, -0.05 * 0.001 - 0.012, epsilon = 1e-12);
    }

    /// With no limit binding (the ceiling long lifted), the loop is the position-form PI:
    /// `I + kp e` with `I` the integral of `ki e`.
    #[test]
    fn unlimited_it_is_the_textbook_pi() {
        let mut pi = PiDepth {
            integral: 0.0,
            ceiling: f64::INFINITY,
        };
        let gains = (0.01, 0.2);
        let errors = [0.3, -0.2, 0.1, 0.4, -0.5];
        let mut integral = 0.0;
        for e in errors {
            integral += 0.2 * e * 0.001;
            let d = pi.step(e, gains, AFTER, (f64::INFINITY, f64::INFINITY), 0.001);
            assert_relative_eq!(d, integral + 0.01 * e, epsilon = 1e-15);
        }
    }
}
