//! The learned coupling term C(u) of eq. 5: a normalised mixture of Gaussian kernels over a
//! multi-dimensional "phase vector" u describing the local environment (e.g. the 2-D contact
//! position on the wiped surface, in the leader frame).
//!
//! ```text
//! C(u) = Σ_i Φ_i(u) θ_i / Σ_i Φ_i(u),   Φ_i(u) = exp(−½ Σ_d ((u_d − c_id)/σ_d)²)     (eq. 5)
//! ```
//!
//! C depends on u only — not on time, phase or τ — which is what makes the coupling of eq. 4
//! invariant to the execution speed. It enters a CC-DMP through
//! [`crate::CcDmp::step`] (as `scale_C · C` in the local scaled-velocity equation, so its effect does not depend on
//! τ either; see [`crate::ccdmp`]). The value can equally
//! come from elsewhere (e.g. an [`crate::Lwpr`] model refined by the
//! [`crate::ForceController`]): `CcDmp::step` takes the value, not the model.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Gaussian-kernel coupling term (eq. 5) with `input_dim`-dimensional u and `output_dim`
/// outputs (3 for a CC-DMP follower; C is expressed in the leader frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KernelCoupling {
    /// `input_dim × M` kernel centres.
    centres: DMatrix<f64>,
    /// Kernel widths σ_d per input dimension (units of u).
    widths: DVector<f64>,
    /// `M × output_dim` parameters θ.
    theta: DMatrix<f64>,
}

impl KernelCoupling {
    /// Kernels at the given centres (`input_dim × M`) with widths σ (per input dimension, > 0)
    /// and θ = 0.
    pub fn with_centres(centres: DMatrix<f64>, widths: DVector<f64>, output_dim: usize) -> Self {
        assert_eq!(centres.nrows(), widths.len());
        assert!(widths.iter().all(|&w| w > 0.0));
        let m = centres.ncols();
        Self {
            centres,
            widths,
            theta: DMatrix::zeros(m, output_dim),
        }
    }

    /// Kernels on a regular grid spanning `lower..=upper` with `counts[d]` ≥ 2 centres per input
    /// dimension; σ_d = `width_factor` × grid spacing (typical 0.5–1.5).
    pub fn on_grid(
        lower: &[f64],
        upper: &[f64],
        counts: &[usize],
        width_factor: f64,
        output_dim: usize,
    ) -> Self {
        let dim = lower.len();
        assert!(upper.len() == dim && counts.len() == dim && counts.iter().all(|&c| c >= 2));
        let total: usize = counts.iter().product();
        let mut centres = DMatrix::zeros(dim, total);
        for idx in 0..total {
            let mut rem = idx;
            for d in 0..dim {
                let k = rem % counts[d];
                rem /= counts[d];
                centres[(d, idx)] =
                    lower[d] + (upper[d] - lower[d]) * k as f64 / (counts[d] - 1) as f64;
            }
        }
        let widths = DVector::from_fn(dim, |d, _| {
            width_factor * (upper[d] - lower[d]) / (counts[d] - 1) as f64
        });
        Self::with_centres(centres, widths, output_dim)
    }

    /// Dimension of u.
    pub fn input_dim(&self) -> usize {
        self.centres.nrows()
    }

    /// Dimension of C.
    pub fn output_dim(&self) -> usize {
        self.theta.ncols()
    }

    /// Number of kernels M.
    pub fn num_kernels(&self) -> usize {
        self.centres.ncols()
    }

    /// Kernel activation Φ_i(u).
    #[inline]
    pub fn activation(&self, i: usize, u: &[f64]) -> f64 {
        let mut q = 0.0;
        for d in 0..self.input_dim() {
            let z = (u[d] - self.centres[(d, i)]) / self.widths[d];
            q += z * z;
        }
        (-0.5 * q).exp()
    }

    /// C(u) of eq. 5 into `out` (length `output_dim`). Allocation-free. Far from every kernel
    /// (Σ Φ underflows) C is 0.
    pub fn evaluate_into(&self, u: &[f64], out: &mut [f64]) {
        for o in out.iter_mut() {
            *o = 0.0;
        }
        let mut sum = 0.0;
        for i in 0..self.num_kernels() {
            let phi = self.activation(i, u);
            sum += phi;
            for (j, o) in out.iter_mut().enumerate() {
                *o += phi * self.theta[(i, j)];
            }
        }
        if sum > 1e-300 {
            for o in out.iter_mut() {
                *o /= sum;
            }
        }
    }

    /// C(u) (allocates; use [`KernelCoupling::evaluate_into`] in control loops).
    pub fn evaluate(&self, u: &[f64]) -> DVector<f64> {
        let mut out = DVector::zeros(self.output_dim());
        self.evaluate_into(u, out.as_mut_slice());
        out
    }

    /// Batch locally weighted fit of θ: `θ_i = Σ_k Φ_i(u_k) C_k / Σ_k Φ_i(u_k)` over samples
    /// (u_k, C_k) (e.g. the controller's coupling values recorded over one wiping period).
    /// Kernels no sample activates keep their θ.
    pub fn fit(&mut self, inputs: &[DVector<f64>], targets: &[DVector<f64>]) {
        assert_eq!(inputs.len(), targets.len());
        for i in 0..self.num_kernels() {
            let mut den = 0.0;
            let mut num = vec![0.0; self.output_dim()];
            for (u, c) in inputs.iter().zip(targets) {
                let phi = self.activation(i, u.as_slice());
                den += phi;
                for (j, n) in num.iter_mut().enumerate() {
                    *n += phi * c[j];
                }
            }
            if den > 1e-12 {
                for (j, n) in num.iter().enumerate() {
                    self.theta[(i, j)] = n / den;
                }
            }
        }
    }

    /// Incremental (LMS) update toward `target` at `u`: each θ_i moves by
    /// `rate · Φ_i/ΣΦ · (target − C(u))`, rate ∈ (0, 1]. Allocation-free.
    pub fn update(&mut self, u: &[f64], target: &[f64], rate: f64) {
        let mut sum = 0.0;
        for i in 0..self.num_kernels() {
            sum += self.activation(i, u);
        }
        if sum <= 1e-300 {
            return;
        }
        for j in 0..self.output_dim() {
            let mut c = 0.0;
            for i in 0..self.num_kernels() {
                c += self.activation(i, u) * self.theta[(i, j)];
            }
            let err = target[j] - c / sum;
            for i in 0..self.num_kernels() {
                let phi = self.activation(i, u);
                self.theta[(i, j)] += rate * phi / sum * err;
            }
        }
    }

    /// Parameters θ (`M × output_dim`).
    pub fn theta(&self) -> &DMatrix<f64> {
        &self.theta
    }

    /// Mutable parameters θ.
    pub fn theta_mut(&mut self) -> &mut DMatrix<f64> {
        &mut self.theta
    }

    /// Kernel centres (`input_dim × M`).
    pub fn centres(&self) -> &DMatrix<f64> {
        &self.centres
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn constant_theta_gives_constant_coupling() {
        // Normalisation: Σ Φ θ / Σ Φ = θ for equal θ, anywhere.
        let mut c = KernelCoupling::on_grid(&[-1.0, -1.0], &[1.0, 1.0], &[5, 4], 1.0, 1);
        c.theta_mut().fill(2.5);
        for u in [[0.0, 0.0], [0.93, -0.4], [3.0, 2.0]] {
            assert_relative_eq!(c.evaluate(&u)[0], 2.5, epsilon = 1e-12);
        }
    }

    #[test]
    fn fit_recovers_linear_field_at_interior_centres() {
        // A linear field is reproduced exactly by the symmetric local average at interior
        // centres of a dense, symmetric sample grid (to rounding and edge effects: 1e-3).
        let mut c = KernelCoupling::on_grid(&[0.0, 0.0], &[1.0, 1.0], &[6, 6], 0.7, 1);
        let mut us = Vec::new();
        let mut ts = Vec::new();
        for a in -40..=80 {
            for b in -40..=80 {
                let u = DVector::from_vec(vec![a as f64 / 40.0, b as f64 / 40.0]);
                ts.push(DVector::from_element(1, 2.0 * u[0] - u[1]));
                us.push(u);
            }
        }
        c.fit(&us, &ts);
        let v = c.evaluate(&[0.4, 0.6]);
        assert_relative_eq!(v[0], 0.2, epsilon = 1e-3);
    }
}
