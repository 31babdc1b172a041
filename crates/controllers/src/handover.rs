//! The hand-over reach: the arm's tool-centre point meets a moving hand (the two-arm
//! scene's board, held and moved by the other arm, seen through the tracker), the task
//! the paper names for CC-DMP's leader ("a moving goal in the hand-over task", Sec. III-B,
//! its reference [10]). Three methods, each moving the impedance target:
//!
//! - **`ccdmp`**: the reach is a discrete DMP (eq. 1) in the hand's frame, from where the
//!   tool starts to the meeting point `g^L` (eq. 3's local goal), carried into the world by
//!   the leader's motion; the leader is the virtual leader (the leader's DMP with zero
//!   forcing term, the on-the-fly form) pulled toward the perceived hand, so a jump in the
//!   perception moves its goal, not the frame.
//! - **`dmp_goal_switching`**: the same DMP in the world frame, its goal switched to the
//!   perceived meeting point as it moves, through the first-order goal filter of Ijspeert
//!   et al. 2013 (Neural Computation 25(2), eq. 2.9: `τ ġ = α_g (g_0 − g)`).
//! - **`cartesian_tracker`**: the target moves toward the perceived meeting point at a gain,
//!   its speed limited (a servo with a velocity limit).
//!
//! The two DMPs are learned from the same demonstration (a minimum-jerk reach of the
//! reach's duration from the start to the meeting point) and the perceived hand is smoothed
//! with the same time constant in both. They differ in the frame the reach lives in and in
//! the smoothing's form: the virtual leader is a second-order attractor fed the perceived
//! hand's pose and twist; the goal filter is first order on the meeting point's position.
//! Departures from Ijspeert et al. 2013, ours: the filter's rate is fed to the DMP as the
//! goal's velocity (eq. 2's ġ term), and the spatial scale stays the reach's start's. The
//! tool's orientation is held where it starts.

use cc_dmp::{
    transport, Demonstration, DiscreteDmp, DiscreteDmpConfig, LeaderState, PointKinematics,
    SpringDamper, VirtualLeader, VirtualLeaderConfig,
};
use nalgebra::{DMatrix, DVector, Isometry3, Point3, Translation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::{
    CartesianImpedance, Command, Controller, ControllerError, ImpedanceGains, Observation,
    PoseTarget, RobotInfo, Telemetry,
};

/// Who reaches.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum HandoverMethod {
    /// The reach as a CC-DMP in the hand's frame, its leader the virtual leader.
    #[default]
    Ccdmp,
    /// A world-frame DMP whose goal is switched to the perceived meeting point.
    DmpGoalSwitching,
    /// A speed-limited servo toward the perceived meeting point.
    CartesianTracker,
}

impl HandoverMethod {
    /// Every method, in the report's order.
    pub const ALL: [HandoverMethod; 3] = [
        HandoverMethod::Ccdmp,
        HandoverMethod::DmpGoalSwitching,
        HandoverMethod::CartesianTracker,
    ];

    /// Its name in a scenario file and a table.
    pub fn name(self) -> &'static str {
        match self {
            HandoverMethod::Ccdmp => "ccdmp",
            HandoverMethod::DmpGoalSwitching => "dmp_goal_switching",
            HandoverMethod::CartesianTracker => "cartesian_tracker",
        }
    }
}

/// The `[handover]` table of a scenario.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct HandoverConfig {
    /// Who reaches: `"ccdmp"` (default), `"dmp_goal_switching"` or `"cartesian_tracker"`.
    pub method: HandoverMethod,
    /// The reach's duration τ (s): the DMPs' demonstration lasts this long, and the
    /// meeting is judged at its end. Default 2. Range [0.5, 10] s.
    pub reach_time_s: f64,
    /// How long each execution goes on after the reach (s; the figures at τ need a few
    /// ticks after it). Default 1. Range [0.01, 10] s.
    pub hold_time_s: f64,
    /// Executions (each a fresh reach from the start). Default 3. Range [1, 100].
    pub executions: usize,
    /// The meeting point in the hand's frame (m): 5 cm out of the board's face by default,
    /// where the tool would take the object. Each coordinate within -0.3..0.3 m. Range
    /// [-0.3, 0.3] m.
    pub meeting_offset_m: [f64; 3],
    /// The meeting's tolerance (m): time to meet is the first instant the tool-centre point
    /// is this near the true meeting point. Default 0.01. Range (0, 0.1] m.
    pub meet_within_m: f64,
    /// The time constant (s) with which the perceived hand is smoothed, the same for both
    /// DMPs: the virtual leader's (`ccdmp`: τ/√K of its attractor) and the goal filter's
    /// (`dmp_goal_switching`: τ/α_g). Default 0.1. Range [0.01, 1] s.
    pub smoothing_time_constant_s: f64,
    /// The Cartesian tracker's gain (1/s): its target approaches the meeting point at this
    /// rate. Default 5. Range [0.5, 50] 1/s.
    pub tracker_gain_per_s: f64,
    /// The Cartesian tracker's speed limit (m/s). Default 0.5. Range (0, 2] m/s.
    pub tracker_max_speed_m_s: f64,
}

impl Default for HandoverConfig {
    fn default() -> Self {
        HandoverConfig {
            method: HandoverMethod::Ccdmp,
            reach_time_s: 2.0,
            hold_time_s: 1.0,
            executions: 3,
            meeting_offset_m: [0.0, 0.0, 0.05],
            meet_within_m: 0.01,
            smoothing_time_constant_s: 0.1,
            tracker_gain_per_s: 5.0,
            tracker_max_speed_m_s: 0.5,
        }
    }
}

impl HandoverConfig {
    /// The meeting point in the hand's frame.
    pub fn offset(&self) -> Point3<f64> {
        Point3::from(Vector3::from(self.meeting_offset_m))
    }
}

/// The DMPs' gains: critically damped, K = 100 (the default attractor).
fn gains() -> SpringDamper {
    SpringDamper::default()
}

/// A discrete DMP learned from a minimum-jerk reach of `tau` seconds from `start` to
/// `goal` (both methods' primitive).
fn reach_dmp(start: &Vector3<f64>, goal: &Vector3<f64>, tau: f64) -> DiscreteDmp {
    let n = 200;
    let times: Vec<f64> = (0..=n).map(|k| tau * k as f64 / n as f64).collect();
    let positions = DMatrix::from_fn(3, n + 1, |r, c| {
        let s = c as f64 / n as f64;
        let m = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        start[r] + m * (goal[r] - start[r])
    });
    let demo = Demonstration::new(times, positions).expect("a finite minimum-jerk reach");
    DiscreteDmp::from_demonstration(
        &demo,
        DiscreteDmpConfig {
            gains: gains(),
            num_basis: 30,
            ..Default::default()
        },
    )
}

/// One execution's state (one per execution: the variants' sizes do not matter).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Reach {
    Ccdmp {
        leader: VirtualLeader,
        local: DiscreteDmp,
    },
    GoalSwitching {
        dmp: DiscreteDmp,
        goal: Vector3<f64>,
        goal_velocity: DVector<f64>,
        goal_now: DVector<f64>,
    },
    Tracker {
        target: Vector3<f64>,
        /// The last commanded velocity (m/s).
        velocity: Vector3<f64>,
    },
}

/// The hand-over controller.
#[derive(Debug, Clone)]
pub struct HandoverController {
    config: HandoverConfig,
    gains: ImpedanceGains,
    robot: RobotInfo,
    impedance: CartesianImpedance,
    start: Isometry3<f64>,
    reach: Option<Reach>,
    telemetry: Telemetry,
}

impl HandoverController {
    /// The controller of `config` on the arm `robot` with the Cartesian impedance `gains`.
    pub fn new(config: HandoverConfig, gains: ImpedanceGains, robot: RobotInfo) -> Self {
        HandoverController {
            config,
            gains,
            robot,
            impedance: CartesianImpedance::new(gains, Default::default()),
            start: Isometry3::identity(),
            reach: None,
            telemetry: Telemetry::default(),
        }
    }
}

impl Controller for HandoverController {
    fn reset(&mut self, _execution: usize, obs: &Observation) -> Result<(), ControllerError> {
        let c = &self.config;
        self.start = obs.tcp;
        self.impedance = CartesianImpedance::new(self.gains, obs.q);
        let hand = obs.surface.pose;
        let p0 = obs.tcp.translation.vector;
        let meet = (hand * c.offset()).coords;
        let tau = c.reach_time_s;
        // Critically damped attractors with the time constant τ/√K of the smoothing.
        let k = gains().stiffness;
        let smoothing_tau = c.smoothing_time_constant_s * k.sqrt();
        self.reach = Some(match c.method {
            HandoverMethod::Ccdmp => {
                let local_start = hand.inverse_transform_point(&Point3::from(p0)).coords;
                let leader = VirtualLeader::new(
                    hand,
                    VirtualLeaderConfig {
                        gains: gains(),
                        tau: smoothing_tau,
                    },
                );
                Reach::Ccdmp {
                    leader,
                    local: reach_dmp(&local_start, &c.offset().coords, tau),
                }
            }
            HandoverMethod::DmpGoalSwitching => Reach::GoalSwitching {
                dmp: reach_dmp(&p0, &meet, tau),
                goal: meet,
                goal_velocity: DVector::zeros(3),
                goal_now: DVector::from_column_slice(meet.as_slice()),
            },
            HandoverMethod::CartesianTracker => Reach::Tracker {
                target: p0,
                velocity: Vector3::zeros(),
            },
        });
        self.telemetry = Telemetry::default();
        Ok(())
    }

    fn tick(&mut self, obs: &Observation, command: &mut Command) {
        let Some(reach) = self.reach.as_mut() else {
            return;
        };
        let c = &self.config;
        let dt = self.robot.control_dt;
        let perceived_meet = (obs.surface.pose * c.offset()).coords;
        let (position, velocity, acceleration) = match reach {
            Reach::Ccdmp { leader, local } => {
                let s = obs.surface;
                let l: LeaderState = *leader.step(dt, &s.pose, &s.linvel, &s.angvel);
                local.step(dt);
                let p = local.position();
                let mut v = [0.0; 3];
                local.velocity_into(&mut v);
                let a = local.acceleration();
                let k = transport(
                    &l,
                    &PointKinematics {
                        position: Vector3::new(p[0], p[1], p[2]),
                        velocity: Vector3::from(v),
                        acceleration: Vector3::new(a[0], a[1], a[2]),
                    },
                );
                (k.position, k.velocity, k.acceleration)
            }
            Reach::GoalSwitching {
                dmp,
                goal,
                goal_velocity,
                goal_now,
            } => {
                // Ijspeert et al. 2013, eq. 2.9: the goal follows the new one at a first
                // order with the smoothing's time constant.
                let rate = (perceived_meet - *goal) / c.smoothing_time_constant_s;
                *goal += rate * dt;
                for i in 0..3 {
                    goal_now[i] = goal[i];
                    goal_velocity[i] = rate[i];
                }
                dmp.set_goal(goal_now, goal_velocity);
                dmp.step(dt);
                let p = dmp.position();
                let mut v = [0.0; 3];
                dmp.velocity_into(&mut v);
                let a = dmp.acceleration();
                (
                    Vector3::new(p[0], p[1], p[2]),
                    Vector3::from(v),
                    Vector3::new(a[0], a[1], a[2]),
                )
            }
            Reach::Tracker { target, velocity } => {
                let mut v = c.tracker_gain_per_s * (perceived_meet - *target);
                let speed = v.norm();
                if speed > c.tracker_max_speed_m_s {
                    v *= c.tracker_max_speed_m_s / speed;
                }
                // A servo commands a velocity: no acceleration is fed forward (its change
                // of speed, up to the limit in one tick, would be an impulse).
                *velocity = v;
                *target += v * dt;
                (*target, v, Vector3::zeros())
            }
        };
        let mut twist = Vector6::zeros();
        twist.fixed_rows_mut::<3>(0).copy_from(&velocity);
        let mut accel = Vector6::zeros();
        accel.fixed_rows_mut::<3>(0).copy_from(&acceleration);
        let target = PoseTarget {
            pose: Isometry3::from_parts(Translation3::from(position), self.start.rotation),
            twist,
            acceleration: accel,
            wrench: Vector6::zeros(),
        };
        self.impedance
            .torques_into(obs, &target, &mut command.torques);
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }
}
