//! `bench convergence`: the friction model against the timestep.
//!
//! Runs `scenarios/sweeps/convergence.toml` (the perceived flat plane at physics rates
//! 1-20 kHz under the shipped softened frictional impedance, `solreffriction 0.2 1`, and
//! MuJoCo's default, `0.02 1`) and writes `convergence.md`: one row per impedance, one
//! column per physics rate, each cell the converged RMSE and the contact loss. The
//! softened impedance is justified when its figure at 1 kHz is what the default converges
//! to as the timestep shrinks (`models/README.md` cites the table).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::sweep::{self, CellStatus, StudyError, Table};

const IMPEDANCE: &str = "scene.solreffriction";
const RATE: &str = "scene.physics_hz";

/// The spec run by `bench convergence`.
pub fn default_spec() -> PathBuf {
    scenario::project_root().join("scenarios/sweeps/convergence.toml")
}

/// The table of a convergence sweep's summary.
pub fn markdown(t: &Table) -> String {
    let rates = t.distinct(RATE);
    let mut s = String::from(
        "# Friction model against the timestep\n\nConverged RMSE (N, MuJoCo's contact force, last three periods of the last execution) and contact loss on `wipe_flat`, realistic sensing, control at 1 kHz, by the pad-surface pair's `solreffriction` and the physics rate.\n\n",
    );
    let columns: Vec<String> = rates.iter().map(|r| format!("{r} Hz")).collect();
    s.push_str(&sweep::table::markdown_header(
        &["solreffriction"],
        &columns,
    ));
    for imp in t.distinct(IMPEDANCE) {
        let _ = write!(s, "| {imp} |");
        for rate in &rates {
            let row = (0..t.rows.len()).find(|&r| {
                t.get(r, IMPEDANCE) == Some(imp.as_str()) && t.get(r, RATE) == Some(rate.as_str())
            });
            let num = |r: usize, c: &str| {
                t.get(r, c)
                    .and_then(|v| v.parse::<f64>().ok())
                    .unwrap_or(f64::NAN)
            };
            let text = match row {
                None => "-".to_string(),
                Some(r) if t.status(r) != CellStatus::Ok => t.status(r).to_string(),
                Some(r) => format!(
                    "{:.3} N, {:.1} %",
                    num(r, "converged_rmse"),
                    100.0 * num(r, "contact_loss_fraction")
                ),
            };
            let _ = write!(s, " {text} |");
        }
        s.push('\n');
    }
    s
}

/// Runs the convergence sweep of `spec` into `out` and writes `convergence.md`; returns
/// the Markdown and the files written.
pub fn run(
    spec: &Path,
    out: &Path,
    force: bool,
    jobs: Option<usize>,
) -> Result<(String, Vec<PathBuf>), StudyError> {
    let study = Convergence(sweep::spec::load(spec)?);
    crate::study::conduct(&study, out, &crate::study::How::forced(force, jobs))
}

/// The learning curve as a study: one sweep and its table.
struct Convergence(sweep::Plan);

impl crate::study::Study for Convergence {
    type Outcome = (String, Vec<PathBuf>);
    const KIND: &'static str = "convergence";

    fn conduct(
        &self,
        out: &Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<Self::Outcome, StudyError> {
        let report = sweeps.run("", &self.0)?;
        let md = markdown(&report.table);
        let file = out.join("convergence.md");
        sweep::table::write_atomic(&file, md.as_bytes())?;
        Ok((md, vec![out.join("summary.csv"), file]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_has_a_row_per_impedance_and_a_column_per_rate() {
        let header = [
            IMPEDANCE,
            RATE,
            "status",
            "converged_rmse",
            "contact_loss_fraction",
        ]
        .map(String::from)
        .to_vec();
        let row = |i: &str, r: &str, st: &str, c: &str, l: &str| {
            [i, r, st, c, l].map(String::from).to_vec()
        };
        let t = Table {
            header,
            rows: vec![
                row("0.2_1", "1000", "ok", "0.063", "0"),
                row("0.2_1", "4000", "ok", "0.065", "0"),
                row("0.02_1", "1000", "ok", "0.764", "0.017"),
                row("0.02_1", "4000", "failed", "", ""),
            ],
        };
        let md = markdown(&t);
        assert!(
            md.contains("| solreffriction | 1000 Hz | 4000 Hz |"),
            "{md}"
        );
        assert!(
            md.contains("| 0.2_1 | 0.063 N, 0.0 % | 0.065 N, 0.0 % |"),
            "{md}"
        );
        assert!(md.contains("| 0.02_1 | 0.764 N, 1.7 % | failed |"), "{md}");
    }
}
