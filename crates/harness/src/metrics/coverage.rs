//! Coverage: the share of the path's swept area that was wiped, the figure wiping
//! benchmarks are judged by (robosuite's Wipe counts the markers wiped, RLBench's
//! wipe-desk the dirt removed). Without it, a method could hold the force on a small patch
//! and score perfectly.
//!
//! The surface plane is cut into square cells of [`CELL_SHARE`] of the pad's diameter. Over
//! an execution's counted periods (1 on, not the touch-down period 0):
//! - the **path's swept area** is every cell whose centre lies under the pad's disc placed
//!   on the desired position (`desired_x`, `desired_y`, the pattern as drawn on the
//!   surface);
//! - a cell is **wiped** when its centre lies under the pad's disc at the tool's position
//!   in the true surface frame (`tool_x`, `tool_y`) on a tick whose MuJoCo contact force is
//!   at least [`COVERAGE_FORCE_SHARE`] of the target.
//!
//! `coverage` = wiped cells of the swept area / cells of the swept area, in [0, 1]. The
//! discs are stamped where the point has moved [`STAMP_STEP_SHARE`] of a cell since the last
//! stamp (a pad moving 0.1 m/s moves 0.1 mm a tick): the two sets are stamped by the same
//! rule, so a controller that follows the path at the force scores 1.

use std::collections::HashSet;

use crate::record::TickRecord;

/// A cell's side, as a share of the pad's diameter: 1/5 (12 mm for the 60 mm pad).
pub const CELL_SHARE: f64 = 0.2;
/// The contact force, as a share of the target, at which the pad wipes: half the target.
/// Below it a cell passed over lightly is not counted as wiped.
pub const COVERAGE_FORCE_SHARE: f64 = 0.5;
/// How far the point moves between two stamps, as a share of a cell (a quarter).
pub const STAMP_STEP_SHARE: f64 = 0.25;

/// Cells reserved per set before the run, so that stamping does not allocate in the
/// control loop: the default path sweeps about 105 cells (its coverage moves in steps of
/// about 0.01), 40 times fewer; a larger path only grows the set a few times.
const RESERVED_CELLS: usize = 4096;

/// Cells under the pad's disc, stamped as the point moves.
#[derive(Debug, Clone)]
struct Stamps {
    cells: HashSet<(i32, i32)>,
    last: Option<(f64, f64)>,
}

impl Stamps {
    fn new() -> Stamps {
        Stamps {
            cells: HashSet::with_capacity(RESERVED_CELLS),
            last: None,
        }
    }

    /// Stamps the disc of `radius` at `(x, y)` where it has moved far enough since the last
    /// stamp.
    fn stamp(&mut self, x: f64, y: f64, radius: f64, cell: f64) {
        if !(x.is_finite() && y.is_finite()) {
            return;
        }
        let step = STAMP_STEP_SHARE * cell;
        if self
            .last
            .is_some_and(|(lx, ly)| (x - lx).hypot(y - ly) < step)
        {
            return;
        }
        self.last = Some((x, y));
        let reach = (radius / cell).ceil() as i32 + 1;
        let (ci, cj) = ((x / cell).floor() as i32, (y / cell).floor() as i32);
        for i in ci - reach..=ci + reach {
            for j in cj - reach..=cj + reach {
                let cx = (f64::from(i) + 0.5) * cell;
                let cy = (f64::from(j) + 0.5) * cell;
                if (cx - x).hypot(cy - y) <= radius {
                    self.cells.insert((i, j));
                }
            }
        }
    }
}

/// One execution's coverage, a tick at a time.
#[derive(Debug, Clone)]
pub struct Coverage {
    radius: f64,
    cell: f64,
    swept: Stamps,
    wiped: Stamps,
}

impl Coverage {
    /// For a pad of `radius` (m); with none (0), nothing is stamped and the value is NaN.
    pub fn new(radius: f64) -> Coverage {
        Coverage {
            radius,
            cell: 2.0 * radius * CELL_SHARE,
            swept: Stamps::new(),
            wiped: Stamps::new(),
        }
    }

    /// Adds a tick to both sets: counted periods only.
    pub fn add(&mut self, r: &TickRecord) {
        self.add_swept(r);
        self.add_wiped(r);
    }

    /// Adds a tick's desired position to the path's swept area. With [`Self::add_wiped`]
    /// the area can come from another run's ticks: how much of the path a run at half the
    /// pattern's amplitude wipes.
    pub fn add_swept(&mut self, r: &TickRecord) {
        if r.period == 0 || !r.desired_x.is_finite() || self.radius <= 0.0 {
            return;
        }
        self.swept
            .stamp(r.desired_x, r.desired_y, self.radius, self.cell);
    }

    /// Adds a tick's pad, where it pressed hard enough, to the wiped cells.
    pub fn add_wiped(&mut self, r: &TickRecord) {
        if r.period == 0 || self.radius <= 0.0 {
            return;
        }
        if r.force_contact >= COVERAGE_FORCE_SHARE * r.force_target {
            self.wiped.stamp(r.tool_x, r.tool_y, self.radius, self.cell);
        } else {
            // A stretch below the force ends; the next one starts with a stamp.
            self.wiped.last = None;
        }
    }

    /// Wiped cells of the swept area / cells of the swept area; NaN without a swept area
    /// (a press run, or an execution stopped before period 1).
    pub fn value(&self) -> f64 {
        let swept = self.swept.cells.len();
        if swept == 0 {
            return f64::NAN;
        }
        let wiped = self
            .swept
            .cells
            .iter()
            .filter(|c| self.wiped.cells.contains(c))
            .count();
        wiped as f64 / swept as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tick(period: u32, desired: (f64, f64), tool: (f64, f64), force: f64) -> TickRecord {
        TickRecord {
            period,
            force_target: 5.0,
            force_contact: force,
            desired_x: desired.0,
            desired_y: desired.1,
            tool_x: tool.0,
            tool_y: tool.1,
            ..TickRecord::default()
        }
    }

    /// A line 0.2 m long followed exactly at the force covers all of it; at a tenth of the
    /// force nothing; half of it at the force half (within a disc's width at the ends);
    /// the touch-down period counts for nothing.
    #[test]
    fn coverage_counts_the_swept_cells_wiped_at_the_force() {
        let run = |tool: &dyn Fn(f64) -> (f64, f64), force: &dyn Fn(f64) -> f64, period| {
            let mut c = Coverage::new(0.03);
            for k in 0..=2000 {
                let x = 0.2 * f64::from(k) / 2000.0;
                c.add(&tick(period, (x, 0.0), tool(x), force(x)));
            }
            c.value()
        };
        let on = |x: f64| (x, 0.0);
        assert_eq!(run(&on, &|_| 5.0, 1), 1.0);
        assert_eq!(run(&on, &|_| 0.5, 1), 0.0);
        assert!(run(&on, &|_| 5.0, 0).is_nan());
        let half = run(&on, &|x| if x < 0.1 { 5.0 } else { 0.0 }, 1);
        // A stadium each: swept 0.2 m x 0.06 m plus a disc, wiped 0.1 m x 0.06 m plus a
        // disc; the grid's cells (12 mm) blur the edges by a few per cent.
        let disc = std::f64::consts::PI * 0.03 * 0.03;
        let expected = (0.1 * 0.06 + disc) / (0.2 * 0.06 + disc);
        assert!((half - expected).abs() < 0.03, "{half} against {expected}");
        // A tool a pad's width and a cell beside the path wipes none of it; half a pad's
        // width beside, about half.
        assert_eq!(run(&|x| (x, 0.072), &|_| 5.0, 1), 0.0);
        let beside = run(&|x| (x, 0.03), &|_| 5.0, 1);
        assert!((0.3..0.7).contains(&beside), "{beside}");
    }
}
