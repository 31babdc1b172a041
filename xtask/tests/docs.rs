//! Figures and defaults the docs state, held to the code and the committed results they
//! come from, so that a changed default or a regenerated baseline cannot leave a stale
//! number behind.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The `home` keyframe's seven arm joints, from the scene every model includes.
fn home_q() -> Vec<f64> {
    let xml = read("models/scene_common.xml");
    let key = xml.find("<key name=\"home\"").expect("a home keyframe");
    let rest = &xml[key..];
    let start = rest.find("qpos=\"").unwrap() + 6;
    let end = start + rest[start..].find('"').unwrap();
    rest[start..end]
        .split_whitespace()
        .take(7)
        .map(|v| v.parse().unwrap())
        .collect()
}

/// docs/scenarios.md's `initial_q` example is its default, the `home` keyframe.
#[test]
fn the_documented_start_posture_is_the_home_keyframe() {
    let doc = read("docs/scenarios.md");
    let line = doc
        .lines()
        .find(|l| l.starts_with("initial_q = ["))
        .expect("docs/scenarios.md shows initial_q");
    let inner = &line[line.find('[').unwrap() + 1..line.find(']').unwrap()];
    let shown: Vec<f64> = inner
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect();
    assert!(line.contains("default: keyframe `home`"), "{line}");
    let home = home_q();
    assert_eq!(shown.len(), 7, "{line}");
    for (s, h) in shown.iter().zip(&home) {
        assert!((s - h).abs() < 5e-5, "docs {shown:?} against home {home:?}");
    }
}

/// models/README.md's manipulability table is the gate's baseline, to its three digits.
#[test]
fn the_manipulability_table_is_the_gates_baseline() {
    let text = read("results/baseline/summary.csv");
    let mut baseline = csv::Reader::from_reader(text.as_bytes());
    let header = baseline.headers().unwrap().clone();
    let (cell, value) = (
        header.iter().position(|h| h == "cell").unwrap(),
        header
            .iter()
            .position(|h| h == "manipulability_min")
            .unwrap(),
    );
    let measured: Vec<(String, f64)> = baseline
        .records()
        .map(|r| {
            let r = r.unwrap();
            (r[cell].to_string(), r[value].parse().unwrap())
        })
        .collect();
    let doc = read("models/README.md");
    let mut checked = 0;
    for line in doc.lines().filter(|l| l.starts_with("| `")) {
        let name = line[3..].split('`').next().unwrap();
        let Some((_, m)) = measured.iter().find(|(c, _)| c == name) else {
            continue;
        };
        let shown: f64 = line.split('|').nth(2).unwrap().trim().parse().unwrap();
        assert!(
            (shown - m).abs() <= 0.0005 + 1e-12,
            "models/README.md says {shown} for `{name}`; the baseline has {m:.4}"
        );
        checked += 1;
    }
    assert!(checked >= 10, "{checked} rows matched gate cells");
}

/// The `[wiping]` values, objectives and evaluation count of one `scenarios/tuned/*.toml`
/// (a flat file of `key = value` lines; only what the table shows is read).
struct Tuned {
    method: String,
    chosen: Vec<(String, String)>,
    objective: (f64, f64),
    evaluations: String,
}

fn tuned_files() -> Vec<Tuned> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("scenarios/tuned"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|path| {
            let text = std::fs::read_to_string(path).unwrap();
            let (mut table, mut tuned) = (String::new(), Vec::new());
            let (mut method, mut evaluations) = (String::new(), String::new());
            let (mut objective, mut default) = (f64::NAN, f64::NAN);
            for line in text.lines().map(str::trim) {
                if line.starts_with('[') {
                    table = line.trim_matches(['[', ']']).to_string();
                    continue;
                }
                let Some((k, v)) = line.split_once(" = ") else {
                    continue;
                };
                let v = v.trim_matches('"').to_string();
                match (table.as_str(), k) {
                    ("", "method") => method = v,
                    ("", "evaluations") => evaluations = v,
                    ("", "objective_n") => objective = v.parse().unwrap(),
                    ("", "default_objective_n") => default = v.parse().unwrap(),
                    ("wiping", _) => tuned.push((k.to_string(), v)),
                    _ => {}
                }
            }
            Tuned {
                method,
                chosen: tuned,
                objective: (default, objective),
                evaluations,
            }
        })
        .collect()
}

/// Whether `shown` (a table cell, e.g. `0.012 (at edge)`) states `value` to the three
/// significant digits the table prints.
fn states(shown: &str, value: &str) -> bool {
    let first = shown.split_whitespace().next().unwrap_or("");
    match (first.parse::<f64>(), value.parse::<f64>()) {
        (Ok(s), Ok(v)) => (s - v).abs() <= 0.005 * v.abs().max(1e-12),
        _ => first == value,
    }
}

/// docs/methods-and-report.md's tuning table (the present protocol's) states what `scenarios/tuned/` holds:
/// every method's chosen values, its objective (defaults → tuned) and its evaluations, so a
/// re-tuning cannot leave the published table behind.
#[test]
fn the_tuning_table_is_the_tuned_files() {
    let doc = read("docs/methods-and-report.md");
    let start = doc.find("<!-- tuned table -->").expect("the table's start");
    let end = doc.find("<!-- /tuned table -->").expect("the table's end");
    let rows: Vec<Vec<String>> = doc[start..end]
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| method"))
        .map(|l| l.split('|').map(|c| c.trim().to_string()).collect())
        .collect();
    let files = tuned_files();
    assert!(files.len() >= 8, "{} tuned files", files.len());
    for t in &files {
        let first = rows
            .iter()
            .position(|r| r[1] == t.method)
            .unwrap_or_else(|| panic!("no rows for {}", t.method));
        let block: Vec<&Vec<String>> = std::iter::once(&rows[first])
            .chain(rows[first + 1..].iter().take_while(|r| r[1].is_empty()))
            .collect();
        let (default, tuned) = t.objective;
        let objective = &block[0][5];
        let shown: Vec<&str> = objective.split(" → ").collect();
        assert!(
            shown.len() == 2
                && states(shown[0], &format!("{default}"))
                && states(shown[1], &format!("{tuned}")),
            "{}: the table says {objective}, the file {default:.3} → {tuned:.3}",
            t.method
        );
        assert_eq!(block[0][6], t.evaluations, "{}: evaluations", t.method);
        for (field, value) in &t.chosen {
            let row = block
                .iter()
                .find(|r| r[2] == format!("`{field}`"))
                .unwrap_or_else(|| panic!("{}: no row for `{field}`", t.method));
            assert!(
                states(&row[4], value),
                "{}: the table says {} for `{field}`, the file {value}",
                t.method,
                row[4]
            );
        }
    }
}

/// The value of `const NAME: T = VALUE;` in the source file `rel` (a number without its
/// digit separators, a string without its quotes).
fn constant(rel: &str, name: &str) -> String {
    let text = read(rel);
    let at = text
        .find(&format!("const {name}:"))
        .unwrap_or_else(|| panic!("no const {name} in {rel}"));
    let rest = &text[at..];
    let value = &rest[rest.find('=').unwrap() + 1..rest.find(';').unwrap()];
    let value = value.trim();
    match value.strip_prefix('"') {
        Some(string) => string.trim_end_matches('"').to_string(),
        None => value.replace('_', ""),
    }
}

/// Each figure the docs state of a constant, written from the constant's value in the code:
/// (doc, source, constant, the doc's text given the value).
type Stated = (&'static str, &'static str, &'static str, fn(&str) -> String);

/// The scenario reference's and the README's: the default scenario, the run's limits.
fn limits() -> Vec<Stated> {
    vec![
        (
            "docs/scenarios.md",
            "crates/scenario/src/lib.rs",
            "DEFAULT_SCENARIO",
            |v| format!("NAME it runs `{v}`"),
        ),
        (
            "README.md",
            "crates/scenario/src/lib.rs",
            "DEFAULT_SCENARIO",
            |v| format!("without NAME,\n  `{v}`"),
        ),
        (
            "docs/scenarios.md",
            "crates/scenario/src/lib.rs",
            "MAX_PHYSICS_STEPS",
            |v| format!("more than {v} physics steps"),
        ),
        (
            "docs/scenarios.md",
            "crates/scenario/src/lib.rs",
            "MAX_RECORDED_TICKS",
            |v| format!("or {v} recorded ticks"),
        ),
        (
            "docs/scenarios.md",
            "crates/cc-dmp/src/demonstration.rs",
            "MAX_ROWS",
            |v| format!("at most 10^{} samples", v.len() - 1),
        ),
    ]
}

/// The results folder's, the renderer's, how-it-works' and the Slurm page's figures.
fn figures() -> Vec<Stated> {
    vec![
        (
            "results/README.md",
            "crates/harness/src/record.rs",
            "CONTACT_FRACTION",
            |v| format!("at least {} % of the", v.parse::<f64>().unwrap() * 100.0),
        ),
        (
            "results/README.md",
            "crates/harness/src/metrics.rs",
            "SETTLE_HOLD_S",
            |v| format!("target for {v} s"),
        ),
        (
            "results/README.md",
            "crates/harness/src/metrics.rs",
            "FORCE_EXCESS_SHARE",
            |v| {
                format!(
                    "exceeded the target by more than {} %",
                    v.parse::<f64>().unwrap() * 100.0
                )
            },
        ),
        (
            "results/README.md",
            "crates/harness/src/metrics/coverage.rs",
            "COVERAGE_FORCE_SHARE",
            |v| match v {
                "0.5" => "was at least half the target".to_string(),
                other => format!("was at least {other} of the target"),
            },
        ),
        (
            "docs/how-it-works.md",
            "crates/controllers/src/wiping/ccdmp.rs",
            "TRAIN_PERIOD_S",
            |v| format!("one per {} ms", v.parse::<f64>().unwrap() * 1000.0),
        ),
        (
            "docs/slurm.md",
            "xtask/src/slurm.rs",
            "DEFAULT_SHARDS",
            |v| format!("the array size ({v})"),
        ),
        (
            "docs/rendering.md",
            "crates/harness/src/frames.rs",
            "FRAME_RATE_HZ",
            |v| {
                format!(
                    "at {} frames per simulated second",
                    v.parse::<f64>().unwrap()
                )
            },
        ),
        (
            "docs/how-it-works.md",
            "crates/controllers/src/wiping/pattern.rs",
            "PEAK_FRACTION",
            |v| {
                format!(
                    "within {} % of the highest",
                    v.parse::<f64>().unwrap() * 100.0
                )
            },
        ),
    ]
}

/// Every constant the docs quote is the code's: a changed limit, default or fraction cannot
/// leave its documented value behind.
#[test]
fn the_constants_the_docs_quote_are_the_codes() {
    let rows: Vec<Stated> = limits().into_iter().chain(figures()).collect();
    let mut wrong = Vec::new();
    for (doc, source, name, text) in rows {
        let expected = text(&constant(source, name));
        // The docs wrap lines: compare with every run of whitespace as one space.
        let squash = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
        if !squash(&read(doc)).contains(&squash(&expected)) {
            wrong.push(format!(
                "{doc} does not say \"{expected}\" ({source}: {name})"
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
