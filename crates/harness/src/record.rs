//! What the benchmark records: one row per control tick (`timeseries.csv`) and the
//! demonstration's periods (`demonstration.csv`). A tick's record joins what the robot
//! measured, what the controller reported ([`Telemetry`]) and the ground truth, which only
//! the metrics read.

use control_loop::{ContactTruth, Observation};
use controllers::Telemetry;
use nalgebra::{Point3, UnitQuaternion, Vector2, Vector3};
use serde::Serialize;

/// The pad is in contact when MuJoCo's normal contact force is at least this fraction of
/// the target force (5 %: 0.25 N at 5 N, above the realistic wrist sensor's noise, below
/// any force that does work on the surface). Contact loss, first contact and the metric
/// windows all count from it.
pub const CONTACT_FRACTION: f64 = 0.05;

/// One control tick, as written to `timeseries.csv`.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct TickRecord {
    /// Execution (0-based; always 0 for a press scenario).
    pub execution: u32,
    /// Wiping period within the execution: 0 during the approach and the touch-down
    /// period, then 1, 2, ... (always 0 for press).
    pub period: u32,
    /// Simulation time since the start of the execution (s).
    pub t: f64,
    /// Target normal force F_g (N).
    pub force_target: f64,
    /// Normal force from the gravity-compensated wrist sensor, unfiltered (N).
    pub force_sensor: f64,
    /// The same, low-pass filtered: what the force loop uses (N).
    pub force_sensor_filtered: f64,
    /// Ground-truth normal contact force between pad and surface, from MuJoCo (N).
    pub force_contact: f64,
    /// 1 when MuJoCo's normal contact force is at least [`CONTACT_FRACTION`] of the
    /// target, else 0.
    pub in_contact: u8,
    /// Contact point in the surface frame, x (m); the last contact point when not in contact.
    pub contact_x: f64,
    /// Contact point in the surface frame, y (m).
    pub contact_y: f64,
    /// Tool-centre point in the true surface frame, x (m).
    pub tool_x: f64,
    /// Tool-centre point in the true surface frame, y (m).
    pub tool_y: f64,
    /// Tool-centre point in the true surface frame, z (m; negative below the surface).
    pub tool_z: f64,
    /// Tool-centre point in the world, x (m; ground truth).
    pub tool_world_x: f64,
    /// Tool-centre point in the world, y (m).
    pub tool_world_y: f64,
    /// Tool-centre point in the world, z (m).
    pub tool_world_z: f64,
    /// Depth of the impedance target below the perceived surface set by the force loop (m).
    pub target_depth: f64,
    /// Coupling term C of eq. 4 along the normal, pressing positive (K·m; NaN for press):
    /// the learned prediction plus the force controller's correction (eq. 6).
    pub coupling: f64,
    /// The learned part of C: LWPR's prediction at the contact position (K·m).
    pub coupling_predicted: f64,
    /// Desired position of the pattern in the leader frame, x (m; NaN for press).
    pub desired_x: f64,
    /// Desired position, y (m).
    pub desired_y: f64,
    /// Desired position, z (m; along the believed normal, the pattern's state including the
    /// coupling's offset: negative when pressing).
    pub desired_z: f64,
    /// Tangential distance between the tool and the desired position in the leader frame (mm).
    pub path_error_mm: f64,
    /// Tangential distance between the tool in the *true* surface frame and the desired
    /// position (mm, from period 1): the path as drawn on the surface, whatever the
    /// controller believes.
    pub surface_path_error_mm: f64,
    /// How far the controller's surface frame misplaces the pattern's desired point on the
    /// true surface, tangentially (mm, from period 1; NaN without a surface frame): the
    /// desired point `(x, y, 0)` placed by the controller's frame, in the true surface frame,
    /// against the same point placed by the true frame. The leader's error as the path
    /// sees it: `surface_path_error_mm` is about at most `path_error_mm` plus this (the two
    /// frames' tangent planes differ by their tilt).
    pub leader_error_mm: f64,
    /// The same point's height over the true surface (mm, outward positive): the leader's
    /// error along the normal, which the force loop has to take up.
    pub leader_normal_error_mm: f64,
    /// Angle between the pad's axis and the true surface normal (deg).
    pub tilt_error_deg: f64,
    /// Height of the true contact point above the leader frame's plane (m; NaN without
    /// contact or for press): the height profile the coupling term has to learn over u.
    pub surface_height: f64,
    /// Number of joints whose torque was clipped at its limit this tick.
    pub torque_clipped: u8,
    /// Yoshikawa's manipulability of the arm at the tool-centre point,
    /// `sqrt(det(J J^T))` of the 6 x 7 Jacobian (m^3 rad^3 scale; 0 at a singularity).
    pub manipulability: f64,
    /// The surface rig's true tilt about the world y axis (deg): where the rig's servo has
    /// brought it, constant on a still surface.
    pub surface_tilt_deg: f64,
    /// The surface rig's true shift along the surface normal (mm, outward positive).
    pub surface_shift_mm: f64,
    /// The two-arm task: the board's distance from the holding arm's plan (mm; NaN
    /// without a holding arm).
    pub holder_deviation_mm: f64,
    /// Its component along the planned board normal (mm, outward positive: negative where
    /// the pad pushes the board back).
    pub holder_normal_deviation_mm: f64,
    /// The angle between the board and its plan (deg).
    pub holder_deviation_deg: f64,
}

/// Where the episode driver puts each tick's record as it is made: a results file, the
/// metrics ([`crate::metrics::Accumulator`]), a bounded buffer for the plot, or (in tests
/// and user code) a `Vec` of every tick. A pair records into both; `()` drops the ticks.
pub trait RecordSink {
    /// Takes the next tick's record.
    fn record(&mut self, r: &TickRecord);
}

impl RecordSink for Vec<TickRecord> {
    fn record(&mut self, r: &TickRecord) {
        self.push(*r);
    }
}

impl<S: RecordSink> RecordSink for Option<S> {
    fn record(&mut self, r: &TickRecord) {
        if let Some(s) = self {
            s.record(r);
        }
    }
}

impl RecordSink for () {
    fn record(&mut self, _r: &TickRecord) {}
}

impl<S: RecordSink + ?Sized> RecordSink for &mut S {
    fn record(&mut self, r: &TickRecord) {
        (**self).record(r);
    }
}

impl<A: RecordSink, B: RecordSink> RecordSink for (A, B) {
    fn record(&mut self, r: &TickRecord) {
        self.0.record(r);
        self.1.record(r);
    }
}

/// Yoshikawa's manipulability `sqrt(det(J J^T))` of a Jacobian.
pub fn manipulability(jacobian: &controllers::Jacobian) -> f64 {
    (jacobian * jacobian.transpose())
        .determinant()
        .max(0.0)
        .sqrt()
}

impl TickRecord {
    /// A tick's record: the robot's measurement, the controller's telemetry and the
    /// ground truth (contact force and point, the tool in the true surface frame, the pad's
    /// tilt). The path error (tangential, in the controller's surface frame) counts from
    /// period 1; the surface height is the true contact point over the controller's
    /// surface plane.
    pub fn new(
        execution: u32,
        obs: &Observation,
        truth: &ContactTruth,
        telemetry: &Telemetry,
        force_target: f64,
        torque_clipped: usize,
    ) -> TickRecord {
        let contact = truth.point_in_surface();
        let tcp = Point3::from(truth.tool_pose.translation.vector);
        let tool = truth.surface_pose.inverse_transform_point(&tcp);
        let d = &telemetry.desired;
        let (path_error_mm, surface_height, leader_error) = match &telemetry.surface_frame {
            Some(frame) => {
                let leader_error = if telemetry.period > 0 {
                    leader_error_mm(frame, &truth.surface_pose, d.x, d.y)
                } else {
                    (f64::NAN, f64::NAN)
                };
                let tool_leader = frame.inverse_transform_point(&tcp);
                let path = if telemetry.period > 0 {
                    Vector2::new(tool_leader.x - d.x, tool_leader.y - d.y).norm() * 1e3
                } else {
                    f64::NAN
                };
                let height = if truth.normal_force >= CONTACT_FRACTION * force_target {
                    frame.inverse_transform_point(&truth.point).z
                } else {
                    f64::NAN
                };
                (path, height, leader_error)
            }
            None => (f64::NAN, f64::NAN, (f64::NAN, f64::NAN)),
        };
        TickRecord {
            execution,
            period: telemetry.period,
            t: obs.time,
            force_target,
            force_sensor: telemetry.normal_force,
            force_sensor_filtered: telemetry.normal_force_filtered,
            force_contact: truth.normal_force,
            in_contact: (truth.normal_force >= CONTACT_FRACTION * force_target) as u8,
            contact_x: contact.x,
            contact_y: contact.y,
            tool_x: tool.x,
            tool_y: tool.y,
            tool_z: tool.z,
            tool_world_x: tcp.x,
            tool_world_y: tcp.y,
            tool_world_z: tcp.z,
            target_depth: telemetry.target_depth,
            coupling: telemetry.coupling,
            coupling_predicted: telemetry.coupling_predicted,
            desired_x: d.x,
            desired_y: d.y,
            desired_z: d.z,
            path_error_mm,
            surface_path_error_mm: if telemetry.period > 0 {
                Vector2::new(tool.x - d.x, tool.y - d.y).norm() * 1e3
            } else {
                f64::NAN
            },
            leader_error_mm: leader_error.0,
            leader_normal_error_mm: leader_error.1,
            tilt_error_deg: tilt_error_deg(&truth.tool_pose.rotation, &truth.surface_pose),
            surface_height,
            torque_clipped: torque_clipped as u8,
            manipulability: manipulability(&obs.jacobian),
            surface_tilt_deg: truth.rig_tilt_rad.to_degrees(),
            surface_shift_mm: truth.rig_shift_m * 1e3,
            holder_deviation_mm: truth
                .board_deviation
                .map_or(f64::NAN, |d| d.offset_m.norm() * 1e3),
            holder_normal_deviation_mm: truth
                .board_deviation
                .map_or(f64::NAN, |d| d.normal_offset_m * 1e3),
            holder_deviation_deg: truth
                .board_deviation
                .map_or(f64::NAN, |d| d.angle_rad.to_degrees()),
        }
    }
}

/// How far the believed surface frame `believed` misplaces the point `(x, y, 0)` of the
/// surface frame on the true surface `truth`: its tangential distance from `(x, y)` and its
/// height, both in the true surface frame (mm).
pub fn leader_error_mm(
    believed: &nalgebra::Isometry3<f64>,
    truth: &nalgebra::Isometry3<f64>,
    x: f64,
    y: f64,
) -> (f64, f64) {
    let placed = believed.transform_point(&Point3::new(x, y, 0.0));
    let on_surface = truth.inverse_transform_point(&placed);
    (
        Vector2::new(on_surface.x - x, on_surface.y - y).norm() * 1e3,
        on_surface.z * 1e3,
    )
}

/// Angle between the pad's axis (tool z) and the inward true surface normal (deg).
pub fn tilt_error_deg(tool: &UnitQuaternion<f64>, surface: &nalgebra::Isometry3<f64>) -> f64 {
    let axis = tool * Vector3::z();
    let inward = -(surface.rotation * Vector3::z());
    axis.dot(&inward).clamp(-1.0, 1.0).acos().to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3};

    /// A believed frame shifted by (1, 2, 3) mm in the true frame misplaces every point by
    /// sqrt(5) mm along the surface and 3 mm above it; one turned by a small angle θ about
    /// the normal misplaces the point at radius r by r θ tangentially and not at all in
    /// height; both invariant under a rigid motion of the two frames together.
    #[test]
    fn the_leader_error_is_the_misplacement_of_the_desired_point() {
        let truth = Isometry3::from_parts(
            Translation3::new(0.5, -0.1, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7),
        );
        let shifted = truth * Translation3::new(1e-3, 2e-3, 3e-3);
        let (t, n) = leader_error_mm(&shifted, &truth, 0.04, -0.02);
        assert!(
            (t - 5f64.sqrt()).abs() < 1e-9 && (n - 3.0).abs() < 1e-9,
            "{t} {n}"
        );
        let theta = 1e-3;
        let turned = truth * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta);
        let (t, n) = leader_error_mm(&turned, &truth, 0.05, 0.0);
        assert!(
            (t - 0.05 * theta * 1e3).abs() < 1e-6 && n.abs() < 1e-9,
            "{t} {n}"
        );
        let motion = Isometry3::from_parts(
            Translation3::new(-0.2, 0.4, 0.1),
            UnitQuaternion::from_euler_angles(-0.5, 0.1, 1.2),
        );
        let (t2, n2) = leader_error_mm(&(motion * turned), &(motion * truth), 0.05, 0.0);
        assert!((t2 - t).abs() < 1e-9 && (n2 - n).abs() < 1e-9);
    }
}
