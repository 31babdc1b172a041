//! Fixed-step ODE integrators shared by all primitives (requirement: chosen per primitive,
//! allocation-free step).
//!
//! Every primitive packs its integrated state into one flat vector laid out as
//! `[positions (n) | velocities and phase (rest)]`. Keeping the canonical phase inside that
//! vector means RK4 evaluates the forcing term at the phase that belongs to each stage, so the
//! higher-order integrator stays consistent (a phase advanced outside the integrator would be
//! first-order accurate only).

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// Which fixed-step scheme a primitive uses for its equations of motion (eq. 1/2 and their
/// periodic, orientation and CC-DMP variants).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Integrator {
    /// Semi-implicit (symplectic) Euler: velocities and phase are advanced with the
    /// accelerations at the start of the step, positions with the *new* velocities.
    /// First order, one-and-a-bit derivative evaluations per step; stable for the stiff,
    /// critically damped DMP gains at typical control rates (dt ≤ 0.01 s with K = 100).
    SemiImplicitEuler,
    /// Classical fourth-order Runge–Kutta; four derivative evaluations per step.
    #[default]
    Rk4,
}

/// Preallocated stage buffers for [`Integrator::step`]; sized once for a state length so that a
/// step never allocates.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegratorWorkspace {
    k1: DVector<f64>,
    k2: DVector<f64>,
    k3: DVector<f64>,
    k4: DVector<f64>,
    stage: DVector<f64>,
}

impl IntegratorWorkspace {
    /// Buffers for a flat state of `state_len` entries.
    pub fn new(state_len: usize) -> Self {
        Self {
            k1: DVector::zeros(state_len),
            k2: DVector::zeros(state_len),
            k3: DVector::zeros(state_len),
            k4: DVector::zeros(state_len),
            stage: DVector::zeros(state_len),
        }
    }

    /// Length of the flat state these buffers serve.
    pub fn state_len(&self) -> usize {
        self.k1.len()
    }

    /// Derivative evaluated at the start of the last step (stage 1). Primitives read their
    /// accelerations from it after a step when the integrator was RK4.
    pub fn first_stage(&self) -> &DVector<f64> {
        &self.k1
    }
}

impl Integrator {
    /// Advances `state` by `dt` seconds in place.
    ///
    /// `derivative(s, x, dx)` must write `dx/dt` of the flat state `x` at time offset `s ∈ [0, dt]`
    /// from the start of the step into `dx` (it must overwrite every entry). `num_positions`
    /// is the length of the position block at the front of the state, used by the semi-implicit
    /// Euler scheme to update positions after velocities. Allocation-free.
    pub fn step<F>(
        &self,
        workspace: &mut IntegratorWorkspace,
        state: &mut DVector<f64>,
        num_positions: usize,
        dt: f64,
        mut derivative: F,
    ) where
        F: FnMut(f64, &[f64], &mut [f64]),
    {
        let n = state.len();
        debug_assert_eq!(
            workspace.state_len(),
            n,
            "workspace sized for another state"
        );
        match self {
            Integrator::SemiImplicitEuler => {
                derivative(0.0, state.as_slice(), workspace.k1.as_mut_slice());
                for i in num_positions..n {
                    state[i] += dt * workspace.k1[i];
                }
                // Position derivatives with the new velocities (evaluated at the end of the step).
                derivative(dt, state.as_slice(), workspace.k2.as_mut_slice());
                for i in 0..num_positions {
                    state[i] += dt * workspace.k2[i];
                }
            }
            Integrator::Rk4 => {
                let ws = workspace;
                derivative(0.0, state.as_slice(), ws.k1.as_mut_slice());
                for i in 0..n {
                    ws.stage[i] = state[i] + 0.5 * dt * ws.k1[i];
                }
                derivative(0.5 * dt, ws.stage.as_slice(), ws.k2.as_mut_slice());
                for i in 0..n {
                    ws.stage[i] = state[i] + 0.5 * dt * ws.k2[i];
                }
                derivative(0.5 * dt, ws.stage.as_slice(), ws.k3.as_mut_slice());
                for i in 0..n {
                    ws.stage[i] = state[i] + dt * ws.k3[i];
                }
                derivative(dt, ws.stage.as_slice(), ws.k4.as_mut_slice());
                for i in 0..n {
                    state[i] += dt / 6.0 * (ws.k1[i] + 2.0 * ws.k2[i] + 2.0 * ws.k3[i] + ws.k4[i]);
                }
            }
        }
    }
}

/// The right-hand side of a primitive's flat ODE, borrowed from the primitive for one step
/// (or one acceleration update).
pub(crate) trait FlatDynamics {
    /// Writes `dx/dt` of the flat state `state` at time offset `s ∈ [0, dt]` from the start of
    /// the step into `out` (every entry). This is what [`Integrator::step`] integrates.
    fn derivative(&self, s: f64, state: &[f64], out: &mut [f64]);

    /// Writes the primitive's accelerations (ÿ, or ω̇ for an orientation; units/s²) at the
    /// start of a step (s = 0) of the flat state `state` into `out`.
    fn acceleration_into(&self, state: &[f64], out: &mut [f64]);
}

/// A primitive split into the disjoint borrows one step needs: its right-hand side (reading
/// gains, weights, goal and coupling) beside the integrated state, the stage buffers, the
/// accelerations and the clock it writes.
pub(crate) struct StepParts<'a, D> {
    /// The right-hand side of the primitive's equations of motion.
    pub dynamics: D,
    /// The primitive's integration scheme.
    pub integrator: Integrator,
    /// Length of the position block at the front of `state`.
    pub num_positions: usize,
    /// The flat state `[positions | velocities and phase]`.
    pub state: &'a mut DVector<f64>,
    /// Stage buffers sized for `state`.
    pub workspace: &'a mut IntegratorWorkspace,
    /// The accelerations kept beside the state (units/s²).
    pub acceleration: &'a mut [f64],
    /// Time since the last reset (s).
    pub time: &'a mut f64,
}

/// The step/integrate shape the discrete, periodic and orientation DMPs share: set (or clear)
/// the local coupling, integrate the flat state over `dt` with the primitive's integrator,
/// advance the clock, let the primitive finish the step (move its goal, wrap its phase,
/// re-anchor its chart), and recompute the accelerations at the new state so that position,
/// velocity and acceleration refer to the same instant. Allocation-free.
pub(crate) trait SteppedPrimitive {
    /// The borrowed right-hand side.
    type Dynamics<'a>: FlatDynamics
    where
        Self: 'a;

    /// Splits the primitive into its right-hand side and what a step writes.
    fn parts(&mut self) -> StepParts<'_, Self::Dynamics<'_>>;

    /// The coupling term `scale_C·C` that is added to the scaled-velocity equation (eq. 4).
    fn coupling_mut(&mut self) -> &mut [f64];

    /// What the primitive does after the state has been integrated over `dt` and before the
    /// accelerations are recomputed.
    fn finish_step(&mut self, dt: f64);

    /// Advances by `dt` seconds without coupling.
    fn step_uncoupled(&mut self, dt: f64) {
        self.coupling_mut().fill(0.0);
        self.integrate(dt);
    }

    /// Advances by `dt` seconds with the local coupling term C scaled by `coupling_scale`
    /// (`scale_C·C` added to `τ v̇`, eq. 4).
    fn step_coupled(&mut self, dt: f64, coupling: &[f64], coupling_scale: f64) {
        for (j, c) in self.coupling_mut().iter_mut().enumerate() {
            *c = coupling_scale * coupling[j];
        }
        self.integrate(dt);
    }

    /// Integrates the flat state over `dt` with the current coupling, then finishes the step.
    fn integrate(&mut self, dt: f64) {
        {
            let StepParts {
                dynamics,
                integrator,
                num_positions,
                state,
                workspace,
                time,
                ..
            } = self.parts();
            integrator.step(workspace, state, num_positions, dt, |s, x, dx| {
                dynamics.derivative(s, x, dx);
            });
            *time += dt;
        }
        self.finish_step(dt);
        self.update_acceleration();
    }

    /// Recomputes the accelerations at the current state.
    fn update_acceleration(&mut self) {
        let StepParts {
            dynamics,
            state,
            acceleration,
            ..
        } = self.parts();
        dynamics.acceleration_into(state.as_slice(), acceleration);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Harmonic oscillator x'' = -x from (1, 0): exact solution cos t.
    fn oscillate(integrator: Integrator, dt: f64, steps: usize) -> f64 {
        let mut ws = IntegratorWorkspace::new(2);
        let mut state = DVector::from_vec(vec![1.0, 0.0]);
        for _ in 0..steps {
            integrator.step(&mut ws, &mut state, 1, dt, |_, x, dx| {
                dx[0] = x[1];
                dx[1] = -x[0];
            });
        }
        state[0]
    }

    #[test]
    fn rk4_is_fourth_order() {
        // Global error of RK4 scales with dt^4: halving dt must shrink it ~16x (accept 12..20).
        let t: f64 = 2.0;
        let e1 = (oscillate(Integrator::Rk4, 0.1, 20) - t.cos()).abs();
        let e2 = (oscillate(Integrator::Rk4, 0.05, 40) - t.cos()).abs();
        let ratio = e1 / e2;
        assert!(ratio > 12.0 && ratio < 20.0, "ratio {ratio}");
    }

    #[test]
    fn semi_implicit_euler_converges_first_order() {
        let t: f64 = 2.0;
        let e1 = (oscillate(Integrator::SemiImplicitEuler, 0.01, 200) - t.cos()).abs();
        let e2 = (oscillate(Integrator::SemiImplicitEuler, 0.005, 400) - t.cos()).abs();
        assert_relative_eq!(e1 / e2, 2.0, max_relative = 0.2);
    }
}
