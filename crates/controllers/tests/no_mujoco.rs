//! The architecture invariant that makes "the controller cannot see ground truth" true by
//! construction: neither this crate nor `cc-dmp` depends, directly or through another
//! crate, on MuJoCo, `control-loop` or the benchmark; nor do the world model (the sensor
//! models) and the scenario schema, so the schema's tests run without the MuJoCo library. Read from `cargo metadata`'s resolved
//! dependency graph (normal dependencies only).

use std::collections::{BTreeSet, HashMap};
use std::process::Command;

/// Crates a robot-side crate must never depend on.
const FORBIDDEN: [&str; 4] = ["mujoco-rs", "control-loop", "bench", "mujoco-rs-sys"];

fn normal_closure(root_name: &str) -> BTreeSet<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--locked"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    let names: HashMap<&str, &str> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["id"].as_str().unwrap(), p["name"].as_str().unwrap()))
        .collect();
    let nodes: HashMap<&str, Vec<&str>> = meta["resolve"]["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| {
            let deps = n["deps"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| {
                    d["dep_kinds"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .any(|k| k["kind"].is_null())
                })
                .map(|d| d["pkg"].as_str().unwrap())
                .collect();
            (n["id"].as_str().unwrap(), deps)
        })
        .collect();
    let root = names
        .iter()
        .find(|(_, &n)| n == root_name)
        .map(|(&id, _)| id)
        .unwrap_or_else(|| panic!("{root_name} is a workspace member"));
    let mut seen = BTreeSet::new();
    let mut stack = vec![root];
    while let Some(id) = stack.pop() {
        for &d in nodes.get(id).map(Vec::as_slice).unwrap_or(&[]) {
            if seen.insert(names[d].to_string()) {
                stack.push(d);
            }
        }
    }
    seen
}

#[test]
fn the_robot_side_the_world_model_and_the_schema_never_depend_on_mujoco_or_the_simulator() {
    for krate in ["controllers", "cc-dmp", "world-model", "scenario"] {
        let deps = normal_closure(krate);
        assert!(
            deps.contains("nalgebra"),
            "{krate}: the graph was read: {deps:?}"
        );
        let bad: Vec<&&str> = FORBIDDEN.iter().filter(|f| deps.contains(**f)).collect();
        assert!(bad.is_empty(), "{krate} depends on {bad:?}");
    }
    // The simulator does depend on MuJoCo: the check can see such an edge.
    assert!(normal_closure("control-loop").contains("mujoco-rs"));
}
