//! Coordinate Change DMP (eq. 3 and 4): a follower primitive whose state and goal live in the
//! leader's local frame, carried into the world frame through the leader's motion; and the
//! virtual leader of Sec. III-B.
//!
//! The follower integrates its local equation (eq. 4 expressed in the leader frame by
//! multiplying it with R_G^L⁻¹; C is given in the leader frame) and the world kinematics follow
//! from rigid-body transport with the leader's pose (p_L, R), angular velocity ω and angular
//! acceleration ω̇ (below).
//!
//! **Why the coupling does not depend on τ (eq. 4).** The paper puts a multiplier τ on the
//! coupling so that "the change of execution speed will not affect the value of the coupling
//! term, because it only depends on the local environment": the same C(u) must do the same
//! thing to the motion at any speed. What C does along the surface normal is set a pressing
//! offset. In the scaled-velocity form every primitive integrates,
//!
//! ```text
//! τ v̇ = K (g − y) − D v + s·f + X,      τ ẏ = v
//! ```
//!
//! a constant term X settles (v̇ = v = 0 along a direction where f averages out) at
//! `y − g = X / K`. So the offset is independent of τ exactly when X is: we add
//! `X = scale_C · C`, and a constant C presses `scale_C · C / K` (m, with K dimensionless:
//! C = 1 is 1 cm at K = 100) at any period. In time units this is `ÿ = … + scale_C · C / τ²`:
//! the coupling is time-scaled like the attractor it acts against, which is what the paper's
//! τ multiplier (on the τ-scaled acceleration term) expresses. The alternative of adding
//! `scale_C · C` to ÿ itself (X = τ² scale_C C) makes the offset `τ² scale_C C / K`, so a
//! coupling learned at a 2 s period would press (1.4/2)² = 0.49 times as deep at 1.4 s; the test
//! `tests/ccdmp.rs::a_constant_coupling_presses_the_same_depth_at_any_speed` checks the
//! offset at τ and 1.5 τ against `scale_C · C / K`.
//!
//! The transport:
//!
//! ```text
//! p_w = p_L + R y_L
//! v_w = v_L + ω × R y_L + R ẏ_L
//! a_w = a_L + ω̇ × R y_L + ω × (ω × R y_L) + 2 ω × R ẏ_L + R ÿ_L
//! ```
//!
//! so a leader that moves or rotates carries the learned relationship with it, and the
//! coupling's direction (e.g. "press along the surface normal") stays fixed in the leader frame.

use crate::discrete::{DiscreteDmp, DiscreteDmpConfig, SpringDamper};
use crate::orientation::{QuaternionDmp, QuaternionDmpConfig};
use crate::periodic::PeriodicDmp;
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Kinematic state of the leader in the world frame (all world-frame vectors, SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LeaderState {
    /// Pose of the leader frame in the world (p_L, R).
    pub pose: Isometry3<f64>,
    /// Linear velocity of the leader origin v_L (m/s).
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity ω (rad/s).
    pub angular_velocity: Vector3<f64>,
    /// Linear acceleration of the leader origin a_L (m/s²).
    pub linear_acceleration: Vector3<f64>,
    /// Angular acceleration ω̇ (rad/s²).
    pub angular_acceleration: Vector3<f64>,
}

impl LeaderState {
    /// A leader at rest at `pose`.
    pub fn at_rest(pose: Isometry3<f64>) -> Self {
        Self {
            pose,
            linear_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            linear_acceleration: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }
}

impl Default for LeaderState {
    fn default() -> Self {
        Self::at_rest(Isometry3::identity())
    }
}

/// Position, velocity and acceleration of a point (m, m/s, m/s²) in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PointKinematics {
    /// Position (m).
    pub position: Vector3<f64>,
    /// Velocity (m/s).
    pub velocity: Vector3<f64>,
    /// Acceleration (m/s²).
    pub acceleration: Vector3<f64>,
}

/// Rigid-body transport of the follower's local kinematics into the world frame through the
/// leader's motion (eq. 3; see the module docs for the three formulas).
pub fn transport(leader: &LeaderState, local: &PointKinematics) -> PointKinematics {
    let r = leader.pose.rotation;
    let w = leader.angular_velocity;
    let ry = r * local.position;
    let rdy = r * local.velocity;
    PointKinematics {
        position: leader.pose.translation.vector + ry,
        velocity: leader.linear_velocity + w.cross(&ry) + rdy,
        acceleration: leader.linear_acceleration
            + leader.angular_acceleration.cross(&ry)
            + w.cross(&w.cross(&ry))
            + 2.0 * w.cross(&rdy)
            + r * local.acceleration,
    }
}

/// A 3-D primitive that can serve as a CC-DMP follower in the leader frame.
pub trait LocalPrimitive {
    /// Advances by `dt` seconds with local coupling C (leader frame) scaled by scale_C
    /// (eq. 4: `scale_C·C` added to the scaled-velocity equation `τ v̇`, see the module docs).
    /// Must not allocate.
    fn step_local(&mut self, dt: f64, coupling: &Vector3<f64>, coupling_scale: f64);
    /// Current local position, velocity and acceleration (leader frame).
    fn local_kinematics(&self) -> PointKinematics;
}

fn kinematics_from(
    position: nalgebra::DVectorView<'_, f64>,
    velocity: [f64; 3],
    acceleration: &DVector<f64>,
) -> PointKinematics {
    PointKinematics {
        position: Vector3::new(position[0], position[1], position[2]),
        velocity: Vector3::from(velocity),
        acceleration: Vector3::new(acceleration[0], acceleration[1], acceleration[2]),
    }
}

impl LocalPrimitive for DiscreteDmp {
    fn step_local(&mut self, dt: f64, coupling: &Vector3<f64>, coupling_scale: f64) {
        assert_eq!(self.dims(), 3, "a CC-DMP follower must be 3-D");
        self.step_with_coupling(dt, coupling.as_slice(), coupling_scale);
    }

    fn local_kinematics(&self) -> PointKinematics {
        let mut v = [0.0; 3];
        self.velocity_into(&mut v);
        kinematics_from(self.position(), v, self.acceleration())
    }
}

impl LocalPrimitive for PeriodicDmp {
    fn step_local(&mut self, dt: f64, coupling: &Vector3<f64>, coupling_scale: f64) {
        assert_eq!(self.dims(), 3, "a CC-DMP follower must be 3-D");
        self.step_with_coupling(dt, coupling.as_slice(), coupling_scale);
    }

    fn local_kinematics(&self) -> PointKinematics {
        let mut v = [0.0; 3];
        self.velocity_into(&mut v);
        kinematics_from(self.position(), v, self.acceleration())
    }
}

/// CC-DMP (eq. 3/4): a follower primitive `P` in the leader's local frame plus the transport to
/// the world frame. The coupling C is supplied per step (from a [`crate::KernelCoupling`], an
/// [`crate::Lwpr`] model plus the [`crate::ForceController`], or anything else) in the leader
/// frame, and scaled by `coupling_scale` (scale_C, set per execution).
#[derive(Debug, Clone)]
pub struct CcDmp<P: LocalPrimitive> {
    follower: P,
    /// scale_C of eq. 4 (dimensionless, default 1); set per execution, e.g. to adapt the learned
    /// coupling to a different initial offset.
    pub coupling_scale: f64,
    leader: LeaderState,
}

impl<P: LocalPrimitive> CcDmp<P> {
    /// Wraps a 3-D follower primitive whose start, goal/anchor are already in the leader frame;
    /// the leader starts at `leader`.
    pub fn new(follower: P, leader: LeaderState) -> Self {
        Self {
            follower,
            coupling_scale: 1.0,
            leader,
        }
    }

    /// Advances the follower by `dt` seconds with local coupling C (leader frame; zero for a
    /// plain CC-DMP) and returns the world kinematics at the end of the step, with `leader` the
    /// leader's state at the end of the step. Allocation-free.
    pub fn step(
        &mut self,
        dt: f64,
        leader: &LeaderState,
        coupling: &Vector3<f64>,
    ) -> PointKinematics {
        self.follower.step_local(dt, coupling, self.coupling_scale);
        self.leader = *leader;
        self.world()
    }

    /// World-frame kinematics of the follower: the transport (eq. 3) of [`CcDmp::local`]
    /// through the last leader state.
    pub fn world(&self) -> PointKinematics {
        transport(&self.leader, &self.local())
    }

    /// Leader-frame kinematics of the follower (its current state).
    pub fn local(&self) -> PointKinematics {
        self.follower.local_kinematics()
    }

    /// The leader state used in the last step.
    pub fn leader(&self) -> &LeaderState {
        &self.leader
    }

    /// The follower primitive (e.g. to read its phase).
    pub fn follower(&self) -> &P {
        &self.follower
    }

    /// Mutable follower (to change amplitude, frequency, goal or anchor while running).
    pub fn follower_mut(&mut self) -> &mut P {
        &mut self.follower
    }

    /// Expresses a world-frame point in the leader frame (e.g. to set a follower goal from a
    /// world target, or to get the local contact position u for the coupling).
    pub fn to_local(&self, world_point: &Vector3<f64>) -> Vector3<f64> {
        self.leader
            .pose
            .inverse_transform_vector(&(world_point - self.leader.pose.translation.vector))
    }
}

/// The two-layer CC-DMP of the wiping system (Sec. V-B): a discrete *setting-point* DMP
/// moves an anchor frame across the leader's surface (the hand's slow motion), and the
/// periodic *pattern* is a CC-DMP follower of that anchor frame (eq. 3 with the anchor as
/// its leader: a frame that translates with the setting point and does not rotate). The
/// result, in the leader (surface) frame, is carried into the world by [`transport`]
/// through the surface leader. The coupling term acts on the pattern (eq. 4), in the
/// leader frame (the anchor frame has the leader's axes).
#[derive(Debug, Clone)]
pub struct TwoLayerCcDmp<P: LocalPrimitive> {
    setting_point: DiscreteDmp,
    pattern: CcDmp<P>,
}

impl<P: LocalPrimitive> TwoLayerCcDmp<P> {
    /// A setting-point DMP (3-D, in the leader frame) carrying `pattern` (3-D, in the
    /// anchor frame), both already reset to their start states.
    pub fn new(setting_point: DiscreteDmp, pattern: P) -> Self {
        let anchor = anchor_frame(&setting_point);
        Self {
            setting_point,
            pattern: CcDmp::new(pattern, anchor),
        }
    }

    /// Advances both layers by `dt` seconds, the pattern with coupling C (leader frame,
    /// scaled by [`TwoLayerCcDmp::set_coupling_scale`]), and returns the pattern's
    /// kinematics in the leader frame. Allocation-free.
    pub fn step(&mut self, dt: f64, coupling: &Vector3<f64>) -> PointKinematics {
        self.setting_point.step(dt);
        let anchor = anchor_frame(&self.setting_point);
        self.pattern.step(dt, &anchor, coupling)
    }

    /// The pattern's kinematics in the leader frame (setting point plus pattern).
    pub fn local(&self) -> PointKinematics {
        self.pattern.world()
    }

    /// The pattern's world kinematics for the surface leader `leader` (eq. 3).
    pub fn world(&self, leader: &LeaderState) -> PointKinematics {
        transport(leader, &self.local())
    }

    /// scale_C of eq. 4 for the pattern's coupling.
    pub fn set_coupling_scale(&mut self, scale: f64) {
        self.pattern.coupling_scale = scale;
    }

    /// The setting-point DMP.
    pub fn setting_point(&self) -> &DiscreteDmp {
        &self.setting_point
    }

    /// The pattern primitive (e.g. to read its phase).
    pub fn pattern(&self) -> &P {
        self.pattern.follower()
    }

    /// The pattern primitive, mutable (amplitude, period, anchor while running).
    pub fn pattern_mut(&mut self) -> &mut P {
        self.pattern.follower_mut()
    }
}

/// The anchor frame of a setting point: its kinematics as a translating leader.
fn anchor_frame(setting_point: &DiscreteDmp) -> LeaderState {
    let k = setting_point.local_kinematics();
    LeaderState {
        pose: Isometry3::from_parts(Translation3::from(k.position), UnitQuaternion::identity()),
        linear_velocity: k.velocity,
        angular_velocity: Vector3::zeros(),
        linear_acceleration: k.acceleration,
        angular_acceleration: Vector3::zeros(),
    }
}

/// The pose, twist and accelerations of a frame whose position is the 3-D `position` DMP's
/// and whose orientation is the `orientation` DMP's (a leader DMP's state).
pub(crate) fn pose_state(position: &DiscreteDmp, orientation: &QuaternionDmp) -> LeaderState {
    let p = position.position();
    let mut v = [0.0; 3];
    position.velocity_into(&mut v);
    let a = position.acceleration();
    LeaderState {
        pose: Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            orientation.orientation(),
        ),
        linear_velocity: Vector3::from(v),
        angular_velocity: orientation.angular_velocity(),
        linear_acceleration: Vector3::new(a[0], a[1], a[2]),
        angular_acceleration: orientation.angular_acceleration(),
    }
}

/// Configuration of a [`VirtualLeader`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VirtualLeaderConfig {
    /// Gains of the position and orientation attractors (default K = 100, D = 20).
    pub gains: SpringDamper,
    /// Temporal scaling τ (s, default 1): with critical damping the virtual leader follows a
    /// step in the perceived pose with time constant τ/√K (0.1 s by default) and peak
    /// acceleration K/τ² times the jump.
    pub tau: f64,
}

impl Default for VirtualLeaderConfig {
    fn default() -> Self {
        Self {
            gains: SpringDamper::default(),
            tau: 1.0,
        }
    }
}

/// The virtual leader of Sec. III-B: a leader DMP with zero forcing term, i.e. a critically
/// damped PD attractor (position and orientation) pulled toward the *perceived* leader pose.
/// A jump in the perception moves the goal, not the virtual leader, so the follower's world
/// acceleration stays bounded by about K/τ² × jump instead of jump/dt².
#[derive(Debug, Clone)]
pub struct VirtualLeader {
    position: DiscreteDmp,
    orientation: QuaternionDmp,
    goal: DVector<f64>,
    goal_velocity: DVector<f64>,
    state: LeaderState,
}

impl VirtualLeader {
    /// A virtual leader at rest at `initial`.
    pub fn new(initial: Isometry3<f64>, config: VirtualLeaderConfig) -> Self {
        let dmp_config = DiscreteDmpConfig {
            gains: config.gains,
            num_basis: 2,
            ..Default::default()
        };
        let mut position = DiscreteDmp::new(3, dmp_config);
        position.set_tau(config.tau);
        let p0 = DVector::from_column_slice(initial.translation.vector.as_slice());
        position.reset(&p0, &DVector::zeros(3), &p0);
        let mut orientation = QuaternionDmp::new(QuaternionDmpConfig {
            gains: config.gains,
            num_basis: 2,
            ..Default::default()
        });
        orientation.set_tau(config.tau);
        orientation.reset(&initial.rotation, &Vector3::zeros(), &initial.rotation);
        Self {
            position,
            orientation,
            goal: p0.clone(),
            goal_velocity: DVector::zeros(3),
            state: LeaderState::at_rest(initial),
        }
    }

    /// Pulls the virtual leader toward the perceived pose for `dt` seconds and returns its new
    /// state (pose, velocities, accelerations). `perceived_velocity` / `perceived_angular_velocity`
    /// are the perceived leader's twist if known (used as ġ of eq. 2; pass zeros otherwise).
    /// Allocation-free.
    pub fn step(
        &mut self,
        dt: f64,
        perceived: &Isometry3<f64>,
        perceived_velocity: &Vector3<f64>,
        perceived_angular_velocity: &Vector3<f64>,
    ) -> &LeaderState {
        for i in 0..3 {
            self.goal[i] = perceived.translation.vector[i];
            self.goal_velocity[i] = perceived_velocity[i];
        }
        self.position.set_goal(&self.goal, &self.goal_velocity);
        self.position.step(dt);
        self.orientation
            .set_goal(&perceived.rotation, perceived_angular_velocity);
        self.orientation.step(dt);
        self.state = pose_state(&self.position, &self.orientation);
        &self.state
    }

    /// Current state of the virtual leader.
    pub fn state(&self) -> &LeaderState {
        &self.state
    }

    /// Current orientation.
    pub fn orientation(&self) -> UnitQuaternion<f64> {
        self.orientation.orientation()
    }
}
