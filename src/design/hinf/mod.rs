//! Mixed-sensitivity H-infinity synthesis (sections 3.1.2 and 3.2.4 of the paper; DESIGNS.md
//! sections 6 and 7), without any FMI in it.
//!
//! - [`plant`]: the generalized plant and the S/KS one (`augw`).
//! - [`riccati`]: the continuous algebraic Riccati equation from its Hamiltonian (symplectic
//!   balancing, matrix sign function, Newton refinement, residual and stability checks).
//! - [`norm`]: the H-infinity norm (Boyd-Balakrishnan Hamiltonian bisection).
//! - [`synthesis`]: the Glover-Doyle central controller at a gamma (normalization for the tiny
//!   control weight, every result checked) and the gamma bisection.
//! - [`reduction`]: residualization of a controller's fast modes.
//! - [`centralized`] and [`decentralized`]: the two designs of the paper.

// The checks are written `!(value < limit)` on purpose: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod norm;
pub mod plant;
mod reduction;
pub mod riccati;
pub mod synthesis;

use super::interconnect::{append, series};
use super::inverse_decoupling;
use super::linalg::eigenvalues;
use super::transfer::{evaluate, margins, Margins, C64};
use super::{count_f64, Controller, DesignError};
use crate::lti::StateSpace;
use nalgebra::DMatrix;
use plant::{augw, GeneralizedPlant};
use reduction::residualize_fast_modes;
use synthesis::{central_controller, gamma_bisection, GammaSearch, HinfController};

/// The largest order of a [`Weight`].
const MAX_ORDER: usize = 8;

/// A SISO weight w(s) = gain ((s + zero) / (s + pole))^order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weight {
    pub gain: f64,
    pub zero: f64,
    pub pole: f64,
    pub order: usize,
}

impl Weight {
    /// Skogestad's performance weight ((s / M^(1/n) + omega_B) / (s + omega_B A^(1/n)))^n:
    /// |w| -> 1/M at high frequency (|S| <= gamma M there), 1/A at s = 0, crossing 1 near
    /// omega_B. Eq. (10) is M = 15, A = 1e-4, omega_B = 4.643 rad/s, n = 3.
    ///
    /// # Errors
    /// [`DesignError::InvalidSpecification`] unless M, A, omega_B > 0 and 1 <= n <= 8.
    pub fn skogestad(m: f64, a: f64, omega_b: f64, n: usize) -> Result<Weight, DesignError> {
        if !(m.is_finite()
            && m > 0.0
            && a.is_finite()
            && a > 0.0
            && omega_b.is_finite()
            && omega_b > 0.0
            && (1..=MAX_ORDER).contains(&n))
        {
            return Err(DesignError::invalid(format!(
                "the weight needs M > 0, A > 0, omega_B > 0 and 1 <= n <= {MAX_ORDER} (M = {m}, A = {a}, omega_B = {omega_b}, n = {n})"
            )));
        }
        Ok(Weight::skogestad_unchecked(m, a, omega_b, n))
    }

    /// ((s / M^(1/n) + omega_B) / (s + omega_B A^(1/n)))^n = (1 / M) ((s + omega_B M^(1/n)) /
    /// (s + omega_B A^(1/n)))^n: gain 1 / M, zero omega_B M^(1/n), pole omega_B A^(1/n).
    fn skogestad_unchecked(m: f64, a: f64, omega_b: f64, n: usize) -> Weight {
        let order = count_f64(n);
        let (mn, an) = (m.powf(1.0 / order), a.powf(1.0 / order));
        Weight { gain: 1.0 / m, zero: omega_b * mn, pole: omega_b * an, order: n }
    }

    /// # Errors
    /// [`DesignError::InvalidSpecification`] unless gain, zero, pole > 0 and 1 <= order <= 8.
    pub fn validate(&self) -> Result<(), DesignError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if positive(self.gain) && positive(self.zero) && positive(self.pole) && (1..=MAX_ORDER).contains(&self.order) {
            Ok(())
        } else {
            Err(DesignError::invalid(format!(
                "the weight {self:?} needs gain, zero, pole > 0 and order 1..{MAX_ORDER}"
            )))
        }
    }

    /// w(s).
    #[must_use]
    pub fn evaluate(&self, s: C64) -> C64 {
        let f = (s + self.zero) / (s + self.pole);
        let mut v = C64::new(self.gain, 0.0);
        for _ in 0..self.order {
            v *= f;
        }
        v
    }

    /// A realization: `order` cascaded sections (s + z)/(s + p) = 1 + (z - p)/(s + p), times gain.
    #[must_use]
    pub(crate) fn realization(&self) -> StateSpace {
        let n = self.order;
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        let mut c = DMatrix::zeros(1, n);
        // section k: x_k' = -p x_k + in_k, out_k = (z - p) x_k + in_k, in_(k+1) = out_k
        for k in 0..n {
            a[(k, k)] = -self.pole;
            // in_k = u + sum_(j < k) (z - p) x_j
            for j in 0..k {
                a[(k, j)] = self.zero - self.pole;
            }
            b[(k, 0)] = 1.0;
            c[(0, k)] = self.gain * (self.zero - self.pole);
        }
        StateSpace::new_unchecked(a, b, c, DMatrix::from_element(1, 1, self.gain))
    }

    /// diag(w, ..., w) (`count` copies).
    #[must_use]
    pub fn diagonal(&self, count: usize) -> StateSpace {
        let w = self.realization();
        (0..count).fold(StateSpace::empty(), |out, _| append(&out, &w))
    }
}

/// A static weight k I (no states).
#[must_use]
pub fn static_weight(k: f64, count: usize) -> StateSpace {
    StateSpace::gain(DMatrix::identity(count, count) * k)
}

/// What both designs need to know about gamma.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GammaSpec {
    /// Relative tolerance of the bisection on gamma_opt.
    pub tolerance: f64,
    /// The controller is the central one at gamma = factor x gamma_opt (factor >= 1).
    pub factor: f64,
}

impl GammaSpec {
    /// # Errors
    /// [`DesignError::InvalidSpecification`] unless the tolerance is in (0, 0.1) and the factor
    /// in [1, 100].
    pub(crate) fn validate(&self) -> Result<(), DesignError> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 0.1) {
            return Err(DesignError::invalid(format!("gamma_tolerance = {} must be in (0, 0.1)", self.tolerance)));
        }
        if !(self.factor.is_finite() && self.factor >= 1.0 && self.factor <= 100.0) {
            return Err(DesignError::invalid(format!("gamma_factor = {} must be in [1, 100]", self.factor)));
        }
        Ok(())
    }
}

/// Synthesis at gamma = factor x gamma_opt (the bisection's controller if factor = 1).
fn synthesize(plant: &GeneralizedPlant, spec: GammaSpec) -> Result<(GammaSearch, HinfController), DesignError> {
    spec.validate()?;
    let search = gamma_bisection(plant, spec.tolerance)?;
    // exactly 1: the bisection's own controller (any other factor is a new synthesis)
    #[allow(clippy::float_cmp)]
    let design = if spec.factor == 1.0 {
        search.controller.clone()
    } else {
        central_controller(plant, spec.factor * search.gamma_opt)
            .map_err(|e| e.context(format!("the synthesis at {} x gamma_opt failed", spec.factor)))?
    };
    Ok((search, design))
}

// ------------------------------------------------------------------------------------------------
// Centralized (section 3.1.2)
// ------------------------------------------------------------------------------------------------

/// The centralized S/KS design: Ws = diag(w, w), Wu = wu I.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CentralizedSpec {
    pub weight: Weight,
    pub wu: f64,
    pub gamma: GammaSpec,
}

#[derive(Clone, Debug)]
pub struct CentralizedHinf {
    /// u = K e (e = r - y), order = plant order + 2 x weight order.
    pub k: StateSpace,
    pub controller: Controller,
    pub search: GammaSearch,
    pub design: HinfController,
}

fn check_wu(wu: f64) -> Result<(), DesignError> {
    if wu.is_finite() && wu > 0.0 {
        Ok(())
    } else {
        Err(DesignError::invalid(format!("Wu = {wu} must be > 0")))
    }
}

/// The centralized design: the central controller of augw(G, diag(w, w), wu I) at
/// gamma = factor x gamma_opt.
///
/// # Errors
/// [`DesignError::InvalidSpecification`] for a weight, Wu or gamma specification out of range;
/// the errors of the gamma bisection and of the synthesis at the chosen gamma.
pub fn centralized(plant: &StateSpace, spec: CentralizedSpec) -> Result<CentralizedHinf, DesignError> {
    spec.weight.validate()?;
    check_wu(spec.wu)?;
    let (ny, nu) = (plant.outputs(), plant.inputs());
    let p = augw(plant, &spec.weight.diagonal(ny), &static_weight(spec.wu, nu))?;
    let (search, design) = synthesize(&p, spec.gamma)?;
    let k = design.k.clone();
    let controller = Controller::from_error_feedback(k.clone(), plant.c());
    Ok(CentralizedHinf { k, controller, search, design })
}

// ------------------------------------------------------------------------------------------------
// Decentralized (section 3.2.4)
// ------------------------------------------------------------------------------------------------

/// The decentralized design: the inverse decoupler of PI method 1, Dec(s) = G(s)^-1 p^2/(s + p)^2
/// (so that G Dec = diag(g), g = p^2/(s + p)^2 exactly), one SISO S/KS design on g per loop
/// with weight w and Wu, and the SISO controller's modes faster than `reduction_cutoff`
/// residualized. K(s) = Dec(s) diag(k_red(s), k_red(s)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecentralizedSpec {
    pub p: f64,
    pub weight: Weight,
    pub wu: f64,
    pub gamma: GammaSpec,
    pub reduction_cutoff: f64,
}

/// The loop change the reduction causes at one frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopChange {
    pub omega: f64,
    /// |L_red / L_full - 1| and the phase difference (degrees) of L = g k.
    pub relative_change: f64,
    pub phase_change_deg: f64,
}

#[derive(Clone, Debug)]
pub struct DecentralizedHinf {
    /// u = K e, K = Dec diag(k_red, k_red).
    pub k: StateSpace,
    pub controller: Controller,
    /// The SISO plant g = p^2/(s + p)^2.
    pub siso_plant: StateSpace,
    pub search: GammaSearch,
    pub design: HinfController,
    /// The SISO controller as synthesized and after the residualization.
    pub siso_full: StateSpace,
    pub siso_reduced: StateSpace,
    /// The discarded poles.
    pub discarded: Vec<C64>,
    /// The decoupler Dec(s) (from v to u).
    pub decoupler: StateSpace,
    /// Margins of the SISO loop g k_red (the MIMO loop broken at either channel of v is exactly it).
    pub margins: Margins,
    pub loop_changes: Vec<LoopChange>,
}

/// The decoupler G^-1 p^2/(s + p)^2 from v to u (8 states: the two filters and the 4 zero
/// dynamics), taken from the PI method 1 design (whose integrator states are removed).
fn decoupler(plant: &StateSpace, p: f64) -> Result<StateSpace, DesignError> {
    let pi = inverse_decoupling::design(plant, p, 1.0)?;
    let ny = plant.outputs();
    let k = &pi.system;
    let n = k.states();
    let m = n.checked_sub(ny).ok_or_else(|| DesignError::numerical("the inverse has too few states"))?;
    // PI method 1 state order [q (ny), v_f, v_f', eta]; q' = k_i e, v = q feeds the filters.
    StateSpace::new(
        k.a().view((ny, ny), (m, m)).into_owned(),
        k.a().view((ny, 0), (m, ny)).into_owned(),
        k.c().columns(ny, m).into_owned(),
        k.c().columns(0, ny).into_owned(),
    )
}

/// g = p^2/(s + p)^2.
fn filter_plant(p: f64) -> StateSpace {
    StateSpace::new_unchecked(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -p * p, -2.0 * p]),
        DMatrix::from_row_slice(2, 1, &[0.0, p * p]),
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DMatrix::zeros(1, 1),
    )
}

/// The decentralized design of the struct docs of [`DecentralizedSpec`].
///
/// # Errors
/// [`DesignError::InvalidSpecification`] for a knob out of range and the errors of the decoupler;
/// [`DesignError::Infeasible`] if the reduced SISO controller does not stabilize its loop; the
/// errors of the gamma bisection, the synthesis and the reduction.
pub fn decentralized(plant: &StateSpace, spec: DecentralizedSpec) -> Result<DecentralizedHinf, DesignError> {
    spec.weight.validate()?;
    check_wu(spec.wu)?;
    if !(spec.p.is_finite() && spec.p > 0.0) {
        return Err(DesignError::invalid(format!("p = {} must be > 0", spec.p)));
    }
    if !(spec.reduction_cutoff.is_finite() && spec.reduction_cutoff > 0.0) {
        return Err(DesignError::invalid(format!("reduction_cutoff = {} must be > 0", spec.reduction_cutoff)));
    }
    let g = filter_plant(spec.p);
    let gp = augw(&g, &spec.weight.realization(), &static_weight(spec.wu, 1))?;
    let (search, design) = synthesize(&gp, spec.gamma)?;
    let siso_full = design.k.clone();
    let (siso_reduced, discarded) = residualize_fast_modes(&siso_full, spec.reduction_cutoff)?;
    // The reduced loop must still be stable: check the SISO closed loop (plant g).
    let cl = gp.close(&siso_reduced)?;
    let abscissa = eigenvalues(cl.a())?.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    if !(abscissa < 0.0) {
        return Err(DesignError::infeasible(format!(
            "the reduced SISO controller does not stabilize its loop (abscissa {abscissa:.3e})"
        )));
    }
    let loop_at = |k: &StateSpace, w: f64| -> Option<C64> {
        let s = C64::new(0.0, w);
        Some(evaluate(&g, s)?[(0, 0)] * evaluate(k, s)?[(0, 0)])
    };
    let m = margins(&|w| loop_at(&siso_reduced, w), 1e-3, 1e8, 200);
    let mut freqs = vec![1.0, 10.0, 100.0, 1e3, 1e4, 1e5];
    if let Some(wc) = m.crossover {
        freqs.push(wc);
        freqs.sort_by(f64::total_cmp);
    }
    let loop_changes = freqs
        .iter()
        .filter_map(|&w| {
            let (full, red) = (loop_at(&siso_full, w)?, loop_at(&siso_reduced, w)?);
            let ratio = red / full;
            Some(LoopChange {
                omega: w,
                relative_change: (ratio - 1.0).norm(),
                phase_change_deg: ratio.arg().to_degrees(),
            })
        })
        .collect();
    let dec = decoupler(plant, spec.p)?;
    let diag = (0..plant.outputs()).fold(StateSpace::empty(), |out, _| append(&out, &siso_reduced));
    let k = series(&diag, &dec)?;
    let controller = Controller::from_error_feedback(k.clone(), plant.c());
    Ok(DecentralizedHinf {
        k,
        controller,
        siso_plant: g,
        search,
        design,
        siso_full,
        siso_reduced,
        discarded,
        decoupler: dec,
        margins: m,
        loop_changes,
    })
}
