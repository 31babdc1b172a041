//! Locally Weighted Projection Regression (Vijayakumar, D'Souza & Schaal, Neural Computation
//! 2005) — the incremental function approximator the paper uses to learn the coupling term
//! over the local environment (Sec. IV-B, e.g. C over the 2-D contact position).
//!
//! A model is a set of receptive fields (RFs). RF k has a centre c_k, a distance metric
//! D_k = M_kᵀ M_k (M_k upper triangular) defining its Gaussian activation
//! `w_k = exp(−½ (x − c_k)ᵀ D_k (x − c_k))`, and a local linear model fitted by incremental
//! partial least squares (PLS) along projections u_r with input-reduction vectors p_r and
//! regression coefficients β_r. Each update (per RF with w > 0.001):
//!
//! 1. weighted means of x and y with forgetting factor λ;
//! 2. PLS sufficient statistics and projections (one more projection is added when the
//!    cross-validated error of the last one, relative to the one before, falls below
//!    `add_threshold`, and enough data supports it);
//! 3. distance-metric learning (`update_d`): a gradient step on M_k of the penalised weighted
//!    leave-one-out cost `J = (1/W) Σ w ‖y − ŷ_{−i}‖² + (γ/N) Σ D_ij²`, using the incremental
//!    traces H, r of the paper; optionally with meta learning (`meta`) of the per-entry learning
//!    rates α = exp(b) (incremental delta-bar-delta with the second derivatives);
//! 4. forgetting-factor annealing λ ← τ_λ λ + (1 − τ_λ) λ_final.
//!
//! A new RF is created at x when no RF is activated above `w_gen` (copying the distance metric
//! of the most active RF when it is trustworthy and activated above 0.1·w_gen); when two RFs
//! overlap with activation above `w_prune`, the one with the smaller trace of D (the wider one)
//! is removed, as in the reference C library. Predictions blend trustworthy RFs (more than 2N
//! data) with w > 0.001, each evaluated at x − mean_x; the newest projection is ignored until
//! it has seen more than 2N data. A confidence bound (one standard deviation) comes from the
//! local leave-one-out error statistics.
//!
//! Inputs are divided element-wise by `norm_in` and the output by `norm_out` before learning
//! (set them to the typical range of each variable). Defaults follow the reference library:
//! init_D = 25·I, init_alpha = 50, penalty = 1e-6, diag_only, no meta (meta_rate 250),
//! update_D on, w_gen = 0.1, w_prune = 1.0, λ: 0.999 → 0.99999 with τ_λ = 0.9999,
//! init_S2 = 1e-10, add_threshold = 0.5, two initial projections for N > 1.
//!
//! **Scalar output**: one [`Lwpr`] learns one output; use one model per output dimension (the
//! reference library also treats output dimensions independently).

use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Activation below which an RF is not updated and, for prediction, ignored.
const UPDATE_CUTOFF: f64 = 0.001;

/// Input dimension up to which [`Lwpr::predict`] and [`Lwpr::predict_with_confidence`]
/// use stack scratch space (no allocation).
pub const PREDICT_STACK_DIM: usize = 8;

/// Parameters of an [`Lwpr`] model (defaults as in the reference library).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LwprConfig {
    /// Initial distance metric init_D = `init_d` · I for new RFs (in normalised input units⁻²;
    /// larger = narrower RFs = more RFs; the most important parameter; default 25).
    pub init_d: f64,
    /// Initial learning rate α of every entry of M (default 50).
    pub init_alpha: f64,
    /// Smoothness penalty γ on the distance metric (default 1e-6).
    pub penalty: f64,
    /// Learn only the diagonal of M (default true).
    pub diag_only: bool,
    /// Meta learning of the learning rates (default false).
    pub meta: bool,
    /// Meta learning rate (default 250).
    pub meta_rate: f64,
    /// Learn the distance metric (default true).
    pub update_d: bool,
    /// Activation threshold for creating a new RF (default 0.1).
    pub w_gen: f64,
    /// Activation threshold for pruning overlapping RFs (default 1.0, i.e. never).
    pub w_prune: f64,
    /// Initial forgetting factor λ (default 0.999).
    pub init_lambda: f64,
    /// Final forgetting factor (default 0.99999).
    pub final_lambda: f64,
    /// Annealing rate of λ (default 0.9999).
    pub tau_lambda: f64,
    /// Initial value of the projection variances SSs2 (default 1e-10).
    pub init_s2: f64,
    /// Relative cross-validated MSE below which a PLS projection is added (default 0.5).
    pub add_threshold: f64,
    /// Input normalisation (one divisor per input; `None` = all 1).
    pub norm_in: Option<Vec<f64>>,
    /// Output normalisation divisor (default 1).
    pub norm_out: f64,
    /// Activation cutoff for prediction (default 0.001).
    pub cutoff: f64,
}

impl Default for LwprConfig {
    fn default() -> Self {
        Self {
            init_d: 25.0,
            init_alpha: 50.0,
            penalty: 1e-6,
            diag_only: true,
            meta: false,
            meta_rate: 250.0,
            update_d: true,
            w_gen: 0.1,
            w_prune: 1.0,
            init_lambda: 0.999,
            final_lambda: 0.99999,
            tau_lambda: 0.9999,
            init_s2: 1e-10,
            add_threshold: 0.5,
            norm_in: None,
            norm_out: 1.0,
            cutoff: 0.001,
        }
    }
}

/// One receptive field. Matrices are stored flat: `m`, `d`, `alpha`, `b`, `h` are `n × n`
/// row-major; `u`, `p`, `sxresyres`, `ssxres` hold projection r in `[r n .. (r+1) n]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReceptiveField {
    c: Vec<f64>,
    m: Vec<f64>,
    d: Vec<f64>,
    alpha: Vec<f64>,
    b: Vec<f64>,
    h: Vec<f64>,
    beta0: f64,
    mean_x: Vec<f64>,
    var_x: Vec<f64>,
    n_reg: usize,
    u: Vec<f64>,
    p: Vec<f64>,
    beta: Vec<f64>,
    sxresyres: Vec<f64>,
    ssxres: Vec<f64>,
    sss2: Vec<f64>,
    ssyres: Vec<f64>,
    trace_h: Vec<f64>,
    trace_r: Vec<f64>,
    sum_w: Vec<f64>,
    sum_e_cv2: Vec<f64>,
    n_data: Vec<f64>,
    lambda: Vec<f64>,
    s: Vec<f64>,
    sum_e2: f64,
    ssp: f64,
    trustworthy: bool,
}

impl ReceptiveField {
    fn new(
        n: usize,
        config: &LwprConfig,
        centre: &[f64],
        y: f64,
        template: Option<&ReceptiveField>,
    ) -> Self {
        let (m, d, alpha) = match template {
            Some(t) => (t.m.clone(), t.d.clone(), t.alpha.clone()),
            None => {
                let mut m = vec![0.0; n * n];
                let mut d = vec![0.0; n * n];
                for i in 0..n {
                    m[i * n + i] = config.init_d.sqrt();
                    d[i * n + i] = config.init_d;
                }
                (m, d, vec![config.init_alpha; n * n])
            }
        };
        let n_reg = if n > 1 { 2 } else { 1 };
        let mut u = vec![0.0; n * n];
        let mut p = vec![0.0; n * n];
        for r in 0..n_reg {
            u[r * n + r] = 1.0;
            p[r * n + r] = 1.0;
        }
        let b = alpha.iter().map(|a| (a + 1e-10).ln()).collect();
        Self {
            c: centre.to_vec(),
            m,
            d,
            b,
            alpha,
            h: vec![0.0; n * n],
            beta0: y,
            mean_x: vec![0.0; n],
            var_x: vec![0.0; n],
            n_reg,
            u,
            p,
            beta: vec![0.0; n],
            sxresyres: vec![0.0; n * n],
            ssxres: vec![0.0; n * n],
            sss2: vec![config.init_s2; n],
            ssyres: vec![0.0; n],
            trace_h: vec![0.0; n],
            trace_r: vec![0.0; n],
            sum_w: vec![1e-10; n],
            sum_e_cv2: vec![0.0; n],
            n_data: vec![1e-10; n],
            lambda: vec![config.init_lambda; n],
            s: vec![0.0; n],
            sum_e2: 0.0,
            ssp: 0.0,
            trustworthy: false,
        }
    }

    fn dim(&self) -> usize {
        self.c.len()
    }

    /// Activation w = exp(−q/2), q = (x − c)ᵀ D (x − c); writes x − c into `xc`.
    fn activation(&self, x: &[f64], xc: &mut [f64]) -> f64 {
        let n = self.dim();
        for i in 0..n {
            xc[i] = x[i] - self.c[i];
        }
        let mut q = 0.0;
        for i in 0..n {
            let mut row = 0.0;
            for j in 0..n {
                row += self.d[i * n + j] * xc[j];
            }
            q += xc[i] * row;
        }
        (-0.5 * q).exp()
    }

    /// PLS projections s of a mean-zero input, writing residuals into `xres` (n × n_reg).
    fn project(&self, xmz: &[f64], s: &mut [f64], xres: &mut [f64]) {
        let n = self.dim();
        xres[..n].copy_from_slice(&xmz[..n]);
        for r in 0..self.n_reg {
            let (head, tail) = xres.split_at_mut((r + 1) * n);
            let cur = &head[r * n..];
            let mut sr = 0.0;
            for i in 0..n {
                sr += self.u[r * n + i] * cur[i];
            }
            s[r] = sr;
            if r + 1 < self.n_reg {
                for i in 0..n {
                    tail[i] = cur[i] - sr * self.p[r * n + i];
                }
            }
        }
    }

    /// Trace of D.
    fn trace_d(&self) -> f64 {
        let n = self.dim();
        (0..n).map(|i| self.d[i * n + i]).sum()
    }
}

/// Reusable buffers for the update (not serialised, and ignored by equality: they carry no
/// model state between updates).
#[derive(Debug, Clone, Default)]
struct Scratch {
    xn: Vec<f64>,
    xc: Vec<f64>,
    xmz: Vec<f64>,
    xres: Vec<f64>,
    yres: Vec<f64>,
    ytarget: Vec<f64>,
    dwdm: Vec<f64>,
    dj2dm: Vec<f64>,
    ddwdmdm: Vec<f64>,
    ddj2dmdm: Vec<f64>,
}

impl PartialEq for Scratch {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl Scratch {
    fn ensure(&mut self, n: usize) {
        if self.xn.len() != n {
            *self = Self {
                xn: vec![0.0; n],
                xc: vec![0.0; n],
                xmz: vec![0.0; n],
                xres: vec![0.0; n * n],
                yres: vec![0.0; n],
                ytarget: vec![0.0; n],
                dwdm: vec![0.0; n * n],
                dj2dm: vec![0.0; n * n],
                ddwdmdm: vec![0.0; n * n],
                ddj2dmdm: vec![0.0; n * n],
            };
        }
    }
}

/// An LWPR model with `input_dim` inputs and one output (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lwpr {
    input_dim: usize,
    config: LwprConfig,
    rfs: Vec<ReceptiveField>,
    n_data: u64,
    n_pruned: u64,
    #[serde(skip)]
    scratch: Scratch,
}

/// Why saving or loading a model failed.
#[derive(Debug, thiserror::Error)]
pub enum LwprIoError {
    /// File system error.
    #[error("io: {0}")]
    Io(#[source] std::io::Error),
    /// (De)serialisation error.
    #[error("json: {0}")]
    Json(#[source] serde_json::Error),
    /// The JSON parsed but describes an inconsistent model (what is wrong).
    #[error("inconsistent model: {0}")]
    Invalid(#[source] InconsistentModel),
}

/// What is wrong with a saved model whose sizes or values disagree (an edited or foreign
/// file).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InconsistentModel {
    /// The model has no inputs.
    #[error("input_dim is 0")]
    NoInputs,
    /// The model has more inputs than [`MAX_INPUT_DIM`].
    #[error("input_dim is {inputs}, more than the limit of {MAX_INPUT_DIM} inputs")]
    TooManyInputs {
        /// The model's `input_dim`.
        inputs: usize,
    },
    /// The input normalisation has another length than the inputs.
    #[error("norm_in has {entries} entries for {inputs} inputs")]
    NormInLength {
        /// Entries of `norm_in`.
        entries: usize,
        /// The model's `input_dim`.
        inputs: usize,
    },
    /// An input normalisation that is not a finite number > 0.
    #[error("norm_in holds {value}: every input normalisation must be a finite number > 0")]
    NormIn {
        /// The offending entry.
        value: f64,
    },
    /// The output normalisation is not a finite number > 0.
    #[error("norm_out is {value}: the output normalisation must be a finite number > 0")]
    NormOut {
        /// `norm_out`.
        value: f64,
    },
    /// A receptive field's arrays (or its regression count) do not fit the inputs.
    #[error("receptive field {field} does not match input_dim {inputs}")]
    FieldShape {
        /// The field's index.
        field: usize,
        /// The model's `input_dim`.
        inputs: usize,
    },
    /// A receptive field's distance metric is not symmetric positive definite.
    #[error(
        "receptive field {field}: its distance metric D is not symmetric positive \
         definite (a field must shrink with distance)"
    )]
    NotPositiveDefinite {
        /// The field's index.
        field: usize,
    },
    /// A receptive field holds a value that is not finite.
    #[error("receptive field {field} holds a value that is not finite")]
    NotFinite {
        /// The field's index.
        field: usize,
    },
}

/// The most inputs a model read from a file may have (the coupling term has 2: the contact
/// position u); a larger `input_dim` is refused before the model's scratch space is
/// allocated for it.
pub const MAX_INPUT_DIM: usize = 64;

impl Lwpr {
    /// An empty model for `input_dim` inputs.
    pub fn new(input_dim: usize, config: LwprConfig) -> Self {
        assert!(input_dim >= 1);
        if let Some(norm) = &config.norm_in {
            assert_eq!(norm.len(), input_dim, "norm_in length");
            assert!(norm.iter().all(|&v| v > 0.0), "norm_in must be positive");
        }
        assert!(config.norm_out > 0.0);
        let mut scratch = Scratch::default();
        scratch.ensure(input_dim);
        Self {
            input_dim,
            config,
            rfs: Vec::new(),
            n_data: 0,
            n_pruned: 0,
            scratch,
        }
    }

    /// Number of inputs.
    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    /// Configuration.
    pub fn config(&self) -> &LwprConfig {
        &self.config
    }

    /// Number of receptive fields.
    pub fn num_receptive_fields(&self) -> usize {
        self.rfs.len()
    }

    /// Number of training samples seen.
    pub fn num_data(&self) -> u64 {
        self.n_data
    }

    /// Number of receptive fields pruned so far.
    pub fn num_pruned(&self) -> u64 {
        self.n_pruned
    }

    /// The receptive fields (read-only, for inspection and tests).
    pub fn receptive_fields(&self) -> &[ReceptiveField] {
        &self.rfs
    }

    fn normalise_input(&self, x: &[f64], out: &mut [f64]) {
        for i in 0..self.input_dim {
            out[i] = match &self.config.norm_in {
                Some(norm) => x[i] / norm[i],
                None => x[i],
            };
        }
    }

    /// Trains on one sample (x, y) and returns the model's prediction at x computed during the
    /// update (useful for tracking the training error). Allocation-free except when a new RF is
    /// created.
    pub fn update(&mut self, x: &DVector<f64>, y: f64) -> f64 {
        assert_eq!(x.len(), self.input_dim);
        let n = self.input_dim;
        self.scratch.ensure(n);
        let mut scratch = std::mem::take(&mut self.scratch);
        self.normalise_input(x.as_slice(), &mut scratch.xn);
        let yn = y / self.config.norm_out;
        self.n_data += 1;

        if self.rfs.is_empty() {
            self.rfs
                .push(ReceptiveField::new(n, &self.config, &scratch.xn, yn, None));
            self.scratch = scratch;
            return 0.0;
        }

        let (mut w_max, mut i_max) = (0.0, usize::MAX);
        let (mut w_sec, mut i_sec) = (0.0, usize::MAX);
        let mut yp = 0.0;
        let mut sum_w = 0.0;
        let config = &self.config;
        for (idx, rf) in self.rfs.iter_mut().enumerate() {
            let w = rf.activation(&scratch.xn, &mut scratch.xc);
            if w > w_max {
                (w_sec, i_sec) = (w_max, i_max);
                (w_max, i_max) = (w, idx);
            } else if w > w_sec {
                (w_sec, i_sec) = (w, idx);
            }
            if w <= UPDATE_CUTOFF {
                continue;
            }
            update_means(rf, &scratch.xn, yn, w, &mut scratch.xmz);
            let (yp_i, e_cv, e) = update_regression(rf, n, yn - rf.beta0, w, &mut scratch);
            if rf.trustworthy {
                yp += w * yp_i;
                sum_w += w;
            }
            if config.update_d {
                update_distance_metric(rf, config, n, w, e_cv, e, &mut scratch);
            }
            check_add_projection(rf, config, n);
            for r in 0..rf.n_reg {
                rf.sum_w[r] = rf.sum_w[r] * rf.lambda[r] + w;
                rf.n_data[r] = rf.n_data[r] * rf.lambda[r] + 1.0;
                rf.lambda[r] = config.tau_lambda * rf.lambda[r]
                    + config.final_lambda * (1.0 - config.tau_lambda);
            }
        }

        if w_max <= self.config.w_gen {
            let template = (w_max > 0.1 * self.config.w_gen && self.rfs[i_max].trustworthy)
                .then(|| &self.rfs[i_max]);
            let rf = ReceptiveField::new(n, &self.config, &scratch.xn, yn, template);
            self.rfs.push(rf);
        }
        if w_sec > self.config.w_prune && i_sec != usize::MAX {
            // Reference C rule: remove the RF with the smaller trace of D (the wider one).
            let victim = if self.rfs[i_max].trace_d() < self.rfs[i_sec].trace_d() {
                i_max
            } else {
                i_sec
            };
            self.rfs.swap_remove(victim);
            self.n_pruned += 1;
        }
        self.scratch = scratch;
        let yp = if sum_w > 0.0 { yp / sum_w } else { 0.0 };
        yp * self.config.norm_out
    }

    /// Prediction at x (0 where no trustworthy RF is active). Its scratch (`n² + 4n` values)
    /// is on the stack up to `PREDICT_STACK_DIM` inputs, so it allocates nothing there (the
    /// model is shared immutably).
    pub fn predict(&self, x: &DVector<f64>) -> f64 {
        self.predict_impl(x, false).0
    }

    /// Prediction and one-standard-deviation confidence bound at x (∞ where no trustworthy RF
    /// is active).
    pub fn predict_with_confidence(&self, x: &DVector<f64>) -> (f64, f64) {
        let (y, c, _) = self.predict_impl(x, true);
        (y, c)
    }

    /// Prediction at x and its support: the summed activation Σ w of the trustworthy RFs
    /// that made it (0, and a prediction of 0, where none is active). Allocates nothing.
    pub fn predict_with_support(&self, x: &DVector<f64>) -> (f64, f64) {
        let (y, _, support) = self.predict_impl(x, false);
        (y, support)
    }

    fn predict_impl(&self, x: &DVector<f64>, with_confidence: bool) -> (f64, f64, f64) {
        assert_eq!(x.len(), self.input_dim);
        let n = self.input_dim;
        // Scratch: xn | xc | xmz | s | xres (n × n); on the stack up to PREDICT_STACK_DIM
        // inputs, so a control loop can predict every tick without allocating.
        let len = 4 * n + n * n;
        let mut stack = [0.0; 4 * PREDICT_STACK_DIM + PREDICT_STACK_DIM * PREDICT_STACK_DIM];
        let mut heap = Vec::new();
        let buf: &mut [f64] = if n <= PREDICT_STACK_DIM {
            &mut stack[..len]
        } else {
            heap.resize(len, 0.0);
            &mut heap
        };
        let (xn, rest) = buf.split_at_mut(n);
        let (xc, rest) = rest.split_at_mut(n);
        let (xmz, rest) = rest.split_at_mut(n);
        let (s, xres) = rest.split_at_mut(n);
        self.normalise_input(x.as_slice(), xn);
        let (mut yp, mut sum_w, mut conf, mut sum_wyy) = (0.0, 0.0, 0.0, 0.0);
        for rf in &self.rfs {
            let w = rf.activation(xn, xc);
            if w <= self.config.cutoff || !rf.trustworthy {
                continue;
            }
            for i in 0..n {
                xmz[i] = xn[i] - rf.mean_x[i];
            }
            rf.project(xmz, s, xres);
            let last = rf.n_reg - 1;
            if rf.n_data[last] <= 2.0 * n as f64 {
                s[last] = 0.0;
            }
            let mut yp_i = rf.beta0;
            for r in 0..rf.n_reg {
                yp_i += rf.beta[r] * s[r];
            }
            if with_confidence {
                let mut lev = 0.0;
                for r in 0..rf.n_reg {
                    lev += s[r] * s[r] / rf.sss2[r];
                }
                let sigma2 = rf.sum_e_cv2[last] / (rf.sum_w[last] - rf.ssp) * (1.0 + w * lev);
                conf += w * sigma2;
                sum_wyy += w * yp_i * yp_i;
            }
            yp += w * yp_i;
            sum_w += w;
        }
        let norm = self.config.norm_out;
        if sum_w > 0.0 {
            let y = yp / sum_w;
            let c = if with_confidence {
                (conf + sum_wyy - sum_w * y * y).abs().sqrt() / sum_w
            } else {
                0.0
            };
            (y * norm, c * norm, sum_w)
        } else {
            (0.0, f64::INFINITY, 0.0)
        }
    }

    /// Largest activation of any RF at x (in (0, 1]; 0 for an empty model).
    pub fn max_activation(&self, x: &DVector<f64>) -> f64 {
        let n = self.input_dim;
        let mut xn = vec![0.0; n];
        let mut xc = vec![0.0; n];
        self.normalise_input(x.as_slice(), &mut xn);
        self.rfs
            .iter()
            .map(|rf| rf.activation(&xn, &mut xc))
            .fold(0.0, f64::max)
    }

    /// Serialises the model to JSON.
    pub fn to_json(&self) -> Result<String, LwprIoError> {
        serde_json::to_string(self).map_err(LwprIoError::Json)
    }

    /// The sizes a saved model must agree on (an edited or foreign file may not).
    fn check_consistency(&self) -> Result<(), InconsistentModel> {
        let n = self.input_dim;
        if n == 0 {
            return Err(InconsistentModel::NoInputs);
        }
        if n > MAX_INPUT_DIM {
            return Err(InconsistentModel::TooManyInputs { inputs: n });
        }
        if let Some(norm) = &self.config.norm_in {
            if norm.len() != n {
                return Err(InconsistentModel::NormInLength {
                    entries: norm.len(),
                    inputs: n,
                });
            }
            if let Some(&value) = norm.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                return Err(InconsistentModel::NormIn { value });
            }
        }
        let norm_out = self.config.norm_out;
        if !(norm_out.is_finite() && norm_out > 0.0) {
            return Err(InconsistentModel::NormOut { value: norm_out });
        }
        for (i, rf) in self.rfs.iter().enumerate() {
            // Every array at the size ReceptiveField::new gives it: n × n, or n.
            let square = [
                &rf.m,
                &rf.d,
                &rf.alpha,
                &rf.b,
                &rf.h,
                &rf.u,
                &rf.p,
                &rf.sxresyres,
                &rf.ssxres,
            ];
            let per_projection = [
                &rf.c,
                &rf.mean_x,
                &rf.var_x,
                &rf.beta,
                &rf.sss2,
                &rf.ssyres,
                &rf.trace_h,
                &rf.trace_r,
                &rf.sum_w,
                &rf.sum_e_cv2,
                &rf.n_data,
                &rf.lambda,
                &rf.s,
            ];
            let bad = square.iter().any(|v| v.len() != n * n)
                || per_projection.iter().any(|v| v.len() != n)
                || rf.n_reg == 0
                || rf.n_reg > n
                || (n > 1 && rf.n_reg < 2);
            if bad {
                return Err(InconsistentModel::FieldShape {
                    field: i,
                    inputs: n,
                });
            }
            if !is_positive_definite(&rf.d, n) {
                return Err(InconsistentModel::NotPositiveDefinite { field: i });
            }
            let finite = square
                .iter()
                .chain(&per_projection)
                .all(|v| v.iter().all(|x| x.is_finite()))
                && rf.beta0.is_finite();
            if !finite {
                return Err(InconsistentModel::NotFinite { field: i });
            }
        }
        Ok(())
    }

    /// Deserialises a model from JSON, refusing one whose sizes disagree
    /// ([`LwprIoError::Invalid`]).
    pub fn from_json(text: &str) -> Result<Self, LwprIoError> {
        let mut model: Self = serde_json::from_str(text).map_err(LwprIoError::Json)?;
        model.check_consistency().map_err(LwprIoError::Invalid)?;
        model.scratch.ensure(model.input_dim);
        Ok(model)
    }

    /// Writes the model as JSON to `path`.
    pub fn save_json(&self, path: impl AsRef<Path>) -> Result<(), LwprIoError> {
        std::fs::write(path, self.to_json()?).map_err(LwprIoError::Io)
    }

    /// Reads a model written by [`Lwpr::save_json`].
    pub fn load_json(path: impl AsRef<Path>) -> Result<Self, LwprIoError> {
        let text = std::fs::read_to_string(path).map_err(LwprIoError::Io)?;
        Self::from_json(&text)
    }
}

impl ReceptiveField {
    /// Centre c (normalised input units).
    pub fn centre(&self) -> &[f64] {
        &self.c
    }

    /// Distance metric D (`n × n`, row-major, normalised input units⁻²).
    pub fn distance_metric(&self) -> &[f64] {
        &self.d
    }

    /// Number of PLS projections.
    pub fn num_projections(&self) -> usize {
        self.n_reg
    }

    /// Whether the RF has seen enough data (> 2N) to contribute to predictions.
    pub fn is_trustworthy(&self) -> bool {
        self.trustworthy
    }
}

/// Whether the row-major `n × n` matrix `d` is finite, symmetric and positive definite
/// (its Cholesky factorisation succeeds).
fn is_positive_definite(d: &[f64], n: usize) -> bool {
    if d.len() != n * n || d.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let symmetric = (0..n).all(|i| {
        (0..i).all(|j| (d[i * n + j] - d[j * n + i]).abs() <= 1e-9 * (1.0 + d[i * n + j].abs()))
    });
    symmetric
        && nalgebra::DMatrix::from_row_slice(n, n, d)
            .cholesky()
            .is_some()
}

/// Step 1: weighted means of x and y with forgetting; writes x − mean_x into `xmz`.
fn update_means(rf: &mut ReceptiveField, x: &[f64], y: f64, w: f64, xmz: &mut [f64]) {
    let swl = rf.sum_w[0] * rf.lambda[0];
    let denom = swl + w;
    for i in 0..rf.dim() {
        rf.mean_x[i] = (swl * rf.mean_x[i] + w * x[i]) / denom;
        let dev = x[i] - rf.mean_x[i];
        rf.var_x[i] = (swl * rf.var_x[i] + w * dev * dev) / denom;
        xmz[i] = x[i] - rf.mean_x[i];
    }
    rf.beta0 = (swl * rf.beta0 + w * y) / denom;
}

/// Step 2: incremental PLS regression. `y` is the mean-zero output. Returns the prediction
/// (with β₀), the cross-validated error of the last projection (before the update) and the
/// error after the update.
fn update_regression(
    rf: &mut ReceptiveField,
    n: usize,
    y: f64,
    w: f64,
    sc: &mut Scratch,
) -> (f64, f64, f64) {
    let nr = rf.n_reg;
    let mut s = std::mem::take(&mut rf.s);
    rf.project(&sc.xmz, &mut s, &mut sc.xres);
    // Residual targets at every stage (before the update: cross-validation errors).
    let mut acc = 0.0;
    for r in 0..nr {
        acc += rf.beta[r] * s[r];
        sc.yres[r] = y - acc;
    }
    sc.ytarget[0] = y;
    for r in 1..nr {
        sc.ytarget[r] = sc.yres[r - 1];
    }
    // Projection directions (slightly slower forgetting), normalised.
    let mut norms_ok = true;
    for r in 0..nr {
        let lambda_slow = 0.9 + 0.1 * rf.lambda[r];
        let mut norm2 = 0.0;
        for i in 0..n {
            let v = lambda_slow * rf.sxresyres[r * n + i] + w * sc.ytarget[r] * sc.xres[r * n + i];
            rf.sxresyres[r * n + i] = v;
            norm2 += v * v;
        }
        norms_ok &= norm2.sqrt() > 1e-12;
    }
    if norms_ok {
        for r in 0..nr {
            let norm = (0..n)
                .map(|i| rf.sxresyres[r * n + i].powi(2))
                .sum::<f64>()
                .sqrt();
            for i in 0..n {
                rf.u[r * n + i] = rf.sxresyres[r * n + i] / norm;
            }
        }
    }
    // Sufficient statistics, regression coefficients and input reduction.
    let mut lev = 0.0;
    for r in 0..nr {
        let l = rf.lambda[r];
        rf.sss2[r] = l * rf.sss2[r] + w * s[r] * s[r];
        rf.ssyres[r] = l * rf.ssyres[r] + w * sc.ytarget[r] * s[r];
        for i in 0..n {
            rf.ssxres[r * n + i] = l * rf.ssxres[r * n + i] + w * s[r] * sc.xres[r * n + i];
        }
        let inv = 1.0 / rf.sss2[r];
        rf.beta[r] = rf.ssyres[r] * inv;
        for i in 0..n {
            rf.p[r * n + i] = rf.ssxres[r * n + i] * inv;
        }
        lev += s[r] * s[r] * inv;
    }
    rf.ssp = rf.lambda[nr - 1] * rf.ssp + w * w * lev;
    // Prediction with the updated model.
    rf.project(&sc.xmz, &mut s, &mut sc.xres);
    if rf.n_data[nr - 1] <= 2.0 * n as f64 {
        s[nr - 1] = 0.0;
    }
    let yp: f64 = (0..nr).map(|r| rf.beta[r] * s[r]).sum();
    let e = y - yp;
    if rf.n_data[0] * (1.0 - rf.lambda[0]) > 0.1 {
        for r in 0..nr {
            rf.sum_e_cv2[r] = rf.lambda[r] * rf.sum_e_cv2[r] + w * sc.yres[r] * sc.yres[r];
        }
        rf.sum_e2 = rf.sum_e2 * rf.lambda[nr - 1] + w * e * e;
    }
    let e_cv = sc.yres[nr - 1];
    if rf.n_data[0] > 2.0 * n as f64 {
        rf.trustworthy = true;
    }
    rf.s = s;
    (yp + rf.beta0, e_cv, e)
}

/// Step 3: stochastic leave-one-out gradient step on M (with optional meta learning), for
/// an RF activated by `w` whose last update left the cross-validated error `e_cv` and the
/// error `e`. The cost's pieces ([`LeaveOneOutCost`]), the derivatives with respect to M
/// ([`metric_derivatives`]), the step ([`gradient_step_on_m`]), then D = MᵀM
/// ([`distance_metric_from_m`]) and the traces for the next step ([`update_traces`]).
fn update_distance_metric(
    rf: &mut ReceptiveField,
    config: &LwprConfig,
    n: usize,
    w: f64,
    e_cv: f64,
    e: f64,
    sc: &mut Scratch,
) {
    if !projection_has_data(rf, 0) {
        return;
    }
    let penalty = config.penalty / n as f64;
    let cost = LeaveOneOutCost::new(rf, w, e_cv, e);
    metric_derivatives(rf, config, n, w, penalty, sc);
    let dj1j1dwdw = if config.meta {
        cost.second_derivative_in_w(rf, w)
    } else {
        0.0
    };
    gradient_step_on_m(rf, config, n, w, (&cost, dj1j1dwdw), sc);
    distance_metric_from_m(rf, config.diag_only, n);
    update_traces(rf, w, e_cv, &cost);
}

/// Whether projection `r` has seen enough data (weighted by its forgetting) to take part in
/// the distance-metric gradient.
fn projection_has_data(rf: &ReceptiveField, r: usize) -> bool {
    rf.n_data[r] > 0.1 / (1.0 - rf.lambda[r])
}

/// The pieces of the penalised weighted leave-one-out cost `J = (1/W) Σ w ‖y − ŷ_{−i}‖² + J2`
/// (module docs) that one gradient step on M needs, from the incremental traces H and r.
struct LeaveOneOutCost {
    /// The error of the updated model, and its square.
    e: f64,
    e2: f64,
    /// The square of the cross-validated error.
    e_cv2: f64,
    /// W: the forgotten sum of activations plus this one.
    big_w: f64,
    /// E: the forgotten sum of squared cross-validated errors of the last projection.
    big_e: f64,
    /// Damping of the step while the model's error is still transient (0..1).
    transient: f64,
    /// The leverage Σ w s_r² / SSs2_r of this sample.
    h: f64,
    sum_pse_h: f64,
    s_dot_pse: f64,
    /// ∂J1/∂w.
    dj1dw: f64,
}

impl LeaveOneOutCost {
    /// The cost's pieces for an RF activated by `w` with errors `e_cv` and `e`.
    fn new(rf: &ReceptiveField, w: f64, e_cv: f64, e: f64) -> LeaveOneOutCost {
        let nr = rf.n_reg;
        let e2 = e * e;
        let e_cv2 = e_cv * e_cv;
        let big_w = rf.sum_w[0] * rf.lambda[0] + w;
        let big_e = rf.sum_e_cv2[nr - 1];
        let transient = (rf.sum_e2 / (big_e + 1e-10)).powi(4).min(1.0);
        let mut h = 0.0;
        let mut sum_pse_h = 0.0;
        let mut sum_ps2_r = 0.0;
        let mut s_dot_pse = 0.0;
        for r in 0..nr {
            if projection_has_data(rf, r) {
                let ps = rf.s[r] / rf.sss2[r];
                h += w * rf.s[r] * ps;
                sum_pse_h += ps * e * rf.trace_h[r];
                sum_ps2_r += ps * ps * rf.trace_r[r];
                s_dot_pse += rf.s[r] * ps * e;
            }
        }
        let dj1dw = -big_e / (big_w * big_w) + (e_cv2 - 2.0 * sum_pse_h - 2.0 * sum_ps2_r) / big_w;
        LeaveOneOutCost {
            e,
            e2,
            e_cv2,
            big_w,
            big_e,
            transient,
            h,
            sum_pse_h,
            s_dot_pse,
            dj1dw,
        }
    }

    /// ∂²J1/∂w², for meta learning.
    fn second_derivative_in_w(&self, rf: &ReceptiveField, w: f64) -> f64 {
        let LeaveOneOutCost {
            e,
            e2,
            e_cv2,
            big_w,
            big_e,
            h,
            sum_pse_h,
            s_dot_pse,
            ..
        } = *self;
        let mut term = 0.0;
        for r in 0..rf.n_reg {
            if projection_has_data(rf, r) {
                let ps = rf.s[r] / rf.sss2[r];
                let pse = ps * e;
                term += (-pse / big_w - 2.0 * ps * s_dot_pse) * rf.trace_h[r];
            }
        }
        -e_cv2 / (big_w * big_w) - 2.0 / big_w * term + 2.0 / big_w * e2 * h / w
            - (e_cv2 - 2.0 * sum_pse_h) / (big_w * big_w)
            + big_e / big_w.powi(3)
    }
}

/// Derivatives of w and of the penalty J2 with respect to the upper-triangular entries of M
/// (and, for meta learning, their second derivatives), into the scratch: with
/// q = ‖M z‖², ∂q/∂M_ab = 2 z_b (M z)_a and ∂J2/∂M_ab = 4γ (M D)_ab (`penalty` = γ/N).
fn metric_derivatives(
    rf: &ReceptiveField,
    config: &LwprConfig,
    n: usize,
    w: f64,
    penalty: f64,
    sc: &mut Scratch,
) {
    let dwdq = -0.5 * w;
    let ddwdqdq = 0.25 * w;
    let z = &sc.xc; // x − c from the activation computation
    let m = &rf.m;
    let d = &rf.d;
    for a in 0..n {
        if config.diag_only {
            // M and D diagonal: ∂q/∂M_aa = 2 M_aa z_a², (M D)_aa = M_aa D_aa.
            let idx = a * n + a;
            let dqdm = 2.0 * m[idx] * z[a] * z[a];
            sc.dwdm[idx] = dwdq * dqdm;
            sc.dj2dm[idx] = 4.0 * penalty * m[idx] * d[idx];
            if config.meta {
                sc.ddwdmdm[idx] = ddwdqdq * dqdm * dqdm + dwdq * 2.0 * z[a] * z[a];
                sc.ddj2dmdm[idx] = 4.0 * penalty * (d[idx] + 2.0 * m[idx] * m[idx]);
            }
            continue;
        }
        let row = &m[a * n..(a + 1) * n];
        let mut mz_a = 0.0;
        let mut row2 = 0.0;
        for i in a..n {
            mz_a += row[i] * z[i];
            row2 += row[i] * row[i];
        }
        for bcol in a..n {
            let idx = a * n + bcol;
            let dqdm = 2.0 * z[bcol] * mz_a;
            // (M D)_ab with M upper triangular: Σ_{j ≥ a} M_aj D_jb.
            let mut md = 0.0;
            for j in a..n {
                md += row[j] * d[j * n + bcol];
            }
            sc.dwdm[idx] = dwdq * dqdm;
            sc.dj2dm[idx] = 4.0 * penalty * md;
            if config.meta {
                sc.ddwdmdm[idx] = ddwdqdq * dqdm * dqdm + dwdq * 2.0 * z[bcol] * z[bcol];
                sc.ddj2dmdm[idx] =
                    4.0 * penalty * (d[bcol * n + bcol] + row2 + row[bcol] * row[bcol]);
            }
        }
    }
}

/// The gradient step `M ← M − α ∂J/∂M` on the upper-triangular entries (the diagonal with
/// `diag_only`), with meta learning of the rates α = exp(b) (incremental delta-bar-delta,
/// `dj1j1dwdw` = ∂²J1/∂w²). An entry whose step would exceed a tenth of M's largest entry is
/// skipped and its rate halved.
fn gradient_step_on_m(
    rf: &mut ReceptiveField,
    config: &LwprConfig,
    n: usize,
    w: f64,
    (cost, dj1j1dwdw): (&LeaveOneOutCost, f64),
    sc: &Scratch,
) {
    let (dj1dw, big_w, transient) = (cost.dj1dw, cost.big_w, cost.transient);
    let max_m = rf.m.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
    for a in 0..n {
        for bcol in a..n {
            if config.diag_only && bcol != a {
                continue;
            }
            let idx = a * n + bcol;
            let djdm = sc.dwdm[idx] * dj1dw + w / big_w * sc.dj2dm[idx];
            if config.meta {
                let djjdmdm = sc.ddwdmdm[idx] * dj1dw
                    + sc.dwdm[idx].powi(2) * dj1j1dwdw
                    + w / big_w * sc.ddj2dmdm[idx];
                let step = (config.meta_rate * transient * djdm * rf.h[idx]).clamp(-0.1, 0.1);
                rf.b[idx] = (rf.b[idx] - step).clamp(-10.0, 10.0);
                rf.alpha[idx] = rf.b[idx].exp();
                let decay = (1.0 - rf.alpha[idx] * djjdmdm * transient).max(0.0);
                rf.h[idx] = rf.h[idx] * decay - rf.alpha[idx] * djdm * transient;
            }
            let delta = rf.alpha[idx] * djdm * transient;
            if delta.abs() > 0.1 * max_m {
                // Too large a step: halve the learning rate and skip this entry.
                rf.alpha[idx] *= 0.5;
                if config.meta {
                    rf.b[idx] = rf.alpha[idx].ln();
                }
            } else {
                rf.m[idx] -= delta;
            }
        }
    }
}

/// D = Mᵀ M (M upper triangular; diagonal when `diag_only`).
fn distance_metric_from_m(rf: &mut ReceptiveField, diag_only: bool, n: usize) {
    if diag_only {
        for i in 0..n {
            rf.d[i * n + i] = rf.m[i * n + i] * rf.m[i * n + i];
        }
    } else {
        for i in 0..n {
            for j in i..n {
                let mut acc = 0.0;
                for k in 0..=i {
                    acc += rf.m[k * n + i] * rf.m[k * n + j];
                }
                rf.d[i * n + j] = acc;
                rf.d[j * n + i] = acc;
            }
        }
    }
}

/// The traces H and r for the next gradient (only where the projection has enough data).
fn update_traces(rf: &mut ReceptiveField, w: f64, e_cv: f64, cost: &LeaveOneOutCost) {
    let (e_cv2, transient) = (cost.e_cv2, cost.transient);
    let denom = 1.0 - cost.h;
    for r in 0..rf.n_reg {
        if projection_has_data(rf, r) {
            rf.trace_h[r] = rf.lambda[r] * rf.trace_h[r] + (w / denom) * rf.s[r] * e_cv * transient;
            rf.trace_r[r] = rf.lambda[r] * rf.trace_r[r]
                + (w * w * e_cv2 / denom) * rf.s[r] * rf.s[r] * transient;
        }
    }
}

/// Adds a PLS projection when the last one reduced the cross-validated error enough.
fn check_add_projection(rf: &mut ReceptiveField, config: &LwprConfig, n: usize) {
    let nr = rf.n_reg;
    if nr >= n {
        return;
    }
    let mse_last = rf.sum_e_cv2[nr - 1] / rf.sum_w[nr - 1] + 1e-10;
    let mse_prev = rf.sum_e_cv2[nr - 2] / rf.sum_w[nr - 2] + 1e-10;
    if mse_last / mse_prev < config.add_threshold
        && rf.n_data[nr - 1] / rf.n_data[0] > 0.99
        && rf.n_data[nr - 1] * (1.0 - rf.lambda[nr - 1]) > 0.5
    {
        let r = nr;
        rf.beta[r] = 0.0;
        rf.sss2[r] = config.init_s2;
        rf.ssyres[r] = 0.0;
        for i in 0..n {
            rf.sxresyres[r * n + i] = 0.0;
            rf.ssxres[r * n + i] = 0.0;
            rf.u[r * n + i] = if i == r { 1.0 } else { 0.0 };
            rf.p[r * n + i] = if i == r { 1.0 } else { 0.0 };
        }
        rf.trace_h[r] = 0.0;
        rf.trace_r[r] = 0.0;
        rf.sum_w[r] = 1e-10;
        rf.sum_e_cv2[r] = 0.0;
        rf.n_data[r] = 0.0;
        rf.lambda[r] = config.init_lambda;
        rf.s[r] = 0.0;
        rf.ssp = 0.0;
        rf.n_reg += 1;
    }
}
