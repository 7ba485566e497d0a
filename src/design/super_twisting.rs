//! The super-twisting algorithm (Levant, "Sliding order and sliding accuracy in sliding mode
//! control", Int. J. Control 58 (1993) 1247-1263) on one sliding variable s with s' = v + rho:
//!
//! ```text
//! v = -k1 |s|^(1/2) sgn(s) + w,   w' = -k2 sgn(s)
//! ```
//!
//! Gains for a perturbation whose derivative is bounded, |rho'| <= L (Moreno and Osorio, "Strict
//! Lyapunov functions for the super-twisting algorithm", IEEE TAC 57 (2012) 1035-1040: with
//! rho' in the second equation, delta_1 = 0 and delta_2 = L, s and s' reach zero in finite time
//! when k1 > 0 and k2 > 3 L + 2 L^2 / k1^2):
//!
//! ```text
//! k1 = 1.5 sqrt(L)   (the first gain of Levant's robust differentiator, Automatica 34 (1998) 379-384)
//! k2 = 1.1 (3 L + 2 L^2 / k1^2) = 4.2778 L
//! ```
//!
//! Sampled at T with the integrator stepped by explicit Euler, w_(k+1) = w_k - T k2 sgn(s_k). A
//! boundary layer eps > 0 replaces sgn(s) by sat(s / eps) in both terms (eps = 0: the algorithm
//! itself).

use super::DesignError;

/// The two gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    pub k1: f64,
    pub k2: f64,
}

/// Margin over the Moreno-Osorio bound on k2.
const K2_MARGIN: f64 = 1.1;

/// k1, k2 of the module docs for the bound L on |rho'|.
///
/// # Errors
/// [`DesignError::InvalidSpecification`] unless L is finite and positive.
pub fn gains(l: f64) -> Result<Gains, DesignError> {
    if !(l.is_finite() && l > 0.0) {
        return Err(DesignError::invalid(format!("the perturbation bound L = {l} must be finite and positive")));
    }
    let k1 = 1.5 * l.sqrt();
    Ok(Gains { k1, k2: K2_MARGIN * moreno_osorio_bound(l, k1) })
}

/// The smallest k2 of Moreno and Osorio's condition for k1 (delta_1 = 0, delta_2 = L).
#[must_use]
pub fn moreno_osorio_bound(l: f64, k1: f64) -> f64 {
    3.0 * l + 2.0 * l * l / (k1 * k1)
}

/// sgn(s), or sat(s / eps) inside a boundary layer eps > 0 (sgn(0) = 0).
#[must_use]
pub fn switching(s: f64, boundary_layer: f64) -> f64 {
    if boundary_layer > 0.0 {
        (s / boundary_layer).clamp(-1.0, 1.0)
    } else if s > 0.0 {
        1.0
    } else if s < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// One sample of the algorithm: v at s with the integrator at w, and the integrator's next value
/// a sample `period` later.
#[must_use]
pub fn sample(gains: Gains, s: f64, w: f64, period: f64, boundary_layer: f64) -> (f64, f64) {
    let sw = switching(s, boundary_layer);
    (-gains.k1 * s.abs().sqrt() * sw + w, w - period * gains.k2 * sw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gains_meet_the_lyapunov_condition_with_its_margin() {
        for l in [1e-3, 1.0, 15.0, 1e4] {
            let g = gains(l).unwrap();
            assert!((g.k1 - 1.5 * l.sqrt()).abs() < 1e-12 * g.k1);
            assert!(g.k2 > moreno_osorio_bound(l, g.k1));
            assert!((g.k2 / l - 1.1 * (3.0 + 2.0 / 2.25)).abs() < 1e-12);
        }
        assert!(gains(0.0).is_err() && gains(f64::NAN).is_err());
    }

    #[test]
    fn a_constant_rate_perturbation_is_rejected_to_the_sampling_accuracy() {
        // s' = v + rho, rho = L t (|rho'| = L): the sampled loop keeps |s| of the order of
        // k2 T^2 (Levant 1993: second-order sliding accuracy O(T^2)) once it slides.
        let l = 2.0;
        let g = gains(l).unwrap();
        for period in [1e-3, 1e-4] {
            let (mut s, mut w) = (0.5, 0.0);
            let mut worst = 0.0f64;
            let steps = (5.0 / period) as usize;
            for k in 0..steps {
                let t = k as f64 * period;
                let (v, w_next) = sample(g, s, w, period, 0.0);
                // exact over the sample: rho is a ramp
                s += (v + l * t) * period + 0.5 * l * period * period;
                w = w_next;
                if t > 4.0 {
                    worst = worst.max(s.abs());
                }
            }
            assert!(worst < 10.0 * g.k2 * period * period, "T = {period}: |s| = {worst:e}");
        }
    }
}
