//! The exact continuous-time response of an LTI system x' = A x + E d to the road bump of eq. (1)
//! (no sampling, no integration error): on each interval where the wheels' road formulas hold,
//! the bump is the output of the exosystem w = [1, cos θ_f, sin θ_f, cos θ_r, sin θ_r],
//! θ_i = w_i (t - t_i), w' = S w, d_i = H/2 (1 - cos θ_i) on the bump and 0 off it, so
//!
//! ```text
//! [x; w](t + tau) = expm([[A, G], [0, S]] tau) [x; w](t)      (crate::lti::exosystem_transition)
//! ```
//!
//! with G the columns of E that the interval's formula switches on. The intervals are split at the
//! four breakpoints (the wheels getting on and off the bump).

use super::linalg::balancing_scales;
use super::DesignError;
use crate::halfcar::road::RoadBump;
use crate::lti::{apply_transition_into, exosystem_transition};
use nalgebra::DMatrix;

/// The sampled states of a bump response.
#[derive(Clone, Debug, PartialEq)]
pub struct BumpResponse {
    /// t_k = k h, k = 0 .. end / h.
    pub time: Vec<f64>,
    /// x(t_k), one row per sample.
    pub states: Vec<Vec<f64>>,
}

impl BumpResponse {
    /// row x(t_k) for every k.
    #[must_use]
    pub fn output(&self, row: &[f64]) -> Vec<f64> {
        self.states.iter().map(|x| x.iter().zip(row).map(|(a, b)| a * b).sum()).collect()
    }
}

/// Which wheels are on the bump over an interval (its midpoint `t`).
fn mode(bump: &RoadBump, t: f64) -> (bool, bool) {
    (bump.front.is_on_bump(t), bump.rear.is_on_bump(t))
}

/// G of the interval: d_i = H/2 (w_0 - w_cos,i) on the wheels that are on the bump.
fn exo_input(e: &DMatrix<f64>, bump: &RoadBump, (front, rear): (bool, bool)) -> DMatrix<f64> {
    let mut g = DMatrix::zeros(e.nrows(), 5);
    for (on, column, cos, height) in [(front, 0, 1, bump.front.height), (rear, 1, 3, bump.rear.height)] {
        if on {
            let half = 0.5 * height;
            for i in 0..e.nrows() {
                g[(i, 0)] += half * e[(i, column)];
                g[(i, cos)] -= half * e[(i, column)];
            }
        }
    }
    g
}

/// The exosystem's state at `t`.
fn exo_state(bump: &RoadBump, t: f64) -> [f64; 5] {
    let (cf, sf) = bump.front.phase(t);
    let (cr, sr) = bump.rear.phase(t);
    [1.0, cf, sf, cr, sr]
}

/// The exact response from rest of x' = A x + E d (E: n x 2, the road under the front and the rear
/// tyre) to the bump (module docs), advanced step by step. The propagation runs in the coordinates
/// x = D x~ of A's balancing scales D (powers of two, exact): the transitions of a closed loop with
/// gains near 1e12 are accurate entry by entry only there.
pub struct BumpPropagator<'a> {
    a: DMatrix<f64>,
    e: DMatrix<f64>,
    scales: Vec<f64>,
    s: DMatrix<f64>,
    bump: &'a RoadBump,
    /// The transitions of the caller's regular step, per mode and step length.
    regular: Vec<((bool, bool), u64, DMatrix<f64>)>,
    time: f64,
    x: Vec<f64>,
    next: Vec<f64>,
}

impl<'a> BumpPropagator<'a> {
    /// At rest at t = 0.
    ///
    /// # Errors
    /// [`DesignError::InvalidSpecification`] for shapes that do not fit.
    pub fn new(a: &DMatrix<f64>, e: &DMatrix<f64>, bump: &'a RoadBump) -> Result<Self, DesignError> {
        let n = a.nrows();
        if a.ncols() != n || e.nrows() != n || e.ncols() != 2 {
            return Err(DesignError::invalid("the bump response needs A n x n and E n x 2"));
        }
        let mut s = DMatrix::zeros(5, 5);
        for (cos, omega) in [(1, bump.front.angular_frequency), (3, bump.rear.angular_frequency)] {
            s[(cos, cos + 1)] = -omega;
            s[(cos + 1, cos)] = omega;
        }
        let scales = balancing_scales(a);
        Ok(BumpPropagator {
            a: DMatrix::from_fn(n, n, |i, j| a[(i, j)] * scales[j] / scales[i]),
            e: DMatrix::from_fn(n, 2, |i, j| e[(i, j)] / scales[i]),
            scales,
            s,
            bump,
            regular: Vec::new(),
            time: 0.0,
            x: vec![0.0; n],
            next: vec![0.0; n],
        })
    }

    /// Advances from the current time to `to`. Where no wheel gets on or off the bump in between,
    /// that is one transition of length `step` (the caller's regular step, its transition computed
    /// once per mode: `to` must then be the current time plus `step`); otherwise one transition per
    /// piece between the breakpoints, of the piece's own length.
    pub fn advance(&mut self, to: f64, step: f64) {
        let (cuts, count) = self.bump.cuts(self.time, to);
        for pair in cuts[..count].windows(2) {
            let (ta, tb) = (pair[0], pair[1]);
            let m = mode(self.bump, 0.5 * (ta + tb));
            let w = exo_state(self.bump, ta);
            if count == 2 {
                let key = step.to_bits();
                let index = match self.regular.iter().position(|(mk, hk, _)| *mk == m && *hk == key) {
                    Some(i) => i,
                    None => {
                        let g = exo_input(&self.e, self.bump, m);
                        self.regular.push((m, key, exosystem_transition(&self.a, &g, &self.s, step)));
                        self.regular.len() - 1
                    }
                };
                apply_transition_into(&self.regular[index].2, &self.x, &w, &mut self.next);
            } else {
                let g = exo_input(&self.e, self.bump, m);
                let t = exosystem_transition(&self.a, &g, &self.s, tb - ta);
                apply_transition_into(&t, &self.x, &w, &mut self.next);
            }
            std::mem::swap(&mut self.x, &mut self.next);
        }
        self.time = to;
    }

    /// x at the current time.
    pub fn state(&self) -> impl Iterator<Item = f64> + '_ {
        self.x.iter().zip(&self.scales).map(|(v, d)| v * d)
    }

    /// Whether every state is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.x.iter().all(|v| v.is_finite())
    }
}

/// The response from rest of x' = A x + E d (E: n x 2, the road under the front and the rear
/// tyre), sampled every `h` up to `end` ([`BumpPropagator`]).
///
/// # Errors
/// [`DesignError::InvalidSpecification`] for shapes that do not fit, a step or end that is not
/// positive and finite, more than 1e7 samples, or a bump frequency that is not finite;
/// [`DesignError::NumericalFailure`] if the response is not finite.
pub fn bump_response(
    a: &DMatrix<f64>,
    e: &DMatrix<f64>,
    bump: &RoadBump,
    end: f64,
    h: f64,
) -> Result<BumpResponse, DesignError> {
    if !(h.is_finite() && h > 0.0 && end.is_finite() && end > 0.0 && end / h <= 1e7) {
        return Err(DesignError::invalid(format!(
            "bump_response: step {h} and end {end} must be positive, at most 1e7 steps"
        )));
    }
    if !(bump.front.angular_frequency.is_finite() && bump.rear.angular_frequency.is_finite()) {
        return Err(DesignError::invalid("bump_response: the bump's frequency is not finite"));
    }
    let mut propagator = BumpPropagator::new(a, e, bump)?;
    let steps = super::ceil_count(end / h - 1e-9);
    let mut time = Vec::with_capacity(steps + 1);
    let mut states = Vec::with_capacity(steps + 1);
    time.push(0.0);
    states.push(propagator.state().collect());
    for k in 0..steps {
        let to = super::count_f64(k + 1) * h;
        propagator.advance(to, h);
        if !propagator.is_finite() {
            return Err(DesignError::numerical(format!("the bump response is not finite at t = {to}")));
        }
        time.push(to);
        states.push(propagator.state().collect());
    }
    Ok(BumpResponse { time, states })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x' = -x + d1: the response to the cosine bump is known in closed form,
    /// x(t) = H/2 [(1 - e^-t') - (cos w t' + w sin w t' - e^-t') / (1 + w^2)] on the bump, t' = t - t_f.
    #[test]
    fn first_order_lag_matches_its_closed_form() {
        let a = DMatrix::from_element(1, 1, -1.0);
        let e = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let bump = RoadBump::new(0.1, 0.5, 5.0, 0.0123, 1.0, true);
        let r = bump_response(&a, &e, &bump, 0.1, 1e-3).unwrap();
        let w = bump.front.angular_frequency;
        for (t, x) in r.time.iter().zip(&r.states) {
            let tp = t - 0.0123;
            let exact = if tp <= 0.0 {
                0.0
            } else {
                let tp = tp.min(0.1);
                0.05 * ((1.0 - (-tp).exp()) - ((w * tp).cos() + w * (w * tp).sin() - (-tp).exp()) / (1.0 + w * w))
            };
            if *t <= bump.front.end() {
                assert!((x[0] - exact).abs() < 1e-14, "t = {t}: {} vs {exact}", x[0]);
            }
        }
    }
}
