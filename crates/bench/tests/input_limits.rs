//! Input limits: inputs that once crashed or hung the runner are refused before a run
//! starts, with the field named, a non-zero exit and nothing written; and no scenario text,
//! however malformed, makes the loader panic (a property test over random documents built
//! from the schema).

use std::process::Command;

use proptest::prelude::*;

/// Runs `bench run wipe_flat --set S1 --set S2 ... --out OUT` and returns (exit code,
/// stderr, whether OUT exists afterwards).
fn run_with(sets: &str) -> (Option<i32>, String, bool) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_bench"));
    cmd.args(["run", "wipe_flat"]);
    for set in sets.split(' ') {
        cmd.args(["--set", set]);
    }
    let run = cmd.arg("--out").arg(&out).output().unwrap();
    (
        run.status.code(),
        String::from_utf8_lossy(&run.stderr).into_owned(),
        out.exists(),
    )
}

/// The three inputs of issue 11: a hundred million periods (once a failed allocation,
/// exit 134), a 10 MHz physics rate (once minutes with no sign of progress), a target of
/// 10^9 N (once a run that exited 0).
#[test]
fn oversized_and_absurd_runs_are_refused_before_they_start() {
    for (set, field) in [
        ("wiping.periods=100000000", "wiping.periods"),
        ("scene.physics_hz=1e7", "scene.physics_hz"),
        ("wiping.force_target_n=1e9", "wiping.force_target_n"),
        // Every field within its range, the whole run too long: 100 x 10 000 periods of 2 s.
        (
            "wiping.executions=100 wiping.periods=10000",
            "physics steps",
        ),
        // A value of the wrong type, among valid overrides: the message blames that
        // override (a value decoded without its path once said only "expected f64").
        (
            "wiping.periods=4 wiping.k_c=abc",
            "--set wiping.k_c=\"abc\": invalid type",
        ),
        (
            "wiping.periods=-3",
            "--set wiping.periods=-3: invalid value: integer `-3`, expected usize (in the scenario",
        ),
    ] {
        let (code, stderr, written) = run_with(set);
        println!("{set}: exit {code:?}: {}", stderr.trim());
        assert_eq!(code, Some(1), "{set}: {stderr}");
        assert!(
            stderr.contains(field),
            "{set}: the message names {field}: {stderr}"
        );
        assert!(!written, "{set}: nothing is written");
    }
}

/// One value of any TOML type, with numbers of every magnitude and sign, NaN and infinity.
fn any_value() -> impl Strategy<Value = String> {
    prop_oneof![
        // Plausible values, so that many documents are accepted and reach the controller.
        4 => (0.0f64..3.0).prop_map(|v| format!("{v}")),
        2 => (1u64..8).prop_map(|v| v.to_string()),
        1 => (-1e12f64..1e12).prop_map(|v| format!("{v:e}")),
        1 => (-10.0f64..10.0).prop_map(|v| format!("{v}")),
        1 => (0u64..1_000_000_000_000).prop_map(|v| v.to_string()),
        1 => (-5i64..5).prop_map(|v| v.to_string()),
        1 => Just("nan".to_string()),
        1 => Just("inf".to_string()),
        1 => Just("-inf".to_string()),
        1 => Just("true".to_string()),
        1 => Just("\"ccdmp_lwpr\"".to_string()),
        1 => Just("\"ideal\"".to_string()),
        1 => Just("\"x\"".to_string()),
        1 => prop::collection::vec(-1.0f64..1.0, 0..4).prop_map(|v| format!(
            "[{}]",
            v.iter()
                .map(std::string::ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        )),
    ]
}

/// The schema's fields, table by table (and a few misspelt ones).
const FIELDS: &[(&str, &[&str])] = &[
    (
        "",
        &["description", "duration_s", "settle_time_s", "durationn"],
    ),
    (
        "scene",
        &[
            "physics_hz",
            "control_hz",
            "approach_time_s",
            "friction",
            "solreffriction",
            "pad_stiffness_n_per_m",
            "rig_pivot_m",
            "initial_q",
        ],
    ),
    (
        "surface",
        &[
            "tilt_deg",
            "shift_m",
            "tilt_amplitude_deg",
            "tilt_frequency_hz",
            "shift_amplitude_m",
            "shift_frequency_hz",
            "perceived",
            "trained_tilt_deg",
        ],
    ),
    (
        "wiping",
        &[
            "method",
            "force_target_n",
            "force_limit_n",
            "executions",
            "periods",
            "period_s",
            "amplitude_m",
            "path_start_m",
            "path_end_m",
            "hover_m",
            "touchdown_speed_m_s",
            "k_c",
            "k_f",
            "d_f",
            "force_rate",
            "coupling_scale",
            "learn",
            "lwpr_init_d",
            "lwpr_update_d",
            "lwpr_detail_d",
            "lwpr_detail_lambda",
            "lwpr_input_range_m",
            "lwpr_init_lambda",
            "lwpr_final_lambda",
            "align_gain",
            "align_limit_deg",
            "align_cutoff_hz",
            "ilc_bins_per_period",
            "ilc_gain",
            "ilc_smoothing_bins",
            "ilc_lead_s",
            "world_kp_m_per_n",
            "world_ki_m_per_ns",
            "world_rate_limit_m_s",
            "impedance_pi_kp_m_per_n",
            "impedance_pi_ki_m_per_ns",
            "impedance_pi_rate_limit_m_s",
            "impedance_pi_normal_blend",
            "impedance_pi_filter_accel_m_s2",
            "fixed_offset_depth_m",
        ],
    ),
    (
        "press",
        &[
            "force_target_n",
            "contact_point_m",
            "start_height_m",
            "kp",
            "ki",
            "max_speed_m_s",
        ],
    ),
    (
        "impedance",
        &[
            "translational_stiffness",
            "rotational_stiffness",
            "damping_ratio",
            "nullspace_stiffness",
            "nullspace_damping",
        ],
    ),
    ("wrist", &["lowpass_hz"]),
    (
        "sensing",
        &[
            "preset",
            "seed",
            "command_delay_ticks",
            "wrist.noise_force_n",
            "wrist.latency_ms",
            "wrist.rate_hz",
            "perception.latency_ms",
            "perception.velocity_window",
            "perception.rate_hz",
            "encoders.resolution_rad",
        ],
    ),
];

/// A random scenario document: a task table (or both, or none) and random fields.
fn any_document() -> impl Strategy<Value = String> {
    let field = (0..FIELDS.len()).prop_flat_map(|t| (Just(t), 0..FIELDS[t].1.len(), any_value()));
    (0u8..8, prop::collection::vec(field, 0..5)).prop_map(|(task, fields)| {
        let mut tables: Vec<(String, Vec<String>)> = FIELDS
            .iter()
            .map(|(name, _)| (name.to_string(), Vec::new()))
            .collect();
        for (t, f, v) in fields {
            tables[t].1.push(format!("{} = {v}", FIELDS[t].1[f]));
        }
        // Mostly one task table (wiping or press), sometimes both or none.
        let task = [0, 0, 0, 0, 1, 1, 2, 3][task as usize];
        match task {
            0 => tables[3].1.push("force_target_n = 5.0".into()),
            1 => {
                tables[4].1.push("force_target_n = 5.0".into());
                tables[0].1.push("duration_s = 3.0".into());
            }
            2 => {
                tables[3].1.push("force_target_n = 5.0".into());
                tables[4].1.push("force_target_n = 5.0".into());
            }
            _ => {}
        }
        let mut text = String::new();
        for (name, lines) in &tables {
            if name.is_empty() {
                for l in lines {
                    text.push_str(l);
                    text.push('\n');
                }
            }
        }
        for (name, lines) in &tables {
            if !name.is_empty() && (!lines.is_empty() || name == "wiping" && task == 0) {
                text.push_str(&format!("[{name}]\n"));
                for l in lines {
                    text.push_str(l);
                    text.push('\n');
                }
            }
        }
        text
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, ..ProptestConfig::default() })]

    /// Loading never panics: a document is accepted or refused with a message, and an
    /// accepted scenario also builds its sensor models and its controller (the
    /// demonstration learned, the primitives scaled) without panicking.
    #[test]
    fn no_scenario_document_panics_the_loader(text in any_document()) {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("fuzz.toml");
        std::fs::write(&file, &text).unwrap();
        match scenario::load(&file) {
            Ok(ls) => {
                let robot = controllers::RobotInfo {
                    control_dt: 1.0 / ls.scenario.scene.control_hz,
                    tool_mass: 0.3,
                    gravity: nalgebra::Vector3::new(0.0, 0.0, -9.81),
                    tool_com: nalgebra::Vector3::new(0.0, 0.0, 0.05),
                    tcp_offset: nalgebra::Vector3::new(0.0, 0.0, 0.09),
                };
                // The sensor models and the fieldbus allocate their histories from the
                // sensing fields.
                let _ = control_loop::Sensors::new(ls.scenario.sensing, robot.control_dt);
                let _ = control_loop::CommandDelay::new(ls.scenario.sensing.command_delay_ticks);
                let _ = harness::ready::scenario_controller(&ls, robot);
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}

/// The generator is not a test that cannot fail: a good share of its documents is accepted
/// (and so reaches the controller's construction), and a good share is refused.
#[test]
fn the_generated_documents_are_both_accepted_and_refused() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = any_document();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("doc.toml");
    let (mut accepted, n) = (0, 1000);
    for _ in 0..n {
        let text = strategy.new_tree(&mut runner).unwrap().current();
        std::fs::write(&file, &text).unwrap();
        accepted += usize::from(scenario::load(&file).is_ok());
    }
    println!("{accepted} of {n} generated documents accepted");
    assert!(
        (n / 10..n * 9 / 10).contains(&accepted),
        "{accepted} of {n}"
    );
}

/// A scenario file that itself does not decode is reported as such: the valid override
/// beside it is not blamed.
#[test]
fn a_broken_file_is_not_blamed_on_a_valid_override() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("broken.toml");
    std::fs::write(&file, "[wiping]\nk_c = \"abc\"\n").unwrap();
    let set = ("wiping.periods".to_string(), toml::Value::Integer(4));
    let Err(err) = scenario::load_with_overrides(&file, &[set]) else {
        panic!("the file is refused");
    };
    let err = err.to_string();
    assert!(err.contains("broken.toml"), "{err}");
    assert!(!err.contains("wiping.periods"), "{err}");
    assert!(err.contains("expected f64"), "{err}");
}
