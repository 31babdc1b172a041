//! Cartesian impedance control of the tool-centre point.
//!
//! `tau = J^T (K e + D (v_d - v) + Lambda a_d + F_ff) + N^T tau_0 + qfrc_bias`, where `e` stacks the
//! position error and the rotation error (axis-angle of `R_d R^T`), `D` gives the
//! requested damping ratio for the task-space inertia `Lambda = (J M^-1 J^T)^-1`,
//! `N^T = I - J^T Lambda J M^-1` is the dynamically consistent null-space projector, and
//! `tau_0` pulls the joints toward a posture. Gravity and Coriolis forces are compensated
//! by MuJoCo's `qfrc_bias`. No allocation: everything is fixed-size.

use nalgebra::{Isometry3, Matrix6, Translation3, UnitQuaternion, Vector3, Vector6};

use crate::{JointVector, MassMatrix, Observation};

/// Gains of the impedance controller. `Default` suits a Panda-like arm pressing with a
/// compliant pad at 5-20 N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceGains {
    /// Translational stiffness (N/m). Typical 500-3000.
    pub translational_stiffness: f64,
    /// Rotational stiffness (N m/rad). Typical 50-300.
    pub rotational_stiffness: f64,
    /// Damping ratio of the task-space impedance (1 = critical). Typical 0.7-1.2.
    pub damping_ratio: f64,
    /// Null-space stiffness toward the posture (N m/rad). Typical 1-20.
    pub nullspace_stiffness: f64,
    /// Null-space damping (N m s/rad). Typical 0.5-5.
    pub nullspace_damping: f64,
}

impl Default for ImpedanceGains {
    fn default() -> Self {
        ImpedanceGains {
            translational_stiffness: 1500.0,
            rotational_stiffness: 150.0,
            damping_ratio: 1.0,
            nullspace_stiffness: 10.0,
            nullspace_damping: 2.0,
        }
    }
}

/// What the tool-centre point should do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseTarget {
    /// Desired pose in the world.
    pub pose: Isometry3<f64>,
    /// Desired twist in the world: linear (m/s), angular (rad/s).
    pub twist: Vector6<f64>,
    /// Desired acceleration in the world: linear (m/s^2), angular (rad/s^2); fed forward
    /// through the task-space inertia (`Lambda a_d`), so a pattern's accelerations do not
    /// have to be produced by the stiffness.
    pub acceleration: Vector6<f64>,
    /// Feed-forward wrench at the tool-centre point in the world (N, N m).
    pub wrench: Vector6<f64>,
}

impl PoseTarget {
    /// A target at rest at `pose`.
    pub fn at_rest(pose: Isometry3<f64>) -> PoseTarget {
        PoseTarget {
            pose,
            twist: Vector6::zeros(),
            acceleration: Vector6::zeros(),
            wrench: Vector6::zeros(),
        }
    }

    /// A moving target: at `position` with `rotation`, moving at `velocity` (linear, m/s)
    /// and `angular_velocity` (rad/s), accelerating at `acceleration` (linear, m/s^2); no
    /// feed-forward wrench.
    pub fn moving(
        position: &Vector3<f64>,
        rotation: UnitQuaternion<f64>,
        (velocity, angular_velocity): (&Vector3<f64>, &Vector3<f64>),
        acceleration: &Vector3<f64>,
    ) -> PoseTarget {
        let mut twist = Vector6::zeros();
        twist.fixed_rows_mut::<3>(0).copy_from(velocity);
        twist.fixed_rows_mut::<3>(3).copy_from(angular_velocity);
        let mut accel = Vector6::zeros();
        accel.fixed_rows_mut::<3>(0).copy_from(acceleration);
        PoseTarget {
            pose: Isometry3::from_parts(Translation3::from(*position), rotation),
            twist,
            acceleration: accel,
            wrench: Vector6::zeros(),
        }
    }
}

/// The controller: gains plus the null-space posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianImpedance {
    /// Gains.
    pub gains: ImpedanceGains,
    /// Joint posture the null space is pulled toward (rad).
    pub posture: JointVector,
}

impl CartesianImpedance {
    /// A controller with `gains` holding `posture` in the null space.
    pub fn new(gains: ImpedanceGains, posture: JointVector) -> Self {
        CartesianImpedance { gains, posture }
    }

    /// Joint torques (N m) for `target` given the observation; written into `tau`.
    pub fn torques_into(&self, obs: &Observation, target: &PoseTarget, tau: &mut JointVector) {
        let g = &self.gains;
        let j = &obs.jacobian;
        let m_inv = invert_spd(&obs.mass);
        let lambda_inv = j * m_inv * j.transpose();
        let lambda = invert_spd(&(lambda_inv + Matrix6::identity() * 1e-6));

        let mut e = Vector6::zeros();
        let dp = target.pose.translation.vector - obs.tcp.translation.vector;
        let dr = (target.pose.rotation * obs.tcp.rotation.inverse()).scaled_axis();
        e.fixed_rows_mut::<3>(0).copy_from(&dp);
        e.fixed_rows_mut::<3>(3).copy_from(&dr);
        let ev = target.twist - obs.tcp_twist;

        let mut wrench = target.wrench + lambda * target.acceleration;
        for i in 0..6 {
            let k = if i < 3 {
                g.translational_stiffness
            } else {
                g.rotational_stiffness
            };
            let d = 2.0 * g.damping_ratio * (k * lambda[(i, i)].max(0.0)).sqrt();
            wrench[i] += k * e[i] + d * ev[i];
        }
        let tau0 = (self.posture - obs.q) * g.nullspace_stiffness - obs.dq * g.nullspace_damping;
        let null_t = MassMatrix::identity() - j.transpose() * lambda * j * m_inv;
        *tau = j.transpose() * wrench + null_t * tau0 + obs.bias;
    }
}

/// Inverse of a symmetric positive definite matrix by Cholesky (fixed size, no
/// allocation); falls back to the identity-regularised inverse if it is not SPD.
fn invert_spd<const N: usize>(m: &nalgebra::SMatrix<f64, N, N>) -> nalgebra::SMatrix<f64, N, N> {
    match m.cholesky() {
        Some(c) => c.inverse(),
        None => (m + nalgebra::SMatrix::<f64, N, N>::identity() * 1e-6)
            .try_inverse()
            .unwrap_or_else(nalgebra::SMatrix::<f64, N, N>::identity),
    }
}
