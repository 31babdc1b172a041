//! The force-adaptive wiping system of the paper's section V, on the simulated arm.
//!
//! - **Leader**: the surface. Its frame (`R_G^L`, eq. 3) comes from the scene's frame
//!   sensors through a [`VirtualLeader`] (a leader DMP with zero forcing term pulled by a
//!   PD toward the perceived pose, end of section III-B) when the surface is perceived, or
//!   stays where the surface was during training when it is not (the paper's inclined-plane
//!   experiment).
//! - **Two-layer CC-DMP** in the leader frame: a discrete setting-point DMP (learned from
//!   the demonstration's anchor motion) moves the pattern's anchor across the surface; the
//!   periodic wiping pattern (learned from the demonstration, [`pattern::extract`]) is the
//!   follower of the anchor; both are carried into the world by the leader's motion
//!   ([`cc_dmp::transport`]). The orientation-relationship DMP keeps the pad's axis against
//!   the surface normal (`q_tool = q_leader * q_rel`).
//! - **Force adaptation**: the coupling term `C` acts along the leader frame's normal
//!   (eq. 4, pressing positive). Each control tick the force controller of eq. 6 corrects it
//!   from the gravity-compensated wrist force; [`Lwpr`] learns `C` over the contact position
//!   `u` (the tool's x, y in the leader frame) after each execution, and the next execution
//!   starts from the learned `C(u)` (eq. 5's role): `C_t = C_learned(u_t) + delta_t`, with
//!   `delta` the controller's state.
//! - **Safety**: a force limit on the filtered wrist force stops the run and records why.

pub mod pattern;
pub mod plot;

use std::time::Instant;

use cc_dmp::{
    transport, Demonstration, DiscreteDmp, DiscreteDmpConfig, ForceController, ForceInterpolator,
    ForceRateEstimator, LeaderState, Lwpr, LwprConfig, OrientationRelationshipDmp, PeriodicDmp,
    PeriodicDmpConfig, PointKinematics, QuaternionDmp, QuaternionDmpConfig, SpatialScaling,
    VirtualLeader, VirtualLeaderConfig,
};
use control_loop::{CartesianImpedance, JointVector, LowPass, Observation, PoseTarget};
use indicatif::ProgressBar;
use nalgebra::{DMatrix, DVector, Isometry3, Point3, Translation3, Vector2, Vector3, Vector6};

use crate::metrics::{self, RunInfo};
use crate::runner::{aligned_orientation, approach_pose, load_simulation, RunOutput, TickRecord};
use crate::scenario::{LoadedScenario, WipingConfig};

/// Shortest and longest demonstration period searched for (s).
const PERIOD_SEARCH_S: (f64, f64) = (0.3, 3.0);
/// LWPR trains on every this-many control ticks (decorrelates the samples).
const TRAIN_EVERY: usize = 5;

/// The primitives learned once from the demonstration.
struct Learned {
    demonstration: Vec<crate::runner::DemoPeriod>,
    pattern: PeriodicDmp,
    pattern_start: Vector3<f64>,
    pattern_start_velocity: Vector3<f64>,
    anchor: DiscreteDmp,
}

fn learn_primitives(ls: &LoadedScenario, w: &WipingConfig) -> Result<Learned, String> {
    let file = ls
        .demonstration
        .as_ref()
        .expect("wiping scenarios resolve a demonstration");
    let here = |e: String| {
        format!(
            "{} (demonstration of {}): {e}",
            file.display(),
            ls.file.display()
        )
    };
    let demo = Demonstration::from_csv_path(file).map_err(|e| here(format!("{e}")))?;
    let ex = pattern::extract(&demo, PERIOD_SEARCH_S.0, PERIOD_SEARCH_S.1)
        .map_err(|e| here(e.to_string()))?;
    // The pattern lives in the surface plane; pressing is the coupling term's job.
    let mut in_plane = ex.normalised.positions().clone();
    in_plane.row_mut(2).fill(0.0);
    let pattern_demo = Demonstration::new(ex.normalised.times().to_vec(), in_plane)
        .map_err(|e| here(format!("{e:?}")))?;
    let mut pattern =
        PeriodicDmp::from_demonstration(&pattern_demo, ex.period_s, PeriodicDmpConfig::default());
    pattern.set_period(w.period_s);
    pattern.set_amplitude(w.amplitude_m);
    let (vel, _) = pattern_demo.derivatives();
    let p0 = pattern_demo.positions().column(0);
    let time_scale = ex.period_s / w.period_s;
    let pattern_start = Vector3::new(p0[0], p0[1], 0.0) * w.amplitude_m;
    let pattern_start_velocity =
        Vector3::new(vel[(0, 0)], vel[(1, 0)], 0.0) * (w.amplitude_m * time_scale);

    let mut anchor_path: DMatrix<f64> = ex.anchor.clone();
    anchor_path.row_mut(2).fill(0.0);
    let anchor_demo = Demonstration::new(demo.times().to_vec(), anchor_path)
        .map_err(|e| here(format!("{e:?}")))?;
    let config = DiscreteDmpConfig {
        scaling: SpatialScaling::DemoAmplitude,
        ..Default::default()
    };
    let anchor = DiscreteDmp::from_demonstration(&anchor_demo, config);
    let demonstration = ex
        .periods
        .iter()
        .zip(&ex.amplitudes)
        .enumerate()
        .map(
            |(i, (&(start, end), &amplitude))| crate::runner::DemoPeriod {
                period: i as u32 + 1,
                start_s: start,
                end_s: end,
                duration_s: end - start,
                amplitude_m: amplitude,
            },
        )
        .collect();
    Ok(Learned {
        demonstration,
        pattern,
        pattern_start,
        pattern_start_velocity,
        anchor,
    })
}

fn new_lwpr(w: &WipingConfig) -> Lwpr {
    Lwpr::new(
        2,
        LwprConfig {
            init_d: w.lwpr_init_d,
            norm_in: Some(vec![w.lwpr_input_range_m; 2]),
            init_lambda: w.lwpr_init_lambda,
            final_lambda: w.lwpr_final_lambda,
            ..Default::default()
        },
    )
}

fn force_controller(w: &WipingConfig, pass_duration: f64) -> ForceController {
    let estimator = if w.force_rate == "interpolated" {
        let r = w.lwpr_input_range_m;
        ForceRateEstimator::Interpolated {
            interpolator: ForceInterpolator::on_grid(
                Vector2::new(-r, -r),
                Vector2::new(r, r),
                21,
                21,
                1.0,
            ),
            pass_duration,
        }
    } else {
        ForceRateEstimator::FilteredDifference {
            time_constant: 0.02,
        }
    };
    ForceController::new(w.k_c, w.k_f, w.d_f, w.force_target_n, estimator)
}

fn vec3(v: nalgebra::DVectorView<'_, f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// Runs every execution of a wiping scenario.
pub fn run(
    ls: &LoadedScenario,
    w: &WipingConfig,
    progress: Option<&ProgressBar>,
) -> Result<RunOutput, String> {
    let sc = &ls.scenario;
    let learned = learn_primitives(ls, w)?;
    let mut lwpr = match &ls.coupling_model_in {
        Some(f) => {
            let here = |e: String| {
                format!(
                    "{}: field `wiping.coupling_model_in`: {}: {e}",
                    ls.file.display(),
                    f.display()
                )
            };
            let model = Lwpr::load_json(f).map_err(|e| here(e.to_string()))?;
            if model.input_dim() != 2 {
                return Err(here(format!(
                    "a coupling model has 2 inputs (the contact position), this one has {}",
                    model.input_dim()
                )));
            }
            Some(model)
        }
        None if w.learn => Some(new_lwpr(w)),
        None => None,
    };
    let (mut sim, comp) = load_simulation(ls)?;
    let dt = sim.control_dt();
    let approach_ticks = (sc.scene.approach_time_s / dt).round() as usize;
    // One touch-down period (period 0) before the counted periods.
    let oscillations = w.periods + 1;
    let wiping_ticks = (oscillations as f64 * w.period_s / dt).round() as usize;
    // Metres of normal offset per unit of coupling at steady state: the follower's
    // acceleration gains scale_C * C (eq. 4), the attractor answers with K / tau^2 per metre.
    let tau = w.period_s / std::f64::consts::TAU;
    let metres_per_coupling =
        w.coupling_scale * tau * tau / learned.pattern.config().gains.stiffness;
    let touchdown_rate = w.touchdown_speed_m_s / metres_per_coupling;
    let mut records = Vec::with_capacity(w.executions * (approach_ticks + wiping_ticks));
    let limit = w.force_limit();
    let mut obs = Observation::default();
    let mut tau = JointVector::zeros();
    let mut stopped_reason = String::new();
    let mut steps = 0usize;
    let mut sim_time = 0.0;
    let mut lwpr_input = DVector::zeros(2);
    let mut samples: Vec<(Vector2<f64>, f64)> = Vec::with_capacity(wiping_ticks / TRAIN_EVERY + 1);
    let wall = Instant::now();

    'executions: for execution in 0..w.executions {
        sim.reset();
        if let Some(q) = sc.scene.initial_q {
            sim.set_arm_posture(&q.into());
        }
        // What the controller saw of the surface while the motion was trained.
        sim.place_surface(sc.surface.trained_tilt_deg.to_radians(), 0.0);
        sim.observe(&mut obs);
        let trained_pose = obs.surface.pose;
        let (tilt0, shift0, _, _) = sc.surface.motion_at(0.0);
        sim.place_surface(tilt0, shift0);
        sim.observe(&mut obs);
        let perceived = |obs: &Observation| -> (Isometry3<f64>, Vector3<f64>, Vector3<f64>) {
            if sc.surface.perceived {
                (obs.surface.pose, obs.surface.linvel, obs.surface.angvel)
            } else {
                (trained_pose, Vector3::zeros(), Vector3::zeros())
            }
        };
        let (pose0, _, _) = perceived(&obs);
        let mut leader_dmp = VirtualLeader::new(pose0, VirtualLeaderConfig::default());
        let start_pose = obs.tcp;
        let relative = pose0.rotation.inverse()
            * aligned_orientation(&start_pose.rotation, &(pose0.rotation * Vector3::z()));
        // The orientation-relationship DMP: q_tool = q_leader * q_rel, q_rel attracted to the
        // pad-against-the-surface relation (the demonstration has no orientation, so its
        // forcing term is zero).
        let mut orientation =
            OrientationRelationshipDmp::new(QuaternionDmp::new(QuaternionDmpConfig::default()));
        orientation
            .relative_mut()
            .reset(&relative, &Vector3::zeros(), &relative);
        let mut anchor = learned.anchor.clone();
        let path_start = DVector::from_vec(vec![w.path_start_m[0], w.path_start_m[1], 0.0]);
        let path_end = DVector::from_vec(vec![w.path_end_m[0], w.path_end_m[1], 0.0]);
        anchor.reset(&path_start, &DVector::zeros(3), &path_end);
        anchor.set_tau(oscillations as f64 * w.period_s);
        let mut pattern = learned.pattern.clone();
        let hover = Vector3::new(0.0, 0.0, w.hover_m);
        // The pattern's normal attractor starts at the hover height and comes down to the
        // believed surface at the touch-down speed, so the pad meets the surface, known or
        // not, no faster than that.
        let mut pattern_anchor = DVector::from_vec(vec![0.0, 0.0, w.hover_m]);
        pattern.set_anchor(&pattern_anchor);
        pattern.reset(
            &DVector::from_column_slice((learned.pattern_start + hover).as_slice()),
            &DVector::from_column_slice(learned.pattern_start_velocity.as_slice()),
            0.0,
        );
        let start_local = vec3(anchor.position()) + learned.pattern_start + hover;
        let controller_impedance = CartesianImpedance::new(sc.impedance.gains(), obs.q);
        let mut force_ctrl = force_controller(w, w.period_s);
        let mut filter = LowPass::new(sc.wrist.lowpass_hz, dt);
        let use_learned = lwpr.as_ref().is_some_and(|m| m.num_receptive_fields() > 0);
        let mut period: u32 = 0;
        // C starts from zero in every execution and, in the touch-down period, changes
        // no faster than the touch-down rate (the learned value is reached that way).
        let mut last_coupling = 0.0;
        let mut last_phase = pattern.phase();
        let mut last_point = Point3::origin();
        // Contact as the controller knows it: from the wrist force, never from MuJoCo.
        let mut contact_felt = false;
        samples.clear();

        for tick in 0..approach_ticks + wiping_ticks {
            let (tilt, shift, _, _) = sc.surface.motion_at(tick as f64 * dt);
            sim.set_surface_servo(tilt, shift);
            sim.observe(&mut obs);
            let truth = sim.contact_truth(last_point);
            last_point = truth.point;
            let (pose, linvel, angvel) = perceived(&obs);
            let leader = *leader_dmp.step(dt, &pose, &linvel, &angvel);
            let normal = leader.pose.rotation * Vector3::z();
            let force_sensor = comp.normal_force(&obs.wrist_force, &obs.wrist_frame, &normal);
            let force_filtered = filter.update(force_sensor);
            contact_felt |= force_filtered > 0.2 * w.force_target_n;
            // The period this tick belongs to (the phase at its start).
            let tick_period = period;
            let tool_leader = leader
                .pose
                .inverse_transform_point(&Point3::from(obs.tcp.translation.vector));
            let u = Vector2::new(tool_leader.x, tool_leader.y);

            let (target, coupling, predicted, desired) = if tick < approach_ticks {
                // Approach: from the start pose to above the pattern's first point.
                let above = leader.pose * Point3::from(start_local);
                let target = PoseTarget::at_rest(approach_pose(
                    &start_pose,
                    &above,
                    &(leader.pose.rotation * relative),
                    (tick + 1) as f64 / approach_ticks as f64,
                ));
                (target, f64::NAN, f64::NAN, start_local)
            } else {
                // Eq. 5/6: learned coupling at u plus the force controller's correction.
                let predicted = match (&lwpr, use_learned) {
                    (Some(m), true) => {
                        lwpr_input[0] = u.x;
                        lwpr_input[1] = u.y;
                        m.predict(&lwpr_input)
                    }
                    _ => 0.0,
                };
                let delta = force_ctrl.update(force_filtered, &u, dt);
                let mut coupling = predicted + delta;
                if tick_period == 0 {
                    // Touch-down: C may change no faster than the touch-down speed allows;
                    // the controller's state follows the limited value (no wind-up).
                    let max_step = touchdown_rate * dt;
                    let limited =
                        coupling.clamp(last_coupling - max_step, last_coupling + max_step);
                    if limited != coupling {
                        coupling = limited;
                        force_ctrl.set_coupling(coupling - predicted);
                    }
                }
                last_coupling = coupling;
                if pattern_anchor[2] > 0.0 {
                    pattern_anchor[2] = (pattern_anchor[2] - w.touchdown_speed_m_s * dt).max(0.0);
                    pattern.set_anchor(&pattern_anchor);
                }
                // Eq. 4 in the leader frame: C along the inward normal.
                pattern.step_with_coupling(dt, &[0.0, 0.0, -coupling], w.coupling_scale);
                anchor.step(dt);
                if pattern.phase() < last_phase - std::f64::consts::PI {
                    period += 1;
                    force_ctrl.end_pass();
                }
                last_phase = pattern.phase();
                let mut v = [0.0; 3];
                anchor.velocity_into(&mut v);
                let anchor_position = vec3(anchor.position());
                let anchor_frame = LeaderState {
                    pose: Isometry3::from_parts(
                        Translation3::from(anchor_position),
                        Default::default(),
                    ),
                    linear_velocity: Vector3::from(v),
                    angular_velocity: Vector3::zeros(),
                    linear_acceleration: vec3(anchor.acceleration().rows(0, 3)),
                    angular_acceleration: Vector3::zeros(),
                };
                pattern.velocity_into(&mut v);
                let pattern_kin = PointKinematics {
                    position: vec3(pattern.position()),
                    velocity: Vector3::from(v),
                    acceleration: vec3(pattern.acceleration().rows(0, 3)),
                };
                let local = transport(&anchor_frame, &pattern_kin);
                let world = transport(&leader, &local);
                orientation.step(dt);
                let rot = orientation.follower_orientation(&leader.pose.rotation);
                let mut twist = Vector6::zeros();
                twist.fixed_rows_mut::<3>(0).copy_from(&world.velocity);
                twist.fixed_rows_mut::<3>(3).copy_from(
                    &orientation
                        .follower_angular_velocity(&leader.pose.rotation, &leader.angular_velocity),
                );
                let mut accel = Vector6::zeros();
                accel.fixed_rows_mut::<3>(0).copy_from(&world.acceleration);
                let target = PoseTarget {
                    pose: Isometry3::from_parts(Translation3::from(world.position), rot),
                    twist,
                    acceleration: accel,
                    wrench: Vector6::zeros(),
                };
                // Train on the counted periods only: in the touch-down period C is still
                // rising toward the surface's value.
                if contact_felt && tick_period >= 1 && tick % TRAIN_EVERY == 0 {
                    samples.push((u, coupling));
                }
                (target, coupling, predicted, local.position)
            };
            controller_impedance.torques_into(&obs, &target, &mut tau);
            let clipped = sim.apply_torques(&tau);
            let path_error =
                Vector2::new(tool_leader.x - desired.x, tool_leader.y - desired.y).norm() * 1e3;
            records.push(TickRecord {
                execution: execution as u32,
                period: tick_period,
                coupling,
                coupling_predicted: predicted,
                desired_x: desired.x,
                desired_y: desired.y,
                desired_z: desired.z,
                path_error_mm: if tick_period > 0 {
                    path_error
                } else {
                    f64::NAN
                },
                surface_height: if truth.in_contact {
                    leader.pose.inverse_transform_point(&truth.point).z
                } else {
                    f64::NAN
                },
                ..TickRecord::measured(
                    &obs,
                    &truth,
                    w.force_target_n,
                    force_sensor,
                    force_filtered,
                    clipped,
                )
            });
            if let Some(pb) = progress {
                pb.inc(1);
            }
            if force_filtered > limit {
                stopped_reason = format!(
                    "force limit {limit:.1} N exceeded (wrist sensor {force_filtered:.1} N) at t={:.3} s of execution {execution}",
                    obs.time
                );
                steps += tick * sim.substeps();
                sim_time += sim.time();
                break 'executions;
            }
            if let Err(e) = sim.advance() {
                stopped_reason = format!("{e} (execution {execution})");
                steps += (tick + 1) * sim.substeps();
                sim_time += sim.time();
                break 'executions;
            }
        }
        steps += (approach_ticks + wiping_ticks) * sim.substeps();
        sim_time += sim.time();
        // Learn the coupling over the contact position from this execution (Sec. IV-B).
        if let (Some(m), true) = (lwpr.as_mut(), w.learn) {
            for (u, c) in &samples {
                lwpr_input[0] = u.x;
                lwpr_input[1] = u.y;
                m.update(&lwpr_input, *c);
            }
        }
    }
    let wall_time = wall.elapsed().as_secs_f64();
    let summary = metrics::summarize(
        &records,
        RunInfo {
            scenario: &ls.name,
            settle_time_s: sc.settle_time_s,
            steps,
            sim_time_s: sim_time,
            wall_time_s: wall_time,
            stopped_reason,
        },
    );
    let periods = metrics::periods(&records);
    let coupling_model = match (&lwpr, w.save_coupling_model) {
        (Some(m), true) => Some(
            m.to_json()
                .map_err(|e| format!("saving the coupling model: {e:?}"))?,
        ),
        _ => None,
    };
    Ok(RunOutput {
        records,
        summary,
        periods,
        coupling_model,
        demonstration: learned.demonstration,
    })
}
