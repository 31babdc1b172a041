//! Extracting the periodic wiping pattern from a human demonstration.
//!
//! A demonstrated wiping motion is the sum of a slow discrete movement of the hand (the
//! *anchor*, or setting point) and a periodic pattern that rides on it, with a period and
//! an amplitude that vary from period to period (the paper, section V-B, after its
//! reference \[10\]). [`extract`] separates them:
//!
//! 1. the dominant period `T` from the autocorrelation of the detrended in-plane motion:
//!    the first local maximum at least [`PEAK_FRACTION`] as high as the highest one (a
//!    jittered motion's peaks at 2T, 3T are about as high as the one at T, and the
//!    highest of them is a matter of chance);
//! 2. the anchor as a centred moving average over one period `T`;
//! 3. the pattern as demonstration minus anchor; period boundaries at the upward zero
//!    crossings of its in-plane axis (x or y) with the larger variance, so that a
//!    back-and-forth stroke along either is split once per stroke; the amplitude profile
//!    as each period's RMS radius;
//! 4. a clean pattern for learning: each complete period rescaled to unit amplitude and
//!    time-warped onto the mean period, concatenated.

use cc_dmp::Demonstration;
use nalgebra::DMatrix;

/// What [`extract`] finds in a demonstration.
#[derive(Debug, Clone)]
pub struct PatternExtraction {
    /// Mean period of the complete periods (s).
    pub period_s: f64,
    /// Start and end time (s) of each complete period.
    pub periods: Vec<(f64, f64)>,
    /// RMS radius of the pattern in each complete period (m): the amplitude profile.
    pub amplitudes: Vec<f64>,
    /// Mean of `amplitudes` (m).
    pub mean_amplitude: f64,
    /// The anchor (moving average) at each demonstration sample, 3 x N (m).
    pub anchor: DMatrix<f64>,
    /// The first and last sample whose moving-average window is a full period: outside
    /// them the window is cut by the demonstration's ends and the average is pulled toward
    /// the pattern's first or last half period (by up to its radius).
    pub anchor_span: (usize, usize),
    /// The complete periods, unit amplitude, each warped onto `period_s`, concatenated:
    /// a 3-D demonstration to learn the periodic DMP from.
    pub normalised: Demonstration,
}

/// A local maximum of the autocorrelation is the period when it is at least this fraction
/// of the highest one in the search range and no earlier one is.
pub const PEAK_FRACTION: f64 = 0.8;

pub use crate::error::PatternError;

/// Splits `demo` (3-D: x, y in the surface plane, z along the normal) into anchor,
/// periods and a normalised pattern. `min_period_s` and `max_period_s` bound the search.
pub fn extract(
    demo: &Demonstration,
    min_period_s: f64,
    max_period_s: f64,
) -> Result<PatternExtraction, PatternError> {
    if demo.dims() != 3 {
        return Err(PatternError(format!(
            "the demonstration has {} columns after t, expected x,y,z",
            demo.dims()
        )));
    }
    let t = demo.times();
    let n = t.len();
    let pos = demo.positions();
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;

    // 1. Dominant period: autocorrelation of the detrended x and y.
    let rough_period = dominant_period(t, pos, dt, (min_period_s, max_period_s))?;
    // 2. Anchor: centred moving average over one period.
    let half = ((rough_period / dt) / 2.0).round() as usize;
    let anchor = moving_average(pos, half);
    // 3. Pattern, period boundaries, amplitude.
    let pattern = pos - &anchor;
    let periods = period_boundaries(t, &pattern, half, rough_period)?;
    let period_s = periods.iter().map(|(a, b)| b - a).sum::<f64>() / periods.len() as f64;
    let amplitudes = amplitude_profile(t, &pattern, &periods);
    let mean_amplitude = amplitudes.iter().sum::<f64>() / amplitudes.len() as f64;
    // 4. Normalised pattern: each period at unit amplitude, warped onto period_s.
    let normalised = normalised_pattern(t, &pattern, (&periods, &amplitudes), period_s, dt)?;
    Ok(PatternExtraction {
        period_s,
        periods,
        amplitudes,
        mean_amplitude,
        anchor,
        anchor_span: (
            half.min(n - 1),
            n.saturating_sub(half + 1).max(half.min(n - 1)),
        ),
        normalised,
    })
}

/// Step 1: the x and y rows of `pos` (samples at times `t`) minus their least-squares
/// lines.
fn detrended_in_plane(t: &[f64], pos: &DMatrix<f64>) -> Vec<[f64; 2]> {
    let n = t.len();
    let mut out = Vec::with_capacity(n);
    for axis in 0..2 {
        let (a, b) = linear_fit(t, pos.row(axis).iter().copied());
        for k in 0..n {
            let v = pos[(axis, k)] - (a + b * t[k]);
            if axis == 0 {
                out.push([v, 0.0]);
            } else {
                out[k][1] = v;
            }
        }
    }
    out
}

/// Step 1: the dominant period (s) of the in-plane motion, from the autocorrelation of the
/// detrended x and y at the lags of `min_period_s..max_period_s` (samples `dt` apart): the
/// first local maximum at least [`PEAK_FRACTION`] as high as the highest one.
fn dominant_period(
    t: &[f64],
    pos: &DMatrix<f64>,
    dt: f64,
    (min_period_s, max_period_s): (f64, f64),
) -> Result<f64, PatternError> {
    let n = t.len();
    let detrended = detrended_in_plane(t, pos);
    let lag_min = (min_period_s / dt).floor().max(1.0) as usize;
    let lag_max = ((max_period_s / dt).ceil() as usize).min(n / 2);
    if lag_min >= lag_max {
        return Err(PatternError(
            "the demonstration is too short for the period range".into(),
        ));
    }
    let values = autocorrelation(&detrended, lag_min, lag_max);
    let peaks: Vec<usize> = (1..values.len() - 1)
        .filter(|&i| values[i] >= values[i - 1] && values[i] >= values[i + 1] && values[i] > 0.0)
        .collect();
    let highest = peaks.iter().map(|&i| values[i]).fold(0.0, f64::max);
    let best = peaks
        .into_iter()
        .find(|&i| values[i] >= PEAK_FRACTION * highest)
        .ok_or_else(|| PatternError("no periodic motion found in the demonstration".into()))?;
    Ok((lag_min + best) as f64 * dt)
}

/// Step 3: the complete periods (start and end time, s) of `pattern` (3 x N at times `t`):
/// between upward zero crossings of the in-plane axis with the larger variance,
/// interpolated, at least half a `rough_period` apart, where the anchor's window (`half`
/// samples either side) is full.
fn period_boundaries(
    t: &[f64],
    pattern: &DMatrix<f64>,
    half: usize,
    rough_period: f64,
) -> Result<Vec<(f64, f64)>, PatternError> {
    let n = t.len();
    let variance = |axis: usize| pattern.row(axis).iter().map(|v| v * v).sum::<f64>();
    let split = if variance(1) > variance(0) { 1 } else { 0 };
    let mut crossings = Vec::new();
    for k in half..n.saturating_sub(half + 1) {
        let (a, b) = (pattern[(split, k)], pattern[(split, k + 1)]);
        if a < 0.0 && b >= 0.0 {
            let tc = t[k] + (t[k + 1] - t[k]) * (-a / (b - a));
            if crossings
                .last()
                .is_none_or(|&last: &f64| tc - last > 0.5 * rough_period)
            {
                crossings.push(tc);
            }
        }
    }
    if crossings.len() < 2 {
        return Err(PatternError(
            "fewer than one complete period in the demonstration".into(),
        ));
    }
    Ok(crossings.windows(2).map(|w| (w[0], w[1])).collect())
}

/// Step 3: the amplitude profile: the RMS radius in the surface plane (m) of `pattern`
/// (3 x N at times `t`) in each of `periods`.
fn amplitude_profile(t: &[f64], pattern: &DMatrix<f64>, periods: &[(f64, f64)]) -> Vec<f64> {
    let n = t.len();
    periods
        .iter()
        .map(|&(a, b)| {
            let (mut s, mut m) = (0.0, 0usize);
            for k in 0..n {
                if t[k] >= a && t[k] < b {
                    s += pattern[(0, k)].powi(2) + pattern[(1, k)].powi(2);
                    m += 1;
                }
            }
            (s / m.max(1) as f64).sqrt()
        })
        .collect()
}

/// Step 4: the demonstration to learn the periodic DMP from: each of `periods` of `pattern`
/// (3 x N at times `t`) divided by its amplitude, time-warped onto `period_s` at the
/// demonstration's sample spacing `dt`, concatenated.
fn normalised_pattern(
    t: &[f64],
    pattern: &DMatrix<f64>,
    (periods, amplitudes): (&[(f64, f64)], &[f64]),
    period_s: f64,
    dt: f64,
) -> Result<Demonstration, PatternError> {
    let per = (period_s / dt).round() as usize;
    let mut times = Vec::with_capacity(per * periods.len() + 1);
    let mut cols: Vec<[f64; 3]> = Vec::with_capacity(per * periods.len() + 1);
    for (p, (&(a, b), &amp)) in periods.iter().zip(amplitudes).enumerate() {
        let last = p + 1 == periods.len();
        for j in 0..per + usize::from(last) {
            let s = j as f64 / per as f64;
            let tq = a + s * (b - a);
            let mut v = [0.0; 3];
            for (axis, value) in v.iter_mut().enumerate() {
                *value = interpolate(t, |k| pattern[(axis, k)], tq) / amp;
            }
            times.push((p * per + j) as f64 * period_s / per as f64);
            cols.push(v);
        }
    }
    let data = DMatrix::from_fn(3, cols.len(), |r, c| cols[c][r]);
    Demonstration::new(times, data).map_err(|e| PatternError(format!("normalised pattern: {e:?}")))
}

fn linear_fit(t: &[f64], v: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = v.collect();
    let n = t.len() as f64;
    let (mt, mv) = (t.iter().sum::<f64>() / n, v.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (ti, vi) in t.iter().zip(&v) {
        sxy += (ti - mt) * (vi - mv);
        sxx += (ti - mt) * (ti - mt);
    }
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (mv - b * mt, b)
}

/// The autocorrelation `r(lag) = sum_k x_k . x_(k+lag) / (n - lag)` of the 2-D signal `x`
/// at every lag in `lag_min..=lag_max`, through one FFT of the zero-padded signal:
/// O(n log n) whatever the range of lags.
fn autocorrelation(x: &[[f64; 2]], lag_min: usize, lag_max: usize) -> Vec<f64> {
    use rustfft::num_complex::Complex;
    let n = x.len();
    let size = (2 * n).next_power_of_two();
    let mut planner = rustfft::FftPlanner::<f64>::new();
    let (forward, inverse) = (
        planner.plan_fft_forward(size),
        planner.plan_fft_inverse(size),
    );
    // Both axes in one complex signal z = x0 + i x1: the inverse of |Z|^2 is the
    // autocorrelation of z, whose real part is r0 + r1 (the cross terms are imaginary).
    let mut buf: Vec<Complex<f64>> = x.iter().map(|v| Complex::new(v[0], v[1])).collect();
    buf.resize(size, Complex::new(0.0, 0.0));
    forward.process(&mut buf);
    for c in &mut buf {
        *c = Complex::new(c.norm_sqr(), 0.0);
    }
    inverse.process(&mut buf);
    (lag_min..=lag_max)
        .map(|lag| buf[lag].re / size as f64 / (n - lag) as f64)
        .collect()
}

/// The centred moving average of each row of `pos` over `2 half + 1` samples, with half
/// weight at both ends of the window (a full window then spans exactly one period and
/// averages a sampled sinusoid of that period to zero); cut by the signal's ends. O(n)
/// through prefix sums.
fn moving_average(pos: &DMatrix<f64>, half: usize) -> DMatrix<f64> {
    let (rows, n) = pos.shape();
    let mut anchor = DMatrix::zeros(rows, n);
    let mut prefix = vec![0.0; n + 1];
    for axis in 0..rows {
        for k in 0..n {
            prefix[k + 1] = prefix[k] + pos[(axis, k)];
        }
        for k in 0..n {
            let (lo, hi) = (k.saturating_sub(half), (k + half).min(n - 1));
            let sum = prefix[hi + 1] - prefix[lo];
            let (sum, total) = if hi > lo {
                (
                    sum - 0.5 * (pos[(axis, lo)] + pos[(axis, hi)]),
                    (hi - lo) as f64,
                )
            } else {
                (sum, 1.0)
            };
            anchor[(axis, k)] = sum / total;
        }
    }
    anchor
}

/// The value at `tq` of the samples `v(k)` at times `t` (sorted), linear between
/// neighbours: a binary search, O(log n) per lookup.
fn interpolate(t: &[f64], v: impl Fn(usize) -> f64, tq: f64) -> f64 {
    let k = t.partition_point(|&x| x <= tq).clamp(1, t.len() - 1);
    let (t0, t1) = (t[k - 1], t[k]);
    let s = if t1 > t0 { (tq - t0) / (t1 - t0) } else { 0.0 };
    v(k - 1) + s * (v(k) - v(k - 1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A drifting circle of known period and radius: the extraction recovers both.
    #[test]
    fn recovers_period_and_amplitude_of_a_drifting_circle() {
        let (period, radius) = (0.8, 0.04);
        let times: Vec<f64> = (0..800).map(|k| k as f64 * 0.01).collect();
        let demo = Demonstration::from_fn(times, 3, |t| {
            let w = std::f64::consts::TAU / period;
            nalgebra::DVector::from_vec(vec![
                0.005 * t + radius * (w * t).cos(),
                radius * (w * t).sin(),
                0.0,
            ])
        })
        .unwrap();
        let ex = extract(&demo, 0.3, 3.0).unwrap();
        // Tolerances: the period comes from interpolated zero crossings (sub-sample, < 0.5 %);
        // the amplitude from a moving average that leaves a tiny residue of the drift.
        assert_relative_eq!(ex.period_s, period, max_relative = 5e-3);
        assert_relative_eq!(ex.mean_amplitude, radius, max_relative = 1e-2);
        assert!(ex.periods.len() >= 7, "{} periods", ex.periods.len());
        // Normalised: unit RMS radius.
        let pos = ex.normalised.positions();
        let rms = (pos.row(0).map(|x| x * x).sum() + pos.row(1).map(|x| x * x).sum())
            / pos.ncols() as f64;
        assert_relative_eq!(rms.sqrt(), 1.0, max_relative = 2e-2);
    }

    #[test]
    fn the_shipped_demonstration_has_its_documented_period() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/demos/wiping_circles.csv");
        let demo = Demonstration::from_csv_path(&file).unwrap();
        let ex = extract(&demo, 0.3, 3.0).unwrap();
        // Generated at 1.1 Hz +- 8 % per period: the mean period is within that band.
        assert!(
            ex.period_s > 1.0 / (1.1 * 1.08) && ex.period_s < 1.0 / (1.1 * 0.92),
            "{}",
            ex.period_s
        );
        // Semi-axes 4.5 and 3.5 cm with +-12 % jitter: RMS radius about 4 cm.
        assert!(
            ex.mean_amplitude > 0.033 && ex.mean_amplitude < 0.047,
            "{}",
            ex.mean_amplitude
        );
        let spread = ex.amplitudes.iter().cloned().fold(f64::MIN, f64::max)
            - ex.amplitudes.iter().cloned().fold(f64::MAX, f64::min);
        assert!(
            spread > 0.001,
            "the amplitude profile shows the human variation"
        );
    }
}
