//! The report's arguments refused before anything is written: a `--keep-records` that names
//! no cell, a `--with` folder without the summary `evaluate` writes.

use crate::{bench, text};

#[test]
fn a_misspelt_kept_cell_or_a_missing_outside_summary_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let small = [
        "--seeds",
        "1",
        "--scenarios",
        "wipe_flat",
        "--methods",
        "fixed_offset",
    ];
    let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![&"report", &"--out", &out];
    args.extend(small.iter().map(|a| a as &dyn AsRef<std::ffi::OsStr>));
    let mut kept = args.clone();
    kept.extend([
        &"--keep-records" as &dyn AsRef<std::ffi::OsStr>,
        &"fixed_ofset__wipe_flat__s1",
    ]);
    let o = bench(&kept);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("`fixed_ofset__wipe_flat__s1` is no cell of this report"),
        "{}",
        text(&o)
    );
    assert!(!out.exists(), "nothing written");

    let missing = dir.path().join("no-such-evaluation");
    let mut with = args.clone();
    with.extend([&"--with" as &dyn AsRef<std::ffi::OsStr>, &missing]);
    let o = bench(&with);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("no-such-evaluation/summary.csv"),
        "{}",
        text(&o)
    );
    assert!(!out.exists(), "nothing written");
}
