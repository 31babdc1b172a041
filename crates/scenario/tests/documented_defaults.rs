//! docs/scenarios.md's "every table and field, with its default" blocks are the code's
//! defaults: a scenario that states nothing but its task resolves every field the blocks
//! write to the value they write, and every field it resolves is in the blocks (written or
//! commented), so a changed default or a new field cannot leave the reference behind.

/// The TOML block that follows the first line of docs/scenarios.md containing `marker`.
fn block_after(doc: &str, marker: &str) -> String {
    let at = doc
        .find(marker)
        .unwrap_or_else(|| panic!("no `{marker}` in the doc"));
    let rest = &doc[at..];
    let start = rest.find("```toml\n").expect("a toml block after it") + 8;
    let end = start + rest[start..].find("```").expect("the block's end");
    rest[start..end].to_string()
}

/// Whether the documented `doc` states the resolved `code` (floats to 1e-12 relative, an
/// integer written as a float and back).
fn same(doc: &toml::Value, code: &toml::Value) -> bool {
    use toml::Value::{Array, Float, Integer};
    match (doc, code) {
        (Float(a), Float(b)) => (a - b).abs() <= 1e-12 * b.abs().max(1.0),
        (Integer(a), Float(b)) | (Float(b), Integer(a)) => (*a as f64 - b).abs() < 1e-12,
        (Array(a), Array(b)) => a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same(x, y)),
        _ => doc == code,
    }
}

/// The fields a scenario of `text` resolves, against the doc's `block`: returns how many
/// documented values were compared.
fn check(text: &str, block: &str, tables: &[&str]) -> usize {
    let file = std::env::temp_dir().join(format!(
        "documented_defaults_{}_{}.toml",
        std::process::id(),
        tables.join("_")
    ));
    std::fs::write(&file, text).unwrap();
    let loaded = scenario::load(&file);
    std::fs::remove_file(&file).unwrap();
    let loaded = loaded.unwrap_or_else(|e| panic!("{e}"));
    let code = loaded.stated.file_table().unwrap();
    let doc: toml::Table = block
        .parse()
        .unwrap_or_else(|e| panic!("the doc's block is not TOML: {e}"));
    let mut compared = 0;
    let mut wrong = Vec::new();
    for table in tables {
        let (Some(d), Some(c)) = (
            doc.get(*table).and_then(|v| v.as_table()),
            code.get(*table).and_then(|v| v.as_table()),
        ) else {
            panic!("`[{table}]` in the doc and in the resolved scenario");
        };
        for (key, value) in d {
            // Paths are written relative to a scenario's folder, the probe's elsewhere; the
            // start posture's default is the scene's `home` keyframe, read where the scene is
            // compiled (xtask/tests/docs.rs holds the doc to the keyframe).
            if matches!(key.as_str(), "model" | "demonstration" | "initial_q") {
                continue;
            }
            match c.get(key) {
                Some(v) if same(value, v) => compared += 1,
                Some(v) => wrong.push(format!("{table}.{key}: the doc says {value}, the code {v}")),
                None => wrong.push(format!("{table}.{key}: documented, not a resolved field")),
            }
        }
        for key in c.keys() {
            let written = block.lines().any(|l| {
                l.trim_start_matches(['#', ' '])
                    .starts_with(&format!("{key} ="))
            });
            if !written {
                wrong.push(format!("{table}.{key}: resolved, not in the doc"));
            }
        }
    }
    assert!(wrong.is_empty(), "docs/scenarios.md:\n{}", wrong.join("\n"));
    compared
}

#[test]
fn the_wiping_reference_block_is_the_defaults() {
    let doc = std::fs::read_to_string(scenario::project_root().join("docs/scenarios.md")).unwrap();
    let block = block_after(&doc, "Every table and field, with its default");
    let n = check(
        "description = \"probe\"\n[wiping]\n",
        &block,
        &["scene", "surface", "wiping", "impedance", "wrist"],
    );
    // The block writes some sixty fields: a floor that shows it was read, not a figure.
    assert!(
        n >= 50,
        "only {n} documented defaults compared: the block was not read"
    );
}

#[test]
fn the_press_reference_block_is_the_defaults() {
    let doc = std::fs::read_to_string(scenario::project_root().join("docs/scenarios.md")).unwrap();
    let block = block_after(&doc, "A press scenario replaces");
    // The force target has no default; the block's example states one.
    let n = check(
        "description = \"probe\"\nduration_s = 6.0\n[press]\nforce_target_n = 10.0\n",
        &block,
        &["press"],
    );
    assert!(
        n >= 5,
        "only {n} documented fields compared: the block was not read"
    );
}
