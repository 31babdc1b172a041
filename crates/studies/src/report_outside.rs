//! The report's section on outside methods (`bench report --with DIR`): runs written by
//! the Python package's `evaluate` over the report's seeds (seed K: the sensing seed K and
//! the world drawn from the standard preset with seed K, as the report's own cells), each
//! judged against every method of the report on the same case, paired by seed, with the
//! report's rule for a stopped run (it scores the target force, or the case's worst
//! completed run where that is larger).

use std::fmt::Write as _;

use controllers::wiping::Method;

use crate::report_text::{fmt_ci, fmt_paired, RunsByCase, PENALTY_N};
use crate::stats;

/// The section, empty when the table holds no outside method.
pub fn section(c: &RunsByCase<'_>) -> String {
    let outside = c.outside_methods();
    if outside.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\n## Outside methods\n\n\
         Runs written by the Python package's `evaluate` over the report's seeds and worlds (`--with`), \
         judged beside the report's methods by the same rules: converged RMSE (N), mean [95 % interval] \
         over the completed runs; the margin is the report's method's converged RMSE minus the outside \
         method's on the same seed (positive: the outside method is better), a stopped run scoring the \
         target force.\n",
    );
    for name in &outside {
        let _ = writeln!(s, "\n### {name}\n");
        for case in c.cases_of(name) {
            let own = c.per_seed_named(name, &case, "converged_rmse", PENALTY_N);
            let _ = writeln!(
                s,
                "- `{case}`: {} over {} seeds",
                fmt_ci(stats::mean_ci(&c.completed_named(
                    name,
                    &case,
                    "converged_rmse"
                ))),
                own.len()
            );
            for m in Method::ALL {
                let theirs = c.per_seed_named(m.name(), &case, "converged_rmse", PENALTY_N);
                if theirs.is_empty() {
                    continue;
                }
                let margins: Vec<f64> = own
                    .iter()
                    .filter_map(|(k, v)| theirs.get(k).map(|t| t - v))
                    .collect();
                let _ = writeln!(
                    s,
                    "  - against `{m}`: {}",
                    fmt_paired(stats::paired(&margins), "N")
                );
            }
        }
    }
    s
}
