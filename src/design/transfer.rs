//! Frequency responses, SISO loop margins and the closed-loop interconnection.

use super::Controller;
use crate::lti::StateSpace;
use nalgebra::{Complex, DMatrix};

pub type C64 = Complex<f64>;

/// G(s) = C (s I - A)^-1 B + D at a complex s. `None` if s is (numerically) a pole.
pub fn evaluate(sys: &StateSpace, s: C64) -> Option<DMatrix<C64>> {
    let n = sys.states();
    let to_c = |m: &DMatrix<f64>| m.map(|v| C64::new(v, 0.0));
    let d = to_c(&sys.d);
    if n == 0 {
        return Some(d);
    }
    let mut si_a = to_c(&sys.a).map(|v| -v);
    for i in 0..n {
        si_a[(i, i)] += s;
    }
    let x = si_a.lu().solve(&to_c(&sys.b))?;
    let g = to_c(&sys.c) * x + d;
    g.iter().all(|v| v.re.is_finite() && v.im.is_finite()).then_some(g)
}

/// G(j w).
pub fn frequency_response(sys: &StateSpace, omega: f64) -> Option<DMatrix<C64>> {
    evaluate(sys, C64::new(0.0, omega))
}

/// One entry G_ij(s) (output i, input j).
pub fn entry(sys: &StateSpace, i: usize, j: usize, s: C64) -> Option<C64> {
    evaluate(sys, s).and_then(|g| g.get((i, j)).copied())
}

/// Stability margins of a SISO loop gain L(j w) (negative feedback, 1 + L = 0).
#[derive(Clone, Debug, PartialEq)]
pub struct Margins {
    /// Gain crossover |L| = 1 with the smallest |phase margin| (rad/s), if any in the range.
    pub crossover: Option<f64>,
    /// Phase margin at that crossover, degrees: 180 + arg L, wrapped to (-180, 180].
    pub phase_margin_deg: Option<f64>,
    /// Phase crossover (arg L = -180 deg) with the gain margin nearest 1 (rad/s), if any.
    pub phase_crossover: Option<f64>,
    /// Gain margin there: 1 / |L| (a factor, not dB).
    pub gain_margin: Option<f64>,
    /// Every gain crossover found: (w, phase margin in degrees), by increasing w.
    pub gain_crossovers: Vec<(f64, f64)>,
    /// Every phase crossover found: (w, gain margin 1 / |L|), by increasing w.
    pub phase_crossovers: Vec<(f64, f64)>,
}

/// Phase margin of L at a frequency, degrees, in (-180, 180].
pub fn phase_margin_at(l: C64) -> f64 {
    // 180 + arg L = arg(-L) wrapped
    let pm = (-l).arg().to_degrees();
    if pm <= -180.0 {
        pm + 360.0
    } else {
        pm
    }
}

/// A golden-section search for a minimum of `g` on [lo, hi], one step at a time: the caller owns
/// the loop and its stopping rule. The interior points are x1 < x2 with g1 = g(x1), g2 = g(x2).
pub(crate) struct GoldenSection<G: Fn(f64) -> f64> {
    g: G,
    pub lo: f64,
    pub hi: f64,
    pub x1: f64,
    pub x2: f64,
    pub g1: f64,
    pub g2: f64,
}

impl<G: Fn(f64) -> f64> GoldenSection<G> {
    pub fn new(g: G, lo: f64, hi: f64) -> Self {
        let ratio = Self::ratio();
        let (x1, x2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
        let (g1, g2) = (g(x1), g(x2));
        GoldenSection { g, lo, hi, x1, x2, g1, g2 }
    }

    fn ratio() -> f64 {
        0.5 * (5f64.sqrt() - 1.0)
    }

    /// Drops the end beyond the worse interior point and evaluates g at one new point.
    pub fn step(&mut self) {
        let ratio = Self::ratio();
        if self.g1 < self.g2 {
            self.hi = self.x2;
            self.x2 = self.x1;
            self.g2 = self.g1;
            self.x1 = self.hi - ratio * (self.hi - self.lo);
            self.g1 = (self.g)(self.x1);
        } else {
            self.lo = self.x1;
            self.x1 = self.x2;
            self.g1 = self.g2;
            self.x2 = self.lo + ratio * (self.hi - self.lo);
            self.g2 = (self.g)(self.x2);
        }
    }

    /// The better interior point and its value (x2 on a tie).
    pub fn best(&self) -> (f64, f64) {
        if self.g1 < self.g2 {
            (self.x1, self.g1)
        } else {
            (self.x2, self.g2)
        }
    }
}

/// Roots of a real function of the frequency on a grid: every sign change between neighbouring
/// grid points, and every pair of roots hidden between two grid points (a lightly damped mode can
/// cross and re-cross within one grid interval): around each interior grid point where f has a
/// local extremum towards zero, a golden-section search finds the extremum, and if f changes
/// sign there both roots are bracketed. Brackets are refined by bisection in log w to 1e-12.
fn roots(f: &dyn Fn(f64) -> Option<f64>, grid: &[f64]) -> Vec<f64> {
    let values: Vec<Option<f64>> = grid.iter().map(|w| f(*w).filter(|v| v.is_finite())).collect();
    let mut brackets: Vec<(f64, f64)> = Vec::new();
    for k in 0..grid.len().saturating_sub(1) {
        if let (Some(a), Some(b)) = (values[k], values[k + 1]) {
            if (a > 0.0) != (b > 0.0) {
                brackets.push((grid[k], grid[k + 1]));
            }
        }
    }
    for k in 1..grid.len().saturating_sub(1) {
        let (Some(a), Some(m), Some(b)) = (values[k - 1], values[k], values[k + 1]) else { continue };
        let sign = if m > 0.0 { 1.0 } else { -1.0 };
        let same = (a > 0.0) == (m > 0.0) && (b > 0.0) == (m > 0.0);
        if !(same && sign * m <= sign * a && sign * m <= sign * b) {
            continue;
        }
        // golden-section search of the minimum of sign * f over log w in [w_(k-1), w_(k+1)]
        let g = |x: f64| f(x.exp()).filter(|v| v.is_finite()).map(|v| sign * v).unwrap_or(f64::INFINITY);
        let mut search = GoldenSection::new(g, grid[k - 1].ln(), grid[k + 1].ln());
        for _ in 0..100 {
            if search.g1 < 0.0 || search.g2 < 0.0 || search.hi - search.lo < 1e-13 {
                break;
            }
            search.step();
        }
        let (turn, g_min) = search.best();
        if g_min < 0.0 {
            brackets.push((grid[k - 1], turn.exp()));
            brackets.push((turn.exp(), grid[k + 1]));
        }
    }
    let mut result: Vec<f64> = brackets
        .into_iter()
        .filter_map(|(mut a, mut b)| {
            let mut fa = f(a)?;
            for _ in 0..200 {
                let m = (a * b).sqrt();
                let fm = f(m)?;
                if (fm > 0.0) == (fa > 0.0) {
                    a = m;
                    fa = fm;
                } else {
                    b = m;
                }
                if b - a <= 1e-12 * b {
                    break;
                }
            }
            Some((a * b).sqrt())
        })
        .collect();
    result.sort_by(f64::total_cmp);
    result.dedup_by(|x, y| (*x - *y).abs() <= 1e-9 * y.abs());
    result
}

/// Margins of the SISO loop gain `l(w)` from a logarithmic sweep over [w_lo, w_hi] (points per
/// decade `density`), each crossing refined (see `roots`: crossings closer together than the grid
/// spacing are found too).
pub fn margins(l: &dyn Fn(f64) -> Option<C64>, w_lo: f64, w_hi: f64, density: usize) -> Margins {
    let decades = (w_hi / w_lo).log10();
    let count = ((decades * density as f64).ceil() as usize).max(2);
    let grid: Vec<f64> = (0..=count).map(|k| w_lo * 10f64.powf(decades * k as f64 / count as f64)).collect();
    let mut result = Margins {
        crossover: None,
        phase_margin_deg: None,
        phase_crossover: None,
        gain_margin: None,
        gain_crossovers: Vec::new(),
        phase_crossovers: Vec::new(),
    };
    for w in roots(&|w| l(w).map(|v| v.norm().ln()), &grid) {
        if let Some(lw) = l(w) {
            result.gain_crossovers.push((w, phase_margin_at(lw)));
        }
    }
    // Phase crossovers: Im L = 0 with Re L < 0. Sign changes of Im L through L = 0 (a zero of the
    // loop on the imaginary axis, as the front wheel's at 47.9 rad/s) are no crossovers: skipped
    // when |L| < 1e-9.
    for w in roots(&|w| l(w).map(|v| v.im), &grid) {
        if let Some(lw) = l(w) {
            if lw.re < 0.0 && lw.norm() > 1e-9 {
                result.phase_crossovers.push((w, 1.0 / lw.norm()));
            }
        }
    }
    if let Some(&(w, pm)) = result.gain_crossovers.iter().min_by(|a, b| a.1.abs().total_cmp(&b.1.abs())) {
        result.crossover = Some(w);
        result.phase_margin_deg = Some(pm);
    }
    if let Some(&(w, gm)) = result.phase_crossovers.iter().min_by(|a, b| a.1.ln().abs().total_cmp(&b.1.ln().abs())) {
        result.phase_crossover = Some(w);
        result.gain_margin = Some(gm);
    }
    result
}

/// The closed loop of a plant x' = A x + B u + E d and a controller u = K(s) [z; r], z = M x:
/// states [x; x_c], inputs [r; d], outputs [z; u]. The measurement is z = M x (the half car is
/// strictly proper, D = 0), so there is no algebraic loop; the plant's D is not used.
pub fn closed_loop(plant: &StateSpace, e: &DMatrix<f64>, controller: &Controller) -> Result<StateSpace, String> {
    let n = plant.states();
    let nu = plant.b.ncols();
    let nd = e.ncols();
    let k = &controller.system;
    let nc = k.states();
    let nz = controller.measured();
    let nr = k.b.ncols().checked_sub(nz).ok_or("the controller has fewer inputs than measured signals")?;
    if controller.measurement.ncols() != n || k.c.nrows() != nu || k.d.nrows() != nu || e.nrows() != n {
        return Err("the controller does not fit the plant (dimensions)".into());
    }
    let m = &controller.measurement;
    let (bz, br) = (k.b.columns(0, nz), k.b.columns(nz, nr));
    let (dz, dr) = (k.d.columns(0, nz), k.d.columns(nz, nr));
    // u = Cc xc + Dz M x + Dr r
    let mut a = DMatrix::zeros(n + nc, n + nc);
    a.view_mut((0, 0), (n, n)).copy_from(&(&plant.a + &plant.b * dz * m));
    a.view_mut((0, n), (n, nc)).copy_from(&(&plant.b * &k.c));
    a.view_mut((n, 0), (nc, n)).copy_from(&(bz * m));
    a.view_mut((n, n), (nc, nc)).copy_from(&k.a);
    let mut b = DMatrix::zeros(n + nc, nr + nd);
    b.view_mut((0, 0), (n, nr)).copy_from(&(&plant.b * dr));
    b.view_mut((0, nr), (n, nd)).copy_from(e);
    b.view_mut((n, 0), (nc, nr)).copy_from(&br);
    let mut c = DMatrix::zeros(nz + nu, n + nc);
    c.view_mut((0, 0), (nz, n)).copy_from(m);
    c.view_mut((nz, 0), (nu, n)).copy_from(&(dz * m));
    c.view_mut((nz, n), (nu, nc)).copy_from(&k.c);
    let mut d = DMatrix::zeros(nz + nu, nr + nd);
    d.view_mut((nz, 0), (nu, nr)).copy_from(&dr);
    Ok(StateSpace { a, b, c, d })
}

/// Block-diagonal (parallel, separate inputs and outputs) connection of two systems.
pub fn append(g1: &StateSpace, g2: &StateSpace) -> StateSpace {
    let block = |x: &DMatrix<f64>, y: &DMatrix<f64>| {
        let mut m = DMatrix::zeros(x.nrows() + y.nrows(), x.ncols() + y.ncols());
        m.view_mut((0, 0), x.shape()).copy_from(x);
        m.view_mut(x.shape(), y.shape()).copy_from(y);
        m
    };
    StateSpace { a: block(&g1.a, &g2.a), b: block(&g1.b, &g2.b), c: block(&g1.c, &g2.c), d: block(&g1.d, &g2.d) }
}

/// Series connection: y = g2(g1(u)) (g1's outputs feed g2's inputs). States [x1; x2].
pub fn series(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace, String> {
    if g1.c.nrows() != g2.b.ncols() {
        return Err("series: output count of the first system differs from input count of the second".into());
    }
    let (n1, n2) = (g1.states(), g2.states());
    let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
    a.view_mut((0, 0), (n1, n1)).copy_from(&g1.a);
    a.view_mut((n1, 0), (n2, n1)).copy_from(&(&g2.b * &g1.c));
    a.view_mut((n1, n1), (n2, n2)).copy_from(&g2.a);
    let mut b = DMatrix::zeros(n1 + n2, g1.b.ncols());
    b.view_mut((0, 0), (n1, g1.b.ncols())).copy_from(&g1.b);
    b.view_mut((n1, 0), (n2, g1.b.ncols())).copy_from(&(&g2.b * &g1.d));
    let mut c = DMatrix::zeros(g2.c.nrows(), n1 + n2);
    c.view_mut((0, 0), (g2.c.nrows(), n1)).copy_from(&(&g2.d * &g1.c));
    c.view_mut((0, n1), (g2.c.nrows(), n2)).copy_from(&g2.c);
    let d = &g2.d * &g1.d;
    Ok(StateSpace { a, b, c, d })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margins_of_a_known_loop() {
        // L = 2 / (s (s + 1)): |L| = 1 at w^4 + w^2 - 4 = 0, PM = 180 - 90 - atan(w)
        let l = |w: f64| {
            let s = C64::new(0.0, w);
            Some(C64::new(2.0, 0.0) / (s * (s + 1.0)))
        };
        let m = margins(&l, 1e-3, 1e3, 100);
        let wc = ((-1.0 + 17f64.sqrt()) / 2.0).sqrt();
        assert!((m.crossover.unwrap() - wc).abs() < 1e-9);
        assert!((m.phase_margin_deg.unwrap() - (90.0 - wc.atan().to_degrees())).abs() < 1e-7);
        assert!(m.gain_margin.is_none());
    }

    #[test]
    fn series_and_evaluate_agree() {
        let g1 = StateSpace {
            a: DMatrix::from_element(1, 1, -1.0),
            b: DMatrix::from_element(1, 1, 1.0),
            c: DMatrix::from_element(1, 1, 2.0),
            d: DMatrix::from_element(1, 1, 0.5),
        };
        let g2 = StateSpace {
            a: DMatrix::from_element(1, 1, -3.0),
            b: DMatrix::from_element(1, 1, 1.0),
            c: DMatrix::from_element(1, 1, 1.0),
            d: DMatrix::from_element(1, 1, 0.0),
        };
        let s = C64::new(0.3, 2.0);
        let g = series(&g1, &g2).unwrap();
        let expected = (C64::new(2.0, 0.0) / (s + 1.0) + 0.5) / (s + 3.0);
        assert!((entry(&g, 0, 0, s).unwrap() - expected).norm() < 1e-14);
    }
}
