//! The scenario schema: scenario files (`scenarios/*.toml`), their tables, bounds and
//! dotted overrides, the randomised world, and each task's validation. This root holds the
//! schema's top level and loading; dotted overrides are in [`overrides`], the shared tables
//! in [`tables`], the task tables in the task modules ([`task`]), why a scenario is refused
//! in [`invalid`] (and [`error`]: the file and the field), the one decoder of a table with
//! a preset in [`preset`], the seeded world in [`randomize`] (drawn with [`rng`]), the
//! surface rig's plan in plain units in [`rig`].
//!
//! Owns: what a scenario says and whether it may run. May import `controllers`,
//! `cc-dmp` and `world-model` (all MuJoCo-free); never MuJoCo, `control-loop` or the
//! harness above it, so its tests run without the MuJoCo library
//! (`controllers/tests/no_mujoco.rs` reads the dependency graph).
//!
//! Every key of a file and every override's path is checked against the schema's fields
//! before anything decodes ([`overrides::check_keys`]), so a typo is an error that names
//! the file and the field, with the fields its table has, before anything runs or is
//! written. Paths inside a scenario are relative to the scenario file's folder. See the
//! README ("Writing a scenario").

use std::path::{Path, PathBuf};

use serde::Deserialize;

pub use crate::invalid::{Invalid, PathError};
pub use overrides::{parse_set, set_path, Override, SetError};
pub use tables::{ImpedanceConfig, SceneConfig, SurfaceConfig, WristConfig};
pub use world_model::SensingConfig;

pub use crate::task::{ForceRate, Method, PressConfig, Task, WipingConfig};

use crate::randomize::PresetTableError;

pub mod error;
pub mod holder;
pub mod invalid;
pub mod overrides;
pub mod preset;
pub mod randomize;
pub mod rig;
pub mod rng;
pub mod tables;
pub mod task;

pub use error::{Error, Result};

/// The scenario run when none is named.
pub const DEFAULT_SCENARIO: &str = "wipe_incline_10deg_unknown";

/// A scenario: what scene, which surface, which task, which gains.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// One line saying what the scenario shows.
    pub description: String,
    /// Simulated duration of a press run (s); a wiping run's length follows from its
    /// table, and a wiping scenario may not give one. Range (0, 3600] s.
    pub duration_s: Option<f64>,
    /// Metrics start this long after the first contact (s), so the initial transient
    /// does not count. Typical 1-3 s. Range [0, 60] s.
    pub settle_time_s: f64,
    /// Scene and rates.
    pub scene: SceneConfig,
    /// Surface placement.
    pub surface: SurfaceConfig,
    /// The task.
    pub task: Task,
    /// Arm impedance gains.
    pub impedance: ImpedanceConfig,
    /// Wrist force processing.
    pub wrist: WristConfig,
    /// The robot's sensor models and fieldbus delay (`[sensing]`: a preset, realistic by
    /// default, with any field overridden).
    pub sensing: SensingConfig,
    /// `[randomize]`: the ranges this scenario's world is drawn from (none by default; see
    /// [`crate::randomize`]).
    pub randomize: crate::randomize::RandomizeConfig,
    /// `[holder]`: the two-arm task (a second arm holds and moves the board; see
    /// [`crate::holder`]); `None` for every one-arm scenario.
    pub holder: Option<crate::holder::HolderConfig>,
}

/// A scenario file as written: the task is one of two optional tables.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(default)]
    description: String,
    duration_s: Option<f64>,
    #[serde(default = "default_settle")]
    settle_time_s: f64,
    #[serde(default)]
    scene: SceneConfig,
    #[serde(default)]
    surface: SurfaceConfig,
    press: Option<PressConfig>,
    wiping: Option<WipingConfig>,
    handover: Option<controllers::handover::HandoverConfig>,
    #[serde(default)]
    impedance: ImpedanceConfig,
    #[serde(default)]
    wrist: WristConfig,
    /// `[sensing]`: `preset = "realistic"` (default) or `"ideal"`, then any field of
    /// [`SensingConfig`] to override the preset's.
    #[serde(default)]
    sensing: toml::Table,
    /// `[randomize]`: `preset = "none"` (default) or `"standard"`, then any range of
    /// [`crate::randomize::RandomizeConfig`] to override the preset's.
    #[serde(default)]
    randomize: toml::Table,
    holder: Option<crate::holder::HolderConfig>,
}

impl ScenarioFile {
    /// The scenario the file describes, with its presets resolved and its values checked.
    fn into_scenario(self) -> Result<Scenario, Invalid> {
        let task = match (self.press, self.wiping, self.handover) {
            (Some(p), None, None) => Task::Press(p),
            (None, Some(w), None) => Task::Wiping(w),
            (None, None, Some(h)) => Task::Handover(h),
            (None, None, None) => {
                return Err(Invalid::Task(
                    "missing the task: a [press], [wiping] or [handover] table",
                ))
            }
            _ => {
                return Err(Invalid::Task(
                    "give one task table: [press], [wiping] or [handover], not two",
                ))
            }
        };
        let scenario = Scenario {
            description: self.description,
            duration_s: self.duration_s,
            settle_time_s: self.settle_time_s,
            scene: self.scene,
            surface: self.surface,
            task,
            impedance: self.impedance,
            wrist: self.wrist,
            sensing: sensing_from(self.sensing)?,
            randomize: crate::randomize::from_table(self.randomize)?,
            holder: self.holder,
        };
        scenario.validate()?;
        Ok(scenario)
    }
}

/// The sensor preset a `[sensing]` table starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensingPreset {
    /// [`SensingConfig::realistic`]: the default.
    Realistic,
    /// [`SensingConfig::ideal`]: the exact observation (the reference column).
    Ideal,
}

/// The `[sensing]` table: its preset, with the table's other fields laid over it (nested
/// tables field by field), then checked.
fn sensing_from(table: toml::Table) -> Result<SensingConfig, PresetTableError> {
    preset::decode(
        table,
        ("sensing", "sensing.preset"),
        |preset| match preset.unwrap_or(SensingPreset::Realistic) {
            SensingPreset::Realistic => SensingConfig::realistic(),
            SensingPreset::Ideal => SensingConfig::ideal(),
        },
        SensingConfig::validate,
    )
}

fn default_settle() -> f64 {
    2.0
}

/// The range of `settle_time_s`.
const SETTLE: controllers::field::Bound<f64> = controllers::field::Bound {
    field: "settle_time_s",
    value: |s| Some(*s),
    range: controllers::field::Interval::closed(0.0, 60.0, "s"),
    why: "the initial transient",
};

/// A scenario with where it came from.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    /// Name: the file stem.
    pub name: String,
    /// The file.
    pub file: PathBuf,
    /// The scene file, resolved.
    pub model: PathBuf,
    /// The demonstration file of a wiping scenario, resolved.
    pub demonstration: Option<PathBuf>,
    /// A learned coupling model to start from, resolved.
    pub coupling_model_in: Option<PathBuf>,
    /// The parsed scenario, with its randomised world (if any) applied.
    pub scenario: Scenario,
    /// The world drawn from `[randomize]`, when it randomises anything.
    pub world: Option<crate::randomize::World>,
    /// The overrides applied to the file (`--set`, `--tuned`), in order.
    pub overrides: Vec<Override>,
    /// The file's table with the overrides applied: what was run, before the defaults.
    pub composed: toml::Table,
    /// The scenario as stated, every default resolved, before its world is drawn: what
    /// `config.toml` writes (parsed back, it draws the same world and runs the same run).
    pub stated: Scenario,
    /// The overrides that came from a tuned configuration (`--tuned`), and its file.
    pub tuned: Option<TunedRecord>,
}

/// Where a run's tuned values came from.
#[derive(Debug, Clone, PartialEq)]
pub struct TunedRecord {
    /// `scenarios/tuned/METHOD.toml`.
    pub file: PathBuf,
    /// The override paths it set (`wiping.k_c`, ...).
    pub fields: Vec<String>,
}

impl LoadedScenario {
    /// Every file the run reads besides the scenario file, each canonical where it can be:
    /// the scene file and, transitively, each file its XML names in a `file="..."`
    /// attribute (includes, attached models, assets; resolved against the scene file's
    /// folder, else the naming file's: a `<compiler meshdir=...>` is not applied, and the
    /// shipped scenes set none), then the demonstration and the learned model to start
    /// from. A name that resolves to no file is left out (MuJoCo refuses it when the run
    /// compiles the scene). Each file is listed once, in the order first met.
    pub fn input_files(&self) -> Vec<PathBuf> {
        let canonical = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
        let model = canonical(&self.model);
        let root = model.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut files = vec![model];
        let mut next = 0;
        while next < files.len() {
            let file = files[next].clone();
            next += 1;
            let is_xml = file
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("xml"));
            let Some(text) = is_xml
                .then(|| std::fs::read_to_string(&file).ok())
                .flatten()
            else {
                continue;
            };
            let here = file.parent().unwrap_or(&root);
            for name in text
                .split("file=\"")
                .skip(1)
                .filter_map(|t| t.split('"').next())
            {
                let found = [root.join(name), here.join(name)]
                    .into_iter()
                    .find(|p| p.is_file())
                    .map(|p| canonical(&p));
                if let Some(p) = found.filter(|p| !files.contains(p)) {
                    files.push(p);
                }
            }
        }
        files.extend(self.demonstration.iter().map(|p| canonical(p)));
        files.extend(self.coupling_model_in.iter().map(|p| canonical(p)));
        files
    }

    /// What the `scenario` column says: the name, and the overrides where there are any
    /// (`wipe_flat [wiping.k_c=0.004 surface.tilt_deg=25]`).
    pub fn label(&self) -> String {
        if self.overrides.is_empty() {
            return self.name.clone();
        }
        let set: Vec<String> = self
            .overrides
            .iter()
            .map(|(p, v)| format!("{p}={v}"))
            .collect();
        format!("{} [{}]", self.name, set.join(" "))
    }

    /// `config.toml`: the scenario as run, every field resolved (defaults, presets, the
    /// method's own choices), the overrides listed at the top and the tuned values marked.
    /// It parses back as a scenario that runs the same run. Paths in it are relative to the
    /// scenario file's folder, as in the file; an absent path is the project's default.
    pub fn config_toml(&self) -> String {
        let mut s = format!(
            "# The scenario as run: {} with the overrides below applied, every field\n\
             # resolved. Paths are relative to the scenario's folder ({}); an absent\n\
             # path is the project's default (docs/scenarios.md).\n",
            self.file
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            self.file
                .parent()
                .and_then(|d| d.file_name())
                .map_or_else(|| ".".into(), |n| n.to_string_lossy().into_owned()),
        );
        if self.overrides.is_empty() {
            s.push_str("# overrides: none\n");
        }
        for (p, v) in &self.overrides {
            s.push_str(&format!("# override: --set {p}={v}\n"));
        }
        let tuned = self.tuned.as_ref();
        if let Some(t) = tuned {
            s.push_str(&format!(
                "# tuned: the fields marked `# tuned` come from {}\n",
                t.file.display()
            ));
        }
        s.push('\n');
        let text = self
            .stated
            .file_table()
            .and_then(|t| toml::to_string(&t))
            .unwrap_or_default();
        let mut table = String::new();
        for line in text.lines() {
            if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                table = name.to_string();
            }
            s.push_str(line);
            let key = line.split(" = ").next().unwrap_or("");
            let path = format!("{table}.{key}");
            if line.contains(" = ") && tuned.is_some_and(|t| t.fields.contains(&path)) {
                s.push_str(" # tuned");
            }
            s.push('\n');
        }
        s
    }
}

/// The environment variable that moves the project's root: the installed Python package
/// sets it to its own copy of `scenarios/` and `models/`.
pub const ROOT_VARIABLE: &str = "CCDMP_BENCH_ROOT";

/// The project's root (two levels above this crate), or the folder [`ROOT_VARIABLE`]
/// names.
pub fn project_root() -> PathBuf {
    if let Some(dir) = std::env::var_os(ROOT_VARIABLE).filter(|d| !d.is_empty()) {
        return PathBuf::from(dir);
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap_or_else(|_| Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."))
}

/// Resolves a scenario argument: an existing path, or a name under `scenarios/`.
pub fn resolve(arg: &str) -> PathBuf {
    let p = PathBuf::from(arg);
    if p.is_file() || arg.ends_with(".toml") || arg.contains('/') {
        p
    } else {
        project_root().join("scenarios").join(format!("{arg}.toml"))
    }
}

/// Reads, parses and checks a scenario file. Errors name the file (and the field).
pub fn load(file: &Path) -> Result<LoadedScenario, Error> {
    load_with_overrides(file, &[])
}

/// As [`load`], with fields replaced (or added) by `overrides` before the scenario is
/// checked, so an override is validated like a field written in the file. A path whose
/// parent is not a table, or a field the scenario does not know, is an error naming it.
pub fn load_with_overrides(file: &Path, overrides: &[Override]) -> Result<LoadedScenario, Error> {
    let here = |problem: Invalid| Error::Invalid {
        file: file.to_path_buf(),
        problem: Box::new(problem),
    };
    let text = std::fs::read_to_string(file).map_err(|source| Error::Read {
        file: file.to_path_buf(),
        source,
    })?;
    let base: toml::Table = toml::from_str(&text).map_err(|e| here(Invalid::Decode(e)))?;
    overrides::check_keys(&base).map_err(|e| here(e.into()))?;
    if overrides.is_empty() {
        // Straight from the text, so errors carry the line and column.
        return resolved(file, parse(&text).map_err(here)?)
            .map(|ls| with_record(ls, overrides, base));
    }
    let blamed = |path: &str, v: &toml::Value, source| Error::FieldPath {
        file: file.to_path_buf(),
        set: format!("{path}={v}"),
        source: Box::new(source),
    };
    for (path, v) in overrides {
        overrides::check_path(path).map_err(|source| blamed(path, v, source))?;
    }
    let with = |overrides: &[Override]| -> Result<toml::Table, Error> {
        let mut value = base.clone();
        for (path, v) in overrides {
            set_path(&mut value, path, v.clone()).map_err(|source| blamed(path, v, source))?;
        }
        Ok(value)
    };
    let decode = |table: toml::Table| -> Result<Scenario, Invalid> {
        let f: ScenarioFile = toml::Value::Table(table)
            .try_into()
            .map_err(Invalid::Decode)?;
        f.into_scenario()
    };
    let composed = with(overrides)?;
    match decode(composed.clone()) {
        Ok(scenario) => resolved(file, scenario).map(|ls| with_record(ls, overrides, composed)),
        Err(problem) => {
            // Name the override that the schema refuses (a value decoded without its path
            // says only what it expected); when the file itself does not decode, every
            // override would look guilty, so none is named.
            let file_decodes = decode(base.clone()).is_ok();
            let culprit = overrides.iter().filter(|_| file_decodes).find(|o| {
                with(std::slice::from_ref(*o))
                    .map(decode)
                    .is_ok_and(|r| r.is_err())
            });
            Err(here(match culprit {
                Some((path, v)) => Invalid::Override {
                    path: path.clone(),
                    value: v.clone(),
                    source: Box::new(problem),
                },
                None => Invalid::WithOverrides(Box::new(problem)),
            }))
        }
    }
}

/// `ls` with what was run recorded: the overrides and the composed table.
fn with_record(
    ls: LoadedScenario,
    overrides: &[Override],
    composed: toml::Table,
) -> LoadedScenario {
    LoadedScenario {
        overrides: overrides.to_vec(),
        composed,
        ..ls
    }
}

/// Writes the drawn surface, motion, friction (where the scenario names none) and tracker
/// of `w` into `sc`.
fn apply_world(w: &crate::randomize::World, sc: &mut Scenario) {
    let s = &mut sc.surface;
    s.tilt_deg += w.tilt_offset_deg;
    s.shift_m += w.shift_offset_m;
    let (amplitude, frequency) = w.motion_scale;
    s.tilt_amplitude_deg *= amplitude;
    s.shift_amplitude_m *= amplitude;
    s.tilt_frequency_hz *= frequency;
    s.shift_frequency_hz *= frequency;
    // A scenario that names its friction (a friction study: `wipe_flat_mu08`) keeps it.
    if sc.scene.friction.is_none() {
        sc.scene.friction = w.friction;
    }
    let p = &mut sc.sensing.perception;
    let (bias_mm, bias_deg, dropouts) = w.tracker;
    p.bias_mm = bias_mm.unwrap_or(p.bias_mm);
    p.bias_deg = bias_deg.unwrap_or(p.bias_deg);
    p.dropout_rate_hz = dropouts.unwrap_or(p.dropout_rate_hz);
}

/// Resolves the paths of a parsed scenario relative to its file, and draws its world.
fn resolved(file: &Path, mut scenario: Scenario) -> Result<LoadedScenario, Error> {
    let world = scenario.randomize.is_active().then(|| {
        let seed = scenario.randomize.seed.unwrap_or(scenario.sensing.seed);
        crate::randomize::draw(&scenario.randomize, seed)
    });
    let stated = scenario.clone();
    if let Some(w) = &world {
        apply_world(w, &mut scenario);
    }
    let dir = file.parent().unwrap_or(Path::new("."));
    let model = match &scenario.scene.model {
        Some(m) => dir.join(m),
        None if scenario.holder.is_some() => {
            project_root().join("models").join("bimanual_scene.xml")
        }
        None => project_root().join("models").join("wiping_scene.xml"),
    };
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".into());
    let demonstration = scenario.wiping().map(|w| match &w.demonstration {
        Some(d) => dir.join(d),
        None => project_root().join("scenarios/demos/wiping_circles.csv"),
    });
    let coupling_model_in = scenario
        .wiping()
        .and_then(|w| w.coupling_model_in.as_ref().map(|m| dir.join(m)));
    // Files the scenario names must exist before anything runs.
    let must_exist = [
        (Some(&model), "scene.model"),
        (demonstration.as_ref(), "wiping.demonstration"),
        (coupling_model_in.as_ref(), "wiping.coupling_model_in"),
    ];
    for (path, field) in must_exist {
        if let Some(p) = path {
            // The real cause: missing, a symbolic-link loop, no permission, a folder.
            let problem = match std::fs::metadata(p) {
                Ok(m) if m.is_file() => None,
                Ok(_) => Some("is not a file".to_string()),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    Some("does not exist".to_string())
                }
                Err(e) => Some(format!("cannot be read: {e}")),
            };
            if let Some(message) = problem {
                return Err(Error::Input {
                    scenario: file.to_path_buf(),
                    field,
                    path: p.clone(),
                    source: message.into(),
                });
            }
        }
    }
    Ok(LoadedScenario {
        name,
        file: file.to_path_buf(),
        model,
        demonstration,
        coupling_model_in,
        scenario,
        world,
        overrides: Vec::new(),
        composed: toml::Table::new(),
        stated,
        tuned: None,
    })
}

/// Parses scenario text and checks the values.
pub fn parse(text: &str) -> Result<Scenario, Invalid> {
    let doc: toml::Table = toml::from_str(text).map_err(Invalid::Decode)?;
    overrides::check_keys(&doc)?;
    let f: ScenarioFile = toml::from_str(text).map_err(Invalid::Decode)?;
    f.into_scenario()
}

impl Scenario {
    /// The scenario as a file's tables, every field resolved (the sensing and randomize
    /// presets expanded, a wiping method's own defaults written out): parsed back, the same
    /// scenario and the same run.
    pub fn file_table(&self) -> Result<toml::Table, toml::ser::Error> {
        let mut t = toml::Table::new();
        let mut put = |k: &str, v: toml::Value| {
            t.insert(k.to_string(), v);
        };
        put("description", self.description.clone().into());
        if let Some(d) = self.duration_s {
            put("duration_s", d.into());
        }
        put("settle_time_s", self.settle_time_s.into());
        put("scene", toml::Value::try_from(&self.scene)?);
        put("surface", toml::Value::try_from(&self.surface)?);
        match &self.task {
            Task::Press(p) => put("press", toml::Value::try_from(p)?),
            Task::Wiping(w) => put("wiping", toml::Value::try_from(w.resolved())?),
            Task::Handover(h) => put("handover", toml::Value::try_from(h)?),
        }
        put("impedance", toml::Value::try_from(&self.impedance)?);
        put("wrist", toml::Value::try_from(&self.wrist)?);
        put("sensing", toml::Value::try_from(self.sensing)?);
        put("randomize", toml::Value::try_from(&self.randomize)?);
        if let Some(h) = &self.holder {
            put("holder", toml::Value::try_from(h)?);
        }
        Ok(t)
    }

    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// The wiping table, for a wiping scenario.
    pub fn wiping(&self) -> Option<&WipingConfig> {
        self.task.wiping()
    }

    /// The press run's duration (s; 0 for wiping, whose length follows from its table).
    pub fn press_duration_s(&self) -> f64 {
        self.duration_s.unwrap_or(0.0)
    }

    /// Checks every table's values against their declared ranges, then the run's size.
    pub fn validate(&self) -> Result<(), Invalid> {
        controllers::field::check(&self.settle_time_s, std::slice::from_ref(&SETTLE))?;
        self.scene.validate()?;
        self.surface.validate()?;
        controllers::field::check(&self.impedance, tables::IMPEDANCE_BOUNDS)?;
        controllers::field::check(&self.wrist, tables::WRIST_BOUNDS)?;
        self.task.validate(self.duration_s)?;
        if let Some(h) = &self.holder {
            h.validate()?;
            if let Some(e) = crate::holder::conflicting_rig(&self.surface) {
                return Err(e.into());
            }
            if self.scene.rig_pivot_m.is_some() {
                return Err(controllers::field::FieldError::new(
                    "scene.rig_pivot_m",
                    controllers::field::Problem::Conflict(
                        "must be absent with a [holder] table: there is no rig".into(),
                    ),
                )
                .into());
            }
            if matches!(self.task, Task::Press(_)) {
                return Err(Invalid::Task(
                    "a [holder] table needs a [wiping] or [handover] task",
                ));
            }
        } else if self.task.handover().is_some() {
            return Err(Invalid::Task(
                "a [handover] task needs a [holder] table: the hand it reaches to",
            ));
        }
        self.check_cost()
    }

    /// Refuses a run too large for one machine before it starts: physics steps (time) and
    /// recorded ticks (memory).
    fn check_cost(&self) -> Result<(), Invalid> {
        let (seconds, fields) = self
            .task
            .run_seconds(self.scene.approach_time_s, self.press_duration_s());
        let steps = seconds * self.scene.physics_hz;
        if steps > MAX_PHYSICS_STEPS {
            return Err(Invalid::TooLarge {
                what: format!(
                    "is {seconds:.0} s of simulated time at scene.physics_hz = {}: {steps:.3e} physics steps",
                    self.scene.physics_hz
                ),
                fields,
                limit: MAX_PHYSICS_STEPS,
                why: "about 15 minutes on one core",
            });
        }
        let ticks = seconds * self.scene.control_hz;
        if ticks > MAX_RECORDED_TICKS {
            return Err(Invalid::TooLarge {
                what: format!(
                    "records {ticks:.3e} control ticks at scene.control_hz = {}",
                    self.scene.control_hz
                ),
                fields,
                limit: MAX_RECORDED_TICKS,
                why: "about 800 MB of time series",
            });
        }
        Ok(())
    }
}

/// The most physics steps one run may take: about 15 minutes at the harness's 24 000
/// steps per second on the default scenario (`cargo xtask bench`, one core of the
/// development machine).
pub const MAX_PHYSICS_STEPS: f64 = 2e7;

/// The most control ticks one run may record: each tick is one row of `timeseries.csv`,
/// about 390 bytes, so the limit is about 800 MB on disk (memory does not grow with it: the
/// rows stream to the file).
pub const MAX_RECORDED_TICKS: f64 = 2e6;

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "duration_s = 3.0\n[press]\nforce_target_n = 5.0\n";

    #[test]
    fn a_command_line_set_is_a_toml_value_or_a_bare_word() {
        let (k, v) = parse_set("wiping.k_c=0.05").unwrap();
        assert_eq!((k.as_str(), v), ("wiping.k_c", toml::Value::Float(0.05)));
        let (_, v) = parse_set("scene.rig_pivot_m=[0.5, 0.0, 0.5]").unwrap();
        assert!(matches!(v, toml::Value::Array(a) if a.len() == 3));
        let (_, v) = parse_set("wiping.method=phase_ilc").unwrap();
        assert_eq!(v, toml::Value::String("phase_ilc".into()));
        let (_, v) = parse_set("wiping.learn=false").unwrap();
        assert_eq!(v, toml::Value::Boolean(false));
        for bad in ["wiping.k_c", "=1", "wiping..k_c=1", "wiping.k_c=[1,"] {
            assert!(parse_set(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_run_reads_its_scene_every_file_the_scene_names_and_its_demonstration() {
        let root = project_root().canonicalize().unwrap();
        let names = |file: &str| -> Vec<String> {
            let ls = load(&root.join("scenarios").join(file)).unwrap();
            ls.input_files()
                .iter()
                .map(|p| p.strip_prefix(&root).unwrap().display().to_string())
                .collect()
        };
        let wiping = [
            "models/wiping_scene.xml",
            "models/scene_base.xml",
            "models/panda_arm.xml",
            "models/wiping_tool.xml",
            "models/surface_plane.xml",
            "models/scene_common.xml",
            "models/scene_contact.xml",
            "scenarios/demos/wiping_circles.csv",
        ];
        let mut got = names("wipe_flat.toml");
        let mut want: Vec<String> = wiping.iter().map(|s| (*s).to_string()).collect();
        got.sort();
        want.sort();
        assert_eq!(got, want, "each once, the includes of includes among them");
        // The two-arm scene attaches a second copy of the arm by `<model file=...>`.
        let bimanual = names("wipe_bimanual.toml");
        for f in [
            "models/bimanual_scene.xml",
            "models/panda_arm.xml",
            "models/wiping_tool.xml",
        ] {
            assert!(bimanual.iter().any(|g| g == f), "{f} in {bimanual:?}");
        }
        assert_eq!(
            bimanual.len(),
            bimanual
                .iter()
                .collect::<std::collections::BTreeSet<_>>()
                .len()
        );
    }

    #[test]
    fn minimal_scenario_gets_defaults() {
        let s = parse(MINIMAL).unwrap();
        assert_eq!(s.scene.physics_hz, 1000.0);
        match s.task {
            Task::Press(p) => assert_eq!(p.contact_point_m, [0.0, 0.0]),
            Task::Wiping(_) | Task::Handover(_) => panic!("a press scenario"),
        }
    }

    #[test]
    fn a_scenario_has_exactly_one_task() {
        let none = parse("duration_s = 3.0\n").unwrap_err().to_string();
        assert!(none.contains("missing the task"), "{none}");
        let both = parse("duration_s = 3.0\n[press]\nforce_target_n = 5.0\n[wiping]\n")
            .unwrap_err()
            .to_string();
        assert!(both.contains("not two"), "{both}");
    }

    #[test]
    fn the_two_arm_tables_refuse_what_they_cannot_run_naming_the_field() {
        let wiping = "[wiping]\nforce_target_n = 5.0\n";
        for (text, names) in [
            // The holding arm moves the board: there is no rig to tilt, shift or pivot.
            (
                format!("[holder]\n[surface]\ntilt_deg = 10.0\n{wiping}"),
                "surface.tilt_deg",
            ),
            (
                format!("[holder]\n[scene]\nrig_pivot_m = [0.5, 0.0, 0.5]\n{wiping}"),
                "scene.rig_pivot_m",
            ),
            (
                format!("[holder]\nstiffness_n_per_m = 50.0\n{wiping}"),
                "holder.stiffness_n_per_m",
            ),
            (
                format!("[holder]\nboard_pose_from = \"camera\"\n{wiping}"),
                "board_pose_from",
            ),
            // A hand-over reaches to the held hand.
            ("[handover]\n".to_string(), "[holder]"),
            (
                "[holder]\n[handover]\nreach_time_s = 0.1\n".to_string(),
                "handover.reach_time_s",
            ),
            (
                "[holder]\n[handover]\nmethod = \"teleport\"\n".to_string(),
                "method",
            ),
        ] {
            let err = parse(&text).unwrap_err().to_string();
            assert!(err.contains(names), "{text}: {err}");
        }
        let ok = parse(&format!("[holder]\n{wiping}")).unwrap();
        assert!(ok.holder.is_some());
        let ok = parse("[holder]\n[handover]\n").unwrap();
        assert!(ok.task.handover().is_some());
    }

    #[test]
    fn typo_in_a_field_is_named() {
        let err = parse("duration_s = 3.0\n[press]\nforce_target_n = 5.0\nkpp = 1.0\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("kpp"), "{err}");
        let err =
            parse("duration_s = 3.0\n[surface]\ntilt_degs = 3.0\n[press]\nforce_target_n = 5.0\n")
                .unwrap_err()
                .to_string();
        assert!(err.contains("tilt_degs"), "{err}");
        // A typo is recognised by its type, with the fields its table has.
        let typo = parse("duration_s = 3.0\n[press]\nforce_target_n = 5.0\nkpp = 1.0\n");
        assert!(
            matches!(&typo, Err(Invalid::Path(PathError::Unknown { table, known, .. }))
                if table == "press" && known.contains(&"kp".to_string())),
            "{typo:?}"
        );
    }

    #[test]
    fn overrides_are_validated_like_file_fields() {
        let dir = std::env::temp_dir().join(format!("bench-override-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("s.toml");
        std::fs::write(&file, MINIMAL).unwrap();
        let ov = |p: &str, v: toml::Value| vec![(p.to_string(), v)];
        let ls =
            load_with_overrides(&file, &ov("surface.tilt_deg", toml::Value::Float(45.0))).unwrap();
        assert_eq!(ls.scenario.surface.tilt_deg, 45.0);
        let err = load_with_overrides(&file, &ov("surface.tilt_degs", toml::Value::Float(45.0)))
            .unwrap_err();
        assert!(err.is_field_path(), "{err}");
        assert!(err.to_string().contains("tilt_degs"), "{err}");
        let err = load_with_overrides(&file, &ov("press.force_target_n", toml::Value::Float(-1.0)))
            .unwrap_err();
        assert!(!err.is_field_path(), "{err}");
        assert!(err.to_string().contains("press.force_target_n"), "{err}");
        let _ = std::fs::remove_dir_all(dir);
    }

    /// A value from `--set` is blamed on the override, with the field named once, the
    /// interval in the one notation and the file after it; a typo gets the nearest name.
    #[test]
    fn a_bad_override_is_blamed_on_the_override_once() {
        let file = project_root().join("scenarios").join("wipe_flat.toml");
        let ov = |p: &str, v: toml::Value| vec![(p.to_string(), v)];
        let err = |p: &str, v: toml::Value| {
            load_with_overrides(&file, &ov(p, v))
                .map(|_| ())
                .unwrap_err()
                .to_string()
        };
        let far = err("wiping.force_target_n", toml::Value::Integer(80));
        assert!(
            far.starts_with("--set wiping.force_target_n=80: must be within (0, 50] N (got 80)"),
            "{far}"
        );
        assert!(
            far.ends_with(&format!("(in the scenario {})", file.display())),
            "{far}"
        );
        let noise = err("sensing.wrist.noise_force_n", toml::Value::Float(-0.1));
        assert!(
            noise.starts_with("--set sensing.wrist.noise_force_n=-0.1: must be within [0, inf) N"),
            "{noise}"
        );
        for text in [&far, &noise] {
            let field = text.split('=').next().unwrap().trim_start_matches("--set ");
            assert_eq!(text.matches(field).count(), 1, "named once: {text}");
        }
        let typo = err("wiping.kc", toml::Value::Float(0.004));
        assert!(
            typo.starts_with("--set wiping.kc=0.004: no such field; did you mean `wiping.k_c`?"),
            "{typo}"
        );
        let far_off = err("wiping.zzz", toml::Value::Integer(1));
        assert!(
            far_off.contains("the fields of `[wiping]` are: method,"),
            "{far_off}"
        );
        // A value in the file itself is blamed on the file.
        let in_file = parse("[wiping]\nforce_target_n = 80.0\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            in_file,
            "field `wiping.force_target_n` must be within (0, 50] N (got 80): the arm presses at \
             most about 50 N through its joint torque limits"
        );
    }

    #[test]
    fn did_you_mean_suggests_only_near_names() {
        let known: Vec<String> = ["k_c", "k_f", "force_target_n", "periods"]
            .map(String::from)
            .to_vec();
        assert_eq!(crate::invalid::did_you_mean("kc", &known), Some("k_c"));
        assert_eq!(
            crate::invalid::did_you_mean("forse_target_n", &known),
            Some("force_target_n")
        );
        assert_eq!(
            crate::invalid::did_you_mean("period", &known),
            Some("periods")
        );
        assert_eq!(crate::invalid::did_you_mean("x", &known), None);
        assert_eq!(crate::invalid::did_you_mean("amplitude", &known), None);
    }

    /// A relief is one or none: a shape with a height, never perceived (the tracker follows
    /// the plate the relief moves); each refusal names the field.
    #[test]
    fn a_relief_without_a_height_a_shape_or_its_secrecy_is_refused() {
        let base = "[wiping]\nforce_target_n = 5.0\n[surface]\n";
        for (surface, field) in [
            (
                "relief = \"ribs\"\nperceived = false\n",
                "surface.relief_height_m",
            ),
            ("relief_height_m = 0.004\n", "surface.relief_height_m"),
            (
                "relief = \"hill\"\nrelief_height_m = 0.004\n",
                "surface.perceived",
            ),
            (
                "relief = \"ribs\"\nrelief_height_m = 0.1\nperceived = false\n",
                "surface.relief_height_m",
            ),
        ] {
            let err = parse(&format!("{base}{surface}")).unwrap_err().to_string();
            assert!(err.contains(field), "{surface}: {err}");
        }
        let ok = parse(&format!(
            "{base}relief = \"ribs\"\nrelief_height_m = 0.004\nperceived = false\n"
        ));
        assert!(ok.is_ok(), "{ok:?}");
    }

    #[test]
    fn rates_that_do_not_divide_are_refused() {
        let err = parse("duration_s = 3.0\n[scene]\nphysics_hz = 1000.0\ncontrol_hz = 300.0\n[press]\nforce_target_n = 5.0\n")
            .unwrap_err().to_string();
        assert!(err.contains("control_hz"), "{err}");
    }

    #[test]
    fn contact_and_sensing_fields_out_of_range_are_refused_with_their_names() {
        let base = "[wiping]\nforce_target_n = 5.0\n";
        for (extra, field) in [
            ("[scene]\nfriction = -0.5\n", "scene.friction"),
            (
                "[scene]\nsolreffriction = [0.0, 1.0]\n",
                "scene.solreffriction[0]",
            ),
            (
                "[scene]\npad_stiffness_n_per_m = 0.0\n",
                "scene.pad_stiffness_n_per_m",
            ),
            (
                "[scene]\nrig_pivot_m = [0.5, 0.0, 9.0]\n",
                "scene.rig_pivot_m",
            ),
            (
                "[sensing]\nwrist.noise_force_n = -1.0\n",
                "sensing.wrist.noise_force_n",
            ),
            ("[sensing]\npreset = \"perfect\"\n", "sensing.preset"),
            (
                "[sensing]\nperception.velocity_window = 1000000000000\n",
                "perception.velocity_window",
            ),
            (
                "[scene]\ninitial_q = [0.0, 0.0, 0.0, nan, 0.0, 0.0, 0.0]\n",
                "initial_q[3]",
            ),
            ("[sensing]\nwrist.noise_forc_n = 1.0\n", "noise_forc_n"),
        ] {
            let err = parse(&format!("{base}{extra}")).unwrap_err().to_string();
            assert!(err.contains(field), "{field}: {err}");
        }
        let ok = parse(&format!(
            "{base}[sensing]\npreset = \"ideal\"\nwrist.latency_ms = 5.0\n"
        ))
        .unwrap();
        assert_eq!(ok.sensing.wrist.latency_ms, 5.0);
        assert_eq!(
            ok.sensing.wrist.noise_force_n, 0.0,
            "the rest of the ideal preset"
        );
    }

    /// The example of the README's "Writing a scenario" is a valid scenario.
    #[test]
    fn the_readme_example_parses() {
        let readme = std::fs::read_to_string(project_root().join("README.md")).unwrap();
        let section = &readme[readme.find("## Writing a scenario").expect("section")..];
        let start = section.find("```toml\n").expect("a toml block") + 8;
        let block = &section[start..start + section[start..].find("```").unwrap()];
        let s = parse(block).unwrap_or_else(|e| panic!("README example: {e}"));
        assert!(s.wiping().is_some());
    }

    #[test]
    fn every_shipped_scenario_parses() {
        let dir = project_root().join("scenarios");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().is_some_and(|e| e == "toml") {
                load(&p).unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
        assert!(
            n >= 12,
            "expected at least the 12 press scenarios, found {n}"
        );
    }
}
