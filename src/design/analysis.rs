//! Closed-loop analysis (DESIGNS.md, "Analysis"): poles of plant + controller, slowest pole,
//! the pole nearest +47.9j (the front wheel's undamped transmission zero, sqrt(k_tf / m_wf)) with
//! its damping ratio, controller order, and the margins of each loop broken at a plant input.

use super::eigen::{balance, schur_eigenvalues};
use super::transfer::{closed_loop, evaluate, margins, Margins, C64};
use super::Controller;
use crate::lti::StateSpace;
use nalgebra::DMatrix;

/// Eigenvalues of a general real matrix: diagonal balancing (as LAPACK's gebal, powers of 2, so
/// exact; it improves the accuracy on badly scaled closed loops, gains of 1e5 against plant
/// entries of 1e-4), then nalgebra's real Schur form. Sorted by decreasing real part, then by
/// imaginary part.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<C64>, String> {
    if a.nrows() != a.ncols() {
        return Err("eigenvalues of a non-square matrix".into());
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err("the matrix has non-finite entries".into());
    }
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut m = a.clone();
    balance(&mut m, 100);
    schur_eigenvalues(m, f64::EPSILON, 100_000).ok_or_else(|| "the Schur iteration did not converge".to_string())
}

/// Damping ratio of a pole: -Re / |p| (1 for a pole at the origin by convention here: 0/0 -> NaN
/// is avoided).
pub fn damping_ratio(p: C64) -> f64 {
    let r = p.norm();
    if r == 0.0 {
        1.0
    } else {
        -p.re / r
    }
}

/// The margins of loop `input` (the loop broken at plant input `input`, the other loops closed).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopMargins {
    pub input: usize,
    pub margins: Margins,
}

/// The result of closing a controller around the plant.
#[derive(Clone, Debug)]
pub struct ClosedLoopAnalysis {
    /// The closed loop: states [x; x_c], inputs [r; d], outputs [z; u].
    pub system: StateSpace,
    /// Its poles, by decreasing real part.
    pub poles: Vec<C64>,
    /// The pole with the largest real part (of a complex pair, the one with Im > 0).
    pub slowest: C64,
    /// The closed-loop pole nearest +47.9j (upper half-plane) and its damping ratio.
    pub near_wheel_hop: C64,
    pub near_wheel_hop_damping: f64,
    pub controller_order: usize,
    /// Margins with the loop broken at each plant input in turn, the other loops closed.
    pub input_margins: Vec<LoopMargins>,
}

impl ClosedLoopAnalysis {
    /// All poles in the open left half-plane.
    pub fn stable(&self) -> bool {
        self.slowest.re < 0.0
    }
}

/// The frequency the report looks near: the front wheel's tyre mode, 47.9 rad/s.
pub const WHEEL_HOP: f64 = 47.9;

/// The closed-loop pole nearest `target` in the upper half-plane (including the real axis).
pub fn nearest_pole(poles: &[C64], target: C64) -> Option<C64> {
    poles
        .iter()
        .filter(|p| p.im >= 0.0)
        .min_by(|x, y| (**x - target).norm().total_cmp(&(**y - target).norm()))
        .copied()
}

/// The loop gain seen at plant input `input` with the other loops closed, at s:
/// L(s) = -K_z(s) G_z(s) (u = K_z z with r = 0, z = G_z u), and for a 2-input plant
/// l_1 = L11 - L12 L21 / (1 + L22) (and symmetrically): the return ratio when u_1 is broken.
pub fn broken_loop_gain(plant: &StateSpace, controller: &Controller, input: usize, s: C64) -> Option<C64> {
    let nz = controller.measured();
    let gz_sys = StateSpace {
        a: plant.a.clone(),
        b: plant.b.clone(),
        c: controller.measurement.clone(),
        d: DMatrix::zeros(nz, plant.b.ncols()),
    };
    let gz = evaluate(&gz_sys, s)?;
    let kz_sys = StateSpace {
        a: controller.system.a.clone(),
        b: controller.system.b.columns(0, nz).into_owned(),
        c: controller.system.c.clone(),
        d: controller.system.d.columns(0, nz).into_owned(),
    };
    let kz = evaluate(&kz_sys, s)?;
    let l = -(kz * gz);
    let nu = l.nrows();
    if input >= nu {
        return None;
    }
    // Return ratio of channel `input` with the others closed: l_ii - l_io (I + l_oo)^-1 l_oi.
    let others: Vec<usize> = (0..nu).filter(|k| *k != input).collect();
    let mut value = l[(input, input)];
    if !others.is_empty() {
        let no = others.len();
        let mut loo = DMatrix::<C64>::identity(no, no);
        let mut lio = DMatrix::<C64>::zeros(1, no);
        let mut loi = DMatrix::<C64>::zeros(no, 1);
        for (a, &p) in others.iter().enumerate() {
            lio[(0, a)] = l[(input, p)];
            loi[(a, 0)] = l[(p, input)];
            for (b, &q) in others.iter().enumerate() {
                loo[(a, b)] += l[(p, q)];
            }
        }
        let x = loo.lu().solve(&loi)?;
        value -= (lio * x)[(0, 0)];
    }
    (value.re.is_finite() && value.im.is_finite()).then_some(value)
}

/// Closed-loop poles and margins of `controller` on the plant (`plant` u -> y, `e` the road
/// input matrix). Margins are swept over 1e-3 .. 1e6 rad/s.
pub fn analyze(plant: &StateSpace, e: &DMatrix<f64>, controller: &Controller) -> Result<ClosedLoopAnalysis, String> {
    let mut result = analyze_poles(plant, e, controller)?;
    result.input_margins = (0..plant.b.ncols())
        .map(|input| LoopMargins {
            input,
            margins: margins(&|w| broken_loop_gain(plant, controller, input, C64::new(0.0, w)), 1e-3, 1e6, 200),
        })
        .collect();
    Ok(result)
}

/// As [`analyze`] without the margins (`input_margins` empty): what the FMUs report.
pub fn analyze_poles(plant: &StateSpace, e: &DMatrix<f64>, controller: &Controller) -> Result<ClosedLoopAnalysis, String> {
    let system = closed_loop(plant, e, controller)?;
    let poles = eigenvalues(&system.a)?;
    // the upper member of a conjugate pair
    let first = *poles.first().ok_or("the closed loop has no states")?;
    let slowest = if first.im < 0.0 { first.conj() } else { first };
    let near = nearest_pole(&poles, C64::new(0.0, WHEEL_HOP)).ok_or("no closed-loop pole in the upper half-plane")?;
    Ok(ClosedLoopAnalysis {
        system,
        poles,
        slowest,
        near_wheel_hop: near,
        near_wheel_hop_damping: damping_ratio(near),
        controller_order: controller.order(),
        input_margins: Vec::new(),
    })
}

/// The master loop of a co-simulation at communication step h as a discrete-time system: both
/// plant and controller hold their inputs over the step (zero-order hold), the controller's
/// output at t_k is computed from the plant output at t_k (feedthrough included):
/// x_(k+1) = Phi_p x_k + Gamma_p u_k, x_c,(k+1) = Phi_c x_c,k + Gamma_c z_k,
/// u_k = C_c x_c,k + D_z z_k, z_k = M x_k (references zero). Returns its transition matrix.
pub fn sampled_closed_loop(plant: &StateSpace, controller: &Controller, h: f64) -> Result<DMatrix<f64>, String> {
    use crate::lti::exosystem_transition;
    let n = plant.states();
    let nu = plant.b.ncols();
    let k = &controller.system;
    let nc = k.states();
    let nz = controller.measured();
    let m = &controller.measurement;
    let tp = exosystem_transition(&plant.a, &plant.b, &DMatrix::zeros(nu, nu), h);
    let (phi_p, gamma_p) = (tp.columns(0, n).into_owned(), tp.columns(n, nu).into_owned());
    let bz = k.b.columns(0, nz).into_owned();
    let dz = k.d.columns(0, nz).into_owned();
    let tc = exosystem_transition(&k.a, &bz, &DMatrix::zeros(nz, nz), h);
    let (phi_c, gamma_c) = (tc.columns(0, nc).into_owned(), tc.columns(nc, nz).into_owned());
    let mut t = DMatrix::zeros(n + nc, n + nc);
    t.view_mut((0, 0), (n, n)).copy_from(&(&phi_p + &gamma_p * &dz * m));
    t.view_mut((0, n), (n, nc)).copy_from(&(&gamma_p * &k.c));
    t.view_mut((n, 0), (nc, n)).copy_from(&(&gamma_c * m));
    t.view_mut((n, n), (nc, nc)).copy_from(&phi_c);
    if t.iter().any(|v| !v.is_finite()) {
        return Err("the sampled closed loop is not finite".into());
    }
    Ok(t)
}

/// The poles of the sampled closed loop mapped back to the s-plane, ln(lambda) / h, by decreasing
/// real part: a positive real part means the co-simulation at step h is unstable.
pub fn sampled_poles(plant: &StateSpace, controller: &Controller, h: f64) -> Result<Vec<C64>, String> {
    let t = sampled_closed_loop(plant, controller, h)?;
    let mut poles: Vec<C64> = eigenvalues(&t)?.into_iter().map(|z| z.ln() / h).collect();
    poles.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    Ok(poles)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_companion_matrix() {
        // (s + 1)(s^2 + 2 s + 5): roots -1, -1 +- 2j
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -5.0, -7.0, -3.0]);
        let p = eigenvalues(&a).unwrap();
        let expected = [C64::new(-1.0, -2.0), C64::new(-1.0, 0.0), C64::new(-1.0, 2.0)];
        for e in expected {
            assert!(p.iter().any(|q| (q - e).norm() < 1e-12), "{p:?}");
        }
    }
}
