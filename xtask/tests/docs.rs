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

/// docs/methods-and-report.md's protocol-2 tuning table states what `scenarios/tuned/` holds:
/// every method's chosen values, its objective (defaults → tuned) and its evaluations, so a
/// re-tuning cannot leave the published table behind.
#[test]
fn the_tuning_table_is_the_tuned_files() {
    let doc = read("docs/methods-and-report.md");
    let start = doc
        .find("<!-- protocol-2 table -->")
        .expect("the table's start");
    let end = doc
        .find("<!-- /protocol-2 table -->")
        .expect("the table's end");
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
