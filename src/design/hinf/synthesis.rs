//! The two-Riccati (Glover-Doyle 1988, DGKF) central H-infinity controller at a given gamma, and
//! the gamma bisection.
//!
//! Generalized plant P: x' = A x + B1 w + B2 u, z = C1 x + D11 w + D12 u, y = C2 x + D21 w + D22 u,
//! controller u = K y. Supported structure (that of every mixed-sensitivity plant of
//! [`super::algebra::augw`]): D22 = 0, D21 square and invertible (as many exogenous inputs as
//! measurements), D12 = [0; D_u] with D_u square and invertible (the control weight's
//! feedthrough in the last rows of z). D11 may be non-zero (a biproper Ws).
//!
//! Scaling for a tiny control weight (Wu = 1e-11): the problem is first normalized to D12 = [0; I],
//! D21 = I (u = D_u^-1 u~, y~ = D21^-1 y), which multiplies B2 by 1e11; each Riccati solver then
//! balances its Hamiltonian by a symplectic (state) scaling, see [`super::riccati`]. Without that
//! balancing the X Riccati of the centralized design is wrong in about half of the gammas tried
//! (SLICOT's sb10fd shows the same on the unscaled data).
//!
//! Formulas (Zhou, Doyle, Glover, "Robust and Optimal Control", theorem 17.?, the general case;
//! with D21 square the blocks D1111, D1121 are empty): D1• = [D11 D12], D•1 = [D11; D21],
//! R = D1•'D1• - diag(gamma^2 I, 0), R~ = D•1 D•1' - diag(gamma^2 I, 0),
//! X from H = [A 0; -C1'C1 -A'] - [B; -C1'D1•] R^-1 [D1•'C1 B'], Y from the dual,
//! F = -R^-1 (D1•'C1 + B'X) = [F1; F2], L = -(B1 D•1' + Y C') R~^-1 = [L1 L2],
//! Z = (I - Y X / gamma^2)^-1, D^11 = -D1122, D^21' D^21 = I - D1112' D1112 / gamma^2,
//! B^2 = Z (B2 + L12), C^2 = -D^21 (C2 + F12), B^1 = -Z L2 + B^2 D^11, C^1 = F2 + D^11 D^21^-1 C^2,
//! A^ = A + B F + B^1 D^21^-1 C^2; the central controller K = (A^, B^1, C^1, D^11).
//! Conditions: gamma > sigma_max(D1112), X >= 0, Y >= 0, rho(X Y) < gamma^2; and the result is
//! checked: the closed loop is stable and its H-infinity norm is at most gamma.

use super::riccati::eigenvalues;
use super::algebra::psd_sqrt_factor;
use super::norm::hinf_norm;
use super::riccati::{care, CareSolution};
use crate::lti::StateSpace;
use nalgebra::{DMatrix, SymmetricEigen};

/// A generalized plant with its partition: inputs [w (nw); u (nu)], outputs [z (nz); y (ny)].
#[derive(Clone, Debug, PartialEq)]
pub struct GeneralizedPlant {
    pub sys: StateSpace,
    pub nw: usize,
    pub nu: usize,
    pub nz: usize,
    pub ny: usize,
}

struct Parts {
    a: DMatrix<f64>,
    b1: DMatrix<f64>,
    b2: DMatrix<f64>,
    c1: DMatrix<f64>,
    c2: DMatrix<f64>,
    d11: DMatrix<f64>,
    d12: DMatrix<f64>,
    d21: DMatrix<f64>,
    d22: DMatrix<f64>,
}

impl GeneralizedPlant {
    fn parts(&self) -> Result<Parts, String> {
        let s = &self.sys;
        let n = s.states();
        if s.b.ncols() != self.nw + self.nu || s.c.nrows() != self.nz + self.ny || s.d.shape() != (self.nz + self.ny, self.nw + self.nu) || s.b.nrows() != n || s.c.ncols() != n {
            return Err("the generalized plant's partition does not fit its matrices".into());
        }
        let (nw, nu, nz, ny) = (self.nw, self.nu, self.nz, self.ny);
        Ok(Parts {
            a: s.a.clone(),
            b1: s.b.columns(0, nw).into_owned(),
            b2: s.b.columns(nw, nu).into_owned(),
            c1: s.c.rows(0, nz).into_owned(),
            c2: s.c.rows(nz, ny).into_owned(),
            d11: s.d.view((0, 0), (nz, nw)).into_owned(),
            d12: s.d.view((0, nw), (nz, nu)).into_owned(),
            d21: s.d.view((nz, 0), (ny, nw)).into_owned(),
            d22: s.d.view((nz, nw), (ny, nu)).into_owned(),
        })
    }

    /// The closed loop z = T_zw w with u = K y (K from y to u).
    pub fn close(&self, k: &StateSpace) -> Result<StateSpace, String> {
        let p = self.parts()?;
        if p.d22.amax() != 0.0 {
            return Err("close: D22 must be zero".into());
        }
        let (n, nk) = (p.a.nrows(), k.states());
        if k.b.ncols() != self.ny || k.c.nrows() != self.nu {
            return Err("close: the controller does not fit the plant".into());
        }
        let mut a = DMatrix::zeros(n + nk, n + nk);
        a.view_mut((0, 0), (n, n)).copy_from(&(&p.a + &p.b2 * &k.d * &p.c2));
        a.view_mut((0, n), (n, nk)).copy_from(&(&p.b2 * &k.c));
        a.view_mut((n, 0), (nk, n)).copy_from(&(&k.b * &p.c2));
        a.view_mut((n, n), (nk, nk)).copy_from(&k.a);
        let mut b = DMatrix::zeros(n + nk, self.nw);
        b.view_mut((0, 0), (n, self.nw)).copy_from(&(&p.b1 + &p.b2 * &k.d * &p.d21));
        b.view_mut((n, 0), (nk, self.nw)).copy_from(&(&k.b * &p.d21));
        let mut c = DMatrix::zeros(self.nz, n + nk);
        c.view_mut((0, 0), (self.nz, n)).copy_from(&(&p.c1 + &p.d12 * &k.d * &p.c2));
        c.view_mut((0, n), (self.nz, nk)).copy_from(&(&p.d12 * &k.c));
        let d = &p.d11 + &p.d12 * &k.d * &p.d21;
        Ok(StateSpace { a, b, c, d })
    }

    /// The smallest gamma the feedthrough allows: sigma_max(D1112) (see the module docs).
    pub fn gamma_floor(&self) -> Result<f64, String> {
        let p = self.parts()?;
        let top = self.nz.checked_sub(self.nu).ok_or("fewer performance outputs than controls")?;
        let d1112 = p.d11.rows(0, top).into_owned();
        Ok(if d1112.is_empty() { 0.0 } else { d1112.singular_values().iter().copied().fold(0.0, f64::max) })
    }
}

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

/// Tolerances of the checks.
pub const PSD_TOLERANCE: f64 = 1e-7;
pub const NORM_TOLERANCE: f64 = 1e-6;

/// The central controller at `gamma`, or why gamma is not achieved (or not verified).
pub fn central_controller(plant: &GeneralizedPlant, gamma: f64) -> Result<HinfController, String> {
    if !(gamma.is_finite() && gamma > 0.0) {
        return Err(format!("gamma = {gamma} must be finite and > 0"));
    }
    let p = plant.parts()?;
    let (n, m1, m2, p1, p2) = (p.a.nrows(), plant.nw, plant.nu, plant.nz, plant.ny);
    if p.d22.amax() != 0.0 {
        return Err("the synthesis needs D22 = 0 (a strictly proper plant)".into());
    }
    if m1 != p2 {
        return Err(format!("the synthesis needs D21 square ({m1} exogenous inputs, {p2} measurements)"));
    }
    let top = p1.checked_sub(m2).ok_or("fewer performance outputs than controls")?;
    let du = p.d12.rows(top, m2).into_owned();
    if top > 0 && p.d12.rows(0, top).amax() != 0.0 {
        return Err("the synthesis needs D12 = [0; D_u] (the control weight in the last outputs)".into());
    }
    let du_inv = du.clone().try_inverse().ok_or("D_u (the control weight's feedthrough) is singular")?;
    let dy_inv = p.d21.clone().try_inverse().ok_or("D21 is singular")?;
    if du_inv.iter().chain(dy_inv.iter()).any(|v| !v.is_finite()) {
        return Err("D_u or D21 cannot be inverted".into());
    }
    // Normalization: D12 = [0; I], D21 = I.
    let b2 = &p.b2 * &du_inv;
    let mut d12 = DMatrix::zeros(p1, m2);
    d12.view_mut((top, 0), (m2, m2)).copy_from(&DMatrix::identity(m2, m2));
    let c2 = &dy_inv * &p.c2;
    let (a, b1, c1, d11) = (&p.a, &p.b1, &p.c1, &p.d11);
    let d1112 = d11.rows(0, top).into_owned();
    let d1122 = d11.rows(top, m2).into_owned();
    let floor = if top > 0 { d1112.singular_values().iter().copied().fold(0.0, f64::max) } else { 0.0 };
    if !(gamma > floor * (1.0 + 1e-12)) {
        return Err(format!("gamma = {gamma:.6e} is not above the feedthrough bound sigma_max(D1112) = {floor:.6e}"));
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
    let ri = r.try_inverse().ok_or("R = D1.'D1. - diag(gamma^2 I, 0) is singular")?;
    let rti = rt.try_inverse().ok_or("R~ = D.1 D.1' - diag(gamma^2 I, 0) is singular")?;
    // X: A_x' X + X A_x - X G_x X + Q_x = 0
    let a_x = a - &b * &ri * d1_.transpose() * c1;
    let g_x = &b * &ri * b.transpose();
    let q_x = c1.transpose() * c1 - c1.transpose() * &d1_ * &ri * d1_.transpose() * c1;
    let xs = care(&a_x, &g_x, &q_x).map_err(|e| format!("X Riccati at gamma = {gamma:.6e}: {e}"))?;
    // Y: the dual, A_y = A' - C' R~^-1 D.1 B1'
    let a_y = a.transpose() - c.transpose() * &rti * &d_1 * b1.transpose();
    let g_y = c.transpose() * &rti * &c;
    let q_y = b1 * b1.transpose() - b1 * d_1.transpose() * &rti * &d_1 * b1.transpose();
    let ys = care(&a_y, &g_y, &q_y).map_err(|e| format!("Y Riccati at gamma = {gamma:.6e}: {e}"))?;
    let (x, y) = (&xs.x, &ys.x);
    let (mx, my) = (sym_min_eig_scaled(x), sym_min_eig_scaled(y));
    if mx < -PSD_TOLERANCE {
        return Err(format!("gamma = {gamma:.6e} is too small: X is not positive semidefinite (scaled eigenvalue {mx:.2e})"));
    }
    if my < -PSD_TOLERANCE {
        return Err(format!("gamma = {gamma:.6e} is too small: Y is not positive semidefinite (scaled eigenvalue {my:.2e})"));
    }
    // rho(X Y) = lambda_max(Ly' X Ly) with Y = Ly Ly' (symmetric eigenproblems only: X Y itself
    // is too badly scaled for the nonsymmetric QR iteration).
    let ly = psd_sqrt_factor(y);
    let m = ly.transpose() * x * &ly;
    let rho = SymmetricEigen::new((&m + m.transpose()) * 0.5).eigenvalues.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let coupling = rho / g2;
    if !(coupling < 1.0) {
        return Err(format!("gamma = {gamma:.6e} is too small: rho(X Y) / gamma^2 = {coupling:.6}"));
    }
    let f = -(&ri * (d1_.transpose() * c1 + b.transpose() * x));
    let l = -((b1 * d_1.transpose() + y * c.transpose()) * &rti);
    let f2 = f.rows(m1, m2).into_owned();
    let f12 = f.rows(m1 - p2, p2).into_owned();
    let l2 = l.columns(p1, p2).into_owned();
    let l12 = l.columns(top, m2).into_owned();
    let mut zinv = DMatrix::<f64>::identity(n, n) - y * x / g2;
    zinv = zinv.clone();
    let z = zinv.try_inverse().ok_or("I - Y X / gamma^2 is singular")?;
    let dh11 = -d1122;
    let mut dh21sq = DMatrix::<f64>::identity(p2, p2) - d1112.transpose() * &d1112 / g2;
    dh21sq = (&dh21sq + dh21sq.transpose()) * 0.5;
    let dh21 = dh21sq.cholesky().ok_or("I - D1112' D1112 / gamma^2 is not positive definite")?.l().transpose();
    let dh21_inv = dh21.clone().try_inverse().ok_or("D^21 is singular")?;
    let bh2 = &z * (&b2 + &l12);
    let ch2 = -(&dh21 * (&c2 + &f12));
    let bh1 = -(&z * &l2) + &bh2 * &dh11;
    let ch1 = &f2 + &dh11 * &dh21_inv * &ch2;
    let ah = a + &b * &f + &bh1 * &dh21_inv * &ch2;
    // Un-normalize: u = D_u^-1 u~, y~ = D21^-1 y.
    let k = StateSpace { a: ah, b: &bh1 * &dy_inv, c: &du_inv * ch1, d: &du_inv * dh11 * &dy_inv };
    // A balanced realization of the same controller (exact diagonal similarity): its frequency
    // response and its stepping are then well conditioned.
    let k = super::norm::balance_realization(&k);
    if k.a.iter().chain(k.b.iter()).chain(k.c.iter()).chain(k.d.iter()).any(|v| !v.is_finite()) {
        return Err("the controller is not finite".into());
    }
    // Checks on the closed loop.
    let cl = plant.close(&k)?;
    let abscissa = eigenvalues(&cl.a).map_err(|e| format!("closed-loop poles: {e}"))?.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    if !(abscissa < 0.0) {
        return Err(format!("gamma = {gamma:.6e}: the closed loop is not stable (abscissa {abscissa:.3e})"));
    }
    let norm = hinf_norm(&cl, 1e-8)?.norm;
    if !(norm <= gamma * (1.0 + NORM_TOLERANCE)) {
        return Err(format!("gamma = {gamma:.6e}: the closed-loop norm {norm:.6e} exceeds gamma"));
    }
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
pub fn gamma_bisection(plant: &GeneralizedPlant, tol: f64) -> Result<GammaSearch, String> {
    if !(tol.is_finite() && tol > 0.0 && tol < 0.5) {
        return Err(format!("the gamma tolerance {tol} must be in (0, 0.5)"));
    }
    let floor = plant.gamma_floor()?;
    let mut lo = floor;
    // An achievable upper bound: grow from 10 x the floor (or 1).
    let mut hi = if floor > 0.0 { 10.0 * floor } else { 1.0 };
    let mut best = None;
    let mut last_err = String::new();
    for _ in 0..40 {
        match central_controller(plant, hi) {
            Ok(k) => {
                best = Some(k);
                break;
            }
            Err(e) => {
                last_err = e;
                lo = lo.max(hi);
                hi *= 4.0;
            }
        }
    }
    let mut best = best.ok_or_else(|| format!("no achievable gamma found up to {hi:.3e}: {last_err}"))?;
    // If the first guess was achievable, the bracket is [floor, hi].
    let mut iterations = 0;
    while hi - lo > tol * hi {
        let mid = if lo > 0.0 && hi / lo > 4.0 { (lo * hi).sqrt() } else { 0.5 * (lo + hi) };
        iterations += 1;
        match central_controller(plant, mid) {
            Ok(k) => {
                hi = mid;
                best = k;
            }
            Err(_) => lo = mid,
        }
        if iterations > 200 {
            break;
        }
    }
    Ok(GammaSearch { gamma_opt: hi, lower: lo, iterations, controller: best })
}
