//! Constant memory (issue 11): a run's ticks stream to `timeseries.csv`, the metrics and a
//! bounded plot buffer, so a run ten times longer needs no more memory. Measured as the
//! runner's own peak resident memory (`VmHWM`, which `bench run` prints on Linux), in a
//! process of its own for each run.

use std::process::Command;

/// Runs `wipe_flat` with one execution of `periods` periods; returns its peak resident
/// memory (MB) and the time series' row count.
fn peak_memory_mb(periods: u32, out: &std::path::Path) -> (f64, usize) {
    let output = Command::new(env!("CARGO_BIN_EXE_bench"))
        .args(["run", "wipe_flat", "--set", "wiping.executions=1", "--set"])
        .arg(format!("wiping.periods={periods}"))
        .arg("--out")
        .arg(out)
        .output()
        .expect("the runner starts");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let mb = stdout
        .lines()
        .find_map(|l| l.trim().strip_prefix("peak memory "))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no peak memory in:\n{stdout}"));
    let rows = std::fs::read_to_string(out.join("timeseries.csv"))
        .expect("the time series is written")
        .lines()
        .count()
        - 1;
    (mb, rows)
}

/// 9 periods (about 21 000 ticks, already more than the plot draws tick by tick) against
/// 99 (about 201 000): the longer run peaks at no more than 1.5 times the memory, the
/// issue's bound (before the streaming it was 5.1 times), with every tick in its file.
#[test]
fn a_run_ten_times_longer_needs_no_more_memory() {
    if !std::path::Path::new("/proc/self/status").exists() {
        println!("skipped: no /proc/self/status to read the peak memory from");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (short_mb, short_rows) = peak_memory_mb(9, &dir.path().join("short"));
    let (long_mb, long_rows) = peak_memory_mb(99, &dir.path().join("long"));
    println!(
        "{short_rows} ticks: {short_mb:.1} MB; {long_rows} ticks: {long_mb:.1} MB ({:.2} x)",
        long_mb / short_mb
    );
    assert!(
        long_rows >= 9 * short_rows,
        "{long_rows} vs {short_rows} ticks"
    );
    assert!(
        long_mb <= 1.5 * short_mb,
        "{long_mb:.1} MB against {short_mb:.1} MB"
    );
}
