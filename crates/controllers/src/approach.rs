//! The approach from the start pose to above the first contact point, shared by the
//! controllers.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::Tare;

/// The fraction of the approach done after control tick `tick` (0-based) of an approach of
/// `approach_ticks`: the arm holds its start pose while the wrist sensor is tared
/// ([`Tare::window`]), then moves.
pub fn approach_fraction(tick: usize, approach_ticks: usize) -> f64 {
    let hold = Tare::window(approach_ticks);
    let moving = approach_ticks.saturating_sub(hold).max(1);
    (tick + 1).saturating_sub(hold) as f64 / moving as f64
}

/// Minimum-jerk blend 0 -> 1 over `s` in [0, 1].
fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// The pose at fraction `s` (0..1, minimum jerk) of the way from `start` to `end_position`
/// with orientation `end_rotation` (position lerp, orientation slerp).
pub fn approach_pose(
    start: &Isometry3<f64>,
    end_position: &Point3<f64>,
    end_rotation: &UnitQuaternion<f64>,
    s: f64,
) -> Isometry3<f64> {
    let s = min_jerk(s);
    let pos = start.translation.vector.lerp(&end_position.coords, s);
    Isometry3::from_parts(
        Translation3::from(pos),
        start.rotation.slerp(end_rotation, s),
    )
}

/// The pad's axis against the surface: the smallest rotation from the tool's start
/// orientation that turns its z axis onto `-normal`.
pub fn aligned_orientation(
    tool: &UnitQuaternion<f64>,
    normal: &Vector3<f64>,
) -> UnitQuaternion<f64> {
    let axis = tool * Vector3::z();
    let align = UnitQuaternion::rotation_between(&axis, &-normal).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    align * tool
}
