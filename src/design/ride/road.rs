//! Road profiles as exact functions of the distance x along the road (m): the height h(x) and
//! the slope dh/dx at any x, so that a wheel at distance x(t) = v t + x0 sees
//!
//! ```text
//! road(t) = h(v t + x0),   d road/dt = v dh/dx (v t + x0)
//! ```
//!
//! and the rear wheel, a wheelbase behind the front one, sees the same profile at
//! x - wheelbase, exactly ([`Profile::wheel_inputs`]).
//!
//! - [`CosineBump`]: eq. (1) of the paper in distance, h = H/2 (1 - cos(2 pi (x - x_s)/L)) on
//!   [x_s, x_s + L], 0 elsewhere; a pothole is the same with H < 0.
//! - [`SineProfile`]: h = A sin(2 pi x / lambda).
//! - [`ChirpProfile`]: a swept sine in space, linear or logarithmic in spatial frequency.
//! - [`SampledProfile`]: heights and slopes on a uniform grid, periodic (the ISO 8608 roads of
//!   [`super::iso8608`]), and [`TableProfile`]: a measured (distance, height) table; both are
//!   C1 cubic Hermite interpolants between their samples.

use std::f64::consts::{PI, TAU};
use std::fmt;
use std::path::Path;

/// Anything that gives the road height and slope at a distance along the road.
pub trait Profile {
    /// (h(x), dh/dx(x)), m and m/m, at distance `x` (m).
    fn height_and_slope(&self, x: f64) -> (f64, f64);

    /// h(x), m.
    fn height(&self, x: f64) -> f64 {
        self.height_and_slope(x).0
    }

    /// dh/dx(x).
    fn slope(&self, x: f64) -> f64 {
        self.height_and_slope(x).1
    }

    /// The road under both wheels at time `t` of a vehicle at `speed` (m/s) whose front wheel is
    /// at distance `x0` at t = 0 and whose rear wheel is `wheelbase` (b1 + b2, m) behind it.
    fn wheel_inputs(&self, speed: f64, x0: f64, wheelbase: f64, t: f64) -> WheelInputs {
        let x_front = speed * t + x0;
        let (front, front_slope) = self.height_and_slope(x_front);
        let (rear, rear_slope) = self.height_and_slope(x_front - wheelbase);
        WheelInputs { front, front_rate: speed * front_slope, rear, rear_rate: speed * rear_slope }
    }
}

/// Road heights under the two tyres and their time derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelInputs {
    /// Road height under the front tyre, m.
    pub front: f64,
    /// Its time derivative, m/s.
    pub front_rate: f64,
    /// Road height under the rear tyre, m.
    pub rear: f64,
    /// Its time derivative, m/s.
    pub rear_rate: f64,
}

/// The paper's cosine bump (eq. 1) as a function of distance; a pothole when `height` < 0.
#[derive(Clone, Debug, PartialEq)]
pub struct CosineBump {
    /// H, m (negative: a pothole of depth -H).
    pub height: f64,
    /// L, m.
    pub length: f64,
    /// Distance x_s where the bump starts, m.
    pub start: f64,
}

impl CosineBump {
    /// A bump of height H and length L starting at distance `start`.
    pub fn new(height: f64, length: f64, start: f64) -> Result<CosineBump, String> {
        if !height.is_finite() {
            return Err(format!("bump height {height} is not finite"));
        }
        if !(length.is_finite() && length > 0.0) {
            return Err(format!("bump length {length} must be > 0"));
        }
        if !start.is_finite() {
            return Err(format!("bump start {start} is not finite"));
        }
        Ok(CosineBump { height, length, start })
    }

    /// A pothole of `depth` (> 0 goes down), the bump with H = -depth.
    pub fn pothole(depth: f64, length: f64, start: f64) -> Result<CosineBump, String> {
        CosineBump::new(-depth, length, start)
    }
}

impl Profile for CosineBump {
    fn height_and_slope(&self, x: f64) -> (f64, f64) {
        let s = x - self.start;
        if !(0.0..=self.length).contains(&s) {
            return (0.0, 0.0);
        }
        let k = TAU / self.length;
        let (sin, cos) = (k * s).sin_cos();
        (0.5 * self.height * (1.0 - cos), 0.5 * self.height * k * sin)
    }
}

/// h = A sin(2 pi x / lambda) for every x.
#[derive(Clone, Debug, PartialEq)]
pub struct SineProfile {
    /// A, m.
    pub amplitude: f64,
    /// lambda, m (spatial frequency 1 / lambda cycles/m; at speed v, v / lambda Hz).
    pub wavelength: f64,
}

impl SineProfile {
    pub fn new(amplitude: f64, wavelength: f64) -> Result<SineProfile, String> {
        if !amplitude.is_finite() {
            return Err(format!("sine amplitude {amplitude} is not finite"));
        }
        if !(wavelength.is_finite() && wavelength > 0.0) {
            return Err(format!("sine wavelength {wavelength} must be > 0"));
        }
        Ok(SineProfile { amplitude, wavelength })
    }
}

impl Profile for SineProfile {
    fn height_and_slope(&self, x: f64) -> (f64, f64) {
        let k = TAU / self.wavelength;
        let (sin, cos) = (k * x).sin_cos();
        (self.amplitude * sin, self.amplitude * k * cos)
    }
}

/// How the spatial frequency of a [`ChirpProfile`] moves from its start to its end value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sweep {
    /// n(s) = n_a + (n_b - n_a) s / S.
    Linear,
    /// n(s) = n_a (n_b / n_a)^(s / S): equal distance per octave.
    Logarithmic,
}

/// A swept sine in space: h = A sin(theta(s)), s = x - start, theta' = 2 pi n(s), theta(0) = 0,
///
/// ```text
/// linear:       n(s) = n_a + (n_b - n_a) s / S,    theta(s) = 2 pi (n_a s + (n_b - n_a) s^2 / (2 S))
/// logarithmic:  n(s) = n_a r^(s / S), r = n_b/n_a,  theta(s) = 2 pi n_a S (r^(s / S) - 1) / ln r
/// ```
///
/// for 0 <= s <= s_end and 0 elsewhere, where s_end <= S is where theta reaches its last
/// multiple of pi at or before S: the height is continuous (zero at both ends), the slope jumps
/// there as a sine's does when it starts. At speed v the instantaneous frequency is v n(s) Hz.
#[derive(Clone, Debug, PartialEq)]
pub struct ChirpProfile {
    /// A, m.
    pub amplitude: f64,
    /// n_a, the spatial frequency at the start, cycles/m.
    pub start_frequency: f64,
    /// n_b, the spatial frequency reached at s = S, cycles/m.
    pub end_frequency: f64,
    /// S, the sweep length, m.
    pub length: f64,
    /// Distance where the sweep starts, m.
    pub start: f64,
    pub sweep: Sweep,
    /// s_end, where the profile returns to zero for the last time (<= S), m.
    end: f64,
}

impl ChirpProfile {
    pub fn new(
        amplitude: f64,
        start_frequency: f64,
        end_frequency: f64,
        length: f64,
        start: f64,
        sweep: Sweep,
    ) -> Result<ChirpProfile, String> {
        if !amplitude.is_finite() {
            return Err(format!("chirp amplitude {amplitude} is not finite"));
        }
        for (name, value) in
            [("start frequency", start_frequency), ("end frequency", end_frequency), ("length", length)]
        {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!("chirp {name} {value} must be > 0"));
            }
        }
        if !start.is_finite() {
            return Err(format!("chirp start {start} is not finite"));
        }
        let mut chirp = ChirpProfile { amplitude, start_frequency, end_frequency, length, start, sweep, end: length };
        let total = chirp.phase(length);
        let last_zero = PI * (total / PI).floor();
        chirp.end = chirp.distance_at_phase(last_zero).min(length);
        Ok(chirp)
    }

    /// The ratio n_b / n_a, with a logarithmic sweep between equal frequencies read as linear.
    fn is_linear(&self) -> bool {
        self.sweep == Sweep::Linear || (self.end_frequency / self.start_frequency - 1.0).abs() < 1e-12
    }

    /// n(s), cycles/m, at `s` metres into the sweep.
    #[must_use]
    pub fn frequency_at(&self, s: f64) -> f64 {
        let (na, nb, big_s) = (self.start_frequency, self.end_frequency, self.length);
        if self.is_linear() {
            na + (nb - na) * s / big_s
        } else {
            na * (nb / na).powf(s / big_s)
        }
    }

    /// theta(s), rad.
    #[must_use]
    pub fn phase(&self, s: f64) -> f64 {
        let (na, nb, big_s) = (self.start_frequency, self.end_frequency, self.length);
        if self.is_linear() {
            TAU * (na * s + (nb - na) * s * s / (2.0 * big_s))
        } else {
            let ln_r = (nb / na).ln();
            TAU * na * big_s * ((ln_r * s / big_s).exp_m1()) / ln_r
        }
    }

    /// The s where theta(s) = `theta` (theta is increasing since n > 0).
    fn distance_at_phase(&self, theta: f64) -> f64 {
        let (na, nb, big_s) = (self.start_frequency, self.end_frequency, self.length);
        let c = theta / TAU;
        if self.is_linear() {
            // a s^2 + na s - c = 0, a = (nb - na) / (2 S): the root 2c / (na + sqrt(na^2 + 4 a c))
            let a = (nb - na) / (2.0 * big_s);
            2.0 * c / (na + (na * na + 4.0 * a * c).max(0.0).sqrt())
        } else {
            let ln_r = (nb / na).ln();
            big_s * (c * ln_r / (na * big_s)).ln_1p() / ln_r
        }
    }

    /// s_end: the distance from `start` where the profile ends (its last zero), m.
    #[must_use]
    pub fn end(&self) -> f64 {
        self.end
    }
}

impl Profile for ChirpProfile {
    fn height_and_slope(&self, x: f64) -> (f64, f64) {
        let s = x - self.start;
        if !(0.0..=self.end).contains(&s) {
            return (0.0, 0.0);
        }
        let (sin, cos) = self.phase(s).sin_cos();
        (self.amplitude * sin, self.amplitude * cos * TAU * self.frequency_at(s))
    }
}

/// The C1 cubic Hermite interpolant on [x_0, x_1] with t = (x - x_0) / dx in [0, 1]:
/// h = h00 y0 + h10 dx m0 + h01 y1 + h11 dx m1, h00 = 2t^3 - 3t^2 + 1, h10 = t^3 - 2t^2 + t,
/// h01 = -2t^3 + 3t^2, h11 = t^3 - t^2; returns (h, dh/dx).
fn hermite(t: f64, dx: f64, y0: f64, m0: f64, y1: f64, m1: f64) -> (f64, f64) {
    let t2 = t * t;
    let t3 = t2 * t;
    let h = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * dx * m0
        + (3.0 * t2 - 2.0 * t3) * y1
        + (t3 - t2) * dx * m1;
    let d = (6.0 * t2 - 6.0 * t) * (y0 - y1) / dx + (3.0 * t2 - 4.0 * t + 1.0) * m0 + (3.0 * t2 - 2.0 * t) * m1;
    (h, d)
}

/// Heights and slopes on the uniform grid x_j = j dx, j = 0..K-1, periodic with period K dx
/// (h(x + K dx) = h(x)); between samples the C1 cubic Hermite interpolant of (h_j, m_j).
#[derive(Clone, Debug, PartialEq)]
pub struct SampledProfile {
    step: f64,
    heights: Vec<f64>,
    slopes: Vec<f64>,
}

impl SampledProfile {
    /// From samples at x_j = j `step`, j = 0..K-1 (K >= 2), with the slopes dh/dx there.
    pub fn new(step: f64, heights: Vec<f64>, slopes: Vec<f64>) -> Result<SampledProfile, String> {
        if !(step.is_finite() && step > 0.0) {
            return Err(format!("sample spacing {step} must be > 0"));
        }
        if heights.len() < 2 || heights.len() != slopes.len() {
            return Err(format!(
                "{} heights and {} slopes: need at least two of each, as many slopes as heights",
                heights.len(),
                slopes.len()
            ));
        }
        if heights.iter().chain(slopes.iter()).any(|v| !v.is_finite()) {
            return Err("a sample is not finite".into());
        }
        Ok(SampledProfile { step, heights, slopes })
    }

    /// The sample spacing dx, m.
    #[must_use]
    pub fn step(&self) -> f64 {
        self.step
    }

    /// The period K dx, m.
    #[must_use]
    pub fn period(&self) -> f64 {
        self.step * self.heights.len() as f64
    }

    /// The sampled heights h_j = h(j dx).
    #[must_use]
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }

    /// The sampled slopes m_j = dh/dx(j dx).
    #[must_use]
    pub fn slopes(&self) -> &[f64] {
        &self.slopes
    }
}

impl Profile for SampledProfile {
    fn height_and_slope(&self, x: f64) -> (f64, f64) {
        let count = self.heights.len();
        let mut u = x / self.step;
        if !(0.0..count as f64).contains(&u) {
            // fmod only off the first period: it costs more than the interpolation
            u = u.rem_euclid(count as f64);
        }
        if !u.is_finite() {
            return (f64::NAN, f64::NAN);
        }
        // u in [0, K] (rem_euclid can round up to K itself): truncation is the floor
        let j = (u as usize).min(count - 1);
        let t = u - j as f64;
        let next = if j + 1 == count { 0 } else { j + 1 };
        hermite(t, self.step, self.heights[j], self.slopes[j], self.heights[next], self.slopes[next])
    }
}

/// Why a (distance, height) table was refused. Lines are numbered from 1 as in an editor.
#[derive(Clone, Debug, PartialEq)]
pub enum TableError {
    /// The file could not be read.
    Io { path: String, message: String },
    /// No data rows.
    Empty,
    /// One data row: a profile needs two.
    TooShort,
    /// A row without exactly two fields.
    Columns { line: usize, found: usize },
    /// A field that is not a number.
    NotANumber { line: usize, field: String },
    /// NaN or infinity.
    NotFinite { line: usize },
    /// A distance not greater than the one before it.
    NotIncreasing { line: usize, distance: f64, previous: f64 },
    /// Columns of different lengths given to [`TableProfile::new`].
    Lengths { distances: usize, heights: usize },
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TableError::Io { path, message } => write!(f, "cannot read the road profile table {path}: {message}"),
            TableError::Empty => write!(f, "the road profile table has no data rows"),
            TableError::TooShort => write!(f, "the road profile table has one data row: it needs at least two"),
            TableError::Columns { line, found } => {
                write!(f, "line {line}: {found} fields, expected two (distance, height)")
            }
            TableError::NotANumber { line, field } => write!(f, "line {line}: {field:?} is not a number"),
            TableError::NotFinite { line } => write!(f, "line {line}: NaN or infinite value"),
            TableError::NotIncreasing { line, distance, previous } => {
                write!(f, "line {line}: distance {distance} is not greater than the previous {previous}")
            }
            TableError::Lengths { distances, heights } => {
                write!(f, "{distances} distances and {heights} heights: a table needs one height per distance")
            }
        }
    }
}

impl std::error::Error for TableError {}

/// A measured profile: heights y_i at increasing distances x_i, the C1 cubic Hermite interpolant
/// between them with the slope at x_i that of the parabola through the samples i-1, i, i+1
/// (second-order accurate on an uneven grid: quadratics are reproduced exactly),
///
/// ```text
/// m_i = (d_(i-1) dx_i + d_i dx_(i-1)) / (dx_(i-1) + dx_i),   d_i = (y_(i+1) - y_i) / dx_i,
/// ```
///
/// at the ends that of the parabola through the first (last) three samples (the chord with two
/// samples). Outside [x_0, x_last] the end heights are held with zero slope.
#[derive(Clone, Debug, PartialEq)]
pub struct TableProfile {
    distances: Vec<f64>,
    heights: Vec<f64>,
    slopes: Vec<f64>,
}

impl TableProfile {
    /// From the distances x_i and heights y_i, m (row i of the table is line i + 1 in errors).
    pub fn new(distances: Vec<f64>, heights: Vec<f64>) -> Result<TableProfile, TableError> {
        if distances.is_empty() {
            return Err(TableError::Empty);
        }
        if distances.len() < 2 {
            return Err(TableError::TooShort);
        }
        if heights.len() != distances.len() {
            return Err(TableError::Lengths { distances: distances.len(), heights: heights.len() });
        }
        for (i, (x, y)) in distances.iter().zip(&heights).enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                return Err(TableError::NotFinite { line: i + 1 });
            }
            if i > 0 && *x <= distances[i - 1] {
                return Err(TableError::NotIncreasing { line: i + 1, distance: *x, previous: distances[i - 1] });
            }
        }
        let slopes = parabola_slopes(&distances, &heights);
        Ok(TableProfile { distances, heights, slopes })
    }

    /// Parses CSV text: two columns (distance in m, height in m) separated by a comma, a
    /// semicolon, a tab or spaces; blank lines and lines starting with '#' are skipped; the
    /// first remaining line is a header when none of its fields is a number.
    pub fn from_csv(text: &str) -> Result<TableProfile, TableError> {
        let mut distances = Vec::new();
        let mut heights = Vec::new();
        let mut first = true;
        for (index, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> =
                line.split(|c: char| c == ',' || c == ';' || c.is_whitespace()).filter(|f| !f.is_empty()).collect();
            if first {
                first = false;
                if fields.iter().all(|f| f.parse::<f64>().is_err()) {
                    continue;
                }
            }
            if fields.len() != 2 {
                return Err(TableError::Columns { line: index + 1, found: fields.len() });
            }
            let mut values = [0.0; 2];
            for (value, field) in values.iter_mut().zip(&fields) {
                *value = field
                    .parse::<f64>()
                    .map_err(|_| TableError::NotANumber { line: index + 1, field: field.to_string() })?;
                if !value.is_finite() {
                    return Err(TableError::NotFinite { line: index + 1 });
                }
            }
            if let Some(previous) = distances.last().copied() {
                if values[0] <= previous {
                    return Err(TableError::NotIncreasing { line: index + 1, distance: values[0], previous });
                }
            }
            distances.push(values[0]);
            heights.push(values[1]);
        }
        TableProfile::new(distances, heights)
    }

    /// Reads and parses a CSV file (see [`TableProfile::from_csv`]).
    pub fn from_csv_file(path: impl AsRef<Path>) -> Result<TableProfile, TableError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| TableError::Io { path: path.display().to_string(), message: e.to_string() })?;
        TableProfile::from_csv(&text)
    }

    /// The table's distances x_i, m.
    #[must_use]
    pub fn distances(&self) -> &[f64] {
        &self.distances
    }

    /// The table's heights y_i, m.
    #[must_use]
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }

    /// The slopes m_i used at the samples.
    #[must_use]
    pub fn slopes(&self) -> &[f64] {
        &self.slopes
    }
}

/// The slope at each sample of the parabola through it and its neighbours (see [`TableProfile`]).
fn parabola_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let dx: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let d: Vec<f64> = y.windows(2).zip(&dx).map(|(w, h)| (w[1] - w[0]) / h).collect();
    if n == 2 {
        return vec![d[0], d[0]];
    }
    let mut m = vec![0.0; n];
    for i in 1..n - 1 {
        m[i] = (d[i - 1] * dx[i] + d[i] * dx[i - 1]) / (dx[i - 1] + dx[i]);
    }
    // the parabola through samples 0, 1, 2 at x_0 and through n-3, n-2, n-1 at x_(n-1)
    m[0] = d[0] - (d[1] - d[0]) * dx[0] / (dx[0] + dx[1]);
    m[n - 1] = d[n - 2] + (d[n - 2] - d[n - 3]) * dx[n - 2] / (dx[n - 3] + dx[n - 2]);
    m
}

impl Profile for TableProfile {
    fn height_and_slope(&self, x: f64) -> (f64, f64) {
        let n = self.distances.len();
        if x.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        if x < self.distances[0] {
            return (self.heights[0], 0.0);
        }
        if x > self.distances[n - 1] {
            return (self.heights[n - 1], 0.0);
        }
        // the interval [x_i, x_(i+1)] holding x: the last i < n - 1 with x_i <= x
        let i = (self.distances.partition_point(|d| *d <= x) - 1).min(n - 2);
        let dx = self.distances[i + 1] - self.distances[i];
        let t = (x - self.distances[i]) / dx;
        hermite(t, dx, self.heights[i], self.slopes[i], self.heights[i + 1], self.slopes[i + 1])
    }
}

/// Every kind of road, behind one type.
#[derive(Clone, Debug, PartialEq)]
pub enum RoadProfile {
    /// h = 0.
    Flat,
    Bump(CosineBump),
    Sine(SineProfile),
    Chirp(ChirpProfile),
    /// A uniformly sampled periodic profile, e.g. an ISO 8608 road.
    Sampled(SampledProfile),
    Table(TableProfile),
}

impl Profile for RoadProfile {
    fn height_and_slope(&self, x: f64) -> (f64, f64) {
        match self {
            RoadProfile::Flat => (0.0, 0.0),
            RoadProfile::Bump(p) => p.height_and_slope(x),
            RoadProfile::Sine(p) => p.height_and_slope(x),
            RoadProfile::Chirp(p) => p.height_and_slope(x),
            RoadProfile::Sampled(p) => p.height_and_slope(x),
            RoadProfile::Table(p) => p.height_and_slope(x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_reproduces_a_cubic_with_exact_end_slopes() {
        // p(x) = 1 - x + 2 x^2 - 0.5 x^3 on [0.3, 0.7]
        let p = |x: f64| 1.0 - x + 2.0 * x * x - 0.5 * x * x * x;
        let dp = |x: f64| -1.0 + 4.0 * x - 1.5 * x * x;
        let (a, b) = (0.3, 0.7);
        for k in 0..=10 {
            let x = a + (b - a) * f64::from(k) / 10.0;
            let (h, d) = hermite((x - a) / (b - a), b - a, p(a), dp(a), p(b), dp(b));
            assert!((h - p(x)).abs() < 1e-14 && (d - dp(x)).abs() < 1e-13, "{x}: {h} {d}");
        }
    }

    #[test]
    fn chirp_ends_on_a_zero_and_its_slope_is_the_derivative() {
        for sweep in [Sweep::Linear, Sweep::Logarithmic] {
            let c = ChirpProfile::new(0.01, 0.05, 2.0, 200.0, 10.0, sweep).unwrap();
            assert!(c.end() <= 200.0 && c.end() > 190.0, "{sweep:?}: end {}", c.end());
            let theta_end = c.phase(c.end());
            assert!((theta_end / PI - (theta_end / PI).round()).abs() < 1e-9, "{sweep:?}: {theta_end}");
            for x in [10.5, 57.3, 120.0, 205.0] {
                let e = 1e-6;
                let fd = (c.height(x + e) - c.height(x - e)) / (2.0 * e);
                assert!((fd - c.slope(x)).abs() < 1e-6 * c.slope(x).abs().max(1e-3), "{sweep:?} at {x}");
            }
        }
    }
}
