//! The files a run reads besides its scenario: the demonstration CSV, a coupling model
//! (LWPR or phase table) and the gate's `tolerances.toml`. No text, however malformed,
//! makes their readers panic or hang (property tests, 10 000 cases each); bad files are
//! refused with their real cause, a non-zero exit and nothing written (issue 19).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use cc_dmp::demonstration::{Demonstration, MAX_ROWS};
use controllers::wiping::memory::{phase_table_from_json, CouplingModel, CouplingSample};
use controllers::wiping::WipingPrimitives;
use proptest::prelude::*;

/// One CSV field: numbers of every magnitude and sign, NaN, infinity, words, nothing.
fn any_field() -> impl Strategy<Value = String> {
    prop_oneof![
        (-1.0e3f64..1.0e3).prop_map(|v| v.to_string()),
        (0.0f64..20.0).prop_map(|v| format!("{v:.3}")),
        any::<f64>().prop_map(|v| v.to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e400".to_string()),
        Just(String::new()),
        "[a-z]{1,4}",
        Just("\"x\"".to_string()),
    ]
}

/// A demonstration text: an optional header, then rows of 1-6 fields, sometimes a
/// well-formed row of a circle so that some documents are accepted.
fn any_demonstration() -> impl Strategy<Value = String> {
    let row = prop_oneof![
        3 => prop::collection::vec(any_field(), 1..6).prop_map(|f| f.join(",")),
        1 => Just("# a comment".to_string()),
        1 => Just(String::new()),
    ];
    (
        any::<bool>(),
        prop::collection::vec(row, 0..40),
        0usize..400,
        prop::option::of(0usize..400),
    )
        .prop_map(|(header, rows, circle, broken_at)| {
            let mut lines = Vec::new();
            if header {
                lines.push("t,x,y,z".to_string());
            }
            for k in 0..circle {
                let t = k as f64 * 0.01;
                let w = std::f64::consts::TAU / 0.8;
                lines.push(format!(
                    "{t},{},{},0",
                    0.04 * (w * t).cos(),
                    0.04 * (w * t).sin()
                ));
            }
            if let Some(at) = broken_at {
                let at = at.min(lines.len());
                lines.splice(at..at, rows);
            }
            lines.join("\n")
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, ..ProptestConfig::default() })]

    /// The reader never panics; what it accepts is finite with strictly increasing times,
    /// and learning the primitives from it never panics either.
    #[test]
    fn no_demonstration_text_panics_the_reader_or_the_learning(text in any_demonstration()) {
        let start = Instant::now();
        if let Ok(demo) = Demonstration::from_csv_str(&text) {
            prop_assert!(demo.times().windows(2).all(|w| w[1] > w[0]));
            prop_assert!(demo.times().iter().all(|t| t.is_finite()));
            prop_assert!(demo.positions().iter().all(|v| v.is_finite()));
            if demo.dims() == 3 {
                let _ = WipingPrimitives::learn(&demo, 2.0, 0.04);
            }
        }
        prop_assert!(start.elapsed() < Duration::from_secs(2), "took {:?}", start.elapsed());
    }
}

/// A real LWPR coupling model (2 inputs, fields placed by a few updates), as JSON.
fn real_model_json() -> String {
    use cc_dmp::lwpr::{Lwpr, LwprConfig};
    let mut model = Lwpr::new(2, LwprConfig::default());
    for k in 0..60 {
        let x = nalgebra::DVector::from_vec(vec![
            (k as f64 * 0.37).sin() * 0.05,
            (k as f64 * 0.11).cos() * 0.05,
        ]);
        model.update(&x, 1.0 + x[0]);
    }
    model.to_json().unwrap()
}

/// Every path to a leaf or a node of a JSON value.
fn paths(v: &serde_json::Value, here: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    out.push(here.clone());
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                here.push(k.clone());
                paths(x, here, out);
                here.pop();
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                here.push(i.to_string());
                paths(x, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut serde_json::Value, path: &[String]) -> Option<&'a mut serde_json::Value> {
    path.iter().try_fold(v, |v, k| match v {
        serde_json::Value::Object(m) => m.get_mut(k),
        serde_json::Value::Array(a) => a.get_mut(k.parse::<usize>().ok()?),
        _ => None,
    })
}

/// A replacement for one node: a number of any size or sign, a huge count, another type,
/// an empty or longer array.
fn any_json_value() -> impl Strategy<Value = serde_json::Value> {
    use serde_json::json;
    prop_oneof![
        any::<f64>()
            .prop_filter("JSON numbers are finite", |v| v.is_finite())
            .prop_map(|v| json!(v)),
        (-10.0f64..10.0).prop_map(|v| json!(v)),
        Just(json!(0)),
        Just(json!(-1)),
        Just(json!(u64::MAX)),
        Just(json!(1_000_000_000_000u64)),
        Just(json!(null)),
        Just(json!("text")),
        Just(json!([])),
        Just(json!([1.0, 2.0, 3.0])),
        Just(json!({})),
        Just(json!(true)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, ..ProptestConfig::default() })]

    /// Mutations of a real LWPR model (one to three nodes replaced or removed), read as a
    /// coupling model and as a phase table, never panic; a model that is accepted predicts
    /// without panicking.
    #[test]
    fn no_mutated_coupling_model_panics_the_readers(
        picks in prop::collection::vec((any::<prop::sample::Index>(), any_json_value(), any::<bool>()), 1..4),
        as_phase_table in any::<bool>(),
    ) {
        let mut value: serde_json::Value = serde_json::from_str(&real_model_json()).unwrap();
        if as_phase_table {
            value = serde_json::json!({"bins_per_period": 4, "gain": 0.5, "smoothing_bins": 1, "values": [1.0, 2.0, 3.0, 4.0]});
        }
        for (pick, replacement, remove) in picks {
            let mut all = Vec::new();
            paths(&value, &mut Vec::new(), &mut all);
            let path = pick.get(&all).clone();
            if remove && !path.is_empty() {
                let (last, parent) = path.split_last().unwrap();
                if let Some(serde_json::Value::Object(m)) = at(&mut value, parent) {
                    m.remove(last);
                }
            } else if let Some(node) = at(&mut value, &path) {
                *node = replacement;
            }
        }
        let text = value.to_string();
        let start = Instant::now();
        if let Ok(model) = CouplingModel::from_json(&text) {
            let _ = model.predict(&nalgebra::DVector::from_vec(vec![0.01, -0.02]));
        }
        if let Ok(mut table) = phase_table_from_json(&text) {
            for (period, phase) in [(0, 0.0), (3, 1.0), (1000, 7.0)] {
                let _ = table.value(table.index(period, phase));
                let _ = table.interpolated(period, phase);
            }
            let samples: Vec<CouplingSample> = (0..8)
                .map(|i| CouplingSample {
                    contact: nalgebra::Vector2::zeros(),
                    phase_index: i,
                    coupling: 1.0,
                    feedback: 0.5,
                })
                .collect();
            table.learn(&samples);
        }
        prop_assert!(start.elapsed() < Duration::from_secs(2), "took {:?}", start.elapsed());
    }
}

/// A tolerances document: tables named after metrics, typos and junk, with fields of
/// every kind, and sometimes `seeds` and `not_gated`.
fn any_tolerances() -> impl Strategy<Value = String> {
    let metrics = studies::regress::metric_columns();
    let name = prop_oneof![
        prop::sample::select(metrics.clone()),
        prop::sample::select(metrics.clone()).prop_map(|m| format!("{m}x")),
        "[a-z_]{1,12}",
    ];
    let field = prop_oneof![
        (
            prop::sample::select(vec!["sigmas", "abs", "rel"]),
            any_field()
        )
            .prop_map(|(k, v)| format!("{k} = {}", if v.is_empty() { "1".into() } else { v })),
        prop::sample::select(vec![
            "direction = \"lower_is_better\"",
            "direction = \"higher_is_better\"",
            "direction = \"equal\"",
            "direction = \"sideways\"",
            "relative = 0.1",
            "abs = \"big\"",
        ])
        .prop_map(String::from),
    ];
    let table = (name, prop::collection::vec(field, 0..5))
        .prop_map(|(n, f)| format!("[{n}]\n{}\n", f.join("\n")));
    (
        prop::option::of(prop::sample::select(vec![
            "seeds = 8",
            "seeds = 0",
            "seeds = 1e3",
            "seeds = \"x\"",
        ])),
        prop::option::of(prop::collection::vec(prop::sample::select(metrics), 0..40)),
        prop::collection::vec(table, 0..12),
    )
        .prop_map(|(seeds, not_gated, tables)| {
            let mut s = String::new();
            if let Some(seeds) = seeds {
                s.push_str(seeds);
                s.push('\n');
            }
            if let Some(ng) = not_gated {
                let names: Vec<String> = ng.iter().map(|n| format!("\"{n}\"")).collect();
                s.push_str(&format!("not_gated = [{}]\n", names.join(", ")));
            }
            s.push_str(&tables.concat());
            s
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, ..ProptestConfig::default() })]

    /// The parser never panics, and what it accepts covers every metric exactly once: gated
    /// or listed as not gated.
    #[test]
    fn no_tolerances_text_panics_the_parser_or_leaves_a_metric_silent(text in any_tolerances()) {
        if let Ok(t) = studies::regress::parse_tolerances(&text) {
            for m in studies::regress::metric_columns() {
                prop_assert!(t.metrics.contains_key(&m) != t.not_gated.contains(&m), "{m}");
            }
        }
    }
}

/// The shipped tolerances parse (and so cover every metric).
#[test]
fn the_shipped_tolerances_cover_every_metric() {
    let file = scenario::project_root().join("results/baseline/tolerances.toml");
    let t = studies::regress::load_tolerances(&file).unwrap();
    assert!(t.seeds >= 2, "the gate compares means over seeds");
}

/// Runs `bench run wipe_flat` with `sets` into a fresh folder: (exit code, stderr, whether
/// the folder was written).
fn run_with(dir: &Path, sets: &[String]) -> (Option<i32>, String, bool) {
    let out = dir.join("results");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_bench"));
    cmd.current_dir(dir).args(["run", "wipe_flat"]);
    for set in sets {
        cmd.args(["--set", set]);
    }
    let run = cmd.arg("--out").arg(&out).output().unwrap();
    (
        run.status.code(),
        String::from_utf8_lossy(&run.stderr).into_owned(),
        out.exists(),
    )
}

/// The shipped circles demonstration with line `line` (1-based) column `col` replaced.
fn demo_with(dir: &Path, line: usize, col: usize, value: &str) -> String {
    let file = scenario::project_root().join("scenarios/demos/wiping_circles.csv");
    let text = std::fs::read_to_string(file).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut fields: Vec<String> = lines[line - 1].split(',').map(String::from).collect();
    fields[col - 1] = value.to_string();
    lines[line - 1] = fields.join(",");
    let path = dir.join(format!("demo-{line}-{col}.csv"));
    std::fs::write(&path, lines.join("\n")).unwrap();
    format!("wiping.demonstration=\"{}\"", path.display())
}

#[test]
fn bad_demonstrations_are_refused_naming_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (line, col, value) in [
        (20, 2, "NaN"),
        (30, 3, "inf"),
        (40, 4, "NaN"),
        (50, 1, "-inf"),
    ] {
        let set = demo_with(d, line, col, value);
        let (code, stderr, written) = run_with(d, &[set]);
        println!("{value} at {line}:{col}: {}", stderr.trim());
        assert_eq!(code, Some(1), "{stderr}");
        assert!(
            stderr.contains(&format!("line {line}, column {col}")),
            "{stderr}"
        );
        assert!(
            stderr.contains("wiping.demonstration") && stderr.contains("not a finite number"),
            "{stderr}"
        );
        assert!(!written);
    }
    // Too many rows: refused at the row past the limit, before anything runs.
    let big = d.join("big.csv");
    let mut text = String::with_capacity(MAX_ROWS * 24);
    for k in 0..=MAX_ROWS {
        text.push_str(&format!("{},0,0,0\n", k as f64 * 1e-3));
    }
    std::fs::write(&big, text).unwrap();
    let (code, stderr, written) =
        run_with(d, &[format!("wiping.demonstration=\"{}\"", big.display())]);
    println!("{} rows: {}", MAX_ROWS + 1, stderr.trim());
    assert_eq!(code, Some(1));
    assert!(
        stderr.contains(&format!("more than {MAX_ROWS} samples")),
        "{stderr}"
    );
    assert!(!written);
}

#[test]
fn a_long_demonstration_is_read_and_learned_in_seconds() {
    // 10^6 rows of a drifting circle: the period extraction is O(n log n).
    let n = MAX_ROWS;
    let times: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let demo = Demonstration::from_fn(times, 3, |t| {
        let w = std::f64::consts::TAU / 0.8;
        nalgebra::DVector::from_vec(vec![0.04 * (w * t).cos(), 0.04 * (w * t).sin(), 0.0])
    })
    .unwrap();
    let start = Instant::now();
    let extracted = controllers::wiping::pattern::extract(&demo, 0.3, 3.0);
    let extract_took = start.elapsed();
    assert!(extracted.is_ok(), "{:?}", extracted.err());
    let start = Instant::now();
    let learned = WipingPrimitives::learn(&demo, 2.0, 0.04);
    let took = start.elapsed();
    println!("10^6 rows: pattern extracted in {extract_took:?}, primitives learned in {took:?}");
    assert!(learned.is_ok(), "{:?}", learned.err());
    // Quadratic time took 68 s for 10^5 rows; linearithmic time takes well under a second
    // per 10^5 here, so 10^6 rows within 30 s even on a loaded machine.
    assert!(took < Duration::from_secs(30), "{took:?}");
}

#[test]
fn bad_coupling_models_are_refused_with_their_real_cause() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        format!("wiping.coupling_model_in=\"{}\"", p.display())
    };
    let model: serde_json::Value = serde_json::from_str(&real_model_json()).unwrap();
    let mut zero_norm = model.clone();
    zero_norm["config"]["norm_out"] = serde_json::json!(0.0);
    let mut negative_d = model.clone();
    let d0 = &mut negative_d["rfs"][0]["d"];
    *d0 = serde_json::json!([-1.0, 0.0, 0.0, -1.0]);
    let phase =
        r#"{"bins_per_period": 4, "gain": 0.5, "smoothing_bins": 1, "values": [1, 2, 3, 4]}"#;
    let lwpr = "wiping.method=\"ccdmp_lwpr\"".to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![lwpr.clone(), write("phase.json", phase)],
            "phase table written by `phase_ilc`",
        ),
        (
            vec![
                "wiping.method=\"phase_ilc\"".into(),
                write("lwpr.json", &model.to_string()),
            ],
            "LWPR coupling model written by `ccdmp_lwpr`",
        ),
        (
            vec![lwpr.clone(), write("zero.json", &zero_norm.to_string())],
            "norm_out",
        ),
        (
            vec![lwpr, write("negd.json", &negative_d.to_string())],
            "positive definite",
        ),
        (
            vec![
                "wiping.method=\"ccdmp\"".into(),
                write("unused.json", &model.to_string()),
            ],
            "learns no coupling",
        ),
    ];
    for (sets, expected) in cases {
        let (code, stderr, written) = run_with(d, &sets);
        println!("{}: {}", sets[0], stderr.trim());
        assert_eq!(code, Some(1), "{stderr}");
        assert!(
            stderr.contains(expected) && stderr.contains("wiping.coupling_model_in"),
            "{stderr}"
        );
        assert!(!written);
    }
}

#[test]
fn a_symbolic_link_loop_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.csv");
    let b = dir.path().join("b.csv");
    std::os::unix::fs::symlink(&b, &a).unwrap();
    std::os::unix::fs::symlink(&a, &b).unwrap();
    let (code, stderr, _) = run_with(
        dir.path(),
        &[format!("wiping.demonstration=\"{}\"", a.display())],
    );
    assert_eq!(code, Some(1));
    assert!(
        stderr.contains("symbolic links") && !stderr.contains("does not exist"),
        "{stderr}"
    );
}
