//! Coordinate Change Dynamic Movement Primitives with a learned coupling term, after
//! *Learning and Force Adaptation for Interactive Actions* (CC-DMP paper; equation numbers
//! below refer to it), for force-adaptive wiping.
//!
//! | module | what | paper |
//! |---|---|---|
//! | [`canonical`] | decaying phase, phase oscillator, Gaussian / von Mises bases, LWR | eq. 1 (f) |
//! | [`discrete`] | [`DiscreteDmp`]: `τ v̇ = K(g−y) + D(τġ−v) + scale·f`, moving goal, τ, spatial scaling | eq. 1, 2 |
//! | [`periodic`] | [`PeriodicDmp`]: the wiping pattern; amplitude, frequency, anchor while running | eq. 1, Sec. V |
//! | [`orientation`] | [`QuaternionDmp`] on SO(3); [`OrientationRelationshipDmp`] `q_F = q_L ∗ q_rel` | Sec. III-B |
//! | [`ccdmp`] | [`CcDmp`] follower in the leader frame + [`transport`]; [`VirtualLeader`] | eq. 3, 4, Sec. III-B |
//! | [`coupling`] | [`KernelCoupling`] `C(u) = ΣΦθ/ΣΦ` | eq. 5 |
//! | [`lwpr`] | [`Lwpr`]: incremental LWPR (Vijayakumar et al. 2005) to learn C(u) | Sec. IV-B |
//! | [`force`] | [`ForceController`] eq. 6, [`ForceInterpolator`] for Ḟ over contact positions | eq. 6, Sec. V-C |
//! | [`demonstration`] | timestamped demonstrations (CSV `t,x,y,z`), non-uniform derivatives | learning |
//! | [`integrator`] | semi-implicit Euler / RK4, allocation-free, phase inside the state | — |
//!
//! Conventions: SI units (m, s, rad, N); the scaled velocity v = τ ẏ of eq. 1; every primitive
//! keeps its phase inside the integrated state; step functions never allocate (buffers are
//! preallocated at construction). The coupling enters each primitive so that, as eq. 4 requires,
//! a change of execution speed does not change what a value of C does: `scale_C·C` is added to
//! the scaled-velocity equation `τ v̇`, so a constant C settles at the offset `scale_C·C/K`
//! from the attractor whatever τ is (derived in [`ccdmp`]), with C given in the leader (e.g.
//! surface) frame.
//!
//! A wiping system assembles these as: a [`PeriodicDmp`] learned from a demonstration
//! ([`Demonstration::from_csv_path`]) running in the surface frame inside a [`CcDmp`] whose
//! leader is the surface (through a [`VirtualLeader`] when the surface pose is perceived); the
//! coupling along the surface normal is `C = LWPR(u) + controller correction` with u the local
//! 2-D contact position, the [`ForceController`] (eq. 6) refining it from the measured force
//! and the LWPR model learning the refined values after each pass.
#![warn(missing_docs)]
// Index loops mirror the component-wise equations (and keep the step functions allocation-free
// over several parallel buffers); iterator rewrites would obscure them.
#![allow(clippy::needless_range_loop)]

pub mod canonical;
pub mod ccdmp;
pub mod coupling;
pub mod demonstration;
pub mod discrete;
pub mod force;
pub mod integrator;
pub mod leader;
pub mod lwpr;
pub mod orientation;
pub mod periodic;

pub use canonical::{DecayingPhase, GaussianBasis, PhaseOscillator, VonMisesBasis};
pub use ccdmp::{
    transport, CcDmp, LeaderState, LocalPrimitive, PointKinematics, TwoLayerCcDmp, VirtualLeader,
    VirtualLeaderConfig,
};
pub use coupling::KernelCoupling;
pub use demonstration::{Demonstration, DemonstrationError, OrientationDemonstration};
pub use discrete::{DiscreteDmp, DiscreteDmpConfig, SpatialScaling, SpringDamper};
pub use force::{ForceController, ForceInterpolator, ForceRateEstimator};
pub use integrator::{Integrator, IntegratorWorkspace};
pub use leader::{DemonstratedLeader, PoseDmp};
pub use lwpr::{InconsistentModel, Lwpr, LwprConfig, LwprIoError, ReceptiveField};
pub use orientation::{OrientationRelationshipDmp, QuaternionDmp, QuaternionDmpConfig};
pub use periodic::{PeriodicDmp, PeriodicDmpConfig};
