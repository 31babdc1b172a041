//! Loading a scene and resolving every name once.
//!
//! A scene is an MJCF file that follows the name contract of [`SceneNames`] (see
//! `models/README.md`). [`Scene::load`] looks every name up right after parsing, so a
//! model with a missing site, sensor, joint or actuator is refused with the file and the
//! name before any run starts; the step loop then uses only the resolved indices.

use std::fmt;
use std::path::{Path, PathBuf};

use mujoco_rs::prelude::*;

use crate::ARM_DOF;
pub use world_model::model::{ModelMismatch, ModelOverrides};

/// The names a scene must define (the contract between `models/` and this crate).
#[derive(Debug, Clone)]
pub struct SceneNames {
    /// Arm joints, base to flange.
    pub joints: [String; ARM_DOF],
    /// Motor (torque) actuators of the arm joints, same order.
    pub motors: [String; ARM_DOF],
    /// Site of the tool centre point on the pad's nominal contact face; z points out of the pad.
    pub tcp_site: String,
    /// Site of the wrist force/torque sensor (between flange and tool).
    pub wrist_site: String,
    /// The body below the wrist sensor (the tool; its subtree is what the sensor carries).
    pub tool_body: String,
    /// `force` sensor at the wrist site.
    pub wrist_force: String,
    /// `torque` sensor at the wrist site.
    pub wrist_torque: String,
    /// `framepos` sensor of the surface frame.
    pub surface_pos: String,
    /// `framequat` sensor of the surface frame.
    pub surface_quat: String,
    /// `framelinvel` sensor of the surface frame.
    pub surface_linvel: String,
    /// `frameangvel` sensor of the surface frame.
    pub surface_angvel: String,
    /// Site of the surface frame (z = outward normal); ground truth only.
    pub surface_site: String,
    /// The pad's collision geom.
    pub pad_geom: String,
    /// The surface's collision geom.
    pub surface_geom: String,
    /// Hinge that tilts the surface about the world y axis.
    pub surface_tilt_joint: String,
    /// Slide that moves the surface along its normal.
    pub surface_shift_joint: String,
    /// Position servo of the tilt hinge.
    pub surface_tilt_servo: String,
    /// Position servo of the shift slide.
    pub surface_shift_servo: String,
    /// Keyframe with the arm's start posture.
    pub home_key: String,
}

impl Default for SceneNames {
    fn default() -> Self {
        let s = |x: &str| x.to_string();
        Self {
            joints: std::array::from_fn(|i| format!("joint{}", i + 1)),
            motors: std::array::from_fn(|i| format!("motor{}", i + 1)),
            tcp_site: s("tcp"),
            wrist_site: s("wrist_ft"),
            tool_body: s("tool"),
            wrist_force: s("wrist_force"),
            wrist_torque: s("wrist_torque"),
            surface_pos: s("surface_pos"),
            surface_quat: s("surface_quat"),
            surface_linvel: s("surface_linvel"),
            surface_angvel: s("surface_angvel"),
            surface_site: s("surface_frame"),
            pad_geom: s("pad_geom"),
            surface_geom: s("surface_geom"),
            surface_tilt_joint: s("surface_tilt"),
            surface_shift_joint: s("surface_shift"),
            surface_tilt_servo: s("surface_tilt_servo"),
            surface_shift_servo: s("surface_shift_servo"),
            home_key: s("home"),
        }
    }
}

/// Why a scene could not be used.
#[derive(Debug, Clone, PartialEq)]
pub enum SceneError {
    /// MuJoCo could not parse or compile the file.
    Load {
        /// The scene file.
        file: PathBuf,
        /// MuJoCo's message.
        message: String,
    },
    /// A name of the contract is not in the model.
    MissingName {
        /// The scene file.
        file: PathBuf,
        /// What kind of element (site, sensor, joint, ...).
        kind: &'static str,
        /// The name looked for.
        name: String,
    },
    /// An element exists but is not what the controller needs (wrong type or size).
    Unsuitable {
        /// The scene file.
        file: PathBuf,
        /// The element's name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Load { file, message } => {
                write!(f, "{}: MuJoCo could not load the scene: {message}", file.display())
            }
            SceneError::MissingName { file, kind, name } => write!(
                f,
                "{}: the scene has no {kind} named `{name}` (see models/README.md for the names a scene must define)",
                file.display()
            ),
            SceneError::Unsuitable { file, name, reason } => {
                write!(f, "{}: `{name}` {reason}", file.display())
            }
        }
    }
}

impl std::error::Error for SceneError {}

/// Indices resolved from [`SceneNames`] at load time.
#[derive(Debug, Clone)]
pub struct SceneIds {
    /// qpos address of each arm joint.
    pub arm_qpos: [usize; ARM_DOF],
    /// dof (qvel) address of each arm joint.
    pub arm_dof: [usize; ARM_DOF],
    /// Actuator index of each arm motor.
    pub motors: [usize; ARM_DOF],
    /// Torque limit of each motor (N m), from its `ctrlrange`.
    pub torque_limits: [f64; ARM_DOF],
    /// Tool-centre-point site.
    pub tcp_site: usize,
    /// Wrist sensor site.
    pub wrist_site: usize,
    /// Surface frame site (ground truth).
    pub surface_site: usize,
    /// Address in `sensordata` of the wrist force (3).
    pub wrist_force: usize,
    /// Address in `sensordata` of the wrist torque (3).
    pub wrist_torque: usize,
    /// Address in `sensordata` of the surface position (3).
    pub surface_pos: usize,
    /// Address in `sensordata` of the surface quaternion (4, w x y z).
    pub surface_quat: usize,
    /// Address in `sensordata` of the surface linear velocity (3).
    pub surface_linvel: usize,
    /// Address in `sensordata` of the surface angular velocity (3).
    pub surface_angvel: usize,
    /// Pad geom.
    pub pad_geom: usize,
    /// Surface geom.
    pub surface_geom: usize,
    /// Mass below the wrist sensor (kg): the tool body's subtree.
    pub tool_mass: f64,
    /// Tool body.
    pub tool_body: usize,
    /// The surface rig (tilt hinge, shift slide and their servos): every wiping scene's;
    /// `None` in a scene whose board a holding arm moves ([`HolderIds`]).
    pub rig: Option<RigIds>,
    /// The holding arm of a two-arm scene (`models/bimanual_scene.xml`), when the scene
    /// has one.
    pub holder: Option<HolderIds>,
    /// Home keyframe.
    pub home_key: usize,
}

/// The surface rig's joints and servos.
#[derive(Debug, Clone, Copy)]
pub struct RigIds {
    /// qpos address of the surface tilt hinge.
    pub tilt_qpos: usize,
    /// qpos address of the surface shift slide.
    pub shift_qpos: usize,
    /// Actuator of the tilt servo.
    pub tilt_servo: usize,
    /// Actuator of the shift servo.
    pub shift_servo: usize,
}

/// The holding arm of a two-arm scene: the robot file again under the prefix
/// [`HOLDER_PREFIX`], the board (body `surface`) welded to its tool by the equality
/// [`BOARD_GRIP`].
#[derive(Debug, Clone, Copy)]
pub struct HolderIds {
    /// qpos address of each of its joints.
    pub arm_qpos: [usize; ARM_DOF],
    /// dof address of each of its joints.
    pub arm_dof: [usize; ARM_DOF],
    /// Its motors.
    pub motors: [usize; ARM_DOF],
    /// Their torque limits (N m).
    pub torque_limits: [f64; ARM_DOF],
    /// Its tool-centre-point site (the pad face of its own tool).
    pub tcp_site: usize,
    /// Its tool body (the weld's first body).
    pub tool_body: usize,
    /// The board's free joint: qpos and dof addresses.
    pub board_qpos: usize,
    /// The board's first dof.
    pub board_dof: usize,
    /// The board body.
    pub board_body: usize,
    /// The grip: the board's pose in the tool body's frame (the weld's relpose: position,
    /// then quaternion w x y z).
    pub grip: [f64; 7],
}

/// The prefix of the holding arm's names in a two-arm scene.
pub const HOLDER_PREFIX: &str = "holder_";
/// The equality that welds the board to the holding arm's tool.
pub const BOARD_GRIP: &str = "board_grip";

/// A loaded scene: MuJoCo model and data plus the resolved indices.
///
/// The model simulates without the scene's drawn-only geoms (contype and conaffinity 0, no
/// mass: the `visual` class of `models/panda_arm.xml`), which MuJoCo would otherwise pose at
/// every step though no contact and no sensor reads them (`mjs_discardVisual`, 4-8 % of a
/// step; the same state to the bit, `tests/scene.rs::the_drawn_geoms_change_no_state`).
/// [`Scene::drawing`] compiles the same world with them, for a renderer.
pub struct Scene {
    /// The MuJoCo data (it owns the model).
    pub data: MjData<Box<MjModel>>,
    /// Resolved indices.
    pub ids: SceneIds,
    /// The file it came from.
    pub file: PathBuf,
    /// How it was loaded (timestep, names, overrides): what [`Scene::drawing`] loads again.
    recipe: Recipe,
}

/// What a [`Scene`] was loaded with.
#[derive(Debug, Clone)]
struct Recipe {
    timestep: Option<f64>,
    names: SceneNames,
    overrides: ModelOverrides,
}

/// Which geoms a loaded model keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Geoms {
    /// Only those that collide or that another element names: the model simulated.
    Simulated,
    /// Every geom of the file, the drawn ones too: the model a renderer draws.
    Drawn,
}

impl Scene {
    /// Loads `file`, sets the physics timestep to `timestep` seconds when given, and
    /// resolves the default [`SceneNames`].
    pub fn load(file: &Path, timestep: Option<f64>) -> Result<Scene, SceneError> {
        Self::load_with_names(file, timestep, &SceneNames::default())
    }

    /// As [`Scene::load`], then `overrides` applied to the model.
    pub fn load_with_overrides(
        file: &Path,
        timestep: Option<f64>,
        overrides: &ModelOverrides,
    ) -> Result<Scene, SceneError> {
        Self::load_inner(file, timestep, &SceneNames::default(), overrides)
    }

    /// As [`Scene::load`], with another set of names.
    pub fn load_with_names(
        file: &Path,
        timestep: Option<f64>,
        names: &SceneNames,
    ) -> Result<Scene, SceneError> {
        Self::load_inner(file, timestep, names, &ModelOverrides::default())
    }

    fn load_inner(
        file: &Path,
        timestep: Option<f64>,
        names: &SceneNames,
        overrides: &ModelOverrides,
    ) -> Result<Scene, SceneError> {
        let recipe = Recipe {
            timestep,
            names: names.clone(),
            overrides: *overrides,
        };
        Self::compile(file, recipe, Geoms::Simulated)
    }

    /// The same world (file, timestep, overrides, the simulated arm's masses) compiled
    /// with every geom of the file, the drawn-only ones too: the model a renderer draws
    /// (`scene.mjb`). Its data is fresh (the file's initial state).
    pub fn drawing(&self) -> Result<Scene, SceneError> {
        Self::compile(&self.file, self.recipe.clone(), Geoms::Drawn)
    }

    fn compile(file: &Path, recipe: Recipe, geoms: Geoms) -> Result<Scene, SceneError> {
        if !file.is_file() {
            return Err(SceneError::Load {
                file: file.to_path_buf(),
                message: "no such file".into(),
            });
        }
        let load = |e: &dyn fmt::Display| SceneError::Load {
            file: file.to_path_buf(),
            message: e.to_string(),
        };
        let mut spec = MjSpec::from_xml(file).map_err(|e| load(&e))?;
        if geoms == Geoms::Simulated {
            spec.discard_visual().map_err(|e| load(&e))?;
        }
        let mut model = spec.compile().map_err(|e| load(&e))?;
        let (names, overrides) = (&recipe.names, &recipe.overrides);
        if let Some(dt) = recipe.timestep {
            model.opt_mut().timestep = dt;
        }
        let ids = resolve(&model, file, names)?;
        apply_overrides(&mut model, file, &ids, overrides)?;
        if let Some(m) = &overrides.mismatch {
            apply_mismatch(&mut model, &ids, m);
        }
        let mut data = MjData::new(Box::new(model));
        if overrides.mismatch.is_some() {
            // Masses changed after compiling: MuJoCo's derived constants follow them.
            data.set_const();
        }
        Ok(Scene {
            data,
            ids,
            file: file.to_path_buf(),
            recipe,
        })
    }

    /// The model.
    pub fn model(&self) -> &MjModel {
        self.data.model()
    }
}

/// Writes `o` into the model: the pair joining the pad and the surface geoms, and the joint
/// `pad_slide`. A scene without them is refused when an override needs them.
fn apply_overrides(
    model: &mut MjModel,
    file: &Path,
    ids: &SceneIds,
    o: &ModelOverrides,
) -> Result<(), SceneError> {
    let missing = |kind: &'static str, name: &str| SceneError::MissingName {
        file: file.to_path_buf(),
        kind,
        name: name.to_string(),
    };
    if o.friction.is_some() || o.solreffriction.is_some() {
        let (g1, g2) = (ids.pad_geom as i32, ids.surface_geom as i32);
        let pair = (0..model.pair_geom1().len())
            .find(|&i| {
                let (a, b) = (model.pair_geom1()[i], model.pair_geom2()[i]);
                (a, b) == (g1, g2) || (a, b) == (g2, g1)
            })
            .ok_or_else(|| missing("contact pair", "pad_geom/surface_geom"))?;
        if let Some(mu) = o.friction {
            let f = &mut model.pair_friction_mut()[pair];
            f[0] = mu;
            f[1] = mu;
        }
        if let Some(r) = o.solreffriction {
            model.pair_solreffriction_mut()[pair] = r;
        }
    }
    if let Some(k) = o.pad_stiffness_n_per_m {
        let joint = model
            .name_to_id(MjtObjBase::mjOBJ_JOINT, "pad_slide")
            .ok_or_else(|| missing("joint", "pad_slide"))?;
        model.jnt_stiffness_mut()[joint] = k;
    }
    if let Some(scale) = o.pad_stiffness_scale {
        let joint = model
            .name_to_id(MjtObjBase::mjOBJ_JOINT, "pad_slide")
            .ok_or_else(|| missing("joint", "pad_slide"))?;
        model.jnt_stiffness_mut()[joint] *= scale;
    }
    // A scene without a rig (the two-arm scene: the holding arm places the board) has no
    // pivot to move; the scenario refuses `scene.rig_pivot_m` there, and a randomised
    // world's drawn pivot offset does not apply.
    if ids.rig.is_some() && (o.rig_pivot_m.is_some() || o.rig_pivot_offset_m.is_some()) {
        let mount = model
            .name_to_id(MjtObjBase::mjOBJ_BODY, "surface_mount")
            .ok_or_else(|| missing("body", "surface_mount"))?;
        if let Some(p) = o.rig_pivot_m {
            model.body_pos_mut()[mount] = p;
        }
        if let Some(d) = o.rig_pivot_offset_m {
            let pos = &mut model.body_pos_mut()[mount];
            for (p, dk) in pos.iter_mut().zip(d) {
                *p += dk;
            }
        }
    }
    if let Some(f) = o.joint_frictionloss_nm {
        for (i, &dof) in ids.arm_dof.iter().enumerate() {
            model.dof_frictionloss_mut()[dof] = f[i];
        }
    }
    if let Some(scale) = o.joint_damping_scale {
        for &dof in &ids.arm_dof {
            model.dof_damping_mut()[dof] *= scale;
        }
    }
    Ok(())
}

/// Scales the arm links' and the tool's masses and inertias and shifts the tool's centre
/// of mass (the simulated arm, not the one the controller believes in).
fn apply_mismatch(model: &mut MjModel, ids: &SceneIds, m: &ModelMismatch) {
    let scale_body = |model: &mut MjModel, body: usize, k: f64| {
        model.body_mass_mut()[body] *= k;
        for v in &mut model.body_inertia_mut()[body] {
            *v *= k;
        }
    };
    for (i, &dof) in ids.arm_dof.iter().enumerate() {
        let body = model.dof_bodyid()[dof] as usize;
        scale_body(model, body, m.link_mass_scale[i]);
    }
    let nbody = model.body_mass().len();
    for body in 0..nbody {
        let mut b = body;
        while b != 0 && b != ids.tool_body {
            b = model.body_parentid()[b] as usize;
        }
        if b == ids.tool_body {
            scale_body(model, body, m.tool_mass_scale);
        }
    }
    let ipos = &mut model.body_ipos_mut()[ids.tool_body];
    for (p, d) in ipos.iter_mut().zip(m.tool_com_shift_m) {
        *p += d;
    }
}

fn resolve(model: &MjModel, file: &Path, names: &SceneNames) -> Result<SceneIds, SceneError> {
    let l = Lookup { model, file };
    let (joint, actuator, site) = (
        |n: &str| l.joint(n),
        |n: &str| l.actuator(n),
        |n: &str| l.site(n),
    );
    let geom = |name: &str| l.id(MjtObjBase::mjOBJ_GEOM, "geom", name);
    let sensor = |name: &str, dim: i32| -> Result<usize, SceneError> {
        let s = l.id(MjtObjBase::mjOBJ_SENSOR, "sensor", name)?;
        let got = model.sensor_dim()[s];
        if got != dim {
            return Err(l.unsuitable(
                name,
                format!("is a sensor of dimension {got}, expected {dim}"),
            ));
        }
        Ok(model.sensor_adr()[s] as usize)
    };

    let mut arm_qpos = [0; ARM_DOF];
    let mut arm_dof = [0; ARM_DOF];
    let mut motors = [0; ARM_DOF];
    let mut torque_limits = [0.0; ARM_DOF];
    for i in 0..ARM_DOF {
        let j = joint(&names.joints[i])?;
        arm_qpos[i] = model.jnt_qposadr()[j] as usize;
        arm_dof[i] = model.jnt_dofadr()[j] as usize;
        let a = actuator(&names.motors[i])?;
        if model.actuator_trnid()[a][0] as usize != j {
            return Err(l.unsuitable(
                &names.motors[i],
                format!("does not drive joint `{}`", names.joints[i]),
            ));
        }
        let range = model.actuator_ctrlrange()[a];
        let limit = range[1].min(-range[0]);
        if limit.is_nan() || limit <= 0.0 {
            return Err(l.unsuitable(
                &names.motors[i],
                "needs a symmetric ctrlrange (the torque limit), e.g. ctrlrange=\"-87 87\"".into(),
            ));
        }
        motors[i] = a;
        torque_limits[i] = limit;
    }
    let tool_body = l.id(MjtObjBase::mjOBJ_BODY, "body", &names.tool_body)?;
    let home_key = l.id(MjtObjBase::mjOBJ_KEY, "keyframe", &names.home_key)?;
    let holder = resolve_holder(model, file)?;
    let rig = resolve_rig(model, file, names, holder.is_some())?;
    Ok(SceneIds {
        arm_qpos,
        arm_dof,
        motors,
        torque_limits,
        tcp_site: site(&names.tcp_site)?,
        wrist_site: site(&names.wrist_site)?,
        surface_site: site(&names.surface_site)?,
        wrist_force: sensor(&names.wrist_force, 3)?,
        wrist_torque: sensor(&names.wrist_torque, 3)?,
        surface_pos: sensor(&names.surface_pos, 3)?,
        surface_quat: sensor(&names.surface_quat, 4)?,
        surface_linvel: sensor(&names.surface_linvel, 3)?,
        surface_angvel: sensor(&names.surface_angvel, 3)?,
        pad_geom: geom(&names.pad_geom)?,
        surface_geom: geom(&names.surface_geom)?,
        tool_mass: model.body_subtreemass()[tool_body],
        tool_body,
        rig,
        holder,
        home_key,
    })
}

/// The lookups of [`resolve`], by kind, naming the file and the name that is missing.
struct Lookup<'a> {
    model: &'a MjModel,
    file: &'a Path,
}

impl Lookup<'_> {
    fn missing(&self, kind: &'static str, name: &str) -> SceneError {
        SceneError::MissingName {
            file: self.file.to_path_buf(),
            kind,
            name: name.to_string(),
        }
    }

    fn id(&self, ty: MjtObjBase, kind: &'static str, name: &str) -> Result<usize, SceneError> {
        self.model
            .name_to_id(ty, name)
            .ok_or_else(|| self.missing(kind, name))
    }

    fn joint(&self, name: &str) -> Result<usize, SceneError> {
        self.id(MjtObjBase::mjOBJ_JOINT, "joint", name)
    }

    fn actuator(&self, name: &str) -> Result<usize, SceneError> {
        self.id(MjtObjBase::mjOBJ_ACTUATOR, "actuator", name)
    }

    fn site(&self, name: &str) -> Result<usize, SceneError> {
        self.id(MjtObjBase::mjOBJ_SITE, "site", name)
    }

    /// `name` exists but cannot serve, for `reason`.
    fn unsuitable(&self, name: &str, reason: String) -> SceneError {
        SceneError::Unsuitable {
            file: self.file.to_path_buf(),
            name: name.to_string(),
            reason,
        }
    }
}

/// The holding arm of a two-arm scene (its joints named `holder_joint1`...), or `None`.
fn resolve_holder(model: &MjModel, file: &Path) -> Result<Option<HolderIds>, SceneError> {
    let l = Lookup { model, file };
    let unsuitable = |name: &str, reason: String| l.unsuitable(name, reason);
    let (joint, actuator, site) = (
        |n: &str| l.joint(n),
        |n: &str| l.actuator(n),
        |n: &str| l.site(n),
    );
    let id = |ty: MjtObjBase, kind: &'static str, name: &str| l.id(ty, kind, name);
    let holder_names = SceneNames::default();
    let prefixed = |n: &str| format!("{HOLDER_PREFIX}{n}");
    Ok(
        if model
            .name_to_id(MjtObjBase::mjOBJ_JOINT, &prefixed(&holder_names.joints[0]))
            .is_some()
        {
            let mut h = HolderIds {
                arm_qpos: [0; ARM_DOF],
                arm_dof: [0; ARM_DOF],
                motors: [0; ARM_DOF],
                torque_limits: [0.0; ARM_DOF],
                tcp_site: site(&prefixed(&holder_names.tcp_site))?,
                tool_body: id(
                    MjtObjBase::mjOBJ_BODY,
                    "body",
                    &prefixed(&holder_names.tool_body),
                )?,
                board_qpos: 0,
                board_dof: 0,
                board_body: 0,
                grip: [0.0; 7],
            };
            for i in 0..ARM_DOF {
                let j = joint(&prefixed(&holder_names.joints[i]))?;
                h.arm_qpos[i] = model.jnt_qposadr()[j] as usize;
                h.arm_dof[i] = model.jnt_dofadr()[j] as usize;
                let a = actuator(&prefixed(&holder_names.motors[i]))?;
                h.motors[i] = a;
                let range = model.actuator_ctrlrange()[a];
                h.torque_limits[i] = range[1].min(-range[0]);
            }
            let eq = id(MjtObjBase::mjOBJ_EQUALITY, "equality", BOARD_GRIP)?;
            let board = model.eq_obj2id()[eq];
            // A weld of bodies (not sites) with no anchor: the grip is its relpose alone.
            if model.eq_type()[eq] != MjtEq::mjEQ_WELD
                || model.eq_objtype()[eq] != MjtObjBase::mjOBJ_BODY
                || model.eq_obj1id()[eq] as usize != h.tool_body
                || board < 0
                || model.eq_data()[eq][0..3].iter().any(|&a| a != 0.0)
            {
                return Err(unsuitable(
                    BOARD_GRIP,
                    format!(
                        "must weld the bodies `{}` (body1) and the board (body2), with no anchor",
                        prefixed(&holder_names.tool_body)
                    ),
                ));
            }
            h.board_body = board as usize;
            let free = model.body_jntadr()[h.board_body];
            if model.body_jntnum()[h.board_body] != 1
                || model.jnt_type()[free as usize] != MjtJoint::mjJNT_FREE
            {
                return Err(unsuitable(
                    BOARD_GRIP,
                    "welds a board that is not a free body (one free joint)".into(),
                ));
            }
            h.board_qpos = model.jnt_qposadr()[free as usize] as usize;
            h.board_dof = model.jnt_dofadr()[free as usize] as usize;
            h.grip.copy_from_slice(&model.eq_data()[eq][3..10]);
            Some(h)
        } else {
            None
        },
    )
}

/// The surface rig; `None` only in a scene with a holding arm and no rig (the board in its
/// hand).
fn resolve_rig(
    model: &MjModel,
    file: &Path,
    names: &SceneNames,
    held: bool,
) -> Result<Option<RigIds>, SceneError> {
    let l = Lookup { model, file };
    let (joint, actuator) = (|n: &str| l.joint(n), |n: &str| l.actuator(n));
    Ok(
        if held
            && model
                .name_to_id(MjtObjBase::mjOBJ_JOINT, &names.surface_tilt_joint)
                .is_none()
        {
            None
        } else {
            Some(RigIds {
                tilt_qpos: model.jnt_qposadr()[joint(&names.surface_tilt_joint)?] as usize,
                shift_qpos: model.jnt_qposadr()[joint(&names.surface_shift_joint)?] as usize,
                tilt_servo: actuator(&names.surface_tilt_servo)?,
                shift_servo: actuator(&names.surface_shift_servo)?,
            })
        },
    )
}
