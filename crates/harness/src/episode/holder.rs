//! The holding arm of the two-arm task: the world's second agent, driven by the episode
//! driver as it drives the rig (never by the method under test).
//!
//! Each tick it reads its own encoders, steps the leader's demonstrated DMP (its plan for
//! the board, [`cc_dmp::PoseDmp`], learned from the `[holder]` table's motion) and
//! commands a Cartesian impedance toward it at its tool-centre point:
//! `τ = Jᵀ [K e_p + D (v_plan − v); K_r e_r + D_r (ω_plan − ω)] + Jᵀ w_board + b + τ_null`,
//! with `b` its model's bias torques (gravity, Coriolis: its model is exact, stated), the
//! board's weight `w_board` carried as a known payload, and a null-space posture spring
//! (`(I − Jᵀ (J Jᵀ + λI)⁻¹ J) (k_n (q_home − q) − d_n q̇)`). The wiping force is not
//! fed forward: it pushes the board off its plan by about F / K, the true two-arm coupling.
//!
//! It also says where the wiping arm believes the board: its encoders (quantised at the
//! sensing's encoder resolution) through its forward kinematics (to first order in the
//! quantisation, as the wiping arm's own), carried by the calibrated base transform with its
//! error. The ground truth of its deviation from the plan goes to the metrics only.

use cc_dmp::PoseDmp;
use control_loop::{BoardDeviation, HolderState, JointVector, Simulation, ARM_DOF};
use controllers::SurfaceEstimate;
use nalgebra::{Isometry3, Matrix6, SMatrix, Vector3, Vector6};
use scenario::holder::{BoardPoseSource, HolderPlan};

/// The null-space posture spring (N m/rad) and damper (N m s/rad): weak, so it only keeps
/// the redundant elbow where it started.
const NULL_STIFFNESS: f64 = 10.0;
const NULL_DAMPING: f64 = 2.0;
/// Damping of the null-space projector's inverse (m², rad²): keeps it defined near a
/// singularity; far from one (the holder's manipulability is about 0.1) it changes nothing
/// that matters.
const PROJECTOR_DAMPING: f64 = 1e-6;

/// The holding arm's controller and its plan.
pub(crate) struct HolderDriver {
    plan: HolderPlan,
    dmp: PoseDmp,
    /// The board's pose in the tool-centre point's frame (the grip, from the home state).
    grip: Isometry3<f64>,
    payload: (f64, Vector3<f64>),
    q_home: JointVector,
    state: HolderState,
    encoder_resolution: f64,
    known: SurfaceEstimate,
    deviation: Option<BoardDeviation>,
}

impl HolderDriver {
    /// The driver of `sim`'s holding arm (reset to home) for executions of `duration_s`
    /// seconds, or `None` where the scene has none. The leader's DMP is learned here from
    /// the plan's demonstration starting at the board's home pose.
    pub(crate) fn new(
        sim: &mut Simulation,
        plan: &HolderPlan,
        duration_s: f64,
        encoder_resolution: f64,
    ) -> Option<HolderDriver> {
        let mut state = HolderState::default();
        if !sim.observe_holder(&mut state) {
            return None;
        }
        let (mass, com) = sim.holder_payload()?;
        let (times, poses, basis) = plan.samples(&state.board, duration_s, &Isometry3::identity());
        let dmp = PoseDmp::from_poses(&times, &poses, basis)
            .expect("the holder's demonstration is sampled from a finite motion");
        Some(HolderDriver {
            plan: plan.clone(),
            dmp,
            grip: state.tcp.inverse() * state.board,
            payload: (mass, com),
            q_home: state.q,
            state,
            encoder_resolution,
            known: SurfaceEstimate::at_rest(state.board, 0.0),
            deviation: None,
        })
    }

    /// The leader's DMP as the wiping arm holds it: the same demonstration, in its own
    /// frame through the calibrated base transform (with its error), from the board's home
    /// pose in `sim`.
    pub(crate) fn follower_copy(
        sim: &mut Simulation,
        plan: &HolderPlan,
        duration_s: f64,
    ) -> Option<PoseDmp> {
        let mut state = HolderState::default();
        if !sim.observe_holder(&mut state) {
            return None;
        }
        let (times, poses, basis) = plan.samples(&state.board, duration_s, &plan.calibration_error);
        PoseDmp::from_poses(&times, &poses, basis).ok()
    }

    /// An execution starts: the plan back to its start.
    pub(crate) fn start_execution(&mut self, sim: &mut Simulation) {
        self.dmp.reset();
        sim.observe_holder(&mut self.state);
        let twist = self.state.jacobian * self.state.dq;
        self.known = self.board_known(0.0, &twist);
        self.deviation = None;
    }

    /// The start of a tick at simulation time `time`: reads the arm, steps the plan (the
    /// first tick reads the plan's start), commands the arm, and updates the board as the
    /// wiping arm knows it and its true deviation.
    pub(crate) fn tick(&mut self, sim: &mut Simulation, time: f64, first: bool, dt: f64) {
        sim.observe_holder(&mut self.state);
        let planned = if first {
            *self.dmp.state()
        } else {
            *self.dmp.step(dt)
        };
        let s = &self.state;
        let c = &self.plan.config;
        // The tool-centre point's target and velocity from the board's plan.
        let target = planned.pose * self.grip.inverse();
        let lever = target.translation.vector - planned.pose.translation.vector;
        let v_plan = planned.linear_velocity + planned.angular_velocity.cross(&lever);
        let twist = s.jacobian * s.dq;
        let (v, w) = (twist.fixed_rows::<3>(0), twist.fixed_rows::<3>(3));
        let e_p = target.translation.vector - s.tcp.translation.vector;
        let e_r = (target.rotation * s.tcp.rotation.inverse()).scaled_axis();
        let mut wrench = Vector6::zeros();
        wrench
            .fixed_rows_mut::<3>(0)
            .copy_from(&(c.stiffness_n_per_m * e_p + c.damping_n_s_per_m * (v_plan - v)));
        wrench.fixed_rows_mut::<3>(3).copy_from(
            &(c.rotational_stiffness_nm_per_rad * e_r
                + c.rotational_damping_nm_s_per_rad * (planned.angular_velocity - w)),
        );
        // The board's weight, held up at its centre of mass.
        let (mass, com) = self.payload;
        let lift = Vector3::new(0.0, 0.0, 9.81 * mass);
        let r = s.tcp.rotation * com;
        let mut payload = Vector6::zeros();
        payload.fixed_rows_mut::<3>(0).copy_from(&lift);
        payload.fixed_rows_mut::<3>(3).copy_from(&r.cross(&lift));
        let j = &s.jacobian;
        let jt: SMatrix<f64, ARM_DOF, 6> = j.transpose();
        let jjt: Matrix6<f64> = j * jt + Matrix6::identity() * PROJECTOR_DAMPING;
        let posture = NULL_STIFFNESS * (self.q_home - s.q) - NULL_DAMPING * s.dq;
        let null = match jjt.cholesky() {
            Some(ch) => posture - jt * ch.solve(&(j * posture)),
            None => JointVector::zeros(),
        };
        let tau = jt * (wrench + payload) + s.bias + null;
        sim.apply_holder_torques(&tau);
        self.known = self.board_known(time, &twist);
        let offset = s.board.translation.vector - planned.pose.translation.vector;
        self.deviation = Some(BoardDeviation {
            offset_m: offset,
            normal_offset_m: offset.dot(&(planned.pose.rotation * Vector3::z())),
            angle_rad: s.board.rotation.angle_to(&planned.pose.rotation),
        });
    }

    /// The board as the wiping arm knows it from the encoders: the quantised joint angles
    /// through the forward kinematics (first order), the grip, then the calibrated base
    /// transform; the twist from the encoders' velocities.
    fn board_known(&self, time: f64, twist: &Vector6<f64>) -> SurfaceEstimate {
        let s = &self.state;
        let r = self.encoder_resolution;
        let mut dq = JointVector::zeros();
        if r > 0.0 {
            for i in 0..ARM_DOF {
                dq[i] = (s.q[i] / r).round() * r - s.q[i];
            }
        }
        let d = s.jacobian * dq;
        let (dp, dr) = (d.fixed_rows::<3>(0), d.fixed_rows::<3>(3));
        let tcp = Isometry3::from_parts(
            (s.tcp.translation.vector + dp).into(),
            nalgebra::UnitQuaternion::from_scaled_axis(dr.into_owned()) * s.tcp.rotation,
        );
        let board = tcp * self.grip;
        let w = Vector3::from(twist.fixed_rows::<3>(3));
        let lever = board.translation.vector - tcp.translation.vector;
        let v = Vector3::from(twist.fixed_rows::<3>(0)) + w.cross(&lever);
        let e = &self.plan.calibration_error;
        SurfaceEstimate {
            pose: e * board,
            linvel: e.rotation * v,
            angvel: e.rotation * w,
            stamp: time,
        }
    }

    /// Where the wiping arm's knowledge of the board comes from.
    pub(crate) fn source(&self) -> BoardPoseSource {
        self.plan.config.board_pose_from
    }

    /// The board as known from the encoders at the last tick.
    pub(crate) fn known(&self) -> &SurfaceEstimate {
        &self.known
    }

    /// The board's true deviation from the plan at the last tick.
    pub(crate) fn deviation(&self) -> Option<BoardDeviation> {
        self.deviation
    }
}
