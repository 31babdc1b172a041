//! An outside method in the report (`bench report --with DIR`): its rows read from the
//! folder `evaluate` writes, refused where they cannot be judged, and judged against every
//! method of the report on the same case, paired by seed.

use studies::report::outside_rows;
use studies::report_text::RunsByCase;
use studies::sweep::Table;

fn write(dir: &std::path::Path, csv: &str) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("summary.csv"), csv).unwrap();
}

#[test]
fn outside_rows_are_read_with_their_status_and_refused_with_their_file() {
    let tmp = tempfile::tempdir().unwrap();
    let ok = tmp.path().join("ok");
    write(
        &ok,
        "method,case,seed,scenario,converged_rmse,stopped_reason\n\
         mine,wipe_flat,1,wipe_flat,0.1,\n\
         mine,wipe_flat,2,wipe_flat,5.0,force limit 20 N\n",
    );
    let t = outside_rows(&ok).unwrap();
    assert_eq!(t.get(0, "status"), Some("ok"));
    assert_eq!(t.get(1, "status"), Some("failed"));
    assert_eq!(t.get(1, "error"), Some("force limit 20 N"));

    let no_seed = tmp.path().join("no_seed");
    write(&no_seed, "method,case,converged_rmse\nmine,wipe_flat,0.1\n");
    let e = outside_rows(&no_seed).unwrap_err().to_string();
    assert!(e.contains("summary.csv") && e.contains("`seed`"), "{e}");

    let builtin = tmp.path().join("builtin");
    write(
        &builtin,
        "method,case,seed,converged_rmse\nccdmp_lwpr,wipe_flat,1,0.1\n",
    );
    let e = outside_rows(&builtin).unwrap_err().to_string();
    assert!(e.contains("`ccdmp_lwpr` is a method of the report"), "{e}");
}

/// Ten seeds where the outside method is better than `ccdmp` by 0.1 N on every seed, and
/// as good as `impedance_pi` give or take noise that changes sign: the first holds, the
/// second is not separable.
#[test]
fn an_outside_method_is_judged_paired_by_seed() {
    let mut rows = Vec::new();
    for k in 1..=10 {
        let noise = if k % 2 == 0 { 0.01 } else { -0.01 };
        for (m, v) in [("ccdmp", 0.3), ("impedance_pi", 0.2 + noise), ("mine", 0.2)] {
            rows.push(vec![
                m.to_string(),
                "wipe_flat".into(),
                k.to_string(),
                format!("{}", v + 0.001 * k as f64),
                "ok".into(),
            ]);
        }
    }
    let t = Table {
        header: ["method", "case", "seed", "converged_rmse", "status"]
            .map(String::from)
            .to_vec(),
        rows,
    };
    let c = RunsByCase::new(&t);
    assert_eq!(c.outside_methods(), vec!["mine".to_string()]);
    let s = studies::report_outside::section(&c);
    assert!(s.contains("### mine"), "{s}");
    let line = |m: &str| {
        s.lines()
            .find(|l| l.contains(&format!("against `{m}`")))
            .unwrap_or_else(|| panic!("{m}: {s}"))
            .to_string()
    };
    assert!(line("ccdmp").contains("**holds**: mean margin 0.1"), "{s}");
    assert!(line("impedance_pi").contains("**not separable**"), "{s}");
}
