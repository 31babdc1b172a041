//! The Rust building blocks a Python controller may use, so that it computes what a Rust
//! controller built from them computes, to the bit: the wrist's gravity compensation, the
//! first-order low-pass filter, the Cartesian impedance law and the approach.

use controllers::{
    CartesianImpedance, ImpedanceGains, JointVector, LowPass, PoseTarget, Tare, WristCompensation,
};
use nalgebra::{Point3, Vector3, Vector6};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::obs::{floats, vector, Pose, PyObservation, PyRobotInfo};

/// The wrist reading compensated for the tool's weight (the Rust
/// `controllers::WristCompensation`): the normal force a method presses with.
#[pyclass(name = "WristCompensation", module = "ccdmp_bench")]
pub struct PyWristCompensation(WristCompensation);

#[pymethods]
impl PyWristCompensation {
    /// The compensation for the tool of `robot`.
    #[new]
    fn new(robot: &PyRobotInfo) -> PyWristCompensation {
        PyWristCompensation(WristCompensation::from_robot(&robot.rust()))
    }

    /// The normal force (N, pressing positive) the raw wrist reading of `obs` shows
    /// along `normal` (the perceived surface's outward normal when not given).
    #[pyo3(signature = (obs, normal = None))]
    fn normal_force(
        &self,
        obs: &PyObservation,
        normal: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<f64> {
        let o = &obs.0;
        let n = match normal {
            Some(n) => Vector3::from(floats::<3>(n, "normal")?),
            None => o.surface.normal(),
        };
        Ok(self.0.normal_force(&o.wrist_force, &o.wrist_frame, &n))
    }
}

/// The wrist sensor's tare at rest before the approach (the Rust `controllers::Tare`, as
/// every shipped method does it): while the arm holds its start pose for the first
/// [`Tare::TICKS`] ticks (at most half the approach), the readings minus the tool's expected
/// weight are averaged, and the average becomes the compensation's bias.
#[pyclass(name = "Tare", module = "ccdmp_bench")]
#[derive(Default)]
pub struct PyTare(Tare);

#[pymethods]
impl PyTare {
    /// A tare that has seen nothing.
    #[new]
    fn new() -> PyTare {
        PyTare::default()
    }

    /// The ticks the arm holds still for the tare in an approach of `approach_ticks`.
    #[staticmethod]
    fn window(approach_ticks: usize) -> usize {
        Tare::window(approach_ticks)
    }

    /// Feeds tick `tick`'s readings (of an approach of `approach_ticks`) into the tare,
    /// which sets `compensation`'s bias at the window's end, then returns the normal force
    /// (N) along `normal` (the perceived surface's when not given) from the tared reading.
    #[pyo3(signature = (compensation, tick, approach_ticks, obs, normal = None))]
    fn normal_force(
        &mut self,
        compensation: &mut PyWristCompensation,
        tick: usize,
        approach_ticks: usize,
        obs: &PyObservation,
        normal: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<f64> {
        let n = match normal {
            Some(n) => Vector3::from(floats::<3>(n, "normal")?),
            None => obs.0.surface.normal(),
        };
        Ok(self
            .0
            .normal_force(&mut compensation.0, (tick, approach_ticks), &obs.0, &n))
    }
}

/// A first-order low-pass filter (the Rust `controllers::LowPass`).
#[pyclass(name = "LowPass", module = "ccdmp_bench")]
pub struct PyLowPass(LowPass);

#[pymethods]
impl PyLowPass {
    /// A filter of cut-off `cutoff_hz` (Hz) sampled every `dt` (s).
    #[new]
    fn new(cutoff_hz: f64, dt: f64) -> PyLowPass {
        PyLowPass(LowPass::new(cutoff_hz, dt))
    }

    /// Filters the next sample; the first passes through.
    fn update(&mut self, x: f64) -> f64 {
        self.0.update(x)
    }
}

/// The Cartesian impedance law of the shipped methods (the Rust
/// `controllers::CartesianImpedance`): joint torques, gravity and Coriolis compensation
/// included, that pull the tool-centre point toward a target pose.
#[pyclass(name = "CartesianImpedance", module = "ccdmp_bench", frozen)]
pub struct PyCartesianImpedance(CartesianImpedance);

#[pymethods]
impl PyCartesianImpedance {
    /// The law holding `posture` (rad, 7) in the null space, with `gains`
    /// (`TaskInfo.impedance`'s five: translational and rotational stiffness, damping
    /// ratio, null-space stiffness and damping) or the default ones.
    #[new]
    #[pyo3(signature = (posture, gains = None))]
    fn new(posture: &Bound<'_, PyAny>, gains: Option<[f64; 5]>) -> PyResult<PyCartesianImpedance> {
        let q = JointVector::from(floats::<7>(posture, "posture")?);
        let gains = gains.map_or_else(ImpedanceGains::default, |g| ImpedanceGains {
            translational_stiffness: g[0],
            rotational_stiffness: g[1],
            damping_ratio: g[2],
            nullspace_stiffness: g[3],
            nullspace_damping: g[4],
        });
        Ok(PyCartesianImpedance(CartesianImpedance::new(gains, q)))
    }

    /// Joint torques (N m, 7) toward `pose` moving at `twist` (linear m/s then angular
    /// rad/s, world) with `acceleration` fed forward, given the observation `obs`.
    #[pyo3(signature = (obs, pose, twist = None, acceleration = None))]
    fn torques<'py>(
        &self,
        py: Python<'py>,
        obs: &PyObservation,
        pose: &Pose,
        twist: Option<&Bound<'py, PyAny>>,
        acceleration: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let six = |v: Option<&Bound<'py, PyAny>>, what| {
            v.map(|v| floats::<6>(v, what).map(Vector6::from))
                .transpose()
                .map(Option::unwrap_or_default)
        };
        let mut target = PoseTarget::at_rest(pose.0);
        target.twist = six(twist, "twist")?;
        target.acceleration = six(acceleration, "acceleration")?;
        let mut tau = JointVector::zeros();
        self.0.torques_into(&obs.0, &target, &mut tau);
        Ok(vector(py, tau.as_slice()))
    }
}

/// The approach's pose at fraction `s` (0..1, minimum jerk) of the way from `start` to
/// `end_position` (m) with the orientation of `end_rotation` (the Rust
/// `controllers::approach::approach_pose`).
#[pyfunction]
pub fn approach_pose(
    start: &Pose,
    end_position: &Bound<'_, PyAny>,
    end_rotation: &Pose,
    s: f64,
) -> PyResult<Pose> {
    let end = Point3::from(floats::<3>(end_position, "end_position")?);
    Ok(Pose(controllers::approach::approach_pose(
        &start.0,
        &end,
        &end_rotation.0.rotation,
        s,
    )))
}

/// The pad's axis against the surface: the smallest rotation of the orientation of `tool`
/// that turns its z axis onto `-normal` (a pose at the origin; the Rust
/// `controllers::approach::aligned_orientation`).
#[pyfunction]
pub fn aligned_orientation(tool: &Pose, normal: &Bound<'_, PyAny>) -> PyResult<Pose> {
    let n = Vector3::from(floats::<3>(normal, "normal")?);
    let r = controllers::approach::aligned_orientation(&tool.0.rotation, &n);
    Ok(Pose(nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::identity(),
        r,
    )))
}
