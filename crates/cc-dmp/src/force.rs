//! Force controller of eq. 6 and the force-rate estimators it needs (Sec. V-C).
//!
//! ```text
//! C_{t+1} = C_t + k_C · (k_F · (F_g − F_t) − d_F · Ḟ_t)        (eq. 6)
//! ```
//!
//! C is the scalar coupling along the pressing direction (multiply by the surface normal in the
//! leader frame to get the vector C of eq. 4; a larger C presses harder). Ḟ_t comes from one of
//! two estimators ([`ForceRateEstimator`]):
//!
//! * [`ForceRateEstimator::FilteredDifference`] — the plain time derivative: the backward
//!   difference `(F_t − F_{t−1})/dt` passed through a first-order low-pass filter.
//! * [`ForceRateEstimator::Interpolated`] — the paper's alternative for a pattern that does not
//!   revisit the same contact point: a 2-D radial-basis interpolator F̂(u) of the force over
//!   contact positions u, built from the *previous* pass (wiping period), gives
//!   `Ḟ_t = (F_t − F̂_prev(u_t)) / T_pass`, the rate of change of the force at this contact
//!   position from one pass to the next (T_pass = pass duration, s). Where the previous pass
//!   left no support at u_t, Ḟ_t = 0. Samples of the running pass are accumulated separately
//!   and become the reference when [`ForceController::end_pass`] is called (once per period),
//!   so the estimate never compares a sample with its own immediate predecessors.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Incremental, locally weighted 2-D radial-basis interpolator of the contact force over the
/// contact position u (leader frame, m): Gaussian kernels on a regular grid, each holding a
/// locally weighted mean of the forces seen near it.
///
/// ```text
/// F̂(u) = Σ_i Φ_i(u) s_i m_i / Σ_i Φ_i(u) s_i     (s_i: support = Σ Φ_i over the samples)
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForceInterpolator {
    grid: KernelGrid,
    /// Weight kept from older passes when a pass is committed (0 = only the last pass counts,
    /// 1 = average over all passes).
    pub forgetting: f64,
    /// Minimum Σ Φ s (dimensionless: kernel activations times sample counts) for an
    /// estimate to be returned.
    pub min_support: f64,
    mean: Vec<f64>,
    support: Vec<f64>,
    pending_sum: Vec<f64>,
    pending_weight: Vec<f64>,
}

impl ForceInterpolator {
    /// Kernels on an `nx × ny` grid (≥ 2 each) over the rectangle `lower..upper` (m) with
    /// σ = `width_factor` × spacing (typical 0.7–1.5). Forgetting 0, min support 1e-3.
    pub fn on_grid(
        lower: Vector2<f64>,
        upper: Vector2<f64>,
        nx: usize,
        ny: usize,
        width_factor: f64,
    ) -> Self {
        assert!(nx >= 2 && ny >= 2);
        let spacing = Vector2::new(
            (upper.x - lower.x) / (nx - 1) as f64,
            (upper.y - lower.y) / (ny - 1) as f64,
        );
        let n = nx * ny;
        Self {
            grid: KernelGrid {
                lower,
                upper,
                counts: [nx, ny],
                sigma: spacing * width_factor,
            },
            forgetting: 0.0,
            min_support: 1e-3,
            mean: vec![0.0; n],
            support: vec![0.0; n],
            pending_sum: vec![0.0; n],
            pending_weight: vec![0.0; n],
        }
    }

    /// F̂(u) from the committed passes, or `None` where they left less than `min_support`.
    pub fn estimate(&self, u: &Vector2<f64>) -> Option<f64> {
        let mut num = 0.0;
        let mut den = 0.0;
        self.grid.for_each_near(u, |i, phi| {
            num += phi * self.support[i] * self.mean[i];
            den += phi * self.support[i];
        });
        (den >= self.min_support).then(|| num / den)
    }

    /// Adds a sample (u, F) to the running pass (not visible to [`Self::estimate`] until
    /// [`Self::commit_pass`]).
    pub fn accumulate(&mut self, u: &Vector2<f64>, force: f64) {
        let (sum, weight) = (&mut self.pending_sum, &mut self.pending_weight);
        self.grid.for_each_near(u, |i, phi| {
            sum[i] += phi * force;
            weight[i] += phi;
        });
    }

    /// Merges the running pass into the map: per kernel, support s ← λ s + W_pass and mean
    /// m ← (λ s m + S_pass)/(λ s + W_pass), λ = `forgetting`; then clears the running pass.
    pub fn commit_pass(&mut self) {
        for i in 0..self.mean.len() {
            let old = self.forgetting * self.support[i];
            let new_support = old + self.pending_weight[i];
            if new_support > 0.0 {
                self.mean[i] = (old * self.mean[i] + self.pending_sum[i]) / new_support;
            }
            self.support[i] = new_support;
            self.pending_sum[i] = 0.0;
            self.pending_weight[i] = 0.0;
        }
    }
}

/// Regular 2-D grid of Gaussian kernels (centres and widths σ, m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct KernelGrid {
    lower: Vector2<f64>,
    upper: Vector2<f64>,
    counts: [usize; 2],
    sigma: Vector2<f64>,
}

impl KernelGrid {
    fn centre(&self, ix: usize, iy: usize) -> Vector2<f64> {
        let fx = ix as f64 / (self.counts[0] - 1) as f64;
        let fy = iy as f64 / (self.counts[1] - 1) as f64;
        Vector2::new(
            self.lower.x + fx * (self.upper.x - self.lower.x),
            self.lower.y + fy * (self.upper.y - self.lower.y),
        )
    }

    /// Calls `f(index, Φ)` for the kernels within 3σ of u (allocation-free).
    fn for_each_near(&self, u: &Vector2<f64>, mut f: impl FnMut(usize, f64)) {
        let [nx, ny] = self.counts;
        let range = |d: usize, n: usize| {
            let spacing = (self.upper[d] - self.lower[d]) / (n - 1) as f64;
            let centre = (u[d] - self.lower[d]) / spacing;
            let half = (3.0 * self.sigma[d] / spacing).ceil();
            let lo = (centre - half).floor().max(0.0) as usize;
            let hi = ((centre + half).ceil().max(0.0) as usize).min(n - 1);
            (lo, hi)
        };
        let (x0, x1) = range(0, nx);
        let (y0, y1) = range(1, ny);
        if x0 > x1 || y0 > y1 {
            return;
        }
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                let z = (u - self.centre(ix, iy)).component_div(&self.sigma);
                f(iy * nx + ix, (-0.5 * z.norm_squared()).exp());
            }
        }
    }
}

/// How Ḟ_t of eq. 6 is obtained (see the module docs for the exact definitions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ForceRateEstimator {
    /// Low-pass filtered backward difference with time constant `time_constant` (s, e.g. 0.02).
    FilteredDifference {
        /// Filter time constant T_f (s); 0 disables filtering.
        time_constant: f64,
    },
    /// Pass-to-pass rate from the 2-D force interpolator: (F_t − F̂_prev(u_t)) / `pass_duration`.
    Interpolated {
        /// The interpolator over contact positions.
        interpolator: ForceInterpolator,
        /// Duration of one pass / wiping period T_pass (s).
        pass_duration: f64,
    },
}

/// The force controller of eq. 6 with gains named as in the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForceController {
    /// k_C: coupling change per unit of controller output (coupling units per N per step;
    /// typical 1e-3–1e-1 at 100–1000 Hz).
    pub k_c: f64,
    /// k_F: proportional gain on the force error (dimensionless, typical 0.5–2).
    pub k_f: f64,
    /// d_F: derivative gain on Ḟ (s, typical 0–0.1).
    pub d_f: f64,
    /// F_g: desired contact force (N, e.g. 5).
    pub target_force: f64,
    /// How Ḟ_t is estimated.
    pub rate_estimator: ForceRateEstimator,
    coupling: f64,
    last_force: Option<f64>,
    filtered_rate: f64,
    last_rate: f64,
}

impl Default for ForceController {
    /// k_C = 0.01, k_F = 1, d_F = 0.02 s, F_g = 5 N, filtered difference with T_f = 0.02 s, C₀ = 0.
    fn default() -> Self {
        Self {
            k_c: 0.01,
            k_f: 1.0,
            d_f: 0.02,
            target_force: 5.0,
            rate_estimator: ForceRateEstimator::FilteredDifference {
                time_constant: 0.02,
            },
            coupling: 0.0,
            last_force: None,
            filtered_rate: 0.0,
            last_rate: 0.0,
        }
    }
}

impl ForceController {
    /// A controller with gains k_C, k_F, d_F (see the field docs), desired force F_g (N) and a
    /// force-rate estimator; C₀ = 0.
    pub fn new(
        k_c: f64,
        k_f: f64,
        d_f: f64,
        target_force: f64,
        rate_estimator: ForceRateEstimator,
    ) -> Self {
        Self {
            k_c,
            k_f,
            d_f,
            target_force,
            rate_estimator,
            ..Default::default()
        }
    }

    /// Sets the current coupling C_t (e.g. the LWPR prediction at the current contact position,
    /// which the controller then refines, Sec. IV-B).
    pub fn set_coupling(&mut self, coupling: f64) {
        self.coupling = coupling;
    }

    /// Current coupling C_t.
    pub fn coupling(&self) -> f64 {
        self.coupling
    }

    /// Ḟ_t used in the last update (N/s).
    pub fn last_force_rate(&self) -> f64 {
        self.last_rate
    }

    /// One controller step (eq. 6): measured force F_t (N), contact position u_t (leader frame,
    /// m; used only by the interpolated estimator), control period dt (s). Returns C_{t+1}.
    /// Allocation-free.
    pub fn update(&mut self, force: f64, contact: &Vector2<f64>, dt: f64) -> f64 {
        let rate = match &mut self.rate_estimator {
            ForceRateEstimator::FilteredDifference { time_constant } => {
                let raw = self.last_force.map_or(0.0, |f| (force - f) / dt);
                let a = dt / (*time_constant + dt);
                self.filtered_rate += a * (raw - self.filtered_rate);
                self.filtered_rate
            }
            ForceRateEstimator::Interpolated {
                interpolator,
                pass_duration,
            } => {
                let r = interpolator
                    .estimate(contact)
                    .map_or(0.0, |prev| (force - prev) / *pass_duration);
                interpolator.accumulate(contact, force);
                r
            }
        };
        self.last_force = Some(force);
        self.last_rate = rate;
        self.coupling += self.k_c * (self.k_f * (self.target_force - force) - self.d_f * rate);
        self.coupling
    }

    /// Marks the end of a pass (wiping period): the interpolated estimator's running pass
    /// becomes the reference for the next one. No effect for the filtered difference.
    pub fn end_pass(&mut self) {
        if let ForceRateEstimator::Interpolated { interpolator, .. } = &mut self.rate_estimator {
            interpolator.commit_pass();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn interpolator_reproduces_constant_and_needs_support() {
        let mut interp = ForceInterpolator::on_grid(
            Vector2::new(-0.1, -0.1),
            Vector2::new(0.1, 0.1),
            11,
            11,
            1.0,
        );
        for k in 0..200 {
            let a = k as f64 * 0.031;
            interp.accumulate(&Vector2::new(0.05 * a.cos(), 0.05 * a.sin()), 4.0);
        }
        assert!(
            interp.estimate(&Vector2::new(0.05, 0.0)).is_none(),
            "pass not committed yet"
        );
        interp.commit_pass();
        // A locally weighted mean of identical values is that value (rounding only).
        assert_relative_eq!(
            interp.estimate(&Vector2::new(0.05, 0.0)).unwrap(),
            4.0,
            epsilon = 1e-12
        );
        assert!(
            interp.estimate(&Vector2::new(0.5, 0.5)).is_none(),
            "far outside: no support"
        );
    }

    #[test]
    fn controller_converges_on_linear_spring_contact() {
        // Contact force F = k_env · C (stiff spring, force proportional to the coupling,
        // Sec. IV-C). Eq. 6 with d_F = 0 is then C ← C + k_C k_F (F_g − k_env C): a geometric
        // approach with ratio 1 − k_C k_F k_env = 0.9, so after 200 steps the error is 0.9^200.
        let mut ctrl = ForceController {
            d_f: 0.0,
            ..Default::default()
        };
        let k_env = 10.0;
        let mut c = 0.0;
        for _ in 0..200 {
            c = ctrl.update(k_env * c, &Vector2::zeros(), 0.001);
        }
        assert_relative_eq!(k_env * c, 5.0, epsilon = 5.0 * 0.9f64.powi(200) + 1e-12);
    }
}
