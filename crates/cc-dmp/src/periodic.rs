//! Periodic (rhythmic) DMP with von Mises basis functions on a phase oscillator — the wiping
//! pattern generator of Sec. V.
//!
//! ```text
//! τ v̇ = K (g − y) − D v + r · f(φ) + scale_C · C          (eq. 1 with a periodic phase, eq. 4)
//! τ ẏ = v
//! τ φ̇ = 1                                                   τ = 1/Ω, period T = 2π/Ω
//! f_j(φ) = Σ_i ψ_i(φ) w_ij / Σ_i ψ_i(φ),   ψ_i(φ) = exp(h (cos(φ − c_i) − 1))
//! ```
//!
//! g is the anchor (set point) the pattern oscillates around, r the amplitude factor relative
//! to the demonstration (the spatial `scale` of eq. 1) and Ω the angular frequency (rad/s);
//! all three may change while running. A constant coupling term moves the oscillation's centre
//! by `scale_C · C / K` whatever the frequency (eq. 4; derived in [`crate::ccdmp`]).

use crate::canonical::{
    forcing_term_bounded_into, forcing_term_into, locally_weighted_regression, quadrature_weights,
    ForcingWeights, PhaseOscillator, VonMisesBasis,
};
use crate::demonstration::Demonstration;
use crate::discrete::SpringDamper;
use crate::integrator::{
    FlatDynamics, Integrator, IntegratorWorkspace, StepParts, SteppedPrimitive,
};
use nalgebra::{DMatrix, DVector, DVectorView};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::f64::consts::TAU;

/// Configuration of a [`PeriodicDmp`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PeriodicDmpConfig {
    /// Transformation-system gains (default K = 100, D = 20).
    pub gains: SpringDamper,
    /// Number of von Mises kernels per period (typical 20–100).
    pub num_basis: usize,
    /// Kernel concentration h relative to `num_basis` (h = factor · N; typical 2.5).
    pub concentration_per_basis: f64,
    /// Integrator used by the step functions.
    pub integrator: Integrator,
}

impl Default for PeriodicDmpConfig {
    fn default() -> Self {
        Self {
            gains: SpringDamper::default(),
            num_basis: 50,
            concentration_per_basis: 2.5,
            integrator: Integrator::Rk4,
        }
    }
}

/// Everything the right-hand side needs, borrowed so that the integrator closure does not
/// alias the mutable state.
pub(crate) struct Dynamics<'a> {
    gains: SpringDamper,
    tau: f64,
    amplitude: f64,
    basis: &'a VonMisesBasis,
    weights: &'a ForcingWeights,
    anchor: &'a DVector<f64>,
    /// Coupling term scale_C·C of the scaled-velocity equation (already multiplied).
    coupling: &'a DVector<f64>,
    forcing: &'a RefCell<ForcingMemo>,
}

/// The forcing term f(φ) at the last phase it was evaluated at: a pure function of the
/// phase and the weights (which only [`PeriodicDmp::learn`] changes, and clears it), so a
/// second evaluation at the same phase is a copy. RK4's two midpoint stages share their
/// phase, and the accelerations recomputed after a step (or after an anchor, amplitude or
/// frequency change) share theirs with the next step's first stage: three evaluations a
/// step instead of five or more, the same numbers to the bit.
#[derive(Debug, Clone)]
struct ForcingMemo {
    /// The phase's bits (`None`: nothing evaluated since the weights were set).
    phase: Option<u64>,
    /// f(φ), one entry per dimension.
    value: DVector<f64>,
}

impl Dynamics<'_> {
    /// Writes v̇ = (K (g − y) − D v + r f(φ) + scale_C·C) / τ into `out` (eq. 1 with the
    /// periodic phase, eq. 4's coupling).
    fn accel_terms(&self, state: &[f64], out: &mut [f64]) {
        let n = self.anchor.len();
        let phase = state[2 * n];
        let mut memo = self.forcing.borrow_mut();
        if memo.phase != Some(phase.to_bits()) {
            let value = memo.value.as_mut_slice();
            let exponent = |i| self.basis.exponent(i, phase);
            match self.basis.nearest(phase) {
                Some(nearest) => forcing_term_bounded_into(
                    self.weights,
                    1.0,
                    exponent,
                    |i| self.basis.exponent_lower_bound(i, nearest),
                    value,
                ),
                None => forcing_term_into(self.weights, 1.0, exponent, value),
            }
            memo.phase = Some(phase.to_bits());
        }
        out[..n].copy_from_slice(memo.value.as_slice());
        for j in 0..n {
            let tau_vdot = self.gains.stiffness * (self.anchor[j] - state[j])
                - self.gains.damping * state[n + j]
                + self.amplitude * out[j]
                + self.coupling[j];
            out[j] = tau_vdot / self.tau; // v̇
        }
    }
}

impl FlatDynamics for Dynamics<'_> {
    /// Writes d/dt of `[y | v | φ]` into `out` (autonomous: independent of the time offset).
    fn derivative(&self, _s: f64, state: &[f64], out: &mut [f64]) {
        let n = self.anchor.len();
        let (dy, rest) = out.split_at_mut(n);
        let (dv, dphase) = rest.split_at_mut(n);
        self.accel_terms(state, dv);
        for j in 0..n {
            dy[j] = state[n + j] / self.tau;
        }
        dphase[0] = 1.0 / self.tau;
    }

    /// Writes ÿ = v̇/τ into `out`.
    fn acceleration_into(&self, state: &[f64], out: &mut [f64]) {
        self.accel_terms(state, out);
        for a in out.iter_mut() {
            *a /= self.tau; // ÿ = v̇ / τ
        }
    }
}

/// Periodic DMP over `dims` dimensions (the wiping pattern): learned from one or more periods of
/// a demonstration; amplitude, frequency and anchor changeable while running.
#[derive(Debug, Clone)]
pub struct PeriodicDmp {
    config: PeriodicDmpConfig,
    basis: VonMisesBasis,
    weights: ForcingWeights,
    tau: f64,
    amplitude: f64,
    anchor: DVector<f64>,
    /// `[y | v | φ]`.
    state: DVector<f64>,
    acceleration: DVector<f64>,
    coupling: DVector<f64>,
    time: f64,
    workspace: IntegratorWorkspace,
    forcing: RefCell<ForcingMemo>,
}

impl SteppedPrimitive for PeriodicDmp {
    type Dynamics<'a> = Dynamics<'a>;

    fn parts(&mut self) -> StepParts<'_, Dynamics<'_>> {
        let num_positions = self.dims();
        StepParts {
            dynamics: Dynamics {
                gains: self.config.gains,
                tau: self.tau,
                amplitude: self.amplitude,
                basis: &self.basis,
                weights: &self.weights,
                anchor: &self.anchor,
                coupling: &self.coupling,
                forcing: &self.forcing,
            },
            integrator: self.config.integrator,
            num_positions,
            state: &mut self.state,
            workspace: &mut self.workspace,
            acceleration: self.acceleration.as_mut_slice(),
            time: &mut self.time,
        }
    }

    fn coupling_mut(&mut self) -> &mut [f64] {
        self.coupling.as_mut_slice()
    }

    /// The phase wraps back into [0, 2π).
    fn finish_step(&mut self, _dt: f64) {
        let n = self.dims();
        self.state[2 * n] = PhaseOscillator::wrap(self.state[2 * n]);
    }
}

impl PeriodicDmp {
    /// An untrained periodic DMP (zero forcing term, anchor at the origin, period 1 s).
    pub fn new(dims: usize, config: PeriodicDmpConfig) -> Self {
        let basis = VonMisesBasis::new(
            config.num_basis,
            config.concentration_per_basis * config.num_basis as f64,
        );
        Self {
            config,
            weights: ForcingWeights::new(DMatrix::zeros(basis.len(), dims)),
            basis,
            tau: 1.0 / TAU,
            amplitude: 1.0,
            anchor: DVector::zeros(dims),
            state: DVector::zeros(2 * dims + 1),
            acceleration: DVector::zeros(dims),
            coupling: DVector::zeros(dims),
            time: 0.0,
            workspace: IntegratorWorkspace::new(2 * dims + 1),
            forcing: RefCell::new(ForcingMemo {
                phase: None,
                value: DVector::zeros(dims),
            }),
        }
    }

    /// Learns from a demonstration of one or more periods of length `period` (s); see
    /// [`PeriodicDmp::learn`].
    pub fn from_demonstration(
        demo: &Demonstration,
        period: f64,
        config: PeriodicDmpConfig,
    ) -> Self {
        let mut dmp = Self::new(demo.dims(), config);
        dmp.learn(demo, period);
        dmp
    }

    /// Learns the weights by locally weighted regression from a demonstration covering one or
    /// more periods of `period` seconds (timestamps may be non-uniform; samples are weighted by
    /// the time they represent, so several periods are averaged). The phase of a sample at time
    /// t is φ = 2π (t − t₀)/T; the anchor g is the time-average of the demonstration and
    /// `f_target = τ² ÿ − K (g − y) + D τ ẏ` with τ = T/2π (inverse of eq. 1, r = 1).
    /// Afterwards the DMP is reset to the demonstration's first sample and velocity at phase 0.
    pub fn learn(&mut self, demo: &Demonstration, period: f64) {
        assert_eq!(demo.dims(), self.dims(), "demonstration dimension mismatch");
        assert!(period > 0.0);
        let tau = period / TAU;
        let (vel, acc) = demo.derivatives();
        let pos = demo.positions();
        let n = demo.len();
        let t0 = demo.times()[0];
        let q = quadrature_weights(demo.times());
        let total: f64 = q.iter().sum();
        let anchor = DVector::from_fn(self.dims(), |j, _| {
            (0..n).map(|k| q[k] * pos[(j, k)]).sum::<f64>() / total
        });
        let mut activations = DMatrix::zeros(self.basis.len(), n);
        let mut targets = DMatrix::zeros(self.dims(), n);
        let SpringDamper {
            stiffness: k,
            damping: d,
        } = self.config.gains;
        for s in 0..n {
            let phase = PhaseOscillator::wrap(TAU * (demo.times()[s] - t0) / period);
            for i in 0..self.basis.len() {
                activations[(i, s)] = self.basis.activation(i, phase);
            }
            for j in 0..self.dims() {
                targets[(j, s)] =
                    tau * tau * acc[(j, s)] - k * (anchor[j] - pos[(j, s)]) + d * tau * vel[(j, s)];
            }
        }
        self.weights = ForcingWeights::new(locally_weighted_regression(
            &activations,
            &vec![1.0; n],
            &targets,
            &q,
        ));
        self.forcing.get_mut().phase = None;
        self.anchor = anchor;
        self.tau = tau;
        self.amplitude = 1.0;
        let y0 = pos.column(0).into_owned();
        let v0 = vel.column(0).into_owned();
        self.reset(&y0, &v0, 0.0);
    }

    /// Sets position y, velocity ẏ (units/s) and phase φ (rad); time restarts at 0.
    pub fn reset(&mut self, position: &DVector<f64>, velocity: &DVector<f64>, phase: f64) {
        let n = self.dims();
        for j in 0..n {
            self.state[j] = position[j];
            self.state[n + j] = self.tau * velocity[j];
        }
        self.state[2 * n] = PhaseOscillator::wrap(phase);
        self.time = 0.0;
        self.update_acceleration();
    }

    /// Advances by `dt` seconds. Allocation-free.
    pub fn step(&mut self, dt: f64) {
        self.step_uncoupled(dt);
    }

    /// Advances by `dt` seconds with a local coupling term C: `scale_C·C` is added to `τ v̇`
    /// (eq. 4 in the local frame), so a constant C offsets the oscillation by `scale_C·C/K`
    /// whatever the frequency. Allocation-free.
    pub fn step_with_coupling(&mut self, dt: f64, coupling: &[f64], coupling_scale: f64) {
        self.step_coupled(dt, coupling, coupling_scale);
    }

    /// Sets the angular frequency Ω (rad/s, > 0; period 2π/Ω) keeping the current velocity ẏ.
    pub fn set_frequency(&mut self, omega: f64) {
        assert!(omega > 0.0, "frequency must be positive");
        let new_tau = 1.0 / omega;
        let n = self.dims();
        for j in 0..n {
            self.state[n + j] *= new_tau / self.tau;
        }
        self.tau = new_tau;
        self.update_acceleration();
    }

    /// Sets the period T (s).
    pub fn set_period(&mut self, period: f64) {
        self.set_frequency(TAU / period);
    }

    /// Sets the amplitude factor r (1 = demonstrated amplitude; 0 collapses the pattern onto the
    /// anchor).
    pub fn set_amplitude(&mut self, amplitude: f64) {
        self.amplitude = amplitude;
        self.update_acceleration();
    }

    /// Sets the anchor (set point) g around which the pattern oscillates.
    pub fn set_anchor(&mut self, anchor: &DVector<f64>) {
        self.anchor.copy_from(anchor);
        self.update_acceleration();
    }

    /// Number of dimensions.
    pub fn dims(&self) -> usize {
        self.anchor.len()
    }

    /// Current position y.
    pub fn position(&self) -> DVectorView<'_, f64> {
        self.state.rows(0, self.dims())
    }

    /// Current velocity ẏ (units/s) into `out`.
    pub fn velocity_into(&self, out: &mut [f64]) {
        let n = self.dims();
        for j in 0..n {
            out[j] = self.state[n + j] / self.tau;
        }
    }

    /// Current acceleration ÿ (units/s²).
    pub fn acceleration(&self) -> &DVector<f64> {
        &self.acceleration
    }

    /// Current phase φ ∈ [0, 2π).
    pub fn phase(&self) -> f64 {
        self.state[2 * self.dims()]
    }

    /// Angular frequency Ω = 1/τ (rad/s).
    pub fn frequency(&self) -> f64 {
        1.0 / self.tau
    }

    /// Period 2π τ (s).
    pub fn period(&self) -> f64 {
        TAU * self.tau
    }

    /// Amplitude factor r.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// Anchor g.
    pub fn anchor(&self) -> &DVector<f64> {
        &self.anchor
    }

    /// Time since the last reset (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Forcing-term weights (`num_basis × dims`).
    pub fn weights(&self) -> &DMatrix<f64> {
        self.weights.matrix()
    }

    /// Configuration.
    pub fn config(&self) -> &PeriodicDmpConfig {
        &self.config
    }
}
