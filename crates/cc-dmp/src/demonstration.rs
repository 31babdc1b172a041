//! Demonstrated trajectories with their own (possibly non-uniform) timestamps, and the
//! derivatives the learning step of eq. 1/2 needs.
//!
//! Derivatives are taken on the demonstration's real time grid with second-order
//! non-uniform three-point formulas (the derivatives of the quadratic through each sample and
//! its two neighbours); nothing is resampled to a unit time grid.

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use std::fmt;
use std::path::Path;

/// Why a demonstration could not be built or parsed.
#[derive(Debug, Clone, PartialEq)]
pub enum DemonstrationError {
    /// Fewer than three samples: second derivatives are undefined.
    TooFewSamples(usize),
    /// Timestamps must be strictly increasing; the index of the first offending sample.
    NonIncreasingTime(usize),
    /// A CSV row had a different number of columns or a non-numeric field (1-based line).
    Parse {
        /// 1-based line number in the input.
        line: usize,
        /// What went wrong.
        message: String,
    },
    /// A value that is NaN or infinite: its 1-based line and column, the column's name
    /// when the file has a header, and the text.
    NonFinite {
        /// 1-based line number in the input.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// The header's name of the column, if the input has a header.
        name: Option<String>,
        /// The text found.
        value: String,
    },
    /// The input is larger than [`MAX_ROWS`] rows or [`MAX_BYTES`] bytes.
    TooLarge(String),
    /// A sample given directly (not read from text) is not a finite number.
    NonFiniteSample {
        /// Index of the sample.
        sample: usize,
        /// Its dimension.
        dimension: usize,
    },
    /// Reading the file failed.
    Io(String),
}

/// The most samples a demonstration may have: 10⁶, a thousand seconds at 1 kHz, far
/// beyond the few periods one demonstration of wiping holds (the shipped ones have 1 000
/// to 2 000).
pub const MAX_ROWS: usize = 1_000_000;

/// The largest demonstration file read (bytes): 128 MiB, room for [`MAX_ROWS`] rows of
/// four numbers at full precision. A larger file is refused before it is read.
pub const MAX_BYTES: u64 = 128 * 1024 * 1024;

impl fmt::Display for DemonstrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewSamples(n) => write!(f, "demonstration needs at least 3 samples, got {n}"),
            Self::NonIncreasingTime(i) => write!(f, "timestamp {i} is not after its predecessor"),
            Self::Parse { line, message } => write!(f, "line {line}: {message}"),
            Self::NonFinite {
                line,
                column,
                name,
                value,
            } => {
                let name = name
                    .as_ref()
                    .map(|n| format!(" (`{n}`)"))
                    .unwrap_or_default();
                write!(
                    f,
                    "line {line}, column {column}{name}: `{value}` is not a finite number"
                )
            }
            Self::TooLarge(what) => write!(f, "{what}"),
            Self::NonFiniteSample { sample, dimension } => {
                write!(
                    f,
                    "sample {sample}, dimension {dimension}: not a finite number"
                )
            }
            Self::Io(m) => write!(f, "io error: {m}"),
        }
    }
}

impl std::error::Error for DemonstrationError {}

/// First and second derivative at `t` of the quadratic through `(ts[k], fs[k])`, k = 0..3.
fn quadratic_derivatives(ts: [f64; 3], fs: [f64; 3], t: f64) -> (f64, f64) {
    let [t0, t1, t2] = ts;
    let [f0, f1, f2] = fs;
    let d0 = (t0 - t1) * (t0 - t2);
    let d1 = (t1 - t0) * (t1 - t2);
    let d2 = (t2 - t0) * (t2 - t1);
    let first = f0 * (2.0 * t - t1 - t2) / d0
        + f1 * (2.0 * t - t0 - t2) / d1
        + f2 * (2.0 * t - t0 - t1) / d2;
    let second = 2.0 * (f0 / d0 + f1 / d1 + f2 / d2);
    (first, second)
}

/// Time derivatives of sampled signals on a non-uniform grid.
///
/// `values` is `dims × samples`; returns `(first, second)` derivative matrices of the same shape.
/// Interior samples use the quadratic through the sample and its neighbours, end samples the
/// quadratic through the first (last) three samples. Exact for quadratics.
pub fn differentiate(times: &[f64], values: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = times.len();
    assert!(n >= 3, "need at least 3 samples");
    assert_eq!(values.ncols(), n);
    let mut first = DMatrix::zeros(values.nrows(), n);
    let mut second = DMatrix::zeros(values.nrows(), n);
    for k in 0..n {
        let centre = k.clamp(1, n - 2);
        let ts = [times[centre - 1], times[centre], times[centre + 1]];
        for d in 0..values.nrows() {
            let fs = [
                values[(d, centre - 1)],
                values[(d, centre)],
                values[(d, centre + 1)],
            ];
            let (d1, d2) = quadratic_derivatives(ts, fs, times[k]);
            first[(d, k)] = d1;
            second[(d, k)] = d2;
        }
    }
    (first, second)
}

fn check_times(times: &[f64]) -> Result<(), DemonstrationError> {
    if times.len() < 3 {
        return Err(DemonstrationError::TooFewSamples(times.len()));
    }
    if !times[0].is_finite() {
        return Err(DemonstrationError::NonIncreasingTime(0));
    }
    for i in 1..times.len() {
        if times[i] <= times[i - 1] || !times[i].is_finite() {
            return Err(DemonstrationError::NonIncreasingTime(i));
        }
    }
    Ok(())
}

/// A demonstrated trajectory in any number of dimensions: strictly increasing timestamps
/// (seconds, any spacing) and one position column per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    times: Vec<f64>,
    positions: DMatrix<f64>,
}

impl Demonstration {
    /// Builds a demonstration from timestamps (s, strictly increasing, ≥ 3 samples) and a
    /// `dims × samples` matrix of positions.
    pub fn new(times: Vec<f64>, positions: DMatrix<f64>) -> Result<Self, DemonstrationError> {
        check_times(&times)?;
        if times.len() > MAX_ROWS {
            return Err(DemonstrationError::TooLarge(format!(
                "{} samples, more than the limit of {MAX_ROWS}",
                times.len()
            )));
        }
        if let Some(k) = positions.iter().position(|v| !v.is_finite()) {
            let dims = positions.nrows().max(1);
            return Err(DemonstrationError::NonFiniteSample {
                sample: k / dims,
                dimension: k % dims,
            });
        }
        if positions.ncols() != times.len() {
            return Err(DemonstrationError::Parse {
                line: 0,
                message: format!(
                    "{} timestamps but {} samples",
                    times.len(),
                    positions.ncols()
                ),
            });
        }
        Ok(Self { times, positions })
    }

    /// Builds a demonstration by sampling `f(t)` at the given timestamps.
    pub fn from_fn(
        times: Vec<f64>,
        dims: usize,
        f: impl Fn(f64) -> DVector<f64>,
    ) -> Result<Self, DemonstrationError> {
        let mut positions = DMatrix::zeros(dims, times.len());
        for (k, &t) in times.iter().enumerate() {
            positions.set_column(k, &f(t));
        }
        Self::new(times, positions)
    }

    /// Parses CSV text with rows `t,x1,x2,...` (a first line that does not parse as numbers is
    /// taken as a header; blank lines and lines starting with `#` are skipped), e.g. the wiping
    /// demonstration `t,x,y,z`.
    pub fn from_csv_str(text: &str) -> Result<Self, DemonstrationError> {
        let mut times = Vec::new();
        let mut data: Vec<f64> = Vec::new();
        let mut dims: Option<usize> = None;
        let mut first_content_line = true;
        let mut header: Option<Vec<String>> = None;
        for (idx, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Result<Vec<f64>, _> =
                line.split(',').map(|s| s.trim().parse::<f64>()).collect();
            let fields = match fields {
                Ok(f) => f,
                Err(e) => {
                    if first_content_line {
                        first_content_line = false;
                        header = Some(line.split(',').map(|s| s.trim().to_string()).collect());
                        continue;
                    }
                    return Err(DemonstrationError::Parse {
                        line: idx + 1,
                        message: e.to_string(),
                    });
                }
            };
            first_content_line = false;
            if let Some(c) = fields.iter().position(|v| !v.is_finite()) {
                return Err(DemonstrationError::NonFinite {
                    line: idx + 1,
                    column: c + 1,
                    name: header.as_ref().and_then(|h| h.get(c).cloned()),
                    value: line.split(',').nth(c).unwrap_or("").trim().to_string(),
                });
            }
            if times.len() == MAX_ROWS {
                return Err(DemonstrationError::TooLarge(format!(
                    "line {}: more than {MAX_ROWS} samples, the limit of a demonstration",
                    idx + 1
                )));
            }
            if fields.len() < 2 {
                return Err(DemonstrationError::Parse {
                    line: idx + 1,
                    message: "need t and at least one value".into(),
                });
            }
            let d = fields.len() - 1;
            if *dims.get_or_insert(d) != d {
                return Err(DemonstrationError::Parse {
                    line: idx + 1,
                    message: format!("expected {} values, got {d}", dims.unwrap_or(0)),
                });
            }
            times.push(fields[0]);
            data.extend_from_slice(&fields[1..]);
        }
        let dims = dims.unwrap_or(0);
        let positions = DMatrix::from_vec(dims, times.len(), data);
        Self::new(times, positions)
    }

    /// Reads a CSV file; see [`Demonstration::from_csv_str`]. A file larger than
    /// [`MAX_BYTES`] is refused before it is read.
    pub fn from_csv_path(path: impl AsRef<Path>) -> Result<Self, DemonstrationError> {
        use std::io::Read;
        let path = path.as_ref();
        let io = |e: std::io::Error| DemonstrationError::Io(e.to_string());
        let file = std::fs::File::open(path).map_err(io)?;
        let size = file.metadata().map_err(io)?.len();
        let too_large = |size: u64| {
            DemonstrationError::TooLarge(format!(
                "the file has {size} bytes or more, more than the limit of {MAX_BYTES} ({MAX_ROWS} samples)"
            ))
        };
        if size > MAX_BYTES {
            return Err(too_large(size));
        }
        // Read at most one byte past the limit: a file that grew, or a pipe, stops there.
        let mut text = String::new();
        file.take(MAX_BYTES + 1)
            .read_to_string(&mut text)
            .map_err(io)?;
        if text.len() as u64 > MAX_BYTES {
            return Err(too_large(text.len() as u64));
        }
        Self::from_csv_str(&text)
    }

    /// Number of dimensions.
    pub fn dims(&self) -> usize {
        self.positions.nrows()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Always false (a demonstration has at least three samples); for API completeness.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Timestamps (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Positions, `dims × samples`.
    pub fn positions(&self) -> &DMatrix<f64> {
        &self.positions
    }

    /// Duration `t_last − t_first` (s).
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1] - self.times[0]
    }

    /// Velocities and accelerations on the demonstration's own time grid (see [`differentiate`]).
    pub fn derivatives(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        differentiate(&self.times, &self.positions)
    }
}

/// A demonstrated orientation trajectory (unit quaternions) with strictly increasing timestamps.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationDemonstration {
    times: Vec<f64>,
    orientations: Vec<UnitQuaternion<f64>>,
}

impl OrientationDemonstration {
    /// Builds an orientation demonstration (≥ 3 samples, strictly increasing timestamps in s).
    /// Quaternion signs are made continuous (each sample flipped to the hemisphere of its
    /// predecessor), so a demonstration crossing the double-cover seam is handled.
    pub fn new(
        times: Vec<f64>,
        mut orientations: Vec<UnitQuaternion<f64>>,
    ) -> Result<Self, DemonstrationError> {
        check_times(&times)?;
        if orientations.len() != times.len() {
            return Err(DemonstrationError::Parse {
                line: 0,
                message: "times and orientations differ in length".into(),
            });
        }
        for k in 1..orientations.len() {
            if orientations[k].coords.dot(&orientations[k - 1].coords) < 0.0 {
                orientations[k] = UnitQuaternion::new_unchecked(-orientations[k].into_inner());
            }
        }
        Ok(Self {
            times,
            orientations,
        })
    }

    /// Timestamps (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Orientations.
    pub fn orientations(&self) -> &[UnitQuaternion<f64>] {
        &self.orientations
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1] - self.times[0]
    }

    /// World-frame angular velocities ω (rad/s) and accelerations ω̇ (rad/s²) on the
    /// demonstration grid. At each sample k, ω is the time derivative at t_k of the quadratic
    /// through the rotation vectors `ξ_j = log(q_j q_k⁻¹)` of the neighbouring samples (a local
    /// chart centred at q_k, so no unwrapping is needed); exact for constant ω, second-order
    /// accurate otherwise. ω̇ is the non-uniform derivative of ω (see [`differentiate`]).
    pub fn angular_derivatives(&self) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        let n = self.times.len();
        let mut omega = DMatrix::zeros(3, n);
        for k in 0..n {
            let centre = k.clamp(1, n - 2);
            let ts = [
                self.times[centre - 1],
                self.times[centre],
                self.times[centre + 1],
            ];
            let q_ref = self.orientations[k];
            let chart: Vec<Vector3<f64>> = (centre - 1..=centre + 1)
                .map(|j| (self.orientations[j] * q_ref.inverse()).scaled_axis())
                .collect();
            for d in 0..3 {
                let (d1, _) = quadratic_derivatives(
                    ts,
                    [chart[0][d], chart[1][d], chart[2][d]],
                    self.times[k],
                );
                omega[(d, k)] = d1;
            }
        }
        let (domega, _) = differentiate(&self.times, &omega);
        let to_vec = |m: &DMatrix<f64>| {
            (0..n)
                .map(|k| Vector3::new(m[(0, k)], m[(1, k)], m[(2, k)]))
                .collect()
        };
        (to_vec(&omega), to_vec(&domega))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn derivatives_exact_for_quadratic_on_nonuniform_grid() {
        // y = 3t² − 2t + 1 : y' = 6t − 2, y'' = 6; three-point formulas are exact up to rounding.
        let times = vec![0.0, 0.07, 0.2, 0.21, 0.5, 0.9, 1.0];
        let demo = Demonstration::from_fn(times.clone(), 1, |t| {
            DVector::from_element(1, 3.0 * t * t - 2.0 * t + 1.0)
        })
        .unwrap();
        let (v, a) = demo.derivatives();
        for (k, &t) in times.iter().enumerate() {
            assert_relative_eq!(v[(0, k)], 6.0 * t - 2.0, epsilon = 1e-9);
            assert_relative_eq!(a[(0, k)], 6.0, epsilon = 1e-7);
        }
    }

    #[test]
    fn csv_with_header_parses() {
        let demo = Demonstration::from_csv_str("t,x,y,z\n0,1,2,3\n0.1,1,2,3\n0.3,1,2,4\n").unwrap();
        assert_eq!(demo.dims(), 3);
        assert_eq!(demo.len(), 3);
        assert_relative_eq!(demo.positions()[(2, 2)], 4.0);
        assert!(Demonstration::from_csv_str("t,x\n0,1\n0,2\n1,3\n").is_err());
    }

    #[test]
    fn constant_angular_velocity_is_recovered() {
        let w = Vector3::new(0.3, -0.5, 0.8);
        let times: Vec<f64> = (0..20)
            .map(|k| 0.05 * k as f64 + 0.001 * (k % 3) as f64)
            .collect();
        let q0 = UnitQuaternion::from_euler_angles(0.2, 0.1, -0.4);
        let qs = times
            .iter()
            .map(|&t| UnitQuaternion::from_scaled_axis(w * t) * q0)
            .collect();
        let demo = OrientationDemonstration::new(times, qs).unwrap();
        let (omega, domega) = demo.angular_derivatives();
        for (o, d) in omega.iter().zip(&domega) {
            assert_relative_eq!(o, &w, epsilon = 1e-9);
            assert!(d.norm() < 1e-6);
        }
    }
}
