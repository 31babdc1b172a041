//! Issue 19: `--out` never destroys what a user wrote, one writer per folder, staging that
//! cleans up after itself, and a sweep that trusts only a cell it can read.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bench_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bench"))
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("bench runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Every file under `dir` with its bytes, to compare before and after.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// The short press run every case here uses (3 s simulated).
const SHORT: [&str; 4] = ["--set", "duration_s=3.0", "--set", "settle_time_s=0.5"];

fn run_press(cwd: &Path, out: &str, extra: &[&str]) -> Output {
    let mut args = vec!["run", "press_5N_0deg", "--out", out];
    args.extend_from_slice(&SHORT);
    args.extend_from_slice(extra);
    bench_in(cwd, &args)
}

#[test]
fn a_folder_this_project_did_not_write_is_refused_before_the_run_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let user = dir.path().join("mine");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("thesis.tex"), "years of work").unwrap();
    let before = snapshot(dir.path());
    let start = Instant::now();
    let o = run_press(dir.path(), "mine", &[]);
    assert!(!o.status.success());
    let msg = text(&o);
    assert!(msg.contains(&user.display().to_string()), "{msg}");
    assert!(msg.contains("run.json") && msg.contains("--force"), "{msg}");
    // Refused before any simulation: no physics step was printed, and nothing changed.
    assert!(!msg.contains("physics steps"), "{msg}");
    assert!(start.elapsed() < Duration::from_secs(5));
    assert_eq!(snapshot(dir.path()), before);

    // With --force it is replaced, and the new folder carries the marker.
    let o = run_press(dir.path(), "mine", &["--force"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!user.join("thesis.tex").exists());
    assert!(harness::output::folder::is_marked(&user));
}

#[test]
fn the_working_folder_its_parents_a_root_and_the_project_are_refused_even_with_force() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path().join("work");
    std::fs::create_dir(&cwd).unwrap();
    std::fs::write(cwd.join("notes.txt"), "keep").unwrap();
    let root = scenario::project_root();
    let results = root.join("results");
    let results = results.to_str().unwrap();
    let sources = root.join("crates").join("bench");
    let baseline_child = root.join("results").join("baseline").join("x");
    let deep = [sources.to_str().unwrap(), baseline_child.to_str().unwrap()];
    for out in [".", "..", "/", results, deep[0], deep[1]] {
        for force in [false, true] {
            let extra: &[&str] = if force { &["--force"] } else { &[] };
            let o = run_press(&cwd, out, extra);
            let msg = text(&o);
            assert!(!o.status.success(), "--out {out}: {msg}");
            assert!(msg.contains("refusing to write results here"), "{msg}");
            assert!(!msg.contains("physics steps"), "{msg}");
        }
    }
    assert_eq!(
        std::fs::read_to_string(cwd.join("notes.txt")).unwrap(),
        "keep"
    );
    assert!(sources.join("Cargo.toml").is_file() && !baseline_child.exists());
    assert!(Path::new(results)
        .join("baseline")
        .join("summary.csv")
        .is_file());
}

#[test]
fn results_an_earlier_build_wrote_are_replaced_but_a_lookalike_name_is_not_enough() {
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join("old");
    std::fs::create_dir(&old).unwrap();
    std::fs::write(
        old.join("summary.csv"),
        "scenario,force_target,force_rmse\nx,5,0.1\n",
    )
    .unwrap();
    std::fs::write(old.join("timeseries.csv"), "t\n").unwrap();
    let o = run_press(dir.path(), "old", &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        harness::output::folder::is_marked(&old),
        "replaced by a marked folder"
    );
    assert!(std::fs::metadata(old.join("timeseries.csv")).unwrap().len() > 1000);
    let other = dir.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("summary.csv"), "my,own,table\n").unwrap();
    let o = run_press(dir.path(), "other", &[]);
    assert!(!o.status.success());
    assert_eq!(
        std::fs::read_to_string(other.join("summary.csv")).unwrap(),
        "my,own,table\n"
    );
}

#[test]
fn a_marked_folder_is_replaced_and_a_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_press(dir.path(), "r", &[]);
    assert!(o.status.success(), "{}", text(&o));
    std::fs::write(dir.path().join("r").join("extra.txt"), "old").unwrap();
    let o = run_press(dir.path(), "r", &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!dir.path().join("r").join("extra.txt").exists());
    std::fs::write(dir.path().join("f"), "a file").unwrap();
    let o = run_press(dir.path(), "f", &["--force"]);
    assert!(!o.status.success());
    assert!(text(&o).contains("not a folder"), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("f")).unwrap(),
        "a file"
    );
}

#[test]
fn a_second_writer_is_refused_naming_the_holder() {
    let dir = tempfile::tempdir().unwrap();
    // This process holds the lock a run into `r` takes.
    let _held =
        harness::output::folder::lock(&dir.path().join(".r.lock"), &dir.path().join("r")).unwrap();
    let o = run_press(dir.path(), "r", &[]);
    assert!(!o.status.success());
    let msg = text(&o);
    assert!(
        msg.contains(&format!("pid {}", std::process::id())),
        "{msg}"
    );
    assert!(!dir.path().join("r").exists());
    // A sweep folder is locked the same way.
    let sweep_dir = dir.path().join("s");
    let (_, _held_sweep) = harness::output::folder::claim(
        &sweep_dir,
        "sweep",
        harness::output::folder::Replace::IfMarked,
    )
    .unwrap();
    let o = bench_in(
        dir.path(),
        &["sweep", "press_grid", "--out", "s", "--jobs", "1"],
    );
    assert!(!o.status.success());
    assert!(
        text(&o).contains(&format!("pid {}", std::process::id())),
        "{}",
        text(&o)
    );
}

#[test]
fn what_interrupted_runs_left_is_removed_or_put_back() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A staging folder of a dead process, and a legacy `.NAME.old` beside finished results.
    let o = run_press(d, "r", &[]);
    assert!(o.status.success(), "{}", text(&o));
    std::fs::create_dir_all(d.join(".r.partial-999999999").join("x")).unwrap();
    std::fs::create_dir_all(d.join(".r.old")).unwrap();
    harness::output::folder::write_marker(&d.join(".r.old"), "run").unwrap();
    // A folder of the user's that only happens to be named like one is kept.
    std::fs::create_dir_all(d.join(".q.old").join("mine")).unwrap();
    let o = run_press(d, "r", &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!d.join(".r.partial-999999999").exists());
    assert!(!d.join(".r.old").exists());
    std::fs::rename(d.join(".q.old"), d.join(".r.old")).unwrap();
    let o = run_press(d, "r", &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        d.join(".r.old").join("mine").is_dir(),
        "an unmarked .r.old is not ours"
    );
    std::fs::remove_dir_all(d.join(".r.old")).unwrap();
    // A commit interrupted between its renames: the results set aside come back.
    std::fs::rename(d.join("r"), d.join(".r.partial-999999998.old")).unwrap();
    let held = harness::output::Staging::new(
        &d.join("r"),
        harness::output::folder::Replace::IfMarked,
        harness::output::Writers::Anyone,
    )
    .unwrap();
    assert!(d.join("r").join("summary.csv").is_file());
    drop(held);
    let names: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".partial-")), "{names:?}");
}

/// Starts a long wiping run into `dir/w` (through `nohup` when asked) and waits until its
/// staging folder holds a time series: the child and its staging folder.
fn start_long_run(dir: &Path, nohup: bool) -> (std::process::Child, std::path::PathBuf) {
    let bench = env!("CARGO_BIN_EXE_bench");
    let mut cmd = if nohup {
        let mut c = Command::new("nohup");
        c.arg(bench);
        c
    } else {
        Command::new(bench)
    };
    let child = cmd
        .current_dir(dir)
        .args([
            "run",
            "wipe_flat",
            "--out",
            "w",
            "--set",
            "wiping.executions=60",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let staging = dir.join(format!(".w.partial-{}", child.id()));
    let t = Instant::now();
    while !staging.join("timeseries.csv").exists() {
        assert!(t.elapsed() < Duration::from_secs(20), "no staging folder");
        std::thread::sleep(Duration::from_millis(20));
    }
    (child, staging)
}

/// Sends `SIG<signal>` to process `pid`.
fn kill(signal: &str, pid: u32) {
    let k = Command::new("kill")
        .args([format!("-{signal}"), pid.to_string()])
        .status()
        .unwrap();
    assert!(k.success());
}

/// Whether signal `number` is ignored in this process (`SigIgn` in `/proc/self/status`): a
/// child inherits that, and the runner keeps a signal ignored at its start ignored, as
/// `nohup` relies on. A test started in the background by a shell without job control has
/// SIGINT ignored.
fn ignored_here(number: i32) -> bool {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("SigIgn:"))
        .and_then(|hex| u64::from_str_radix(hex.trim(), 16).ok())
        .is_some_and(|mask| mask & (1u64 << (number - 1)) != 0)
}

#[test]
fn a_signal_ends_the_run_and_removes_its_staging_folder() {
    let dir = tempfile::tempdir().unwrap();
    for (signal, number) in [("TERM", 15), ("INT", 2), ("HUP", 1)] {
        if ignored_here(number) {
            println!(
                "SIG{signal} is ignored in this test process (and so in its child): not tested"
            );
            continue;
        }
        let (mut child, staging) = start_long_run(dir.path(), false);
        kill(signal, child.id());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(128 + number), "SIG{signal}");
        assert!(!staging.exists(), "SIG{signal} left {}", staging.display());
        assert!(!dir.path().join("w").exists());
        assert!(
            !dir.path().join(".w.lock").exists(),
            "SIG{signal} left the lock file"
        );
    }
}

#[test]
fn a_run_under_nohup_survives_a_hang_up() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, staging) = start_long_run(dir.path(), true);
    kill("HUP", child.id());
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.try_wait().unwrap().is_none(),
        "SIGHUP ended a run under nohup"
    );
    assert!(staging.exists());
    kill("TERM", child.id());
    assert_eq!(child.wait().unwrap().code(), Some(143));
    assert!(!staging.exists());
}

#[test]
fn the_shards_of_a_sweep_share_its_folder_and_keep_out_everyone_else() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("two.toml");
    std::fs::write(&spec, TWO_CELLS).unwrap();
    let spec = spec.to_str().unwrap();
    // This process runs shard 0 of 2 (it holds its locks).
    let (_, _shard0) = harness::output::folder::claim_shard(
        &dir.path().join("s"),
        "sweep",
        harness::output::folder::Replace::IfMarked,
        "shard-0-of-2",
    )
    .unwrap();
    let sweep = |extra: &[&str]| {
        let mut args = vec!["sweep", spec, "--out", "s", "--jobs", "1"];
        args.extend_from_slice(extra);
        bench_in(dir.path(), &args)
    };
    let o = sweep(&["--shard", "1/2"]);
    assert!(
        o.status.success(),
        "another shard runs beside it: {}",
        text(&o)
    );
    let o = sweep(&["--shard", "0/2"]);
    assert!(!o.status.success(), "the same shard twice: {}", text(&o));
    assert!(
        text(&o).contains(&format!("pid {}", std::process::id())),
        "{}",
        text(&o)
    );
    let o = sweep(&[]);
    assert!(
        !o.status.success(),
        "the whole sweep beside a shard: {}",
        text(&o)
    );
    assert!(text(&o).contains("another run"), "{}", text(&o));
    // A single run may not replace the sweep's folder: not without --force (its run.json
    // says `sweep`), and not while the sweep's writers hold it.
    let o = run_press(dir.path(), "s", &[]);
    assert!(!o.status.success());
    assert!(text(&o).contains("holds a sweep's results"), "{}", text(&o));
    let o = run_press(dir.path(), "s", &["--force"]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("another run"), "{}", text(&o));
    assert!(dir.path().join("s").join("cells").is_dir());
}

/// Two short press cells.
const TWO_CELLS: &str = r#"
description = "two cells"
scenarios = ["press_5N_0deg", "press_5N_30deg"]
[overrides]
duration_s = 3.0
settle_time_s = 0.5
"#;

/// The cells of a one-cell sweep of a short press run.
const ONE_CELL: &str = r#"
description = "one cell"
scenarios = ["press_5N_0deg"]
[overrides]
duration_s = 3.0
settle_time_s = 0.5
"#;

#[test]
fn a_sweep_runs_again_a_cell_whose_summary_it_cannot_read_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("one.toml");
    std::fs::write(&spec, ONE_CELL).unwrap();
    let spec = spec.to_str().unwrap();
    let o = bench_in(dir.path(), &["sweep", spec, "--out", "s", "--jobs", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    let cells = dir.path().join("s").join("cells");
    let cell = std::fs::read_dir(&cells)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.is_dir())
        .unwrap();
    let summary = cell.join("summary.csv");
    let good = std::fs::read_to_string(&summary).unwrap();
    let good_table = studies::sweep::Table::read(&summary).unwrap();
    let header = good.lines().next().unwrap().to_string();
    let mut emptied_row: Vec<String> = good
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(String::from)
        .collect();
    emptied_row[1] = String::new();
    let broken = [
        ("garbage", "\u{0}\u{1}not,a\"csv\n\"".to_string()),
        ("empty", String::new()),
        ("header only", format!("{header}\n")),
        (
            "an empty value",
            format!("{header}\n{}\n", emptied_row.join(",")),
        ),
        ("a word for a number", good.replacen(",5.0,", ",five,", 1)),
    ];
    for (what, body) in broken {
        std::fs::write(&summary, &body).unwrap();
        let o = bench_in(dir.path(), &["sweep", spec, "--out", "s", "--jobs", "1"]);
        let msg = text(&o);
        assert!(o.status.success(), "{what}: {msg}");
        assert!(
            msg.contains("1 run now, 0 already finished"),
            "{what}: {msg}"
        );
        assert!(msg.contains("runs again"), "{what}: {msg}");
        let now = studies::sweep::Table::read(&summary).unwrap();
        let wall = studies::sweep::table::is_wall_clock;
        assert_eq!(
            now.without_columns(wall),
            good_table.without_columns(wall),
            "{what}"
        );
    }
    // An intact cell is reused.
    let o = bench_in(dir.path(), &["sweep", spec, "--out", "s", "--jobs", "1"]);
    assert!(
        text(&o).contains("0 run now, 1 already finished"),
        "{}",
        text(&o)
    );
}
