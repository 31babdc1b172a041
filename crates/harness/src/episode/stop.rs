//! Why a run ended before its last tick.

use std::fmt;

/// Why a run stopped early. Its text is the `stopped_reason` column of `summary.csv`
/// (empty there for a run that ran to its end); it numbers executions from 1, as every
/// text a person reads does (the fields count from 0, as the CSV columns do).
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// A link or the pad's holder touched the surface: only the pad may.
    Collision {
        /// The geom that touched.
        toucher: String,
        /// The surface's geom.
        surface: String,
        /// Time into the execution (s).
        time_s: f64,
        /// Which execution (from 0).
        execution: usize,
    },
    /// The controller's filtered wrist force exceeded the safety limit.
    ForceLimit {
        /// The limit (N).
        limit_n: f64,
        /// The filtered wrist force (N).
        force_n: f64,
        /// Time into the execution (s).
        time_s: f64,
        /// Which execution (from 0).
        execution: usize,
    },
    /// MuJoCo reported a problem during a step (a warning, a non-finite state).
    Physics {
        /// What MuJoCo reported.
        error: control_loop::SimError,
        /// Which execution (from 0).
        execution: usize,
    },
    /// The run ended without the pad ever touching the surface (no metric covers it).
    NeverTouched,
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StopReason::Collision {
                toucher,
                surface,
                time_s,
                execution,
            } => write!(
                f,
                "collision: {toucher} touched {surface} at t={time_s:.3} s of execution {} (only the pad may touch the surface)",
                execution + 1
            ),
            StopReason::ForceLimit {
                limit_n,
                force_n,
                time_s,
                execution,
            } => write!(
                f,
                "force limit {limit_n:.1} N exceeded (wrist sensor {force_n:.1} N) at t={time_s:.3} s of execution {}",
                execution + 1
            ),
            StopReason::Physics { error, execution } => {
                write!(f, "{error} (execution {})", execution + 1)
            }
            StopReason::NeverTouched => f.write_str("the pad never touched the surface"),
        }
    }
}

/// Writes a run's stop as `summary.csv`'s text: the reason, or nothing.
pub fn serialize<S: serde::Serializer>(stop: &Option<StopReason>, s: S) -> Result<S::Ok, S::Error> {
    match stop {
        Some(reason) => s.collect_str(reason),
        None => s.serialize_str(""),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The text a person reads numbers executions from 1; the field counts from 0.
    #[test]
    fn the_stop_text_numbers_executions_from_one() {
        let stop = StopReason::ForceLimit {
            limit_n: 20.0,
            force_n: 21.5,
            time_s: 3.25,
            execution: 0,
        };
        assert_eq!(
            stop.to_string(),
            "force limit 20.0 N exceeded (wrist sensor 21.5 N) at t=3.250 s of execution 1"
        );
    }
}
