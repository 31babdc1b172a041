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
