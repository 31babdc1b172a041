//! What a CC-DMP wiping method remembers of the coupling term between executions, and
//! how it indexes it: over the contact position (the paper's LWPR), over the pattern's
//! phase (iterative learning control, the approach the paper argues against), a fixed
//! value (no force feedback), or nothing.

use cc_dmp::Lwpr;
use nalgebra::{DVector, Vector2};
use serde::{Deserialize, Serialize};

use crate::ControllerError;

/// One training sample of the coupling term, taken in a counted period while in contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingSample {
    /// Contact position u (m, the tool's x, y in the leader frame).
    pub contact: Vector2<f64>,
    /// Index of the pattern's phase over the execution (see [`PhaseTable::index`]).
    pub phase_index: usize,
    /// The coupling term applied (K·m): the learned part plus eq. 6's correction.
    pub coupling: f64,
}

/// The coupling term over the pattern's phase, learned across executions by iterative
/// learning control (Gams, Nemec, Ijspeert and Ude, "Coupling movement primitives:
/// interaction with the environment and bimanual tasks", IEEE T-RO 2014):
/// `C_{j+1}(i) = Q(C_j(i) + L (C_applied,j(i) - C_j(i)))`, where `C_applied` is what the
/// online force controller (eq. 6) produced at phase index `i` in execution `j` (its
/// feedback is the error signal), `L` the learning gain and `Q` a zero-phase moving average
/// over neighbouring indices. The index is the pattern's period count and its phase within
/// the period, so the table is indexed by where the motion is in time, not by where the
/// tool is on the surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseTable {
    /// Phase bins per period of the pattern.
    pub bins_per_period: usize,
    /// Learning gain L (1 = the feedforward becomes last execution's applied coupling).
    pub gain: f64,
    /// Half-width of the moving average Q (bins).
    pub smoothing_bins: usize,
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
            values: vec![f64::NAN; bins_per_period * periods],
        }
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

    /// Whether anything was learned.
    pub fn is_learned(&self) -> bool {
        self.values.iter().any(|v| v.is_finite())
    }

    /// One ILC iteration from an execution's samples.
    pub fn learn(&mut self, samples: &[CouplingSample]) {
        let n = self.values.len();
        let (mut sum, mut count) = (vec![0.0; n], vec![0usize; n]);
        for s in samples.iter().filter(|s| s.phase_index < n) {
            sum[s.phase_index] += s.coupling;
            count[s.phase_index] += 1;
        }
        let updated: Vec<f64> = (0..n)
            .map(|i| {
                if count[i] == 0 {
                    return self.values[i];
                }
                let applied = sum[i] / count[i] as f64;
                let old = if self.values[i].is_finite() {
                    self.values[i]
                } else {
                    applied
                };
                old + self.gain * (applied - old)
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
        // Indices never visited in contact (the touch-down period, the end) take the
        // nearest learned value, as LWPR extrapolates over the contact position.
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
        model: Lwpr,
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
            CouplingMemory::Lwpr { model, .. } => model.num_receptive_fields() > 0,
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

    /// The remembered coupling at contact position `u` and phase index `phase_index`;
    /// `input` is a preallocated 2-vector (no allocation).
    pub fn predict(&self, u: &Vector2<f64>, phase_index: usize, input: &mut DVector<f64>) -> f64 {
        match self {
            CouplingMemory::Cold => 0.0,
            CouplingMemory::Lwpr { model, .. } => {
                input[0] = u.x;
                input[1] = u.y;
                model.predict(input)
            }
            CouplingMemory::Phase { table, .. } => table.value(phase_index),
            CouplingMemory::Fixed { coupling } => *coupling,
        }
    }

    /// Learns from an execution's samples.
    pub fn learn(&mut self, samples: &[CouplingSample]) {
        match self {
            CouplingMemory::Lwpr { model, learn: true } => {
                let mut input = DVector::zeros(2);
                for s in samples {
                    input[0] = s.contact.x;
                    input[1] = s.contact.y;
                    model.update(&input, s.coupling);
                }
            }
            CouplingMemory::Phase { table, learn: true } => table.learn(samples),
            _ => {}
        }
    }

    /// The learned state as JSON (the LWPR model, or the phase table).
    pub fn to_json(&self) -> Result<Option<String>, ControllerError> {
        let e = |e: String| ControllerError::Model(format!("saving the learned coupling: {e}"));
        match self {
            CouplingMemory::Lwpr { model, .. } => {
                model.to_json().map(Some).map_err(|x| e(x.to_string()))
            }
            CouplingMemory::Phase { table, .. } => serde_json::to_string(table)
                .map(Some)
                .map_err(|x| e(x.to_string())),
            _ => Ok(None),
        }
    }
}

/// Reads a phase table saved by an earlier `phase_ilc` run.
pub fn phase_table_from_json(text: &str) -> Result<PhaseTable, ControllerError> {
    let t: PhaseTable = serde_json::from_str(text)
        .map_err(|e| ControllerError::Model(format!("a phase table (JSON): {e}")))?;
    if t.bins_per_period == 0 {
        return Err(ControllerError::Model(
            "a phase table needs at least one bin per period".into(),
        ));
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
        let s = |i, c| CouplingSample {
            contact: Vector2::zeros(),
            phase_index: i,
            coupling: c,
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
        // A half gain moves half-way from the old value.
        let mut h = t.clone();
        h.gain = 0.5;
        h.learn(&[s(5, 5.0)]);
        assert_relative_eq!(h.value(5), 4.0, epsilon = 1e-12);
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
