//! The skyhook baseline (DESIGNS.md section 9): Karnopp's ideal skyhook damper in its active form
//! (Karnopp, Crosby and Harwood, "Vibration control using semi-active force generators", ASME J.
//! Eng. Ind. 96 (1974) 619-626), one per axle, on the absolute velocity of the body where the
//! axle's suspension is attached,
//!
//! ```text
//! u1 = -c_f (v_b - b1 phi_dot),   u2 = -c_r (v_b + b2 phi_dot)    (+ N r, static_feedback)
//! ```
//!
//! Tuning rule: each axle's share of the body, m_f = m_b b2 / (b1 + b2), m_r = m_b b1 / (b1 + b2),
//! on its ride rate RR = k_s k_t / (k_s + k_t) (suspension and tyre springs in series) is a
//! one-degree-of-freedom oscillator; the skyhook gives it the damping ratio zeta:
//!
//! ```text
//! c_i = 2 zeta sqrt(RR_i m_i)
//! ```
//!
//! zeta = 1/sqrt(2) is the smallest for which that oscillator's transmissibility
//! RR / (m s^2 + c s + RR) has no resonant peak (|T(j w)| <= 1 at every w). The passive dampers
//! c_sf, c_sr stay in parallel. The axles are independent sprung masses exactly when
//! I = m_b b1 b2 (dynamic index 1; 0.88 at the defaults).

use super::{static_feedback, Controller, DesignError};
use crate::halfcar::parameters::state::{PHI_DOT, V_B};
use crate::halfcar::HalfCarParameters;
use nalgebra::DMatrix;

/// The skyhook damping coefficients, N s/m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyhookGains {
    pub front: f64,
    pub rear: f64,
}

/// c_i = 2 zeta sqrt(RR_i m_i) of the module docs.
///
/// # Errors
/// [`DesignError::InvalidSpecification`] unless zeta is finite and positive and both ride rates
/// are positive (a zero spring gives no oscillator to damp).
pub fn gains(p: &HalfCarParameters, zeta: f64) -> Result<SkyhookGains, DesignError> {
    let wheelbase = p.b1 + p.b2;
    let ride_rate = |k_s: f64, k_t: f64| k_s * k_t / (k_s + k_t);
    let (rr_f, rr_r) = (ride_rate(p.k_sf, p.k_tf), ride_rate(p.k_sr, p.k_tr));
    let (m_f, m_r) = (p.m_b * p.b2 / wheelbase, p.m_b * p.b1 / wheelbase);
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(zeta) && positive(rr_f) && positive(rr_r)) {
        return Err(DesignError::invalid(format!(
            "the skyhook needs zeta > 0 and positive ride rates (zeta = {zeta}, ride rates {rr_f}, {rr_r} N/m)"
        )));
    }
    Ok(SkyhookGains { front: 2.0 * zeta * (rr_f * m_f).sqrt(), rear: 2.0 * zeta * (rr_r * m_r).sqrt() })
}

/// The controller with inputs [phi_dot, v_b, x_b_ref, phi_ref] (measurement: the plant states
/// PHI_DOT and V_B), no states.
///
/// # Errors
/// As [`static_feedback::design`].
pub fn design(p: &HalfCarParameters, gains: SkyhookGains) -> Result<Controller, DesignError> {
    let plant = p.matrices();
    let mut measurement = DMatrix::zeros(2, 8);
    measurement[(0, PHI_DOT)] = 1.0;
    measurement[(1, V_B)] = 1.0;
    // u = -K_z [phi_dot; v_b]
    let k_z = DMatrix::from_row_slice(2, 2, &[-gains.front * p.b1, gains.front, gains.rear * p.b2, gains.rear]);
    static_feedback::design(&plant.system, &k_z, measurement)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_axle_oscillator_gets_the_damping_ratio() {
        // m x'' + c x' + RR x = 0 with c = 2 zeta sqrt(RR m): roots -zeta w_n +- j w_n sqrt(1 - zeta^2)
        let p = HalfCarParameters::default();
        let g = gains(&p, 0.5).unwrap();
        let m = p.m_b * p.b2 / (p.b1 + p.b2);
        let rr = p.k_sf * p.k_tf / (p.k_sf + p.k_tf);
        let w_n = (rr / m).sqrt();
        let re = -g.front / (2.0 * m);
        assert!((re + 0.5 * w_n).abs() < 1e-12 * w_n);
    }

    #[test]
    fn the_forces_oppose_the_body_velocity_at_each_attachment() {
        let p = HalfCarParameters::default();
        let g = gains(&p, 1.0 / 2f64.sqrt()).unwrap();
        let k = design(&p, g).unwrap();
        // the front attachment moves up at 1 m/s (v_b = 1, phi_dot = 0): u1 = -c_f, u2 = -c_r
        let d = k.system.d();
        assert!((d[(0, 1)] + g.front).abs() < 1e-9 * g.front && (d[(1, 1)] + g.rear).abs() < 1e-9 * g.rear);
        // pitch rate 1 rad/s (nose down): the front attachment moves by -b1, the rear by +b2
        assert!(
            (d[(0, 0)] - g.front * p.b1).abs() < 1e-9 * g.front && (d[(1, 0)] + g.rear * p.b2).abs() < 1e-9 * g.rear
        );
    }
}
