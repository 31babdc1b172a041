//! The ranges of configuration fields, each declared once with its unit and its reason,
//! and the typed error a value outside its range (or a missing one) gives. The scenario
//! layer and the sensor models check their tables with the same [`Bound`]s.

use std::fmt;

/// An interval of allowed values, each end open or closed, shown in the README's
/// notation: `(0, 50] N`, `[0.2, 20] s`, `(0, inf)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lowest value (may be `-inf`).
    pub lo: f64,
    /// Highest value (may be `inf`).
    pub hi: f64,
    /// Whether `lo` itself is excluded.
    pub lo_open: bool,
    /// Whether `hi` itself is excluded.
    pub hi_open: bool,
    /// The unit, or empty for a pure number.
    pub unit: &'static str,
}

impl Interval {
    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64, unit: &'static str) -> Interval {
        Interval {
            lo,
            hi,
            lo_open: false,
            hi_open: false,
            unit,
        }
    }

    /// `(lo, hi]`: above `lo`, at most `hi`.
    pub const fn above(lo: f64, hi: f64, unit: &'static str) -> Interval {
        Interval {
            lo_open: true,
            ..Interval::closed(lo, hi, unit)
        }
    }

    /// `[lo, inf)`: at least `lo`, any finite number above.
    pub const fn at_least(lo: f64, unit: &'static str) -> Interval {
        Interval {
            hi_open: true,
            ..Interval::closed(lo, f64::INFINITY, unit)
        }
    }

    /// `(0, inf)`: any positive number.
    pub const fn positive(unit: &'static str) -> Interval {
        Interval {
            hi_open: true,
            ..Interval::above(0.0, f64::INFINITY, unit)
        }
    }

    /// Whether `v` lies within the interval (never NaN; an infinity only at a closed
    /// infinite end, `(0, inf]`).
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        let below = if self.hi_open {
            v < self.hi
        } else {
            v <= self.hi
        };
        above && below
    }
}

impl fmt::Display for Interval {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let end = |v: f64| {
            if v.is_infinite() {
                if v > 0.0 { "inf" } else { "-inf" }.to_string()
            } else {
                format!("{v}")
            }
        };
        write!(
            f,
            "{}{}, {}{}",
            if self.lo_open { '(' } else { '[' },
            end(self.lo),
            end(self.hi),
            if self.hi_open { ')' } else { ']' }
        )?;
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        Ok(())
    }
}

/// One field's declared range: where it is (`wiping.k_c`), how to read it from its table
/// (`None`: an optional field left out, not checked), the range and why it is that.
#[derive(Debug, Clone, Copy)]
pub struct Bound<T> {
    /// The field's dotted path in a scenario (`wiping.force_target_n`).
    pub field: &'static str,
    /// Its value in the table, as a number.
    pub value: fn(&T) -> Option<f64>,
    /// The values allowed.
    pub range: Interval,
    /// Why the range is what it is (what the arm, the rig or the method can do).
    pub why: &'static str,
}

/// Checks `table` against `bounds`, in order; the first value outside its range is the
/// error.
pub fn check<T>(table: &T, bounds: &[Bound<T>]) -> Result<(), FieldError> {
    for b in bounds {
        if let Some(v) = (b.value)(table) {
            if !b.range.contains(v) {
                return Err(FieldError::new(
                    b.field,
                    Problem::OutOfRange {
                        value: v,
                        range: b.range,
                        why: b.why,
                    },
                ));
            }
        }
    }
    Ok(())
}

/// What is wrong with a field.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// A value outside its declared range (or not a finite number).
    OutOfRange {
        /// The value given.
        value: f64,
        /// The values allowed.
        range: Interval,
        /// Why the range is what it is.
        why: &'static str,
    },
    /// A field the task needs is not given.
    Missing,
    /// A field given where it has no effect.
    NotUsed(&'static str),
    /// A value that does not fit with another field's (named in the text).
    Conflict(String),
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::OutOfRange { value, range, why } => {
                write!(f, "must be within {range} (got {value})")?;
                if !why.is_empty() {
                    write!(f, ": {why}")?;
                }
                Ok(())
            }
            Problem::Missing => f.write_str("is missing"),
            Problem::NotUsed(why) => write!(f, "is not used here: {why}"),
            Problem::Conflict(text) => f.write_str(text),
        }
    }
}

/// A field whose value is refused, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("field `{field}` {problem}")]
pub struct FieldError {
    /// The field's dotted path.
    pub field: String,
    /// What is wrong with it.
    pub problem: Problem,
}

impl FieldError {
    /// `field` has `problem`.
    pub fn new(field: impl Into<String>, problem: Problem) -> FieldError {
        FieldError {
            field: field.into(),
            problem,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ends are what the notation says, a non-finite value is never within, and the
    /// message names the field, the interval and the value.
    #[test]
    fn an_interval_holds_what_its_notation_says() {
        let r = Interval::above(0.0, 50.0, "N");
        assert_eq!(r.to_string(), "(0, 50] N");
        assert!(!r.contains(0.0) && r.contains(1e-9) && r.contains(50.0) && !r.contains(50.1));
        assert!(!r.contains(f64::NAN));
        let p = Interval::positive("s");
        assert_eq!(p.to_string(), "(0, inf) s");
        assert!(p.contains(1e300) && !p.contains(f64::INFINITY));
        struct T {
            x: f64,
        }
        let bounds = [Bound::<T> {
            field: "t.x",
            value: |t| Some(t.x),
            range: Interval::closed(-1.0, 1.0, "m"),
            why: "the slide's travel",
        }];
        assert!(check(&T { x: 1.0 }, &bounds).is_ok());
        let e = check(&T { x: 2.0 }, &bounds).unwrap_err();
        assert_eq!(
            e.to_string(),
            "field `t.x` must be within [-1, 1] m (got 2): the slide's travel"
        );
    }
}
