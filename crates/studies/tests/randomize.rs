//! Randomised worlds (`[randomize]`), the model the controller holds against the simulated
//! arm, and the report over seeds: sharded and merged, it equals the report run at once.

use std::path::PathBuf;

use control_loop::{ModelMismatch, ModelOverrides, Observation, Rates, Simulation};
use scenario::randomize::{self, RandomizeConfig};
use scenario::{self, Override};

fn file(name: &str) -> PathBuf {
    scenario::project_root()
        .join("scenarios")
        .join(format!("{name}.toml"))
}

fn set(path: &str, v: impl Into<toml::Value>) -> Override {
    (path.to_string(), v.into())
}

#[test]
fn a_scenario_without_the_table_draws_no_world() {
    let ls = scenario::load(&file("wipe_translating")).unwrap();
    assert!(ls.world.is_none());
    let ls = scenario::load_with_overrides(
        &file("wipe_translating"),
        &[set("randomize.preset", "none")],
    )
    .unwrap();
    assert!(ls.world.is_none());
    // A range of zero width still randomises (a stress at the top of a range).
    let ls = scenario::load_with_overrides(
        &file("wipe_translating"),
        &[set(
            "randomize.friction",
            toml::Value::Array(vec![0.5.into(), 0.5.into()]),
        )],
    )
    .unwrap();
    assert_eq!(ls.scenario.scene.friction, Some(0.5));
}

#[test]
fn a_world_is_a_function_of_its_seed_and_lies_within_its_ranges() {
    let c = RandomizeConfig::standard();
    let within = |x: f64, [lo, hi]: [f64; 2]| (lo..=hi).contains(&x);
    let mut tilts = Vec::new();
    for seed in 1..=200 {
        let w = randomize::draw(&c, seed);
        assert_eq!(w, randomize::draw(&c, seed), "seed {seed} draws one world");
        assert!(within(w.tilt_offset_deg, [-2.0, 2.0]));
        assert!(within(w.shift_offset_m, [-0.005, 0.005]));
        assert!(within(w.friction.unwrap(), [0.3, 0.8]));
        assert!(within(w.model.pad_stiffness_scale.unwrap(), [0.8, 1.2]));
        let m = w.model.mismatch.unwrap();
        assert!(m.link_mass_scale.iter().all(|&k| within(k, [0.9, 1.1])));
        assert!(within(m.tool_mass_scale, [0.9, 1.1]));
        let f = w.model.joint_frictionloss_nm.unwrap();
        for (fi, pi) in f.iter().zip(randomize::PANDA_COULOMB_NM) {
            assert!(within(*fi, [0.5 * pi, pi]));
        }
        assert!(w
            .posture_offset_rad
            .iter()
            .all(|&d| within(d, [-0.05, 0.05])));
        let (bias_mm, bias_deg, rate) = w.tracker;
        assert!(within(bias_mm.unwrap(), [0.0, 2.0]) && within(bias_deg.unwrap(), [0.0, 1.0]));
        assert!(within(rate.unwrap(), [0.0, 0.2]));
        // Each execution meets the motion at its own phase.
        let phases: Vec<(f64, f64)> = (0..4)
            .map(|e| (w.motion_phase(e).tilt_rad, w.motion_phase(e).shift_rad))
            .collect();
        for (i, p) in phases.iter().enumerate() {
            assert!(within(p.0, [0.0, std::f64::consts::TAU]));
            assert!(
                phases[..i].iter().all(|q| q != p),
                "seed {seed}: {phases:?}"
            );
        }
        tilts.push(w.tilt_offset_deg);
    }
    // Uniform over [-2, 2]: mean 0, sd 4/sqrt(12) = 1.15; the mean of 200 within 4 sd
    // (0.33) of 0, and both halves of the range drawn.
    let mean = tilts.iter().sum::<f64>() / tilts.len() as f64;
    assert!(mean.abs() < 0.33, "mean tilt offset {mean}");
    assert!(tilts.iter().any(|&t| t > 1.0) && tilts.iter().any(|&t| t < -1.0));
}

#[test]
fn the_drawn_world_is_written_into_the_scenario() {
    let plain = scenario::load(&file("wipe_translating")).unwrap().scenario;
    let ls = scenario::load_with_overrides(
        &file("wipe_translating"),
        &[set("randomize.preset", "standard"), set("sensing.seed", 3)],
    )
    .unwrap();
    let w = ls.world.as_ref().unwrap();
    assert_eq!(w.seed, 3, "the world's seed is the sensing seed");
    let s = &ls.scenario.surface;
    assert!((s.tilt_deg - plain.surface.tilt_deg - w.tilt_offset_deg).abs() < 1e-12);
    let (amplitude, frequency) = w.motion_scale;
    assert!((s.shift_amplitude_m - plain.surface.shift_amplitude_m * amplitude).abs() < 1e-15);
    assert!((s.shift_frequency_hz - plain.surface.shift_frequency_hz * frequency).abs() < 1e-15);
    assert_eq!(ls.scenario.scene.friction, w.friction);
    // A scenario that names its friction keeps it: a friction study stays one.
    let mu08 = scenario::load_with_overrides(
        &file("wipe_flat_mu08"),
        &[set("randomize.preset", "standard")],
    )
    .unwrap();
    assert_eq!(mu08.scenario.scene.friction, Some(0.8));
    assert_eq!(Some(ls.scenario.sensing.perception.bias_mm), w.tracker.0);
    // A bad range names its field.
    let err = scenario::load_with_overrides(
        &file("wipe_flat"),
        &[set(
            "randomize.friction",
            toml::Value::Array(vec![0.8.into(), 0.3.into()]),
        )],
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("randomize.friction"), "{err}");
}

fn load(mismatch: Option<ModelMismatch>, frictionloss: Option<[f64; 7]>) -> Simulation {
    let model = scenario::project_root().join("models/wiping_scene.xml");
    let overrides = ModelOverrides {
        mismatch,
        joint_frictionloss_nm: frictionloss,
        ..Default::default()
    };
    Simulation::load_with_overrides(
        &model,
        Rates {
            physics_hz: 1000.0,
            control_hz: 1000.0,
        },
        &overrides,
    )
    .unwrap()
}

/// The controller's mass matrix, bias forces and tool load are the MJCF's where the
/// simulated arm is heavier; the simulated arm's own are not.
#[test]
fn the_controller_holds_the_nominal_model_while_the_arm_differs() {
    let heavier = ModelMismatch {
        link_mass_scale: [1.1; 7],
        tool_mass_scale: 1.1,
        tool_com_shift_m: [0.005, 0.0, 0.0],
    };
    let mut nominal = load(None, None);
    let mut mismatched = load(Some(heavier), None);
    let q = control_loop::JointVector::from([0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.6]);
    let (mut a, mut b) = (Observation::default(), Observation::default());
    for sim in [&mut nominal, &mut mismatched] {
        sim.set_arm_posture(&q);
    }
    nominal.observe(&mut a);
    mismatched.observe(&mut b);
    assert!(
        (a.mass - b.mass).abs().max() < 1e-12,
        "the controller's mass matrix"
    );
    assert!(
        (a.bias - b.bias).abs().max() < 1e-12,
        "the controller's bias forces"
    );
    assert_eq!(nominal.tool_geometry(), mismatched.tool_geometry());
    // The simulated arm is heavier: under the same (zero) torques it falls faster.
    let zero = control_loop::JointVector::zeros();
    for sim in [&mut nominal, &mut mismatched] {
        sim.apply_torques(&zero);
        sim.advance().unwrap();
    }
    nominal.observe(&mut a);
    mismatched.observe(&mut b);
    assert!(
        (a.dq - b.dq).abs().max() > 1e-4,
        "{:?} against {:?}",
        a.dq,
        b.dq
    );
    // Joint friction is written into the simulated arm.
    let rough = load(None, Some(randomize::PANDA_COULOMB_NM));
    let dofs = rough.ids().arm_dof;
    let loss = rough.scene().model().dof_frictionloss();
    for (i, &d) in dofs.iter().enumerate() {
        assert_eq!(loss[d], randomize::PANDA_COULOMB_NM[i]);
    }
}

/// A small report over 2 seeds, sharded in two into one folder and then run unsharded
/// there (the README's Slurm path), equals the same report run at once, in every column
/// but the wall-clock ones; every cell runs once per seed. The cells keep what the tables
/// and the transfer stage read, and the one named in `keep_records` its full records.
#[test]
fn a_sharded_report_merges_to_the_unsharded_one() {
    let tmp = tempfile::tempdir().unwrap();
    let settings = |shard: Option<studies::sweep::Shard>| studies::report::Settings {
        seeds: 2,
        shard,
        force: false,
        jobs: Some(2),
        base: vec![set("wiping.executions", 2), set("wiping.periods", 3)],
        scenarios: Some(vec!["wipe_incline_10deg_unknown".into()]),
        methods: Some(vec![
            controllers::wiping::Method::CcdmpLwpr,
            controllers::wiping::Method::FixedOffset,
        ]),
        outside: Vec::new(),
        keep_records: vec![KEPT.into()],
    };
    let once = tmp.path().join("once");
    let whole = studies::report::run(&once, &settings(None)).unwrap();
    assert!(whole.failed.is_empty(), "{:?}", whole.failed);
    let sharded = tmp.path().join("sharded");
    for index in 0..2 {
        let shard = studies::sweep::Shard { index, count: 2 };
        let r = studies::report::run(&sharded, &settings(Some(shard))).unwrap();
        assert!(r.files.is_empty(), "a shard writes only its cells");
    }
    let merged = studies::report::run(&sharded, &settings(None)).unwrap();
    let read =
        |dir: &std::path::Path| studies::sweep::Table::read(&dir.join("summary.csv")).unwrap();
    let (a, b) = (read(&once), read(&sharded));
    assert_eq!(a.header, b.header);
    assert_eq!(a.rows.len(), b.rows.len());
    let wall: Vec<usize> = a
        .header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("wall_time"))
        .map(|(i, _)| i)
        .collect();
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        for (i, (x, y)) in ra.iter().zip(rb).enumerate() {
            if !wall.contains(&i) {
                assert_eq!(x, y, "column {}", a.header[i]);
            }
        }
    }
    // 2 methods x 2 seeds on the scenario, 5 transfer cases warm and cold, 1 ideal run
    // each, 3 stresses.
    assert_eq!(a.rows.len(), 4 + 5 * 2 * 2 * 2 + 2 + 3 * 4);
    let seeds = a.distinct("seed");
    assert_eq!(seeds, ["1", "2"]);
    assert!(merged.markdown.contains("## Stress: physics"));
    assert!(studies::sweep::Table::read(&sharded.join("aggregate.csv")).is_ok());
    let files_in = |stage: &str, id: &str| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(once.join(stage).join("cells").join(id))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| !n.starts_with('.'))
            .collect();
        v.sort();
        v
    };
    let files = |id: &str| files_in("stage-scenarios", id);
    let tables = [
        "coupling_model.json",
        "executions.csv",
        "inputs.toml",
        "periods.csv",
        "run.json",
        "summary.csv",
    ];
    assert_eq!(files("ccdmp_lwpr__wipe_incline_10deg_unknown__s2"), tables);
    // The learned model only where the transfer stage reads it: a transfer case's and a
    // stress case's cells keep the rest.
    for (stage, id) in [
        ("stage-transfer", "ccdmp_lwpr__transfer_faster__s2"),
        (
            "stage-stress-physics",
            "ccdmp_lwpr__wipe_incline_10deg_unknown_physics__s1",
        ),
    ] {
        assert_eq!(files_in(stage, id), tables[1..], "{stage}/{id}");
    }
    let kept = files(KEPT);
    for f in ["timeseries.csv", "plot.svg", "scene.mjb", "frames.csv"] {
        assert!(kept.contains(&f.to_string()), "{f}: {kept:?}");
    }
}

/// The cell of the small report that keeps its full records.
const KEPT: &str = "ccdmp_lwpr__wipe_incline_10deg_unknown__s1";
