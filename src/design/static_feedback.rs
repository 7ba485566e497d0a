//! Static feedback of measured plant signals with a reference feedforward (DESIGNS.md sections 8
//! and 9): the LQR and skyhook designs.
//!
//! ```text
//! u = -K_z z + N r,   z = M x,   K = K_z M,   N = -(C (A - B K)^-1 B)^-1
//! ```
//!
//! N makes the closed loop's static gain from r to y the identity, so a constant reference is
//! held without offset on the nominal plant ("reference input" of full-state feedback: Franklin,
//! Powell and Emami-Naeini, *Feedback Control of Dynamic Systems*, chapter 7). Where K acts on
//! velocities only (skyhook), N = G(0)^-1. With r = 0 it plays no part. No controller states.

use super::linalg::{checked_inverse, ensure_finite};
use super::{Controller, DesignError};
use crate::lti::StateSpace;
use nalgebra::DMatrix;

/// The controller u = -K_z z + N r with inputs [z; r] and no states.
///
/// # Errors
/// [`DesignError::InvalidSpecification`] if the shapes do not fit the plant;
/// [`DesignError::Infeasible`] if the closed loop has a pole at s = 0 or its static gain from r
/// to y is singular (no feedforward holds the reference); [`DesignError::NumericalFailure`] for
/// non-finite gains.
pub fn design(plant: &StateSpace, k_z: &DMatrix<f64>, measurement: DMatrix<f64>) -> Result<Controller, DesignError> {
    let (n, nu, ny) = (plant.states(), plant.inputs(), plant.outputs());
    let nz = measurement.nrows();
    if measurement.ncols() != n || k_z.shape() != (nu, nz) {
        return Err(DesignError::invalid(format!(
            "static feedback: K_z is {}x{} and the measurement {}x{}, the plant has {nu} inputs and {n} states",
            k_z.nrows(),
            k_z.ncols(),
            measurement.nrows(),
            measurement.ncols()
        )));
    }
    ensure_finite("the feedback gain", k_z)?;
    let a_cl = plant.a() - plant.b() * k_z * &measurement;
    let a_cl_inverse = checked_inverse("the closed-loop A - B K", &a_cl, DesignError::Infeasible)?;
    let dc_gain = -(plant.c() * a_cl_inverse * plant.b());
    let feedforward =
        checked_inverse("the closed loop's static gain C (B K - A)^-1 B", &dc_gain, DesignError::Infeasible)?;
    let mut d = DMatrix::zeros(nu, nz + ny);
    d.columns_mut(0, nz).copy_from(&(-k_z));
    d.columns_mut(nz, ny).copy_from(&feedforward);
    ensure_finite("the reference feedforward", &d)?;
    let system = StateSpace::new(DMatrix::zeros(0, 0), DMatrix::zeros(0, nz + ny), DMatrix::zeros(nu, 0), d)?;
    Ok(Controller { system, measurement })
}

/// The reference feedforward N of a static controller of [`design`] (its D columns after z).
#[must_use]
pub fn feedforward(controller: &Controller) -> DMatrix<f64> {
    let nz = controller.measured();
    let d = controller.system.d();
    d.columns(nz, d.ncols().saturating_sub(nz)).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::interconnect::closed_loop;
    use crate::halfcar::HalfCarParameters;

    #[test]
    fn the_feedforward_makes_the_static_gain_from_the_reference_the_identity() {
        let plant = HalfCarParameters::default().matrices();
        let k = DMatrix::from_fn(2, 8, |i, j| 100.0 * (1.0 + i as f64) * ((j as f64) - 3.5));
        let controller = design(&plant.system, &k, DMatrix::identity(8, 8)).unwrap();
        let loop_ = closed_loop(&plant.system, &plant.e, &controller).unwrap();
        // y = x_b, phi are the loop's outputs 7 and 5 of the measured state; inputs [r; d]
        let dc = -(loop_.c() * loop_.a().clone().try_inverse().unwrap() * loop_.b());
        for (row, output) in [(0, 6), (1, 4)] {
            for col in 0..2 {
                let expected = if row == col { 1.0 } else { 0.0 };
                assert!((dc[(output, col)] - expected).abs() < 1e-10, "{dc}");
            }
        }
    }

    #[test]
    fn a_gain_that_does_not_fit_is_refused() {
        let plant = HalfCarParameters::default().matrices();
        let e = design(&plant.system, &DMatrix::zeros(2, 3), DMatrix::identity(8, 8)).unwrap_err();
        assert!(matches!(e, DesignError::InvalidSpecification(_)), "{e}");
    }
}
