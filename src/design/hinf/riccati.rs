//! Continuous algebraic Riccati equations from their Hamiltonian, robust on badly scaled data.
//!
//! The H-infinity problems here mix entries from 1e-11 to 1e16 (the control weight Wu = 1e-11
//! normalized to D12 = I scales B2 by 1e11), and the X Hamiltonian has eigenvalues 1e-3 from the
//! imaginary axis (the plant's undamped zero at ±47.905j) next to others at 1e4. The solver:
//!
//! 1. symplectic diagonal balancing: H -> diag(1/t, t) H diag(t, 1/t), a state scaling x = T x~
//!    (T = diag(t), powers of two, so exact), which keeps the Hamiltonian structure; t comes from
//!    a Parlett-Reinsch balancing of H, t_i = sqrt(s_i / s_(n+i)).
//! 2. the stable invariant subspace from the matrix sign function W = sign(H)
//!    ([`matrix_sign`]), X~ from [W12; W22 + I] X~ = -[W11 + I; W21] (least squares, QR;
//!    Roberts 1971). nalgebra has a real Schur form but no eigenvalue reordering, which an
//!    ordered-Schur solver would need; the sign iteration needs only LU and QR.
//! 3. Newton (Kleinman 1968) refinement on the scaled equation, a Lyapunov solve per step
//!    ([`lyapunov`]), a step kept only if it lowers the residual.
//! 4. a check: the residual relative to the size of its terms, and the stability of the closed
//!    loop A - G X. A solution that does not check is an error, never returned.
//!
//! The equation: H = [[A, -G], [-Q, -A']] (G, Q symmetric, G may be indefinite), solution X
//! (symmetric) of A' X + X A - X G X + Q = 0 with A - G X stable.

use super::super::linalg::{balancing_scales, eigenvalues, lyapunov, matrix_sign};
use super::super::DesignError;
use nalgebra::DMatrix;

/// A stabilizing solution and how well it checks.
#[derive(Clone, Debug)]
pub struct CareSolution {
    pub x: DMatrix<f64>,
    /// ||A'X + XA - XGX + Q||_F / (||A'X||_F + ||XA||_F + ||XGX||_F + ||Q||_F), in the balanced
    /// coordinates the solver works in (relative accuracy per entry, the meaningful measure here).
    pub relative_residual: f64,
    /// Largest real part of the eigenvalues of A - G X (negative: stabilizing).
    pub closed_loop_abscissa: f64,
    /// Sign iterations and Newton steps used.
    pub sign_iterations: usize,
    pub newton_steps: usize,
}

/// Residuals above this are refused.
pub(crate) const RESIDUAL_TOLERANCE: f64 = 1e-9;

fn fro(m: &DMatrix<f64>) -> f64 {
    m.norm()
}

/// Rounds to the nearest power of two (keeps a scaling exact).
fn pow2(v: f64) -> f64 {
    #[allow(clippy::cast_possible_truncation)] // a binary exponent, |log2| < 1100
    let e = v.log2().round() as i32;
    2f64.powi(e)
}

fn residual(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>, x: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
    let ax = a.transpose() * x;
    let xa = x * a;
    let xgx = x * g * x;
    let r = &ax + &xa - &xgx + q;
    let scale = fro(&ax) + fro(&xa) + fro(&xgx) + fro(q);
    let rel = if scale > 0.0 { fro(&r) / scale } else { fro(&r) };
    (r, rel)
}

/// H = [[A, -G], [-Q, -A']].
fn hamiltonian(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    h
}

/// X from W = sign(H): the stable subspace is the null space of W + I, the graph of X:
/// [W12; W22 + I] X = -[W11 + I; W21], solved in the least-squares sense (QR), symmetrized.
fn stable_subspace_graph(w: &DMatrix<f64>) -> Result<DMatrix<f64>, DesignError> {
    let n = w.nrows() / 2;
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w.view((0, n), (n, n)));
    let mut w22 = w.view((n, n), (n, n)).into_owned();
    for i in 0..n {
        w22[(i, i)] += 1.0;
    }
    lhs.view_mut((n, 0), (n, n)).copy_from(&w22);
    let mut rhs = DMatrix::zeros(2 * n, n);
    let mut w11 = w.view((0, 0), (n, n)).into_owned();
    for i in 0..n {
        w11[(i, i)] += 1.0;
    }
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-w11));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-w.view((n, 0), (n, n)).into_owned()));
    let qr = lhs.qr();
    let qtb = qr.q().transpose() * &rhs;
    let x = qr
        .r()
        .solve_upper_triangular(&qtb)
        .ok_or_else(|| DesignError::infeasible("care: the stable subspace is not a graph (no stabilizing solution)"))?;
    let x = (&x + x.transpose()) * 0.5;
    if x.iter().any(|v| !v.is_finite()) {
        return Err(DesignError::numerical("care: the sign-function solution is not finite"));
    }
    Ok(x)
}

/// Newton (Kleinman) steps (A - G X)' dX + dX (A - G X) = -R(X) from `x`, at most 8, each kept
/// only if it lowers the relative residual; returns X, its relative residual and the steps kept.
fn newton_refinement(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    mut x: DMatrix<f64>,
) -> (DMatrix<f64>, f64, usize) {
    let (_, mut rel) = residual(a, g, q, &x);
    let mut steps = 0;
    for _ in 0..8 {
        if rel < 1e-14 {
            break;
        }
        let f = a - g * &x;
        let (r, _) = residual(a, g, q, &x);
        let Ok(dx) = lyapunov(&f, &r) else { break };
        let candidate = &x + dx;
        let (_, rel_new) = residual(a, g, q, &candidate);
        if !(rel_new < rel) {
            break;
        }
        x = candidate;
        rel = rel_new;
        steps += 1;
    }
    (x, rel, steps)
}

/// Solves A' X + X A - X G X + Q = 0 for the stabilizing X (see the module docs).
///
/// # Errors
/// [`DesignError::Infeasible`] when no stabilizing solution is found that checks: H has an
/// eigenvalue on the imaginary axis (the sign iteration meets a singular matrix or does not
/// converge), its stable subspace is not a graph, the residual does not check or A - G X is not
/// stable. Near the boundary of existence (eigenvalues of H approaching the axis) the sign
/// function loses accuracy first, so there a failing residual is how the missing solution shows:
/// in the gamma bisection every gamma just below the centralized design's optimum fails that way.
/// [`DesignError::InvalidSpecification`] for inconsistent shapes; [`DesignError::NumericalFailure`]
/// for non-finite data or results, or a closed loop whose eigenvalues cannot be computed.
pub(crate) fn care(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<CareSolution, DesignError> {
    let n = a.nrows();
    if a.ncols() != n || g.shape() != (n, n) || q.shape() != (n, n) {
        return Err(DesignError::invalid("care: A, G, Q must be square of one size"));
    }
    if a.iter().chain(g.iter()).chain(q.iter()).any(|v| !v.is_finite()) {
        return Err(DesignError::numerical("care: non-finite data"));
    }
    if n == 0 {
        return Ok(CareSolution {
            x: DMatrix::zeros(0, 0),
            relative_residual: 0.0,
            closed_loop_abscissa: f64::NEG_INFINITY,
            sign_iterations: 0,
            newton_steps: 0,
        });
    }
    let g = (g + g.transpose()) * 0.5;
    let q = (q + q.transpose()) * 0.5;
    // Q = 0 and A stable: X = 0 solves the equation and A - G 0 = A is stable, so it is the
    // stabilizing solution. (The Y equation of every plant with D21 square and invertible is of this
    // kind, `super::synthesis`; its
    // Hamiltonian's stable subspace, [I; 0], is what the sign function below computes least
    // accurately when A is far from normal, and a residual relative to terms that all vanish
    // checks nothing.)
    if q.iter().all(|v| *v == 0.0) {
        let abscissa =
            eigenvalues(a).map_err(|e| e.context("care: A"))?.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
        if abscissa < 0.0 {
            return Ok(CareSolution {
                x: DMatrix::zeros(n, n),
                relative_residual: 0.0,
                closed_loop_abscissa: abscissa,
                sign_iterations: 0,
                newton_steps: 0,
            });
        }
    }
    // 1. symplectic balancing: x = T x~, A~ = T^-1 A T, G~ = T^-1 G T^-1, Q~ = T Q T, X = T^-1 X~ T^-1.
    let s = balancing_scales(&hamiltonian(a, &g, &q));
    let t: Vec<f64> = (0..n).map(|i| pow2((s[i] / s[n + i]).sqrt())).collect();
    let mut ab = a.clone();
    let mut gb = g.clone();
    let mut qb = q.clone();
    for i in 0..n {
        for j in 0..n {
            ab[(i, j)] *= t[j] / t[i];
            gb[(i, j)] /= t[i] * t[j];
            qb[(i, j)] *= t[i] * t[j];
        }
    }
    // 2. sign function: the stable subspace is the null space of W + I.
    let (w, sign_iterations) =
        matrix_sign(&hamiltonian(&ab, &gb, &qb)).map_err(|e| e.context("care: the Hamiltonian"))?;
    let xb = stable_subspace_graph(&w)?;
    // 3. Newton refinement.
    let (xb, rel, newton_steps) = newton_refinement(&ab, &gb, &qb, xb);
    // 4. checks.
    let abscissa = eigenvalues(&(&ab - &gb * &xb))
        .map_err(|e| e.context("care closed loop"))?
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if !(rel <= RESIDUAL_TOLERANCE) {
        return Err(DesignError::infeasible(format!(
            "care: the Riccati residual {rel:.1e} (relative) does not check (limit {RESIDUAL_TOLERANCE:.0e})"
        )));
    }
    if !(abscissa < 0.0) {
        return Err(DesignError::infeasible(format!(
            "care: the solution is not stabilizing (closed-loop abscissa {abscissa:.3e})"
        )));
    }
    let mut x = xb;
    for i in 0..n {
        for j in 0..n {
            x[(i, j)] /= t[i] * t[j];
        }
    }
    Ok(CareSolution { x, relative_residual: rel, closed_loop_abscissa: abscissa, sign_iterations, newton_steps })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_riccati_has_the_closed_form_root() {
        // 2 a x - g x^2 + q = 0: x = (a + sqrt(a^2 + g q)) / g
        let (a, g, q) = (-1.5, 2.0, 3.0);
        let s = care(&DMatrix::from_element(1, 1, a), &DMatrix::from_element(1, 1, g), &DMatrix::from_element(1, 1, q))
            .unwrap();
        let exact = (a + (a * a + g * q).sqrt()) / g;
        assert!((s.x[(0, 0)] - exact).abs() < 1e-14 * exact.abs(), "{} vs {exact}", s.x[(0, 0)]);
    }

    #[test]
    fn lqr_of_a_double_integrator_matches_the_known_solution() {
        // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1: X = [sqrt3 1; 1 sqrt3]
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let g = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let s = care(&a, &g, &q).unwrap();
        let r3 = 3f64.sqrt();
        let exact = DMatrix::from_row_slice(2, 2, &[r3, 1.0, 1.0, r3]);
        assert!((&s.x - exact).amax() < 1e-13, "{}", s.x);
        assert!(s.relative_residual < 1e-15);
    }

    #[test]
    fn badly_scaled_riccati_checks_in_balanced_coordinates() {
        // The same LQR with the state in units 1e6 apart: x1 in um, x2 in km/s.
        let k = 1e6;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, k * k, 0.0, 0.0]);
        let g = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0 / (k * k)]);
        let q = DMatrix::from_row_slice(2, 2, &[1.0 / (k * k), 0.0, 0.0, k * k]);
        let s = care(&a, &g, &q).unwrap();
        let r3 = 3f64.sqrt();
        // X = T^-T X0 T^-1 with T = diag(k, 1/k): entries sqrt3/k^2, 1, sqrt3 k^2
        assert!((s.x[(0, 0)] - r3 / (k * k)).abs() < 1e-12 * r3 / (k * k));
        assert!((s.x[(0, 1)] - 1.0).abs() < 1e-12);
        assert!((s.x[(1, 1)] - r3 * k * k).abs() < 1e-12 * r3 * k * k);
    }
}
