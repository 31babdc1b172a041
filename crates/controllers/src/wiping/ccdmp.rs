//! The paper's wiping system (section V) as a controller: `ccdmp_lwpr` (with learning
//! across executions), `ccdmp` (the same without it), and the methods that share its
//! motion and force law: `ccdmp_lwpr_detail` (this project's two-scale extension),
//! `phase_ilc`, `fixed_offset`, and `world_dmp_lwpr` (the ablation whose leader frame is
//! frozen at the surface perceived at the execution's start).
//!
//! - **Leader**: the perceived surface, through a [`VirtualLeader`] (a leader DMP with zero
//!   forcing term pulled by a PD toward the perceived pose, end of section III-B); in the
//!   two-arm task, where the leader's movement was demonstrated, its demonstrated DMP
//!   corrected toward the perceived pose ([`DemonstratedLeader`], eq. 3 with the leader's
//!   forcing term).
//! - **Two-layer CC-DMP** ([`TwoLayerCcDmp`]) in the leader frame: the setting-point DMP
//!   moves the pattern's anchor across the surface, the periodic pattern rides on it, and
//!   both are carried into the world by the leader's motion (eq. 3). The
//!   orientation-relationship DMP keeps the pad's axis against the surface normal
//!   (`q_tool = q_leader * q_rel`).
//! - **Force adaptation**: the coupling term `C` acts along the leader frame's normal (eq. 4,
//!   pressing positive). Each tick the force controller of eq. 6 corrects it from the
//!   gravity-compensated wrist force; [`Lwpr`] learns `C` over the contact position `u` (the
//!   tool's x, y in the leader frame) after each execution, and the next execution starts
//!   from the learned `C(u)` (eq. 5's role): `C_t = C_learned(u_t) + delta_t`. The learned
//!   coupling is a [`CouplingModel`]: one LWPR (the paper), or, in the extension, a
//!   wide-field LWPR for the surface's trend and a narrow-field one for the detail a
//!   repeated path needs.
//! - **Touch-down** (period 0): the pattern's normal attractor comes down from the hover
//!   height at the touch-down speed, and `C` may press no faster than that speed allows;
//!   eq. 6 may relieve force at any rate (a retreat is never the unsafe direction, and a
//!   surface moving into the pad must not build force the loop may not take back).

use cc_dmp::{
    DemonstratedLeader, ForceController, ForceInterpolator, ForceRateEstimator, LeaderState, Lwpr,
    LwprConfig, OrientationRelationshipDmp, PeriodicDmp, QuaternionDmp, QuaternionDmpConfig,
    TwoLayerCcDmp, VirtualLeader, VirtualLeaderConfig,
};
use nalgebra::{
    DVector, Isometry3, Point3, Translation3, UnitQuaternion, Vector2, Vector3, Vector6,
};

use super::lead_in::LeadIn;
use super::memory::{CouplingMemory, CouplingModel, CouplingSample};
use super::{ForceRate, WipingConfig, WipingSetup};
use crate::align::PadAlignment;
use crate::approach::aligned_orientation;
use crate::error::ModelError;
use crate::{
    Command, Controller, ControllerError, Observation, PoseTarget, SurfaceEstimate, Telemetry,
    WristCompensation,
};

/// LWPR trains on one sample per this many seconds (100 Hz: decorrelates the samples and
/// keeps their number independent of the control rate).
const TRAIN_PERIOD_S: f64 = 0.01;

/// A surface whose perceived pose stays within this distance of where it was at the
/// execution's start is at rest (m): 5 mm, a quarter of the smallest motion the scenarios
/// give a surface (2 cm), and 3 times the largest distance the tracker's noise alone
/// makes: 0.3 mm sd per axis in both the start sample and the present one, so 0.42 mm per
/// axis of their difference, whose 3-D length over an execution's 1 500 samples reaches
/// about 4.1 sd, 1.7 mm.
pub const REST_DISPLACEMENT_M: f64 = 0.005;
/// The same for the perceived orientation (rad): 2 degrees, a tenth of the smallest
/// rotation of the scenarios (20 degrees), and 1.7 times the largest angle the noise alone
/// makes (0.2 degrees per axis, 0.28 of the difference, about 1.2 degrees at most).
pub const REST_ANGLE_RAD: f64 = 2.0 * std::f64::consts::PI / 180.0;

/// The LWPR models of the coupling over the contact position, configured from the task: one
/// model whose fields start `lwpr_init_d` wide (with `detail`, the trend of the two-scale
/// extension, and the detail's `lwpr_detail_d` wide). Their output is normalised to millimetres of pressing depth (`norm_out` = the coupling that
/// presses 1 mm, eq. 4), so the models' numbers (and their distance-metric learning, whose
/// gradient scales with the squared output) do not depend on the attractor's gains.
pub fn new_coupling_model(setup: &WipingSetup, detail: bool) -> CouplingModel {
    let w = &setup.config;
    let lwpr = |init_d, (init_lambda, final_lambda)| {
        Lwpr::new(
            2,
            LwprConfig {
                init_d,
                norm_in: Some(vec![w.lwpr_input_range_m; 2]),
                norm_out: 1e-3 / setup.metres_per_coupling(),
                init_lambda,
                final_lambda,
                update_d: w.lwpr_update_d(),
                ..Default::default()
            },
        )
    };
    CouplingModel {
        trend: lwpr(w.lwpr_init_d, (w.lwpr_init_lambda, w.lwpr_final_lambda)),
        detail: (detail && w.lwpr_detail_d > 0.0).then(|| {
            lwpr(
                w.lwpr_detail_d,
                (w.lwpr_detail_lambda, w.lwpr_detail_lambda),
            )
        }),
    }
}

/// Reads a coupling model (JSON) saved by an earlier run: a single LWPR model, or a trend
/// and a detail model.
pub fn coupling_model_from_json(text: &str) -> Result<CouplingModel, ControllerError> {
    let model = CouplingModel::from_json(text)?;
    for m in std::iter::once(&model.trend).chain(&model.detail) {
        if m.input_dim() != 2 {
            return Err(ModelError::CouplingInputs {
                inputs: m.input_dim(),
            }
            .into());
        }
    }
    Ok(model)
}

/// The force controller of eq. 6 for the task, with its dF estimator.
pub fn force_controller(w: &WipingConfig) -> ForceController {
    let estimator = match w.force_rate {
        ForceRate::Interpolated => {
            let r = w.lwpr_input_range_m;
            ForceRateEstimator::Interpolated {
                interpolator: ForceInterpolator::on_grid(
                    Vector2::new(-r, -r),
                    Vector2::new(r, r),
                    21,
                    21,
                    1.0,
                ),
                pass_duration: w.period_s,
            }
        }
        ForceRate::Filtered => ForceRateEstimator::FilteredDifference {
            time_constant: 0.02,
        },
    };
    ForceController::new(w.k_c, w.k_f, w.d_f, w.force_target_n, estimator)
}

/// Where the CC-DMP's leader frame comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LeaderFrame {
    /// The perceived surface, followed by the virtual leader (eq. 3): every CC-DMP method.
    Tracked,
    /// The surface as perceived at the execution's start, held fixed for the execution:
    /// world-frame DMPs (`world_dmp_lwpr`).
    FixedAtStart,
}

/// The leader DMP of eq. 3: the zero-forcing virtual leader (the leader's state changes on
/// the fly), or the leader's demonstrated DMP corrected toward the perceived pose (the
/// two-arm task, where the leader's movement was demonstrated).
// One per execution, never in a collection: the variants' sizes do not matter, and the
// one-arm methods' virtual leader stays unboxed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Leader {
    Virtual(VirtualLeader),
    Demonstrated(DemonstratedLeader),
}

/// One execution's state.
#[derive(Debug, Clone)]
struct Execution {
    leader: Leader,
    /// The leader frame of [`LeaderFrame::FixedAtStart`].
    fixed_leader: LeaderState,
    /// Reset, tare, filter and approach.
    lead_in: LeadIn,
    relative: UnitQuaternion<f64>,
    orientation: OrientationRelationshipDmp,
    motion: TwoLayerCcDmp<PeriodicDmp>,
    /// The pattern's normal attractor (leader frame), coming down from the hover height.
    pattern_anchor: DVector<f64>,
    force: ForceController,
    /// Whether the memory has a value to start from.
    use_memory: bool,
    period: u32,
    /// Eq. 6's correction at the last tick (K·m).
    last_delta: f64,
    /// The remembered coupling applied at the last tick (K·m), ramping in during the
    /// touch-down.
    last_learned: f64,
    /// Whether the ramp has caught up with the prediction.
    learned_caught_up: bool,
    last_phase: f64,
    /// Contact as the controller knows it: from the wrist force.
    contact_felt: bool,
    /// The pad's orientation following the surface (wrist torque).
    align: PadAlignment,
    /// The perceived surface pose at the execution's start, and how far the perceived pose
    /// has moved from it since (m, rad): whether the surface was at rest.
    surface_start: Isometry3<f64>,
    surface_moved: (f64, f64),
}

impl Execution {
    /// This tick's leader frame (the virtual leader pulled toward the perceived surface
    /// `s`, or the frame fixed at the start), and how far the perceived surface has moved
    /// since the start.
    fn leader_step(&mut self, frame: LeaderFrame, s: &SurfaceEstimate, dt: f64) -> LeaderState {
        let moved = (s.pose.translation.vector - self.surface_start.translation.vector).norm();
        self.surface_moved.0 = self.surface_moved.0.max(moved);
        let turned = s.pose.rotation.angle_to(&self.surface_start.rotation);
        self.surface_moved.1 = self.surface_moved.1.max(turned);
        match frame {
            LeaderFrame::Tracked => match &mut self.leader {
                Leader::Virtual(l) => *l.step(dt, &s.pose, &s.linvel, &s.angvel),
                Leader::Demonstrated(l) => *l.step(dt, &s.pose, &s.linvel, &s.angvel),
            },
            LeaderFrame::FixedAtStart => self.fixed_leader,
        }
    }

    /// Whether the perceived surface stayed within [`REST_DISPLACEMENT_M`] and
    /// [`REST_ANGLE_RAD`] of its starting pose.
    fn surface_at_rest(&self) -> bool {
        self.surface_moved.0 < REST_DISPLACEMENT_M && self.surface_moved.1 < REST_ANGLE_RAD
    }

    /// Eq. 5/6: the coupling C applied this tick along the inward normal, and its
    /// remembered part: the memory's prediction at the contact position `u` (and the
    /// pattern's phase) plus the force controller's correction from the filtered normal
    /// force `filtered` (N), limited during the touch-down
    /// ([`Execution::touchdown_limited_coupling`]; `ramp_learned` as there). The pattern's normal attractor comes
    /// down from the hover height at the touch-down speed (m/s) meanwhile;
    /// `touchdown_rate` is the coupling change per second at that speed (K·m/s).
    fn coupling(
        &mut self,
        (memory, lwpr_input): (&CouplingMemory, &mut DVector<f64>),
        (u, filtered): (&Vector2<f64>, f64),
        (tick_period, ramp_learned): (u32, bool),
        (touchdown_speed, touchdown_rate, dt): (f64, f64, f64),
    ) -> (f64, f64) {
        let predicted = if self.use_memory {
            memory.predict(u, (tick_period, self.last_phase), lwpr_input)
        } else {
            0.0
        };
        let delta = if memory.has_feedback() {
            self.force.update(filtered, u, dt)
        } else {
            0.0
        };
        let step = touchdown_speed * dt;
        let descent = self.pattern_anchor[2].min(step);
        let coupling = self.touchdown_limited_coupling(
            (predicted, delta),
            (descent, step, touchdown_rate * dt),
            tick_period,
            ramp_learned,
        );
        if descent > 0.0 {
            self.pattern_anchor[2] -= descent;
            self.motion.pattern_mut().set_anchor(&self.pattern_anchor);
        }
        (coupling, predicted)
    }

    /// The impedance target of a wiping tick: the two-layer CC-DMP stepped with the coupling
    /// `coupling` along the inward normal (eq. 4, leader frame; a wrap of the pattern's
    /// phase starts the next period), carried into the world by the leader (eq. 3), with
    /// the pad's orientation from the orientation-relationship DMP on the pad frame that
    /// the alignment turns from the wrist torque. Returns the target and the pattern's
    /// position in the leader frame (m). `filtered` is this tick's filtered normal force
    /// (N), which the alignment compares with the task's target.
    fn motion_target(
        &mut self,
        leader: &LeaderState,
        coupling: f64,
        (compensation, obs, filtered): (&WristCompensation, &Observation, f64),
        w: &WipingConfig,
        dt: f64,
    ) -> (PoseTarget, Vector3<f64>) {
        let local = self.motion.step(dt, &Vector3::new(0.0, 0.0, -coupling));
        let phase = self.motion.pattern().phase();
        if phase < self.last_phase - std::f64::consts::PI {
            self.period += 1;
            self.force.end_pass();
        }
        self.last_phase = phase;
        let world = cc_dmp::transport(leader, &local);
        self.align.track(
            compensation,
            obs,
            &leader.pose.rotation,
            (filtered, w.force_target_n),
            dt,
        );
        let pad_frame = leader.pose.rotation * self.align.correction();
        self.orientation.step(dt);
        let rot = self.orientation.follower_orientation(&pad_frame);
        let mut twist = Vector6::zeros();
        twist.fixed_rows_mut::<3>(0).copy_from(&world.velocity);
        twist.fixed_rows_mut::<3>(3).copy_from(
            &self
                .orientation
                .follower_angular_velocity(&pad_frame, &leader.angular_velocity),
        );
        let mut accel = Vector6::zeros();
        accel.fixed_rows_mut::<3>(0).copy_from(&world.acceleration);
        let target = PoseTarget {
            pose: Isometry3::from_parts(Translation3::from(world.position), rot),
            twist,
            acceleration: accel,
            wrench: Vector6::zeros(),
        };
        (target, local.position)
    }

    /// The coupling applied this tick: the remembered one (`predicted`) plus eq. 6's
    /// correction (`delta`), limited during the touch-down (period 0). The anchor comes down
    /// from the hover height at the touch-down speed (`descent` of one tick's `step`). The
    /// remembered coupling ramps in at that speed too (`full` per tick), until it has caught
    /// up with the prediction; from then on it follows the learned profile unlimited
    /// (pulling back is never limited). Eq. 6's correction may press only with what the
    /// descent and the ramp leave of one touch-down speed, so it cannot wind up before
    /// contact, and the pad meets the surface at no more than the touch-down speed once the
    /// ramp is done; pulling back is not limited. The force controller's state follows
    /// the limited value. With `ramp_learned` false (a feedforward over time, `phase_ilc`)
    /// the remembered coupling applies unramped, and what it presses counts as the ramp.
    fn touchdown_limited_coupling(
        &mut self,
        (predicted, mut delta): (f64, f64),
        (descent, step, full): (f64, f64, f64),
        tick_period: u32,
        ramp_learned: bool,
    ) -> f64 {
        let (learned, ramp) = if ramp_learned && tick_period == 0 && !self.learned_caught_up {
            let learned = predicted.min(self.last_learned + full);
            self.learned_caught_up = learned >= predicted;
            (learned, (learned - self.last_learned).max(0.0))
        } else if tick_period == 0 && !ramp_learned {
            // A feedforward in time applies as learned; what it presses counts against the
            // touch-down speed like a ramp, so eq. 6 cannot add a second ramp before
            // contact each execution (the pre-contact error no learning can remove).
            (predicted, (predicted - self.last_learned).max(0.0))
        } else {
            self.learned_caught_up = true;
            (predicted, 0.0)
        };
        self.last_learned = learned;
        if tick_period == 0 {
            let press = (full * (1.0 - descent / step) - ramp).max(0.0);
            let limited = delta.min(self.last_delta + press);
            if limited != delta {
                delta = limited;
                self.force.set_coupling(delta);
            }
        }
        self.last_delta = delta;
        learned + delta
    }
}

/// The virtual leader (eq. 3) of time constant `time_constant_s` (s): the library's
/// critically damped gains (K = 100) with τ = time constant × √K.
fn leader_config(time_constant_s: f64) -> VirtualLeaderConfig {
    let d = VirtualLeaderConfig::default();
    VirtualLeaderConfig {
        tau: time_constant_s * d.gains.stiffness.sqrt(),
        ..d
    }
}

/// The CC-DMP wiping controller: `ccdmp_lwpr`, `ccdmp_lwpr_detail`, `ccdmp`, `phase_ilc`
/// or `fixed_offset` by its [`CouplingMemory`], and `world_dmp_lwpr` by its
/// [`LeaderFrame`].
#[derive(Debug, Clone)]
pub struct CcDmpWiping {
    setup: WipingSetup,
    frame: LeaderFrame,
    compensation: WristCompensation,
    /// What it keeps of the coupling between executions.
    memory: CouplingMemory,
    /// Control ticks between two LWPR training samples.
    train_every: usize,
    /// Coupling change per second that moves the tool at the touch-down speed (K·m/s).
    touchdown_rate: f64,
    exec: Option<Execution>,
    samples: Vec<CouplingSample>,
    lwpr_input: DVector<f64>,
    /// The mean pad alignment of the last execution (surface frame).
    learned_alignment: UnitQuaternion<f64>,
    telemetry: Telemetry,
}

impl CcDmpWiping {
    /// The controller with its coupling memory.
    pub fn new(setup: WipingSetup, memory: CouplingMemory) -> CcDmpWiping {
        let w = &setup.config;
        let touchdown_rate = w.touchdown_speed_m_s / setup.metres_per_coupling();
        let train_every = ((TRAIN_PERIOD_S / setup.robot.control_dt).round() as usize).max(1);
        let samples = Vec::with_capacity(setup.wiping_ticks() / train_every + 1);
        CcDmpWiping {
            frame: LeaderFrame::Tracked,
            compensation: WristCompensation::from_robot(&setup.robot),
            train_every,
            setup,
            memory,
            touchdown_rate,
            exec: None,
            samples,
            lwpr_input: DVector::zeros(2),
            learned_alignment: UnitQuaternion::identity(),
            telemetry: Telemetry::default(),
        }
    }

    /// The same with its leader frame from `frame`.
    pub fn with_frame(mut self, frame: LeaderFrame) -> CcDmpWiping {
        self.frame = frame;
        self
    }

    fn start_execution(&self, obs: &Observation) -> Execution {
        let w = &self.setup.config;
        let pose0 = obs.surface.pose;
        let config = leader_config(w.leader_time_constant_s);
        let leader = match (&self.setup.leader, self.frame) {
            (Some(plan), LeaderFrame::Tracked) => {
                Leader::Demonstrated(DemonstratedLeader::new(plan.clone(), config))
            }
            _ => Leader::Virtual(VirtualLeader::new(pose0, config)),
        };
        let relative = pose0.rotation.inverse()
            * aligned_orientation(&obs.tcp.rotation, &(pose0.rotation * Vector3::z()));
        // The orientation-relationship DMP: q_tool = q_leader * q_rel, q_rel attracted to
        // the pad-against-the-surface relation (the demonstration has no orientation, so
        // its forcing term is zero).
        let mut orientation =
            OrientationRelationshipDmp::new(QuaternionDmp::new(QuaternionDmpConfig::default()));
        orientation
            .relative_mut()
            .reset(&relative, &Vector3::zeros(), &relative);
        // The pattern's normal attractor starts at the hover height and comes down to the
        // believed surface at the touch-down speed, so the pad meets the surface, known or
        // not, no faster than that.
        let motion = self.setup.motion(w.hover_m);
        let pattern_anchor = DVector::from_vec(vec![0.0, 0.0, w.hover_m]);
        let last_phase = motion.pattern().phase();
        Execution {
            leader,
            fixed_leader: LeaderState::at_rest(pose0),
            lead_in: LeadIn::start(&self.setup, obs),
            relative,
            orientation,
            motion,
            pattern_anchor,
            force: force_controller(w),
            use_memory: self.memory.is_ready(),
            period: 0,
            last_delta: 0.0,
            last_learned: 0.0,
            learned_caught_up: false,
            last_phase,
            contact_felt: false,
            // A learned execution starts with the pad tilted as the last one settled on.
            align: PadAlignment::starting_at(
                w.alignment(),
                if self.memory.is_ready() {
                    self.learned_alignment
                } else {
                    UnitQuaternion::identity()
                },
            ),
            surface_start: pose0,
            surface_moved: (0.0, 0.0),
        }
    }
}

impl Controller for CcDmpWiping {
    fn reset(&mut self, _execution: usize, obs: &Observation) -> Result<(), ControllerError> {
        self.exec = Some(self.start_execution(obs));
        self.samples.clear();
        self.telemetry = Telemetry::default();
        Ok(())
    }

    fn tick(&mut self, obs: &Observation, command: &mut Command) {
        let Some(ex) = self.exec.as_mut() else {
            return;
        };
        let w = &self.setup.config;
        let dt = self.setup.robot.control_dt;
        let leader = ex.leader_step(self.frame, &obs.surface, dt);
        // The force is measured along the pad's commanded axis: the believed normal turned
        // by the alignment.
        let pad_frame = leader.pose.rotation * ex.align.correction();
        let normal = pad_frame * Vector3::z();
        let sensed = ex.lead_in.sense_along(&mut self.compensation, obs, &normal);
        let filtered = sensed.filtered;
        ex.contact_felt |= filtered > 0.2 * w.force_target_n;
        // The period this tick belongs to (the phase at its start).
        let tick_period = ex.period;
        let tool = leader
            .pose
            .inverse_transform_point(&Point3::from(obs.tcp.translation.vector));
        let u = Vector2::new(tool.x, tool.y);

        let (target, coupling, predicted, desired) = if sensed.approaching {
            // Approach: from the start pose to above the pattern's first point.
            let target = ex.lead_in.approach_target(
                sensed.tick,
                &leader.pose,
                &(leader.pose.rotation * ex.align.correction() * ex.relative),
            );
            (target, f64::NAN, f64::NAN, ex.lead_in.start_local())
        } else {
            let phase_index = self.memory.phase_index(tick_period, ex.last_phase);
            // A phase table replays the whole execution, touch-down included, in time: its
            // feedforward applies as learned. One over the contact position ramps in.
            let by_phase = matches!(self.memory, CouplingMemory::Phase { .. });
            let (coupling, predicted) = ex.coupling(
                (&self.memory, &mut self.lwpr_input),
                (&u, filtered),
                (tick_period, !by_phase),
                (w.touchdown_speed_m_s, self.touchdown_rate, dt),
            );
            let (target, local) = ex.motion_target(
                &leader,
                coupling,
                (&self.compensation, obs, filtered),
                w,
                dt,
            );
            // LWPR trains on the counted periods in contact only: in the touch-down period
            // C is still rising toward the surface's value, which is no function of the
            // contact position. ILC learns the whole execution in time.
            let counted = ex.contact_felt && tick_period >= 1;
            if (counted || by_phase) && sensed.tick % self.train_every == 0 {
                self.samples.push(CouplingSample {
                    contact: u,
                    phase_index,
                    coupling,
                    feedback: ex.last_delta,
                });
            }
            (target, coupling, predicted, local)
        };
        ex.lead_in.torques_into(obs, &target, command);
        self.telemetry = Telemetry {
            period: tick_period,
            phase: ex.last_phase,
            normal_force: sensed.force,
            normal_force_filtered: filtered,
            coupling,
            coupling_predicted: predicted,
            desired,
            target_depth: f64::NAN,
            surface_frame: Some(leader.pose),
        };
    }

    fn end_execution(&mut self) -> Result<(), ControllerError> {
        // Learn the coupling from this execution (Sec. IV-B for LWPR).
        // The detail model refines a learned coupling on a surface at rest
        // (`CouplingModel::learn`).
        let refine = self
            .exec
            .as_ref()
            .is_some_and(|ex| ex.use_memory && ex.surface_at_rest());
        self.memory.learn(&self.samples, refine);
        if let Some(ex) = &self.exec {
            self.learned_alignment = ex.align.mean_correction();
        }
        Ok(())
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }

    fn learned_state(&self) -> Result<Option<String>, ControllerError> {
        if self.setup.config.save_coupling_model {
            self.memory.to_json()
        } else {
            Ok(None)
        }
    }
}
