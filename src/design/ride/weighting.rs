//! The frequency weighting Wk of ISO 2631-1:1997 (vertical whole-body vibration, seated; Annex A)
//! as a continuous-time filter, and the frequency-weighted RMS acceleration of a trace.
//!
//! ```text
//! Wk(s) = H_h(s) H_l(s) H_t(s) H_s(s),  w_i = 2 pi f_i,
//! H_h = s^2 / (s^2 + w1 s / Q1 + w1^2)                          band-limiting high pass
//! H_l = w2^2 / (s^2 + w2 s / Q2 + w2^2)                         band-limiting low pass
//! H_t = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)            acceleration-velocity transition
//! H_s = (w5/w6)^2 (1 + s / (Q5 w5) + s^2 / w5^2) / (1 + s / (Q6 w6) + s^2 / w6^2)   upward step
//! ```
//!
//! f1 = 0.4 Hz, Q1 = 1/sqrt(2), f2 = 100 Hz, Q2 = 1/sqrt(2), f3 = f4 = 12.5 Hz, Q4 = 0.63,
//! f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91, gain K = 1: ISO 2631-1:1997 Annex A and
//! ISO 8041 Table (reproduced in the Larson Davis HVM200 reference manual, Table 3.1, "source:
//! ISO 8041"); the same four factors are those of Rimell and Mansfield, "Design of digital
//! filters for frequency weightings required for risk assessments of workers exposed to
//! vibration", Industrial Health 45 (2007) 512-519. The upward step rises from (f5/f6)^2 = 0.50
//! at low frequency to 1: with it |Wk| = 0.482 at 1 Hz as ISO 2631-1 Table 3 tabulates.
//!
//! A trace sampled every dt is filtered exactly under first-order hold (the acceleration linear
//! between samples): over each interval [x; a; a'] evolves by the matrix exponential of
//! [[A, B, 0], [0, 0, 1], [0, 0, 0]] dt ([`crate::lti::exosystem_transition`] with the ramp
//! exosystem), from a zero initial state.

use super::{realize, state_space_parts};
use crate::design::transfer::C64;
use crate::lti::{exosystem_transition, ramp_exosystem, StateSpace};
use std::f64::consts::{FRAC_1_SQRT_2, TAU};

/// The parameters of a weighting of the ISO 2631-1 / ISO 8041 form (frequencies in Hz).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weighting {
    pub f1: f64,
    pub q1: f64,
    pub f2: f64,
    pub q2: f64,
    pub f3: f64,
    pub f4: f64,
    pub q4: f64,
    pub f5: f64,
    pub q5: f64,
    pub f6: f64,
    pub q6: f64,
}

/// Wk of ISO 2631-1:1997 Annex A (vertical, seated, standing and recumbent except the head).
pub const WK: Weighting = Weighting {
    f1: 0.4,
    q1: FRAC_1_SQRT_2,
    f2: 100.0,
    q2: FRAC_1_SQRT_2,
    f3: 12.5,
    f4: 12.5,
    q4: 0.63,
    f5: 2.37,
    q5: 0.91,
    f6: 3.35,
    q6: 0.91,
};

/// A second-order section (b2 s^2 + b1 s + b0) / (s^2 + (w / q) s + w^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Section {
    pub b: [f64; 3],
    pub w: f64,
    pub q: f64,
}

impl Section {
    fn at(&self, s: C64) -> C64 {
        (s * s * self.b[2] + s * self.b[1] + self.b[0]) / (s * s + s * (self.w / self.q) + self.w * self.w)
    }
}

impl Weighting {
    /// The four factors H_h, H_l, H_t, H_s as second-order sections.
    pub(crate) fn sections(&self) -> [Section; 4] {
        let [w1, w2, w3, w4, w5, w6] = [self.f1, self.f2, self.f3, self.f4, self.f5, self.f6].map(|f| TAU * f);
        [
            Section { b: [0.0, 0.0, 1.0], w: w1, q: self.q1 },
            Section { b: [w2 * w2, 0.0, 0.0], w: w2, q: self.q2 },
            // (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2) = w4^2 (1 + s/w3) / (s^2 + w4 s/Q4 + w4^2)
            Section { b: [w4 * w4, w4 * w4 / w3, 0.0], w: w4, q: self.q4 },
            // (w5/w6)^2 (1 + s/(Q5 w5) + s^2/w5^2) / (...) = (s^2 + w5 s/Q5 + w5^2) / (s^2 + w6 s/Q6 + w6^2)
            Section { b: [w5 * w5, w5 / self.q5, 1.0], w: w6, q: self.q6 },
        ]
    }

    /// W(j 2 pi f) from the product of the four factors.
    #[must_use]
    pub fn response(&self, frequency: f64) -> C64 {
        let s = C64::new(0.0, TAU * frequency);
        self.sections().iter().map(|sec| sec.at(s)).product()
    }

    /// |W(j 2 pi f)|.
    #[must_use]
    pub fn magnitude(&self, frequency: f64) -> f64 {
        self.response(frequency).norm()
    }

    /// The filter as a state-space system (8 states, one input, one output, D = 0): the four
    /// sections in cascade, each with the states [w x1, x1'] of its controllable canonical form.
    #[must_use]
    pub fn state_space(&self) -> StateSpace {
        realize(&self.sections())
    }
}

/// The root mean square of a trace, sqrt(sum x_k^2 / N); 0 for an empty trace.
#[must_use]
pub fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

/// The weighted trace: `weighting` applied to `acceleration` sampled every `dt` (s), exactly
/// under first-order hold, from rest. Output k is at the time of sample k.
pub fn weighted_trace(weighting: &Weighting, acceleration: &[f64], dt: f64) -> Result<Vec<f64>, String> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(format!("sample interval {dt} s must be > 0"));
    }
    if acceleration.iter().any(|a| !a.is_finite()) {
        return Err("the acceleration trace has a non-finite sample".into());
    }
    let system = weighting.state_space();
    let (a, b, c, d) = state_space_parts(&system);
    let n = a.nrows();
    let (g, s) = ramp_exosystem(b);
    let transition = exosystem_transition(a, &g, &s, dt);
    let phi = transition.columns(0, n).into_owned();
    let gamma_u = transition.column(n).into_owned();
    let gamma_rate = transition.column(n + 1).into_owned();
    let (c, d0) = (c.row(0).into_owned(), d[(0, 0)]);
    let mut x = nalgebra::DVector::zeros(n);
    let mut out = Vec::with_capacity(acceleration.len());
    for (k, &u) in acceleration.iter().enumerate() {
        out.push((&c * &x)[(0, 0)] + d0 * u);
        if let Some(&next) = acceleration.get(k + 1) {
            let rate = (next - u) / dt;
            x = &phi * &x + &gamma_u * u + &gamma_rate * rate;
        }
    }
    Ok(out)
}

/// The Wk-weighted RMS acceleration of a trace sampled every `dt` (ISO 2631-1 eq. 1, a_w), the
/// filter starting from rest at the first sample and the RMS taken over every sample.
pub fn weighted_rms(acceleration: &[f64], dt: f64) -> Result<f64, String> {
    Ok(rms(&weighted_trace(&WK, acceleration, dt)?))
}
