//! The two-Riccati (Glover and Doyle 1988; Doyle, Glover, Khargonekar and Francis 1989) central
//! H-infinity controller at a given gamma, and the gamma bisection.
//!
//! Generalized plant P ([`super::plant::GeneralizedPlant`]): x' = A x + B1 w + B2 u,
//! z = C1 x + D11 w + D12 u, y = C2 x + D21 w + D22 u, controller u = K y. Supported structure
//! (that of every mixed-sensitivity plant of [`super::plant::augw`]): D22 = 0, D21 square and
//! invertible (as many exogenous inputs as measurements), D12 = [0; D_u] with D_u square and
//! invertible (the control weight's feedthrough in the last rows of z). D11 may be non-zero (a
//! biproper Ws).
//!
//! Scaling for a tiny control weight (Wu = 1e-11): the problem is first normalized to D12 = [0; I],
//! D21 = I (u = D_u^-1 u~, y~ = D21^-1 y), which multiplies B2 by 1e11; each Riccati solver then
//! balances its Hamiltonian by a symplectic (state) scaling, see [`super::riccati`]. Without that
//! balancing the X Riccati of the centralized design is wrong in about half of the gammas tried
//! (SLICOT's sb10fd shows the same on the unscaled data).
//!
//! Formulas: the characterization of all suboptimal controllers of the general case, Zhou, Doyle
//! and Glover, "Robust and Optimal Control" (Prentice Hall, 1996), chapter 17 ("H-infinity
//! control: general case"), with the free parameter Q = 0 (the central controller); with D21
//! square the blocks D1111, D1121 are empty: D1• = [D11 D12], D•1 = [D11; D21],
//! R = D1•'D1• - diag(gamma^2 I, 0), R~ = D•1 D•1' - diag(gamma^2 I, 0),
//! X from H = [A 0; -C1'C1 -A'] - [B; -C1'D1•] R^-1 [D1•'C1 B'], Y from the dual,
//! F = -R^-1 (D1•'C1 + B'X) = [F1; F2], L = -(B1 D•1' + Y C') R~^-1 = [L1 L2],
//! Z = (I - Y X / gamma^2)^-1, D^11 = -D1122, D^21' D^21 = I - D1112' D1112 / gamma^2,
//! B^2 = Z (B2 + L12), C^2 = -D^21 (C2 + F12), B^1 = -Z L2 + B^2 D^11, C^1 = F2 + D^11 D^21^-1 C^2,
//! A^ = A + B F + B^1 D^21^-1 C^2; the central controller K = (A^, B^1, C^1, D^11).
//! Conditions: gamma > sigma_max(D1112), X >= 0, Y >= 0, rho(X Y) < gamma^2; and the result is
//! checked: the closed loop is stable and its H-infinity norm is at most gamma.
//!
//! Errors: a gamma that fails a condition or a check is [`DesignError::Infeasible`] ("not
//! achieved"), and only that moves the bisection up; a computation that breaks down
//! ([`DesignError::NumericalFailure`]) or a plant outside the supported structure
//! ([`DesignError::InvalidSpecification`]) ends it with that error.

use super::super::linalg::{eigenvalues, psd_sqrt_factor};
use super::super::DesignError;
use super::norm::{balance_realization, hinf_norm};
use super::plant::{GeneralizedPlant, Parts};
use super::riccati::{care, CareSolution};
use crate::lti::StateSpace;
use nalgebra::{DMatrix, SymmetricEigen};

/// The central controller at one gamma and everything the checks measured.
#[derive(Clone, Debug)]
pub struct HinfController {
    /// K from y to u (order = plant order).
    pub k: StateSpace,
    pub gamma: f64,
    pub x: CareSolution,
    pub y: CareSolution,
    /// rho(X Y) / gamma^2 (< 1).
    pub coupling: f64,
    /// The closed loop's H-infinity norm (<= gamma) and its slowest pole's real part (< 0).
    pub closed_loop_norm: f64,
    pub closed_loop_abscissa: f64,
}

fn sym_min_eig_scaled(x: &DMatrix<f64>) -> f64 {
    // eigenvalues of D^-1 X D^-1, D = sqrt(|diag X|): scale-free positive semidefiniteness
    let n = x.nrows();
    if n == 0 {
        return 0.0;
    }
    let d: Vec<f64> = (0..n).map(|i| x[(i, i)].abs().sqrt().max(1e-300)).collect();
    let xs = DMatrix::from_fn(n, n, |i, j| x[(i, j)] / (d[i] * d[j]));
    let xs = (&xs + xs.transpose()) * 0.5;
    SymmetricEigen::new(xs).eigenvalues.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Scaled eigenvalues of X and Y down to -PSD_TOLERANCE count as positive semidefinite.
const PSD_TOLERANCE: f64 = 1e-7;
/// The closed-loop norm may exceed gamma by this relative amount (the norm's own tolerance is 1e-8).
const NORM_TOLERANCE: f64 = 1e-6;

/// The plant's blocks with the structure checked and the normalization D12 = [0; I], D21 = I
/// applied: B2 D_u^-1, C2 normalized to D21^-1 C2; `top` is the number of rows of z above the
/// control weight's.
struct Normalized {
    p: Parts,
    b2: DMatrix<f64>,
    d12: DMatrix<f64>,
    c2: DMatrix<f64>,
    du_inv: DMatrix<f64>,
    dy_inv: DMatrix<f64>,
    top: usize,
}

fn normalized(plant: &GeneralizedPlant) -> Result<Normalized, DesignError> {
    let p = plant.parts();
    let (m1, m2, p1, p2) = plant.partition();
    if p.d22.amax() != 0.0 {
        return Err(DesignError::invalid("the synthesis needs D22 = 0 (a strictly proper plant)"));
    }
    if m1 != p2 {
        return Err(DesignError::invalid(format!(
            "the synthesis needs D21 square ({m1} exogenous inputs, {p2} measurements)"
        )));
    }
    let top = p1.checked_sub(m2).ok_or_else(|| DesignError::invalid("fewer performance outputs than controls"))?;
    let du = p.d12.rows(top, m2).into_owned();
    if top > 0 && p.d12.rows(0, top).amax() != 0.0 {
        return Err(DesignError::invalid(
            "the synthesis needs D12 = [0; D_u] (the control weight in the last outputs)",
        ));
    }
    let du_inv =
        du.try_inverse().ok_or_else(|| DesignError::invalid("D_u (the control weight's feedthrough) is singular"))?;
    let dy_inv = p.d21.clone().try_inverse().ok_or_else(|| DesignError::invalid("D21 is singular"))?;
    if du_inv.iter().chain(dy_inv.iter()).any(|v| !v.is_finite()) {
        return Err(DesignError::invalid("D_u or D21 cannot be inverted"));
    }
    let b2 = &p.b2 * &du_inv;
    let mut d12 = DMatrix::zeros(p1, m2);
    d12.view_mut((top, 0), (m2, m2)).copy_from(&DMatrix::identity(m2, m2));
    let c2 = &dy_inv * &p.c2;
    Ok(Normalized { p, b2, d12, c2, du_inv, dy_inv, top })
}

/// rho(X Y) = lambda_max(Ly' X Ly) with Y = Ly Ly', X and Y positive semidefinite (symmetric
/// eigenproblems only: X Y itself is too badly scaled for the nonsymmetric QR iteration).
fn spectral_radius_product(x: &DMatrix<f64>, y: &DMatrix<f64>) -> f64 {
    let ly = psd_sqrt_factor(y);
    let m = ly.transpose() * x * &ly;
    SymmetricEigen::new((&m + m.transpose()) * 0.5).eigenvalues.iter().map(|v| v.abs()).fold(0.0, f64::max)
}

/// The checks of a controller at gamma: the closed loop F_l(P, K) is stable and its norm is at
/// most gamma (1 + NORM_TOLERANCE); returns its spectral abscissa and norm.
fn verify(plant: &GeneralizedPlant, k: &StateSpace, gamma: f64) -> Result<(f64, f64), DesignError> {
    let cl = plant.close(k)?;
    let abscissa = eigenvalues(cl.a())
        .map_err(|e| e.context("closed-loop poles"))?
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if !(abscissa < 0.0) {
        return Err(DesignError::infeasible(format!(
            "gamma = {gamma:.6e}: the closed loop is not stable (abscissa {abscissa:.3e})"
        )));
    }
    let norm = hinf_norm(&cl, 1e-8).map_err(|e| e.context(format!("gamma = {gamma:.6e}: the closed-loop norm")))?.norm;
    if !(norm <= gamma * (1.0 + NORM_TOLERANCE)) {
        return Err(DesignError::infeasible(format!(
            "gamma = {gamma:.6e}: the closed-loop norm {norm:.6e} exceeds gamma"
        )));
    }
    Ok((abscissa, norm))
}

/// The central controller at `gamma`, or why gamma is not achieved (or not verified).
///
/// # Errors
/// [`DesignError::Infeasible`] if gamma is not above the feedthrough bound, a Riccati equation
/// has no stabilizing solution that checks, X or Y is not positive semidefinite,
/// rho(X Y) >= gamma^2, or the closed loop is unstable or exceeds gamma;
/// [`DesignError::InvalidSpecification`] for gamma <= 0 and a plant outside the supported
/// structure; [`DesignError::NumericalFailure`] if a computation breaks down.
pub fn central_controller(plant: &GeneralizedPlant, gamma: f64) -> Result<HinfController, DesignError> {
    if !(gamma.is_finite() && gamma > 0.0) {
        return Err(DesignError::invalid(format!("gamma = {gamma} must be finite and > 0")));
    }
    let Normalized { p, b2, d12, c2, du_inv, dy_inv, top } = normalized(plant)?;
    let (m1, m2, p1, p2) = plant.partition();
    let n = p.a.nrows();
    let (a, b1, c1, d11) = (&p.a, &p.b1, &p.c1, &p.d11);
    let d1112 = d11.rows(0, top).into_owned();
    let d1122 = d11.rows(top, m2).into_owned();
    let floor = if top > 0 { d1112.singular_values().iter().copied().fold(0.0, f64::max) } else { 0.0 };
    if !(gamma > floor * (1.0 + 1e-12)) {
        return Err(DesignError::infeasible(format!(
            "gamma = {gamma:.6e} is not above the feedthrough bound sigma_max(D1112) = {floor:.6e}"
        )));
    }
    let g2 = gamma * gamma;
    let mut b = DMatrix::zeros(n, m1 + m2);
    b.columns_mut(0, m1).copy_from(b1);
    b.columns_mut(m1, m2).copy_from(&b2);
    let mut c = DMatrix::zeros(p1 + p2, n);
    c.rows_mut(0, p1).copy_from(c1);
    c.rows_mut(p1, p2).copy_from(&c2);
    let mut d1_ = DMatrix::zeros(p1, m1 + m2);
    d1_.columns_mut(0, m1).copy_from(d11);
    d1_.columns_mut(m1, m2).copy_from(&d12);
    let mut d_1 = DMatrix::zeros(p1 + p2, m1);
    d_1.rows_mut(0, p1).copy_from(d11);
    d_1.rows_mut(p1, p2).copy_from(&DMatrix::identity(p2, p2));
    let mut r = d1_.transpose() * &d1_;
    for i in 0..m1 {
        r[(i, i)] -= g2;
    }
    let mut rt = &d_1 * d_1.transpose();
    for i in 0..p1 {
        rt[(i, i)] -= g2;
    }
    // Above the feedthrough bound R and R~ are invertible; singular, gamma is at that bound.
    let ri = r.try_inverse().ok_or_else(|| DesignError::infeasible("R = D1.'D1. - diag(gamma^2 I, 0) is singular"))?;
    let rti =
        rt.try_inverse().ok_or_else(|| DesignError::infeasible("R~ = D.1 D.1' - diag(gamma^2 I, 0) is singular"))?;
    // X: A_x' X + X A_x - X G_x X + Q_x = 0
    let a_x = a - &b * &ri * d1_.transpose() * c1;
    let g_x = &b * &ri * b.transpose();
    let q_x = c1.transpose() * c1 - c1.transpose() * &d1_ * &ri * d1_.transpose() * c1;
    let xs = care(&a_x, &g_x, &q_x).map_err(|e| e.context(format!("X Riccati at gamma = {gamma:.6e}")))?;
    // Y: the dual, A_y = A' - C' R~^-1 D.1 B1'
    let a_y = a.transpose() - c.transpose() * &rti * &d_1 * b1.transpose();
    let g_y = c.transpose() * &rti * &c;
    // Q_y = B1 (I - D.1' R~^-1 D.1) B1' is exactly zero for D21 square and invertible: R~ [0; D21'^-1]
    // = D.1 D21' D21'^-1 - diag(gamma^2 I, 0) [0; .] = D.1, so D.1' R~^-1 D.1 = D21' D21'^-1 = I.
    // Computed, it is a rounding-level remainder that the Y solver would have to treat as data.
    let q_y = DMatrix::zeros(n, n);
    let ys = care(&a_y, &g_y, &q_y).map_err(|e| e.context(format!("Y Riccati at gamma = {gamma:.6e}")))?;
    let (x, y) = (&xs.x, &ys.x);
    let (mx, my) = (sym_min_eig_scaled(x), sym_min_eig_scaled(y));
    if mx < -PSD_TOLERANCE {
        return Err(DesignError::infeasible(format!(
            "gamma = {gamma:.6e} is too small: X is not positive semidefinite (scaled eigenvalue {mx:.2e})"
        )));
    }
    if my < -PSD_TOLERANCE {
        return Err(DesignError::infeasible(format!(
            "gamma = {gamma:.6e} is too small: Y is not positive semidefinite (scaled eigenvalue {my:.2e})"
        )));
    }
    let coupling = spectral_radius_product(x, y) / g2;
    if !(coupling < 1.0) {
        return Err(DesignError::infeasible(format!(
            "gamma = {gamma:.6e} is too small: rho(X Y) / gamma^2 = {coupling:.6}"
        )));
    }
    let f = -(&ri * (d1_.transpose() * c1 + b.transpose() * x));
    let l = -((b1 * d_1.transpose() + y * c.transpose()) * &rti);
    let f2 = f.rows(m1, m2).into_owned();
    let f12 = f.rows(m1 - p2, p2).into_owned();
    let l2 = l.columns(p1, p2).into_owned();
    let l12 = l.columns(top, m2).into_owned();
    // With rho(X Y) < gamma^2 checked, Z^-1 is singular only at that bound.
    let zinv = DMatrix::<f64>::identity(n, n) - y * x / g2;
    let z = zinv
        .try_inverse()
        .ok_or_else(|| DesignError::infeasible("I - Y X / gamma^2 is singular: rho(X Y) = gamma^2"))?;
    let dh11 = -d1122;
    let mut dh21sq = DMatrix::<f64>::identity(p2, p2) - d1112.transpose() * &d1112 / g2;
    dh21sq = (&dh21sq + dh21sq.transpose()) * 0.5;
    let dh21 = dh21sq
        .cholesky()
        .ok_or_else(|| {
            DesignError::infeasible(
                "I - D1112' D1112 / gamma^2 is not positive definite: gamma is at the feedthrough bound",
            )
        })?
        .l()
        .transpose();
    let dh21_inv = dh21.clone().try_inverse().ok_or_else(|| DesignError::numerical("D^21 is singular"))?;
    let bh2 = &z * (&b2 + &l12);
    let ch2 = -(&dh21 * (&c2 + &f12));
    let bh1 = -(&z * &l2) + &bh2 * &dh11;
    let ch1 = &f2 + &dh11 * &dh21_inv * &ch2;
    let ah = a + &b * &f + &bh1 * &dh21_inv * &ch2;
    // Un-normalize: u = D_u^-1 u~, y~ = D21^-1 y.
    let k = StateSpace::new(ah, &bh1 * &dy_inv, &du_inv * ch1, &du_inv * dh11 * &dy_inv)?;
    // A balanced realization of the same controller (exact diagonal similarity): its frequency
    // response and its stepping are then well conditioned.
    let k = balance_realization(&k);
    if !k.is_finite() {
        return Err(DesignError::numerical(format!("gamma = {gamma:.6e}: the controller is not finite")));
    }
    let (abscissa, norm) = verify(plant, &k, gamma)?;
    Ok(HinfController { k, gamma, x: xs, y: ys, coupling, closed_loop_norm: norm, closed_loop_abscissa: abscissa })
}

/// The outcome of a gamma bisection.
#[derive(Clone, Debug)]
pub struct GammaSearch {
    /// The smallest gamma found achievable (upper end of the final bracket).
    pub gamma_opt: f64,
    /// The largest gamma found not achievable (lower end), gamma_opt - lower <= tol gamma_opt.
    pub lower: f64,
    pub iterations: usize,
    /// The controller at gamma_opt.
    pub controller: HinfController,
}

/// Bisection on gamma to the relative tolerance `tol`: gamma_opt is achievable (every check
/// passes), gamma_opt (1 - tol) is not (or is below the feedthrough bound).
///
/// # Errors
/// [`DesignError::InvalidSpecification`] for a tolerance outside (0, 0.5);
/// [`DesignError::Infeasible`] if no gamma up to 10 x 4^39 the feedthrough bound (or 4^39) is
/// achieved; the first [`DesignError::NumericalFailure`] or
/// [`DesignError::InvalidSpecification`] of [`central_controller`], at whatever gamma.
pub(crate) fn gamma_bisection(plant: &GeneralizedPlant, tol: f64) -> Result<GammaSearch, DesignError> {
    let floor = plant.gamma_floor()?;
    let (gamma_opt, lower, iterations, controller) = bisect(floor, tol, |gamma| central_controller(plant, gamma))?;
    Ok(GammaSearch { gamma_opt, lower, iterations, controller })
}

/// The bisection of [`gamma_bisection`] over any synthesis `at(gamma)`: returns (gamma_opt,
/// lower, iterations, the synthesis at gamma_opt). Only [`DesignError::Infeasible`] counts as
/// "gamma too small"; any other error of `at` ends the search with that error.
fn bisect<T>(
    floor: f64,
    tol: f64,
    mut at: impl FnMut(f64) -> Result<T, DesignError>,
) -> Result<(f64, f64, usize, T), DesignError> {
    if !(tol.is_finite() && tol > 0.0 && tol < 0.5) {
        return Err(DesignError::invalid(format!("the gamma tolerance {tol} must be in (0, 0.5)")));
    }
    let mut lo = floor;
    // An achievable upper bound: grow from 10 x the floor (or 1).
    let mut hi = if floor > 0.0 { 10.0 * floor } else { 1.0 };
    let mut best = None;
    let mut last_err = None;
    for _ in 0..40 {
        match at(hi) {
            Ok(k) => {
                best = Some(k);
                break;
            }
            Err(e @ DesignError::Infeasible(_)) => {
                last_err = Some(e);
                lo = lo.max(hi);
                hi *= 4.0;
            }
            Err(e) => return Err(e.context(format!("the gamma search at gamma = {hi:.6e}"))),
        }
    }
    let Some(mut best) = best else {
        let reason = last_err.map_or_else(String::new, |e| e.to_string());
        return Err(DesignError::infeasible(format!("no achievable gamma found up to {hi:.3e}: {reason}")));
    };
    // The bracket is [lo, hi]: [floor, hi] if the first guess is achievable.
    let mut iterations = 0;
    while hi - lo > tol * hi {
        let mid = if lo > 0.0 && hi / lo > 4.0 { (lo * hi).sqrt() } else { 0.5 * (lo + hi) };
        iterations += 1;
        match at(mid) {
            Ok(k) => {
                hi = mid;
                best = k;
            }
            Err(DesignError::Infeasible(_)) => lo = mid,
            Err(e) => return Err(e.context(format!("the gamma search at gamma = {mid:.6e}"))),
        }
        if iterations > 200 {
            break;
        }
    }
    Ok((hi, lo, iterations, best))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthesis that achieves gamma >= 1, is infeasible below 0.3 and breaks down numerically
    /// in between. Counting the breakdown as "gamma too small" (as a bisection that treats every
    /// error alike does) would report gamma_opt = 1 and claim nothing below it is achievable;
    /// the bisection must stop at the first breakdown (gamma = 0.5, the first midpoint) instead.
    #[test]
    fn a_numerical_failure_ends_the_bisection_with_that_error() {
        let mut tried = Vec::new();
        let at = |gamma: f64| {
            tried.push(gamma);
            if gamma >= 1.0 {
                Ok(gamma)
            } else if gamma < 0.3 {
                Err(DesignError::infeasible(format!("gamma = {gamma} is too small")))
            } else {
                Err(DesignError::numerical("the Schur iteration did not converge"))
            }
        };
        let e = bisect(0.0, 1e-6, at).unwrap_err();
        assert!(matches!(e, DesignError::NumericalFailure(_)), "{e:?}");
        assert!(e.message().contains("gamma = 5.000000e-1") && e.message().contains("Schur"), "{e}");
        assert_eq!(tried, vec![1.0, 0.5]);
    }

    /// Infeasible verdicts alone bracket the optimum to the tolerance, from below the first guess
    /// (10 x the floor) and from above it.
    #[test]
    fn infeasible_verdicts_bracket_the_optimum() {
        let feasible = |g_opt: f64| {
            move |gamma: f64| {
                if gamma >= g_opt {
                    Ok(())
                } else {
                    Err(DesignError::infeasible("too small"))
                }
            }
        };
        for (floor, g_opt) in [(0.0, 0.3), (0.0, 7.0), (0.05, 0.072_458_7), (0.05, 3.0)] {
            let (hi, lo, _, ()) = bisect(floor, 1e-6, feasible(g_opt)).unwrap();
            assert!(hi >= g_opt && lo < g_opt && hi - lo <= 1e-6 * hi, "floor {floor}, optimum {g_opt}: [{lo}, {hi}]");
        }
        let never = |_: f64| -> Result<(), DesignError> { Err(DesignError::infeasible("too small")) };
        assert!(matches!(bisect(0.0, 1e-6, never), Err(DesignError::Infeasible(_))));
        assert!(matches!(bisect(0.0, 0.7, feasible(1.0)), Err(DesignError::InvalidSpecification(_))));
    }
}
