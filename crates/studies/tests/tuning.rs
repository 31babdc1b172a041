//! The tuning protocol's separation and its committed results: no tuning scenario is a
//! scene any report table or gate cell judges, and every committed tuning
//! (`scenarios/tuned/METHOD.toml`) holds exactly its method's tunables, within the ranges
//! it records, and loads as a valid configuration.

use std::path::PathBuf;

use controllers::wiping::Method;
use scenario::{self, LoadedScenario};
use studies::tune::TaskClass;

/// The world a scenario puts the arm in: the scene file, the surface's placement and
/// motion, and the holding arm's motion and knowledge (the two-arm task).
fn world(ls: &LoadedScenario) -> (PathBuf, String) {
    (
        ls.model.canonicalize().unwrap_or_else(|_| ls.model.clone()),
        format!("{:?} {:?}", ls.scenario.surface, ls.scenario.holder),
    )
}

/// Every tuning set: both wiping classes' and the hand-over's.
fn every_tuning_scenario() -> Vec<(String, PathBuf)> {
    TaskClass::ALL
        .iter()
        .flat_map(|&c| studies::tune::tuning_scenarios_of(c).unwrap())
        .chain(studies::tune_handover::tuning_scenarios().unwrap())
        .collect()
}

/// Every scenario a report table or the gate judges: the shipped scenarios (the report's
/// cases, the transfer cases' sources) and the gate's suite.
fn evaluation_scenarios() -> Vec<(String, PathBuf)> {
    let dir = scenario::project_root().join("scenarios");
    let mut v: Vec<(String, PathBuf)> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| (p.file_stem().unwrap().to_string_lossy().into_owned(), p))
        .collect();
    v.sort();
    v
}

#[test]
fn no_tuning_scenario_is_an_evaluation_case() {
    let tuning = every_tuning_scenario();
    assert!(tuning.len() >= 10, "the tuning sets: {tuning:?}");
    let evaluation = evaluation_scenarios();
    assert!(evaluation.len() >= 20);
    let suite =
        std::fs::read_to_string(scenario::project_root().join("results/baseline/suite.toml"))
            .unwrap();
    for (name, file) in &tuning {
        let t = scenario::load(file).unwrap();
        for (other, efile) in &evaluation {
            assert_ne!(name, other, "{name} is also a shipped scenario");
            let e = scenario::load(efile).unwrap();
            assert_ne!(
                world(&t),
                world(&e),
                "tuning scenario {name} puts the arm in the same world as {other}"
            );
        }
        assert!(
            !suite.contains(&format!("\"{name}\"")),
            "the gate's suite runs the tuning scenario {name}"
        );
        // The report's cases and transfer cases are named after shipped scenarios or
        // start with `transfer_`.
        assert!(!name.starts_with("wipe_") && !name.starts_with("transfer_"));
        assert!(!name.starts_with("handover_"));
    }
}

#[test]
fn every_committed_tuning_is_its_methods_and_loads() {
    for class in TaskClass::ALL {
        every_committed_tuning_of(class);
    }
}

/// Every committed hand-over tuning holds exactly its method's open fields, each within its
/// grid's range, is of the present protocol and budget, chose a feasible candidate, and
/// loads on a hand-over case.
#[test]
fn every_committed_handover_tuning_is_its_methods_and_loads() {
    use controllers::handover::HandoverMethod;
    use studies::tune_handover as th;
    let case = scenario::project_root().join("scenarios/handover_moving.toml");
    for m in HandoverMethod::ALL {
        let overrides = th::tuned_overrides(m).unwrap();
        if overrides.is_empty() {
            continue;
        }
        let axes = th::axes(m);
        let mut fields: Vec<String> = overrides.iter().map(|(k, _)| k.clone()).collect();
        fields.sort();
        let mut want: Vec<String> = axes
            .iter()
            .map(|a| format!("handover.{}", a.field))
            .collect();
        want.sort();
        assert_eq!(
            fields,
            want,
            "{}: the tuned fields are its open ones",
            m.name()
        );
        for (field, value) in &overrides {
            let a = axes
                .iter()
                .find(|a| format!("handover.{}", a.field) == *field)
                .unwrap();
            let v = value.as_float().unwrap();
            assert!(
                (a.range.0..=a.range.1).contains(&v),
                "{}: {field} = {v}",
                m.name()
            );
        }
        let t = th::load_tuned(m).unwrap().unwrap();
        assert_eq!(t.world_seeds, th::WORLD_SEEDS.to_vec(), "{}", m.name());
        assert!(
            t.objective_mm.is_finite(),
            "{}: a feasible choice",
            m.name()
        );
        assert_eq!(
            t.evaluations,
            1 + th::GRID + th::REFINE,
            "{}: budget",
            m.name()
        );
        let mut o = overrides.clone();
        o.push((
            "handover.method".into(),
            toml::Value::String(m.name().into()),
        ));
        scenario::load_with_overrides(&case, &o)
            .unwrap_or_else(|e| panic!("{}: its tuning does not load: {e}", m.name()));
    }
}

fn every_committed_tuning_of(class: TaskClass) {
    let first = &studies::tune::tuning_scenarios_of(class).unwrap()[0].1;
    for m in Method::ALL {
        // A committed tuning of another protocol than its class's would be skipped by the
        // report (run at the defaults): none is.
        let Some(t) = studies::tune::load_tuned_file_of(m, class).unwrap() else {
            continue;
        };
        assert_eq!(
            t.protocol,
            class.protocol(),
            "{m}: the protocol of its class"
        );
        let fields: Vec<&str> = m.tunables().iter().map(|u| u.field).collect();
        let mut chosen: Vec<&str> = t.wiping.keys().map(String::as_str).collect();
        chosen.sort();
        let mut want = fields.clone();
        want.sort();
        assert_eq!(chosen, want, "{m}: the tuned fields are its tunables");
        let within_ranges = |table: &toml::Table, what: &str| {
            for (field, value) in table {
                let v = studies::tune::field_value(value).unwrap();
                let [lo, hi] = t.ranges[field];
                assert!(
                    (lo..=hi).contains(&v),
                    "{m}: {what} {field} = {v} outside {lo}..{hi}"
                );
            }
        };
        within_ranges(&t.wiping, "chosen");
        assert!(
            t.objective_n <= t.default_objective_n,
            "{m}: tuned worse than defaults"
        );
        assert!(t.evaluations >= studies::tune::BUDGET, "{m}: budget");
        // Protocol 4: the search ran the choice it replaced, within its final ranges, and
        // ended no worse by its own objective.
        assert_eq!(
            t.warm_start.is_some(),
            t.warm_start_objective_n.is_some(),
            "{m}: a warm start and its objective, or neither"
        );
        if let (Some(w), Some(o)) = (&t.warm_start, t.warm_start_objective_n) {
            assert!(t.protocol >= 4, "{m}: a warm start before protocol 4");
            assert!(
                t.objective_n <= o,
                "{m}: {} above its warm start's {o}",
                t.objective_n
            );
            within_ranges(w, "warm start");
        }
        assert_eq!(
            t.corner_seeds,
            class.corner_seeds(),
            "{m}: the worlds of its protocol"
        );
        assert_eq!(
            (&t.heavy_corner_seeds, &t.world_seeds),
            (
                &class.seeds_at(studies::tune::Corner::Heavy),
                &class.worlds().iter().map(|w| w.seed).collect::<Vec<_>>()
            ),
            "{m}: the worlds of its protocol"
        );
        let mut overrides = t.overrides();
        overrides.push(("wiping.method".into(), toml::Value::String(m.name().into())));
        scenario::load_with_overrides(first, &overrides)
            .unwrap_or_else(|e| panic!("{m}: its tuning does not load: {e}"));
    }
}

/// Tuning happens in the worlds the report judges in: every tuning scene draws its world
/// from the standard `[randomize]` ranges (occlusions, calibration error, pad stiffness,
/// a phase per execution), and the tuner's world seeds are none that a report cell (seeds
/// 1 to 100 at most) or a gate cell (the tolerances' seeds) runs.
#[test]
fn tuning_runs_in_randomised_worlds_no_report_cell_meets() {
    let standard = scenario::randomize::RandomizeConfig::standard();
    for (name, file) in every_tuning_scenario() {
        let ls = scenario::load(&file).unwrap();
        let mut randomize = ls.scenario.randomize.clone();
        // An occluded hand-over scene fixes the occlusions' rate in every world, as the
        // judged `handover_occluded` does: the one range it may set.
        if name.starts_with("tune_handover_") {
            randomize.tracker_dropout_rate_hz = standard.tracker_dropout_rate_hz;
        }
        assert_eq!(randomize, standard, "{name}: not the standard ranges");
        assert!(ls.world.is_some(), "{name}: draws no world");
    }
    let seeds = || {
        studies::tune::WORLD_SEEDS
            .into_iter()
            .chain(studies::tune_handover::WORLD_SEEDS)
    };
    for seed in seeds() {
        assert!(seed > 100, "world seed {seed} is a report seed");
    }
    let tolerances =
        std::fs::read_to_string(scenario::project_root().join("results/baseline/tolerances.toml"))
            .unwrap();
    for seed in seeds() {
        assert!(
            !tolerances.contains(&seed.to_string()),
            "world seed {seed} in the gate's tolerances"
        );
    }
}
