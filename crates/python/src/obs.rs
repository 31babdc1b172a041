//! What a Python controller sees: the observation a Rust controller gets (the robot's own
//! measurements through the scenario's sensor models, never the simulation), poses, and
//! the robot's and the task's fixed facts. Every array is a fresh numpy array, so a policy
//! may keep it.

use nalgebra::{Isometry3, Point3, SMatrix, Translation3, UnitQuaternion, Vector3};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A fresh 1-D array of `v`.
pub(crate) fn vector<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A fresh C-ordered 2-D array of `m`.
pub(crate) fn matrix<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &SMatrix<f64, R, C>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    vector(py, rows(m).as_flattened()).reshape([R, C])
}

/// A quaternion as `[w, x, y, z]`.
pub(crate) fn quaternion(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// `N` floats from a numpy array or a Python sequence, or an error naming `what`.
pub(crate) fn floats<const N: usize>(v: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; N]> {
    if let Ok(a) = v.extract::<PyReadonlyArray1<'_, f64>>() {
        if let Ok(s) = a.as_slice() {
            return s.try_into().map_err(|_| {
                PyValueError::new_err(format!("{what}: {N} numbers expected, got {}", s.len()))
            });
        }
    }
    let list: Vec<f64> = v
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{what}: {N} numbers expected")))?;
    let n = list.len();
    list.try_into()
        .map_err(|_| PyValueError::new_err(format!("{what}: {N} numbers expected, got {n}")))
}

/// A rigid pose in the world (nalgebra's `Isometry3`): a position (m) and an orientation.
/// Its operations are the Rust ones (`transform_point`, `rotate`, `*`), so a Python
/// controller that composes poses with them computes what a Rust one does, to the bit.
#[pyclass(name = "Pose", module = "ccdmp_bench", frozen, from_py_object)]
#[derive(Clone, Copy)]
pub struct Pose(pub Isometry3<f64>);

#[pymethods]
impl Pose {
    /// A pose from a position `[x, y, z]` (m) and a quaternion `[w, x, y, z]` (normalised).
    #[new]
    #[pyo3(signature = (position = None, quaternion = None))]
    fn new(
        position: Option<&Bound<'_, PyAny>>,
        quaternion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Pose> {
        let p = position
            .map(|p| floats::<3>(p, "position"))
            .transpose()?
            .unwrap_or([0.0; 3]);
        let q = quaternion
            .map(|q| floats::<4>(q, "quaternion"))
            .transpose()?
            .unwrap_or([1.0, 0.0, 0.0, 0.0]);
        let rotation =
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
        Ok(Pose(Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            rotation,
        )))
    }

    /// This pose's orientation at `position` (m).
    fn at(&self, position: &Bound<'_, PyAny>) -> PyResult<Pose> {
        let p = floats::<3>(position, "position")?;
        Ok(Pose(Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            self.0.rotation,
        )))
    }

    /// The position (m).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.0.translation.vector.as_slice())
    }

    /// The orientation as a quaternion `[w, x, y, z]`.
    #[getter]
    fn quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &quaternion(&self.0.rotation))
    }

    /// The orientation as a 3×3 rotation matrix.
    #[getter]
    fn rotation_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, self.0.rotation.to_rotation_matrix().matrix())
    }

    /// The pose's z axis in the world (a surface frame's outward normal).
    #[getter]
    fn z_axis<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, (self.0.rotation * Vector3::z()).as_slice())
    }

    /// A point given in this frame, in the world: `R p + t`.
    fn transform_point<'py>(
        &self,
        py: Python<'py>,
        p: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = floats::<3>(p, "point")?;
        Ok(vector(py, (self.0 * Point3::from(p)).coords.as_slice()))
    }

    /// A world point in this frame: `R^T (p - t)`.
    fn inverse_transform_point<'py>(
        &self,
        py: Python<'py>,
        p: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = floats::<3>(p, "point")?;
        Ok(vector(
            py,
            self.0
                .inverse_transform_point(&Point3::from(p))
                .coords
                .as_slice(),
        ))
    }

    /// A vector given in this frame, in the world: `R v`.
    fn rotate<'py>(
        &self,
        py: Python<'py>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let v = floats::<3>(v, "vector")?;
        Ok(vector(py, (self.0.rotation * Vector3::from(v)).as_slice()))
    }

    /// The inverse pose.
    fn inverse(&self) -> Pose {
        Pose(self.0.inverse())
    }

    fn __mul__(&self, other: &Pose) -> Pose {
        Pose(self.0 * other.0)
    }

    fn __repr__(&self) -> String {
        let t = self.0.translation.vector;
        let q = quaternion(&self.0.rotation);
        format!(
            "Pose(position=[{}, {}, {}], quaternion=[{}, {}, {}, {}])",
            t.x, t.y, t.z, q[0], q[1], q[2], q[3]
        )
    }
}

/// What the controller knows at one control tick (the Rust `controllers::Observation`):
/// joint state, the model's terms, the raw wrist reading, the perceived surface. Ground
/// truth has no field here.
#[pyclass(name = "Observation", module = "ccdmp_bench", frozen)]
#[derive(Clone)]
pub struct PyObservation(pub controllers::Observation);

#[pymethods]
impl PyObservation {
    /// Robot clock (s).
    #[getter]
    fn time(&self) -> f64 {
        self.0.time
    }
    /// Joint positions (rad), 7.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.0.q.as_slice())
    }
    /// Joint velocities (rad/s), 7.
    #[getter]
    fn dq<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.0.dq.as_slice())
    }
    /// Tool-centre-point pose in the world (forward kinematics of the encoders).
    #[getter]
    fn tcp(&self) -> Pose {
        Pose(self.0.tcp)
    }
    /// Tool-centre-point twist in the world: linear (m/s) then angular (rad/s), 6.
    #[getter]
    fn tcp_twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.0.tcp_twist.as_slice())
    }
    /// Tool-centre-point Jacobian (world frame), 6×7.
    #[getter]
    fn jacobian<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.0.jacobian)
    }
    /// Joint-space mass matrix (kg m²), 7×7: the controller's model of the arm.
    #[getter]
    fn mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.0.mass)
    }
    /// Gravity, Coriolis and centrifugal joint torques (N m), 7.
    #[getter]
    fn bias<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.0.bias.as_slice())
    }
    /// Wrist force reading in the sensor frame (N), raw (the tool's weight included).
    #[getter]
    fn wrist_force<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.0.wrist_force.as_slice())
    }
    /// Wrist torque reading in the sensor frame (N m), raw.
    #[getter]
    fn wrist_torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.0.wrist_torque.as_slice())
    }
    /// Orientation of the wrist sensor frame in the world (a pose at the origin).
    #[getter]
    fn wrist_frame(&self) -> Pose {
        Pose(Isometry3::from_parts(
            Translation3::identity(),
            self.0.wrist_frame,
        ))
    }
    /// The perceived surface frame in the world (origin on the surface, z the outward
    /// normal), as the tracker (or a frozen belief) reports it.
    #[getter]
    fn surface(&self) -> Pose {
        Pose(self.0.surface.pose)
    }
    /// The perceived surface's outward normal in the world.
    #[getter]
    fn surface_normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.0.surface.normal().as_slice())
    }
    /// The perceived surface's linear velocity (m/s), world.
    #[getter]
    fn surface_linvel<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.0.surface.linvel.as_slice())
    }
    /// The perceived surface's angular velocity (rad/s), world.
    #[getter]
    fn surface_angvel<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.0.surface.angvel.as_slice())
    }
    /// When the surface estimate was taken (s, robot clock).
    #[getter]
    fn surface_stamp(&self) -> f64 {
        self.0.surface.stamp
    }

    /// The observation as a dict of fresh arrays (the Gymnasium environment's observation;
    /// the keys and shapes of [`each_part`]).
    pub(crate) fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let mut result = Ok(());
        each_part(&self.0, |key, shape, values| {
            if result.is_ok() {
                result = vector(py, values)
                    .reshape(shape)
                    .and_then(|a| d.set_item(key, a));
            }
        });
        result.map(|()| d)
    }
}

/// The environment's observation of `o`, entry by entry: its key, its shape, its values
/// in C order (quaternions `[w, x, y, z]`; `surface_age` is the time since the surface
/// estimate was taken). Nothing is allocated: a matrix is laid out row by row on the stack.
pub(crate) fn each_part(
    o: &controllers::Observation,
    mut f: impl FnMut(&'static str, &[usize], &[f64]),
) {
    let mut v = |key, values: &[f64]| f(key, &[values.len()], values);
    let s = &o.surface;
    v("q", o.q.as_slice());
    v("dq", o.dq.as_slice());
    v("bias", o.bias.as_slice());
    v("tcp_position", o.tcp.translation.vector.as_slice());
    v("tcp_quaternion", &quaternion(&o.tcp.rotation));
    v("tcp_twist", o.tcp_twist.as_slice());
    v("wrist_force", o.wrist_force.as_slice());
    v("wrist_torque", o.wrist_torque.as_slice());
    v("wrist_quaternion", &quaternion(&o.wrist_frame));
    v("surface_position", s.pose.translation.vector.as_slice());
    v("surface_quaternion", &quaternion(&s.pose.rotation));
    v("surface_linvel", s.linvel.as_slice());
    v("surface_angvel", s.angvel.as_slice());
    v("surface_age", &[o.time - s.stamp]);
    v("time", &[o.time]);
    f("mass", &[7, 7], rows(&o.mass).as_flattened());
    f("jacobian", &[6, 7], rows(&o.jacobian).as_flattened());
}

/// `m`'s entries row by row (nalgebra stores columns first).
fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> [[f64; C]; R] {
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

/// What the robot tells a controller once (the Rust `controllers::RobotInfo`).
#[pyclass(name = "RobotInfo", module = "ccdmp_bench", frozen, get_all)]
#[derive(Clone)]
pub struct PyRobotInfo {
    /// Control period (s).
    pub control_dt: f64,
    /// Mass below the wrist sensor (kg).
    pub tool_mass: f64,
    /// Gravity in the world (m/s²).
    pub gravity: [f64; 3],
    /// Centre of mass below the wrist sensor, in the sensor frame (m).
    pub tool_com: [f64; 3],
    /// The tool-centre point in the wrist sensor's frame (m).
    pub tcp_offset: [f64; 3],
    /// The arm's joint torque limits (N m), 7: the robot clips commands to them.
    pub torque_limits: [f64; 7],
}

impl PyRobotInfo {
    pub(crate) fn new(r: &controllers::RobotInfo, torque_limits: [f64; 7]) -> PyRobotInfo {
        PyRobotInfo {
            control_dt: r.control_dt,
            tool_mass: r.tool_mass,
            gravity: r.gravity.into(),
            tool_com: r.tool_com.into(),
            tcp_offset: r.tcp_offset.into(),
            torque_limits,
        }
    }

    pub(crate) fn rust(&self) -> controllers::RobotInfo {
        controllers::RobotInfo {
            control_dt: self.control_dt,
            tool_mass: self.tool_mass,
            gravity: Vector3::from(self.gravity),
            tool_com: Vector3::from(self.tool_com),
            tcp_offset: Vector3::from(self.tcp_offset),
        }
    }
}

/// What the scenario asks of a controller: its force, its length and its timing.
#[pyclass(module = "ccdmp_bench", frozen, get_all)]
#[derive(Clone)]
pub struct TaskInfo {
    /// The scenario's name.
    pub scenario: String,
    /// Target normal force (N).
    pub force_target_n: f64,
    /// The safety layer's limit on the filtered wrist force (N), if any.
    pub force_limit_n: Option<f64>,
    /// Executions of the task (learning happens between them).
    pub executions: usize,
    /// Control ticks per execution.
    pub ticks_per_execution: usize,
    /// The approach's length (s).
    pub approach_time_s: f64,
    /// The wrist filter's cut-off the scenario gives its methods (Hz).
    pub lowpass_hz: f64,
    /// The wiping pattern's period (s); `None` for a press task.
    pub period_s: Option<f64>,
    /// Counted periods per execution (wiping), after the touch-down period.
    pub periods: Option<usize>,
    /// The impedance gains the scenario gives its methods: translational (N/m) and
    /// rotational (N m/rad) stiffness, damping ratio, null-space stiffness and damping.
    pub impedance: [f64; 5],
}

impl TaskInfo {
    pub(crate) fn new(ready: &harness::Ready) -> TaskInfo {
        let sc = &ready.scenario.scenario;
        let g = sc.impedance.gains();
        TaskInfo {
            scenario: ready.scenario.name.clone(),
            force_target_n: ready.task.force_target_n,
            force_limit_n: ready.task.force_limit_n,
            executions: ready.task.executions,
            ticks_per_execution: ready.task.ticks_per_execution,
            approach_time_s: sc.scene.approach_time_s,
            lowpass_hz: sc.wrist.lowpass_hz,
            period_s: sc.wiping().map(|w| w.period_s),
            periods: sc.wiping().map(|w| w.periods),
            impedance: [
                g.translational_stiffness,
                g.rotational_stiffness,
                g.damping_ratio,
                g.nullspace_stiffness,
                g.nullspace_damping,
            ],
        }
    }
}
