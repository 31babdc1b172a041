//! The leader's own demonstrated DMP, and the virtual leader that runs it.
//!
//! Eq. 3 couples the follower to a leader whose movement is itself a DMP. Where the
//! leader's movement was demonstrated beforehand (the paper's "bi-manual task or a
//! hand-over task with at least one demonstration", Sec. III-B), its DMP has a forcing
//! term learned from that demonstration: [`PoseDmp`], a position DMP (eq. 1) and a
//! quaternion DMP on one phase, learned from one demonstrated pose trajectory. Where the
//! leader changes on the fly, its forcing term is zero and the leader DMP is the PD
//! attractor of [`crate::VirtualLeader`].
//!
//! [`DemonstratedLeader`] is the first case with perception: the virtual leader follows the
//! leader's DMP, and a correction `E` (a [`crate::VirtualLeader`] in the plan's frame, the
//! same critically damped attractor) pulls it toward the perceived leader pose relative to
//! the plan, with that relative pose's perceived rate of change as its goal velocity. Its
//! pose is `P(t) E(t)`: the plan's motion feeds forward (no lag behind a leader that moves as
//! demonstrated), the correction takes up what the plan does not know (the leader pushed off
//! its plan, a calibration error) and follows the leader's motion off its plan as the
//! virtual leader follows a perceived leader (with a zero goal velocity instead it lags that
//! motion by the attractor's time constant: `docs/bimanual.md` traces what that cost on the
//! held board, which the pad's friction drags at the wiping frequency), and a jump in the
//! perception moves the correction's goal, not the leader, so the follower's acceleration
//! stays bounded as the paper asks of the leader DMP. The way the correction combines with
//! the plan is our choice: the paper leaves it open.

use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::ccdmp::{transport, LeaderState, PointKinematics, VirtualLeader, VirtualLeaderConfig};
use crate::demonstration::{Demonstration, DemonstrationError, OrientationDemonstration};
use crate::discrete::{DiscreteDmp, DiscreteDmpConfig};
use crate::orientation::{QuaternionDmp, QuaternionDmpConfig};

/// A pose DMP: eq. 1 for the position and the quaternion DMP for the orientation, on the
/// same duration τ, both learned from one demonstrated pose trajectory. Allocation-free
/// after construction.
#[derive(Debug, Clone)]
pub struct PoseDmp {
    position: DiscreteDmp,
    orientation: QuaternionDmp,
    start: Isometry3<f64>,
    start_velocity: DVector<f64>,
    start_angular_velocity: Vector3<f64>,
    goal: DVector<f64>,
    goal_orientation: UnitQuaternion<f64>,
    state: LeaderState,
}

impl PoseDmp {
    /// Learns a pose DMP from poses sampled at `times` (s, strictly increasing, ≥ 3
    /// samples), with `num_basis` Gaussians per dimension (the movement's detail: about
    /// 5 per second of a slow sway), and resets it to the demonstration's start.
    pub fn from_poses(
        times: &[f64],
        poses: &[Isometry3<f64>],
        num_basis: usize,
    ) -> Result<PoseDmp, DemonstrationError> {
        let positions = DMatrix::from_fn(3, poses.len(), |r, c| poses[c].translation.vector[r]);
        let demo = Demonstration::new(times.to_vec(), positions)?;
        let position = DiscreteDmp::from_demonstration(
            &demo,
            DiscreteDmpConfig {
                num_basis,
                ..Default::default()
            },
        );
        let rotations = poses.iter().map(|p| p.rotation).collect();
        let odemo = OrientationDemonstration::new(times.to_vec(), rotations)?;
        let orientation = QuaternionDmp::from_demonstration(
            &odemo,
            QuaternionDmpConfig {
                num_basis,
                ..Default::default()
            },
        );
        let mut start_velocity = DVector::zeros(3);
        position.velocity_into(start_velocity.as_mut_slice());
        let start = Isometry3::from_parts(
            Translation3::new(
                position.position()[0],
                position.position()[1],
                position.position()[2],
            ),
            orientation.orientation(),
        );
        let mut dmp = PoseDmp {
            goal: position.goal().clone(),
            goal_orientation: orientation.goal(),
            start_angular_velocity: orientation.angular_velocity(),
            position,
            orientation,
            start,
            start_velocity,
            state: LeaderState::at_rest(start),
        };
        dmp.reset();
        Ok(dmp)
    }

    /// Back to the demonstration's start (pose and velocity), phase 1.
    pub fn reset(&mut self) {
        let p0 = DVector::from_column_slice(self.start.translation.vector.as_slice());
        self.position.reset(&p0, &self.start_velocity, &self.goal);
        self.orientation.reset(
            &self.start.rotation,
            &self.start_angular_velocity,
            &self.goal_orientation,
        );
        self.state = self.read();
    }

    /// Advances both DMPs by `dt` seconds and returns the leader's planned state.
    pub fn step(&mut self, dt: f64) -> &LeaderState {
        self.position.step(dt);
        self.orientation.step(dt);
        self.state = self.read();
        &self.state
    }

    /// The planned state now.
    pub fn state(&self) -> &LeaderState {
        &self.state
    }

    /// The movement's duration τ (s): the demonstration's; after it the plan rests at the
    /// demonstrated end.
    pub fn duration(&self) -> f64 {
        self.position.tau()
    }

    fn read(&self) -> LeaderState {
        crate::ccdmp::pose_state(&self.position, &self.orientation)
    }
}

/// The virtual leader of a leader with a demonstrated DMP: the plan `P` carried through its
/// forcing term, times a correction `E` pulled toward `P⁻¹ · perceived` (see the module
/// docs). With perception equal to the plan, `E` stays the identity and the virtual leader
/// is the plan exactly. Allocation-free after construction.
#[derive(Debug, Clone)]
pub struct DemonstratedLeader {
    plan: PoseDmp,
    correction: VirtualLeader,
    config: VirtualLeaderConfig,
    state: LeaderState,
}

impl DemonstratedLeader {
    /// The leader's DMP `plan` (reset to its start), its correction's attractor `config`.
    pub fn new(mut plan: PoseDmp, config: VirtualLeaderConfig) -> DemonstratedLeader {
        plan.reset();
        let state = *plan.state();
        DemonstratedLeader {
            plan,
            correction: VirtualLeader::new(Isometry3::identity(), config),
            config,
            state,
        }
    }

    /// Back to the plan's start with no correction (an execution's start).
    pub fn reset(&mut self) {
        self.plan.reset();
        self.correction = VirtualLeader::new(Isometry3::identity(), self.config);
        self.state = *self.plan.state();
    }

    /// Steps the plan and the correction toward `perceived` by `dt` seconds and returns
    /// the virtual leader's state. `perceived_velocity` and `perceived_angular_velocity`
    /// (world, m/s and rad/s) are the perceived leader's twist, as
    /// [`crate::VirtualLeader::step`] takes it: the correction is pulled toward the
    /// perceived pose relative to the plan, `P⁻¹ · perceived`, with that pose's own rate of
    /// change as its goal velocity (`R_Pᵀ (v − v_P − ω_P × (p − p_P))` and
    /// `R_Pᵀ (ω − ω_P)`), so it follows a leader moving off its plan as the virtual leader
    /// follows a perceived leader, and does not lag it by the attractor's time constant.
    pub fn step(
        &mut self,
        dt: f64,
        perceived: &Isometry3<f64>,
        perceived_velocity: &Vector3<f64>,
        perceived_angular_velocity: &Vector3<f64>,
    ) -> &LeaderState {
        let p = *self.plan.step(dt);
        let relative = p.pose.inverse() * perceived;
        let to_plan = p.pose.rotation.inverse();
        let arm = perceived.translation.vector - p.pose.translation.vector;
        let relative_velocity =
            to_plan * (perceived_velocity - p.linear_velocity - p.angular_velocity.cross(&arm));
        let relative_angular_velocity = to_plan * (perceived_angular_velocity - p.angular_velocity);
        let e = *self.correction.step(
            dt,
            &relative,
            &relative_velocity,
            &relative_angular_velocity,
        );
        self.state = compose(&p, &e);
        &self.state
    }

    /// The virtual leader's state.
    pub fn state(&self) -> &LeaderState {
        &self.state
    }

    /// The plan's state (the leader's DMP alone).
    pub fn plan(&self) -> &LeaderState {
        self.plan.state()
    }
}

/// The world state of a frame `e` given in the moving frame `p` (rigid-body transport of
/// its origin, eq. 3's formulas, and of its orientation: R = R_P R_E, ω = ω_P + R_P ω_E,
/// α = α_P + ω_P × R_P ω_E + R_P α_E).
pub fn compose(p: &LeaderState, e: &LeaderState) -> LeaderState {
    let origin = transport(
        p,
        &PointKinematics {
            position: e.pose.translation.vector,
            velocity: e.linear_velocity,
            acceleration: e.linear_acceleration,
        },
    );
    let r = p.pose.rotation;
    let w_e = r * e.angular_velocity;
    LeaderState {
        pose: Isometry3::from_parts(
            Translation3::from(origin.position),
            p.pose.rotation * e.pose.rotation,
        ),
        linear_velocity: origin.velocity,
        angular_velocity: p.angular_velocity + w_e,
        linear_acceleration: origin.acceleration,
        angular_acceleration: p.angular_acceleration
            + p.angular_velocity.cross(&w_e)
            + r * e.angular_acceleration,
    }
}
