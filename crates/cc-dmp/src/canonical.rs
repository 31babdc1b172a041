//! Canonical systems (the phase that drives the forcing term of eq. 1) and the basis functions
//! defined on them, plus the locally weighted regression used to learn forcing-term weights.
//!
//! * Discrete DMPs use an exponentially decaying phase `τ ẋ = −α_x x`, x: 1 → 0, with
//!   Gaussian basis functions ψ_i(x) = exp(−h_i (x − c_i)²).
//! * Periodic DMPs use a phase oscillator `τ φ̇ = 1` (φ in rad, wrapped to [0, 2π)), so
//!   τ = 1/Ω with Ω the angular frequency (rad/s) and period T = 2π τ, with von Mises basis
//!   functions ψ_i(φ) = exp(h (cos(φ − c_i) − 1)).
//!
//! Both phases are integrated inside each primitive's state vector (see
//! [`crate::integrator`]).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Exponentially decaying phase of a discrete DMP: `τ ẋ = −α_x x`, x(0) = 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DecayingPhase {
    /// Decay rate α_x (dimensionless, typical 3–8). The default `ln 100 ≈ 4.6` makes the
    /// phase fall to 1 % at t = τ.
    pub alpha: f64,
}

impl Default for DecayingPhase {
    fn default() -> Self {
        Self { alpha: 100f64.ln() }
    }
}

impl DecayingPhase {
    /// dx/dt = −α_x x / τ.
    pub fn derivative(&self, x: f64, tau: f64) -> f64 {
        -self.alpha * x / tau
    }

    /// Closed-form phase x(t) = exp(−α_x t / τ).
    pub fn at_time(&self, t: f64, tau: f64) -> f64 {
        (-self.alpha * t / tau).exp()
    }
}

/// Phase oscillator of a periodic DMP: `τ φ̇ = 1`, i.e. φ̇ = Ω = 1/τ (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct PhaseOscillator;

impl PhaseOscillator {
    /// dφ/dt = 1/τ.
    pub fn derivative(&self, tau: f64) -> f64 {
        1.0 / tau
    }

    /// Wraps a phase into [0, 2π).
    pub fn wrap(phase: f64) -> f64 {
        phase.rem_euclid(std::f64::consts::TAU)
    }
}

/// Gaussian basis functions on the decaying phase: ψ_i(x) = exp(−h_i (x − c_i)²) with centres
/// spaced evenly in *time* (c_i = exp(−α_x i/(N−1))) and widths from the centre spacing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaussianBasis {
    centres: DVector<f64>,
    widths: DVector<f64>,
}

impl GaussianBasis {
    /// `count` ≥ 2 kernels for a phase with decay rate `alpha`; `overlap` (typical 0.5–2)
    /// scales the widths: h_i = 1 / (overlap · (c_{i+1} − c_i))².
    pub fn new(count: usize, alpha: f64, overlap: f64) -> Self {
        assert!(count >= 2, "need at least two basis functions");
        let centres =
            DVector::from_fn(count, |i, _| (-alpha * i as f64 / (count - 1) as f64).exp());
        let widths = DVector::from_fn(count, |i, _| {
            let j = if i + 1 < count { i } else { i - 1 };
            let spacing = (centres[j + 1] - centres[j]).abs() * overlap;
            1.0 / (spacing * spacing)
        });
        Self { centres, widths }
    }

    /// Number of kernels.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false (at least two kernels).
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Activation ψ_i(x).
    #[inline]
    pub fn activation(&self, i: usize, x: f64) -> f64 {
        (-self.exponent(i, x)).exp()
    }

    /// −ln ψ_i(x) = h_i (x − c_i)² ≥ 0.
    #[inline]
    pub fn exponent(&self, i: usize, x: f64) -> f64 {
        let d = x - self.centres[i];
        self.widths[i] * d * d
    }
}

/// Von Mises basis functions on the periodic phase: ψ_i(φ) = exp(h (cos(φ − c_i) − 1)), centres
/// c_i = 2π i / N.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VonMisesBasis {
    centres: DVector<f64>,
    concentration: f64,
}

impl VonMisesBasis {
    /// `count` kernels with concentration `h` (≈ 1/σ² in rad⁻²; typical 2.5·N).
    pub fn new(count: usize, concentration: f64) -> Self {
        assert!(count >= 1, "need at least one basis function");
        let centres = DVector::from_fn(count, |i, _| {
            std::f64::consts::TAU * i as f64 / count as f64
        });
        Self {
            centres,
            concentration,
        }
    }

    /// Number of kernels.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false (at least one kernel).
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Activation ψ_i(φ).
    #[inline]
    pub fn activation(&self, i: usize, phase: f64) -> f64 {
        (-self.exponent(i, phase)).exp()
    }

    /// −ln ψ_i(φ) = h (1 − cos(φ − c_i)) ≥ 0.
    #[inline]
    pub fn exponent(&self, i: usize, phase: f64) -> f64 {
        self.concentration * (1.0 - (phase - self.centres[i]).cos())
    }

    /// The kernel whose centre lies nearest to `phase`, for [`Self::exponent_lower_bound`];
    /// `None` for a phase beyond ±100 rad (no primitive's phase goes there: it wraps every
    /// period), where the rounding of φ − c_i would outgrow the bound's slack.
    #[inline]
    pub fn nearest(&self, phase: f64) -> Option<usize> {
        let count = self.centres.len();
        (phase.abs() <= 100.0).then(|| {
            let spacing = std::f64::consts::TAU / count as f64;
            ((phase / spacing).round() as i64).rem_euclid(count as i64) as usize
        })
    }

    /// A lower bound of [`Self::exponent`] at a phase whose nearest kernel is `nearest`,
    /// without the cosine: kernel i lies m = |i − nearest| (around the circle) kernels
    /// away, so φ − c_i is at least w = (m − ½) · 2π/N from every multiple of 2π, and
    /// `h (w²/2 − w⁴/24)` bounds its exponent from below (1 − cos w ≥ w²/2 − w⁴/24 for every
    /// real w, the Taylor series' alternating bounds; 1 − cos grows on [0, π]). It lets
    /// [`forcing_term_bounded_into`] rule out the far kernels, most of them at any phase,
    /// at the cost of a few multiplications each instead of their `cos`. −∞ for a negative
    /// (or NaN) concentration, where the bound would point the other way.
    #[inline]
    pub fn exponent_lower_bound(&self, i: usize, nearest: usize) -> f64 {
        if self.concentration.is_nan() || self.concentration < 0.0 {
            return f64::NEG_INFINITY;
        }
        let count = self.centres.len();
        let apart = i.abs_diff(nearest);
        let apart = apart.min(count - apart) as f64;
        // 1e-9 of a spacing: more than the rounding of φ / spacing and of φ − c_i.
        let w = (apart - 0.5 - 1e-9).max(0.0) * (std::f64::consts::TAU / count as f64);
        let w2 = w * w;
        self.concentration * (0.5 * w2 - w2 * w2 / 24.0)
    }
}

/// A primitive's forcing-term weights (`kernels × dims`), with whether they are all zero
/// worked out once when they are set: a primitive learned from no motion (the orientation
/// of a demonstration without one) has no forcing term, and its every evaluation skips the
/// kernels instead of first reading every weight to find that out.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ForcingWeights {
    matrix: DMatrix<f64>,
    zero: bool,
}

impl ForcingWeights {
    /// The weights, and whether all of them are 0.
    pub(crate) fn new(matrix: DMatrix<f64>) -> Self {
        let zero = matrix.iter().all(|&w| w == 0.0);
        Self { matrix, zero }
    }

    /// The `kernels × dims` matrix.
    pub(crate) fn matrix(&self) -> &DMatrix<f64> {
        &self.matrix
    }
}

/// Kernels below `e^-NEGLIGIBLE` of the most active one are left out of the forcing term.
const NEGLIGIBLE: f64 = 40.0;

/// Kernels whose exponents fit this buffer are evaluated once each (every basis shipped
/// has 20-100); a larger basis evaluates each exponent twice.
const STACK: usize = 256;

/// Slack on a lower bound of an exponent before it rules a kernel out: the bound and the
/// exponent are computed in floating point, each within about 1e-13 of its exact value for
/// exponents up to a few hundred (h ≤ 2.5 · 100 kernels, 1 − cos ≤ 2), so 1e-6 is far more
/// than their rounding and far less than what it spares.
const BOUND_SLACK: f64 = 1e-6;

/// Evaluates the normalised forcing term `f_j = ξ · Σ_i ψ_i w_ij / Σ_i ψ_i` (eq. 1) for all
/// dimensions j into `out` without allocating. `exponent(i)` gives −ln ψ_i at the current
/// phase and `regressor` is ξ (the phase x for discrete DMPs, 1 for periodic ones).
///
/// The kernels are taken relative to the most active one, `ψ_i / ψ_max = exp(e_min − e_i)`
/// (the common factor cancels in the normalised sum), and those below `e^-40` of it are
/// left out: they change the sum by less than a float's resolution, and the `exp` of the
/// far kernels, most of them at any phase, is spared. Far from every centre (a discrete
/// DMP's phase near 0) this is also better conditioned than the plain sum of tiny numbers.
#[inline]
pub(crate) fn forcing_term_into(
    weights: &ForcingWeights,
    regressor: f64,
    exponent: impl Fn(usize) -> f64,
    out: &mut [f64],
) {
    forcing_term_bounded_into(weights, regressor, exponent, |_| f64::NEG_INFINITY, out);
}

/// [`forcing_term_into`] with a cheap lower bound of each exponent (`lower_bound(i) ≤
/// exponent(i)`): a kernel whose bound lies more than `e^-40` (and [`BOUND_SLACK`]) beyond
/// the exponent of the kernel with the lowest bound is one the sum leaves out anyway, so its
/// exponent is never computed. The kernels that remain are evaluated and summed exactly as
/// [`forcing_term_into`] sums them, in the same order: the result is the same to the bit
/// (`bounded_forcing_term_is_the_plain_one_to_the_bit`). A bound of −∞ rules nothing out.
#[inline]
pub(crate) fn forcing_term_bounded_into(
    weights: &ForcingWeights,
    regressor: f64,
    exponent: impl Fn(usize) -> f64,
    lower_bound: impl Fn(usize) -> f64,
    out: &mut [f64],
) {
    let zero = weights.zero;
    let weights = &weights.matrix;
    let dims = weights.ncols();
    for o in out.iter_mut().take(dims) {
        *o = 0.0;
    }
    // A primitive learned from no motion (the orientation of a demonstration without one)
    // has no forcing term: nothing to evaluate.
    if zero {
        return;
    }
    let n = weights.nrows();
    let mut buffer = [0.0; STACK];
    let stored = n <= STACK;
    let mut e_min = f64::INFINITY;
    if stored {
        // The kernel with the lowest bound, evaluated: its exponent is at least e_min, so a
        // kernel whose bound exceeds it by more than NEGLIGIBLE has d > NEGLIGIBLE below and
        // is left out of the sum; it is marked with +∞ (d = +∞) instead of evaluated.
        let (mut lowest, mut lowest_bound) = (0, f64::INFINITY);
        for (i, slot) in buffer.iter_mut().enumerate().take(n) {
            let bound = lower_bound(i);
            *slot = bound;
            if bound < lowest_bound {
                (lowest, lowest_bound) = (i, bound);
            }
        }
        let lowest_exponent = exponent(lowest);
        let cutoff = lowest_exponent + NEGLIGIBLE + BOUND_SLACK;
        for i in 0..n {
            let e = if i == lowest {
                lowest_exponent
            } else if buffer[i] > cutoff {
                f64::INFINITY
            } else {
                exponent(i)
            };
            buffer[i] = e;
            e_min = e_min.min(e);
        }
    } else {
        for i in 0..n {
            e_min = e_min.min(exponent(i));
        }
    }
    let mut sum = 0.0;
    for i in 0..n {
        let d = if stored { buffer[i] } else { exponent(i) } - e_min;
        if d > NEGLIGIBLE {
            continue;
        }
        let psi = (-d).exp();
        sum += psi;
        for (j, o) in out.iter_mut().enumerate().take(dims) {
            *o += psi * weights[(i, j)];
        }
    }
    let factor = if sum > 0.0 { regressor / sum } else { 0.0 };
    for o in out.iter_mut().take(dims) {
        *o *= factor;
    }
}

/// Locally weighted regression of forcing-term weights (Schaal & Atkeson style, one local
/// model per kernel): `w_ij = Σ_k q_k ψ_i(k) ξ_k f_jk / Σ_k q_k ψ_i(k) ξ_k²`.
///
/// * `activations` — `kernels × samples` matrix of ψ_i at each sample's phase;
/// * `regressors` — ξ_k per sample;
/// * `targets` — `dims × samples` forcing-term targets;
/// * `sample_weights` — q_k, the time each sample represents (trapezoid quadrature weights), so
///   that densely sampled stretches of a non-uniformly timed demonstration do not dominate.
///
/// A kernel that no sample activates gets weight 0.
pub(crate) fn locally_weighted_regression(
    activations: &DMatrix<f64>,
    regressors: &[f64],
    targets: &DMatrix<f64>,
    sample_weights: &[f64],
) -> DMatrix<f64> {
    let kernels = activations.nrows();
    let dims = targets.nrows();
    let mut weights = DMatrix::zeros(kernels, dims);
    for i in 0..kernels {
        let mut den = 0.0;
        for k in 0..regressors.len() {
            den += sample_weights[k] * activations[(i, k)] * regressors[k] * regressors[k];
        }
        if den <= 1e-300 {
            continue;
        }
        for j in 0..dims {
            let mut num = 0.0;
            for k in 0..regressors.len() {
                num += sample_weights[k] * activations[(i, k)] * regressors[k] * targets[(j, k)];
            }
            weights[(i, j)] = num / den;
        }
    }
    weights
}

/// Trapezoid quadrature weights of a time grid (s): half the span of the two adjacent intervals.
pub(crate) fn quadrature_weights(times: &[f64]) -> Vec<f64> {
    let n = times.len();
    (0..n)
        .map(|k| {
            let left = if k > 0 { times[k] - times[k - 1] } else { 0.0 };
            let right = if k + 1 < n {
                times[k + 1] - times[k]
            } else {
                0.0
            };
            0.5 * (left + right)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn decaying_phase_reaches_one_percent_at_tau() {
        let phase = DecayingPhase::default();
        assert_relative_eq!(phase.at_time(2.0, 2.0), 0.01, epsilon = 1e-12);
    }

    #[test]
    fn normalised_forcing_term_reproduces_constant_weights() {
        // With all weights equal to c the normalised mixture equals c·ξ for any phase.
        let basis = GaussianBasis::new(10, 4.0, 1.0);
        let weights = DMatrix::from_element(10, 2, 3.0);
        let mut out = [0.0; 2];
        for &x in &[1.0, 0.5, 0.01] {
            forcing_term_into(
                &ForcingWeights::new(weights.clone()),
                x,
                |i| basis.exponent(i, x),
                &mut out,
            );
            assert_relative_eq!(out[0], 3.0 * x, epsilon = 1e-12);
            assert_relative_eq!(out[1], 3.0 * x, epsilon = 1e-12);
        }
    }

    /// The relative evaluation (and its skip of kernels below e^-40 of the most active one)
    /// gives the plain normalised sum `ξ Σψw / Σψ` of eq. 1 with uneven weights, on the
    /// stack path (50 kernels) and the recomputing one (300 kernels), at phases near
    /// centres, between them and far beyond the last one (x = 1e-4, where every plain ψ
    /// underflows toward zero but their ratio is still defined).
    #[test]
    fn the_relative_forcing_term_is_the_plain_normalised_sum() {
        for n in [50, 300] {
            let basis = GaussianBasis::new(n, 4.0, 1.0);
            let weights = DMatrix::from_fn(n, 2, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
            let mut out = [0.0; 2];
            for &x in &[1.0, 0.73, 0.3, 0.05, 0.0183] {
                forcing_term_into(
                    &ForcingWeights::new(weights.clone()),
                    x,
                    |i| basis.exponent(i, x),
                    &mut out,
                );
                let psi: Vec<f64> = (0..n).map(|i| basis.activation(i, x)).collect();
                let sum: f64 = psi.iter().sum();
                for j in 0..2 {
                    let plain: f64 = psi
                        .iter()
                        .enumerate()
                        .map(|(i, p)| p * weights[(i, j)])
                        .sum::<f64>();
                    assert_relative_eq!(out[j], x * plain / sum, epsilon = 1e-9);
                }
            }
            // Far beyond the last centre (exp(-4) = 0.018): the most active kernel is the
            // last one, and the result is its weight (the others are e^-40 below it).
            let x = 1e-4;
            forcing_term_into(
                &ForcingWeights::new(weights.clone()),
                x,
                |i| basis.exponent(i, x),
                &mut out,
            );
            assert!(out.iter().all(|v| v.is_finite()));
            assert_relative_eq!(out[0], x * weights[(n - 1, 0)], epsilon = 1e-3 * x);
        }
        let vm = VonMisesBasis::new(50, 125.0);
        let weights = DMatrix::from_fn(50, 1, |i, _| (i as f64 * 0.37).sin());
        let mut out = [0.0; 1];
        for &phase in &[0.0, 0.31, 3.3, 6.2] {
            forcing_term_into(
                &ForcingWeights::new(weights.clone()),
                1.0,
                |i| vm.exponent(i, phase),
                &mut out,
            );
            let psi: Vec<f64> = (0..50).map(|i| vm.activation(i, phase)).collect();
            let plain: f64 = psi.iter().zip(weights.iter()).map(|(p, w)| p * w).sum();
            assert_relative_eq!(out[0], plain / psi.iter().sum::<f64>(), epsilon = 1e-9);
        }
    }

    use proptest::prelude::*;

    proptest! {
        /// `exponent_lower_bound` is a lower bound of `exponent` at every phase (including
        /// an RK4 stage's phase past 2π and negative ones) and concentration, within the
        /// rounding of two floating-point evaluations (1e-10, far below BOUND_SLACK).
        #[test]
        fn the_von_mises_bound_lies_below_its_exponent(
            count in 1usize..120,
            concentration in 0.0f64..300.0,
            phase in -20.0f64..20.0,
        ) {
            let basis = VonMisesBasis::new(count, concentration);
            let nearest = basis.nearest(phase).unwrap();
            for i in 0..count {
                let bound = basis.exponent_lower_bound(i, nearest);
                let exact = basis.exponent(i, phase);
                prop_assert!(bound <= exact + 1e-10, "kernel {i}: bound {bound} > {exact}");
            }
        }

        /// The forcing term with the bound ruling kernels out is the plain one to the bit,
        /// for uneven weights, any phase and the shipped range of kernels and concentrations.
        #[test]
        fn bounded_forcing_term_is_the_plain_one_to_the_bit(
            count in 1usize..120,
            per_basis in 0.5f64..4.0,
            phase in -1.0f64..8.0,
            seed in 0u64..1000,
        ) {
            let basis = VonMisesBasis::new(count, per_basis * count as f64);
            let weights = DMatrix::from_fn(count, 3, |i, j| {
                ((i as f64 + 1.0) * (j as f64 + 2.0) * (seed as f64 + 0.5) * 0.731).sin() * 40.0
            });
            let (mut plain, mut bounded) = ([0.0; 3], [0.0; 3]);
            forcing_term_into(&ForcingWeights::new(weights.clone()), 1.0, |i| basis.exponent(i, phase), &mut plain);
            let nearest = basis.nearest(phase).unwrap();
            forcing_term_bounded_into(
                &ForcingWeights::new(weights.clone()),
                1.0,
                |i| basis.exponent(i, phase),
                |i| basis.exponent_lower_bound(i, nearest),
                &mut bounded,
            );
            for j in 0..3 {
                prop_assert_eq!(plain[j].to_bits(), bounded[j].to_bits());
            }
        }
    }

    /// The bound rules out what it is there for: at 50 kernels and h = 125 (the periodic
    /// DMP's default; spacing 2π/50 = 0.1257 rad) the cutoff is the nearest kernel's exponent
    /// (0 to h (1 − cos(π/50)) = 0.25) plus 40. The kernel m = 7 away has w = 6.5 spacings =
    /// 0.817 rad and a bound of 125 (w²/2 − w⁴/24) = 39.4, under the cutoff; m = 8 has w =
    /// 0.943 rad and 51.4, over it. So exactly 15 kernels (m ≤ 7 each side) are evaluated
    /// at any phase, where the plain sum evaluates all 50.
    #[test]
    fn the_bound_spares_the_far_kernels_cosines() {
        let basis = VonMisesBasis::new(50, 125.0);
        let weights = DMatrix::from_fn(50, 2, |i, j| (i + j) as f64);
        let mut out = [0.0; 2];
        for k in 0..200 {
            let phase = -0.1 + 6.6 * k as f64 / 199.0;
            let evaluated = std::cell::Cell::new(0);
            let nearest = basis.nearest(phase).unwrap();
            forcing_term_bounded_into(
                &ForcingWeights::new(weights.clone()),
                1.0,
                |i| {
                    evaluated.set(evaluated.get() + 1);
                    basis.exponent(i, phase)
                },
                |i| basis.exponent_lower_bound(i, nearest),
                &mut out,
            );
            assert!(
                evaluated.get() == 15,
                "phase {phase}: {} kernels evaluated",
                evaluated.get()
            );
        }
    }

    #[test]
    fn von_mises_is_periodic() {
        let basis = VonMisesBasis::new(8, 20.0);
        for i in 0..8 {
            assert_relative_eq!(
                basis.activation(i, 0.3),
                basis.activation(i, 0.3 + std::f64::consts::TAU),
                epsilon = 1e-12
            );
        }
    }
}
