//! The pipelined driver (the controller's tick on a second thread beside the physics,
//! `bench::episode::set_pipelining`) records exactly what the sequential one does. In a
//! test binary of its own: the switch is process-wide.

use bench::record::TickRecord;
use bench::scenario::{self, Override};

fn run(
    name: &str,
    overrides: &[Override],
    pipelined: bool,
) -> (bench::runner::RunOutput, Vec<TickRecord>) {
    let file = scenario::project_root()
        .join("scenarios")
        .join(format!("{name}.toml"));
    let ls = scenario::load_with_overrides(&file, overrides).unwrap();
    bench::episode::set_pipelining(pipelined);
    let mut records = Vec::new();
    let out = bench::runner::run_recording(&ls, None, &mut records).unwrap();
    bench::episode::set_pipelining(false);
    (out, records)
}

/// Bit for bit, NaN fields included (their `Debug` text is compared).
fn same_records(a: &[TickRecord], b: &[TickRecord]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| format!("{x:?}") == format!("{y:?}"))
}

/// Two executions on the unknown incline (learning between them): every record and every
/// summary figure but the wall time agree. Then a run the force limit stops: the same
/// reason and the same records up to the stop; the pipelined run has stepped the stopped
/// tick's physics (the stop comes one tick late). One test, as the switch is process-wide.
#[test]
fn the_pipelined_driver_records_what_the_sequential_one_does() {
    let set = |k: &str, v: i64| (k.to_string(), toml::Value::Integer(v));
    let overrides = [set("wiping.executions", 2), set("wiping.periods", 3)];
    let (seq, seq_records) = run("wipe_incline_10deg_unknown", &overrides, false);
    let (pipe, pipe_records) = run("wipe_incline_10deg_unknown", &overrides, true);
    assert!(!seq.pipelined && pipe.pipelined, "one run of each");
    assert!(seq_records.len() > 10_000, "{} ticks", seq_records.len());
    assert!(
        same_records(&seq_records, &pipe_records),
        "the records differ"
    );
    let mut a = seq.summary.clone();
    let mut b = pipe.summary.clone();
    a.wall_time_s = 0.0;
    b.wall_time_s = 0.0;
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert_eq!(
        seq.coupling_model, pipe.coupling_model,
        "the same coupling was learned"
    );

    let overrides = [
        ("wiping.force_limit_n".to_string(), toml::Value::Float(5.5)),
        ("wiping.executions".to_string(), toml::Value::Integer(1)),
    ];
    let (seq, seq_records) = run("wipe_incline_10deg_unknown", &overrides, false);
    let (pipe, pipe_records) = run("wipe_incline_10deg_unknown", &overrides, true);
    assert!(seq.summary.stopped_reason.contains("force limit"));
    assert_eq!(seq.summary.stopped_reason, pipe.summary.stopped_reason);
    assert!(
        same_records(&seq_records, &pipe_records),
        "the records differ"
    );
    let substeps = 1; // physics_hz = control_hz in this scenario
    assert_eq!(pipe.summary.steps, seq.summary.steps + substeps);
}
