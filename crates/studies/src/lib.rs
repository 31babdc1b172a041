//! The studies: many episodes, planned, run and judged. Each runs its cells through the
//! harness (`harness::run_loaded_and_write_to`) and writes its own artefacts.
//!
//! - [`sweep`]: sweep specs, cells, sharding and merge;
//! - [`regress`]: the regression gate and its sensitivity probe; [`compare_gains`]: gains
//!   against plane inclinations;
//! - [`report`] and [`report_text`]: every method on every case over seeds, the transfer,
//!   ideal and stress stages, and the paper's claims with verdicts paired by seed
//!   (`report.md`); [`stats`]: bootstrap intervals and the paired verdict;
//! - [`tune`]: every method tuned by the one protocol on the tuning set;
//! - [`robustness`], [`convergence`]: the robustness grid and the learning curve;
//! - [`bandwidth`]: each method's force loop against an unknown sine and step of the surface;
//!   [`crossover`]: where the learned coupling starts to win, across the relief's frequency;
//! - [`perf`]: the speed study (`cargo xtask bench`);
//! - [`error`]: [`StudyError`], each naming the file (and the field) it is about.
//!
//! Every study runs on one skeleton ([`study`]: claim the folder, run the sweeps in it,
//! write the artefacts), so each module holds only its own logic.
//!
//! Owns: plans over many cells and their tables. May import `harness`, `scenario` and the
//! crates below them; never the CLI (`bench`): Cargo refuses the arrow.

pub mod bandwidth;
pub mod compare_gains;
pub mod convergence;
pub mod crossover;
pub mod error;
pub mod perf;
pub mod perf_cell;
pub mod perf_own;
pub mod regress;
pub mod report;
pub mod report_handover;
pub mod report_outside;
pub mod report_text;
pub mod report_two_arm;
pub mod robustness;
pub mod stats;
pub mod study;
pub mod sweep;
pub mod tune;
pub mod tune_handover;
mod tuning_files;

pub use error::StudyError;
