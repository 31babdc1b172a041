//! Orientation DMP on unit quaternions and the paper's orientation-relationship DMP
//! (Sec. III-B: "we are able to learn a DMP representing orientation relationship").
//!
//! Orientation DMP (quaternion form of eq. 1/2, after Ude et al.), with ω = η/τ the world-frame
//! angular velocity:
//!
//! ```text
//! τ η̇ = K log(g q⁻¹) + D (τ ω_g − η) + f(x) + scale_C · C
//! q̇  = ½ ω ∗ q
//! τ ẋ = −α_x x
//! ```
//!
//! where `log` is the rotation-vector logarithm (angle · axis, i.e. 2 × the quaternion log) of
//! the shortest rotation. Integration happens on the rotation group: each step uses the chart
//! `q = Exp(ξ) q_start` around the step's start orientation and integrates
//! `ξ̇ = J_l⁻¹(ξ) ω` (inverse left Jacobian of SO(3)) with the primitive's integrator, so RK4
//! stays fourth-order and the quaternion is unit by construction.
//!
//! Orientation-relationship DMP: the follower's orientation is
//! `q_follower = q_leader ∗ q_rel(t)` where `q_rel` is produced by an orientation DMP learned
//! from the demonstrated relative orientation `q_leader⁻¹ ∗ q_follower`.

use crate::canonical::{
    forcing_term_into, locally_weighted_regression, quadrature_weights, DecayingPhase,
    ForcingWeights, GaussianBasis,
};
use crate::demonstration::{DemonstrationError, OrientationDemonstration};
use crate::discrete::SpringDamper;
use crate::integrator::{
    FlatDynamics, Integrator, IntegratorWorkspace, StepParts, SteppedPrimitive,
};
use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Rotation-vector logarithm of a unit quaternion (angle · axis, angle ∈ [0, π]; the shortest
/// rotation, independent of the quaternion's sign).
pub fn log_map(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = if q.w < 0.0 {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        *q
    };
    q.scaled_axis()
}

/// Exponential map: the unit quaternion rotating by |v| about v/|v|.
pub fn exp_map(v: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(*v)
}

/// Inverse left Jacobian of SO(3) at rotation vector ξ: maps the world angular velocity to the
/// chart rate, ξ̇ = J_l⁻¹(ξ) ω for q = Exp(ξ) q₀.
pub fn inverse_left_jacobian(xi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = xi.norm();
    let k = xi.cross_matrix();
    let coeff = if theta < 1e-4 {
        1.0 / 12.0 + theta * theta / 720.0
    } else {
        1.0 / (theta * theta) - (1.0 + theta.cos()) / (2.0 * theta * theta.sin())
    };
    Matrix3::identity() - 0.5 * k + coeff * k * k
}

/// Configuration of a [`QuaternionDmp`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QuaternionDmpConfig {
    /// Gains (default K = 100, D = 20).
    pub gains: SpringDamper,
    /// Canonical system.
    pub phase: DecayingPhase,
    /// Number of Gaussian basis functions.
    pub num_basis: usize,
    /// Basis width relative to centre spacing.
    pub basis_overlap: f64,
    /// Integrator.
    pub integrator: Integrator,
}

impl Default for QuaternionDmpConfig {
    fn default() -> Self {
        Self {
            gains: SpringDamper::default(),
            phase: DecayingPhase::default(),
            num_basis: 50,
            basis_overlap: 1.0,
            integrator: Integrator::Rk4,
        }
    }
}

/// Everything the right-hand side needs, borrowed or copied so that the integrator closure
/// does not alias the mutable state.
pub(crate) struct Dynamics<'a> {
    gains: SpringDamper,
    alpha: f64,
    tau: f64,
    basis: &'a GaussianBasis,
    weights: &'a ForcingWeights,
    step_start: UnitQuaternion<f64>,
    goal: UnitQuaternion<f64>,
    goal_angular_velocity: Vector3<f64>,
    coupling: Vector3<f64>,
}

impl Dynamics<'_> {
    /// τ η̇ at chart point ξ, scaled velocity η, phase x, time offset s.
    fn tau_eta_dot(&self, s: f64, xi: &Vector3<f64>, eta: &Vector3<f64>, x: f64) -> Vector3<f64> {
        let q = exp_map(xi) * self.step_start;
        let goal = exp_map(&(self.goal_angular_velocity * s)) * self.goal;
        let mut f = [0.0; 3];
        forcing_term_into(self.weights, x, |i| self.basis.exponent(i, x), &mut f);
        self.gains.stiffness * log_map(&(goal * q.inverse()))
            + self.gains.damping * (self.tau * self.goal_angular_velocity - eta)
            + Vector3::from(f)
            + self.coupling
    }
}

impl FlatDynamics for Dynamics<'_> {
    /// Writes d/dt of `[ξ | η | x]` at time offset `s` into `out`: `ξ̇ = J_l⁻¹(ξ) η/τ` on the
    /// chart around the step's start orientation, η̇ from the quaternion form of eq. 1/2 with
    /// eq. 4's coupling, and the decaying phase.
    fn derivative(&self, s: f64, state: &[f64], out: &mut [f64]) {
        let xi = Vector3::new(state[0], state[1], state[2]);
        let eta = Vector3::new(state[3], state[4], state[5]);
        let x = state[6];
        let xi_dot = inverse_left_jacobian(&xi) * (eta / self.tau);
        let eta_dot = self.tau_eta_dot(s, &xi, &eta, x) / self.tau;
        out[..3].copy_from_slice(xi_dot.as_slice());
        out[3..6].copy_from_slice(eta_dot.as_slice());
        out[6] = -self.alpha * x / self.tau;
    }

    /// Writes the world angular acceleration ω̇ = η̇/τ at the chart's origin (ξ = 0, s = 0)
    /// into `out` (rad/s²).
    fn acceleration_into(&self, state: &[f64], out: &mut [f64]) {
        let eta = Vector3::new(state[3], state[4], state[5]);
        let angular_acceleration =
            self.tau_eta_dot(0.0, &Vector3::zeros(), &eta, state[6]) / (self.tau * self.tau);
        out.copy_from_slice(angular_acceleration.as_slice());
    }
}

/// Orientation DMP on unit quaternions (see the module docs), integrated on SO(3).
#[derive(Debug, Clone)]
pub struct QuaternionDmp {
    config: QuaternionDmpConfig,
    basis: GaussianBasis,
    weights: ForcingWeights,
    tau: f64,
    orientation: UnitQuaternion<f64>,
    goal: UnitQuaternion<f64>,
    goal_angular_velocity: Vector3<f64>,
    /// `[ξ (3) | η (3) | x]`; ξ is zero between steps.
    state: DVector<f64>,
    angular_acceleration: Vector3<f64>,
    coupling: Vector3<f64>,
    time: f64,
    workspace: IntegratorWorkspace,
}

impl SteppedPrimitive for QuaternionDmp {
    type Dynamics<'a> = Dynamics<'a>;

    fn parts(&mut self) -> StepParts<'_, Dynamics<'_>> {
        StepParts {
            dynamics: Dynamics {
                gains: self.config.gains,
                alpha: self.config.phase.alpha,
                tau: self.tau,
                basis: &self.basis,
                weights: &self.weights,
                step_start: self.orientation,
                goal: self.goal,
                goal_angular_velocity: self.goal_angular_velocity,
                coupling: self.coupling,
            },
            integrator: self.config.integrator,
            num_positions: 3,
            state: &mut self.state,
            workspace: &mut self.workspace,
            acceleration: self.angular_acceleration.as_mut_slice(),
            time: &mut self.time,
        }
    }

    fn coupling_mut(&mut self) -> &mut [f64] {
        self.coupling.as_mut_slice()
    }

    /// Re-anchors the chart at the new orientation (renormalised against rounding drift) and
    /// moves the goal on at its angular velocity ω_g.
    fn finish_step(&mut self, dt: f64) {
        let xi = Vector3::new(self.state[0], self.state[1], self.state[2]);
        self.orientation =
            UnitQuaternion::new_normalize((exp_map(&xi) * self.orientation).into_inner());
        for i in 0..3 {
            self.state[i] = 0.0;
        }
        self.goal = exp_map(&(self.goal_angular_velocity * dt)) * self.goal;
    }
}

impl QuaternionDmp {
    /// Zero forcing term (a critically damped attractor on SO(3)), identity start and goal,
    /// τ = 1 s.
    pub fn new(config: QuaternionDmpConfig) -> Self {
        let basis = GaussianBasis::new(config.num_basis, config.phase.alpha, config.basis_overlap);
        let mut state = DVector::zeros(7);
        state[6] = 1.0;
        Self {
            config,
            weights: ForcingWeights::new(DMatrix::zeros(basis.len(), 3)),
            basis,
            tau: 1.0,
            orientation: UnitQuaternion::identity(),
            goal: UnitQuaternion::identity(),
            goal_angular_velocity: Vector3::zeros(),
            state,
            angular_acceleration: Vector3::zeros(),
            coupling: Vector3::zeros(),
            time: 0.0,
            workspace: IntegratorWorkspace::new(7),
        }
    }

    /// Learns from one orientation demonstration (see [`QuaternionDmp::learn`]).
    pub fn from_demonstration(
        demo: &OrientationDemonstration,
        config: QuaternionDmpConfig,
    ) -> Self {
        let mut dmp = Self::new(config);
        dmp.learn(demo);
        dmp
    }

    /// Learns the forcing term by locally weighted regression from the demonstration's own
    /// angular velocities and accelerations (non-uniform timestamps allowed):
    /// `f_target = τ² ω̇ − K log(g q⁻¹) + D τ ω`, τ = duration, g = last sample. Resets to the
    /// demonstrated start orientation and angular velocity.
    pub fn learn(&mut self, demo: &OrientationDemonstration) {
        let tau = demo.duration();
        let (omega, domega) = demo.angular_derivatives();
        let qs = demo.orientations();
        let n = qs.len();
        let t0 = demo.times()[0];
        let goal = qs[n - 1];
        let phases: Vec<f64> = demo
            .times()
            .iter()
            .map(|&t| self.config.phase.at_time(t - t0, tau))
            .collect();
        let mut activations = DMatrix::zeros(self.basis.len(), n);
        let mut targets = DMatrix::zeros(3, n);
        let SpringDamper {
            stiffness: k,
            damping: d,
        } = self.config.gains;
        for s in 0..n {
            for i in 0..self.basis.len() {
                activations[(i, s)] = self.basis.activation(i, phases[s]);
            }
            let target =
                tau * tau * domega[s] - k * log_map(&(goal * qs[s].inverse())) + d * tau * omega[s];
            targets.set_column(s, &target);
        }
        self.weights = ForcingWeights::new(locally_weighted_regression(
            &activations,
            &phases,
            &targets,
            &quadrature_weights(demo.times()),
        ));
        self.tau = tau;
        self.reset(&qs[0], &omega[0], &goal);
    }

    /// Restarts at orientation `start` with world angular velocity `start_angular_velocity`
    /// (rad/s), static goal `goal`, phase 1.
    pub fn reset(
        &mut self,
        start: &UnitQuaternion<f64>,
        start_angular_velocity: &Vector3<f64>,
        goal: &UnitQuaternion<f64>,
    ) {
        self.orientation = *start;
        self.goal = *goal;
        self.goal_angular_velocity = Vector3::zeros();
        for i in 0..3 {
            self.state[i] = 0.0;
            self.state[3 + i] = self.tau * start_angular_velocity[i];
        }
        self.state[6] = 1.0;
        self.time = 0.0;
        self.update_acceleration();
    }

    /// Moves the goal: orientation and world angular velocity ω_g (rad/s, extrapolated within a
    /// step).
    pub fn set_goal(&mut self, goal: &UnitQuaternion<f64>, goal_angular_velocity: &Vector3<f64>) {
        self.goal = *goal;
        self.goal_angular_velocity = *goal_angular_velocity;
    }

    /// Sets τ (s), keeping the current angular velocity.
    pub fn set_tau(&mut self, tau: f64) {
        assert!(tau > 0.0);
        for i in 3..6 {
            self.state[i] *= tau / self.tau;
        }
        self.tau = tau;
        self.update_acceleration();
    }

    /// Advances by `dt` seconds on SO(3). Allocation-free.
    pub fn step(&mut self, dt: f64) {
        self.step_uncoupled(dt);
    }

    /// Advances by `dt` with a coupling term C (rad): `scale_C·C` is added to `τ η̇`, so a
    /// constant C rotates the attractor by `scale_C·C/K` independently of τ (eq. 4 form, see
    /// [`crate::ccdmp`]). Allocation-free.
    pub fn step_with_coupling(&mut self, dt: f64, coupling: &Vector3<f64>, coupling_scale: f64) {
        self.step_coupled(dt, coupling.as_slice(), coupling_scale);
    }

    /// Current orientation q.
    pub fn orientation(&self) -> UnitQuaternion<f64> {
        self.orientation
    }

    /// Current world-frame angular velocity ω = η/τ (rad/s).
    pub fn angular_velocity(&self) -> Vector3<f64> {
        Vector3::new(self.state[3], self.state[4], self.state[5]) / self.tau
    }

    /// Current world-frame angular acceleration ω̇ (rad/s²).
    pub fn angular_acceleration(&self) -> Vector3<f64> {
        self.angular_acceleration
    }

    /// Goal orientation.
    pub fn goal(&self) -> UnitQuaternion<f64> {
        self.goal
    }

    /// Phase x.
    pub fn phase(&self) -> f64 {
        self.state[6]
    }

    /// τ (s).
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// Time since reset (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Forcing-term weights (`num_basis × 3`).
    pub fn weights(&self) -> &DMatrix<f64> {
        self.weights.matrix()
    }

    /// Replaces the forcing-term weights (`num_basis × 3`); zero weights give the virtual-leader
    /// attractor of Sec. III-B.
    pub fn set_weights(&mut self, weights: DMatrix<f64>) {
        assert_eq!(weights.shape(), self.weights.matrix().shape());
        self.weights = ForcingWeights::new(weights);
        self.update_acceleration();
    }
}

/// Orientation-relationship DMP (Sec. III-B/V-C): the follower's orientation is
/// `q_follower = q_leader ∗ q_rel(t)`, with `q_rel` an orientation DMP of the relative
/// orientation expressed in the leader frame. Rotating the leader rotates the follower with it.
#[derive(Debug, Clone)]
pub struct OrientationRelationshipDmp {
    relative: QuaternionDmp,
}

impl OrientationRelationshipDmp {
    /// Wraps an orientation DMP of the relative orientation `q_leader⁻¹ ∗ q_follower`.
    pub fn new(relative: QuaternionDmp) -> Self {
        Self { relative }
    }

    /// Learns from simultaneous leader and follower orientation demonstrations (same
    /// timestamps): the relative orientations `q_L,k⁻¹ q_F,k` are learned by a
    /// [`QuaternionDmp`].
    pub fn from_demonstrations(
        times: Vec<f64>,
        leader: &[UnitQuaternion<f64>],
        follower: &[UnitQuaternion<f64>],
        config: QuaternionDmpConfig,
    ) -> Result<Self, DemonstrationError> {
        let relative: Vec<_> = leader
            .iter()
            .zip(follower)
            .map(|(l, f)| l.inverse() * f)
            .collect();
        let demo = OrientationDemonstration::new(times, relative)?;
        Ok(Self::new(QuaternionDmp::from_demonstration(&demo, config)))
    }

    /// The relative-orientation DMP (to reset, retime or re-goal it).
    pub fn relative(&self) -> &QuaternionDmp {
        &self.relative
    }

    /// Mutable access to the relative-orientation DMP.
    pub fn relative_mut(&mut self) -> &mut QuaternionDmp {
        &mut self.relative
    }

    /// Advances the relative DMP by `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        self.relative.step(dt);
    }

    /// Follower orientation `q_L ∗ q_rel`.
    pub fn follower_orientation(&self, leader: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
        leader * self.relative.orientation()
    }

    /// Follower world angular velocity `ω_F = ω_L + R_L ω_rel` (rad/s), with ω_L the leader's
    /// world angular velocity.
    pub fn follower_angular_velocity(
        &self,
        leader: &UnitQuaternion<f64>,
        leader_angular_velocity: &Vector3<f64>,
    ) -> Vector3<f64> {
        leader_angular_velocity + leader * self.relative.angular_velocity()
    }

    /// Follower world angular acceleration `ω̇_F = ω̇_L + ω_L × (R_L ω_rel) + R_L ω̇_rel`
    /// (rad/s²).
    pub fn follower_angular_acceleration(
        &self,
        leader: &UnitQuaternion<f64>,
        leader_angular_velocity: &Vector3<f64>,
        leader_angular_acceleration: &Vector3<f64>,
    ) -> Vector3<f64> {
        let rel_w = leader * self.relative.angular_velocity();
        leader_angular_acceleration
            + leader_angular_velocity.cross(&rel_w)
            + leader * self.relative.angular_acceleration()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn inverse_left_jacobian_matches_finite_difference() {
        // For q(t) = Exp(ξ(t)) q0 with constant ω: ξ(t) = log(Exp(ω t) Exp(ξ0)); compare
        // J_l⁻¹(ξ0) ω with the central difference of ξ(t) at t = 0 (error O(h²) ≈ 1e-10).
        let xi0 = Vector3::new(0.4, -1.1, 0.7);
        let w = Vector3::new(0.3, 0.2, -0.5);
        let h = 1e-5;
        let xi = |t: f64| log_map(&(exp_map(&(w * t)) * exp_map(&xi0)));
        let fd = (xi(h) - xi(-h)) / (2.0 * h);
        assert_relative_eq!(inverse_left_jacobian(&xi0) * w, fd, epsilon = 1e-8);
    }
}
