//! ISO 8608 random road profiles, reproducible bit for bit on every platform.
//!
//! ISO 8608:2016 classifies a road by the displacement PSD of its profile (one-sided, m^3 per
//! cycle/m), fitted as
//!
//! ```text
//! Gd(n) = Gd(n0) (n / n0)^(-w),   n0 = 0.1 cycles/m,   w = 2,
//! ```
//!
//! with Gd(n0) the geometric mean of the class (the standard's Table; reproduced by Agostinacchio,
//! Ciampa and Olita, "The vibrations induced by surface irregularities in road pavements - a
//! Matlab approach", Eur. Transp. Res. Rev. 6 (2014) 267-275, and by Loprencipe and Zoccali,
//! "Use of generated artificial road profiles in road roughness evaluation", J. Mod. Transport.
//! 25 (2017) 24-33): A 16, B 64, C 256, D 1024, E 4096, F 16384, G 65536, H 262144 (1e-6 m^3).
//!
//! The profile is the harmonic superposition of the standard (as Agostinacchio et al. write it):
//!
//! ```text
//! h(x) = sum_k a_k cos(2 pi n_k x + phi_k),   a_k = sqrt(2 Gd(n_k) dn),   n_k = k dn,  dn = 1 / P,
//! ```
//!
//! over every k with n_k in the band [n_lo, n_hi] (default the standard's 0.011 .. 2.83
//! cycles/m, wavelengths 91 m .. 0.35 m), random phases phi_k, period P = K dx. Each line carries
//! the power a_k^2 / 2 = Gd(n_k) dn, so the PSD is Gd(n) on every line of the band. Sampled at
//! x_j = j dx it is an inverse DFT: [h_j + i dh/dx_j] = sum_k Z_k e^(2 pi i j k / K) with the
//! Hermitian spectra of h and of its exact derivative packed into one complex spectrum,
//!
//! ```text
//! Z_k = c_k (1 - w_k) / 2,   Z_(K-k) = conj(c_k) (1 + w_k) / 2,   c_k = a_k e^(i phi_k),  w_k = 2 pi n_k,
//! ```
//!
//! computed by a radix-2 FFT; between samples the road is the C1 cubic Hermite interpolant of
//! (h_j, dh/dx_j) ([`SampledProfile`]), periodic with period P.
//!
//! Resolution: dx = 1/32 m by default, 11.3 samples on the shortest wavelength of the standard
//! band (0.353 m); the Hermite interpolant of a sinusoid with s samples per wavelength is off by
//! about (2 pi / s)^4 / 384 of its amplitude, 2.5e-4 there, less below. Components: every line
//! k / P of the band, K dx >= the requested length and >= 1 / n_lo (K a power of two); 1 km
//! gives P = 1024 m and 2 886 lines, spaced 1 / P: the profile does not repeat within P.
//!
//! Speeds covered: a wheel at speed v sees the temporal frequency f = v n, so the band
//! 0.011 .. 2.83 cycles/m covers the vehicle's 0.5 .. 30 Hz for 10.6 m/s <= v <= 45 m/s
//! (30 / 2.83 .. 0.5 / 0.011); at 60 km/h it spans 0.18 .. 47 Hz. Other speeds: set `band`.
//!
//! Reproducibility: everything that determines the samples uses only +, -, *, / and sqrt on
//! binary64 (correctly rounded under IEEE 754 on every platform Rust targets; Rust does not
//! contract a * b + c into a fused multiply-add), in a fixed order: the PRNG is SplitMix64
//! (Steele, Lea and Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014; the
//! constants of Vigna's reference implementation), a uniform double is (z >> 11) 2^-53, each
//! phase is drawn by rejection: (u, v) = (2 U1 - 1, 2 U2 - 1) until 0 < r^2 = u^2 + v^2 <= 1, then
//! e^(i phi) = (u + i v) / sqrt(r^2), one phase per line by increasing k; the FFT's twiddle
//! factors come from our own Taylor polynomials of sin and cos on |u| <= pi/4 (below). The
//! classes differ by factors 4 in Gd(n0), so for one seed class X is exactly 2^(X - A) times
//! class A.

use super::road::SampledProfile;
use std::f64::consts::TAU;

/// n0 = 0.1 cycles/m, the reference spatial frequency of ISO 8608.
pub const N0: f64 = 0.1;

pub use super::iso8608_band::STANDARD_BAND;

/// The default sample spacing, m (a power of two: x_j = j dx is exact).
pub const DEFAULT_STEP: f64 = 1.0 / 32.0;

/// The largest sample count a generated profile may have (2^24; 524 km at 1/32 m).
pub const MAX_SAMPLES: usize = 1 << 24;

/// ISO 8608 road classes, A (very good) to H (very poor).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RoadClass {
    A,
    B,
    C,
    D,
    E,
    F,
    G,
    H,
}

impl RoadClass {
    /// A to H in order.
    pub const ALL: [RoadClass; 8] = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
        RoadClass::F,
        RoadClass::G,
        RoadClass::H,
    ];

    /// Gd(n0), m^3: the geometric mean of the class's range (ISO 8608:2016 Table; see the module
    /// docs for the published reproductions).
    #[must_use]
    pub fn gd_n0(self) -> f64 {
        match self {
            RoadClass::A => 16e-6,
            RoadClass::B => 64e-6,
            RoadClass::C => 256e-6,
            RoadClass::D => 1024e-6,
            RoadClass::E => 4096e-6,
            RoadClass::F => 16384e-6,
            RoadClass::G => 65536e-6,
            RoadClass::H => 262144e-6,
        }
    }

    /// Gd(n) = Gd(n0) (n / n0)^-2, m^3, at a spatial frequency n > 0 (cycles/m).
    #[must_use]
    pub fn displacement_psd(self, n: f64) -> f64 {
        let ratio = N0 / n;
        self.gd_n0() * ratio * ratio
    }

    /// The class of a letter 'A'..'H' (either case).
    #[must_use]
    pub fn from_letter(letter: char) -> Option<RoadClass> {
        let index = "ABCDEFGH".find(letter.to_ascii_uppercase())?;
        RoadClass::ALL.get(index).copied()
    }

    /// Its letter.
    #[must_use]
    pub fn letter(self) -> char {
        b"ABCDEFGH"[self as usize] as char
    }
}

/// What determines an ISO 8608 road: class, seed, length, resolution and band.
#[derive(Clone, Debug, PartialEq)]
pub struct Iso8608Road {
    pub class: RoadClass,
    pub seed: u64,
    /// The profile is at least this long (m) before it repeats.
    pub length: f64,
    /// Sample spacing dx, m.
    pub step: f64,
    /// [n_lo, n_hi], cycles/m: the lines k / P inside it carry Gd(n); n_hi < 1 / (2 dx).
    pub band: (f64, f64),
}

/// One line of the harmonic superposition: a cos(2 pi n x + phi) = Re(c e^(2 pi i n x)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// k: n_k = k / P.
    pub index: usize,
    /// n_k, cycles/m.
    pub frequency: f64,
    /// a_k, m.
    pub amplitude: f64,
    /// (cos phi_k, sin phi_k).
    pub phase: (f64, f64),
}

impl Iso8608Road {
    /// Class, seed and length with the default resolution and the standard's band.
    #[must_use]
    pub fn new(class: RoadClass, seed: u64, length: f64) -> Iso8608Road {
        Iso8608Road { class, seed, length, step: DEFAULT_STEP, band: STANDARD_BAND }
    }

    /// K, the number of samples in one period: the smallest power of two with K dx >= length and
    /// K dx >= 1 / n_lo.
    pub fn sample_count(&self) -> Result<usize, String> {
        let (lo, hi) = self.band;
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(format!("ISO 8608 road: step {} must be > 0", self.step));
        }
        if !(self.length.is_finite() && self.length > 0.0) {
            return Err(format!("ISO 8608 road: length {} must be > 0", self.length));
        }
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return Err(format!("ISO 8608 road: band [{lo}, {hi}] cycles/m must have 0 < n_lo < n_hi"));
        }
        if hi >= 0.5 / self.step {
            return Err(format!(
                "ISO 8608 road: n_hi = {hi} cycles/m is not below the Nyquist frequency {} of the step {} m",
                0.5 / self.step,
                self.step
            ));
        }
        let needed = (self.length / self.step).max(1.0 / (lo * self.step)).ceil();
        if needed > MAX_SAMPLES as f64 {
            return Err(format!("ISO 8608 road: {needed} samples needed, more than the {MAX_SAMPLES} allowed"));
        }
        Ok((needed as usize).next_power_of_two().max(2))
    }

    /// The lines of the superposition (n_k, a_k, phi_k), by increasing k.
    pub fn lines(&self) -> Result<Vec<Line>, String> {
        let count = self.sample_count()?;
        let period = count as f64 * self.step;
        let (lo, hi) = self.band;
        let first = ((lo * period).ceil() as usize).max(1);
        let last = ((hi * period).floor() as usize).min(count / 2 - 1);
        if last < first {
            return Err(format!("ISO 8608 road: no line k / {period} m in the band [{lo}, {hi}]"));
        }
        // a_k = sqrt(2 Gd(n0) (n0 / n_k)^2 / P) = sqrt(2 Gd(n0) / P) n0 P / k
        let scale = (2.0 * self.class.gd_n0() / period).sqrt() * (N0 * period);
        let mut rng = SplitMix64::new(self.seed);
        Ok((first..=last)
            .map(|k| Line {
                index: k,
                frequency: k as f64 / period,
                amplitude: scale / k as f64,
                phase: rng.unit_phasor(),
            })
            .collect())
    }

    /// The sampled road: heights and exact slopes on x_j = j dx, j < K, Hermite between.
    pub fn generate(&self) -> Result<SampledProfile, String> {
        let count = self.sample_count()?;
        let period = count as f64 * self.step;
        let lines = self.lines()?;
        let mut re = vec![0.0; count];
        let mut im = vec![0.0; count];
        for line in &lines {
            let k = line.index;
            let omega = TAU * k as f64 / period;
            let (c_re, c_im) = (line.amplitude * line.phase.0, line.amplitude * line.phase.1);
            let (minus, plus) = (0.5 * (1.0 - omega), 0.5 * (1.0 + omega));
            re[k] = c_re * minus;
            im[k] = c_im * minus;
            re[count - k] = c_re * plus;
            im[count - k] = -c_im * plus;
        }
        inverse_fft(&mut re, &mut im);
        SampledProfile::new(self.step, re, im)
    }
}

/// SplitMix64 (Steele, Lea and Flood 2014; Vigna's constants).
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    #[must_use]
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64 { state: seed }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): (z >> 11) 2^-53.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// (cos phi, sin phi) with phi uniform on the circle, by rejection from the square.
    pub fn unit_phasor(&mut self) -> (f64, f64) {
        loop {
            let u = 2.0 * self.next_f64() - 1.0;
            let v = 2.0 * self.next_f64() - 1.0;
            let r2 = u * u + v * v;
            if r2 > 0.0 && r2 <= 1.0 {
                let r = r2.sqrt();
                return (u / r, v / r);
            }
        }
    }
}

/// 1/n!, n = 0..18, for the Taylor polynomials (IEEE divisions in a fixed order, at compile time).
const INV_FACT: [f64; 19] = {
    let mut table = [1.0; 19];
    let mut n = 1;
    while n < 19 {
        table[n] = table[n - 1] / n as f64;
        n += 1;
    }
    table
};

/// (sin u, cos u) for |u| <= pi/4 from the Taylor polynomials of degree 17 and 18 (Horner in
/// u^2): sin u = u (1 - u^2/3! + ... + u^16/17!), cos u = 1 - u^2/2! + ... + u^18/18!; the first
/// omitted terms are below 2e-19 there.
fn sin_cos_small(u: f64) -> (f64, f64) {
    let u2 = u * u;
    let mut s = INV_FACT[17];
    for n in [15, 13, 11, 9, 7, 5, 3, 1] {
        s = INV_FACT[n] - u2 * s;
    }
    let mut c = INV_FACT[18];
    for n in [16, 14, 12, 10, 8, 6, 4, 2, 0] {
        c = INV_FACT[n] - u2 * c;
    }
    (u * s, c)
}

/// (sin 2 pi t, cos 2 pi t) for t in [0, 1/2], reduced to |u| <= pi/4 by the exact folds
/// t -> 1/2 - t and t -> 1/4 - t (t is a dyadic fraction here, so they are exact).
fn sin_cos_turns(t: f64) -> (f64, f64) {
    if t > 0.25 {
        let (s, c) = sin_cos_turns(0.5 - t);
        return (s, -c);
    }
    if t > 0.125 {
        let (s, c) = sin_cos_small(TAU * (0.25 - t));
        return (c, s);
    }
    sin_cos_small(TAU * t)
}

/// In place, unnormalized inverse DFT: x_j <- sum_k x_k e^(+2 pi i j k / K), K a power of two;
/// iterative radix-2 decimation in time.
fn inverse_fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    debug_assert!(n.is_power_of_two() && im.len() == n);
    // bit-reversal permutation
    let bits = n.trailing_zeros();
    for i in 0..n {
        let j = i.reverse_bits() >> (usize::BITS - bits);
        if j > i {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let half = n / 2;
    let twiddles: Vec<(f64, f64)> = (0..half).map(|m| sin_cos_turns(m as f64 / n as f64)).collect();
    let mut len = 2;
    while len <= n {
        let stride = n / len;
        for start in (0..n).step_by(len) {
            for j in 0..len / 2 {
                let (s, c) = twiddles[j * stride];
                let (a, b) = (start + j, start + j + len / 2);
                let tr = c * re[b] - s * im[b];
                let ti = c * im[b] + s * re[b];
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len *= 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taylor_sin_cos_agree_with_libm_to_a_few_ulp() {
        for m in 0..=4096 {
            let t = f64::from(m) / 8192.0;
            let (s, c) = sin_cos_turns(t);
            let (ls, lc) = (TAU * t).sin_cos();
            assert!((s - ls).abs() < 4e-16 && (c - lc).abs() < 4e-16, "t = {t}: {s} {c} vs {ls} {lc}");
        }
    }

    #[test]
    fn inverse_fft_matches_the_direct_sum() {
        let n = 64;
        let mut rng = SplitMix64::new(7);
        let x: Vec<(f64, f64)> = (0..n).map(|_| (rng.next_f64() - 0.5, rng.next_f64() - 0.5)).collect();
        let (mut re, mut im): (Vec<f64>, Vec<f64>) = x.iter().copied().unzip();
        inverse_fft(&mut re, &mut im);
        for j in 0..n {
            let (mut sr, mut si) = (0.0, 0.0);
            for (k, (xr, xi)) in x.iter().enumerate() {
                let (s, c) = (TAU * (j * k) as f64 / n as f64).sin_cos();
                sr += xr * c - xi * s;
                si += xr * s + xi * c;
            }
            assert!((re[j] - sr).abs() < 1e-13 && (im[j] - si).abs() < 1e-13, "{j}");
        }
    }

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // Vigna's splitmix64.c seeded with 1234567: the first outputs
        let mut rng = SplitMix64::new(1234567);
        let expected = [
            6457827717110365317u64,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821,
        ];
        for e in expected {
            assert_eq!(rng.next_u64(), e);
        }
    }
}
