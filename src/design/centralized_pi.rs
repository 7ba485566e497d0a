//! Centralized PI from Markov parameters (section 3.1.1, eq. 6-9; DESIGNS.md section 1):
//! u = Kp e + Ki ∫e, e = r - y, order 2.
//!
//! The paper's method is Kp = M^-1 diag(kp1, kp2), Ki = eps G(0)^-1 with M printed as "CB" (eq. 6).
//! This plant's C B is zero (relative degree 2), so the first non-zero Markov parameter C A B is
//! used. The printed gains (eq. 8, 9) are kept as given: they are stabilizing with this sign
//! convention (slowest closed-loop pole about -0.028 rad/s).

use super::markov::{dc_gain, markov_parameter};
use super::{finite, inverse, Controller};
use crate::lti::StateSpace;
use nalgebra::DMatrix;

/// Kp and Ki (2 x 2, rows u1 u2, columns e_x_b e_phi).
#[derive(Clone, Debug, PartialEq)]
pub struct PiGains {
    pub kp: DMatrix<f64>,
    pub ki: DMatrix<f64>,
}

/// Eq. (8): Kp = 1e5 [1.4483 -1.8103; 0.8276 0.9655]; eq. (9): Ki = 1e3 [5.7891 -7.3593; 2.2236 3.8072].
pub fn printed_gains() -> PiGains {
    PiGains {
        kp: DMatrix::from_row_slice(2, 2, &[1.4483e5, -1.8103e5, 0.8276e5, 0.9655e5]),
        ki: DMatrix::from_row_slice(2, 2, &[5.7891e3, -7.3593e3, 2.2236e3, 3.8072e3]),
    }
}

/// The method: Kp = (C A B)^-1 diag(kp1, kp2), Ki = eps G(0)^-1 (paper: kp1 = 6, kp2 = 7, eps = 0.2).
pub fn method_gains(plant: &StateSpace, kp1: f64, kp2: f64, eps: f64) -> Result<PiGains, String> {
    if plant.c.nrows() != 2 || plant.b.ncols() != 2 {
        return Err("the centralized PI needs a plant with two inputs and two outputs".into());
    }
    let cab = markov_parameter(plant, 1);
    let cab_inv = inverse("C A B", &cab)?;
    let g0_inv = inverse("G(0)", &dc_gain(plant)?)?;
    let kp = cab_inv * DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&[kp1, kp2]));
    let ki = g0_inv * eps;
    finite("Kp", &kp)?;
    finite("Ki", &ki)?;
    Ok(PiGains { kp, ki })
}

/// The controller: x_c' = e, u = Ki x_c + Kp e, as a [`Controller`] with inputs [y; r].
pub fn controller(gains: &PiGains, plant: &StateSpace) -> Controller {
    let k = StateSpace {
        a: DMatrix::zeros(2, 2),
        b: DMatrix::identity(2, 2),
        c: gains.ki.clone(),
        d: gains.kp.clone(),
    };
    Controller::from_error_feedback(k, &plant.c)
}
