//! The pipelined driver (the controller's tick on a second thread beside the physics,
//! `harness::episode::Pipelining::Pipelined`) records exactly what the sequential one does,
//! through the driver's hand-overs between the two loops (`Pipelining::Alternating`: a
//! hand-over every stretch, whatever the timings).

use harness::episode::Pipelining;
use harness::record::TickRecord;
use scenario::{self, Override};

fn run(
    name: &str,
    overrides: &[Override],
    pipelined: bool,
) -> (harness::runner::RunOutput, Vec<TickRecord>) {
    let file = scenario::project_root()
        .join("scenarios")
        .join(format!("{name}.toml"));
    let ls = scenario::load_with_overrides(&file, overrides).unwrap();
    let mode = if pipelined {
        Pipelining::Alternating
    } else {
        Pipelining::Sequential
    };
    let mut records = Vec::new();
    let out = harness::runner::run_probed(&ls, mode, None, &mut (), &mut records).unwrap();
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
/// reason and the same records up to the stop; where the pipelined loop ran the stopped
/// tick, it has stepped that tick's physics (the stop comes one tick late).
#[test]
fn the_pipelined_driver_records_what_the_sequential_one_does() {
    let set = |k: &str, v: i64| (k.to_string(), toml::Value::Integer(v));
    let overrides = [set("wiping.executions", 2), set("wiping.periods", 3)];
    let (seq, seq_records) = run("wipe_incline_10deg_unknown", &overrides, false);
    let (pipe, pipe_records) = run("wipe_incline_10deg_unknown", &overrides, true);
    // Stretches of 1000 ticks in turn, the pipelined first: about half the ticks pipelined.
    assert!(
        seq.pipelined_ticks == 0
            && pipe.pipelined_ticks >= 1000
            && 3 * pipe.pipelined_ticks >= pipe.ticks,
        "one run of each: {} and {} ticks pipelined",
        seq.pipelined_ticks,
        pipe.pipelined_ticks
    );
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
    assert!(
        matches!(
            seq.summary.stopped,
            Some(harness::episode::StopReason::ForceLimit { .. })
        ),
        "{:?}",
        seq.summary.stopped
    );
    assert_eq!(seq.summary.stopped, pipe.summary.stopped);
    assert!(
        same_records(&seq_records, &pipe_records),
        "the records differ"
    );
    // A tick stopped in a pipelined stretch has had its physics stepped (one step more);
    // the driver may have run that tick in a sequential stretch (as on a busy machine).
    let substeps = 1; // physics_hz = control_hz in this scenario
    assert!(
        [seq.summary.steps, seq.summary.steps + substeps].contains(&pipe.summary.steps),
        "{} steps against {}",
        pipe.summary.steps,
        seq.summary.steps
    );
}

/// A wiping controller whose tick also waits 2 ms off the CPU (a slow computation
/// elsewhere), so the driver waits for it each tick.
struct Slow(Box<dyn controllers::Controller + Send>);

impl controllers::Controller for Slow {
    fn reset(
        &mut self,
        execution: usize,
        obs: &control_loop::Observation,
    ) -> Result<(), controllers::ControllerError> {
        self.0.reset(execution, obs)
    }

    fn tick(&mut self, obs: &control_loop::Observation, command: &mut controllers::Command) {
        std::thread::sleep(std::time::Duration::from_millis(2));
        self.0.tick(obs, command);
    }

    fn telemetry(&self) -> &controllers::Telemetry {
        self.0.telemetry()
    }
}

/// CPU seconds this thread has used (`/proc/thread-self/stat`: utime + stime, in the
/// kernel's 100 Hz clock ticks).
fn thread_cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
    // The fields after the command's closing parenthesis; utime and stime are the 14th and
    // 15th of the line, the 12th and 13th after it.
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    ticks / 100.0
}

/// While the worker is busy elsewhere, the driver parks after its bounded spin (about
/// 20 µs) instead of spinning: over 200 ticks of at least 2 ms each, the driver's thread
/// uses under a quarter of the wall time in CPU (spinning, it would use all of it).
#[test]
fn a_driver_waiting_for_a_slow_controller_parks_instead_of_spinning() {
    let mut ready = harness::Ready::load("wipe_flat", &[]).unwrap();
    let built = ready.scenario_controller().unwrap();
    let mut controller = Slow(built.controller);
    ready.task.executions = 1;
    ready.task.ticks_per_execution = 200;
    ready.task.force_limit_n = None;
    ready.pipelining = Pipelining::Alternating;
    assert!(ready.scenario.scenario.sensing.command_delay_ticks >= 1);
    let cpu = thread_cpu_s();
    let wall = std::time::Instant::now();
    let ep = ready.run(&mut controller, &mut ()).unwrap();
    let (cpu, wall) = (thread_cpu_s() - cpu, wall.elapsed().as_secs_f64());
    println!("driver thread: {cpu:.3} s CPU in {wall:.3} s");
    assert_eq!(ep.pipelined_ticks, 200);
    assert!(wall >= 0.4, "{wall} s");
    assert!(cpu < 0.25 * wall, "{cpu} s CPU in {wall} s");
}

#[test]
fn the_same_scenario_gives_a_byte_identical_timeseries() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario::resolve("press_10N_30deg");
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    harness::run_and_write(&file, Some(&a), None).unwrap();
    harness::run_and_write(&file, Some(&b), None).unwrap();
    let x = std::fs::read(a.join("timeseries.csv")).unwrap();
    let y = std::fs::read(b.join("timeseries.csv")).unwrap();
    assert!(x.len() > 100_000, "a real timeseries ({} bytes)", x.len());
    assert!(x == y, "two runs of one scenario differ");
}
