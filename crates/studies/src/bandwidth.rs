//! `bench bandwidth`: how fast each method's force loop follows a surface it does not know.
//!
//! The flat plane (`wipe_flat`, its pattern at its shipped 2 s period) moves along its normal
//! while the controller believes it still (`surface.perceived = false`: the leader frame
//! stays on the plane as trained, so only the force loop can answer), one cold execution,
//! every method at its tuned configuration (`scenarios/tuned/METHOD.toml`), the realistic
//! sensing, the nominal arm and pad, sensor seeds 1-3:
//!
//! - **frequency response**: a sine of [`AMPLITUDE_M`] at each of [`FREQUENCIES_HZ`]. The
//!   contact force's response (MuJoCo's, less the same seed's run on the still plane, so the
//!   pattern's own ripple cancels) and the surface's measured motion are each projected on
//!   the sine and cosine of the frequency over a whole number of its cycles (a lock-in);
//!   their ratio is the gain (N/mm). `fixed_offset`, the method without force feedback,
//!   gives the open loop's gain, the pad and arm's stiffness; a method's *sensitivity* S(f)
//!   is its gain over `fixed_offset`'s, paired by seed: S ≈ 0 where the loop rejects the
//!   relief, S ≈ 1 where it does not act. The **−3 dB frequency** is where S first rises
//!   through 1/√2 (Skogestad and Postlethwaite's ω_B, the disturbance-rejection bandwidth),
//!   interpolated on log f between grid points: above it, feedback removes less than 29 %
//!   of the force error a relief makes, and only a feedforward term can hold the force.
//! - **step response**: a [`STEP_M`] step of the surface toward the pad at
//!   [`STEP_TIME_S`]. The loop's correction is `fixed_offset`'s force error less the
//!   method's (both less their still runs); its **rise time** is the 10-90 % rise of the
//!   correction to its final value (the mean of the last 3 s), *recovered* is that final
//!   value over the open loop's step of force, and the **settling time** is when the
//!   method's force error last leaves ±10 % of the open loop's step. The step carries every
//!   frequency: the ratio of the two responses' spectra (their increments' Fourier sums
//!   over [`STEP_WINDOW_S`] after the step) is S(f) at [`STEP_FREQUENCIES_HZ`], beyond the
//!   rig servo's 5 Hz bound for sines (checked once by hand where the two could meet:
//!   the step's spectrum at 2.2-4.8 Hz, which the study does not compute, gave
//!   `ccdmp_lwpr`'s 0.15, 0.23, 0.37 against the sines' 0.14, 0.23, 0.37). The **peak** of S is where the loop amplifies a
//!   relief instead of rejecting it.
//!
//! A relief of wavelength λ under a pad moving at v excites the loop at v / λ: a case whose
//! v / λ lies above a method's −3 dB frequency is beyond its feedback's reach.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use controllers::wiping::Method;
use scenario::Override;

use crate::sweep::{self, Cell, Plan, StudyError, Table};

/// The sine's frequencies (Hz): off the pattern's harmonics (multiples of 0.5 Hz) but the
/// first, up to the rig servo's bound (5 Hz).
pub const FREQUENCIES_HZ: [f64; 7] = [0.25, 0.4, 0.7, 1.2, 2.2, 3.7, 4.8];
/// Where the step's spectrum gives the sensitivity (Hz): above the sines' range, up to
/// where the rig servo's step (time constant 4.5 ms) still carries the excitation.
pub const STEP_FREQUENCIES_HZ: [f64; 7] = [6.0, 8.0, 10.0, 13.0, 16.0, 20.0, 30.0];
/// The window of the step's spectrum after the step (s): the ringing has died out.
const STEP_WINDOW_S: f64 = 2.0;
/// The sine's amplitude (m): 1 mm, a force of about 0.9 N through the pad and the arm's
/// impedance in series, under the 5 N target.
pub const AMPLITUDE_M: f64 = 0.001;
/// The step (m, toward the pad).
pub const STEP_M: f64 = 0.002;
/// When the step is taken (s into the execution), after the touch-down has settled.
pub const STEP_TIME_S: f64 = 11.0;
/// Sensor seeds.
pub const SEEDS: usize = 3;
/// The scenario every cell runs.
pub const SCENARIO: &str = "wipe_flat";
/// Counted periods of the one execution (2 s each): 23.5 s in all.
const PERIODS: i64 = 10;
/// Where the frequency response's window may start (s into the execution): the touch-down
/// and its settling are over.
const WINDOW_FROM_S: f64 = 6.0;

/// What a cell does to the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Excitation {
    Still,
    Sine(f64),
    Step,
}

impl Excitation {
    fn case(self) -> String {
        match self {
            Excitation::Still => "still".into(),
            Excitation::Sine(f) => format!("sine_{f}hz"),
            Excitation::Step => "step".into(),
        }
    }

    fn overrides(self) -> Vec<Override> {
        let f = |k: &str, v: f64| (k.to_string(), toml::Value::Float(v));
        match self {
            Excitation::Still => Vec::new(),
            Excitation::Sine(hz) => vec![
                f("surface.shift_amplitude_m", AMPLITUDE_M),
                f("surface.shift_frequency_hz", hz),
            ],
            Excitation::Step => vec![
                f("surface.shift_step_m", STEP_M),
                f("surface.shift_step_time_s", STEP_TIME_S),
            ],
        }
    }

    fn all() -> Vec<Excitation> {
        let mut v = vec![Excitation::Still];
        v.extend(FREQUENCIES_HZ.iter().map(|&f| Excitation::Sine(f)));
        v.push(Excitation::Step);
        v
    }
}

fn cell_id(method: Method, e: Excitation, seed: usize) -> String {
    format!("{method}__{}__s{seed}", e.case())
}

/// The plan: every method x (still, each sine, the step) x seeds 1-3.
pub fn plan() -> Result<Plan, StudyError> {
    let file = scenario::resolve(SCENARIO);
    let common: Vec<Override> = vec![
        ("surface.perceived".into(), toml::Value::Boolean(false)),
        ("wiping.executions".into(), toml::Value::Integer(1)),
        ("wiping.periods".into(), toml::Value::Integer(PERIODS)),
    ];
    let mut cells = Vec::new();
    for &method in &Method::ALL {
        let tuned = crate::tune::under_file(&crate::tune::tuned_overrides(method)?, &file)?;
        for e in Excitation::all() {
            for seed in 1..=SEEDS {
                let mut overrides = tuned.clone();
                overrides.extend(common.iter().cloned());
                overrides.extend(e.overrides());
                overrides.push((
                    "wiping.method".into(),
                    toml::Value::String(method.to_string()),
                ));
                overrides.push(("sensing.seed".into(), toml::Value::Integer(seed as i64)));
                cells.push(Cell {
                    index: cells.len(),
                    id: cell_id(method, e, seed),
                    scenario: SCENARIO.into(),
                    file: file.clone(),
                    params: vec![
                        ("method".into(), method.to_string()),
                        ("case".into(), e.case()),
                        ("seed".into(), seed.to_string()),
                    ],
                    overrides,
                });
            }
        }
    }
    Ok(Plan {
        name: "bandwidth".into(),
        description: "each method's force loop against an unknown sine and step of the surface"
            .into(),
        param_columns: vec!["method".into(), "case".into(), "seed".into()],
        cells,
        shard_by: None,
    })
}

/// One run's time series: time (s), MuJoCo's normal force (N), the surface's shift (m).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Time into the execution (s).
    pub t: Vec<f64>,
    /// MuJoCo's contact normal force (N).
    pub force: Vec<f64>,
    /// The surface's shift along its normal (m).
    pub shift: Vec<f64>,
}

impl Trace {
    fn read(path: &Path) -> Result<Trace, StudyError> {
        let t = Table::read(path)?;
        let col = |name: &str| -> Result<Vec<f64>, StudyError> {
            let c = t.column(name).ok_or_else(|| {
                StudyError::spec(path, format!("the time series has no column `{name}`"))
            })?;
            Ok(t.rows
                .iter()
                .map(|r| r[c].parse().unwrap_or(f64::NAN))
                .collect())
        };
        let shift_mm = col("surface_shift_mm")?;
        Ok(Trace {
            t: col("t")?,
            force: col("force_contact")?,
            shift: shift_mm.iter().map(|v| v * 1e-3).collect(),
        })
    }
}

/// The amplitude of `x`'s component at `hz` over the samples `from..` of `t` trimmed to a
/// whole number of cycles (ending at the last sample): `|(2/N) Σ x e^{-iωt}|`. `None` when
/// the window holds less than one cycle.
pub fn lock_in(t: &[f64], x: &[f64], hz: f64, from_s: f64) -> Option<f64> {
    let end = *t.last()?;
    let cycles = ((end - from_s) * hz).floor();
    if cycles < 1.0 {
        return None;
    }
    let start = end - cycles / hz;
    let w = std::f64::consts::TAU * hz;
    let (mut s, mut c, mut n) = (0.0, 0.0, 0usize);
    for (&ti, &xi) in t.iter().zip(x) {
        if ti > start && xi.is_finite() {
            s += xi * (w * ti).sin();
            c += xi * (w * ti).cos();
            n += 1;
        }
    }
    (n > 0).then(|| 2.0 / n as f64 * s.hypot(c))
}

/// The force's gain (N/m) of `run` at `hz`, its still twin's force taken out.
fn gain(run: &Trace, still: &Trace, hz: f64) -> Option<f64> {
    let n = run.t.len().min(still.t.len());
    let df: Vec<f64> = (0..n).map(|i| run.force[i] - still.force[i]).collect();
    let force = lock_in(&run.t[..n], &df, hz, WINDOW_FROM_S)?;
    let shift = lock_in(&run.t[..n], &run.shift[..n], hz, WINDOW_FROM_S)?;
    (shift > 0.0).then_some(force / shift)
}

/// `x` averaged over `half` samples either side.
fn smoothed(x: &[f64], half: usize) -> Vec<f64> {
    (0..x.len())
        .map(|i| {
            let w = &x[i.saturating_sub(half)..(i + half + 1).min(x.len())];
            w.iter().sum::<f64>() / w.len() as f64
        })
        .collect()
}

/// The step's figures of one method and seed.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResponse {
    /// 10-90 % rise of the loop's correction (s); NaN when it never rises.
    pub rise_s: f64,
    /// When the method's force error last leaves ±10 % of the open loop's step (s after
    /// the step); NaN when it never enters the band.
    pub settle_s: f64,
    /// S at [`STEP_FREQUENCIES_HZ`], from the two responses' spectra.
    pub sensitivity: Vec<f64>,
    /// The correction's final value over the open loop's step of force.
    pub recovered: f64,
    /// The open loop's step of force (N).
    pub open_step_n: f64,
}

/// The step response of `run` against `open` (`fixed_offset`'s step run), each less its
/// still twin.
pub fn step_response(
    (run, still): (&Trace, &Trace),
    (open, open_still): (&Trace, &Trace),
) -> StepResponse {
    let n = [run, still, open, open_still]
        .iter()
        .map(|r| r.t.len())
        .min()
        .unwrap_or(0);
    let half = 10; // 20 ms at 1 kHz: the contact's chatter
    let d = |a: &Trace, b: &Trace| {
        smoothed(
            &(0..n).map(|i| a.force[i] - b.force[i]).collect::<Vec<_>>(),
            half,
        )
    };
    let (dm, dopen) = (d(run, still), d(open, open_still));
    let t = &run.t[..n];
    let mean_over = |x: &[f64], from: f64, to: f64| {
        let v: Vec<f64> = t
            .iter()
            .zip(x)
            .filter(|(&ti, _)| ti >= from && ti <= to)
            .map(|(_, &v)| v)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let end = t.last().copied().unwrap_or(0.0);
    let open_step_n = mean_over(&dopen, STEP_TIME_S + 3.0, end);
    let correction: Vec<f64> = dopen.iter().zip(&dm).map(|(o, m)| o - m).collect();
    let last = mean_over(&correction, end - 3.0, end);
    let crossing = |level: f64| {
        t.iter()
            .zip(&correction)
            .find(|(&ti, &c)| ti >= STEP_TIME_S && c >= level * last)
            .map_or(f64::NAN, |(&ti, _)| ti)
    };
    let rise_s = if last > 0.0 {
        crossing(0.9) - crossing(0.1)
    } else {
        f64::NAN
    };
    let outside = t
        .iter()
        .zip(&dm)
        .filter(|(&ti, &e)| ti >= STEP_TIME_S && e.abs() > 0.1 * open_step_n.abs())
        .map(|(&ti, _)| ti)
        .next_back();
    let settle_s = match outside {
        Some(ti) if ti < end - 1.0 => ti - STEP_TIME_S,
        Some(_) => f64::NAN,
        None => 0.0,
    };
    let window = |x: &[f64]| -> Vec<(f64, f64)> {
        (1..n)
            .filter(|&i| t[i] >= STEP_TIME_S - 0.1 && t[i] <= STEP_TIME_S + STEP_WINDOW_S)
            .map(|i| (t[i], x[i] - x[i - 1]))
            .collect()
    };
    let (im, io) = (window(&dm), window(&dopen));
    let sensitivity = STEP_FREQUENCIES_HZ
        .iter()
        .map(|&hz| fourier(&im, hz) / fourier(&io, hz))
        .collect();
    StepResponse {
        rise_s,
        settle_s,
        sensitivity,
        recovered: last / open_step_n,
        open_step_n,
    }
}

/// `|Σ x_k e^{-iωt_k}|` of the samples `(t_k, x_k)` at `hz`.
fn fourier(samples: &[(f64, f64)], hz: f64) -> f64 {
    let w = std::f64::consts::TAU * hz;
    let (s, c) = samples.iter().fold((0.0, 0.0), |(s, c), &(t, x)| {
        (s + x * (w * t).sin(), c + x * (w * t).cos())
    });
    s.hypot(c)
}

/// Where `s` (sensitivity at `hz`, ascending) first rises through 1/√2, interpolated on
/// log f: `Ok(f)`, or `Err(true)` when it is above 1/√2 at the lowest frequency, `Err(false)`
/// when it stays below it up to the highest.
pub fn minus_3db(hz: &[f64], s: &[f64]) -> Result<f64, bool> {
    let level = std::f64::consts::FRAC_1_SQRT_2;
    // Only the measured points (a NaN is a frequency the runs did not give).
    let (hz, s): (Vec<f64>, Vec<f64>) = hz
        .iter()
        .zip(s)
        .filter(|(f, v)| f.is_finite() && v.is_finite())
        .map(|(&f, &v)| (f, v))
        .unzip();
    if s.first().is_some_and(|&v| v >= level) {
        return Err(true);
    }
    for i in 1..hz.len() {
        if s[i] >= level {
            let (a, b) = (s[i - 1], s[i]);
            let x = (level - a) / (b - a);
            return Ok((hz[i - 1].ln() + x * (hz[i].ln() - hz[i - 1].ln())).exp());
        }
    }
    Err(false)
}

/// One method's row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The method.
    pub method: Method,
    /// Its gain at each sine's frequency (N/mm), the seeds' mean.
    pub gain_n_per_mm: Vec<f64>,
    /// Its sensitivity at each of [`frequencies`] (the sines', then the step's), the seeds'
    /// mean of the paired ratios.
    pub sensitivity: Vec<f64>,
    /// The −3 dB frequency (see [`minus_3db`]).
    pub minus_3db_hz: Result<f64, bool>,
    /// The step's figures per seed.
    pub steps: Vec<StepResponse>,
}

fn mean(v: &[f64]) -> f64 {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        f64::NAN
    } else {
        f.iter().sum::<f64>() / f.len() as f64
    }
}

/// Every frequency of the table (Hz): the sines', then the step spectrum's.
pub fn frequencies() -> Vec<f64> {
    FREQUENCIES_HZ
        .iter()
        .chain(&STEP_FREQUENCIES_HZ)
        .copied()
        .collect()
}

/// The largest sensitivity and its frequency (Hz).
pub fn peak(s: &[f64]) -> (f64, f64) {
    frequencies()
        .into_iter()
        .zip(s.iter().copied())
        .filter(|(_, v)| v.is_finite())
        .fold(
            (f64::NAN, 0.0),
            |(f, m), (hz, v)| {
                if v > m {
                    (hz, v)
                } else {
                    (f, m)
                }
            },
        )
}

/// The rows, from the cells under `cells_dir` (each `ID/timeseries.csv`).
pub fn rows(cells_dir: &Path) -> Result<Vec<Row>, StudyError> {
    let read = |m: Method, e: Excitation, k: usize| {
        Trace::read(&cells_dir.join(cell_id(m, e, k)).join("timeseries.csv"))
    };
    let open = Method::FixedOffset;
    let mut out = Vec::new();
    for &method in &Method::ALL {
        let mut gains = vec![Vec::new(); FREQUENCIES_HZ.len()];
        let mut ratios = vec![Vec::new(); FREQUENCIES_HZ.len()];
        let mut steps = Vec::new();
        for k in 1..=SEEDS {
            let still = read(method, Excitation::Still, k)?;
            let open_still = read(open, Excitation::Still, k)?;
            for (i, &hz) in FREQUENCIES_HZ.iter().enumerate() {
                let g = gain(&read(method, Excitation::Sine(hz), k)?, &still, hz);
                let g0 = gain(&read(open, Excitation::Sine(hz), k)?, &open_still, hz);
                gains[i].push(g.map_or(f64::NAN, |g| g * 1e-3));
                ratios[i].push(match (g, g0) {
                    (Some(g), Some(g0)) => g / g0,
                    _ => f64::NAN,
                });
            }
            let step = read(method, Excitation::Step, k)?;
            let open_step = read(open, Excitation::Step, k)?;
            steps.push(step_response((&step, &still), (&open_step, &open_still)));
        }
        let mut sensitivity: Vec<f64> = ratios.iter().map(|r| mean(r)).collect();
        for i in 0..STEP_FREQUENCIES_HZ.len() {
            let v: Vec<f64> = steps.iter().map(|x| x.sensitivity[i]).collect();
            sensitivity.push(mean(&v));
        }
        out.push(Row {
            method,
            gain_n_per_mm: gains.iter().map(|g| mean(g)).collect(),
            minus_3db_hz: minus_3db(&frequencies(), &sensitivity),
            sensitivity,
            steps,
        });
    }
    Ok(out)
}

/// The speed (m/s, RMS) of the shipped circle pattern of RMS radius `amplitude_m` and
/// period `period_s`.
pub fn pattern_speed(amplitude_m: f64, period_s: f64) -> f64 {
    std::f64::consts::TAU * amplitude_m / period_s
}

fn range_text(v: &[f64], unit: &str, scale: f64) -> String {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        return "never".into();
    }
    let lo = f.iter().copied().fold(f64::INFINITY, f64::min) * scale;
    let hi = f.iter().copied().fold(f64::NEG_INFINITY, f64::max) * scale;
    format!("{:.2}{unit} [{lo:.2}, {hi:.2}]", mean(&f) * scale)
}

/// The bandwidth table in Markdown.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from("# The force loop's bandwidth\n\n");
    let _ = writeln!(
        s,
        "`bench bandwidth`: `{SCENARIO}` with the plane moving along its normal while the controller believes it still (`surface.perceived = false`), one cold execution, each method's tuned configuration, realistic sensing, the nominal arm and pad, sensor seeds 1-{SEEDS}. Sensitivity S(f), by frequency: the method's force response over `fixed_offset`'s (no force feedback), paired by seed, the seeds' mean; 0.25-4.8 Hz from a {:.0} mm sine of the surface, 6-30 Hz from the spectra of the step responses. −3 dB: where S first rises through 0.71 (interpolated on log f). Step: {:.0} mm toward the pad at {STEP_TIME_S} s; rise: 10-90 % of the loop's correction; settling: until the force error stays within ±10 % of the open loop's step; recovered: the correction's final value over that step; each the mean [min, max] over seeds.\n",
        AMPLITUDE_M * 1e3,
        STEP_M * 1e3
    );
    let mut columns: Vec<String> = frequencies().iter().map(|f| format!("{f} Hz")).collect();
    columns.extend(
        [
            "−3 dB (Hz)",
            "peak S (at Hz)",
            "rise (s)",
            "settling (s)",
            "recovered",
        ]
        .map(String::from),
    );
    s.push_str(&sweep::table::markdown_header(&["method"], &columns));
    for r in rows {
        let _ = write!(s, "| {} |", r.method);
        for v in &r.sensitivity {
            let _ = write!(s, " {v:.2} |");
        }
        let all = frequencies();
        let f3 = match r.minus_3db_hz {
            Ok(f) => format!("{f:.1}"),
            Err(true) => format!("< {}", all[0]),
            Err(false) => format!("> {}", all[all.len() - 1]),
        };
        let (at, top) = peak(&r.sensitivity);
        let of = |f: fn(&StepResponse) -> f64| r.steps.iter().map(f).collect::<Vec<f64>>();
        let _ = writeln!(
            s,
            " {f3} | {top:.2} ({at}) | {} | {} | {} |",
            range_text(&of(|x| x.rise_s), "", 1.0),
            range_text(&of(|x| x.settle_s), "", 1.0),
            range_text(&of(|x| x.recovered), " %", 100.0)
        );
    }
    if let Some(open) = rows.iter().find(|r| r.method == Method::FixedOffset) {
        let g: Vec<String> = open
            .gain_n_per_mm
            .iter()
            .map(|g| format!("{g:.2}"))
            .collect();
        let _ = writeln!(
            s,
            "\nThe open loop's gain (`fixed_offset`, N per mm of surface), by frequency: {}.",
            g.join(", ")
        );
    }
    s
}

/// Runs the study into `out`: the cells, then `bandwidth.md` and `bandwidth.csv`.
pub fn run(out: &Path, how: &crate::study::How) -> Result<(String, Vec<PathBuf>), StudyError> {
    crate::study::conduct(&Bandwidth, out, how)
}

struct Bandwidth;

impl crate::study::Study for Bandwidth {
    type Outcome = (String, Vec<PathBuf>);
    const KIND: &'static str = "bandwidth";

    fn conduct(
        &self,
        out: &Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<Self::Outcome, StudyError> {
        let report = sweeps.run("", &plan()?)?;
        if let Some((id, why)) = sweep::failures(&report.table).first() {
            return Err(StudyError::Argument(format!(
                "bandwidth: the cell {id} did not run ({why}); its figures would be missing"
            )));
        }
        if sweeps.options().shard.is_some() {
            return Ok((String::new(), vec![report.summary_file]));
        }
        let rows = rows(&out.join("cells"))?;
        let md = markdown(&rows);
        let file = out.join("bandwidth.md");
        sweep::table::write_atomic(&file, md.as_bytes())?;
        let csv = out.join("bandwidth.csv");
        Table::from_serialize(&csv_rows(&rows))?.write_atomic(&csv)?;
        Ok((md, vec![report.summary_file, file, csv]))
    }
}

/// One (method, frequency) line of `bandwidth.csv`.
#[derive(serde::Serialize)]
struct CsvRow {
    method: String,
    frequency_hz: f64,
    gain_n_per_mm: f64,
    sensitivity: f64,
    minus_3db_hz: f64,
    step_rise_s: f64,
    step_settle_s: f64,
    step_recovered: f64,
}

fn csv_rows(rows: &[Row]) -> Vec<CsvRow> {
    let mut v = Vec::new();
    for r in rows {
        for (i, hz) in frequencies().into_iter().enumerate() {
            v.push(CsvRow {
                method: r.method.to_string(),
                frequency_hz: hz,
                gain_n_per_mm: r.gain_n_per_mm.get(i).copied().unwrap_or(f64::NAN),
                sensitivity: r.sensitivity[i],
                minus_3db_hz: r.minus_3db_hz.unwrap_or(f64::NAN),
                step_rise_s: mean(&r.steps.iter().map(|x| x.rise_s).collect::<Vec<_>>()),
                step_settle_s: mean(&r.steps.iter().map(|x| x.settle_s).collect::<Vec<_>>()),
                step_recovered: mean(&r.steps.iter().map(|x| x.recovered).collect::<Vec<_>>()),
            });
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lock-in gives a sine's amplitude over whole cycles, a constant and a line 3.3
    /// times faster beside it (their leakage into a window of at least 4 cycles is under
    /// 0.5 / (π · 2.3 · 4) = 0.017; the study's still twin removes the pattern's own lines
    /// before the lock-in, so nothing nearer has to be rejected).
    #[test]
    fn the_lock_in_reads_a_sines_amplitude_beside_other_content() {
        let t: Vec<f64> = (0..23_500).map(|i| f64::from(i) * 1e-3).collect();
        for hz in FREQUENCIES_HZ {
            let x: Vec<f64> = t
                .iter()
                .map(|&t| {
                    5.0 + 0.8 * (std::f64::consts::TAU * hz * t + 0.3).sin()
                        + 0.5 * (std::f64::consts::TAU * 3.3 * hz * t).sin()
                })
                .collect();
            let a = lock_in(&t, &x, hz, WINDOW_FROM_S).unwrap();
            assert!((a - 0.8).abs() < 0.02, "{hz} Hz: {a}");
        }
        assert!(lock_in(&t[..100], &t[..100], 0.25, 0.0).is_none());
    }

    /// The −3 dB crossing is interpolated on log f, and its two open ends are told apart.
    #[test]
    fn the_crossing_is_interpolated_on_log_frequency() {
        let hz = [1.0, 4.0];
        let level = std::f64::consts::FRAC_1_SQRT_2;
        let f = minus_3db(&hz, &[level - 0.2, level + 0.2]).unwrap();
        assert!((f - 2.0).abs() < 1e-12, "{f}");
        assert_eq!(minus_3db(&hz, &[0.9, 1.0]), Err(true));
        assert_eq!(minus_3db(&hz, &[0.1, 0.2]), Err(false));
    }

    /// A first-order loop of time constant τ corrects a step with the closed-form 10-90 %
    /// rise τ ln 9, settles within ±10 % at τ ln 10, recovers it all, and its step spectrum
    /// gives the first-order sensitivity |S| = ωτ / √(1 + ω²τ²).
    #[test]
    fn a_first_order_correction_rises_in_tau_ln_9() {
        let r = first_order(0.2);
        assert!((r.rise_s - 0.2 * 9f64.ln()).abs() < 0.025, "{r:?}");
        assert!((r.settle_s - 0.2 * 10f64.ln()).abs() < 0.02, "{r:?}");
        assert!((r.recovered - 1.0).abs() < 1e-3, "{r:?}");
        assert!((r.open_step_n - 1.7).abs() < 1e-9, "{r:?}");
        let tau = 0.02;
        let r = first_order(tau);
        for (hz, s) in STEP_FREQUENCIES_HZ.iter().zip(&r.sensitivity) {
            let wt = std::f64::consts::TAU * hz * tau;
            let exact = wt / (1.0 + wt * wt).sqrt();
            assert!((s - exact).abs() < 0.03, "{hz} Hz: {s} against {exact}");
        }
    }

    fn first_order(tau: f64) -> StepResponse {
        let t: Vec<f64> = (0..20_000).map(|i| f64::from(i) * 1e-3).collect();
        let flat = Trace {
            t: t.clone(),
            force: vec![5.0; t.len()],
            shift: vec![0.0; t.len()],
        };
        let step = |correct: bool| Trace {
            force: t
                .iter()
                .map(|&ti| {
                    if ti < STEP_TIME_S {
                        5.0
                    } else if correct {
                        5.0 + 1.7 * (-(ti - STEP_TIME_S) / tau).exp()
                    } else {
                        6.7
                    }
                })
                .collect(),
            ..flat.clone()
        };
        step_response((&step(true), &flat), (&step(false), &flat))
    }
}
