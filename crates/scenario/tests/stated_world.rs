//! Issue 30: the world that runs is the world stated. A table written empty is the table
//! left out (one default per field), and `config.toml` parses back to the scenario that
//! ran: the same tables, the same drawn world, the method and its tuned values marked.

use std::path::{Path, PathBuf};

use scenario::{self, Scenario, TunedRecord};

/// A wiping scenario with nothing but its task.
const BARE: &str = "[wiping]\nforce_target_n = 5.0\n";

/// Every table (and nested table) a scenario file may hold besides the task's.
const TABLES: [&str; 9] = [
    "scene",
    "surface",
    "impedance",
    "wrist",
    "sensing",
    "sensing.wrist",
    "sensing.perception",
    "sensing.encoders",
    "randomize",
];

/// For every table: written empty, it resolves to exactly what leaving it out resolves to
/// (the bug of issue 30: an empty `[surface]` made the surface unperceived, an absent one
/// perceived). The press task's optional tables too.
#[test]
fn a_table_written_empty_is_the_table_left_out() {
    let absent = scenario::parse(BARE).unwrap();
    for table in TABLES {
        let empty = scenario::parse(&format!("{BARE}[{table}]\n"))
            .unwrap_or_else(|e| panic!("[{table}] written empty: {e}"));
        same(&empty, &absent, &format!("[{table}] written empty"));
    }
    let press = "duration_s = 3.0\n[press]\nforce_target_n = 5.0\n";
    let absent = scenario::parse(press).unwrap();
    for table in [
        "scene",
        "surface",
        "impedance",
        "wrist",
        "sensing",
        "randomize",
    ] {
        let empty = scenario::parse(&format!("{press}[{table}]\n")).unwrap();
        assert_eq!(empty, absent, "press: [{table}] written empty differs");
    }
    // The default the issue found split: perceived, whether the table is there or not.
    assert!(absent.surface.perceived);
}

/// Every shipped scenario file (the cases, the tuning set, the sweeps' bases).
fn shipped() -> Vec<PathBuf> {
    let root = scenario::project_root().join("scenarios");
    let mut files = Vec::new();
    for dir in [root.clone(), root.join("tuning")] {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(files.len() > 20, "{} scenario files", files.len());
    files
}

/// Asserts `a == b`, showing where their `Debug` forms first part.
fn same<T: PartialEq + std::fmt::Debug>(a: &T, b: &T, what: &str) {
    if a != b {
        let (x, y) = (format!("{a:?}"), format!("{b:?}"));
        let at = x.bytes().zip(y.bytes()).take_while(|(p, q)| p == q).count();
        let from = x[..at].rfind(", ").unwrap_or(0);
        let end = |s: &str| s.len().min(at + 120);
        panic!("{what}: {} vs {}", &x[from..end(&x)], &y[from..end(&y)]);
    }
}

/// Every field of `s` resolved (a wiping method's own defaults, such as the force limit
/// of 4 F_g, written out): what the run uses.
fn resolved(s: &Scenario) -> toml::Table {
    s.file_table().unwrap()
}

/// `config.toml` without its comments, parsed.
fn parse_back(config: &str, file: &Path) -> Scenario {
    scenario::parse(config)
        .unwrap_or_else(|e| panic!("{}: config.toml does not parse back: {e}", file.display()))
}

/// Every shipped scenario's `config.toml` parses back to the scenario as stated (every
/// field resolved alike), draws the same world and so resolves to the same run; it writes the method (a wiping table
/// always names it, with the method's own defaults such as `lwpr_update_d` resolved).
#[test]
fn every_shipped_scenarios_config_toml_parses_back_to_the_same_run() {
    for file in shipped() {
        let ls = scenario::load(&file).unwrap();
        let config = ls.config_toml();
        let back = parse_back(&config, &file);
        same(
            &resolved(&back),
            &resolved(&ls.stated),
            &format!("{}", file.display()),
        );
        let world = back.randomize.is_active().then(|| {
            let seed = back.randomize.seed.unwrap_or(back.sensing.seed);
            scenario::randomize::draw(&back.randomize, seed)
        });
        same(&world, &ls.world, &format!("{}: world", file.display()));
        if ls.scenario.wiping().is_some() {
            assert!(config.contains("\nmethod = "), "{}", file.display());
            assert!(config.contains("\nforce_limit_n = "), "{}", file.display());
        }
    }
}

/// Overrides stand in the header and in the values; the fields a tuned file set are
/// marked `# tuned` and no other is; the marked file still parses back to what ran.
#[test]
fn config_toml_marks_the_tuned_values_and_lists_the_overrides() {
    let file = scenario::resolve("wipe_rotating");
    let set = |p: &str, v: toml::Value| (p.to_string(), v);
    let overrides = vec![
        set("wiping.k_c", 0.004.into()),
        set("wiping.leader_time_constant_s", 0.05.into()),
        set("sensing.seed", 7.into()),
    ];
    let mut ls = scenario::load_with_overrides(&file, &overrides).unwrap();
    ls.tuned = Some(TunedRecord {
        file: PathBuf::from("scenarios/tuned/ccdmp_lwpr.toml"),
        fields: vec!["wiping.k_c".into(), "wiping.leader_time_constant_s".into()],
    });
    let config = ls.config_toml();
    assert!(
        config.contains("# override: --set wiping.k_c=0.004"),
        "{config}"
    );
    assert!(config.contains("\nk_c = 0.004 # tuned\n"), "{config}");
    assert!(
        config.contains("\nleader_time_constant_s = 0.05 # tuned\n"),
        "{config}"
    );
    assert_eq!(config.matches("# tuned\n").count(), 2, "{config}");
    assert!(config.contains("\nseed = 7\n"), "{config}");
    let back = parse_back(&config, &file);
    same(&resolved(&back), &resolved(&ls.stated), "tuned");
    assert_eq!(back.wiping().unwrap().k_c, 0.004);
}
