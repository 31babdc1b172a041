//! The report's statistics over seeds: the mean with a 95 % bootstrap confidence
//! interval, and the verdict of a paired comparison.
//!
//! The interval is the percentile bootstrap of the mean (Efron and Tibshirani, *An
//! Introduction to the Bootstrap*, 1993, ch. 13): [`RESAMPLES`] resamples with replacement,
//! drawn from a fixed seed, so the same numbers give the same interval. With the report's
//! 10 seeds it is a little narrower than a t interval (about 90 % coverage for a normal
//! sample; `tests` measures it): a verdict it separates is not an overstatement by much, and
//! one it does not separate is not a result.

use scenario::rng::Rng;

/// Bootstrap resamples per interval.
pub const RESAMPLES: usize = 4000;

/// The seed of every bootstrap: the interval is a function of the numbers alone.
const BOOTSTRAP_SEED: u64 = 0x0b00_75ea_95ee_d001;

/// A mean with its 95 % interval over `n` values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The mean.
    pub mean: f64,
    /// The interval's lower end.
    pub lo: f64,
    /// The interval's upper end.
    pub hi: f64,
    /// How many values.
    pub n: usize,
}

/// The mean of `x` and its 95 % percentile-bootstrap interval; `None` when `x` is empty
/// or holds a value that is not finite.
pub fn mean_ci(x: &[f64]) -> Option<Estimate> {
    if x.is_empty() || x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut rng = Rng::seeded(BOOTSTRAP_SEED);
    let mut means: Vec<f64> = (0..RESAMPLES)
        .map(|_| (0..n).map(|_| x[rng.below(n)]).sum::<f64>() / n as f64)
        .collect();
    means.sort_by(f64::total_cmp);
    let at = |q: f64| means[((q * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
    Some(Estimate {
        mean,
        lo: at(0.025).min(mean),
        hi: at(0.975).max(mean),
        n,
    })
}

/// What a paired comparison says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The interval of the difference excludes zero in the claimed direction.
    Holds,
    /// It excludes zero the other way.
    DoesNotHold,
    /// It contains zero: the seeds do not separate the two.
    NotSeparable,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Verdict::Holds => "holds",
            Verdict::DoesNotHold => "does not hold",
            Verdict::NotSeparable => "not separable",
        })
    }
}

/// A paired comparison over seeds: per seed, the margin by which the claim holds
/// (positive: in the claimed direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paired {
    /// The mean margin and its interval.
    pub margin: Estimate,
    /// The share of seeds whose margin is positive.
    pub share: f64,
    /// The verdict.
    pub verdict: Verdict,
}

/// The paired comparison of per-seed margins (`None` when there are none). One seed
/// separates nothing: it says nothing of the spread.
pub fn paired(margins: &[f64]) -> Option<Paired> {
    let margin = mean_ci(margins)?;
    let verdict = if margins.len() < 2 {
        Verdict::NotSeparable
    } else if margin.lo > 0.0 {
        Verdict::Holds
    } else if margin.hi < 0.0 {
        Verdict::DoesNotHold
    } else {
        Verdict::NotSeparable
    };
    let share = margins.iter().filter(|&&m| m > 0.0).count() as f64 / margins.len() as f64;
    Some(Paired {
        margin,
        share,
        verdict,
    })
}

/// Several paired comparisons that must all hold: the claim holds when every one holds,
/// does not hold when any does not, and is not separable otherwise.
pub fn all_of(parts: &[Verdict]) -> Verdict {
    if parts.is_empty() {
        Verdict::NotSeparable
    } else if parts.contains(&Verdict::DoesNotHold) {
        Verdict::DoesNotHold
    } else if parts.iter().all(|v| *v == Verdict::Holds) {
        Verdict::Holds
    } else {
        Verdict::NotSeparable
    }
}

/// `v` to `digits` significant digits.
pub(crate) fn significant(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(digits - 1 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_sample_has_a_zero_width_interval_at_its_value() {
        let e = mean_ci(&[0.25; 10]).unwrap();
        assert_eq!((e.mean, e.lo, e.hi, e.n), (0.25, 0.25, 0.25, 10));
        assert!(mean_ci(&[]).is_none());
        assert!(mean_ci(&[1.0, f64::NAN]).is_none());
    }

    #[test]
    fn the_interval_covers_the_true_mean_about_as_often_as_it_says() {
        // 400 normal samples of 10 with mean 1 and sd 0.3: a percentile bootstrap of the
        // mean of 10 covers about 90 % (it is narrower than t by sqrt((n-1)/n) and the
        // normal quantile); 0.85-0.97 leaves room for 400 trials' binomial spread (sd
        // 1.5 %) and no room for an interval that is far too wide or too narrow.
        let mut rng = Rng::seeded(7);
        let trials = 400;
        let covered = (0..trials)
            .filter(|_| {
                let x: Vec<f64> = (0..10).map(|_| 1.0 + 0.3 * rng.normal()).collect();
                let e = mean_ci(&x).unwrap();
                e.lo <= 1.0 && 1.0 <= e.hi
            })
            .count();
        let share = covered as f64 / trials as f64;
        assert!((0.85..=0.97).contains(&share), "coverage {share}");
    }

    #[test]
    fn the_interval_narrows_as_the_square_root_of_the_seeds() {
        let mut rng = Rng::seeded(3);
        let x: Vec<f64> = (0..160).map(|_| rng.normal()).collect();
        let w = |n: usize| {
            let e = mean_ci(&x[..n]).unwrap();
            e.hi - e.lo
        };
        // Four times the seeds: half the width, within the sampling spread of the sd.
        let ratio = w(40) / w(160);
        assert!((1.6..=2.5).contains(&ratio), "width ratio {ratio}");
    }

    #[test]
    fn verdicts_follow_the_sign_of_the_interval() {
        let holds = paired(&[0.1, 0.12, 0.09, 0.11, 0.1]).unwrap();
        assert_eq!(holds.verdict, Verdict::Holds);
        assert_eq!(holds.share, 1.0);
        let fails = paired(&[-0.1, -0.12, -0.09, -0.11, -0.1]).unwrap();
        assert_eq!(fails.verdict, Verdict::DoesNotHold);
        assert_eq!(fails.share, 0.0);
        assert_eq!(paired(&[0.1]).unwrap().verdict, Verdict::NotSeparable);
        let mixed = paired(&[0.2, -0.2, 0.1, -0.1, 0.05, -0.05]).unwrap();
        assert_eq!(mixed.verdict, Verdict::NotSeparable);
        assert_eq!(mixed.share, 0.5);
        use Verdict::*;
        assert_eq!(all_of(&[Holds, Holds]), Holds);
        assert_eq!(all_of(&[Holds, NotSeparable]), NotSeparable);
        assert_eq!(all_of(&[Holds, DoesNotHold, NotSeparable]), DoesNotHold);
    }
}
