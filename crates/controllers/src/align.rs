//! The pad's orientation following the surface it touches, from the wrist torque.
//!
//! A flat pad pressed on a surface that is not parallel to it touches near its rim: the
//! contact force `F n` acts at a point `r` off the face centre, and the wrist reads the
//! moment `r x F n` about the tool-centre point (recovered by
//! [`WristCompensation::external_torque_at_tcp`](crate::WristCompensation::external_torque_at_tcp)).
//! Turning the pad about that moment lifts the side in contact, as a free gimbal would, until
//! the pressure is centred and the moment vanishes: an orientation admittance
//! `omega = k (T - (T . a) a) / F_g`, with `a` the pad's axis and `F_g` the target force, so
//! `k` is in rad/s per metre of contact offset. The correction is a rotation in the
//! surface (leader) frame, so it rides along when the surface moves, and it is bounded.
//! It runs only in contact (filtered force above half the target); nothing about the surface
//! is known beforehand.

use nalgebra::{UnitQuaternion, Vector3};

/// Gains of the pad alignment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignmentGains {
    /// Turn rate per metre of contact offset (rad/(s m)); 0 switches it off. Typical 2-20:
    /// at 5 a contact at the 3 cm rim turns the pad at 0.15 rad/s. Above about 40 the loop
    /// through the contact and the arm's dynamics oscillates (measured on `wipe_flat`).
    pub gain: f64,
    /// The largest correction (rad). Typical 0.3-0.6.
    pub limit: f64,
    /// The largest turn rate (rad/s).
    pub max_rate: f64,
    /// Cutoff of the first-order low-pass on the sensed moment (Hz): the wrist also reads
    /// the tool's inertia, and the arm's vibrations must not drive the pad. Typical 2-10.
    pub moment_cutoff_hz: f64,
}

/// The running correction of one execution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadAlignment {
    gains: AlignmentGains,
    /// The rotation applied to the pad, integrated from the moment (surface frame).
    correction: UnitQuaternion<f64>,
    /// The low-passed moment about the tool-centre point (world, N m).
    moment: Vector3<f64>,
    /// Sum of the correction's rotation vectors over the ticks in contact, and their count:
    /// the execution's mean correction.
    sum: Vector3<f64>,
    count: usize,
}

impl PadAlignment {
    /// No correction yet.
    pub fn new(gains: AlignmentGains) -> PadAlignment {
        PadAlignment::starting_at(gains, UnitQuaternion::identity())
    }

    /// Starting from `correction` (what an earlier execution settled on, see
    /// [`PadAlignment::mean_correction`]).
    pub fn starting_at(gains: AlignmentGains, correction: UnitQuaternion<f64>) -> PadAlignment {
        PadAlignment {
            gains,
            correction,
            moment: Vector3::zeros(),
            sum: Vector3::zeros(),
            count: 0,
        }
    }

    /// The mean correction over the ticks in contact so far (identity before any).
    pub fn mean_correction(&self) -> UnitQuaternion<f64> {
        if self.count == 0 {
            UnitQuaternion::identity()
        } else {
            UnitQuaternion::from_scaled_axis(self.sum / self.count as f64)
        }
    }

    /// The correction in the surface frame: the pad's orientation is
    /// `R_surface * correction * R_relative`.
    pub fn correction(&self) -> &UnitQuaternion<f64> {
        &self.correction
    }

    /// One control tick from the robot's own readings: the moment about the tool-centre
    /// point from the wrist (through `compensation`) and the pad's axis from the encoders;
    /// see [`PadAlignment::update`].
    pub fn track(
        &mut self,
        compensation: &crate::WristCompensation,
        obs: &crate::Observation,
        frame: &UnitQuaternion<f64>,
        forces: (f64, f64),
        dt: f64,
    ) -> Vector3<f64> {
        let moment = compensation.external_torque_at_tcp(
            &obs.wrist_force,
            &obs.wrist_torque,
            &obs.wrist_frame,
        );
        self.update(
            &moment,
            &(obs.tcp.rotation * Vector3::z()),
            frame,
            forces,
            dt,
        )
    }

    /// One control tick: `moment` about the tool-centre point (world, N m), the pad's axis
    /// `pad_axis` (world, unit), the surface frame's rotation, the filtered normal force
    /// and the target (N). Returns the turn rate applied (world, rad/s). Allocates nothing.
    pub fn update(
        &mut self,
        moment: &Vector3<f64>,
        pad_axis: &Vector3<f64>,
        frame: &UnitQuaternion<f64>,
        (force, target): (f64, f64),
        dt: f64,
    ) -> Vector3<f64> {
        let g = &self.gains;
        let alpha = crate::LowPass::alpha(g.moment_cutoff_hz, dt);
        self.moment += (moment - self.moment) * alpha;
        if g.gain <= 0.0 || force < 0.5 * target || target <= 0.0 {
            return Vector3::zeros();
        }
        self.sum += self.correction.scaled_axis();
        self.count += 1;
        let tangential = self.moment - pad_axis * pad_axis.dot(&self.moment);
        let mut rate = tangential * (g.gain / target);
        let n = rate.norm();
        if n > g.max_rate {
            rate *= g.max_rate / n;
        }
        let local = frame.inverse() * rate;
        let next = UnitQuaternion::from_scaled_axis(local * dt) * self.correction;
        if next.angle() <= g.limit {
            self.correction = next;
            rate
        } else {
            Vector3::zeros()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat pad on a plane tilted by `tilt` about y, pressed by 5 N: a rigid contact at
    /// the rim on the lower side of the pad's face (relative to the plane), so the moment is
    /// `r x F n` (its size constant until the face is parallel). Turning along the moment
    /// must bring the pad's axis onto the plane's normal and keep it there: over the last
    /// 0.5 s of 3 s, within the chatter of a bang-bang moment through the 5 Hz filter
    /// (0.15 rad/s for a 32 ms lag: 5 mrad; bound 10 mrad).
    #[test]
    fn the_correction_turns_the_pad_onto_a_tilted_plane_and_stays() {
        let tilt = 0.2_f64;
        let normal = UnitQuaternion::from_euler_angles(0.0, tilt, 0.0) * Vector3::z();
        let mut a = PadAlignment::new(AlignmentGains {
            gain: 5.0,
            limit: 0.5,
            max_rate: 2.0,
            moment_cutoff_hz: 5.0,
        });
        let frame = UnitQuaternion::identity();
        let dt = 1e-3;
        let mut worst_late: f64 = 0.0;
        for k in 0..3000 {
            let axis = a.correction() * Vector3::z();
            let off = axis.cross(&normal).norm();
            if k >= 2500 {
                worst_late = worst_late.max(off);
            }
            // The rim point that touches: toward the side where the plane is higher; none
            // when the face is parallel (a flat contact: no moment).
            let across = normal - axis * axis.dot(&normal);
            let moment = if across.norm() > 1e-9 {
                let r = -across.normalize() * 0.03;
                r.cross(&(normal * 5.0))
            } else {
                Vector3::zeros()
            };
            a.update(&moment, &axis, &frame, (5.0, 5.0), dt);
        }
        assert!(
            worst_late < 0.01,
            "misalignment over the last 0.5 s: {worst_late} rad"
        );
    }

    #[test]
    fn nothing_turns_out_of_contact_or_when_switched_off() {
        let moment = Vector3::new(0.1, 0.0, 0.0);
        let frame = UnitQuaternion::identity();
        let gains = AlignmentGains {
            gain: 20.0,
            limit: 0.5,
            max_rate: 1.0,
            moment_cutoff_hz: 5.0,
        };
        let mut a = PadAlignment::new(gains);
        a.update(&moment, &Vector3::z(), &frame, (1.0, 5.0), 1e-3);
        assert_eq!(a.correction(), &UnitQuaternion::identity());
        let mut off = PadAlignment::new(AlignmentGains { gain: 0.0, ..gains });
        off.update(&moment, &Vector3::z(), &frame, (5.0, 5.0), 1e-3);
        assert_eq!(off.correction(), &UnitQuaternion::identity());
    }
}
