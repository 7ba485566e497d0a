//! The LQR baseline (DESIGNS.md section 8): full-state feedback u = -K x + N r minimizing the
//! ride-comfort / road-holding cost of the active-suspension literature (Hrovat, "Survey of
//! advanced suspension developments and related optimal control applications", Automatica 33
//! (1997) 1781-1817),
//!
//! ```text
//! J = integral of  z' W z + u' R0 u,   z = Cz x + Dz u = [a_b, l phi'', s_f, s_r, t_f, t_r]
//! a_b = v_b' and phi'' (rows V_B and PHI_DOT of A x + B u),  l = pitch_factor
//! s_f = x_b - b1 phi - x_f,  s_r = x_b + b2 phi - x_r       suspension deflections
//! t_f = x_f,  t_r = x_r                                     tyre deflections (road at zero)
//! W = diag(1/a_max^2, 1/a_max^2, 1/s_max^2, 1/s_max^2, 1/t_f,max^2, 1/t_r,max^2),  R0 = I/F_max^2
//! ```
//!
//! weighted by Bryson's rule (Bryson and Ho, *Applied Optimal Control*, 1975): each term divided by
//! the largest value acceptable. The pitch acceleration counts through ISO 2631-1's multiplying
//! factor for pitch on a seat, 0.4 m/rad; t_max is each tyre's static deflection (beyond it the
//! tyre leaves the road). With Q = Cz' W Cz, N_x = Cz' W Dz, R = Dz' W Dz + R0 the cost is
//! x'Q x + 2 x'N_x u + u'R u, and
//!
//! ```text
//! A~ = A - B R^-1 N_x',  G = B R^-1 B',  Q~ = Q - N_x R^-1 N_x'
//! A~' X + X A~ - X G X + Q~ = 0  (hinf::riccati::care),   K = R^-1 (B' X + N_x')
//! ```
//!
//! The reference feedforward N is [`super::static_feedback`]'s.

use super::hinf::riccati::care;
use super::linalg::{checked_inverse, ensure_finite};
use super::ride::metrics::static_loads;
use super::{static_feedback, Controller, DesignError};
use crate::halfcar::parameters::state::{PHI, PHI_DOT, V_B, X_B, X_F, X_R};
use crate::halfcar::{HalfCarMatrices, HalfCarParameters};
use nalgebra::DMatrix;

/// The largest acceptable value of each term of the cost (Bryson's rule).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RideBounds {
    /// Body acceleration a_max (heave, and pitch times `pitch_factor`), m/s^2.
    pub acceleration: f64,
    /// ISO 2631-1's factor for pitch on a seat, m/rad.
    pub pitch_factor: f64,
    /// Suspension deflection s_max, m (both axles).
    pub travel: f64,
    /// Actuator force F_max, N (both axles).
    pub force: f64,
}

/// The quadratic cost x'Q x + 2 x'N u + u'R u.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadraticCost {
    pub q: DMatrix<f64>,
    pub n: DMatrix<f64>,
    pub r: DMatrix<f64>,
}

/// A designed LQR.
#[derive(Clone, Debug)]
pub struct LqrDesign {
    /// K (2 x 8) of u = -K x + N r.
    pub k: DMatrix<f64>,
    /// The feedforward N (2 x 2).
    pub feedforward: DMatrix<f64>,
    /// The stabilizing Riccati solution X.
    pub x: DMatrix<f64>,
    /// The solver's relative residual (refused above 1e-9).
    pub riccati_residual: f64,
    /// The controller: inputs [x (8); r (2)], no states.
    pub controller: Controller,
}

/// The performance output z = Cz x + Dz u of the module docs (6 x 8 and 6 x 2).
#[must_use]
pub fn performance_output(
    p: &HalfCarParameters,
    plant: &HalfCarMatrices,
    pitch_factor: f64,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let (a, b) = (plant.system.a(), plant.system.b());
    let mut cz = DMatrix::zeros(6, 8);
    let mut dz = DMatrix::zeros(6, 2);
    cz.row_mut(0).copy_from(&a.row(V_B));
    dz.row_mut(0).copy_from(&b.row(V_B));
    cz.row_mut(1).copy_from(&(a.row(PHI_DOT) * pitch_factor));
    dz.row_mut(1).copy_from(&(b.row(PHI_DOT) * pitch_factor));
    for (row, wheel, lever) in [(2, X_F, -p.b1), (3, X_R, p.b2)] {
        cz[(row, X_B)] = 1.0;
        cz[(row, PHI)] = lever;
        cz[(row, wheel)] = -1.0;
    }
    cz[(4, X_F)] = 1.0;
    cz[(5, X_R)] = 1.0;
    (cz, dz)
}

/// The cost of the module docs for the bounds.
///
/// # Errors
/// [`DesignError::InvalidSpecification`] unless every bound is finite and positive (the pitch
/// factor may be 0).
pub fn ride_cost(
    p: &HalfCarParameters,
    plant: &HalfCarMatrices,
    bounds: RideBounds,
) -> Result<QuadraticCost, DesignError> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let loads = static_loads(p);
    let tyre = [loads.front / p.k_tf, loads.rear / p.k_tr];
    if !(positive(bounds.acceleration)
        && bounds.pitch_factor.is_finite()
        && bounds.pitch_factor >= 0.0
        && positive(bounds.travel)
        && positive(bounds.force)
        && tyre.iter().all(|t| positive(*t)))
    {
        return Err(DesignError::invalid(format!(
            "the LQR bounds must be finite and positive: a_max = {}, pitch factor = {} (>= 0), s_max = {}, F_max = {}, static tyre deflections {:?}",
            bounds.acceleration, bounds.pitch_factor, bounds.travel, bounds.force, tyre
        )));
    }
    let (cz, dz) = performance_output(p, plant, bounds.pitch_factor);
    let maxima = [bounds.acceleration, bounds.acceleration, bounds.travel, bounds.travel, tyre[0], tyre[1]];
    let w = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(6, maxima.iter().map(|m| 1.0 / (m * m))));
    let r0 = DMatrix::identity(2, 2) / (bounds.force * bounds.force);
    Ok(QuadraticCost { q: cz.transpose() * &w * &cz, n: cz.transpose() * &w * &dz, r: dz.transpose() * &w * &dz + r0 })
}

/// The LQR gain K = R^-1 (B' X + N') of x' = A x + B u with the cost, and X.
///
/// # Errors
/// [`DesignError::InvalidSpecification`] for shapes that do not fit; [`DesignError::Infeasible`]
/// if R is singular or the Riccati equation has no stabilizing solution that checks.
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    cost: &QuadraticCost,
) -> Result<(DMatrix<f64>, super::hinf::riccati::CareSolution), DesignError> {
    let (n, m) = b.shape();
    if a.shape() != (n, n) || cost.q.shape() != (n, n) || cost.n.shape() != (n, m) || cost.r.shape() != (m, m) {
        return Err(DesignError::invalid("lqr: A, B, Q, N, R do not fit"));
    }
    let r_inv = checked_inverse("the control weight R", &cost.r, DesignError::Infeasible)?;
    let a_tilde = a - b * &r_inv * cost.n.transpose();
    let g = b * &r_inv * b.transpose();
    let q_tilde = &cost.q - &cost.n * &r_inv * cost.n.transpose();
    let solution = care(&a_tilde, &g, &q_tilde).map_err(|e| e.context("the LQR Riccati equation"))?;
    let k = &r_inv * (b.transpose() * &solution.x + cost.n.transpose());
    ensure_finite("the LQR gain", &k)?;
    Ok((k, solution))
}

/// The LQR of the module docs for the plant of `p`.
///
/// # Errors
/// As [`ride_cost`], [`lqr`] and [`static_feedback::design`].
pub fn design(p: &HalfCarParameters, bounds: RideBounds) -> Result<LqrDesign, DesignError> {
    let plant = p.matrices();
    let cost = ride_cost(p, &plant, bounds)?;
    let (k, solution) = lqr(plant.system.a(), plant.system.b(), &cost)?;
    let controller = static_feedback::design(&plant.system, &k, DMatrix::identity(8, 8))?;
    Ok(LqrDesign {
        feedforward: static_feedback::feedforward(&controller),
        k,
        x: solution.x,
        riccati_residual: solution.relative_residual,
        controller,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_riccati_solution_solves_the_equation_with_the_cross_term() {
        // A'X + XA - (XB + N) R^-1 (B'X + N') + Q = 0, the equation before the cross term is
        // removed, and A - B K stable.
        let bounds = RideBounds { acceleration: 1.0, pitch_factor: 0.4, travel: 0.0535, force: 10600.0 };
        let p = HalfCarParameters::default();
        let plant = p.matrices();
        let (a, b) = (plant.system.a(), plant.system.b());
        let cost = ride_cost(&p, &plant, bounds).unwrap();
        let d = design(&p, bounds).unwrap();
        let x = &d.x;
        let xb_n = x * b + &cost.n;
        let r_inv = cost.r.clone().try_inverse().unwrap();
        let residual = a.transpose() * x + x * a - &xb_n * &r_inv * xb_n.transpose() + &cost.q;
        let scale = (a.transpose() * x).norm() + cost.q.norm();
        assert!(residual.norm() < 1e-9 * scale, "{:e} of {scale:e}", residual.norm());
        let closed = a - b * &d.k;
        let abscissa =
            crate::design::linalg::eigenvalues(&closed).unwrap().iter().map(|l| l.re).fold(f64::MIN, f64::max);
        assert!(abscissa < 0.0, "{abscissa}");
    }

    #[test]
    fn a_bound_that_is_not_positive_is_refused() {
        let p = HalfCarParameters::default();
        let bounds = RideBounds { acceleration: 0.0, pitch_factor: 0.4, travel: 0.0535, force: 10600.0 };
        assert!(matches!(design(&p, bounds), Err(DesignError::InvalidSpecification(_))));
    }
}
