//! What a CC-DMP wiping method remembers of the coupling term between executions, and
//! how it indexes it: over the contact position (the paper's LWPR), over the pattern's
//! phase (iterative learning control, the approach the paper argues against), a fixed
//! value (no force feedback), or nothing.

use cc_dmp::Lwpr;
use nalgebra::{DVector, Vector2};
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::ControllerError;

/// One training sample of the coupling term: for LWPR, taken in a counted period while in
/// contact; for the phase table, at every tick of the wiping part of an execution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingSample {
    /// Contact position u (m, the tool's x, y in the leader frame).
    pub contact: Vector2<f64>,
    /// Index of the pattern's phase over the execution (see [`PhaseTable::index`]).
    pub phase_index: usize,
    /// The coupling term applied (K·m): the learned part plus eq. 6's correction.
    pub coupling: f64,
    /// Eq. 6's correction in it (K·m): the online feedback, the error signal of ILC.
    pub feedback: f64,
}

/// The coupling term over the pattern's phase, learned across executions by iterative
/// learning control (Gams, Nemec, Ijspeert and Ude, "Coupling movement primitives:
/// interaction with the environment and bimanual tasks", IEEE T-RO 2014), in the
/// feedback-based form with a lead and a Q-filter of Bristow, Tharayil and Alleyne ("A
/// survey of iterative learning control", IEEE Control Systems 2006, eq. 2 and Sec.
/// "Q-filter"): `C_{j+1}(i) = Q(C_j(i) + L δ_j(i + lead))`, where `C_j` is the
/// feedforward execution `j` applied at index `i`, `δ_j` the correction the online force
/// controller (eq. 6) added to it (its feedback, the error signal), `L` the learning gain,
/// `lead` the loop's delay in bins and `Q` a zero-phase moving average over neighbouring
/// indices. The index is the pattern's period count and its phase within the period, over
/// the whole execution, touch-down period included, so the table is indexed by where the
/// motion is in time, not by where the tool is on the surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseTable {
    /// Phase bins per period of the pattern.
    pub bins_per_period: usize,
    /// Learning gain L (1 = the feedforward becomes last execution's applied coupling).
    pub gain: f64,
    /// Half-width of the moving average Q (bins).
    pub smoothing_bins: usize,
    /// The lead of the update (bins; 0 in tables written before it existed).
    #[serde(default)]
    pub lead_bins: usize,
    /// The learned coupling (K·m) per index; NaN where nothing was learned yet.
    pub values: Vec<f64>,
}

impl PhaseTable {
    /// An empty table for `periods` periods (touch-down period included).
    pub fn new(bins_per_period: usize, gain: f64, smoothing_bins: usize, periods: usize) -> Self {
        PhaseTable {
            bins_per_period,
            gain,
            smoothing_bins,
            lead_bins: 0,
            values: vec![f64::NAN; bins_per_period * periods],
        }
    }

    /// The same with a lead of `lead_bins`.
    pub fn with_lead(mut self, lead_bins: usize) -> Self {
        self.lead_bins = lead_bins;
        self
    }

    /// The index of period `period` (0 = touch-down) at phase `phase` (rad, 0..2 pi).
    pub fn index(&self, period: u32, phase: f64) -> usize {
        let frac = (phase / std::f64::consts::TAU).rem_euclid(1.0);
        let bin = ((frac * self.bins_per_period as f64) as usize).min(self.bins_per_period - 1);
        period as usize * self.bins_per_period + bin
    }

    /// The learned coupling at `index` (0 where nothing was learned).
    pub fn value(&self, index: usize) -> f64 {
        self.values
            .get(index)
            .copied()
            .filter(|v| v.is_finite())
            .unwrap_or(0.0)
    }

    /// The learned coupling at period `period`, phase `phase` (rad), interpolated linearly
    /// between the bins' centres (held beyond the first and the last), so the feedforward
    /// has no steps.
    pub fn interpolated(&self, period: u32, phase: f64) -> f64 {
        let frac = (phase / std::f64::consts::TAU).rem_euclid(1.0);
        let x = (period as f64 + frac) * self.bins_per_period as f64 - 0.5;
        let last = self.values.len().saturating_sub(1) as f64;
        let x = x.clamp(0.0, last);
        let i = x.floor() as usize;
        let w = x - i as f64;
        if w == 0.0 {
            self.value(i)
        } else {
            (1.0 - w) * self.value(i) + w * self.value(i + 1)
        }
    }

    /// Whether anything was learned.
    pub fn is_learned(&self) -> bool {
        self.values.iter().any(|v| v.is_finite())
    }

    /// One ILC iteration from an execution's samples: each index takes the feedforward it
    /// applied plus `L` times the mean feedback `lead_bins` later, then Q smooths the table.
    pub fn learn(&mut self, samples: &[CouplingSample]) {
        let n = self.values.len();
        let (mut sum, mut count) = (vec![0.0; n], vec![0usize; n]);
        for s in samples {
            if let Some(i) = s.phase_index.checked_sub(self.lead_bins).filter(|&i| i < n) {
                sum[i] += s.feedback;
                count[i] += 1;
            }
        }
        let updated: Vec<f64> = (0..n)
            .map(|i| {
                if count[i] == 0 {
                    return self.values[i];
                }
                // What was applied: the learned value, 0 where nothing was learned yet.
                self.value(i) + self.gain * sum[i] / count[i] as f64
            })
            .collect();
        let h = self.smoothing_bins;
        let mut smoothed: Vec<f64> = (0..n)
            .map(|i| {
                let window = &updated[i.saturating_sub(h)..(i + h + 1).min(n)];
                let finite: Vec<f64> = window.iter().copied().filter(|v| v.is_finite()).collect();
                if updated[i].is_finite() && !finite.is_empty() {
                    finite.iter().sum::<f64>() / finite.len() as f64
                } else {
                    updated[i]
                }
            })
            .collect();
        // Indices never visited (the lead's last bins, an execution stopped early) take
        // the nearest learned value.
        let learned: Vec<usize> = (0..n).filter(|&i| smoothed[i].is_finite()).collect();
        if let (Some(&first), Some(&last)) = (learned.first(), learned.last()) {
            let (head, tail) = (smoothed[first], smoothed[last]);
            smoothed[..first].fill(head);
            smoothed[last + 1..].fill(tail);
            for i in first..last {
                if !smoothed[i + 1].is_finite() {
                    smoothed[i + 1] = smoothed[i];
                }
            }
        }
        self.values = smoothed;
    }
}

/// The coupling over the contact position as LWPR learns it (eq. 5's role): a *trend*
/// model with wide receptive fields, which carries what was learned to a new path, speed
/// or amplitude, and an optional *detail* model with narrow ones, trained on what the trend
/// leaves (`C_applied - C_trend(u)`), which keeps what one repeated path needs where its
/// passes lie close together (the coupling of a curved surface also depends on how the pad
/// meets each point, which a wide field averages over neighbouring passes). Away from the
/// detail's own data its prediction fades to the trend: it is shrunk toward zero by a prior
/// weight of LWPR's activation threshold for a new field (`w_gen`),
/// `C(u) = C_trend(u) + C_detail(u) Σw / (Σw + w_gen)`.
#[derive(Debug, Clone)]
pub struct CouplingModel {
    /// Wide fields: the surface's trend.
    pub trend: Lwpr,
    /// Narrow fields on the trend's residual, or none.
    pub detail: Option<Lwpr>,
}

impl CouplingModel {
    /// The coupling at `input` (the contact position, a 2-vector). Allocates nothing.
    pub fn predict(&self, input: &DVector<f64>) -> f64 {
        let trend = self.trend.predict(input);
        match &self.detail {
            None => trend,
            Some(d) => {
                let (y, support) = d.predict_with_support(input);
                trend + y * support / (support + d.config().w_gen)
            }
        }
    }

    /// Learns from an execution's samples: the trend from the applied coupling, then, with
    /// `refine`, the detail from what the updated trend leaves. The wiping controller refines
    /// after an execution that started from a learned coupling on a surface perceived at
    /// rest. A cold execution's coupling lags the surface while eq. 6 finds it, and that lag
    /// is what a narrow field would keep. On a moving surface the coupling's fine structure
    /// comes from the surface's motion, whose phase at a contact position changes from one
    /// execution to the next: it is not a function of the contact position.
    pub fn learn(&mut self, samples: &[CouplingSample], refine: bool) {
        let mut input = DVector::zeros(2);
        for s in samples {
            input[0] = s.contact.x;
            input[1] = s.contact.y;
            self.trend.update(&input, s.coupling);
        }
        if let Some(detail) = self.detail.as_mut().filter(|_| refine) {
            for s in samples {
                input[0] = s.contact.x;
                input[1] = s.contact.y;
                let residual = s.coupling - self.trend.predict(&input);
                detail.update(&input, residual);
            }
        }
    }

    /// Whether anything was learned.
    pub fn is_learned(&self) -> bool {
        self.trend.num_receptive_fields() > 0
    }

    /// As JSON: the trend model alone when there is no detail (the format of a single LWPR
    /// model), else `{"trend": ..., "detail": ...}`.
    pub fn to_json(&self) -> Result<String, ModelError> {
        match &self.detail {
            None => self.trend.to_json().map_err(ModelError::Lwpr),
            Some(d) => serde_json::to_string(&serde_json::json!({
                "trend": &self.trend,
                "detail": d,
            }))
            .map_err(ModelError::Json),
        }
    }

    /// Reads what [`CouplingModel::to_json`] wrote (a single LWPR model is a trend alone).
    pub fn from_json(text: &str) -> Result<CouplingModel, ModelError> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(ModelError::Json)?;
        if value.get("bins_per_period").is_some() {
            return Err(ModelError::PhaseTableGiven);
        }
        let model = |v: &serde_json::Value, part: &'static str| {
            Lwpr::from_json(&v.to_string()).map_err(|source| ModelError::Part { part, source })
        };
        match (value.get("trend"), value.get("detail")) {
            (Some(t), Some(d)) => Ok(CouplingModel {
                trend: model(t, "trend")?,
                detail: Some(model(d, "detail")?),
            }),
            _ => Ok(CouplingModel {
                trend: Lwpr::from_json(text).map_err(ModelError::Lwpr)?,
                detail: None,
            }),
        }
    }
}

// One memory per controller, held for the whole run: its size does not matter, and a Box
// would only add an indirection to every tick's prediction.
#[allow(clippy::large_enum_variant)]
/// What a CC-DMP wiping method keeps of the coupling term between executions.
#[derive(Debug, Clone)]
pub enum CouplingMemory {
    /// Nothing: every execution starts cold (`ccdmp`).
    Cold,
    /// LWPR over the contact position (`ccdmp_lwpr`, the paper).
    Lwpr {
        /// The model.
        model: CouplingModel,
        /// Whether it learns after each execution.
        learn: bool,
    },
    /// A table over the pattern's phase, learned by ILC (`phase_ilc`).
    Phase {
        /// The table.
        table: PhaseTable,
        /// Whether it learns after each execution.
        learn: bool,
    },
    /// A fixed coupling and no force feedback (`fixed_offset`).
    Fixed {
        /// The coupling term (K·m) that presses the calibrated depth.
        coupling: f64,
    },
}

impl CouplingMemory {
    /// Whether eq. 6's force feedback runs.
    pub fn has_feedback(&self) -> bool {
        !matches!(self, CouplingMemory::Fixed { .. })
    }

    /// Whether there is a learned (or fixed) value to start from.
    pub fn is_ready(&self) -> bool {
        match self {
            CouplingMemory::Cold => false,
            CouplingMemory::Lwpr { model, .. } => model.is_learned(),
            CouplingMemory::Phase { table, .. } => table.is_learned(),
            CouplingMemory::Fixed { .. } => true,
        }
    }

    /// The phase index of period `period` at phase `phase` (0 unless indexed by phase).
    pub fn phase_index(&self, period: u32, phase: f64) -> usize {
        match self {
            CouplingMemory::Phase { table, .. } => table.index(period, phase),
            _ => 0,
        }
    }

    /// The remembered coupling at contact position `u` and at `(period, phase)` of the
    /// pattern; `input` is a preallocated 2-vector (no allocation).
    pub fn predict(
        &self,
        u: &Vector2<f64>,
        (period, phase): (u32, f64),
        input: &mut DVector<f64>,
    ) -> f64 {
        match self {
            CouplingMemory::Cold => 0.0,
            CouplingMemory::Lwpr { model, .. } => {
                input[0] = u.x;
                input[1] = u.y;
                model.predict(input)
            }
            CouplingMemory::Phase { table, .. } => table.interpolated(period, phase),
            CouplingMemory::Fixed { coupling } => *coupling,
        }
    }

    /// Learns from an execution's samples (`refine`: see [`CouplingModel::learn`]).
    pub fn learn(&mut self, samples: &[CouplingSample], refine: bool) {
        match self {
            CouplingMemory::Lwpr { model, learn: true } => model.learn(samples, refine),
            CouplingMemory::Phase { table, learn: true } => table.learn(samples),
            _ => {}
        }
    }

    /// The learned state as JSON (the LWPR model, or the phase table).
    pub fn to_json(&self) -> Result<Option<String>, ControllerError> {
        let saving = |e: ModelError| ControllerError::Model(ModelError::Saving(Box::new(e)));
        match self {
            CouplingMemory::Lwpr { model, .. } => model.to_json().map(Some).map_err(saving),
            CouplingMemory::Phase { table, .. } => serde_json::to_string(table)
                .map(Some)
                .map_err(|e| saving(ModelError::Json(e))),
            _ => Ok(None),
        }
    }
}

/// Reads a phase table saved by an earlier `phase_ilc` run.
pub fn phase_table_from_json(text: &str) -> Result<PhaseTable, ControllerError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(ModelError::PhaseTableJson)?;
    if value.get("input_dim").is_some() || value.get("trend").is_some() {
        return Err(ModelError::LwprGiven.into());
    }
    let t: PhaseTable = serde_json::from_value(value).map_err(ModelError::PhaseTableJson)?;
    if t.bins_per_period == 0 {
        return Err(ModelError::NoBins.into());
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ilc_with_unit_gain_and_no_smoothing_takes_the_applied_coupling() {
        let mut t = PhaseTable::new(4, 1.0, 0, 2);
        // Cold: the feedback is all that was applied.
        let s = |i, c| CouplingSample {
            contact: Vector2::zeros(),
            phase_index: i,
            coupling: c,
            feedback: c,
        };
        t.learn(&[s(5, 2.0), s(5, 4.0), s(6, 1.0)]);
        assert_relative_eq!(t.value(5), 3.0, epsilon = 1e-12);
        assert_relative_eq!(t.value(6), 1.0, epsilon = 1e-12);
        // Unvisited indices take the nearest learned value.
        assert_relative_eq!(t.value(0), 3.0, epsilon = 1e-12);
        assert_relative_eq!(t.value(7), 1.0, epsilon = 1e-12);
        assert_eq!(
            PhaseTable::new(4, 1.0, 0, 2).value(3),
            0.0,
            "nothing learned yet"
        );
        // A half gain adds half the feedback to what was applied.
        let mut h = t.clone();
        h.gain = 0.5;
        h.learn(&[s(5, 2.0)]);
        assert_relative_eq!(h.value(5), 4.0, epsilon = 1e-12);
    }

    /// The lead learns the feedback of index `i + lead` at `i`: a correction the loop made
    /// late is applied early the next time.
    #[test]
    fn the_lead_moves_the_feedback_earlier() {
        let mut t = PhaseTable::new(10, 1.0, 0, 1).with_lead(2);
        let samples: Vec<CouplingSample> = (0..10)
            .map(|i| CouplingSample {
                contact: Vector2::zeros(),
                phase_index: i,
                coupling: 0.0,
                feedback: if i == 6 { 1.0 } else { 0.0 },
            })
            .collect();
        t.learn(&samples);
        assert_relative_eq!(t.value(4), 1.0, epsilon = 1e-12);
        assert_relative_eq!(t.value(6), 0.0, epsilon = 1e-12);
        // The last two bins have no feedback to lead them: they take the nearest value.
        assert_relative_eq!(t.value(9), t.value(7), epsilon = 1e-12);
    }

    /// The default scales: trend fields sigma 1.5 cm (init_d 44), detail 5.8 mm (300), over
    /// inputs normalised by 0.1 m.
    fn two_scale() -> CouplingModel {
        let lwpr = |init_d| {
            Lwpr::new(
                2,
                cc_dmp::LwprConfig {
                    init_d,
                    norm_in: Some(vec![0.1; 2]),
                    ..Default::default()
                },
            )
        };
        CouplingModel {
            trend: lwpr(44.0),
            detail: Some(lwpr(300.0)),
        }
    }

    /// One execution of a wiping path: 6 circles of radius 2.5 cm whose centres advance
    /// 1.6 cm along x from -4 cm, 200 samples a circle, the coupling `f(x, y)`.
    fn wiping_path(f: impl Fn(f64, f64) -> f64) -> Vec<CouplingSample> {
        (0..1200)
            .map(|i| {
                let (circle, k) = (i / 200, i % 200);
                let phase = std::f64::consts::TAU * k as f64 / 200.0;
                let x = -0.04 + 0.016 * circle as f64 + 0.025 * phase.cos();
                let y = 0.025 * phase.sin();
                CouplingSample {
                    contact: Vector2::new(x, y),
                    phase_index: 0,
                    coupling: f(x, y),
                    feedback: 0.0,
                }
            })
            .collect()
    }

    /// A linear trend with a hollow 6 mm wide (sigma) at (1 cm, 0): finer than the trend's
    /// fields, wider than the detail's.
    fn surface(x: f64, y: f64) -> f64 {
        let r2 = (x - 0.01).powi(2) + y * y;
        20.0 * x + 5.0 * y - 2.0 * (-0.5 * r2 / 0.006f64.powi(2)).exp()
    }

    fn trained() -> CouplingModel {
        let mut m = two_scale();
        let samples = wiping_path(surface);
        for _ in 0..10 {
            m.learn(&samples, true);
        }
        m
    }

    fn rmse_on_path(predict: impl Fn(&DVector<f64>) -> f64) -> f64 {
        let samples = wiping_path(surface);
        let mut x = DVector::zeros(2);
        let sum: f64 = samples
            .iter()
            .map(|s| {
                x[0] = s.contact.x;
                x[1] = s.contact.y;
                (predict(&x) - s.coupling).powi(2)
            })
            .sum();
        (sum / samples.len() as f64).sqrt()
    }

    /// The hollow is finer than the trend's fields, which average it away; the detail model
    /// on the trend's residual keeps it. Measured: 0.073 against 0.186, the hollow's own RMS
    /// over the path being 0.20; bound: at most half the trend's error.
    #[test]
    fn the_detail_keeps_what_the_trend_averages_away() {
        let m = trained();
        let trend = rmse_on_path(|x| m.trend.predict(x));
        let both = rmse_on_path(|x| m.predict(x));
        let hollow = rmse_on_path(|x| 20.0 * x[0] + 5.0 * x[1]);
        eprintln!(
            "path RMSE: two scales {both:.3}, trend {trend:.3}, the hollow itself {hollow:.3}"
        );
        assert!(
            both < 0.5 * trend,
            "two scales {both:.3}, trend alone {trend:.3}"
        );
    }

    /// Off the detail's data the prediction fades to the trend's, which is what carries to
    /// a new path: 2 cm beyond the path's edge (3.4 detail sigmas, activation 0.003) the
    /// detail adds at most 0.1, 5 % of the hollow's depth of 2 (measured: at most 0.02; its
    /// shrinkage factor there is 0.003 / 0.103); 7 cm off, where no detail field is active above LWPR's cutoff, the
    /// prediction is the trend's exactly.
    #[test]
    fn off_its_data_the_detail_fades_to_the_trend() {
        let m = trained();
        for x in [-0.04, 0.0, 0.01, 0.04] {
            let beyond = DVector::from_vec(vec![x, 0.045]);
            let added = m.predict(&beyond) - m.trend.predict(&beyond);
            eprintln!("2 cm beyond the path at x = {x}: the detail adds {added:.4}");
            assert!(added.abs() <= 0.1, "at x = {x}: the detail adds {added}");
        }
        let far = DVector::from_vec(vec![0.0, 0.095]);
        assert_eq!(m.predict(&far), m.trend.predict(&far));
    }

    /// An execution that does not refine (a cold one, or one on a moving surface) teaches
    /// the trend only: the detail stays empty and the prediction is the trend's.
    #[test]
    fn an_execution_that_does_not_refine_teaches_the_trend_only() {
        let mut m = two_scale();
        m.learn(&wiping_path(surface), false);
        assert!(m.is_learned());
        assert_eq!(m.detail.as_ref().map(Lwpr::num_receptive_fields), Some(0));
        let x = DVector::from_vec(vec![0.01, 0.0]);
        assert_eq!(m.predict(&x), m.trend.predict(&x));
    }

    #[test]
    fn a_coupling_model_survives_json_and_a_single_lwpr_reads_as_its_trend() {
        let m = trained();
        let back = CouplingModel::from_json(&m.to_json().unwrap()).unwrap();
        let x = DVector::from_vec(vec![0.012, -0.004]);
        assert_eq!(back.predict(&x), m.predict(&x));
        assert!(back.detail.is_some());
        let single = CouplingModel::from_json(&m.trend.to_json().unwrap()).unwrap();
        assert!(single.detail.is_none());
        assert_eq!(single.predict(&x), m.trend.predict(&x));
        assert!(CouplingModel::from_json("{\"trend\": 1, \"detail\": 2}").is_err());
    }

    /// A model of the other format is refused by type, with the words it always had, and a
    /// model that does not read keeps its cause.
    #[test]
    fn learned_model_errors_keep_their_text_and_cause() {
        use std::error::Error;
        let table = serde_json::to_string(&PhaseTable::new(4, 1.0, 0, 2)).unwrap();
        let err = CouplingModel::from_json(&table).unwrap_err();
        assert!(matches!(err, ModelError::PhaseTableGiven));
        assert_eq!(
            ControllerError::Model(err).to_string(),
            "learned model: this is a phase table written by `phase_ilc`, not an LWPR coupling \
             model; give it to `wiping.method = \"phase_ilc\"`"
        );
        let lwpr = trained().trend.to_json().unwrap();
        let err = phase_table_from_json(&lwpr).unwrap_err();
        assert!(matches!(err, ControllerError::Model(ModelError::LwprGiven)));
        assert_eq!(
            err.to_string(),
            "learned model: this is an LWPR coupling model written by `ccdmp_lwpr`, not a phase \
             table; give it to `wiping.method = \"ccdmp_lwpr\"`"
        );
        let err = CouplingModel::from_json("{\"trend\": 1, \"detail\": 2}").unwrap_err();
        assert!(
            matches!(err, ModelError::Part { part: "trend", .. }),
            "{err}"
        );
        let cause = err.source().expect("the trend's error").to_string();
        assert_eq!(err.to_string(), format!("its trend model: {cause}"));
    }

    /// Between two bins' centres the feedforward is their linear blend; at a centre it is
    /// the bin's value.
    #[test]
    fn the_feedforward_interpolates_between_bin_centres() {
        let mut t = PhaseTable::new(4, 1.0, 0, 1);
        t.values = vec![0.0, 4.0, 8.0, 12.0];
        let at = |bin: f64| t.interpolated(0, std::f64::consts::TAU * bin / 4.0);
        assert_relative_eq!(at(1.5), 4.0, epsilon = 1e-12);
        assert_relative_eq!(at(2.0), 6.0, epsilon = 1e-12);
        assert_relative_eq!(at(0.1), 0.0, epsilon = 1e-12);
        assert_relative_eq!(at(3.9), 12.0, epsilon = 1e-12);
    }

    #[test]
    fn the_index_counts_periods_and_bins() {
        let t = PhaseTable::new(50, 1.0, 0, 3);
        assert_eq!(t.index(0, 0.0), 0);
        assert_eq!(t.index(1, 0.0), 50);
        assert_eq!(t.index(2, std::f64::consts::PI), 125);
        assert_eq!(t.index(0, std::f64::consts::TAU - 1e-9), 49);
    }
}
