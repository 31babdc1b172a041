//! How the simulated physics differs from the MJCF as written, and the rates it runs at:
//! plain data, applied by `control-loop` when it loads a scene.

use controllers::ARM_DOF;

/// Changes to the loaded model's physics, applied before the first step: the pad-surface
/// contact pair's friction and frictional impedance, and the pad's spring. `None` keeps
/// the MJCF's value.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModelOverrides {
    /// Sliding friction coefficient of the pad-surface pair (both tangential directions;
    /// the MJCF's 0.3 is a wet sponge on a smooth surface).
    pub friction: Option<f64>,
    /// `solreffriction` of the pair: time constant (s) and damping ratio. The MJCF's
    /// `0.2 1` is ten times softer than MuJoCo's default `0.02 1`.
    pub solreffriction: Option<[f64; 2]>,
    /// Stiffness of the pad's slide joint `pad_slide` (N/m; the MJCF's 2000 is a sponge).
    pub pad_stiffness_n_per_m: Option<f64>,
    /// Where the surface rig's hinge sits in the world (m): the position of the body
    /// `surface_mount` (the MJCF's `0.55 0 0.55` when absent). Moving it is moving the
    /// workpiece's fixture relative to the robot's base.
    pub rig_pivot_m: Option<[f64; 3]>,
    /// Multiplies the pad's stiffness, after `pad_stiffness_n_per_m` (a pad that is not the
    /// datasheet's).
    pub pad_stiffness_scale: Option<f64>,
    /// Moves the rig's hinge by this much (m, world x y z), after `rig_pivot_m` (a fixture
    /// placed by hand).
    pub rig_pivot_offset_m: Option<[f64; 3]>,
    /// The simulated arm's masses against the model the controller holds (see
    /// [`ModelMismatch`]); `None`: they are the same.
    pub mismatch: Option<ModelMismatch>,
    /// Coulomb friction of the arm's seven joints (N m: MuJoCo's `frictionloss`, a soft
    /// constraint that opposes the joint's motion up to this torque). `None`: the MJCF's 0.
    pub joint_frictionloss_nm: Option<[f64; ARM_DOF]>,
    /// Multiplies the arm joints' viscous damping (the MJCF's 0.5 N m s/rad on joints 1-4,
    /// 0.2 on 5-7). `None`: 1.
    pub joint_damping_scale: Option<f64>,
}

/// How the simulated arm differs from the model the controller holds (the controller's
/// mass matrix, bias forces and tool load come from the MJCF as written; the physics runs
/// on the changed one). Masses and inertias of a body scale together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelMismatch {
    /// Factor on the mass of the body each arm joint moves (link 1 to 7).
    pub link_mass_scale: [f64; ARM_DOF],
    /// Factor on the mass of every body of the tool (the subtree below the wrist sensor).
    pub tool_mass_scale: f64,
    /// Shift of the tool body's centre of mass (m, in its own frame).
    pub tool_com_shift_m: [f64; 3],
}

impl ModelOverrides {
    /// These overrides without the mass mismatch: the model the controller holds.
    pub fn nominal(&self) -> ModelOverrides {
        ModelOverrides {
            mismatch: None,
            ..*self
        }
    }
}

/// Physics and control rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rates {
    /// Physics rate (Hz): the MuJoCo timestep is its inverse. Typical 1000-2000.
    pub physics_hz: f64,
    /// Control rate (Hz): torques are recomputed this often and held in between.
    /// Must divide `physics_hz`. Typical 500-1000.
    pub control_hz: f64,
}

impl Default for Rates {
    fn default() -> Self {
        Rates {
            physics_hz: 1000.0,
            control_hz: 1000.0,
        }
    }
}

impl Rates {
    /// Physics steps per control period, or an error when the rates do not divide.
    pub fn substeps(&self) -> Result<usize, RatesError> {
        if !(self.physics_hz > 0.0 && self.control_hz > 0.0) {
            return Err(RatesError(*self));
        }
        let n = self.physics_hz / self.control_hz;
        let rounded = n.round();
        if rounded < 1.0 || (n - rounded).abs() > 1e-9 {
            return Err(RatesError(*self));
        }
        Ok(rounded as usize)
    }
}

/// Rates that cannot run: not positive, or a control rate that does not divide the
/// physics rate.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("control_hz ({}) must be positive and divide physics_hz ({})", .0.control_hz, .0.physics_hz)]
pub struct RatesError(pub Rates);
