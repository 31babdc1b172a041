//! The seed-to-seed spread of every gated value: the sample standard deviation over the
//! suite's runs at sensor seeds 1..=N (`seeds` in `tolerances.toml`), written with the
//! baseline by `cargo xtask regress --update` to `results/baseline/spread.csv`, from which
//! each value's tolerance is set (`sigmas`).

use std::collections::BTreeMap;
use std::path::Path;

use super::{metric_columns, Spread, SPREAD_COLUMNS};
use crate::sweep::{CellStatus, StudyError, Table};

/// The sample standard deviation of `values` (n - 1 in the denominator); None for fewer
/// than two values.
pub fn sample_sd(values: &[f64]) -> Option<f64> {
    let n = values.len();
    if n < 2 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let ss: f64 = values.iter().map(|v| (v - mean).powi(2)).sum();
    Some((ss / (n - 1) as f64).sqrt())
}

/// The spread of each (cell, metric) over the seeds' summaries: only cells that ran to
/// the end in every seed, and values that are numbers in every seed.
pub fn spread_of(tables: &[Table]) -> Spread {
    let metrics = metric_columns();
    let mut values: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
    for t in tables {
        for r in 0..t.rows.len() {
            if t.status(r) != CellStatus::Ok {
                continue;
            }
            let cell = t.get(r, "cell").unwrap_or("").to_string();
            for m in &metrics {
                if let Some(v) = t.get(r, m).and_then(|v| v.parse::<f64>().ok()) {
                    if v.is_finite() {
                        values.entry((cell.clone(), m.clone())).or_default().push(v);
                    }
                }
            }
        }
    }
    values
        .into_iter()
        .filter(|(_, v)| v.len() == tables.len())
        .filter_map(|(k, v)| Some((k, sample_sd(&v)?)))
        .collect()
}

/// Writes the spread of the seeds' summaries `tables` to `file` (`spread.csv`) and
/// returns a per-metric account of it, relative to the means `mean`.
pub fn write(tables: &[Table], mean: &Table, file: &Path) -> Result<String, StudyError> {
    let spread = spread_of(tables);
    let seeds = tables.len();
    let rows: Vec<Vec<String>> = spread
        .iter()
        .map(|((cell, metric), sd)| {
            vec![
                cell.clone(),
                metric.clone(),
                format!("{sd:.6e}"),
                seeds.to_string(),
            ]
        })
        .collect();
    let table = Table {
        header: SPREAD_COLUMNS
            .iter()
            .map(std::string::ToString::to_string)
            .collect(),
        rows,
    };
    table.write_atomic(file)?;
    Ok(account(mean, &spread, seeds, file))
}

/// Per metric: how many values, and the median and largest spread relative to the value.
fn account(first: &Table, spread: &Spread, seeds: usize, file: &Path) -> String {
    let mut rel: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for r in 0..first.rows.len() {
        let cell = first.get(r, "cell").unwrap_or("");
        for ((c, m), sd) in spread.range((cell.to_string(), String::new())..) {
            if c != cell {
                break;
            }
            let v = first
                .get(r, m)
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(0.0);
            if v != 0.0 {
                rel.entry(m.as_str()).or_default().push(sd / v.abs());
            }
        }
    }
    let mut s = format!(
        "seed-to-seed spread over sensor seeds 1..={seeds}: {} values -> {}\n\n\
         | metric | values | median sd / value | largest sd / value |\n|---|---|---|---|\n",
        spread.len(),
        file.display()
    );
    for (m, mut v) in rel {
        v.sort_by(f64::total_cmp);
        s.push_str(&format!(
            "| {m} | {} | {:.2} % | {:.2} % |\n",
            v.len(),
            100.0 * v[v.len() / 2],
            100.0 * v[v.len() - 1]
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sample_sd_has_its_closed_form() {
        // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, sum of squares 32, sample variance 32/7.
        let sd = sample_sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert!((sd - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(sample_sd(&[1.0]), None);
        assert_eq!(sample_sd(&[3.0, 3.0]), Some(0.0));
    }
}
