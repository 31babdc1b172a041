//! The movement primitives every wiping method learns once from the demonstration: the
//! periodic pattern (eq. 1, von Mises basis) and the setting-point motion (eq. 1-2,
//! discrete), both in the surface plane.

use cc_dmp::{
    Demonstration, DiscreteDmp, DiscreteDmpConfig, PeriodicDmp, PeriodicDmpConfig, SpatialScaling,
};
use nalgebra::{DMatrix, Vector3};

use super::pattern;
use crate::ControllerError;

/// Shortest and longest demonstration period searched for (s).
pub const PERIOD_SEARCH_S: (f64, f64) = (0.3, 3.0);

/// One period found in the demonstration (the amplitude profile of the human motion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemoPeriod {
    /// Start (s, demonstration time).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
    /// RMS radius of the pattern in this period (m).
    pub amplitude_m: f64,
}

/// The primitives learned from one demonstration, scaled to an execution period and
/// amplitude.
#[derive(Debug, Clone)]
pub struct WipingPrimitives {
    /// The periods found in the demonstration.
    pub demonstration: Vec<DemoPeriod>,
    /// The demonstration's mean period (s).
    pub demonstrated_period_s: f64,
    /// The periodic pattern, in the surface plane (z = 0), at the execution period and
    /// amplitude.
    pub pattern: PeriodicDmp,
    /// The pattern's first point (m, surface frame).
    pub pattern_start: Vector3<f64>,
    /// The pattern's velocity at its first point (m/s).
    pub pattern_start_velocity: Vector3<f64>,
    /// The setting-point DMP learned from the demonstration's anchor motion, as
    /// demonstrated (for a path in the demonstration's own direction).
    pub anchor: DiscreteDmp,
    /// The demonstration's anchor motion (z = 0), from which [`WipingPrimitives::setting_point`]
    /// learns the DMP for a path in another direction.
    pub anchor_demonstration: Demonstration,
}

impl WipingPrimitives {
    /// Learns the primitives from `demo` (CSV `t,x,y,z`, x and y in the surface plane) and
    /// scales the pattern to `period_s` (s) and RMS radius `amplitude_m` (m).
    pub fn learn(
        demo: &Demonstration,
        period_s: f64,
        amplitude_m: f64,
    ) -> Result<WipingPrimitives, ControllerError> {
        let ex = pattern::extract(demo, PERIOD_SEARCH_S.0, PERIOD_SEARCH_S.1)?;
        // The pattern lives in the surface plane; pressing is the coupling term's job.
        let mut in_plane = ex.normalised.positions().clone();
        in_plane.row_mut(2).fill(0.0);
        let pattern_demo = Demonstration::new(ex.normalised.times().to_vec(), in_plane)?;
        let mut pattern = PeriodicDmp::from_demonstration(
            &pattern_demo,
            ex.period_s,
            PeriodicDmpConfig::default(),
        );
        pattern.set_period(period_s);
        pattern.set_amplitude(amplitude_m);
        let (vel, _) = pattern_demo.derivatives();
        let p0 = pattern_demo.positions().column(0);
        let time_scale = ex.period_s / period_s;
        let pattern_start = Vector3::new(p0[0], p0[1], 0.0) * amplitude_m;
        let pattern_start_velocity =
            Vector3::new(vel[(0, 0)], vel[(1, 0)], 0.0) * (amplitude_m * time_scale);

        // The setting-point motion from the anchor where its window is a full period: at
        // the demonstration's ends the cut window pulls the average toward the first or last
        // half circle, a jump of up to the pattern's radius that the DMP's spatial scaling
        // would magnify into an overshoot of the path (measured: 4.5 cm past both ends).
        let (lo, hi) = ex.anchor_span;
        let mut anchor_path: DMatrix<f64> = ex.anchor.columns(lo, hi - lo + 1).into_owned();
        anchor_path.row_mut(2).fill(0.0);
        let t0 = demo.times()[lo];
        let anchor_times = demo.times()[lo..=hi].iter().map(|t| t - t0).collect();
        let anchor_demo = Demonstration::new(anchor_times, anchor_path)?;
        let anchor = DiscreteDmp::from_demonstration(&anchor_demo, anchor_config());
        let demonstration = ex
            .periods
            .iter()
            .zip(&ex.amplitudes)
            .map(|(&(start_s, end_s), &amplitude_m)| DemoPeriod {
                start_s,
                end_s,
                amplitude_m,
            })
            .collect();
        Ok(WipingPrimitives {
            demonstration,
            demonstrated_period_s: ex.period_s,
            pattern,
            pattern_start,
            pattern_start_velocity,
            anchor,
            anchor_demonstration: anchor_demo,
        })
    }

    /// The setting-point DMP for a path from `start` to `end` (surface frame, m): the
    /// demonstrated anchor motion turned in the surface plane so that its start-to-end
    /// direction is the path's, then learned (the DMP's amplitude scaling stretches a
    /// shape but cannot turn it: a path against the demonstrated drift would be pushed the
    /// demonstrated way, measured 5 cm past the start of a reversed path). Learns once per
    /// execution; allocates.
    pub fn setting_point(&self, start: &Vector3<f64>, end: &Vector3<f64>) -> DiscreteDmp {
        let pos = self.anchor_demonstration.positions();
        let n = pos.ncols();
        let demo_dir = Vector3::new(
            pos[(0, n - 1)] - pos[(0, 0)],
            pos[(1, n - 1)] - pos[(1, 0)],
            0.0,
        );
        let path_dir = Vector3::new(end.x - start.x, end.y - start.y, 0.0);
        if demo_dir.norm() < 1e-9 || path_dir.norm() < 1e-9 {
            return self.anchor.clone();
        }
        let turn =
            nalgebra::Rotation3::rotation_between(&demo_dir, &path_dir).unwrap_or_else(|| {
                nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
            });
        let mut turned = pos.clone();
        for k in 0..n {
            let p = turn * Vector3::new(pos[(0, k)], pos[(1, k)], 0.0);
            turned[(0, k)] = p.x;
            turned[(1, k)] = p.y;
        }
        let demo = Demonstration::new(self.anchor_demonstration.times().to_vec(), turned)
            .expect("a turned demonstration keeps its times");
        DiscreteDmp::from_demonstration(&demo, anchor_config())
    }
}

/// The setting-point DMP's configuration: one amplitude scale for the whole movement.
fn anchor_config() -> DiscreteDmpConfig {
    DiscreteDmpConfig {
        scaling: SpatialScaling::DemoAmplitude,
        ..Default::default()
    }
}
