//! `bench tune METHOD` (`cargo xtask tune [METHOD]`): one tuning protocol for every wiping
//! method, the paper's included.
//!
//! - **Parameters**: the method's [`Method::tunables`], with the ranges declared there.
//! - **Tuning set**: the scenarios of `scenarios/tuning/` (a perceived 20 degree plane,
//!   unknown 5 and 15 degree inclines, a wide hill, a wider cylinder, a plane translating
//!   and one rotating at other amplitudes and frequencies), each in the worlds the report
//!   judges in: `[randomize] preset = "standard"` (occlusions, calibration error, pad
//!   stiffness, friction, masses, a phase per execution), in the class's
//!   [`TaskClass::worlds`] (seeds [`WORLD_SEEDS`], which no report or gate cell uses; under
//!   protocol 3 the second at the preset's [`stiff_corner`], under protocol 4 a third at
//!   its [`heavy_corner`], so that a gain which limit-cycles anywhere in the range it is
//!   judged over scores as a stop). No report
//!   table and no gate cell uses the scenes (`tests/tuning.rs` fails if one does).
//! - **Objective** (N, lower is better): the mean over the set of
//!   `(converged_rmse + learned_first_period_rmse) / 2`; a run that stopped early, could
//!   not run or limit-cycled (converged above [`LIMIT_CYCLE_N`]) scores [`PENALTY_N`] or
//!   the worst completed run of its scene in the round, whichever is larger, in each.
//! - **Search**: seeded random search in [`ROUND`]-evaluation rounds, [`BUDGET`] evaluations
//!   in all unless a range is widened. The first round samples the ranges uniformly (in the
//!   logarithm for a log-scaled parameter), its first candidate the defaults (under protocol
//!   4 its second the class's committed choice, each range widened to hold it); each later
//!   round perturbs the best so far (Gaussian, standard deviation [`STEP`] of each range).
//!   Before a later round, a parameter whose best value lies in the outer [`EDGE`] of its
//!   range has that side widened (a log range by a factor 4, a linear one by half its
//!   width, within the field's limits); when the budget is spent and a range was widened in
//!   the last round's check, one more round runs, at most [`MAX_ROUNDS`] in all. A value
//!   still at an edge it cannot widen is listed as such.
//! - **Result**: `scenarios/tuned/METHOD.toml`, which the report applies to every cell of
//!   the method; the run's evaluations in `OUT/evaluations.csv` and `OUT/tuning.md`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use controllers::wiping::{Method, Scale, Tunable};
use scenario::rng::Rng;
use serde::{Deserialize, Serialize};

use crate::stats::significant;
use crate::sweep::{self, Cell, CellStatus, Plan, StudyError, Table};
use scenario::{self, Override};

/// The tuning protocol's version, recorded in every tuned file. A tuning of an earlier
/// protocol is kept in the repository for the record but never applied (the report runs
/// such a method at its defaults and says so; `--tuned` refuses it):
/// - 1: the tuning set in the nominal world with ideal-free realistic sensing but no
///   `[randomize]` (no occlusions, nominal pad stiffness, lockstep phases), a stop scoring
///   5 N, `update_D` and the virtual leader's time constant not tuned.
/// - 2: each scene in the [`WORLD_SEEDS`] of the standard `[randomize]` preset, a stop or
///   a limit cycle scoring no better than the worst completed run of its scene, `update_D`
///   tuned for every LWPR method and the leader's time constant for every CC-DMP method.
/// - 3: as 2, the second world seed at the preset's [`stiff_corner`] (the stiffest pad,
///   the least friction, the lightest tool, the least joint damping and friction): protocol
///   2's two drawn worlds missed the corner where three methods' tuned gains limit-cycled
///   in a judged world (the report of 2026-12-24, world 10).
/// - 4: as 3, the first round's second candidate the class's present choice (its committed
///   file, whatever the protocol it was tuned under), each range widened to hold it, so a
///   retune never ends worse, by its own objective, than the choice it replaces
///   ([`Tuned::warm_start`]): protocol 3's search on the two-arm set chose worse gains
///   than protocol 2's for three methods, which lay above its starting range of `k_c`;
///   and a third world seed at the preset's [`heavy_corner`] (the heaviest tool, the least
///   joint damping and friction), where the warm-started search's first choices for two
///   methods limit-cycled at 63 Hz in a judged world (world 9, its tool 8 % heavier)
///   (docs/methods-and-report.md, "The two-arm class: protocol 3 measured, 4 applied").
///
/// Each class has its own ([`TaskClass::protocol`]): a class is moved to a new protocol
/// when it is tuned again under it.
pub const PROTOCOL: u32 = 4;

/// A world a tuning scene runs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TuningWorld {
    /// The sensing seed and the world drawn from the standard preset.
    pub seed: u64,
    /// The corner of the preset's ranges it is pinned at, if any.
    pub corner: Option<Corner>,
}

/// A corner of the standard preset's ranges that a tuning world is pinned at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    /// [`stiff_corner`] (protocol 3 on).
    Stiff,
    /// [`heavy_corner`] (protocol 4 on).
    Heavy,
}

impl Corner {
    /// Its pins, as `randomize.FIELD = [end, end]` overrides.
    pub fn overrides(self) -> Vec<Override> {
        match self {
            Corner::Stiff => stiff_corner(),
            Corner::Heavy => heavy_corner(),
        }
    }
}

/// `randomize.FIELD = [end, end]`: the standard preset's range of `field` pinned at its high
/// or low end.
fn pin(field: &str, range: Option<[f64; 2]>, high: bool) -> Override {
    let [lo, hi] = range.expect("the standard preset sets every range of a corner");
    let end = if high { hi } else { lo };
    (
        format!("randomize.{field}"),
        toml::Value::Array(vec![toml::Value::Float(end), toml::Value::Float(end)]),
    )
}

/// The corner of the standard preset's ranges where a force loop has the most gain against
/// the least damping: the stiffest pad (the contact's stiffness is the loop's gain), the
/// least friction (the pad's sliding friction damps its bounce), the lightest tool (the
/// least inertia behind the pad), the least joint damping and joint friction. Each range
/// pinned at that end as `randomize.FIELD = [end, end]`; every other range is drawn.
pub fn stiff_corner() -> Vec<Override> {
    let standard = scenario::randomize::RandomizeConfig::standard();
    vec![
        pin("pad_stiffness_scale", standard.pad_stiffness_scale, true),
        pin("friction", standard.friction, false),
        pin("tool_mass_scale", standard.tool_mass_scale, false),
        pin("joint_damping_scale", standard.joint_damping_scale, false),
        pin("joint_coulomb_scale", standard.joint_coulomb_scale, false),
    ]
}

/// The other bad corner for a high-gain force loop: the heaviest tool (the tool's resonance
/// on the pad lowest, toward the loop's crossover) with the least joint damping and joint
/// friction; every other range drawn. Protocol 4's draft retune of the two-arm class found
/// gains stable at [`stiff_corner`] that limit-cycle at 63 Hz with the tool 8 % heavier
/// (the report's world 9).
pub fn heavy_corner() -> Vec<Override> {
    let standard = scenario::randomize::RandomizeConfig::standard();
    vec![
        pin("tool_mass_scale", standard.tool_mass_scale, true),
        pin("joint_damping_scale", standard.joint_damping_scale, false),
        pin("joint_coulomb_scale", standard.joint_coulomb_scale, false),
    ]
}

/// Evaluations per method (before any widening).
pub const BUDGET: usize = 40;
/// Evaluations per round.
pub const ROUND: usize = 20;
/// The most rounds, widenings included.
pub const MAX_ROUNDS: usize = 4;
/// The search's seed.
pub const SEED: u64 = 20;
/// The outer share of a range counted as its edge.
pub const EDGE: f64 = 0.05;
/// The perturbation of the later rounds (share of each range, one standard deviation).
pub const STEP: f64 = 0.15;
/// The score of a metric whose run stopped early or could not run (N): the target force
/// of the tuning set, what losing contact costs.
pub const PENALTY_N: f64 = 5.0;

/// The world seeds a tuning scene runs in (each the sensing seed and the world drawn from
/// the scene's `[randomize]`, the standard preset), the first two before protocol 4
/// ([`TaskClass::worlds`]): worlds no report cell (seeds 1 to the report's seed count, at
/// most 100) and no gate cell (seeds 1 to 8) meets.
pub const WORLD_SEEDS: [u64; 3] = [1001, 1002, 1003];

/// A class of tasks, each tuned by the protocol on a tuning set of its own: a method's
/// tuned configuration for one class is never applied to the other (a choice made on the
/// one-arm tuning set is not made in the conditions the two-arm task is judged in).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskClass {
    /// The one-arm wiping scenarios (the rig moves the surface).
    OneArm,
    /// The two-arm task (`[holder]`: a second arm holds and moves the board).
    TwoArm,
}

impl TaskClass {
    /// Both classes.
    pub const ALL: [TaskClass; 2] = [TaskClass::OneArm, TaskClass::TwoArm];

    /// The class's name on the command line (`bench tune --task NAME`).
    pub fn name(self) -> &'static str {
        match self {
            TaskClass::OneArm => "one-arm",
            TaskClass::TwoArm => "two-arm",
        }
    }

    /// The protocol its present tunings are of: the two-arm class [`PROTOCOL`]; the one-arm
    /// class 3 (tuned before protocol 4, not yet again). The two-arm class went from 2 to 4:
    /// its retune under protocol 3 missed better gains of three methods that protocol 2
    /// had reached, by protocol 3's own objective, and was not applied.
    pub fn protocol(self) -> u32 {
        match self {
            TaskClass::OneArm => 3,
            TaskClass::TwoArm => PROTOCOL,
        }
    }

    /// The worlds each of its tuning scenes runs in, under its [`TaskClass::protocol`].
    /// Protocol 2: the first two [`WORLD_SEEDS`] drawn; 3: the second at the
    /// [`stiff_corner`]; 4: and the third at the [`heavy_corner`].
    pub fn worlds(self) -> Vec<TuningWorld> {
        let [a, b, c] = WORLD_SEEDS;
        let p = self.protocol();
        let mut worlds = vec![
            TuningWorld {
                seed: a,
                corner: None,
            },
            TuningWorld {
                seed: b,
                corner: (p >= 3).then_some(Corner::Stiff),
            },
        ];
        if p >= 4 {
            worlds.push(TuningWorld {
                seed: c,
                corner: Some(Corner::Heavy),
            });
        }
        worlds
    }

    /// The seeds of its worlds at `corner`.
    pub fn seeds_at(self, corner: Corner) -> Vec<u64> {
        self.worlds()
            .iter()
            .filter(|w| w.corner == Some(corner))
            .map(|w| w.seed)
            .collect()
    }

    /// The seeds of its worlds at the [`stiff_corner`].
    pub fn corner_seeds(self) -> Vec<u64> {
        self.seeds_at(Corner::Stiff)
    }

    /// Its tuning set's folder, relative to the project's root.
    pub fn tuning_dir(self) -> PathBuf {
        match self {
            TaskClass::OneArm => Path::new("scenarios").join("tuning"),
            TaskClass::TwoArm => Path::new("scenarios").join("tuning_two_arm"),
        }
    }

    /// Its tuned files' folder, relative to the project's root.
    pub fn tuned_dir(self) -> PathBuf {
        match self {
            TaskClass::OneArm => Path::new("scenarios").join("tuned"),
            TaskClass::TwoArm => Path::new("scenarios").join("tuned").join("two_arm"),
        }
    }

    /// The class of the scenario `file` (read, not run).
    pub fn of_file(file: &Path) -> Result<TaskClass, StudyError> {
        let ls = scenario::load(file).map_err(|e| StudyError::io(file, e))?;
        Ok(if ls.scenario.holder.is_some() {
            TaskClass::TwoArm
        } else {
            TaskClass::OneArm
        })
    }
}

/// The one-arm tuning set: `scenarios/tuning/*.toml`, sorted.
pub fn tuning_scenarios() -> Result<Vec<(String, PathBuf)>, StudyError> {
    tuning_scenarios_of(TaskClass::OneArm)
}

/// The tuning set of `class` ([`TaskClass::tuning_dir`]`/*.toml`), sorted.
pub fn tuning_scenarios_of(class: TaskClass) -> Result<Vec<(String, PathBuf)>, StudyError> {
    crate::study::scenarios_in(&scenario::project_root().join(class.tuning_dir()))
}

/// Where a method's tuned configuration is kept, relative to the project's root
/// (`scenarios/tuned/METHOD.toml`: what a run's `config.toml` names).
pub fn tuned_path(method: Method) -> PathBuf {
    tuned_path_of(method, TaskClass::OneArm)
}

/// The same for the class `class` (the two-arm task's: `scenarios/tuned/two_arm/`).
pub fn tuned_path_of(method: Method, class: TaskClass) -> PathBuf {
    class.tuned_dir().join(format!("{method}.toml"))
}

/// Where a method's tuned configuration is kept ([`tuned_path`] under the project's root).
pub fn tuned_file(method: Method) -> PathBuf {
    tuned_file_of(method, TaskClass::OneArm)
}

/// [`tuned_path_of`] under the project's root.
pub fn tuned_file_of(method: Method, class: TaskClass) -> PathBuf {
    scenario::project_root().join(tuned_path_of(method, class))
}

/// A method's tuned configuration and how it was found (`scenarios/tuned/METHOD.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tuned {
    /// The method.
    pub method: String,
    /// The protocol it was tuned under ([`PROTOCOL`]; 1 where a file predates the field).
    #[serde(default = "first_protocol")]
    pub protocol: u32,
    /// The objective of the chosen values on the tuning set (N).
    pub objective_n: f64,
    /// The objective of the defaults (N).
    pub default_objective_n: f64,
    /// Evaluations spent.
    pub evaluations: usize,
    /// The search's seed.
    pub seed: u64,
    /// The tuning set's scenarios.
    pub tuning_set: Vec<String>,
    /// The world seeds each scene of the set ran in (its class's [`TaskClass::worlds`]).
    #[serde(default)]
    pub world_seeds: Vec<u64>,
    /// Those of them run at the preset's [`stiff_corner`] (protocol 3 on).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub corner_seeds: Vec<u64>,
    /// Those of them run at the preset's [`heavy_corner`] (protocol 4).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub heavy_corner_seeds: Vec<u64>,
    /// Fields whose chosen value sits at an edge of its final range: at a limit it cannot
    /// cross, or where the rounds ran out.
    pub at_edge: Vec<String>,
    /// The final range of every tuned field: [lowest, highest].
    pub ranges: BTreeMap<String, [f64; 2]>,
    /// The chosen values, as `[wiping]` fields.
    pub wiping: toml::Table,
    /// The choice the search started from beside the defaults (protocol 4: the class's
    /// committed values before this tuning, as `[wiping]` fields), if there was one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start: Option<toml::Table>,
    /// Its objective on the tuning set in this tuning's worlds (N): the chosen objective is
    /// never above it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start_objective_n: Option<f64>,
}

fn first_protocol() -> u32 {
    1
}

impl Tuned {
    /// The chosen values as overrides (`wiping.FIELD`).
    pub fn overrides(&self) -> Vec<Override> {
        self.wiping
            .iter()
            .map(|(k, v)| (format!("wiping.{k}"), v.clone()))
            .collect()
    }
}

/// Reads `method`'s tuned configuration, if it has been tuned under its class's present
/// protocol ([`TaskClass::protocol`]; a tuning of an earlier protocol is never applied).
pub fn load_tuned(method: Method) -> Result<Option<Tuned>, StudyError> {
    load_tuned_of(method, TaskClass::OneArm)
}

/// [`load_tuned`] for the class `class`.
pub fn load_tuned_of(method: Method, class: TaskClass) -> Result<Option<Tuned>, StudyError> {
    Ok(load_tuned_file_of(method, class)?.filter(|t| t.protocol == class.protocol()))
}

/// Reads `method`'s tuned file whatever its protocol, if there is one.
pub fn load_tuned_file(method: Method) -> Result<Option<Tuned>, StudyError> {
    load_tuned_file_of(method, TaskClass::OneArm)
}

/// [`load_tuned_file`] for the class `class`.
pub fn load_tuned_file_of(method: Method, class: TaskClass) -> Result<Option<Tuned>, StudyError> {
    let path = tuned_file_of(method, class);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(StudyError::io(&path, e)),
    };
    let tuned: Tuned = toml::from_str(&text).map_err(|e| StudyError::io(&path, e))?;
    if tuned.method != method.name() {
        return Err(StudyError::io(
            &path,
            format!("holds the tuning of `{}`, not of `{method}`", tuned.method),
        ));
    }
    Ok(Some(tuned))
}

/// Why a tuned configuration cannot be applied to a scenario (the CLI's `--tuned`).
#[derive(Debug, thiserror::Error)]
pub enum TunedError {
    /// The scenario is neither a wiping nor a hand-over one.
    #[error("{}: --tuned applies to a wiping or a hand-over scenario; this one presses", file.display())]
    Press {
        /// The scenario file.
        file: PathBuf,
    },
    /// The scenario's method has no tuned configuration yet.
    #[error("{}: no tuning of `{method}` yet; run `cargo xtask tune {method}`", file.display())]
    NotTuned {
        /// The tuned configuration's file (missing).
        file: PathBuf,
        /// The scenario's method.
        method: Method,
    },
    /// The hand-over method has no tuned settings yet.
    #[error("{}: no tuning of the hand-over method `{method}` yet; run `cargo xtask tune --task handover {method}`", file.display())]
    HandoverNotTuned {
        /// The tuned settings' file (missing).
        file: PathBuf,
        /// The scenario's hand-over method.
        method: &'static str,
    },
    /// The method's tuning is of an earlier protocol.
    #[error("{}: the tuning of `{method}` is of protocol {protocol}, before the present {present}, and is not applied; run `cargo xtask tune {method}`", file.display())]
    Stale {
        /// The tuned configuration's file.
        file: PathBuf,
        /// The scenario's method.
        method: Method,
        /// Its protocol.
        protocol: u32,
        /// The protocol of its class.
        present: u32,
    },
    /// The scenario could not be loaded with its overrides.
    #[error(transparent)]
    Scenario(#[from] scenario::Error),
    /// The tuned file could not be read.
    #[error(transparent)]
    Study(#[from] StudyError),
}

/// The overrides that run `file` at its method's tuned configuration (a wiping method's for
/// its task class, a hand-over method's: `crate::tune_handover`), then `set` (so `set`
/// wins where both set a field), and the record of which fields the tuned values set (those
/// `set` does not set again): what `--tuned` applies.
pub fn with_tuned(
    file: &Path,
    set: &[Override],
) -> Result<(Vec<Override>, scenario::TunedRecord), TunedError> {
    let ls = scenario::load_with_overrides(file, set)?;
    if let Some(h) = ls.scenario.task().handover() {
        let m = h.method;
        let tuned = crate::tune_handover::tuned_overrides(m)?;
        if tuned.is_empty() {
            return Err(TunedError::HandoverNotTuned {
                file: scenario::project_root().join(crate::tune_handover::tuned_path(m)),
                method: m.name(),
            });
        }
        return with_record(
            under_file(&tuned, file)?,
            crate::tune_handover::tuned_path(m),
            set,
        );
    }
    let Some(w) = ls.scenario.wiping() else {
        return Err(TunedError::Press {
            file: file.to_path_buf(),
        });
    };
    let class = if ls.scenario.holder.is_some() {
        TaskClass::TwoArm
    } else {
        TaskClass::OneArm
    };
    let tuned = match load_tuned_file_of(w.method, class)? {
        None => {
            return Err(TunedError::NotTuned {
                file: tuned_file_of(w.method, class),
                method: w.method,
            })
        }
        Some(t) if t.protocol != class.protocol() => {
            return Err(TunedError::Stale {
                file: tuned_file_of(w.method, class),
                method: w.method,
                protocol: t.protocol,
                present: class.protocol(),
            })
        }
        Some(t) => t,
    };
    with_record(
        under_file(&tuned.overrides(), file)?,
        tuned_path_of(w.method, class),
        set,
    )
}

/// The tuned overrides `tuned` (from the file `path`, relative to the project's root), then
/// `set`, and the record of the fields the tuned values set and `set` does not.
fn with_record(
    mut tuned: Vec<Override>,
    path: PathBuf,
    set: &[Override],
) -> Result<(Vec<Override>, scenario::TunedRecord), TunedError> {
    let record = scenario::TunedRecord {
        file: path,
        fields: tuned
            .iter()
            .map(|(p, _)| p.clone())
            .filter(|p| set.iter().all(|(q, _)| q != p))
            .collect(),
    };
    tuned.extend(set.iter().cloned());
    Ok((tuned, record))
}

/// The tuned overrides of `tuned` that the scenario `file` does not set itself: the tuned
/// configuration replaces the defaults, not what a scenario states about its task (the
/// stiff brush's own `k_c`, a tool the robot knows).
pub fn under_file(tuned: &[Override], file: &Path) -> Result<Vec<Override>, StudyError> {
    let text = std::fs::read_to_string(file).map_err(|e| StudyError::io(file, e))?;
    let doc: toml::Table = toml::from_str(&text).map_err(|e| StudyError::io(file, e))?;
    let sets = |key: &str| {
        let mut parts = key.split('.');
        let (Some(table), Some(field)) = (parts.next(), parts.next()) else {
            return false;
        };
        doc.get(table)
            .and_then(|t| t.as_table())
            .is_some_and(|t| t.contains_key(field))
    };
    Ok(tuned.iter().filter(|(k, _)| !sets(k)).cloned().collect())
}

/// `method`'s tuned values as overrides (none when it has not been tuned).
pub fn tuned_overrides(method: Method) -> Result<Vec<Override>, StudyError> {
    tuned_overrides_of(method, TaskClass::OneArm)
}

/// [`tuned_overrides`] for the class `class`.
pub fn tuned_overrides_of(method: Method, class: TaskClass) -> Result<Vec<Override>, StudyError> {
    Ok(load_tuned_of(method, class)?
        .map(|t| t.overrides())
        .unwrap_or_default())
}

/// Every method's tuned overrides, in [`Method::ALL`]'s order (none for a method without a
/// tuning of this protocol).
pub fn every_tuned_overrides() -> Result<Vec<(Method, Vec<Override>)>, StudyError> {
    every_tuned_overrides_of(TaskClass::OneArm)
}

/// [`every_tuned_overrides`] for the class `class`.
pub fn every_tuned_overrides_of(
    class: TaskClass,
) -> Result<Vec<(Method, Vec<Override>)>, StudyError> {
    Method::ALL
        .iter()
        .map(|&m| Ok((m, tuned_overrides_of(m, class)?)))
        .collect()
}

/// One parameter's current range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The declaration.
    pub tunable: Tunable,
    /// The current range.
    pub range: (f64, f64),
    /// How far the range may widen: the field's bound in its task's `BOUNDS` (the one
    /// source of every range), no lower than the declaration's floor.
    pub limits: (f64, f64),
}

/// How far `tunable`'s range may widen: its `[wiping]` field's bound
/// (`scenario::task::wiping::BOUNDS`), raised to its floor; a switch is (0, 1). `None`: the
/// task declares no bound for the field.
pub fn limits(tunable: &Tunable) -> Option<(f64, f64)> {
    if tunable.scale == Scale::Bool {
        return Some((0.0, 1.0));
    }
    let field = format!("wiping.{}", tunable.field);
    let bound = scenario::task::wiping::BOUNDS
        .iter()
        .find(|b| b.field == field)?;
    let lo = tunable
        .floor
        .map_or(bound.range.lo, |f| f.max(bound.range.lo));
    Some((lo, bound.range.hi))
}

impl Axis {
    fn new(tunable: Tunable) -> Axis {
        Axis {
            tunable,
            range: tunable.range,
            limits: limits(&tunable).unwrap_or(tunable.range),
        }
    }

    /// The value at `u` in [0, 1] of the range, to three significant digits (what a
    /// person would write in a scenario file).
    pub fn value(&self, u: f64) -> f64 {
        let (lo, hi) = self.range;
        let u = u.clamp(0.0, 1.0);
        let v = match self.tunable.scale {
            Scale::Linear => lo + u * (hi - lo),
            Scale::Integer => return (lo + u * (hi - lo)).round(),
            Scale::Bool => return if u >= 0.5 { 1.0 } else { 0.0 },
            Scale::Log => (lo.ln() + u * (hi.ln() - lo.ln())).exp(),
        };
        significant(v, 3).clamp(lo, hi)
    }

    /// Where `v` lies in the range (0 at its low end, 1 at its high end).
    pub fn unit(&self, v: f64) -> f64 {
        let (lo, hi) = self.range;
        match self.tunable.scale {
            Scale::Linear | Scale::Integer | Scale::Bool => (v - lo) / (hi - lo),
            Scale::Log => (v.ln() - lo.ln()) / (hi.ln() - lo.ln()),
        }
    }

    /// Widens the side of the range that `v` sits at the edge of, within the field's
    /// limits. Returns (at an edge, widened); a switch has no edge.
    pub fn widen_at(&mut self, v: f64) -> (bool, bool) {
        if self.tunable.scale == Scale::Bool {
            return (false, false);
        }
        let u = self.unit(v);
        let (lo, hi) = self.range;
        let (min, max) = self.limits;
        let log = self.tunable.scale == Scale::Log;
        let half = 0.5 * (hi - lo);
        if u <= EDGE {
            let new = if log { lo / 4.0 } else { lo - half };
            let new = new.max(min);
            self.range.0 = new;
            (true, new < lo)
        } else if u >= 1.0 - EDGE {
            let new = if log { hi * 4.0 } else { hi + half };
            let new = new.min(max);
            self.range.1 = new;
            (true, new > hi)
        } else {
            (false, false)
        }
    }

    /// `v` within the field's limits, the range widened to hold it (protocol 4's warm
    /// start: a choice from a range that an earlier tuning widened).
    pub fn hold(&mut self, v: f64) -> f64 {
        let v = v.clamp(self.limits.0, self.limits.1);
        self.range = (self.range.0.min(v), self.range.1.max(v));
        v
    }

    /// The value as a TOML override (an integer field gets an integer).
    fn toml(&self, v: f64) -> toml::Value {
        match self.tunable.scale {
            Scale::Integer => toml::Value::Integer(v.round() as i64),
            Scale::Bool => toml::Value::Boolean(v >= 0.5),
            _ => toml::Value::Float(v),
        }
    }
}

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// `rROUND-cK`.
    pub candidate: String,
    /// The round (0-based).
    pub round: usize,
    /// The values, in the order of the method's tunables, `;`-separated `field=value`.
    pub values: String,
    /// The objective (N).
    pub objective_n: f64,
    /// Runs of the tuning set that stopped early or could not run.
    pub stopped: usize,
}

/// What a tuning did.
#[derive(Debug, Clone)]
pub struct TuningRun {
    /// The result, as written to `scenarios/tuned/METHOD.toml`.
    pub tuned: Tuned,
    /// `tuning.md`.
    pub markdown: String,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// The defaults of `method`'s tunables, as the first tuning scenario resolves them.
fn defaults(
    method: Method,
    axes: &[Axis],
    first: &Path,
    base: &[Override],
) -> Result<Vec<f64>, StudyError> {
    let mut overrides = base.to_vec();
    overrides.push(method_override(method));
    let ls = scenario::load_with_overrides(first, &overrides)?;
    let w = ls
        .scenario
        .wiping()
        .ok_or_else(|| StudyError::io(first, "a tuning scenario must be a wiping scenario"))?;
    // Resolved: a field that defaults to its method's choice (`lwpr_update_d`) is written.
    let table = toml::Value::try_from(w.resolved()).map_err(|e| StudyError::io(first, e))?;
    axes.iter()
        .map(|a| {
            let f = a.tunable.field;
            table
                .get(f)
                .and_then(field_value)
                .ok_or_else(|| StudyError::io(first, format!("no numeric field `wiping.{f}`")))
        })
        .collect()
}

/// A tunable's value as a number: a float, an integer, or a switch as 0 or 1.
pub fn field_value(v: &toml::Value) -> Option<f64> {
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .or_else(|| v.as_bool().map(f64::from))
}

fn method_override(method: Method) -> Override {
    (
        "wiping.method".into(),
        toml::Value::String(method.name().into()),
    )
}

/// The round's cells: every candidate on every scenario of the set, in each of the
/// class's [`TaskClass::worlds`].
fn round_plan(tuner: &Tuner<'_>, round: usize, candidates: &[Vec<f64>], axes: &[Axis]) -> Plan {
    let (method, class, scenes, base) = (tuner.method, tuner.class, &tuner.scenes, tuner.base);
    let mut cells = Vec::new();
    for (k, values) in candidates.iter().enumerate() {
        let candidate = format!("r{round}-c{k:02}");
        for ((name, file), world) in scenes
            .iter()
            .flat_map(|s| class.worlds().into_iter().map(move |w| (s, w)))
        {
            let seed = world.seed;
            let mut overrides = base.to_vec();
            overrides.push(method_override(method));
            overrides.push(("sensing.seed".into(), toml::Value::Integer(seed as i64)));
            if let Some(corner) = world.corner {
                overrides.extend(corner.overrides());
            }
            let mut params = vec![
                ("candidate".to_string(), candidate.clone()),
                ("case".to_string(), name.clone()),
                ("seed".to_string(), seed.to_string()),
            ];
            for (a, &v) in axes.iter().zip(values) {
                overrides.push((format!("wiping.{}", a.tunable.field), a.toml(v)));
                params.push((a.tunable.field.to_string(), format!("{v}")));
            }
            cells.push(Cell {
                index: cells.len(),
                id: format!("{candidate}__{name}__s{seed}"),
                scenario: name.clone(),
                file: file.clone(),
                params,
                overrides,
            });
        }
    }
    let mut param_columns = vec![
        "candidate".to_string(),
        "case".to_string(),
        "seed".to_string(),
    ];
    param_columns.extend(axes.iter().map(|a| a.tunable.field.to_string()));
    Plan {
        name: format!("tune-{method}-round-{round}"),
        description: format!("tuning of {method}, round {round}"),
        param_columns,
        cells,
        shard_by: None,
    }
}

/// A completed run whose converged RMSE is above this (N, a fifth of the tuning set's 5 N
/// target; the defaults of every feedback method converge within 0.2 N on every scene)
/// limit-cycled or lost the surface: the objective scores it as a stop.
pub const LIMIT_CYCLE_N: f64 = 1.0;

/// `column` of row `r` where the run completed without limit-cycling.
fn completed(t: &Table, r: usize, column: &str) -> Option<f64> {
    let number = |c: &str| {
        t.get(r, c)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite())
    };
    let cycled = number("converged_rmse").is_none_or(|v| v > LIMIT_CYCLE_N);
    (t.status(r) == CellStatus::Ok && !cycled)
        .then(|| number(column))
        .flatten()
}

/// A metric of row `r` for the objective: where the run stopped, failed or limit-cycled,
/// the penalty or the worst completed run of its case in the table (`worst`), whichever is
/// larger, so that stopping never scores better than finishing.
fn scored(t: &Table, r: usize, column: &str, worst: &BTreeMap<(String, String), f64>) -> f64 {
    completed(t, r, column).unwrap_or_else(|| {
        let case = t.get(r, "case").unwrap_or("").to_string();
        let w = worst.get(&(case, column.to_string())).copied();
        PENALTY_N.max(w.unwrap_or(PENALTY_N))
    })
}

/// The worst completed figure of each (case, column) of the objective in `t`.
fn worst_completed(t: &Table) -> BTreeMap<(String, String), f64> {
    let mut worst = BTreeMap::new();
    for r in 0..t.rows.len() {
        for column in OBJECTIVE {
            if let Some(v) = completed(t, r, column) {
                let case = t.get(r, "case").unwrap_or("").to_string();
                let e = worst
                    .entry((case, column.to_string()))
                    .or_insert(f64::NEG_INFINITY);
                *e = f64::max(*e, v);
            }
        }
    }
    worst
}

/// The two figures the objective averages.
const OBJECTIVE: [&str; 2] = ["converged_rmse", "learned_first_period_rmse"];

/// The objective of each candidate of a round's table over `scenes` scenarios: (objective,
/// runs that stopped, failed or are missing from the table; each scores the penalty).
fn objectives(t: &Table, (candidates, scenes): (usize, usize), round: usize) -> Vec<(f64, usize)> {
    let worst = worst_completed(t);
    (0..candidates)
        .map(|k| {
            let id = format!("r{round}-c{k:02}");
            let rows: Vec<usize> = (0..t.rows.len())
                .filter(|&r| t.get(r, "candidate") == Some(id.as_str()))
                .collect();
            let missing = scenes.saturating_sub(rows.len());
            let n = scenes.max(rows.len()).max(1) as f64;
            let sum: f64 = missing as f64 * PENALTY_N
                + rows
                    .iter()
                    .map(|&r| {
                        0.5 * OBJECTIVE
                            .iter()
                            .map(|c| scored(t, r, c, &worst))
                            .sum::<f64>()
                    })
                    .sum::<f64>();
            let stopped = missing
                + rows
                    .iter()
                    .filter(|&&r| completed(t, r, "converged_rmse").is_none())
                    .count();
            (sum / n, stopped)
        })
        .collect()
}

/// Tunes `method` into `out` (`force`: redo finished cells; `base`: `--set`s applied to
/// every run) and writes `scenarios/tuned/METHOD.toml`.
pub fn run(
    (method, class): (Method, TaskClass),
    out: &Path,
    force: bool,
    jobs: Option<usize>,
    base: &[Override],
) -> Result<TuningRun, StudyError> {
    let tuner = Tuner {
        method,
        class,
        base,
        scenes: tuning_scenarios_of(class)?,
    };
    // The tuner reads its cells' summaries only: no time series, plot or frames.
    let how = crate::study::How {
        timeseries: false,
        ..crate::study::How::forced(force, jobs)
    };
    crate::study::conduct(&tuner, out, &how)
}

/// The tuning of one method as a study: rounds of candidates over the tuning set, each a
/// sweep in `OUT/round-R/`, then the tuned configuration.
struct Tuner<'a> {
    method: Method,
    class: TaskClass,
    base: &'a [Override],
    scenes: Vec<(String, PathBuf)>,
}

impl crate::study::Study for Tuner<'_> {
    type Outcome = TuningRun;
    const KIND: &'static str = "tune";

    fn conduct(
        &self,
        out: &Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<TuningRun, StudyError> {
        self.search(out, sweeps)
    }
}

impl Tuner<'_> {
    /// The seeded random search, widening a range whose best value sits at its edge.
    fn search(
        &self,
        out: &Path,
        sweeps: &mut crate::study::Sweeps,
    ) -> Result<TuningRun, StudyError> {
        let (method, base, scenes) = (self.method, self.base, &self.scenes);
        let first = scenes
            .first()
            .map(|(_, f)| f.clone())
            .ok_or_else(|| StudyError::io(&scenario::project_root(), "no tuning scenarios"))?;
        let mut axes: Vec<Axis> = method.tunables().iter().copied().map(Axis::new).collect();
        let mut starts = vec![defaults(method, &axes, &first, base)?];
        let warm = self.warm_start(&mut axes, &starts[0])?;
        starts.extend(warm.iter().map(|(values, _)| values.clone()));
        let mut warm_objective = None;
        let mut rng = Rng::seeded(SEED);
        let mut evaluations: Vec<Evaluation> = Vec::new();
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut default_objective = f64::NAN;
        for round in 0..MAX_ROUNDS {
            let mut widened = false;
            if let Some((_, b)) = &best {
                for (a, &v) in axes.iter_mut().zip(b) {
                    widened |= a.widen_at(v).1;
                }
            }
            if evaluations.len() >= BUDGET && !widened {
                break;
            }
            let candidates = candidates(&axes, best.as_ref().map(|(_, b)| b), &starts, &mut rng);
            let report = sweeps.run(
                &format!("round-{round}"),
                &round_plan(self, round, &candidates, &axes),
            )?;
            prune_cells(&sweeps.options().out.join("cells"))?;
            for (k, ((objective, stopped), values)) in objectives(
                &report.table,
                (ROUND, scenes.len() * self.class.worlds().len()),
                round,
            )
            .into_iter()
            .zip(&candidates)
            .enumerate()
            {
                match (round, k) {
                    (0, 0) => default_objective = objective,
                    (0, 1) if warm.is_some() => warm_objective = Some(objective),
                    _ => {}
                }
                if best.as_ref().is_none_or(|(o, _)| objective < *o) {
                    best = Some((objective, values.clone()));
                }
                evaluations.push(Evaluation {
                    candidate: format!("r{round}-c{k:02}"),
                    round,
                    values: axes
                        .iter()
                        .zip(values)
                        .map(|(a, v)| format!("{}={v}", a.tunable.field))
                        .collect::<Vec<_>>()
                        .join(";"),
                    objective_n: objective,
                    stopped,
                });
            }
        }
        let best = best.expect("at least one round ran");
        let warm_start = warm.map(|(_, table)| table).zip(warm_objective);
        let tuned = self.tuned(
            &axes,
            best,
            evaluations.len(),
            default_objective,
            warm_start,
        );
        write(out, (method, self.class), tuned, &axes, &evaluations)
    }

    /// The tuned file's record of a finished search: its best `(objective, values)`, the
    /// evaluations it ran, the defaults' objective and the warm start with its objective.
    fn tuned(
        &self,
        axes: &[Axis],
        (objective, values): (f64, Vec<f64>),
        evaluations: usize,
        default_objective: f64,
        warm_start: Option<(toml::Table, f64)>,
    ) -> Tuned {
        // What the budget left at an edge of its (final) range.
        let at_edge = axes
            .iter()
            .zip(&values)
            .filter(|(a, &v)| {
                let u = a.unit(v);
                a.tunable.scale != Scale::Bool && (u <= EDGE || u >= 1.0 - EDGE)
            })
            .map(|(a, _)| a.tunable.field.to_string())
            .collect();
        Tuned {
            method: self.method.name().into(),
            protocol: self.class.protocol(),
            objective_n: objective,
            default_objective_n: default_objective,
            evaluations,
            seed: SEED,
            tuning_set: self.scenes.iter().map(|(n, _)| n.clone()).collect(),
            world_seeds: self.class.worlds().iter().map(|w| w.seed).collect(),
            corner_seeds: self.class.corner_seeds(),
            heavy_corner_seeds: self.class.seeds_at(Corner::Heavy),
            at_edge,
            ranges: axes
                .iter()
                .map(|a| (a.tunable.field.to_string(), [a.range.0, a.range.1]))
                .collect(),
            wiping: axes
                .iter()
                .zip(&values)
                .map(|(a, &v)| (a.tunable.field.to_string(), a.toml(v)))
                .collect(),
            warm_start_objective_n: warm_start.as_ref().map(|(_, o)| *o),
            warm_start: warm_start.map(|(table, _)| table),
        }
    }

    /// Protocol 4's second first-round candidate: the class's committed choice for the
    /// method, tuned under an earlier protocol (a field it lacks at `defaults`' value), each
    /// axis's range widened to hold it within the field's limits. Where the committed file
    /// is already of the present protocol it is this search's own result, so its recorded
    /// warm start is taken again: running the tuning again reproduces the committed file
    /// instead of starting from it. `None` before protocol 4 or where there is no warm
    /// start.
    fn warm_start(
        &self,
        axes: &mut [Axis],
        defaults: &[f64],
    ) -> Result<Option<(Vec<f64>, toml::Table)>, StudyError> {
        if self.class.protocol() < 4 {
            return Ok(None);
        }
        let Some(committed) = load_tuned_file_of(self.method, self.class)? else {
            return Ok(None);
        };
        let start = if committed.protocol == self.class.protocol() {
            committed.warm_start
        } else {
            Some(committed.wiping)
        };
        let Some(start) = start else {
            return Ok(None);
        };
        let values: Vec<f64> = axes
            .iter_mut()
            .zip(defaults)
            .map(|(a, &d)| {
                let v = start.get(a.tunable.field).and_then(field_value);
                a.hold(v.unwrap_or(d))
            })
            .collect();
        let table = axes
            .iter()
            .zip(&values)
            .map(|(a, &v)| (a.tunable.field.to_string(), a.toml(v)))
            .collect();
        Ok(Some((values, table)))
    }
}

/// Keeps of every evaluated cell only what the search and a resumed search read (its
/// `summary.csv`, its inputs and its marker): a method's tuning runs about 300 cells, whose
/// time series would fill about 5 GB.
fn prune_cells(cells: &Path) -> Result<(), StudyError> {
    let keep = [
        "summary.csv",
        sweep::CELL_INPUTS,
        harness::output::folder::MARKER,
    ];
    let dirs = std::fs::read_dir(cells).map_err(|e| StudyError::io(cells, e))?;
    for dir in dirs
        .filter_map(std::result::Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_dir())
    {
        let files = std::fs::read_dir(&dir).map_err(|e| StudyError::io(&dir, e))?;
        for f in files.filter_map(std::result::Result::ok).map(|e| e.path()) {
            let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if f.is_file() && !keep.contains(&name) {
                std::fs::remove_file(&f).map_err(|e| StudyError::io(&f, e))?;
            }
        }
    }
    Ok(())
}

/// A round's candidates: the first round's uniform over the ranges with `starts` first
/// (the defaults, then protocol 4's warm start), a later one's perturbations of the best
/// so far.
fn candidates(
    axes: &[Axis],
    best: Option<&Vec<f64>>,
    starts: &[Vec<f64>],
    rng: &mut Rng,
) -> Vec<Vec<f64>> {
    (0..ROUND)
        .map(|k| match best {
            None if k < starts.len() => starts[k].clone(),
            None => axes.iter().map(|a| a.value(rng.uniform())).collect(),
            Some(b) => axes
                .iter()
                .zip(b)
                .map(|(a, &v)| match a.tunable.scale {
                    Scale::Bool if rng.uniform() < STEP => 1.0 - v,
                    Scale::Bool => v,
                    _ => a.value(a.unit(v) + STEP * rng.normal()),
                })
                .collect(),
        })
        .collect()
}

/// Writes `OUT/evaluations.csv`, `OUT/tuning.md` and `scenarios/tuned/METHOD.toml`.
fn write(
    out: &Path,
    (method, class): (Method, TaskClass),
    tuned: Tuned,
    axes: &[Axis],
    evaluations: &[Evaluation],
) -> Result<TuningRun, StudyError> {
    let markdown = markdown(&tuned, axes, evaluations);
    let (task, dir) = (class.name(), class.tuning_dir());
    let header = format!(
        "# Written by `cargo xtask tune --task {task} {method}` (studies::tune): seeded random\n\
         # search over the tuning set ({}/), objective the mean of the converged and the\n\
         # learned first-period RMSE. The report applies `[wiping]` to every {task} cell of the\n\
         # method.\n",
        dir.display(),
    );
    let file = tuned_file_of(method, class);
    let files = crate::tuning_files::write(out, evaluations, &markdown, (&file, &header, &tuned))?;
    Ok(TuningRun {
        tuned,
        markdown,
        files,
    })
}

/// `tuning.md`: the chosen values with their ranges, and the budget.
fn markdown(t: &Tuned, axes: &[Axis], evaluations: &[Evaluation]) -> String {
    let mut s = format!(
        "# Tuning of `{}`\n\nObjective on the tuning set ({} scenarios): {:.4} N chosen, {:.4} N \
         at the defaults; {} evaluations (seed {}).\n\n",
        t.method,
        t.tuning_set.len(),
        t.objective_n,
        t.default_objective_n,
        evaluations.len(),
        t.seed
    );
    if let (Some(w), Some(o)) = (&t.warm_start, t.warm_start_objective_n) {
        let values: Vec<String> = w.iter().map(|(k, v)| format!("`{k}` {v}")).collect();
        let _ = write!(
            s,
            "Started from the class's committed choice beside the defaults (protocol 4): {}, objective {o:.4} N.\n\n",
            values.join(", ")
        );
    }
    s.push_str("| parameter | starting range | final range | chosen |\n|---|---|---|---|\n");
    for a in axes {
        let f = a.tunable.field;
        let chosen = t
            .wiping
            .get(f)
            .map(std::string::ToString::to_string)
            .unwrap_or_default();
        let edge = if t.at_edge.iter().any(|e| e == f) {
            " (at the edge of its final range)"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "| `{f}` | {} to {} | {} to {} | {chosen}{edge} |",
            a.tunable.range.0, a.tunable.range.1, a.range.0, a.range.1
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(scale: Scale, range: (f64, f64), limits: (f64, f64)) -> Axis {
        Axis {
            limits,
            ..Axis::new(Tunable {
                field: "x",
                range,
                scale,
                floor: None,
            })
        }
    }

    #[test]
    fn unit_and_value_are_inverse() {
        for a in [
            axis(Scale::Log, (1e-3, 1e-1), (1e-6, 1.0)),
            axis(Scale::Linear, (0.0, 2.0), (0.0, 10.0)),
        ] {
            for u in [0.0, 0.3, 1.0] {
                // Three significant digits: within 0.5 % of the value.
                assert!((a.unit(a.value(u)) - u).abs() < 5e-3, "{u}");
            }
        }
        // Log: the middle of 1e-3..1e-1 is 1e-2.
        let a = axis(Scale::Log, (1e-3, 1e-1), (1e-6, 1.0));
        assert!((a.value(0.5) - 1e-2).abs() < 1e-12);
        assert_eq!(significant(0.0123456, 3), 0.0123);
        assert_eq!(significant(123456.0, 3), 123000.0);
    }

    /// A best value at the top edge widens the top (a log range by 4), within the limits;
    /// one inside the range changes nothing; one at a limit is at the edge, not widened.
    #[test]
    fn an_edge_widens_within_the_limits() {
        let mut a = axis(Scale::Log, (1e-3, 1e-1), (1e-6, 0.2));
        assert_eq!(a.widen_at(0.099), (true, true));
        assert_eq!(a.range, (1e-3, 0.2));
        assert_eq!(a.widen_at(0.2), (true, false));
        let mut b = axis(Scale::Linear, (0.0, 2.0), (-5.0, 10.0));
        assert_eq!(b.widen_at(1.0), (false, false));
        assert_eq!(b.widen_at(0.0), (true, true));
        assert_eq!(b.range, (-1.0, 2.0));
    }

    /// Every method's every tunable widens within its task's bound (one source of every
    /// range): the bound exists, the starting range lies inside it, a log-scaled range's
    /// lower limit is above 0, and an open end of the bound is never a limit.
    #[test]
    fn every_tunable_widens_within_its_tasks_bound() {
        for m in Method::ALL {
            for t in m.tunables() {
                let (lo, hi) = limits(t).unwrap_or_else(|| panic!("{m}: {} has no bound", t.field));
                assert!(
                    lo <= t.range.0 && t.range.1 <= hi,
                    "{m} {}: {:?} in {lo}..{hi}",
                    t.field,
                    t.range
                );
                if t.scale == Scale::Log {
                    assert!(lo > 0.0, "{m} {}: a log range reaching {lo}", t.field);
                }
                if t.scale == Scale::Bool {
                    continue;
                }
                let field = format!("wiping.{}", t.field);
                let b = scenario::task::wiping::BOUNDS
                    .iter()
                    .find(|b| b.field == field)
                    .unwrap();
                assert!(
                    !(b.range.lo_open && lo == b.range.lo),
                    "{m} {}: open low end",
                    t.field
                );
                assert!(
                    !(b.range.hi_open && hi == b.range.hi),
                    "{m} {}: open high end",
                    t.field
                );
            }
        }
        // lwpr_init_d widens to the task's 1e5, not a copy of it.
        assert_eq!(limits(&Method::CcdmpLwpr.tunables()[2]), Some((0.1, 1e5)));
    }

    /// The columns of an evaluations table the objective reads.
    const HEADER: [&str; 5] = [
        "candidate",
        "case",
        "status",
        "converged_rmse",
        "learned_first_period_rmse",
    ];

    /// A candidate's objective is the mean over the set of (converged + learned first
    /// period) / 2; a stopped run and a missing one score the penalty.
    #[test]
    fn the_objective_penalises_stopped_and_missing_runs() {
        let row = |c: &str, s: &str, a: &str, b: &str| [c, "x", s, a, b].map(String::from).to_vec();
        let t = Table {
            header: HEADER.map(String::from).to_vec(),
            rows: vec![
                row("r0-c00", "ok", "0.1", "0.3"),
                row("r0-c00", "ok", "0.2", "0.2"),
                row("r0-c01", "ok", "0.1", "0.1"),
                row("r0-c01", "failed", "", ""),
                row("r0-c02", "ok", "0.1", "0.1"),
            ],
        };
        let o = objectives(&t, (3, 2), 0);
        assert!((o[0].0 - 0.2).abs() < 1e-12 && o[0].1 == 0, "{o:?}");
        assert!(
            (o[1].0 - (0.1 + PENALTY_N) / 2.0).abs() < 1e-12 && o[1].1 == 1,
            "{o:?}"
        );
        assert!(
            (o[2].0 - (0.1 + PENALTY_N) / 2.0).abs() < 1e-12 && o[2].1 == 1,
            "{o:?}"
        );
    }

    /// Stopping never scores better than finishing: a stopped run scores the worst
    /// completed figure of its case where that is above the penalty, and a completed run
    /// that limit-cycled (converged RMSE above [`LIMIT_CYCLE_N`]) scores as a stop.
    #[test]
    fn a_stop_scores_no_better_than_the_worst_completed_run_of_its_case() {
        let row = |c: &str, case: &str, s: &str, a: &str, b: &str| {
            [c, case, s, a, b].map(String::from).to_vec()
        };
        let t = Table {
            header: HEADER.map(String::from).to_vec(),
            rows: vec![
                // Case y: one completed run with a 7 N learned first period.
                row("r0-c00", "y", "ok", "0.9", "7.0"),
                row("r0-c01", "y", "failed", "", ""),
                // A limit cycle: it completed, converged at 5.44 N.
                row("r0-c02", "y", "ok", "5.44", "0.5"),
            ],
        };
        let o = objectives(&t, (3, 1), 0);
        assert!((o[0].0 - (0.9 + 7.0) / 2.0).abs() < 1e-12, "{o:?}");
        // The stop: 5 N converged (the penalty, above 0.9), 7 N first period (the worst).
        assert!(
            (o[1].0 - (PENALTY_N + 7.0) / 2.0).abs() < 1e-12 && o[1].1 == 1,
            "{o:?}"
        );
        assert!(o[1].0 >= o[0].0, "{o:?}");
        // The limit cycle scores as the stop does.
        assert_eq!(o[2], o[1], "{o:?}");
    }

    #[test]
    fn a_warm_start_outside_the_range_widens_it_within_the_limits() {
        let mut a = axis(Scale::Log, (0.0005, 0.008), (0.0001, 1.0));
        assert_eq!(a.hold(0.0788), 0.0788);
        assert_eq!(a.range, (0.0005, 0.0788));
        assert_eq!(a.hold(0.001), 0.001, "inside: the range stays");
        assert_eq!(a.range, (0.0005, 0.0788));
        assert_eq!(a.hold(5.0), 1.0, "beyond the field's limit: at the limit");
        assert_eq!(a.range, (0.0005, 1.0));
        assert_eq!(a.hold(0.00001), 0.0001);
        assert_eq!(a.range, (0.0001, 1.0));
    }

    #[test]
    fn the_first_round_runs_the_defaults_then_the_warm_start_then_the_same_draws() {
        let axes = vec![
            axis(Scale::Log, (0.0005, 0.008), (0.0001, 1.0)),
            axis(Scale::Linear, (0.0, 0.2), (0.0, 1.0)),
        ];
        let (d, w) = (vec![0.002, 0.05], vec![0.0788, 0.0381]);
        let one = candidates(
            &axes,
            None,
            std::slice::from_ref(&d),
            &mut Rng::seeded(SEED),
        );
        let two = candidates(&axes, None, &[d.clone(), w.clone()], &mut Rng::seeded(SEED));
        assert_eq!((one.len(), two.len()), (ROUND, ROUND));
        assert_eq!((&one[0], &two[0], &two[1]), (&d, &d, &w));
        // The warm start displaces only the round's last draw.
        assert_eq!(&two[2..], &one[1..ROUND - 1]);
        for c in &two[2..] {
            for (a, &v) in axes.iter().zip(c) {
                assert!((a.range.0..=a.range.1).contains(&v), "{v} in {:?}", a.range);
            }
        }
    }

    #[test]
    fn tuning_md_states_the_warm_start_before_its_table_and_a_row_per_tunable() {
        let text = std::fs::read_to_string(
            scenario::project_root().join("scenarios/tuned/two_arm/ccdmp_lwpr.toml"),
        )
        .unwrap();
        let t: Tuned = toml::from_str(&text).unwrap();
        let axes: Vec<Axis> = Method::CcdmpLwpr
            .tunables()
            .iter()
            .copied()
            .map(Axis::new)
            .collect();
        let md = markdown(&t, &axes, &[]);
        let (warm, table) = (
            md.find("Started from").unwrap(),
            md.find("| parameter").unwrap(),
        );
        assert!(warm < table, "{md}");
        // The table's rows follow its header with nothing between them.
        let rows: Vec<&str> = md[table..]
            .lines()
            .take_while(|l| l.starts_with('|'))
            .collect();
        assert_eq!(rows.len(), 2 + axes.len(), "{md}");
    }

    #[test]
    fn the_generator_is_seeded_and_uniform() {
        let mut a = Rng::seeded(SEED);
        let mut b = Rng::seeded(SEED);
        let xs: Vec<f64> = (0..10_000).map(|_| a.uniform()).collect();
        assert!(xs
            .iter()
            .zip((0..).map(|_| b.uniform()))
            .all(|(x, y)| *x == y));
        // The mean of 10 000 uniforms is 0.5 within 4 standard errors (0.0029 each).
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        assert!(
            (mean - 0.5).abs() < 4.0 * (1.0 / 12.0f64).sqrt() / 100.0,
            "{mean}"
        );
    }
}
