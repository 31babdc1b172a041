//! Scenario files (`scenarios/*.toml`).
//!
//! Every table rejects unknown fields, so a typo is an error that names the file, the
//! line and the field, before anything runs or is written. Paths inside a scenario are
//! relative to the scenario file's folder. See the README ("Writing a scenario").

use std::path::{Path, PathBuf};

use serde::Deserialize;

pub use control_loop::SensingConfig;
pub use controllers::wiping::{ForceRate, Method, WipingConfig};
pub use controllers::PressConfig;

use crate::error::Error;

/// The task a scenario runs: its `[press]` or its `[wiping]` table (exactly one).
// One per scenario, read once: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Task {
    /// Press on one point with a PI force loop (the foundation's task).
    Press(PressConfig),
    /// The force-adaptive wiping task (the paper's section V).
    Wiping(WipingConfig),
}

/// A scenario: what scene, which surface, which task, which gains.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(try_from = "ScenarioFile")]
pub struct Scenario {
    /// One line saying what the scenario shows.
    pub description: String,
    /// Simulated duration of the run (s). For wiping, the duration of one execution
    /// (approach plus periods) is computed and this field is ignored. Range 0-3600 s (press: (0, 3600]).
    pub duration_s: f64,
    /// Metrics start this long after the first contact (s), so the initial transient
    /// does not count. Typical 1-3 s. Range 0-60 s.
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
}

/// A scenario file as written: the task is one of two optional tables.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    /// One line saying what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Simulated duration of the run (s). For wiping, the duration of one execution
    /// (approach plus periods) is computed and this field is ignored.
    #[serde(default)]
    pub duration_s: f64,
    /// Metrics start this long after the first contact (s), so the initial transient
    /// does not count. Typical 1-3 s.
    #[serde(default = "default_settle")]
    pub settle_time_s: f64,
    /// Scene and rates.
    #[serde(default)]
    pub scene: SceneConfig,
    /// Surface placement.
    #[serde(default)]
    pub surface: SurfaceConfig,
    /// The pressing task with its PI force loop (the foundation's task). Exactly one of
    /// `press` and `wiping` is given.
    pub press: Option<PressConfig>,
    /// The force-adaptive wiping task (the paper's section V).
    pub wiping: Option<WipingConfig>,
    /// Arm impedance gains.
    #[serde(default)]
    pub impedance: ImpedanceConfig,
    /// Wrist force processing.
    #[serde(default)]
    pub wrist: WristConfig,
    /// `[sensing]`: `preset = "realistic"` (default) or `"ideal"`, then any field of
    /// [`SensingConfig`] to override the preset's.
    #[serde(default)]
    pub sensing: toml::Table,
    /// `[randomize]`: `preset = "none"` (default) or `"standard"`, then any range of
    /// [`crate::randomize::RandomizeConfig`] to override the preset's.
    #[serde(default)]
    pub randomize: toml::Table,
}

impl TryFrom<ScenarioFile> for Scenario {
    type Error = String;
    fn try_from(f: ScenarioFile) -> Result<Scenario, String> {
        let task = match (f.press, f.wiping) {
            (Some(p), None) => Task::Press(p),
            (None, Some(w)) => Task::Wiping(w),
            (Some(_), Some(_)) => {
                return Err("give either a [press] or a [wiping] table, not both".into())
            }
            (None, None) => return Err("missing the task: a [press] or a [wiping] table".into()),
        };
        Ok(Scenario {
            description: f.description,
            duration_s: f.duration_s,
            settle_time_s: f.settle_time_s,
            scene: f.scene,
            surface: f.surface,
            task,
            impedance: f.impedance,
            wrist: f.wrist,
            sensing: sensing_from(f.sensing)?,
            randomize: crate::randomize::from_table(f.randomize)?,
        })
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
/// tables field by field), then checked; unknown fields are refused with their name.
fn sensing_from(mut table: toml::Table) -> Result<SensingConfig, String> {
    let preset = match table.remove("preset") {
        None => SensingPreset::Realistic,
        Some(v) => v
            .try_into()
            .map_err(|e| format!("sensing.preset: {e} (realistic or ideal)"))?,
    };
    let base = match preset {
        SensingPreset::Realistic => SensingConfig::realistic(),
        SensingPreset::Ideal => SensingConfig::ideal(),
    };
    let mut merged = toml::Table::try_from(base).map_err(|e| format!("sensing: {e}"))?;
    overlay(&mut merged, table);
    let config: SensingConfig = toml::Value::Table(merged)
        .try_into()
        .map_err(|e| format!("sensing: {}", e.to_string().trim_end()))?;
    config.validate().map_err(|e| format!("sensing.{e}"))?;
    Ok(config)
}

/// Lays `top` over `base`: tables merge key by key, anything else replaces.
fn overlay(base: &mut toml::Table, top: toml::Table) {
    for (key, value) in top {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => overlay(b, t),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

fn default_settle() -> f64 {
    2.0
}

/// Scene file and rates.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SceneConfig {
    /// MJCF scene, relative to the scenario file; the default is the project's
    /// `models/wiping_scene.xml`.
    pub model: Option<PathBuf>,
    /// Physics rate (Hz); the MuJoCo timestep is its inverse. Range 100-100 000 Hz.
    pub physics_hz: f64,
    /// Control rate (Hz); must divide `physics_hz`. Default 1000, a Franka's FCI rate (the
    /// realistic sensing applies each command one such tick late). Range 100-10 000 Hz, at most `physics_hz`.
    pub control_hz: f64,
    /// Start posture of the arm's seven joints (rad); the model's `home` keyframe when absent.
    pub initial_q: Option<[f64; 7]>,
    /// Seconds the arm takes to move from its start pose to above the contact point. Range 0.3-30 s.
    pub approach_time_s: f64,
    /// Sliding friction coefficient of the pad-surface contact (the scene's 0.3, a wet
    /// sponge on a smooth surface, when absent). Typical 0.3-1.2. Range (0, 5].
    pub friction: Option<f64>,
    /// `solreffriction` of the pad-surface contact: time constant (s) and damping ratio
    /// (the scene's `[0.2, 1.0]` when absent; MuJoCo's default is `[0.02, 1.0]`). Range both above 0.
    pub solreffriction: Option<[f64; 2]>,
    /// Stiffness of the pad's spring (N/m; the scene's 2000, a sponge, when absent; 20000
    /// is a brush). Range (0, 10^6] N/m.
    pub pad_stiffness_n_per_m: Option<f64>,
    /// Where the surface rig's hinge stands in the world (m, x y z; the scene's
    /// `[0.55, 0.0, 0.55]` when absent). A fixture placement, chosen per class of task
    /// (the rotating surfaces), never per surface. Each coordinate within -2..2 m.
    pub rig_pivot_m: Option<[f64; 3]>,
}

impl SceneConfig {
    /// The changes to the loaded model this table asks for.
    pub fn model_overrides(&self) -> control_loop::ModelOverrides {
        control_loop::ModelOverrides {
            friction: self.friction,
            solreffriction: self.solreffriction,
            pad_stiffness_n_per_m: self.pad_stiffness_n_per_m,
            rig_pivot_m: self.rig_pivot_m,
            ..Default::default()
        }
    }
}

impl Default for SceneConfig {
    fn default() -> Self {
        SceneConfig {
            model: None,
            physics_hz: 1000.0,
            control_hz: 1000.0,
            initial_q: None,
            approach_time_s: 1.5,
            friction: None,
            solreffriction: None,
            pad_stiffness_n_per_m: None,
            rig_pivot_m: None,
        }
    }
}

/// Where the surface is.
#[derive(Debug, Clone, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct SurfaceConfig {
    /// Inclination about the world y axis (deg): 0 horizontal, 90 a vertical wall facing the arm. Range -100..100 deg.
    #[serde(default)]
    pub tilt_deg: f64,
    /// Offset along the surface normal (m). Range -0.05..0.05 m (the slide).
    #[serde(default)]
    pub shift_m: f64,
    /// Rotation during the run: amplitude of a sinusoidal tilt about the same axis (deg). Range 0-90 deg.
    #[serde(default)]
    pub tilt_amplitude_deg: f64,
    /// Frequency of that rotation (Hz). Range 0-5 Hz.
    #[serde(default)]
    pub tilt_frequency_hz: f64,
    /// Translation during the run: amplitude of a sinusoidal motion along the normal (m),
    /// like a person's back breathing. Range 0-0.05 m.
    #[serde(default)]
    pub shift_amplitude_m: f64,
    /// Frequency of that translation (Hz). Range 0-5 Hz.
    #[serde(default)]
    pub shift_frequency_hz: f64,
    /// Whether the controller perceives the surface (its leader frame follows the
    /// surface's frame sensors). When false, the leader frame stays where the surface was
    /// during training (`trained_tilt_deg`, shift 0), as in the paper's inclined-plane
    /// experiment, and the coupling term has to learn the difference.
    #[serde(default = "default_true")]
    pub perceived: bool,
    /// Tilt of the surface the motion was trained on (deg), used when not perceived. Range -100..100 deg.
    #[serde(default)]
    pub trained_tilt_deg: f64,
}

fn default_true() -> bool {
    true
}

impl SurfaceConfig {
    /// The surface as the driver runs it, in radians.
    pub fn plan(&self) -> crate::episode::SurfacePlan {
        crate::episode::SurfacePlan {
            motion: crate::episode::SurfaceMotion {
                tilt_rad: self.tilt_deg.to_radians(),
                shift_m: self.shift_m,
                tilt_amplitude_rad: self.tilt_amplitude_deg.to_radians(),
                tilt_frequency_hz: self.tilt_frequency_hz,
                shift_amplitude_m: self.shift_amplitude_m,
                shift_frequency_hz: self.shift_frequency_hz,
            },
            perceived: self.perceived,
            trained_tilt_rad: self.trained_tilt_deg.to_radians(),
        }
    }
}

/// Cartesian impedance gains (see `controllers::ImpedanceGains`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ImpedanceConfig {
    /// N/m. Range (0, 10 000] N/m.
    pub translational_stiffness: f64,
    /// N m/rad. Range (0, 1000] N m/rad.
    pub rotational_stiffness: f64,
    /// 1 = critical. Range 0-5.
    pub damping_ratio: f64,
    /// N m/rad. Range 0-1000.
    pub nullspace_stiffness: f64,
    /// N m s/rad. Range 0-100.
    pub nullspace_damping: f64,
}

impl Default for ImpedanceConfig {
    fn default() -> Self {
        let g = controllers::ImpedanceGains::default();
        ImpedanceConfig {
            translational_stiffness: g.translational_stiffness,
            rotational_stiffness: g.rotational_stiffness,
            damping_ratio: g.damping_ratio,
            nullspace_stiffness: g.nullspace_stiffness,
            nullspace_damping: g.nullspace_damping,
        }
    }
}

impl ImpedanceConfig {
    /// As controller gains.
    pub fn gains(&self) -> controllers::ImpedanceGains {
        controllers::ImpedanceGains {
            translational_stiffness: self.translational_stiffness,
            rotational_stiffness: self.rotational_stiffness,
            damping_ratio: self.damping_ratio,
            nullspace_stiffness: self.nullspace_stiffness,
            nullspace_damping: self.nullspace_damping,
        }
    }
}

/// Wrist force processing.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct WristConfig {
    /// Low-pass cutoff of the normal force the controller uses (Hz); 0 = no filter. Range
    /// 0-10 000 Hz.
    pub lowpass_hz: f64,
}

impl Default for WristConfig {
    fn default() -> Self {
        WristConfig { lowpass_hz: 50.0 }
    }
}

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
}

/// The project's root (two levels above this crate).
pub fn project_root() -> PathBuf {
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

/// A value to set in a scenario before it is parsed: a dotted field path
/// (`press.force_target_n`, `surface.tilt_deg`) and its TOML value.
pub type Override = (String, toml::Value);

/// Parses a command-line `--set FIELD=VALUE`: VALUE is a TOML value (`0.05`, `true`,
/// `[0.5, 0.0, 0.5]`, `"text"`), or a bare word taken as a string (`phase_ilc`).
pub fn parse_set(arg: &str) -> Result<Override, String> {
    let (key, value) = arg
        .split_once('=')
        .ok_or_else(|| format!("--set {arg}: expected FIELD=VALUE, e.g. wiping.k_c=0.05"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|part| part.trim().is_empty()) {
        return Err(format!(
            "--set {arg}: the field path is empty or has an empty part"
        ));
    }
    let value = value.trim();
    let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"));
    let value = match parsed {
        Some(v) => v,
        None if !value.is_empty()
            && value
                .chars()
                .all(|c| c.is_alphanumeric() || "_-./".contains(c)) =>
        {
            toml::Value::String(value.to_string())
        }
        None => return Err(format!("--set {arg}: `{value}` is not a TOML value")),
    };
    Ok((key.to_string(), value))
}

/// As [`load`], with fields replaced (or added) by `overrides` before the scenario is
/// checked, so an override is validated like a field written in the file. A path whose
/// parent is not a table, or a field the scenario does not know, is an error naming it.
pub fn load_with_overrides(file: &Path, overrides: &[Override]) -> Result<LoadedScenario, Error> {
    let here = |message: String| Error::Scenario {
        file: file.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(file).map_err(|e| here(e.to_string()))?;
    if overrides.is_empty() {
        // Straight from the text, so errors carry the line and column.
        let scenario = parse(&text).map_err(here)?;
        return resolved(file, scenario);
    }
    let base: toml::Table =
        toml::from_str(&text).map_err(|e| here(e.to_string().trim_end().to_string()))?;
    let with = |overrides: &[Override]| -> Result<toml::Table, Error> {
        let mut value = base.clone();
        for (path, v) in overrides {
            set_path(&mut value, path, v.clone()).map_err(|message| Error::FieldPath {
                file: file.to_path_buf(),
                message,
            })?;
        }
        Ok(value)
    };
    let decode = |table: toml::Table| -> Result<Scenario, String> {
        toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string().trim_end().to_string())
    };
    let scenario = match decode(with(overrides)?) {
        Ok(s) => s,
        Err(msg) => {
            // Name the override that the schema refuses (a value decoded without its path
            // says only what it expected); when the file itself does not decode, every
            // override would look guilty, so none is named.
            let file_decodes = decode(base.clone()).is_ok();
            let culprit = overrides.iter().filter(|_| file_decodes).find(|o| {
                with(std::slice::from_ref(*o))
                    .map(decode)
                    .is_ok_and(|r| r.is_err())
            });
            let message = match culprit {
                Some((path, v)) => format!("field `{path}` (set to {v}): {msg}"),
                None => format!("with overrides: {msg}"),
            };
            return Err(here(message));
        }
    };
    scenario.validate().map_err(here)?;
    resolved(file, scenario)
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
    if let Some(w) = &world {
        apply_world(w, &mut scenario);
    }
    let dir = file.parent().unwrap_or(Path::new("."));
    let model = match &scenario.scene.model {
        Some(m) => dir.join(m),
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
                    message,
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
    })
}

/// Sets `path` (dotted) in `table` to `value`, creating intermediate tables.
pub fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let mut parts: Vec<&str> = path.split('.').collect();
    let leaf = parts
        .pop()
        .filter(|l| !l.is_empty())
        .ok_or_else(|| format!("empty field path `{path}`"))?;
    let mut cur = table;
    for part in parts {
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry
            .as_table_mut()
            .ok_or_else(|| format!("field path `{path}`: `{part}` is not a table"))?;
    }
    cur.insert(leaf.to_string(), value);
    Ok(())
}

/// Parses scenario text and checks the values.
pub fn parse(text: &str) -> Result<Scenario, String> {
    let s: Scenario = toml::from_str(text).map_err(|e| e.to_string().trim_end().to_string())?;
    s.validate()?;
    Ok(s)
}

impl Scenario {
    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// The wiping table, for a wiping scenario.
    pub fn wiping(&self) -> Option<&WipingConfig> {
        match &self.task {
            Task::Wiping(w) => Some(w),
            Task::Press(_) => None,
        }
    }

    /// Checks values that parse but make no sense; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        match &self.task {
            Task::Press(_) => positive(self.duration_s, "duration_s")?,
            Task::Wiping(_) => non_negative(self.duration_s, "duration_s")?,
        }
        non_negative(self.settle_time_s, "settle_time_s")?;
        positive(self.scene.physics_hz, "scene.physics_hz")?;
        positive(self.scene.control_hz, "scene.control_hz")?;
        non_negative(self.scene.approach_time_s, "scene.approach_time_s")?;
        control_loop::Rates {
            physics_hz: self.scene.physics_hz,
            control_hz: self.scene.control_hz,
        }
        .substeps()
        .map_err(|e| format!("fields `scene.physics_hz`/`scene.control_hz`: {e}"))?;
        if !(-100.0..=100.0).contains(&self.surface.tilt_deg) {
            return Err(format!(
                "field `surface.tilt_deg` must be within -100..100 degrees (got {})",
                self.surface.tilt_deg
            ));
        }
        match &self.task {
            Task::Press(p) => validate_press(p)?,
            Task::Wiping(w) => validate_wiping(w)?,
        }
        for (v, field) in [
            (
                self.surface.tilt_amplitude_deg,
                "surface.tilt_amplitude_deg",
            ),
            (self.surface.tilt_frequency_hz, "surface.tilt_frequency_hz"),
            (self.surface.shift_amplitude_m, "surface.shift_amplitude_m"),
            (
                self.surface.shift_frequency_hz,
                "surface.shift_frequency_hz",
            ),
        ] {
            non_negative(v, field)?;
        }
        positive(
            self.impedance.translational_stiffness,
            "impedance.translational_stiffness",
        )?;
        positive(
            self.impedance.rotational_stiffness,
            "impedance.rotational_stiffness",
        )?;
        non_negative(self.impedance.damping_ratio, "impedance.damping_ratio")?;
        non_negative(self.wrist.lowpass_hz, "wrist.lowpass_hz")?;
        if let Some(mu) = self.scene.friction {
            positive(mu, "scene.friction")?;
        }
        if let Some([tc, zeta]) = self.scene.solreffriction {
            positive(tc, "scene.solreffriction[0]")?;
            positive(zeta, "scene.solreffriction[1]")?;
        }
        if let Some(k) = self.scene.pad_stiffness_n_per_m {
            positive(k, "scene.pad_stiffness_n_per_m")?;
        }
        if let Some(p) = self.scene.rig_pivot_m {
            if !p.iter().all(|c| c.is_finite() && c.abs() <= 2.0) {
                return Err(format!(
                    "field `scene.rig_pivot_m` must have each coordinate within -2..2 m (got {p:?})"
                ));
            }
        }
        self.check_ranges()?;
        self.check_cost()
    }

    /// The stated range of every numeric field (the same ranges as their docs: what the
    /// arm, the rig and the sensors can do); the sensing fields are checked by
    /// `SensingConfig::validate`.
    fn check_ranges(&self) -> Result<(), String> {
        let sc = &self.scene;
        let su = &self.surface;
        let mut checks: Vec<(f64, f64, f64, &str)> = vec![
            (self.duration_s, 0.0, 3600.0, "duration_s"),
            (self.settle_time_s, 0.0, 60.0, "settle_time_s"),
            (sc.physics_hz, 100.0, 100_000.0, "scene.physics_hz"),
            (sc.control_hz, 100.0, 10_000.0, "scene.control_hz"),
            (sc.approach_time_s, 0.3, 30.0, "scene.approach_time_s"),
            (su.shift_m, -0.05, 0.05, "surface.shift_m"),
            (
                su.tilt_amplitude_deg,
                0.0,
                90.0,
                "surface.tilt_amplitude_deg",
            ),
            (su.tilt_frequency_hz, 0.0, 5.0, "surface.tilt_frequency_hz"),
            (su.shift_amplitude_m, 0.0, 0.05, "surface.shift_amplitude_m"),
            (
                su.shift_frequency_hz,
                0.0,
                5.0,
                "surface.shift_frequency_hz",
            ),
            (
                su.trained_tilt_deg,
                -100.0,
                100.0,
                "surface.trained_tilt_deg",
            ),
            (
                self.impedance.translational_stiffness,
                0.0,
                10_000.0,
                "impedance.translational_stiffness",
            ),
            (
                self.impedance.rotational_stiffness,
                0.0,
                1000.0,
                "impedance.rotational_stiffness",
            ),
            (
                self.impedance.damping_ratio,
                0.0,
                5.0,
                "impedance.damping_ratio",
            ),
            (
                self.impedance.nullspace_stiffness,
                0.0,
                1000.0,
                "impedance.nullspace_stiffness",
            ),
            (
                self.impedance.nullspace_damping,
                0.0,
                100.0,
                "impedance.nullspace_damping",
            ),
            (self.wrist.lowpass_hz, 0.0, 10_000.0, "wrist.lowpass_hz"),
        ];
        if let Some(mu) = sc.friction {
            checks.push((mu, 0.0, 5.0, "scene.friction"));
        }
        if let Some(q) = sc.initial_q {
            // Beyond the Panda's widest joint range (+-2.9 rad): a posture no arm reaches.
            const NAMES: [&str; 7] = [
                "scene.initial_q[0]",
                "scene.initial_q[1]",
                "scene.initial_q[2]",
                "scene.initial_q[3]",
                "scene.initial_q[4]",
                "scene.initial_q[5]",
                "scene.initial_q[6]",
            ];
            for (v, name) in q.iter().zip(NAMES) {
                checks.push((*v, -3.1, 3.8, name));
            }
        }
        if let Some(k) = sc.pad_stiffness_n_per_m {
            checks.push((k, 0.0, 1e6, "scene.pad_stiffness_n_per_m"));
        }
        checks.extend(task_ranges(&self.task));
        for (v, lo, hi, field) in checks {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(format!(
                    "field `{field}` must be within {lo}..{hi} (got {v})"
                ));
            }
        }
        Ok(())
    }

    /// Refuses a run too large for one machine before it starts: physics steps (time) and
    /// recorded ticks (memory).
    fn check_cost(&self) -> Result<(), String> {
        let (seconds, fields) = match &self.task {
            Task::Wiping(w) => (
                w.executions as f64 * (self.scene.approach_time_s + (w.periods + 1) as f64 * w.period_s),
                "wiping.executions x (scene.approach_time_s + (wiping.periods + 1) x wiping.period_s)",
            ),
            Task::Press(_) => (self.duration_s, "duration_s"),
        };
        let steps = seconds * self.scene.physics_hz;
        if steps > MAX_PHYSICS_STEPS {
            return Err(format!(
                "the run is {seconds:.0} s of simulated time ({fields}) at scene.physics_hz = {}: {steps:.3e} physics steps, more than the limit of {MAX_PHYSICS_STEPS:.0e} (about 15 minutes on one core)",
                self.scene.physics_hz
            ));
        }
        let ticks = seconds * self.scene.control_hz;
        if ticks > MAX_RECORDED_TICKS {
            return Err(format!(
                "the run records {ticks:.3e} control ticks ({fields} at scene.control_hz = {}), more than the limit of {MAX_RECORDED_TICKS:.0e}",
                self.scene.control_hz
            ));
        }
        Ok(())
    }
}

/// The stated ranges of the task table's numeric fields: (value, lowest, highest, field).
fn task_ranges(task: &Task) -> Vec<(f64, f64, f64, &'static str)> {
    match task {
        // The arm presses at most about 50 N through its joint torque limits.
        Task::Press(p) => vec![
            (p.force_target_n, 0.0, 50.0, "press.force_target_n"),
            (
                p.contact_point_m[0],
                -0.15,
                0.15,
                "press.contact_point_m[0]",
            ),
            (
                p.contact_point_m[1],
                -0.15,
                0.15,
                "press.contact_point_m[1]",
            ),
            (p.start_height_m, 0.0, 0.2, "press.start_height_m"),
            (p.kp, 0.0, 1.0, "press.kp"),
            (p.ki, 0.0, 100.0, "press.ki"),
            (p.max_speed_m_s, 0.0, 1.0, "press.max_speed_m_s"),
        ],
        Task::Wiping(w) => vec![
            (w.force_target_n, 0.0, 50.0, "wiping.force_target_n"),
            (
                w.force_limit_n.unwrap_or(0.0),
                0.0,
                200.0,
                "wiping.force_limit_n",
            ),
            (w.executions as f64, 1.0, 100.0, "wiping.executions"),
            (w.periods as f64, 3.0, 10_000.0, "wiping.periods"),
            (w.period_s, 0.2, 20.0, "wiping.period_s"),
            (w.amplitude_m, 0.0, 0.1, "wiping.amplitude_m"),
            (w.path_start_m[0], -0.15, 0.15, "wiping.path_start_m[0]"),
            (w.path_start_m[1], -0.15, 0.15, "wiping.path_start_m[1]"),
            (w.path_end_m[0], -0.15, 0.15, "wiping.path_end_m[0]"),
            (w.path_end_m[1], -0.15, 0.15, "wiping.path_end_m[1]"),
            (w.hover_m, 0.0, 0.1, "wiping.hover_m"),
            (
                w.touchdown_speed_m_s,
                0.0,
                0.5,
                "wiping.touchdown_speed_m_s",
            ),
            (w.k_c, 0.0, 1.0, "wiping.k_c"),
            (w.k_f, 0.0, 100.0, "wiping.k_f"),
            (w.d_f, 0.0, 10.0, "wiping.d_f"),
            (w.coupling_scale, 0.0, 100.0, "wiping.coupling_scale"),
            (w.lwpr_init_d, 0.0, 1e5, "wiping.lwpr_init_d"),
            (w.lwpr_detail_d, 0.0, 1e5, "wiping.lwpr_detail_d"),
            (
                w.lwpr_input_range_m,
                0.001,
                1.0,
                "wiping.lwpr_input_range_m",
            ),
            (
                w.ilc_bins_per_period as f64,
                1.0,
                10_000.0,
                "wiping.ilc_bins_per_period",
            ),
            (
                w.ilc_smoothing_bins as f64,
                0.0,
                1000.0,
                "wiping.ilc_smoothing_bins",
            ),
            (w.world_kp_m_per_n, 0.0, 1.0, "wiping.world_kp_m_per_n"),
            (w.world_ki_m_per_ns, 0.0, 10.0, "wiping.world_ki_m_per_ns"),
            (
                w.world_rate_limit_m_s,
                0.0,
                1.0,
                "wiping.world_rate_limit_m_s",
            ),
            (
                w.impedance_pi_kp_m_per_n,
                0.0,
                1.0,
                "wiping.impedance_pi_kp_m_per_n",
            ),
            (
                w.impedance_pi_ki_m_per_ns,
                0.0,
                10.0,
                "wiping.impedance_pi_ki_m_per_ns",
            ),
            (
                w.impedance_pi_rate_limit_m_s,
                0.0,
                1.0,
                "wiping.impedance_pi_rate_limit_m_s",
            ),
            (
                w.impedance_pi_normal_blend,
                0.0,
                1.0,
                "wiping.impedance_pi_normal_blend",
            ),
            (
                w.impedance_pi_filter_accel_m_s2,
                0.0,
                1000.0,
                "wiping.impedance_pi_filter_accel_m_s2",
            ),
            (w.ilc_lead_s, 0.0, 1.0, "wiping.ilc_lead_s"),
            (
                w.fixed_offset_depth_m,
                0.0,
                0.05,
                "wiping.fixed_offset_depth_m",
            ),
        ],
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

/// `Ok` when `v` is a positive finite number, else an error naming `field`.
fn positive(v: f64, field: &str) -> Result<(), String> {
    if !v.is_finite() {
        Err(format!("field `{field}` must be a finite number (got {v})"))
    } else if v > 0.0 {
        Ok(())
    } else {
        Err(format!(
            "field `{field}` must be a positive number (got {v})"
        ))
    }
}

/// `Ok` when `v` is zero or a positive finite number, else an error naming `field`.
fn non_negative(v: f64, field: &str) -> Result<(), String> {
    if !v.is_finite() {
        Err(format!("field `{field}` must be a finite number (got {v})"))
    } else if v >= 0.0 {
        Ok(())
    } else {
        Err(format!(
            "field `{field}` must be zero or positive (got {v})"
        ))
    }
}

/// Checks the `[press]` table's values (part of [`Scenario::validate`]).
fn validate_press(p: &PressConfig) -> Result<(), String> {
    positive(p.force_target_n, "press.force_target_n")?;
    non_negative(p.start_height_m, "press.start_height_m")?;
    non_negative(p.kp, "press.kp")?;
    non_negative(p.ki, "press.ki")?;
    positive(p.max_speed_m_s, "press.max_speed_m_s")?;
    Ok(())
}

/// Checks the `[wiping]` table's values (part of [`Scenario::validate`]).
fn validate_wiping(w: &WipingConfig) -> Result<(), String> {
    positive(w.force_target_n, "wiping.force_target_n")?;
    if let Some(l) = w.force_limit_n {
        if !(l > w.force_target_n && l.is_finite()) {
            return Err(format!(
                "field `wiping.force_limit_n` must exceed the target force (got {l})"
            ));
        }
    }
    if w.executions == 0 {
        return Err("field `wiping.executions` must be at least 1".into());
    }
    if w.periods < 3 {
        return Err(
            "field `wiping.periods` must be at least 3 (the converged RMSE uses the last three)"
                .into(),
        );
    }
    positive(w.period_s, "wiping.period_s")?;
    positive(w.amplitude_m, "wiping.amplitude_m")?;
    non_negative(w.hover_m, "wiping.hover_m")?;
    positive(w.touchdown_speed_m_s, "wiping.touchdown_speed_m_s")?;
    non_negative(w.k_c, "wiping.k_c")?;
    non_negative(w.k_f, "wiping.k_f")?;
    non_negative(w.d_f, "wiping.d_f")?;
    positive(w.coupling_scale, "wiping.coupling_scale")?;
    positive(w.lwpr_init_d, "wiping.lwpr_init_d")?;
    non_negative(w.lwpr_detail_d, "wiping.lwpr_detail_d")?;
    if w.lwpr_detail_d > 0.0 && w.lwpr_detail_d < w.lwpr_init_d {
        return Err(format!(
            "field `wiping.lwpr_detail_d` must be 0 (no detail model) or at least \
             `wiping.lwpr_init_d` ({}): the detail's fields are the narrower (got {})",
            w.lwpr_init_d, w.lwpr_detail_d
        ));
    }
    positive(w.lwpr_input_range_m, "wiping.lwpr_input_range_m")?;
    if w.ilc_bins_per_period == 0 {
        return Err("field `wiping.ilc_bins_per_period` must be at least 1".into());
    }
    non_negative(w.world_kp_m_per_n, "wiping.world_kp_m_per_n")?;
    non_negative(w.world_ki_m_per_ns, "wiping.world_ki_m_per_ns")?;
    positive(w.world_rate_limit_m_s, "wiping.world_rate_limit_m_s")?;
    non_negative(w.impedance_pi_kp_m_per_n, "wiping.impedance_pi_kp_m_per_n")?;
    non_negative(
        w.impedance_pi_ki_m_per_ns,
        "wiping.impedance_pi_ki_m_per_ns",
    )?;
    positive(
        w.impedance_pi_rate_limit_m_s,
        "wiping.impedance_pi_rate_limit_m_s",
    )?;
    non_negative(
        w.impedance_pi_normal_blend,
        "wiping.impedance_pi_normal_blend",
    )?;
    positive(
        w.impedance_pi_filter_accel_m_s2,
        "wiping.impedance_pi_filter_accel_m_s2",
    )?;
    non_negative(w.ilc_lead_s, "wiping.ilc_lead_s")?;
    non_negative(w.fixed_offset_depth_m, "wiping.fixed_offset_depth_m")?;
    for (v, lo, hi, field) in [
        (w.align_gain, 0.0, 100.0, "wiping.align_gain"),
        (w.align_limit_deg, 0.0, 45.0, "wiping.align_limit_deg"),
        (w.align_cutoff_hz, 0.1, 50.0, "wiping.align_cutoff_hz"),
    ] {
        if !(lo..=hi).contains(&v) {
            return Err(format!(
                "field `{field}` must be within {lo}..{hi} (got {v})"
            ));
        }
    }
    for (v, field) in [
        (w.ilc_gain, "wiping.ilc_gain"),
        (w.lwpr_init_lambda, "wiping.lwpr_init_lambda"),
        (w.lwpr_final_lambda, "wiping.lwpr_final_lambda"),
        (w.lwpr_detail_lambda, "wiping.lwpr_detail_lambda"),
    ] {
        if !(v > 0.0 && v <= 1.0) {
            return Err(format!("field `{field}` must be in (0, 1] (got {v})"));
        }
    }
    Ok(())
}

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
    fn minimal_scenario_gets_defaults() {
        let s = parse(MINIMAL).unwrap();
        assert_eq!(s.scene.physics_hz, 1000.0);
        match s.task {
            Task::Press(p) => assert_eq!(p.contact_point_m, [0.0, 0.0]),
            Task::Wiping(_) => panic!("a press scenario"),
        }
    }

    #[test]
    fn a_scenario_has_exactly_one_task() {
        let none = parse("duration_s = 3.0\n").unwrap_err();
        assert!(none.contains("missing the task"), "{none}");
        let both =
            parse("duration_s = 3.0\n[press]\nforce_target_n = 5.0\n[wiping]\n").unwrap_err();
        assert!(both.contains("not both"), "{both}");
    }

    #[test]
    fn typo_in_a_field_is_named() {
        let err =
            parse("duration_s = 3.0\n[press]\nforce_target_n = 5.0\nkpp = 1.0\n").unwrap_err();
        assert!(err.contains("kpp"), "{err}");
        let err =
            parse("duration_s = 3.0\n[surface]\ntilt_degs = 3.0\n[press]\nforce_target_n = 5.0\n")
                .unwrap_err();
        assert!(err.contains("tilt_degs"), "{err}");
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

    #[test]
    fn rates_that_do_not_divide_are_refused() {
        let err = parse("duration_s = 3.0\n[scene]\nphysics_hz = 1000.0\ncontrol_hz = 300.0\n[press]\nforce_target_n = 5.0\n")
            .unwrap_err();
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
            let err = parse(&format!("{base}{extra}")).unwrap_err();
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
