//! The simulated robot, seen the way a controller sees a real one.
//!
//! [`Simulation`] wraps a [`Scene`] with separate physics and control rates. Each control
//! tick the caller [`observe`](Simulation::observe)s (robot state, wrist sensor, perceived
//! surface), computes torques, [`apply_torques`](Simulation::apply_torques) and
//! [`advance`](Simulation::advance)s one control period (several physics steps with the
//! torques held, like a real torque interface). Ground truth is a separate call,
//! [`contact_truth`](Simulation::contact_truth), that only metrics use. Nothing here
//! allocates after [`Simulation::new`].

use std::fmt;

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;
use nalgebra::{Isometry3, Matrix3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use controllers::{JointVector, Observation, SurfaceEstimate, ARM_DOF};

use crate::ffi;
use crate::scene::{Scene, SceneError, SceneIds};
pub use world_model::model::{Rates, RatesError};

/// Ground truth about the pad-surface contact, from MuJoCo's own contact forces
/// (`mj_contactForce` over the active contacts between the pad and surface geoms).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactTruth {
    /// Whether any pad-surface contact carries force.
    pub in_contact: bool,
    /// Number of contact points between pad and surface.
    pub contacts: usize,
    /// Net contact force on the pad, world frame (N).
    pub force_on_pad: Vector3<f64>,
    /// Normal force (N, positive when pressing): the sum of the contacts' normal forces,
    /// each along the surface's own normal at its point (MuJoCo's contact frames), over the
    /// contacts on the surface's face (not a height field's prism walls). On a plane it is
    /// `force_on_pad` along the plane's normal.
    pub normal_force: f64,
    /// Force-weighted contact point, world (m); the last one when not in contact.
    pub point: Point3<f64>,
    /// The true surface frame (site pose), world.
    pub surface_pose: Isometry3<f64>,
    /// The true tool-centre-point pose, world (the controller sees it through the
    /// encoders).
    pub tool_pose: Isometry3<f64>,
    /// A contact that is not the pad's with the surface: an arm link or the tool holder
    /// touching the surface (geom ids: the toucher, then the surface). `None` normally.
    pub collision: Option<(usize, usize)>,
    /// The rig's tilt joint as it is (rad): the surface's true inclination about world y,
    /// where its servo has brought it.
    pub rig_tilt_rad: f64,
    /// The rig's shift joint as it is (m, along the surface normal, outward positive).
    pub rig_shift_m: f64,
    /// The two-arm task: the board's deviation from the holding arm's plan (the driver
    /// fills it; `None` without a holding arm).
    pub board_deviation: Option<BoardDeviation>,
}

/// How far the board is from where the holding arm's plan has it (ground truth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardDeviation {
    /// The board frame's origin minus the plan's (world, m).
    pub offset_m: Vector3<f64>,
    /// Its component along the planned board normal (m, outward positive).
    pub normal_offset_m: f64,
    /// The angle between the board's orientation and the plan's (rad).
    pub angle_rad: f64,
}

impl ContactTruth {
    /// The contact point in the true surface frame (x, y in the plane, z along the normal).
    pub fn point_in_surface(&self) -> Point3<f64> {
        self.surface_pose.inverse_transform_point(&self.point)
    }
}

/// The holding arm of a two-arm scene as its own controller reads it, and the board's true
/// pose (for the metrics).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HolderState {
    /// Joint positions (rad).
    pub q: JointVector,
    /// Joint velocities (rad/s).
    pub dq: JointVector,
    /// Bias torques of its model (gravity, Coriolis; N m): `qfrc_bias` at its joints.
    pub bias: JointVector,
    /// Its tool-centre point (world).
    pub tcp: Isometry3<f64>,
    /// The tool-centre point's Jacobian (rows: linear, angular; world axes).
    pub jacobian: nalgebra::SMatrix<f64, 6, ARM_DOF>,
    /// The board's frame as it is (world).
    pub board: Isometry3<f64>,
}

/// Why a simulation could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The scene did not load or lacks a name of the contract.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The rates are not positive, or the control rate does not divide the physics rate.
    #[error(transparent)]
    Rates(#[from] RatesError),
    /// The model's timestep is not the physics rate's.
    #[error("{file}: the model's timestep is {timestep} s but physics_hz is {physics_hz} (load the scene with Scene::load(file, Some(1.0 / physics_hz)))")]
    Timestep {
        /// The scene file.
        file: std::path::PathBuf,
        /// The model's timestep (s).
        timestep: f64,
        /// The requested physics rate (Hz).
        physics_hz: f64,
    },
}

/// A problem MuJoCo reported during a step.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// MuJoCo raised a warning (e.g. bad qacc: the simulation became unstable).
    Warning {
        /// Simulation time (s).
        time: f64,
        /// Which warning.
        what: &'static str,
    },
    /// The state contains NaN or infinity.
    NonFinite {
        /// Simulation time (s).
        time: f64,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Warning { time, what } => {
                write!(f, "MuJoCo warning at t={time:.3} s: {what}")
            }
            SimError::NonFinite { time } => write!(f, "non-finite state at t={time:.3} s"),
        }
    }
}

impl std::error::Error for SimError {}

const WARNINGS: [(MjtWarning, &str); 6] = [
    (
        MjtWarning::mjWARN_INERTIA,
        "inertia matrix not positive definite",
    ),
    (MjtWarning::mjWARN_CONTACTFULL, "too many contacts"),
    (MjtWarning::mjWARN_CNSTRFULL, "constraint buffer full"),
    (MjtWarning::mjWARN_BADQPOS, "bad qpos (unstable simulation)"),
    (MjtWarning::mjWARN_BADQVEL, "bad qvel (unstable simulation)"),
    (MjtWarning::mjWARN_BADQACC, "bad qacc (unstable simulation)"),
];

/// A scene run at a physics rate with a controller at a control rate.
pub struct Simulation {
    scene: Scene,
    substeps: usize,
    control_dt: f64,
    nv: usize,
    jacp: Vec<f64>,
    jacr: Vec<f64>,
    full_mass: Vec<f64>,
    /// The model the controller holds, where the simulated arm differs from it
    /// ([`crate::ModelMismatch`]): the observation's mass matrix, bias forces and the tool's
    /// load come from it, at the simulated state.
    belief: Option<Belief>,
}

/// The controller's model of the arm and its scratch buffers.
struct Belief {
    scene: Scene,
    bias: Vec<f64>,
}

impl Simulation {
    /// Loads `file` with timestep `1 / rates.physics_hz` and wraps it.
    pub fn load(file: &std::path::Path, rates: Rates) -> Result<Simulation, LoadError> {
        Self::load_with_overrides(file, rates, &Default::default())
    }

    /// As [`Simulation::load`], with the model's contact and pad changed by `overrides`.
    pub fn load_with_overrides(
        file: &std::path::Path,
        rates: Rates,
        overrides: &crate::scene::ModelOverrides,
    ) -> Result<Simulation, LoadError> {
        let timestep = Some(1.0 / rates.physics_hz);
        let scene = Scene::load_with_overrides(file, timestep, overrides)?;
        let mut sim = Simulation::new(scene, rates)?;
        if overrides.mismatch.is_some() {
            let nominal = Scene::load_with_overrides(file, timestep, &overrides.nominal())?;
            let nv = nominal.model().ffi().nv as usize;
            sim.belief = Some(Belief {
                scene: nominal,
                bias: vec![0.0; nv],
            });
            sim.reset();
        }
        Ok(sim)
    }

    /// Wraps a scene whose timestep is `1 / rates.physics_hz`, resets it to the home
    /// keyframe and computes the forward dynamics once.
    pub fn new(scene: Scene, rates: Rates) -> Result<Simulation, LoadError> {
        let substeps = rates.substeps()?;
        let timestep = scene.model().opt().timestep;
        if (timestep * rates.physics_hz - 1.0).abs() > 1e-9 {
            return Err(LoadError::Timestep {
                file: scene.file.clone(),
                timestep,
                physics_hz: rates.physics_hz,
            });
        }
        let nv = scene.model().ffi().nv as usize;
        let mut sim = Simulation {
            scene,
            substeps,
            control_dt: 1.0 / rates.control_hz,
            nv,
            jacp: vec![0.0; 3 * nv],
            jacr: vec![0.0; 3 * nv],
            full_mass: vec![0.0; nv * nv],
            belief: None,
        };
        sim.reset();
        Ok(sim)
    }

    /// The scene (model, data and resolved indices).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Resolved indices.
    pub fn ids(&self) -> &SceneIds {
        &self.scene.ids
    }

    /// The tool's centre of mass and the tool-centre point, both in the wrist sensor's
    /// frame (m), at the current state (the pad's spring at its present extension): the
    /// facts a robot's tool configuration holds (a Franka's load `F_x_Cload`, `F_T_EE`).
    /// Where the simulated arm differs from the controller's model, these are the model's.
    pub fn tool_geometry(&self) -> (Vector3<f64>, Vector3<f64>) {
        let scene = self.belief.as_ref().map_or(&self.scene, |b| &b.scene);
        let ids = &scene.ids;
        let data = &scene.data;
        let sensor = site_pose(data, ids.wrist_site);
        let com = Point3::from(vec3(&data.subtree_com()[ids.tool_body], 0));
        let tcp = Point3::from(site_pose(data, ids.tcp_site).translation.vector);
        (
            sensor.inverse_transform_point(&com).coords,
            sensor.inverse_transform_point(&tcp).coords,
        )
    }

    /// Control period (s).
    pub fn control_dt(&self) -> f64 {
        self.control_dt
    }

    /// Physics steps per control period.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.scene.data.time()
    }

    /// Resets to the home keyframe (arm posture, surface joints) and runs `mj_forward`.
    pub fn reset(&mut self) {
        let key = self.scene.ids.home_key;
        self.scene
            .data
            .reset_keyframe(key)
            .expect("home keyframe was resolved at load time");
        self.scene.data.forward();
        self.place_board();
        if let Some(b) = &mut self.belief {
            b.scene
                .data
                .reset_keyframe(key)
                .expect("the controller's model has the same keyframes");
            b.scene.data.forward();
        }
    }

    /// Sets the arm's joint positions (rad) with zero velocity, then `mj_forward`.
    pub fn set_arm_posture(&mut self, q: &JointVector) {
        let adr = self.scene.ids.arm_qpos;
        let dof = self.scene.ids.arm_dof;
        let qpos = self.scene.data.qpos_mut();
        for i in 0..ARM_DOF {
            qpos[adr[i]] = q[i];
        }
        let qvel = self.scene.data.qvel_mut();
        for i in 0..ARM_DOF {
            qvel[dof[i]] = 0.0;
        }
        self.scene.data.forward();
    }

    /// Sets the holding arm's joint positions (rad) at rest and the board in its grip; then
    /// `mj_forward`. Nothing without a holding arm.
    pub fn set_holder_posture(&mut self, q: &JointVector) {
        let Some(h) = self.scene.ids.holder else {
            return;
        };
        let qpos = self.scene.data.qpos_mut();
        for i in 0..ARM_DOF {
            qpos[h.arm_qpos[i]] = q[i];
        }
        let qvel = self.scene.data.qvel_mut();
        for i in 0..ARM_DOF {
            qvel[h.arm_dof[i]] = 0.0;
        }
        self.scene.data.forward();
        self.place_board();
    }

    /// Places the surface at `tilt` (rad, about world y) and `shift` (m, along its normal)
    /// with zero velocity, and sets both servo targets there; then `mj_forward`.
    /// A scene without a rig (the board in a holding arm's hand) has nothing to place: the
    /// call does nothing there (the scenario refuses a rig motion for such a scene).
    pub fn place_surface(&mut self, tilt: f64, shift: f64) {
        let Some(rig) = self.scene.ids.rig else {
            return;
        };
        let qpos = self.scene.data.qpos_mut();
        qpos[rig.tilt_qpos] = tilt;
        qpos[rig.shift_qpos] = shift;
        self.set_surface_servo(tilt, shift);
        self.scene.data.forward();
    }

    /// Servo targets of the surface rig: tilt (rad) and shift (m). The servos move the
    /// surface through its joints, so it has a real velocity for friction. Nothing where
    /// the scene has no rig.
    pub fn set_surface_servo(&mut self, tilt: f64, shift: f64) {
        let Some(rig) = self.scene.ids.rig else {
            return;
        };
        let ctrl = self.scene.data.ctrl_mut();
        ctrl[rig.tilt_servo] = tilt;
        ctrl[rig.shift_servo] = shift;
    }

    /// Fills `out` with the holding arm's state as its own controller reads it (joint
    /// encoders, the bias torques of its model, its tool-centre point and Jacobian) and the
    /// board's true pose. Returns false, filling nothing, where the scene has no holding
    /// arm. Allocates nothing.
    pub fn observe_holder(&mut self, out: &mut HolderState) -> bool {
        let Some(h) = self.scene.ids.holder else {
            return false;
        };
        let data = &self.scene.data;
        read_arm(
            data,
            (&h.arm_qpos, &h.arm_dof, h.tcp_site),
            (&mut self.jacp, &mut self.jacr, self.nv),
            (&mut out.q, &mut out.dq, &mut out.bias),
            (&mut out.tcp, &mut out.jacobian),
        );
        out.board = site_pose(data, self.scene.ids.surface_site);
        true
    }

    /// Writes the holding arm's motor torques (N m), each clipped to its limit; nothing
    /// where the scene has none.
    pub fn apply_holder_torques(&mut self, tau: &JointVector) {
        let Some(h) = self.scene.ids.holder else {
            return;
        };
        let ctrl = self.scene.data.ctrl_mut();
        for i in 0..ARM_DOF {
            ctrl[h.motors[i]] = tau[i].clamp(-h.torque_limits[i], h.torque_limits[i]);
        }
    }

    /// The board's mass (kg) and its centre of mass in the holding arm's tool-centre-point
    /// frame (m) at the present state: the payload its controller carries. `None` without
    /// a holding arm.
    pub fn holder_payload(&self) -> Option<(f64, Vector3<f64>)> {
        let h = self.scene.ids.holder?;
        let data = &self.scene.data;
        let com = Point3::from(vec3(&data.xipos()[h.board_body], 0));
        let tcp = site_pose(data, h.tcp_site);
        Some((
            self.scene.model().body_mass()[h.board_body],
            tcp.inverse_transform_point(&com).coords,
        ))
    }

    /// Puts the board where the grip holds it at the holding arm's present posture, at rest
    /// (the free body's pose from the weld, so an execution starts with no violation).
    fn place_board(&mut self) {
        let Some(h) = self.scene.ids.holder else {
            return;
        };
        let data = &mut self.scene.data;
        let p = data.xpos()[h.tool_body];
        let q = data.xquat()[h.tool_body];
        let tool = Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
        );
        let g = h.grip;
        let grip = Isometry3::from_parts(
            Translation3::new(g[0], g[1], g[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(g[3], g[4], g[5], g[6])),
        );
        let board = tool * grip;
        let r = board.rotation.quaternion();
        let qpos = data.qpos_mut();
        qpos[h.board_qpos..h.board_qpos + 3].copy_from_slice(board.translation.vector.as_slice());
        qpos[h.board_qpos + 3..h.board_qpos + 7].copy_from_slice(&[r.w, r.i, r.j, r.k]);
        data.qvel_mut()[h.board_dof..h.board_dof + 6].fill(0.0);
        data.forward();
    }

    /// Fills `obs` with what the controller may know now. Allocates nothing.
    pub fn observe(&mut self, obs: &mut Observation) {
        let ids = &self.scene.ids;
        let data = &self.scene.data;
        obs.time = data.time();
        read_arm(
            data,
            (&ids.arm_qpos, &ids.arm_dof, ids.tcp_site),
            (&mut self.jacp, &mut self.jacr, self.nv),
            (&mut obs.q, &mut obs.dq, &mut obs.bias),
            (&mut obs.tcp, &mut obs.jacobian),
        );
        obs.tcp_twist = obs.jacobian * obs.dq;
        let held = match &mut self.belief {
            None => data,
            Some(b) => {
                let d = &mut b.scene.data;
                d.qpos_mut().copy_from_slice(data.qpos());
                d.qvel_mut().copy_from_slice(data.qvel());
                // The controller's model at the simulated state: positions, inertias, the
                // joint-space mass matrix (mj_crb), velocities and the bias forces (RNE
                // without acceleration), which is what `qfrc_bias` holds.
                d.kinematics();
                d.com_pos();
                d.crb_comp();
                d.com_vel();
                d.rne_into(false, &mut b.bias);
                for i in 0..ARM_DOF {
                    obs.bias[i] = b.bias[ids.arm_dof[i]];
                }
                &b.scene.data
            }
        };
        held.full_m(&mut self.full_mass)
            .expect("mass buffer sized nv*nv at construction");
        for (r, &dr) in ids.arm_dof.iter().enumerate() {
            for (c, &dc) in ids.arm_dof.iter().enumerate() {
                obs.mass[(r, c)] = self.full_mass[dr * self.nv + dc];
            }
        }
        let s = data.sensordata();
        obs.wrist_force = vec3(s, ids.wrist_force);
        obs.wrist_torque = vec3(s, ids.wrist_torque);
        obs.wrist_frame = site_pose(data, ids.wrist_site).rotation;
        let q = &s[ids.surface_quat..ids.surface_quat + 4];
        obs.surface = SurfaceEstimate {
            pose: Isometry3::from_parts(
                Translation3::from(vec3(s, ids.surface_pos)),
                UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
            ),
            linvel: vec3(s, ids.surface_linvel),
            angvel: vec3(s, ids.surface_angvel),
            stamp: obs.time,
        };
    }

    /// Writes motor torques (N m), each clipped to its limit. Returns how many were clipped.
    pub fn apply_torques(&mut self, tau: &JointVector) -> usize {
        let ids = &self.scene.ids;
        let (motors, limits) = (ids.motors, ids.torque_limits);
        let ctrl = self.scene.data.ctrl_mut();
        let mut clipped = 0;
        for i in 0..ARM_DOF {
            let t = tau[i].clamp(-limits[i], limits[i]);
            if t != tau[i] {
                clipped += 1;
            }
            ctrl[motors[i]] = t;
        }
        clipped
    }

    /// The integration state (`mj_getState` with `mjSTATE_INTEGRATION`: time, positions,
    /// velocities, actuator states, warm start, controls, applied forces): everything
    /// `mj_step` reads, so restoring it replays the same trajectory bit for bit.
    pub fn integration_state(&self) -> Box<[f64]> {
        self.scene
            .data
            .state(mujoco_rs::wrappers::mj_data::MjtState::mjSTATE_INTEGRATION as u32)
    }

    /// Restores a state taken by [`Simulation::integration_state`] of this model.
    pub fn set_integration_state(&mut self, state: &[f64]) {
        self.scene
            .data
            .set_state(
                state,
                mujoco_rs::wrappers::mj_data::MjtState::mjSTATE_INTEGRATION as u32,
            )
            .expect("a state taken from this model has its size");
    }

    /// Every joint position of the model (`qpos`: the arm's joints, the pad's slide, the
    /// rig's hinge and slide), what a renderer needs to draw the present instant again.
    pub fn positions(&self) -> &[f64] {
        self.scene.data.qpos()
    }

    /// Writes the compiled model, with its overrides applied and the drawn-only geoms the
    /// simulation leaves out ([`Scene::drawing`]), as MuJoCo's binary model file (MJB,
    /// readable by the same MuJoCo version: `mj_loadModel`).
    pub fn save_model(&self, path: &std::path::Path) -> std::io::Result<()> {
        let drawing = self
            .scene
            .drawing()
            .map_err(|e| std::io::Error::other(format!("{}: {e}", path.display())))?;
        drawing
            .model()
            .save_to_file(path)
            .map_err(|e| std::io::Error::other(format!("{}: {e}", path.display())))?;
        // `mj_saveModel` reports no write failure of its own.
        match std::fs::metadata(path) {
            Ok(m) if m.len() > 0 => Ok(()),
            _ => Err(std::io::Error::other(format!(
                "{}: MuJoCo wrote no model file",
                path.display()
            ))),
        }
    }

    /// The actuator controls as they are now (motor torques, servo targets).
    pub fn controls(&self) -> &[f64] {
        self.scene.data.ctrl()
    }

    /// Sets every actuator control.
    pub fn set_controls(&mut self, ctrl: &[f64]) {
        self.scene.data.ctrl_mut().copy_from_slice(ctrl);
    }

    /// One control period of bare `mj_step`s: no checks, nothing else (the speed reference
    /// of `cargo xtask bench`).
    pub fn step_bare(&mut self) {
        for _ in 0..self.substeps {
            self.scene.data.step();
        }
    }

    /// Steps the physics for one control period with the current controls.
    /// Returns an error when MuJoCo warns of an unstable simulation.
    ///
    /// Only the period's last step computes the sensors (`mjDSBL_SENSOR` is set for the
    /// steps before it): nothing reads `sensordata` between the controller's ticks, and no
    /// sensor feeds back into the dynamics, so the state is the same to the bit
    /// (`tests/scene.rs::sensors_between_ticks_change_no_state`). At 10 kHz physics under a 1 kHz
    /// controller this spares nine of ten steps' sensor stage, the wrist sensor's
    /// `mj_rnePostConstraint` with it.
    pub fn advance(&mut self) -> Result<(), SimError> {
        let flags = self.scene.data.model_opt().disableflags;
        for step in 1..=self.substeps {
            let last = step == self.substeps;
            self.scene.data.model_opt_mut().disableflags = if last {
                flags
            } else {
                flags | MjtDisableBit::mjDSBL_SENSOR as i32
            };
            self.scene.data.step();
        }
        let data = &self.scene.data;
        let warnings = data.warning();
        for (w, what) in WARNINGS {
            if warnings[w as usize].number > 0 {
                return Err(SimError::Warning {
                    time: data.time(),
                    what,
                });
            }
        }
        if data
            .qpos()
            .iter()
            .chain(data.qvel())
            .any(|x| !x.is_finite())
        {
            return Err(SimError::NonFinite { time: data.time() });
        }
        Ok(())
    }

    /// The radius of the pad's contact face (m): the pad geom's first size (a cylinder's
    /// radius; 0.03 m in `models/wiping_tool.xml`).
    pub fn pad_radius(&self) -> f64 {
        self.scene.model().geom_size()[self.scene.ids.pad_geom][0]
    }

    /// The name of geom `id`, or `a geom of body NAME` when it has none (for messages).
    pub fn geom_name(&self, id: usize) -> String {
        let model = self.scene.model();
        if let Some(name) = model.id_to_name(MjtObjBase::mjOBJ_GEOM, id) {
            return name.to_string();
        }
        let body = model.geom_bodyid()[id] as usize;
        let body = model
            .id_to_name(MjtObjBase::mjOBJ_BODY, body)
            .unwrap_or("(unnamed)");
        format!("a geom of body {body}")
    }

    /// Ground truth of the pad-surface contact (for metrics, never for the controller).
    pub fn contact_truth(&self, last_point: Point3<f64>) -> ContactTruth {
        let ids = &self.scene.ids;
        let data = &self.scene.data;
        let surface_pose = site_pose(data, ids.surface_site);
        let frame_normal = surface_pose.rotation * Vector3::z();
        let mut force = Vector3::zeros();
        let mut weighted = Vector3::zeros();
        let mut weight = 0.0;
        let mut normal_force = 0.0;
        let mut contacts = 0;
        let mut collision = None;
        for (i, c) in data.contact().iter().enumerate() {
            let (g0, g1) = (c.geom[0] as usize, c.geom[1] as usize);
            let pad_first = g0 == ids.pad_geom && g1 == ids.surface_geom;
            let pad_second = g1 == ids.pad_geom && g0 == ids.surface_geom;
            if c.exclude != 0 || c.efc_address < 0 {
                continue;
            }
            if !(pad_first || pad_second) {
                // Only links and the holder collide besides the pad (models/panda_arm.xml).
                collision = Some(if g1 == ids.surface_geom {
                    (g0, g1)
                } else {
                    (g1, g0)
                });
                continue;
            }
            contacts += 1;
            // mj_contactForce: the force in the contact frame, whose rows are the frame's
            // axes (row 0 the normal, from geom[0] toward geom[1]). Rotated into the world
            // it is the force geom[0] exerts on geom[1] (checked against the scene's
            // `contact` sensor by the test `contact_truth_matches_the_contact_sensor`).
            let f = data.contact_force(i);
            let frame = Matrix3::from_row_slice(&c.frame);
            let on_second = frame.transpose() * Vector3::new(f[0], f[1], f[2]);
            let on_pad = if pad_second { on_second } else { -on_second };
            force += on_pad;
            // Row 0 of the contact frame is the surface's own normal at that point (on a
            // curved surface it differs from the surface frame's z): f[0] is the pressure
            // there, friction excluded. A height field's prisms also touch the pad through
            // their side walls (normals square to the frame's z, seen carrying 5 N) and push
            // it sideways: those count in the net force, not as pressure.
            let n_i = Vector3::new(c.frame[0], c.frame[1], c.frame[2]);
            if n_i.dot(&frame_normal).abs() >= 0.5 {
                normal_force += f[0];
            }
            let w = f[0].abs();
            weighted += w * Vector3::new(c.pos[0], c.pos[1], c.pos[2]);
            weight += w;
        }
        let in_contact = weight > 1e-9;
        ContactTruth {
            in_contact,
            contacts,
            force_on_pad: force,
            normal_force,
            point: if in_contact {
                Point3::from(weighted / weight)
            } else {
                last_point
            },
            surface_pose,
            tool_pose: site_pose(data, ids.tcp_site),
            collision,
            rig_tilt_rad: ids.rig.map_or(0.0, |r| data.qpos()[r.tilt_qpos]),
            rig_shift_m: ids.rig.map_or(0.0, |r| data.qpos()[r.shift_qpos]),
            board_deviation: None,
        }
    }
}

/// Reads an arm (its joints at `qpos`/`dof` addresses, its tool-centre point `site`): joint
/// positions, velocities and the model's bias torques, the tool-centre point's pose and
/// its 6 x 7 Jacobian (rows linear then angular), through the `3 x nv` scratch buffers.
fn read_arm<M: ModelType>(
    data: &MjData<M>,
    (qpos_adr, dof, site): (&[usize; ARM_DOF], &[usize; ARM_DOF], usize),
    (jacp, jacr, nv): (&mut [f64], &mut [f64], usize),
    (q, dq, bias): (&mut JointVector, &mut JointVector, &mut JointVector),
    (tcp, jacobian): (&mut Isometry3<f64>, &mut nalgebra::SMatrix<f64, 6, ARM_DOF>),
) {
    let (qpos, qvel, qfrc_bias) = (data.qpos(), data.qvel(), data.qfrc_bias());
    for i in 0..ARM_DOF {
        q[i] = qpos[qpos_adr[i]];
        dq[i] = qvel[dof[i]];
        bias[i] = qfrc_bias[dof[i]];
    }
    *tcp = site_pose(data, site);
    ffi::jac_site_into(data, site, jacp, jacr);
    for (c, &d) in dof.iter().enumerate() {
        for r in 0..3 {
            jacobian[(r, c)] = jacp[r * nv + d];
            jacobian[(r + 3, c)] = jacr[r * nv + d];
        }
    }
}

fn vec3(s: &[f64], adr: usize) -> Vector3<f64> {
    Vector3::new(s[adr], s[adr + 1], s[adr + 2])
}

fn site_pose<M: ModelType>(data: &MjData<M>, site: usize) -> Isometry3<f64> {
    let p = data.site_xpos()[site];
    let m = data.site_xmat()[site];
    let rot = nalgebra::Rotation3::from_matrix_unchecked(Matrix3::from_row_slice(&m));
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}
