//! State-space algebra for the H-infinity designs: parallel, feedback, the S/KS generalized plant
//! (python-control's `augw` convention), transfer-function coefficients, balanced truncation
//! (the minimal realization of a stable system) and the residualization of fast modes.
//! `series` and `append` live in `design::transfer`.

use super::riccati::eigenvalues;
use super::super::transfer::C64;
use super::riccati::lyapunov;
use super::synthesis::GeneralizedPlant;
use crate::lti::StateSpace;
use nalgebra::{DMatrix, SymmetricEigen};

/// G1 + G2 (same inputs, outputs summed).
pub fn parallel(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace, String> {
    if g1.b.ncols() != g2.b.ncols() || g1.c.nrows() != g2.c.nrows() {
        return Err("parallel: the systems have different input or output counts".into());
    }
    let (n1, n2) = (g1.states(), g2.states());
    let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
    a.view_mut((0, 0), (n1, n1)).copy_from(&g1.a);
    a.view_mut((n1, n1), (n2, n2)).copy_from(&g2.a);
    let mut b = DMatrix::zeros(n1 + n2, g1.b.ncols());
    b.rows_mut(0, n1).copy_from(&g1.b);
    b.rows_mut(n1, n2).copy_from(&g2.b);
    let mut c = DMatrix::zeros(g1.c.nrows(), n1 + n2);
    c.columns_mut(0, n1).copy_from(&g1.c);
    c.columns_mut(n1, n2).copy_from(&g2.c);
    Ok(StateSpace { a, b, c, d: &g1.d + &g2.d })
}

/// The negative feedback loop of G (forward) and H (return): y = G (r - H y), from r to y.
pub fn feedback(g: &StateSpace, h: &StateSpace) -> Result<StateSpace, String> {
    let (ng, nh) = (g.states(), h.states());
    let (nu, ny) = (g.b.ncols(), g.c.nrows());
    if h.b.ncols() != ny || h.c.nrows() != nu {
        return Err("feedback: the return path does not fit the forward path".into());
    }
    // u = r - Ch xh - Dh y, y = Cg xg + Dg u  =>  (I + Dg Dh) y = Cg xg + Dg r - Dg Ch xh
    let e = (DMatrix::<f64>::identity(ny, ny) + &g.d * &h.d).try_inverse().ok_or("feedback: I + Dg Dh is singular")?;
    let cy_g = &e * &g.c;
    let cy_h = -(&e * &g.d * &h.c);
    let dy = &e * &g.d;
    // u = r - Ch xh - Dh y
    let cu_g = -(&h.d * &cy_g);
    let cu_h = -&h.c - &h.d * &cy_h;
    let du = DMatrix::<f64>::identity(nu, nu) - &h.d * &dy;
    let n = ng + nh;
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (ng, ng)).copy_from(&(&g.a + &g.b * &cu_g));
    a.view_mut((0, ng), (ng, nh)).copy_from(&(&g.b * &cu_h));
    a.view_mut((ng, 0), (nh, ng)).copy_from(&(&h.b * &cy_g));
    a.view_mut((ng, ng), (nh, nh)).copy_from(&(&h.a + &h.b * &cy_h));
    let mut b = DMatrix::zeros(n, nu);
    b.rows_mut(0, ng).copy_from(&(&g.b * &du));
    b.rows_mut(ng, nh).copy_from(&(&h.b * &dy));
    let mut c = DMatrix::zeros(ny, n);
    c.columns_mut(0, ng).copy_from(&cy_g);
    c.columns_mut(ng, nh).copy_from(&cy_h);
    Ok(StateSpace { a, b, c, d: dy })
}

/// The S/KS mixed-sensitivity generalized plant of python-control's `augw(G, Ws, Wu)`:
/// z1 = Ws (w - G u), z2 = Wu u, y = w - G u (the error), states [x_Ws; x_Wu; x_G].
/// The controller of this plant is u = K y = K e, e = r - y_plant.
pub fn augw(g: &StateSpace, ws: &StateSpace, wu: &StateSpace) -> Result<GeneralizedPlant, String> {
    let (ny, nu) = (g.c.nrows(), g.b.ncols());
    if ws.b.ncols() != ny || ws.c.nrows() != ny || wu.b.ncols() != nu || wu.c.nrows() != nu {
        return Err("augw: Ws must be ny x ny and Wu nu x nu".into());
    }
    let (ns, nw, ng) = (ws.states(), wu.states(), g.states());
    let n = ns + nw + ng;
    let (is, iw, ig) = (0, ns, ns + nw);
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((is, is), (ns, ns)).copy_from(&ws.a);
    a.view_mut((is, ig), (ns, ng)).copy_from(&(-(&ws.b * &g.c)));
    a.view_mut((iw, iw), (nw, nw)).copy_from(&wu.a);
    a.view_mut((ig, ig), (ng, ng)).copy_from(&g.a);
    let mut b = DMatrix::zeros(n, ny + nu);
    b.view_mut((is, 0), (ns, ny)).copy_from(&ws.b);
    b.view_mut((is, ny), (ns, nu)).copy_from(&(-(&ws.b * &g.d)));
    b.view_mut((iw, ny), (nw, nu)).copy_from(&wu.b);
    b.view_mut((ig, ny), (ng, nu)).copy_from(&g.b);
    let (nz, np) = (ny + nu, ny + nu + ny);
    let mut c = DMatrix::zeros(np, n);
    c.view_mut((0, is), (ny, ns)).copy_from(&ws.c);
    c.view_mut((0, ig), (ny, ng)).copy_from(&(-(&ws.d * &g.c)));
    c.view_mut((ny, iw), (nu, nw)).copy_from(&wu.c);
    c.view_mut((nz, ig), (ny, ng)).copy_from(&(-&g.c));
    let mut d = DMatrix::zeros(np, ny + nu);
    d.view_mut((0, 0), (ny, ny)).copy_from(&ws.d);
    d.view_mut((0, ny), (ny, nu)).copy_from(&(-(&ws.d * &g.d)));
    d.view_mut((ny, ny), (nu, nu)).copy_from(&wu.d);
    d.view_mut((nz, 0), (ny, ny)).copy_from(&DMatrix::identity(ny, ny));
    d.view_mut((nz, ny), (ny, nu)).copy_from(&(-&g.d));
    Ok(GeneralizedPlant { sys: StateSpace { a, b, c, d }, nw: ny, nu, nz, ny })
}

/// The monic polynomial prod (s - root), coefficients highest power first (length n + 1).
pub fn poly_from_roots(roots: &[C64]) -> Vec<f64> {
    let mut p = vec![C64::new(1.0, 0.0)];
    for r in roots {
        let mut next = vec![C64::new(0.0, 0.0); p.len() + 1];
        for (i, c) in p.iter().enumerate() {
            next[i] += c;
            next[i + 1] -= c * r;
        }
        p = next;
    }
    p.iter().map(|c| c.re).collect()
}

/// A SISO transfer function num(s) / den(s), coefficients highest power first, den monic of
/// degree n (the realization's order), num of degree n.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    pub num: Vec<f64>,
    pub den: Vec<f64>,
}

/// The transfer function of entry (i, j) of a realization: den = det(s I - A) from the
/// eigenvalues (after balancing), num from the Markov parameters: with
/// G = d + sum_k M_k s^-k, M_k = c A^(k-1) b, the coefficient of s^m in num = den G is
/// d den_m + sum_(k >= 1) den_(m + k) M_k. Exact in the leading coefficients (the ones eq. (12)
/// prints); the lowest ones lose accuracy when the poles span many decades.
pub fn transfer_function(sys: &StateSpace, i: usize, j: usize) -> Result<TransferFunction, String> {
    let n = sys.states();
    if i >= sys.c.nrows() || j >= sys.b.ncols() {
        return Err("transfer_function: no such entry".into());
    }
    let den = poly_from_roots(&eigenvalues(&sys.a)?);
    // den as ascending coefficients a_0..a_n
    let asc: Vec<f64> = den.iter().rev().copied().collect();
    let c = sys.c.row(i).into_owned();
    let mut v = sys.b.column(j).into_owned();
    let mut markov = Vec::with_capacity(n);
    for _ in 0..n {
        markov.push((&c * &v)[(0, 0)]);
        v = &sys.a * v;
    }
    let d = sys.d[(i, j)];
    let mut num_asc = vec![0.0; n + 1];
    for (m, slot) in num_asc.iter_mut().enumerate() {
        let mut acc = d * asc[m];
        for k in 1..=n {
            if m + k <= n {
                acc += asc[m + k] * markov[k - 1];
            }
        }
        *slot = acc;
    }
    Ok(TransferFunction { num: num_asc.into_iter().rev().collect(), den })
}

/// L with L L' = W (W symmetric positive semidefinite up to rounding), from the eigen-decomposition
/// of the symmetric part of W, negative eigenvalues taken as zero.
pub(crate) fn psd_sqrt_factor(w: &DMatrix<f64>) -> DMatrix<f64> {
    let e = SymmetricEigen::new((w + w.transpose()) * 0.5);
    let mut l = e.eigenvectors.clone();
    for (k, lambda) in e.eigenvalues.iter().enumerate() {
        let s = lambda.max(0.0).sqrt();
        for r in 0..l.nrows() {
            l[(r, k)] *= s;
        }
    }
    l
}

/// Balanced truncation (square-root method) of a stable system to `order` states; returns the
/// reduced system and all Hankel singular values. The error bound is twice the sum of the
/// discarded ones.
pub fn balanced_truncation(sys: &StateSpace, order: usize) -> Result<(StateSpace, Vec<f64>), String> {
    let n = sys.states();
    if order > n {
        return Err("balanced_truncation: order above the system's".into());
    }
    if eigenvalues(&sys.a)?.iter().any(|p| !(p.re < 0.0)) {
        return Err("balanced_truncation: the system is not stable".into());
    }
    // A Wc + Wc A' + B B' = 0, A' Wo + Wo A + C' C = 0
    let wc = lyapunov(&sys.a.transpose(), &(&sys.b * sys.b.transpose()))?;
    let wo = lyapunov(&sys.a, &(sys.c.transpose() * &sys.c))?;
    let lc = psd_sqrt_factor(&wc);
    let lo = psd_sqrt_factor(&wo);
    let svd = (lo.transpose() * &lc).svd(true, true);
    let u = svd.u.ok_or("balanced_truncation: SVD failed")?;
    let vt = svd.v_t.ok_or("balanced_truncation: SVD failed")?;
    let mut idx: Vec<usize> = (0..svd.singular_values.len()).collect();
    idx.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
    let hsv: Vec<f64> = idx.iter().map(|k| svd.singular_values[*k]).collect();
    if order > 0 && !(hsv[order - 1] > 0.0) {
        return Err("balanced_truncation: the kept part is not minimal (zero Hankel singular value)".into());
    }
    let mut t = DMatrix::zeros(n, order);
    let mut ti = DMatrix::zeros(order, n);
    let v = vt.transpose();
    for (col, &k) in idx.iter().take(order).enumerate() {
        let s = svd.singular_values[k].sqrt();
        t.column_mut(col).copy_from(&(&lc * v.column(k) / s));
        ti.row_mut(col).copy_from(&(u.column(k).transpose() * lo.transpose() / s));
    }
    Ok((StateSpace { a: &ti * &sys.a * &t, b: &ti * &sys.b, c: &sys.c * &t, d: sys.d.clone() }, hsv))
}

/// A minimal realization of a stable system: balanced truncation of the states whose Hankel
/// singular value is below `tol` times the largest.
pub fn minimal_realization(sys: &StateSpace, tol: f64) -> Result<StateSpace, String> {
    let (_, hsv) = balanced_truncation(sys, 0)?;
    let top = hsv.first().copied().unwrap_or(0.0);
    let order = hsv.iter().filter(|v| **v > tol * top).count();
    Ok(balanced_truncation(sys, order)?.0)
}

/// The modes of A faster than `w_cut` (|lambda| > w_cut) separated from the slow ones by a
/// similarity (the spectral projectors from the matrix sign function of A + c I, c between the
/// slow and the fast modes' real parts), and replaced by their static gain (singular perturbation): K_red = (A_s, B_s, C_s, D - C_f A_f^-1 B_f).
/// The reduced system has the same DC gain, and below w_cut nearly the same response.
/// Returns the reduced system and the discarded eigenvalues.
pub fn residualize_fast_modes(sys: &StateSpace, w_cut: f64) -> Result<(StateSpace, Vec<C64>), String> {
    let n = sys.states();
    let poles = eigenvalues(&sys.a)?;
    let fast: Vec<C64> = poles.iter().copied().filter(|p| p.norm() > w_cut).collect();
    let k = fast.len();
    if k == 0 {
        return Ok((sys.clone(), fast));
    }
    if poles.iter().any(|p| p.norm() > w_cut && !(p.re < 0.0)) {
        return Err("residualize: a fast mode is not stable".into());
    }
    // The fast (stable) modes have Re < -c for any c between the smallest |Re| of the fast modes
    // and the largest |Re| of the slow ones: sign(A + c I) is -1 on them and +1 on the rest.
    let c_fast = fast.iter().map(|p| -p.re).fold(f64::INFINITY, f64::min);
    let c_slow = poles.iter().filter(|p| p.norm() <= w_cut).map(|p| p.re.abs()).fold(0.0, f64::max);
    if !(c_fast > c_slow) {
        return Err("residualize: the fast and slow modes are not separated by their real parts".into());
    }
    let shift = if c_slow > 0.0 { (c_fast * c_slow).sqrt() } else { 0.5 * c_fast };
    let mut m = sys.a.clone();
    for i in 0..n {
        m[(i, i)] += shift;
    }
    // sign(A + shift I): -1 on the fast (Re < -shift) modes, +1 on the slow ones.
    let mut z = m;
    for _ in 0..100 {
        let lu = z.clone().lu();
        let log_det: f64 = lu.u().diagonal().iter().map(|v| v.abs().ln()).sum();
        let zi = lu.try_inverse().ok_or("residualize: singular sign iteration")?;
        let cc = (-log_det / n as f64).exp();
        let next = (&z * cc + &zi / cc) * 0.5;
        let change = (&next - &z).norm();
        z = next;
        if change <= 1e-13 * z.norm() {
            break;
        }
    }
    let eye = DMatrix::<f64>::identity(n, n);
    let p_fast = (&eye - &z) * 0.5;
    let p_slow = (&eye + &z) * 0.5;
    let basis = |p: &DMatrix<f64>, r: usize| -> DMatrix<f64> {
        let qr = p.clone().col_piv_qr();
        qr.q().columns(0, r).into_owned()
    };
    let vs = basis(&p_slow, n - k);
    let vf = basis(&p_fast, k);
    let mut t = DMatrix::zeros(n, n);
    t.columns_mut(0, n - k).copy_from(&vs);
    t.columns_mut(n - k, k).copy_from(&vf);
    let ti = t.clone().try_inverse().ok_or("residualize: the modal split is singular")?;
    let at = &ti * &sys.a * &t;
    let bt = &ti * &sys.b;
    let ct = &sys.c * &t;
    let ns = n - k;
    let a_s = at.view((0, 0), (ns, ns)).into_owned();
    let a_f = at.view((ns, ns), (k, k)).into_owned();
    let b_s = bt.rows(0, ns).into_owned();
    let b_f = bt.rows(ns, k).into_owned();
    let c_s = ct.columns(0, ns).into_owned();
    let c_f = ct.columns(ns, k).into_owned();
    let coupling = at.view((0, ns), (ns, k)).amax().max(at.view((ns, 0), (k, ns)).amax());
    if coupling > 1e-6 * at.amax() {
        return Err(format!("residualize: the modal split left a coupling of {coupling:.2e}"));
    }
    let af_inv = a_f.try_inverse().ok_or("residualize: a fast mode at 0")?;
    let d = &sys.d - &c_f * af_inv * &b_f;
    Ok((StateSpace { a: a_s, b: b_s, c: c_s, d }, fast))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::transfer::evaluate;

    fn first_order(p: f64, k: f64) -> StateSpace {
        StateSpace {
            a: DMatrix::from_element(1, 1, -p),
            b: DMatrix::from_element(1, 1, 1.0),
            c: DMatrix::from_element(1, 1, k),
            d: DMatrix::zeros(1, 1),
        }
    }

    #[test]
    fn feedback_of_an_integrator_is_a_first_order_lag() {
        let g = StateSpace { a: DMatrix::zeros(1, 1), b: DMatrix::from_element(1, 1, 1.0), c: DMatrix::from_element(1, 1, 3.0), d: DMatrix::zeros(1, 1) };
        let h = StateSpace { a: DMatrix::zeros(0, 0), b: DMatrix::zeros(0, 1), c: DMatrix::zeros(1, 0), d: DMatrix::from_element(1, 1, 1.0) };
        let t = feedback(&g, &h).unwrap();
        let s = C64::new(0.2, 1.3);
        let v = evaluate(&t, s).unwrap()[(0, 0)];
        assert!((v - C64::new(3.0, 0.0) / (s + 3.0)).norm() < 1e-14);
    }

    #[test]
    fn parallel_adds_responses() {
        let s = C64::new(0.0, 2.0);
        let p = parallel(&first_order(1.0, 2.0), &first_order(5.0, -1.0)).unwrap();
        let v = evaluate(&p, s).unwrap()[(0, 0)];
        assert!((v - (C64::new(2.0, 0.0) / (s + 1.0) - C64::new(1.0, 0.0) / (s + 5.0))).norm() < 1e-14);
    }

    #[test]
    fn transfer_function_coefficients_of_a_known_system() {
        // (2 s + 3) / ((s + 1)(s + 4)) + 0.5
        let g = parallel(&first_order(1.0, 1.0 / 3.0), &first_order(4.0, 5.0 / 3.0)).unwrap();
        let mut g = g;
        g.d[(0, 0)] = 0.5;
        let tf = transfer_function(&g, 0, 0).unwrap();
        let num_expected = [0.5, 2.0 + 2.5, 3.0 + 2.0];
        for (a, b) in tf.num.iter().zip(num_expected) {
            assert!((a - b).abs() < 1e-12, "{:?}", tf.num);
        }
        for (a, b) in tf.den.iter().zip([1.0, 5.0, 4.0]) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn balanced_truncation_drops_an_uncontrollable_copy() {
        let g = first_order(2.0, 3.0);
        let mut doubled = parallel(&g, &first_order(7.0, 0.0)).unwrap();
        doubled.b[(1, 0)] = 0.0;
        let m = minimal_realization(&doubled, 1e-10).unwrap();
        assert_eq!(m.states(), 1);
        let s = C64::new(0.0, 1.7);
        assert!((evaluate(&m, s).unwrap()[(0, 0)] - evaluate(&g, s).unwrap()[(0, 0)]).norm() < 1e-12);
    }

    #[test]
    fn residualizing_a_far_pole_keeps_dc_gain_and_low_frequencies() {
        // 1/(s + 1) * 1e6/(s + 1e6)
        let g = crate::design::transfer::series(&first_order(1.0, 1.0), &first_order(1e6, 1e6)).unwrap();
        let (r, fast) = residualize_fast_modes(&g, 1e4).unwrap();
        assert_eq!(fast.len(), 1);
        assert_eq!(r.states(), 1);
        for w in [0.0, 1.0, 10.0] {
            let s = C64::new(0.0, w);
            let full = evaluate(&g, s).unwrap()[(0, 0)];
            let red = evaluate(&r, s).unwrap()[(0, 0)];
            assert!((full - red).norm() <= 2e-5 * full.norm(), "{w}: {full} vs {red}");
        }
    }
}
