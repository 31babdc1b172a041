//! Nothing allocates in the control loop: every wiping method's `tick` (approach,
//! touch-down, counted periods with their period changes and training samples, a second
//! execution that predicts from what the first one learned, and a third that predicts from
//! the coupling's detail model too) and the press controller's allocate nothing. Counted by a global allocator on this thread.

#[path = "../../cc-dmp/tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

use cc_dmp::Demonstration;
use controllers::wiping::{
    ccdmp, CcDmpWiping, CouplingMemory, ImpedancePi, LeaderFrame, PhaseTable, WipingConfig,
    WipingPrimitives, WipingSetup, WorldDmpForce,
};
use controllers::{
    Command, Controller, ImpedanceGains, Observation, PressConfig, PressController, RobotInfo,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn robot() -> RobotInfo {
    RobotInfo {
        control_dt: 0.002,
        tool_mass: 0.4,
        gravity: Vector3::new(0.0, 0.0, -9.81),
        tool_com: Vector3::new(0.0, 0.0, 0.05),
        tcp_offset: Vector3::new(0.0, 0.0, 0.09),
    }
}

fn setup() -> WipingSetup {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/demos/wiping_circles.csv");
    let demo = Demonstration::from_csv_path(file).unwrap();
    let config = WipingConfig::default();
    WipingSetup {
        primitives: WipingPrimitives::learn(&demo, config.period_s, config.amplitude_m).unwrap(),
        config,
        impedance: ImpedanceGains::default(),
        approach_time_s: 1.5,
        lowpass_hz: 50.0,
        robot: robot(),
        leader: None,
    }
}

/// An observation of a pad pressing on a horizontal surface with `force` N (the wrist
/// reading includes the tool's weight, as a real one does).
fn observation(t: f64, force: f64) -> Observation {
    let m = robot().tool_mass;
    Observation {
        time: t,
        tcp: Isometry3::from_parts(
            Translation3::new(0.5 + 0.01 * t.sin(), 0.01 * t.cos(), 0.3),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
        ),
        wrist_force: Vector3::new(0.0, 0.0, 9.81 * m - force),
        ..Observation::default()
    }
}

/// Allocations made by `ticks` ticks of three executions (learning in between): the wrist
/// reads free air during the first `approach` ticks (where the controllers tare it), then a
/// press of about 5 N.
fn tick_allocations(c: &mut dyn Controller, approach: usize, ticks: usize) -> usize {
    let mut command = Command::default();
    let mut total = 0;
    for execution in 0..3 {
        c.reset(execution, &observation(0.0, 0.0)).unwrap();
        let obs: Vec<Observation> = (0..ticks)
            .map(|k| {
                let t = k as f64 * 0.002;
                let force = if k < approach {
                    0.0
                } else {
                    5.0 + (3.0 * t).sin()
                };
                observation(t, force)
            })
            .collect();
        total += allocations(|| {
            for o in &obs {
                c.tick(o, &mut command);
            }
        });
        c.end_execution().unwrap();
    }
    total
}

#[test]
fn no_controller_allocates_in_its_tick() {
    // The counter works.
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
    let s = setup();
    // Approach (750 ticks), the touch-down period and two counted periods.
    let ticks = s.approach_ticks() + 3 * 1000;
    let w = &s.config;
    let table = PhaseTable::new(
        w.ilc_bins_per_period,
        w.ilc_gain,
        w.ilc_smoothing_bins,
        s.oscillations(),
    );
    let coupling = w.fixed_offset_depth_m / s.metres_per_coupling();
    let mut controllers: Vec<(&str, Box<dyn Controller>)> = vec![
        (
            "ccdmp_lwpr_detail",
            Box::new(CcDmpWiping::new(
                s.clone(),
                CouplingMemory::Lwpr {
                    model: ccdmp::new_coupling_model(&s, true),
                    learn: true,
                },
            )),
        ),
        (
            "ccdmp_lwpr",
            Box::new(CcDmpWiping::new(
                s.clone(),
                CouplingMemory::Lwpr {
                    model: ccdmp::new_coupling_model(&s, false),
                    learn: true,
                },
            )),
        ),
        (
            "world_dmp_lwpr",
            Box::new(
                CcDmpWiping::new(
                    s.clone(),
                    CouplingMemory::Lwpr {
                        model: ccdmp::new_coupling_model(&s, false),
                        learn: true,
                    },
                )
                .with_frame(LeaderFrame::FixedAtStart),
            ),
        ),
        ("impedance_pi", Box::new(ImpedancePi::new(s.clone()))),
        (
            "ccdmp",
            Box::new(CcDmpWiping::new(s.clone(), CouplingMemory::Cold)),
        ),
        (
            "phase_ilc",
            Box::new(CcDmpWiping::new(
                s.clone(),
                CouplingMemory::Phase { table, learn: true },
            )),
        ),
        (
            "fixed_offset",
            Box::new(CcDmpWiping::new(
                s.clone(),
                CouplingMemory::Fixed { coupling },
            )),
        ),
        ("world_dmp_force", Box::new(WorldDmpForce::new(s.clone()))),
        (
            "press",
            Box::new(PressController::new(
                PressConfig {
                    force_target_n: 5.0,
                    contact_point_m: [0.0, 0.0],
                    start_height_m: 0.02,
                    kp: 2e-4,
                    ki: 5e-3,
                    max_speed_m_s: 0.03,
                },
                ImpedanceGains::default(),
                1.5,
                50.0,
                robot(),
            )),
        ),
    ];
    for (name, c) in controllers.iter_mut() {
        assert_eq!(
            tick_allocations(c.as_mut(), s.approach_ticks(), ticks),
            0,
            "{name}"
        );
        // The ticks reached the counted periods (so training samples were taken).
        assert!(c.telemetry().period >= 2 || *name == "press", "{name}");
    }
    // Learning happened: the later executions of ccdmp_lwpr_detail predict a coupling, and
    // the detail model was fitted (it refines from the second execution on, the surface being
    // at rest, so the third predicted from it).
    let lwpr = controllers[0].1.telemetry();
    assert!(lwpr.coupling_predicted.abs() > 0.0, "{lwpr:?}");
    let saved = controllers[0].1.learned_state().unwrap().unwrap();
    let model = controllers::wiping::memory::CouplingModel::from_json(&saved).unwrap();
    let detail = model.detail.expect("a detail model");
    assert!(detail.num_receptive_fields() > 0);
}
