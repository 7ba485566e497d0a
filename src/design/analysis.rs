//! Closed-loop analysis (DESIGNS.md, "Analysis"): poles of plant + controller, slowest pole,
//! the pole nearest +j w_wh with its damping ratio zeta = -Re p / |p| (w_wh given by the caller:
//! for the half car the front wheel's undamped transmission zero, sqrt(k_tf / m_wf)), controller
//! order, the margins of each loop broken at a plant input, and the sampled-data loop of a
//! co-simulation at step h.

use super::interconnect::closed_loop;
use super::linalg::{balancing_scales, eigenvalues};
use super::transfer::{evaluate, margins, Margins, C64};
use super::{Controller, DesignError};
use crate::lti::StateSpace;
use nalgebra::DMatrix;

/// Damping ratio of a pole: -Re / |p| (1 for a pole at the origin by convention here: 0/0 -> NaN
/// is avoided).
#[must_use]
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
    /// The closed-loop pole nearest +j w_wh (upper half-plane) and its damping ratio.
    pub near_wheel_hop: C64,
    pub near_wheel_hop_damping: f64,
    pub controller_order: usize,
    /// Margins with the loop broken at each plant input in turn, the other loops closed.
    pub input_margins: Vec<LoopMargins>,
}

impl ClosedLoopAnalysis {
    /// All poles in the open left half-plane.
    #[must_use]
    pub fn stable(&self) -> bool {
        self.slowest.re < 0.0
    }
}

/// The closed-loop pole nearest `target` in the upper half-plane (including the real axis).
#[must_use]
pub fn nearest_pole(poles: &[C64], target: C64) -> Option<C64> {
    poles.iter().filter(|p| p.im >= 0.0).min_by(|x, y| (**x - target).norm().total_cmp(&(**y - target).norm())).copied()
}

/// The loop gain seen at plant input `input` with the other loops closed, at s:
/// L(s) = -K_z(s) G_z(s) (u = K_z z with r = 0, z = G_z u), and for a 2-input plant
/// l_1 = L11 - L12 L21 / (1 + L22) (and symmetrically): the return ratio when u_1 is broken.
pub(crate) fn broken_loop_gain(plant: &StateSpace, controller: &Controller, input: usize, s: C64) -> Option<C64> {
    let nz = controller.measured();
    let k = &controller.system;
    let gz_sys = StateSpace::new(
        plant.a().clone(),
        plant.b().clone(),
        controller.measurement.clone(),
        DMatrix::zeros(nz, plant.inputs()),
    )
    .ok()?;
    let gz = evaluate(&gz_sys, s)?;
    let kz_sys = StateSpace::new(
        k.a().clone(),
        k.b().columns(0, nz).into_owned(),
        k.c().clone(),
        k.d().columns(0, nz).into_owned(),
    )
    .ok()?;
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
/// input matrix), the pole nearest +j `wheel_hop` (rad/s) reported. Margins are swept over
/// 1e-3 .. 1e6 rad/s.
///
/// # Errors
/// As [`analyze_poles`].
pub fn analyze(
    plant: &StateSpace,
    e: &DMatrix<f64>,
    controller: &Controller,
    wheel_hop: f64,
) -> Result<ClosedLoopAnalysis, DesignError> {
    let mut result = analyze_poles(plant, e, controller, wheel_hop)?;
    result.input_margins = (0..plant.inputs())
        .map(|input| LoopMargins {
            input,
            margins: margins(&|w| broken_loop_gain(plant, controller, input, C64::new(0.0, w)), 1e-3, 1e6, 200),
        })
        .collect();
    Ok(result)
}

/// As [`analyze`] without the margins (`input_margins` empty): what the FMUs report.
///
/// # Errors
/// [`DesignError::InvalidSpecification`] if the controller does not fit the plant, the loop has
/// no states or `wheel_hop` is not a frequency; the errors of [`eigenvalues`].
pub fn analyze_poles(
    plant: &StateSpace,
    e: &DMatrix<f64>,
    controller: &Controller,
    wheel_hop: f64,
) -> Result<ClosedLoopAnalysis, DesignError> {
    if !(wheel_hop.is_finite() && wheel_hop >= 0.0) {
        return Err(DesignError::invalid(format!("the wheel-hop frequency {wheel_hop} rad/s must be finite and >= 0")));
    }
    let system = closed_loop(plant, e, controller)?;
    let poles = eigenvalues(system.a())?;
    // the upper member of a conjugate pair
    let first = *poles.first().ok_or_else(|| DesignError::invalid("the closed loop has no states"))?;
    let slowest = if first.im < 0.0 { first.conj() } else { first };
    let near = nearest_pole(&poles, C64::new(0.0, wheel_hop))
        .ok_or_else(|| DesignError::numerical("no closed-loop pole in the upper half-plane"))?;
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
/// u_k = C_c x_c,k + D_z z_k, z_k = M x_k (references zero). Returns its transition matrix T in
/// the delta form (T - I) / h (Middleton and Goodwin, "Digital Control and Estimation: A Unified
/// Approach", 1990): with S = int_0^h e^(A s) ds, Phi = I + A S and Gamma = S B, so
///
/// ```text
/// (T - I) / h = [A_p S_p + S_p B_p D_z M,  S_p B_p C_c;  S_c B_z M,  A_c S_c] / h
/// ```
///
/// without the cancellation of Phi - I, which leaves only eps / (|A| h) of the slow modes' relative
/// accuracy at a small step.
///
/// # Errors
/// [`DesignError::InvalidSpecification`] if the controller does not fit the plant,
/// [`DesignError::NumericalFailure`] if the transition is not finite.
pub(crate) fn sampled_closed_loop_delta(
    plant: &StateSpace,
    controller: &Controller,
    h: f64,
) -> Result<DMatrix<f64>, DesignError> {
    use crate::lti::exosystem_transition;
    let n = plant.states();
    let nu = plant.inputs();
    let k = &controller.system;
    let nc = k.states();
    let nz = controller.measured();
    let m = &controller.measurement;
    if m.ncols() != n || k.outputs() != nu || k.inputs() < nz {
        return Err(DesignError::invalid("the controller does not fit the plant (dimensions)"));
    }
    // S = int_0^h e^(A s) ds: the Gamma of the input I (the columns after Phi), computed for the
    // balanced D^-1 A D (powers of two) and mapped back, S = D S~ D^-1: accurate entry by entry
    // for a controller with gains near 1e12.
    let integral = |a: &DMatrix<f64>| {
        let size = a.nrows();
        let d = balancing_scales(a);
        let balanced = DMatrix::from_fn(size, size, |i, j| a[(i, j)] * d[j] / d[i]);
        let s = exosystem_transition(&balanced, &DMatrix::identity(size, size), &DMatrix::zeros(size, size), h)
            .columns(size, size)
            .into_owned();
        DMatrix::from_fn(size, size, |i, j| s[(i, j)] * d[i] / d[j])
    };
    let sp = integral(plant.a());
    let sc = integral(k.a());
    let gamma_p = &sp * plant.b();
    let bz = k.b().columns(0, nz).into_owned();
    let dz = k.d().columns(0, nz).into_owned();
    let mut t = DMatrix::zeros(n + nc, n + nc);
    t.view_mut((0, 0), (n, n)).copy_from(&((plant.a() * &sp + &gamma_p * &dz * m) / h));
    t.view_mut((0, n), (n, nc)).copy_from(&(&gamma_p * k.c() / h));
    t.view_mut((n, 0), (nc, n)).copy_from(&(&sc * &bz * m / h));
    t.view_mut((n, n), (nc, nc)).copy_from(&(k.a() * &sc / h));
    if t.iter().any(|v| !v.is_finite()) {
        return Err(DesignError::numerical("the sampled closed loop is not finite"));
    }
    Ok(t)
}

/// The poles of the sampled closed loop mapped back to the s-plane, ln(lambda) / h with
/// lambda = 1 + h mu for the eigenvalues mu of the delta form ([`sampled_closed_loop_delta`]),
/// ln(1 + h mu) evaluated without cancellation; by decreasing real part: a positive real part
/// means the co-simulation at step h is unstable.
///
/// # Errors
/// As [`sampled_closed_loop_delta`] and [`eigenvalues`].
pub fn sampled_poles(plant: &StateSpace, controller: &Controller, h: f64) -> Result<Vec<C64>, DesignError> {
    let t = sampled_closed_loop_delta(plant, controller, h)?;
    let mut poles: Vec<C64> = eigenvalues(&t)?
        .into_iter()
        .map(|mu| {
            // ln(1 + z), z = h mu: ln|1 + z| = log1p(2 x + x^2 + y^2) / 2, arg(1 + z) = atan2(y, 1 + x)
            let (x, y) = (h * mu.re, h * mu.im);
            C64::new(0.5 * (2.0 * x + x * x + y * y).ln_1p(), y.atan2(1.0 + x)) / h
        })
        .collect();
    poles.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    Ok(poles)
}
