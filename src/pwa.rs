//! Exact stepping of piecewise-affine systems driven by a linear exosystem.
//!
//! In each mode `m` the system is affine, its inputs come from a known exosystem, and each
//! switching surface is linear:
//!
//! ```text
//! x' = A_m x + G_m w,   w' = S w,   z = [x; w],   z' = F_m z,   F_m = [[A_m, G_m], [0, S]]
//! g_j = h_j z                        (surface j: g_j = 0; bit j of the mode is set where g_j > 0)
//! ```
//!
//! so between switching instants a segment is the exact step of [`crate::lti`]:
//! `x(t + tau) = [Phi | Gamma](tau) z(t)`, cached per (mode, exosystem phase, tau).
//!
//! **Switching instants.** On an interval [a, a + tau] with p = sigma g_j (sigma = +1 where
//! bit j is set, -1 where it is not, so p >= 0 on the current side) the exact trajectory gives p
//! and p' = sigma h_j F z at both ends, and a bound K_j of the rows h_j F^2 e^{F s} over the
//! step bounds p'' (entrywise: |e^{F d}| <= e^{|F| d}, so splitting [0, tau] into pieces of
//! length d, ||F|| d <= 1/2, and taking the entrywise maximum over the pieces' starts s_i = i d):
//!
//! ```text
//! K_j = max_i |h_j F^2 e^{F s_i}| e^{|F| d}        (cached per mode, valid for any tau' <= tau)
//! |p''(s)| = |h_j F^2 e^{F s} z(a)| <= K_j |z(a)| = M_j      (0 <= s <= tau)
//! p(s) >= max(p(a) + p'(a) s - M_j s^2/2,  p(b) - p'(b) (tau - s) - M_j (tau - s)^2/2)
//! ```
//!
//! (Where ||F|| tau <= 2 the direct series of e^{|F| tau} is used too, and the smaller bound
//! kept.) Unlike |h_j F^2| e^{|F| tau}, K_j does not grow with the stiffness of decaying modes,
//! so a step far from every surface is certified at once. Every step first tests
//! p(a) > tau K1_j |z(a)| for every surface (K1_j, the K_j of the rows h_j F, bounds |p'| over the
//! step), then the whole step with M_j = K_j |z(a)| (the weaker p(a) - |p'(a)| tau - M_j tau^2/2
//! >= 0 first), and searches only where both fail.
//!
//! **Stiff modes.** K_j |z| adds the terms of h_j F^2 z in absolute value: where they cancel (a
//! badly scaled or non-normal mode, a controller's fast decoupler) M_j is orders of magnitude
//! above |p''|. In the search a second bound, also valid, is kept where smaller: Taylor from both
//! ends, with p'' and p''' exact at a and b (the rows h_j F^2, h_j F^3) and K4_j the K_j of h_j F^4:
//!
//! ```text
//! |p''(s)| <= max over e in {a, b} of (|p''(e)| + |p'''(e)| w/2)  +  K4_j |z(a)| w^2/8
//! ```
//!
//! (each expansion grows away from its end, so the smaller of the two is at most its value at
//! w/2): the cancelled terms enter only through w^2, which bisection shrinks.
//!
//! An interval on which that lower bound stays >= 0 is certified free of crossings of surface j.
//! An interval that is neither certified nor ends on the other side is bisected (the halves'
//! transitions are cached; below ||F|| tau = 1/2 the exponential series is summed directly). An
//! interval at whose end surface j is on the other side, on which p' cannot vanish
//! (|p'(a)| + |p'(b)| > M_j tau, same signs) and on which every other surface is certified, holds
//! exactly one crossing: safeguarded Newton iterations on the exact trajectory refine it to a
//! bracket no wider than `time_tolerance`, and the switch happens at the bracket's far end (just
//! after the crossing), from which the exact step restarts in the new mode.
//!
//! Guarantee (up to the rounding of g in floating point, and of the exact p'', p''', covered by a
//! relative margin of K |z(a)|): no crossing inside a step is missed, single or double, except a
//! pair closer together than `time_tolerance` (an excursion beyond the surface of at most
//! M_j tol^2 / 8). Every bound is an upper bound of |p''| over the interval it is used on;
//! they differ only in how many intervals the search examines.
//!
//! **The mode at a point** is the sign pattern: bit j is set where g_j > 0; where g_j = 0
//! exactly, where its derivative (in the current mode) is > 0; where both vanish the bit keeps its
//! value. The mode is re-derived this way at the start of every step (inputs may jump at a
//! communication point) and after every switch. A surface that the dynamics of both sides push
//! the state into (chattering, sliding) produces switch after switch: more than `max_switches` in
//! one step is an error, never a hang.

use crate::lti::{all_finite, apply_columns, apply_transition, expm, try_exosystem_transition};
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

/// The sign pattern of the switching surfaces: bit j set where g_j > 0.
pub type Mode = u64;

/// The most surfaces a system may have (the bits of a [`Mode`]).
pub const MAX_SURFACES: usize = 64;

/// Sub-intervals one search for a switching instant may examine before it gives up. A stiff
/// system's curvature bound certifies only short intervals near a surface (a controller with fast
/// decoupler poles: M ~ 4e15 N/s^2 against an indicator of 10 N, intervals of about 0.1 µs), so an
/// approach to a surface over a 0.5 ms step may need thousands of them; the budget bounds the
/// worst case at about a second.
const MAX_SEARCH_INTERVALS: usize = 1 << 16;
/// ||F||_inf tau up to which the exponential series is summed directly (its terms grow at most
/// e^2-fold before they decay, so its rounding stays within a few ulps).
const SERIES_REACH: f64 = 2.0;
/// Series pieces chained before an off-grid point is reached by a fresh matrix exponential
/// instead (8 pieces cost less than one exponential of the augmented matrix).
const CHAINED_SERIES: f64 = 8.0;
/// Newton/bisection iterations refining one crossing.
const MAX_REFINEMENTS: usize = 200;
/// Relative margin on the bound computed through matrix exponentials (their rounding).
const BOUND_MARGIN: f64 = 1e-9;
/// Most pieces the curvature bound K splits a step into (beyond, the pieces get longer and the
/// bound looser, never wrong).
const MAX_BOUND_PIECES: f64 = 4096.0;
/// Rounding allowed for the exact p'', p''' of the Taylor bound, relative to K |z(a)| (the sum of
/// the absolute terms of p'': n ulps of it and more).
const PRODUCT_ROUNDING: f64 = 1e-12;

/// One mode's dynamics: x' = a x + g w, w' = s w.
#[derive(Clone, Debug, PartialEq)]
pub struct AffineDynamics {
    pub a: DMatrix<f64>,
    pub g: DMatrix<f64>,
    pub s: DMatrix<f64>,
}

/// A piecewise-affine system: its modes' dynamics and its switching surfaces.
///
/// `phase` is the exosystem's phase (how the inputs are generated, e.g. which wheels are on a
/// bump); dynamics and surfaces may depend on it, and it is constant between the breakpoints the
/// [`Exosystem`] reports.
pub trait PiecewiseAffine {
    fn state_count(&self) -> usize;
    fn exo_count(&self) -> usize;
    /// At most [`MAX_SURFACES`].
    fn surface_count(&self) -> usize;
    fn surface_name(&self, surface: usize) -> String;
    /// A_m, G_m and S of `mode` in `phase`.
    fn dynamics(&self, mode: Mode, phase: u64) -> AffineDynamics;
    /// The rows h_j (surfaces x (states + exo)): g_j = h_j [x; w].
    fn indicator_rows(&self, phase: u64) -> DMatrix<f64>;
}

/// The inputs over one step: the exosystem's exact value, its phase and where the phase changes.
pub trait Exosystem {
    /// w at `time` into `out` (closed form: the stepping resets w from it at every segment and
    /// switch).
    fn value(&self, time: f64, out: &mut [f64]);
    /// The phase on (from, to), an interval between two breakpoints.
    fn phase(&self, from: f64, to: f64) -> u64;
    /// Appends the breakpoints strictly inside (from, to) to `out`, sorted.
    fn breakpoints(&self, from: f64, to: f64, out: &mut Vec<f64>);
}

/// w at `time` as a vector.
fn value_of<E: Exosystem + ?Sized>(exo: &E, time: f64, m: usize) -> DVector<f64> {
    let mut w = DVector::zeros(m);
    exo.value(time, w.as_mut_slice());
    w
}

/// The rows of a matrix by their non-zero entries: `out = M z` at the cost of those entries.
#[derive(Clone, Debug, PartialEq)]
pub struct SparseRows {
    /// Row r is entries `ends[r - 1]..ends[r]` (from 0 for r = 0) of `index` and `values`, in
    /// column order.
    ends: Vec<usize>,
    index: Vec<usize>,
    values: Vec<f64>,
    columns: usize,
}

impl SparseRows {
    pub fn new(m: &DMatrix<f64>) -> SparseRows {
        let (mut ends, mut index, mut values) = (Vec::new(), Vec::new(), Vec::new());
        for row in m.row_iter() {
            for (j, v) in row.iter().enumerate().filter(|(_, v)| **v != 0.0) {
                index.push(j);
                values.push(*v);
            }
            ends.push(index.len());
        }
        SparseRows { ends, index, values, columns: m.ncols() }
    }

    pub fn rows(&self) -> usize {
        self.ends.len()
    }

    /// The terms of entries `from..to` summed in column order (the dense product's sums less its
    /// zero terms); an index beyond `z` counts as a zero.
    #[inline(always)]
    fn sum(&self, from: usize, to: usize, z: &[f64]) -> f64 {
        let (Some(index), Some(values)) = (self.index.get(from..to), self.values.get(from..to)) else { return 0.0 };
        let mut sum = 0.0;
        for (j, v) in index.iter().zip(values) {
            sum += v * z.get(*j).copied().unwrap_or(0.0);
        }
        sum
    }

    /// Row `r` times z (`z` has the matrix's number of columns).
    #[inline]
    pub fn row_dot(&self, r: usize, z: &[f64]) -> f64 {
        let from = if r == 0 { 0 } else { self.ends[r - 1] };
        self.sum(from, self.ends[r], z)
    }

    /// `out = M z` (the first `out.len()` rows).
    #[inline]
    pub fn apply(&self, z: &[f64], out: &mut [f64]) {
        debug_assert_eq!(z.len(), self.columns);
        let mut from = 0;
        for (slot, to) in out.iter_mut().zip(&self.ends) {
            *slot = self.sum(from, *to, z);
            from = *to;
        }
    }
}

/// Limits of the search for switching instants.
#[derive(Clone, Debug, PartialEq)]
pub struct PwaSettings {
    /// The most switching instants inside one step; more is an error (chattering).
    pub max_switches: usize,
    /// Width, in s, of the bracket a switching instant is refined to.
    pub time_tolerance: f64,
}

impl Default for PwaSettings {
    fn default() -> Self {
        PwaSettings { max_switches: 32, time_tolerance: 1e-12 }
    }
}

impl PwaSettings {
    pub fn validate(&self) -> Result<(), String> {
        if self.max_switches == 0 {
            return Err("max_switches = 0 is out of range: it must be >= 1".into());
        }
        let tol = self.time_tolerance;
        if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
            return Err(format!("time_tolerance = {tol} s is out of range: it must be > 0 and < 1 s"));
        }
        Ok(())
    }
}

/// A change of mode: surface `surface` crossed at `time`; `entered` is the new bit (g > 0 side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    pub time: f64,
    pub surface: usize,
    pub entered: bool,
}

/// What the search needs of one (mode, phase).
#[derive(Debug)]
struct ModeData {
    dynamics: AffineDynamics,
    /// F = [[A, G], [0, S]].
    f: DMatrix<f64>,
    h: DMatrix<f64>,
    /// [h; h F]: the indicators and their derivatives in one product.
    hd: DMatrix<f64>,
    /// `hd` by its non-zero entries.
    sides: SparseRows,
    /// [A | G]: dx/dt = [A | G] [x; w].
    rhs: DMatrix<f64>,
    /// h F.
    hf: DMatrix<f64>,
    /// h F^2.
    hf2: DMatrix<f64>,
    /// [h F^2; h F^3]: p'' and p''' of every surface in one product.
    hf23: DMatrix<f64>,
    /// h F^4.
    hf4: DMatrix<f64>,
    /// |h F^2|, entrywise.
    hf2_abs: DMatrix<f64>,
    /// |F|, entrywise.
    f_abs: DMatrix<f64>,
    /// ||F||_inf.
    f_norm: f64,
}

/// The exact step over one length: [Phi | Gamma].
#[derive(Debug)]
struct Transition {
    top: DMatrix<f64>,
}

/// The curvature bound K of a (mode, phase) (module docs), valid over any length up to `tau`.
#[derive(Debug)]
struct CurvatureBound {
    tau: f64,
    rows: DMatrix<f64>,
    /// K_4 = max_i |h F^4 e^{F s_i}| e^{|F| d}: |p''''| <= K_4 |z(a)| (module docs, "Stiff modes").
    rows4: DMatrix<f64>,
    /// K_1 = max_i |h F e^{F s_i}| e^{|F| d}: |p'| <= K_1 |z(a)|.
    rows1: DMatrix<f64>,
}

/// A small cache with round-robin eviction; the last entry found is tried first.
#[derive(Clone, Debug)]
struct Cache<K, V> {
    entries: Vec<(K, V)>,
    next: usize,
    capacity: usize,
    last: usize,
}

impl<K: PartialEq + Copy, V: Clone> Cache<K, V> {
    fn new(capacity: usize) -> Self {
        Cache { entries: Vec::new(), next: 0, capacity, last: 0 }
    }

    fn find(&self, key: K) -> Option<usize> {
        match self.entries.get(self.last) {
            Some((k, _)) if *k == key => Some(self.last),
            _ => self.entries.iter().position(|(k, _)| *k == key),
        }
    }

    fn get(&mut self, key: K) -> Option<V> {
        let index = self.find(key)?;
        self.last = index;
        Some(self.entries[index].1.clone())
    }

    /// The value of `key` without a clone (for `&self` callers).
    fn peek(&self, key: K) -> Option<&V> {
        self.find(key).map(|index| &self.entries[index].1)
    }

    fn insert(&mut self, key: K, value: V) {
        if self.entries.len() < self.capacity {
            self.entries.push((key, value));
        } else {
            self.entries[self.next] = (key, value);
            self.next = (self.next + 1) % self.capacity;
        }
    }

    fn clear(&mut self) {
        self.entries.clear();
        self.next = 0;
        self.last = 0;
    }

    /// Drops the entry of `key` (before a replacement is inserted).
    fn retain_key(&mut self, key: K) {
        if let Some(index) = self.entries.iter().position(|(k, _)| *k == key) {
            self.entries.remove(index);
            self.next = 0;
            self.last = 0;
        }
    }
}

/// A point of the exact trajectory.
#[derive(Clone, Debug)]
struct Point {
    time: f64,
    z: DVector<f64>,
}

/// Room for one step, reused from step to step (a step at a seen length allocates nothing).
#[derive(Clone, Debug, Default)]
struct Workspace {
    /// x at the start of the current segment, then at its end.
    x: Vec<f64>,
    /// [x; w] at the start and the end of the interval examined.
    za: Vec<f64>,
    zb: Vec<f64>,
    /// |z| at the start.
    z_abs: Vec<f64>,
    /// [g; g'] at the start and the end.
    sides_a: Vec<f64>,
    sides_b: Vec<f64>,
    /// The curvature bound M of each surface.
    bound: Vec<f64>,
    /// The step's start, its breakpoints and its end.
    cuts: Vec<f64>,
}

impl Workspace {
    fn size(&mut self, n: usize, m: usize, k: usize) {
        self.x.resize(n, 0.0);
        for z in [&mut self.za, &mut self.zb, &mut self.z_abs] {
            z.resize(n + m, 0.0);
        }
        self.sides_a.resize(2 * k, 0.0);
        self.sides_b.resize(2 * k, 0.0);
        self.bound.resize(k, 0.0);
    }
}

/// The exact stepper with its caches (transitions per (mode, phase, length)).
#[derive(Clone, Debug)]
pub struct PwaStepper {
    settings: PwaSettings,
    modes: Cache<(Mode, u64), Arc<ModeData>>,
    transitions: Cache<(Mode, u64, u64), Arc<Transition>>,
    bounds: Cache<(Mode, u64), Arc<CurvatureBound>>,
    work: Workspace,
}

/// Whether every surface j stays on the side of `mode` over an interval of length `width` from
/// g = `g` at its start, p'(s) bounded by `rate`: sigma_j g_j > width rate_j.
fn far_from_every_surface(mode: Mode, g: &[f64], rate: &[f64], width: f64) -> bool {
    g.iter().zip(rate).enumerate().all(|(j, (g, rate))| {
        let p = if bit(mode, j) { *g } else { -*g };
        p > width * rate
    })
}

/// Whether no surface is crossed on an interval of length `width` whose ends have the sides
/// `a`, `b` ([g; g']): every surface is on the side of `mode` at the end and the lower bound of
/// its p over the interval, with |p''| <= `bound`, is >= 0 (module docs). A NaN certifies nothing.
fn certified_free(mode: Mode, a: &[f64], b: &[f64], bound: &[f64], width: f64) -> bool {
    let k = bound.len();
    (0..k).all(|j| {
        let on = bit(mode, j);
        let sigma = if on { 1.0 } else { -1.0 };
        let (p0, d0, p1, d1, m) = (sigma * a[j], sigma * a[k + j], sigma * b[j], sigma * b[k + j], bound[j]);
        // p(s) >= p0 - |p'(0)| s - m s^2 / 2 >= 0 on [0, width] (the first parabola of
        // `lower_bound`, weakened): the common case of a surface far away, without the rest
        if p0 > 0.0 && p1 > 0.0 && p0 - d0.abs() * width - 0.5 * m * width * width >= 0.0 {
            return true;
        }
        positive(b[j], b[k + j], on) == on && lower_bound(p0, d0, p1, d1, m, width) >= 0.0
    })
}

/// The side of a surface at a point: the mode-bit rule of the module docs.
fn positive(g: f64, derivative: f64, bit: bool) -> bool {
    if g != 0.0 {
        g > 0.0
    } else if derivative != 0.0 {
        derivative > 0.0
    } else {
        bit
    }
}

fn bit(mode: Mode, surface: usize) -> bool {
    mode >> surface & 1 == 1
}

/// A lower bound of p on [0, tau] from p, p' at both ends and |p''| <= m (module docs).
fn lower_bound(p0: f64, d0: f64, p1: f64, d1: f64, m: f64, tau: f64) -> f64 {
    let q1 = |s: f64| p0 + d0 * s - 0.5 * m * s * s;
    let q2 = |s: f64| p1 - d1 * (tau - s) - 0.5 * m * (tau - s) * (tau - s);
    let mut low = q1(0.0).max(q2(0.0)).min(q1(tau).max(q2(tau)));
    // q1 - q2 is affine in s: one crossing.
    let slope = d0 - d1 - m * tau;
    let offset = p0 - p1 + d1 * tau + 0.5 * m * tau * tau;
    if slope != 0.0 {
        let s = -offset / slope;
        if s > 0.0 && s < tau {
            low = low.min(q1(s).max(q2(s)));
        }
    }
    low
}

/// z(s) = sum_k (F s)^k / k! z: the exponential series, for ||F|| s <= SERIES_REACH.
fn series_advance(f: &DMatrix<f64>, z: &DVector<f64>, s: f64) -> DVector<f64> {
    let mut sum = z.clone();
    let mut term = z.clone();
    let scale = z.amax();
    for k in 1..=60 {
        term = (f * &term) * (s / k as f64);
        sum += &term;
        if term.amax() <= 1e-18 * scale {
            break;
        }
    }
    sum
}

impl ModeData {
    fn build<S: PiecewiseAffine + ?Sized>(system: &S, mode: Mode, phase: u64) -> Result<ModeData, String> {
        let (n, m, k) = (system.state_count(), system.exo_count(), system.surface_count());
        let dynamics = system.dynamics(mode, phase);
        let shapes =
            [(dynamics.a.shape(), (n, n), "A"), (dynamics.g.shape(), (n, m), "G"), (dynamics.s.shape(), (m, m), "S")];
        for (got, want, name) in shapes {
            if got != want {
                return Err(format!("{name} of mode {mode:#x} is {got:?}, the system needs {want:?}"));
            }
        }
        let mut rhs = DMatrix::zeros(n, n + m);
        rhs.columns_mut(0, n).copy_from(&dynamics.a);
        rhs.columns_mut(n, m).copy_from(&dynamics.g);
        if k == 0 {
            let empty = DMatrix::zeros(0, 0);
            return Ok(ModeData {
                dynamics,
                f: empty.clone(),
                h: empty.clone(),
                sides: SparseRows::new(&empty),
                hd: empty.clone(),
                rhs,
                hf: empty.clone(),
                hf2: empty.clone(),
                hf23: empty.clone(),
                hf4: empty.clone(),
                hf2_abs: empty.clone(),
                f_abs: empty,
                f_norm: 0.0,
            });
        }
        let mut f = DMatrix::zeros(n + m, n + m);
        f.view_mut((0, 0), (n, n)).copy_from(&dynamics.a);
        f.view_mut((0, n), (n, m)).copy_from(&dynamics.g);
        f.view_mut((n, n), (m, m)).copy_from(&dynamics.s);
        let h = system.indicator_rows(phase);
        if h.shape() != (k, n + m) {
            return Err(format!("the indicator rows are {:?}, the system needs {:?}", h.shape(), (k, n + m)));
        }
        let hf = &h * &f;
        let hf2 = &hf * &f;
        let hf2_abs = hf2.abs();
        let hf3 = &hf2 * &f;
        let hf4 = &hf3 * &f;
        let mut hf23 = DMatrix::zeros(2 * k, n + m);
        hf23.rows_mut(0, k).copy_from(&hf2);
        hf23.rows_mut(k, k).copy_from(&hf3);
        let mut hd = DMatrix::zeros(2 * k, n + m);
        hd.rows_mut(0, k).copy_from(&h);
        hd.rows_mut(k, k).copy_from(&hf);
        let f_abs = f.abs();
        let f_norm = f_abs.row_iter().map(|row| row.sum()).fold(0.0, f64::max);
        let sides = SparseRows::new(&hd);
        Ok(ModeData { dynamics, f, h, hd, sides, rhs, hf, hf2, hf23, hf4, hf2_abs, f_abs, f_norm })
    }

    /// M_j over [0, s] from |z(0)| by the series of e^{|F| s}, with its tail bounded in norm.
    fn series_bound(&self, z_abs: &DVector<f64>, s: f64) -> DVector<f64> {
        let mut sum = z_abs.clone();
        let mut term = z_abs.clone();
        let mut k = 0;
        while k < 60 {
            k += 1;
            term = (&self.f_abs * &term) * (s / k as f64);
            sum += &term;
            if term.amax() <= 1e-18 * sum.amax() {
                break;
            }
        }
        // term k + i <= r^i term k in norm with r = ||F|| s / (k + 1): a geometric tail
        let r = self.f_norm * s / (k + 1) as f64;
        sum.add_scalar_mut(if r < 1.0 { term.amax() * r / (1.0 - r) } else { f64::INFINITY });
        &self.hf2_abs * sum
    }

    /// M over an interval of length `width` (at most the curvature bound's) starting at z: K |z|.
    fn bound_over(&self, curvature: &CurvatureBound, z: &DVector<f64>) -> DVector<f64> {
        &curvature.rows * z.abs()
    }

    /// `bound` lowered to the Taylor bound of p'' from both ends of an interval of length `width`
    /// (module docs, "Stiff modes"): |p''(s)| <= max over the ends of |p''| + |p'''| width/2, plus
    /// K_4 |z(a)| width^2/8 (and the rounding of the exact p'', p''', relative to `bound` = K |z(a)|).
    fn taylor(
        &self,
        curvature: &CurvatureBound,
        bound: &mut DVector<f64>,
        a: &DVector<f64>,
        b: &DVector<f64>,
        width: f64,
    ) {
        let k = bound.len();
        let (ends_a, ends_b) = (&self.hf23 * a, &self.hf23 * b);
        let remainder = &curvature.rows4 * a.abs();
        for j in 0..k {
            let end = |e: &DVector<f64>| e[j].abs() + e[k + j].abs() * 0.5 * width;
            let taylor = end(&ends_a).max(end(&ends_b)) + remainder[j] * 0.125 * width * width;
            let taylor = taylor * (1.0 + BOUND_MARGIN) + PRODUCT_ROUNDING * bound[j];
            // a NaN (an overflowing product) keeps the other bound
            if taylor < bound[j] {
                bound[j] = taylor;
            }
        }
    }

    /// The smaller of `bound` and the direct series bound over `width`, where that applies.
    fn tighter(&self, bound: &DVector<f64>, z: &DVector<f64>, width: f64) -> Option<DVector<f64>> {
        if self.f_norm * width > SERIES_REACH {
            return None;
        }
        let mut tighter = self.series_bound(&z.abs(), width);
        tighter.zip_apply(bound, |s, m| *s = s.min(m));
        Some(tighter)
    }

    /// x at s (either sign) from z: chained series when that is cheaper, else an exponential.
    fn flow(&self, z: &DVector<f64>, s: f64) -> Result<DVector<f64>, String> {
        let n = self.dynamics.a.nrows();
        let reach = self.f_norm * s.abs();
        if reach <= SERIES_REACH * CHAINED_SERIES {
            let pieces = (reach / SERIES_REACH).ceil().max(1.0);
            let mut z = z.clone();
            for _ in 0..pieces as usize {
                z = series_advance(&self.f, &z, s / pieces);
            }
            Ok(z.rows(0, n).into_owned())
        } else {
            let d = &self.dynamics;
            Ok(try_exosystem_transition(&d.a, &d.g, &d.s, s)? * z)
        }
    }

    /// [g; g'] at z.
    fn sides_at(&self, z: &[f64]) -> DVector<f64> {
        let mut sides = DVector::zeros(self.sides.rows());
        self.sides.apply(z, sides.as_mut_slice());
        sides
    }
}

/// K = max_i |r e^{F s_i}| e^{|F| d} over the pieces [s_i, s_i + d] of [0, tau], ||F|| d <= 1/2
/// where at most [`MAX_BOUND_PIECES`] pieces allow (module docs), for the rows r = `hf2` = h F^2:
/// |h F^2 e^{F s} z| <= K |z| for 0 <= s <= tau.
fn piecewise_bound(f: &DMatrix<f64>, hf2: &DMatrix<f64>, f_norm: f64, tau: f64) -> Result<DMatrix<f64>, String> {
    let pieces = (2.0 * f_norm * tau).ceil().clamp(1.0, MAX_BOUND_PIECES);
    let piece = tau / pieces;
    let too_long = |why: String| format!("an interval of {tau:e} s is too long for the system's time scales: {why}");
    let advance = expm(&(f * piece)).map_err(too_long)?;
    let mut row = hf2.clone();
    let mut largest = row.abs();
    for _ in 1..pieces as usize {
        row = &row * &advance;
        largest.zip_apply(&row, |m, r| *m = m.max(r.abs()));
    }
    Ok((largest * expm(&(f.abs() * piece)).map_err(too_long)?) * (1.0 + BOUND_MARGIN))
}

/// Indicator values g = H [x; w] (one per surface) in `phase`.
pub fn indicators<S: PiecewiseAffine + ?Sized>(system: &S, phase: u64, x: &[f64], w: &[f64]) -> DVector<f64> {
    system.indicator_rows(phase) * stack(x, w)
}

/// The mode at [x; w] by the sign rule (module docs), derivatives taken in `previous`.
pub fn mode_at<S: PiecewiseAffine + ?Sized>(
    system: &S,
    phase: u64,
    x: &[f64],
    w: &[f64],
    previous: Mode,
) -> Result<Mode, String> {
    match system.surface_count() {
        0 => return Ok(0),
        count if count > MAX_SURFACES => {
            return Err(format!("{count} switching surfaces: at most {MAX_SURFACES} are supported"))
        }
        _ => {}
    }
    let data = ModeData::build(system, previous, phase)?;
    Ok(mode_from(&data, &stack(x, w), previous))
}

fn stack(x: &[f64], w: &[f64]) -> DVector<f64> {
    DVector::from_iterator(x.len() + w.len(), x.iter().copied().chain(w.iter().copied()))
}

fn mode_from(data: &ModeData, z: &DVector<f64>, previous: Mode) -> Mode {
    mode_of_sides(data.sides_at(z.as_slice()).as_slice(), previous)
}

/// The mode from [g; g'] (the product with [h; h F]).
fn mode_of_sides(sides: &[f64], previous: Mode) -> Mode {
    let k = sides.len() / 2;
    (0..k).fold(0, |mode, j| mode | (u64::from(positive(sides[j], sides[k + j], bit(previous, j))) << j))
}

fn record(events: &mut Vec<Event>, time: f64, old: Mode, new: Mode, count: usize) {
    for surface in 0..count {
        if bit(old, surface) != bit(new, surface) {
            events.push(Event { time, surface, entered: bit(new, surface) });
        }
    }
}

impl PwaStepper {
    pub fn new(settings: PwaSettings) -> Result<PwaStepper, String> {
        settings.validate()?;
        Ok(PwaStepper {
            settings,
            modes: Cache::new(16),
            transitions: Cache::new(256),
            bounds: Cache::new(16),
            work: Workspace::default(),
        })
    }

    pub fn settings(&self) -> &PwaSettings {
        &self.settings
    }

    /// Forgets every cached transition (after the system changed).
    pub fn clear(&mut self) {
        self.modes.clear();
        self.transitions.clear();
        self.bounds.clear();
    }

    /// `out = [A | G] [x; w]` = dx/dt of (mode, phase) at z = [x; w] if the stepper has met that
    /// mode (its dynamics are cached); false, `out` untouched, if it has not.
    pub fn cached_rate(&self, mode: Mode, phase: u64, z: &[f64], out: &mut [f64]) -> bool {
        let Some(data) = self.modes.peek((mode, phase)) else { return false };
        let n = data.rhs.nrows();
        if z.len() != data.rhs.ncols() || out.len() != n {
            return false;
        }
        let (x, w) = z.split_at(n);
        apply_columns(data.rhs.as_slice(), x, w, out);
        true
    }

    fn mode_data<S: PiecewiseAffine + ?Sized>(
        &mut self,
        system: &S,
        mode: Mode,
        phase: u64,
    ) -> Result<Arc<ModeData>, String> {
        if let Some(data) = self.modes.get((mode, phase)) {
            return Ok(data);
        }
        let data = Arc::new(ModeData::build(system, mode, phase)?);
        self.modes.insert((mode, phase), data.clone());
        Ok(data)
    }

    /// The exact step over `tau` in (mode, phase), refused with the reason where `tau` is beyond
    /// what the matrix exponential can compute (`crate::lti::expm`).
    fn transition(&mut self, data: &ModeData, mode: Mode, phase: u64, tau: f64) -> Result<Arc<Transition>, String> {
        let key = (mode, phase, tau.to_bits());
        if let Some(transition) = self.transitions.get(key) {
            return Ok(transition);
        }
        let d = &data.dynamics;
        let top = try_exosystem_transition(&d.a, &d.g, &d.s, tau)?;
        let transition = Arc::new(Transition { top });
        self.transitions.insert(key, transition.clone());
        Ok(transition)
    }

    /// The curvature bound K of (mode, phase) over lengths up to `tau` (module docs): the cached
    /// one if it covers `tau`, else a new one.
    fn curvature(&mut self, data: &ModeData, mode: Mode, phase: u64, tau: f64) -> Result<Arc<CurvatureBound>, String> {
        if let Some(bound) = self.bounds.get((mode, phase)) {
            if tau <= bound.tau {
                return Ok(bound);
            }
        }
        let rows = piecewise_bound(&data.f, &data.hf2, data.f_norm, tau)?;
        let rows4 = piecewise_bound(&data.f, &data.hf4, data.f_norm, tau)?;
        let rows1 = piecewise_bound(&data.f, &data.hf, data.f_norm, tau)?;
        let bound = Arc::new(CurvatureBound { tau, rows, rows4, rows1 });
        self.bounds.retain_key((mode, phase));
        self.bounds.insert((mode, phase), bound.clone());
        Ok(bound)
    }

    /// Advances x (and the mode) exactly from `time` to `time + step`, splitting at the
    /// exosystem's breakpoints and at every switching instant. Appends the mode changes to
    /// `events` (those at `time` come from inputs that jumped at the communication point). On an
    /// error `x`, `mode` and `events` are left as they were.
    #[allow(clippy::too_many_arguments)]
    pub fn step<S: PiecewiseAffine + ?Sized, E: Exosystem + ?Sized>(
        &mut self,
        system: &S,
        exo: &E,
        time: f64,
        step: f64,
        x: &mut [f64],
        mode: &mut Mode,
        events: &mut Vec<Event>,
    ) -> Result<(), String> {
        let (n, count) = (system.state_count(), system.surface_count());
        if x.len() != n {
            return Err(format!("{} states given, the system has {n}", x.len()));
        }
        if count > MAX_SURFACES {
            return Err(format!("{count} switching surfaces: at most {MAX_SURFACES} are supported"));
        }
        if !(time.is_finite() && step.is_finite() && step > 0.0) {
            return Err(format!("a step from t = {time} s of {step} s: both must be finite and the step > 0"));
        }
        let first_event = events.len();
        let mut work = std::mem::take(&mut self.work);
        work.size(n, system.exo_count(), count);
        work.x.copy_from_slice(x);
        let result = self.advance(system, exo, time, step, &mut work, *mode, events);
        match result {
            Ok(new_mode) => {
                x.copy_from_slice(&work.x);
                *mode = new_mode;
            }
            Err(_) => events.truncate(first_event),
        }
        self.work = work;
        result.map(|_| ())
    }

    /// The step of [`PwaStepper::step`] on `work.x`.
    #[allow(clippy::too_many_arguments)]
    fn advance<S: PiecewiseAffine + ?Sized, E: Exosystem + ?Sized>(
        &mut self,
        system: &S,
        exo: &E,
        time: f64,
        step: f64,
        work: &mut Workspace,
        mut mode: Mode,
        events: &mut Vec<Event>,
    ) -> Result<Mode, String> {
        let (n, m, count) = (system.state_count(), system.exo_count(), system.surface_count());
        let end = time + step;
        work.cuts.clear();
        work.cuts.push(time);
        exo.breakpoints(time, end, &mut work.cuts);
        work.cuts.push(end);
        let single = work.cuts.len() == 2;
        let mut switches = 0;
        for segment in 1..work.cuts.len() {
            let (from, to) = (work.cuts[segment - 1], work.cuts[segment]);
            let phase = exo.phase(from, to);
            let mut start = from;
            work.za[..n].copy_from_slice(&work.x);
            exo.value(start, &mut work.za[n..]);
            // [g; g'] at the start known in the current mode; g alone (the same in every mode)
            let (mut start_sides, mut start_g) = (false, false);
            if count > 0 {
                // the inputs may have jumped at the communication point: the mode follows the signs
                // (g' is needed only on a surface)
                let data = self.mode_data(system, mode, phase)?;
                data.sides.apply(&work.za, &mut work.sides_a[..count]);
                let touching = work.sides_a[..count].contains(&0.0);
                if touching {
                    data.sides.apply(&work.za, &mut work.sides_a);
                }
                let new = mode_of_sides(&work.sides_a, mode);
                record(events, start, mode, new, count);
                start_sides = touching && new == mode;
                start_g = true;
                mode = new;
            }
            loop {
                let data = self.mode_data(system, mode, phase)?;
                // An unsplit step has exactly the step's length ((t + h) - t need not be h), as
                // in the linear plant's stepping, so a fixed step hits the cache and both agree.
                let tau = if single && start == time { step } else { to - start };
                let cached = self.transitions.find((mode, phase, tau.to_bits())).is_some();
                if count == 0 || tau == step || cached {
                    let transition = self.transition(&data, mode, phase, tau)?;
                    let (x, w) = work.za.split_at(n);
                    crate::lti::apply_transition_into(&transition.top, x, w, &mut work.zb[..n]);
                } else {
                    // a restart or a split segment: a length of its own, not worth an exponential
                    let x_start = DVector::from_column_slice(&work.za[..n]);
                    let x_end = self.compose(&data, mode, phase, exo, start, to, step, &x_start)?;
                    work.zb[..n].copy_from_slice(x_end.as_slice());
                }
                if count == 0 {
                    work.x.copy_from_slice(&work.zb[..n]);
                    break;
                }
                // over the whole step, so that later steps and restarts in this mode reuse it
                let curvature = self.curvature(&data, mode, phase, tau.max(step))?;
                if !start_g {
                    data.sides.apply(&work.za, &mut work.sides_a[..count]);
                }
                for (a, z) in work.z_abs.iter_mut().zip(&work.za) {
                    *a = z.abs();
                }
                let (x_abs, w_abs) = work.z_abs.split_at(n);
                // the cheapest sufficient test first: no surface near enough to be reached at the
                // largest rate the step allows, |p(s) - p(a)| <= s K_1 |z(a)|
                apply_columns(curvature.rows1.as_slice(), x_abs, w_abs, &mut work.bound);
                if far_from_every_surface(mode, &work.sides_a[..count], &work.bound, tau) {
                    work.x.copy_from_slice(&work.zb[..n]);
                    break;
                }
                exo.value(to, &mut work.zb[n..]);
                if !start_sides {
                    data.sides.apply(&work.za, &mut work.sides_a);
                }
                data.sides.apply(&work.zb, &mut work.sides_b);
                apply_columns(curvature.rows.as_slice(), x_abs, w_abs, &mut work.bound);
                // then the curvature bound from both ends
                if certified_free(mode, &work.sides_a, &work.sides_b, &work.bound, tau) {
                    work.x.copy_from_slice(&work.zb[..n]);
                    break;
                }
                let a = Point { time: start, z: DVector::from_column_slice(&work.za) };
                let b = Point { time: to, z: DVector::from_column_slice(&work.zb) };
                let a_sides = DVector::from_column_slice(&work.sides_a);
                match self.first_switch(&data, &curvature, mode, phase, step, exo, a, b, Some(a_sides))? {
                    None => {
                        work.x.copy_from_slice(&work.zb[..n]);
                        break;
                    }
                    Some(point) => {
                        switches += 1;
                        let new = mode_from(&data, &point.z, mode);
                        record(events, point.time, mode, new, count);
                        if switches > self.settings.max_switches {
                            return Err(self.chatter_message(system, time, end, events));
                        }
                        mode = new;
                        start = point.time;
                        work.za.copy_from_slice(point.z.as_slice());
                        exo.value(start, &mut work.za[n..]);
                        (start_sides, start_g) = (false, false);
                    }
                }
            }
            debug_assert_eq!(work.za.len(), n + m);
        }
        if !all_finite(&work.x) {
            return Err("the state became non-finite".into());
        }
        Ok(mode)
    }

    /// x at `to` from x at `start` (to - start <= step) by the cached transitions of the halves
    /// step/2, step/4, ... down to where the series is cheap, then the series for the rest: each
    /// piece exact, w reset from its closed form at each piece's start.
    #[allow(clippy::too_many_arguments)]
    fn compose<E: Exosystem + ?Sized>(
        &mut self,
        data: &ModeData,
        mode: Mode,
        phase: u64,
        exo: &E,
        start: f64,
        to: f64,
        step: f64,
        x: &DVector<f64>,
    ) -> Result<DVector<f64>, String> {
        let (n, m) = (x.len(), data.dynamics.s.nrows());
        let mut x = x.clone();
        let mut t = start;
        let mut piece = step;
        loop {
            piece *= 0.5;
            if data.f_norm * piece <= SERIES_REACH || piece.is_nan() {
                break;
            }
            if to - t >= piece {
                let transition = self.transition(data, mode, phase, piece)?;
                x = apply_transition(&transition.top, &x, &value_of(exo, t, m));
                t += piece;
            }
        }
        let rest = to - t;
        if rest != 0.0 {
            x = data.flow(&stack(x.as_slice(), value_of(exo, t, m).as_slice()), rest)?;
        }
        debug_assert_eq!(x.len(), n);
        Ok(x)
    }

    fn chatter_message<S: PiecewiseAffine + ?Sized>(&self, system: &S, from: f64, to: f64, events: &[Event]) -> String {
        let last: Vec<String> = events
            .iter()
            .rev()
            .take(4)
            .map(|e| {
                format!(
                    "{} {} at t = {} s",
                    system.surface_name(e.surface),
                    if e.entered { "entered" } else { "left" },
                    e.time
                )
            })
            .collect();
        format!(
            "more than {} mode switches within the step from t = {from} s to {to} s ({}): the state chatters at a \
             switching surface (raise max_switches if the switches are genuine)",
            self.settings.max_switches,
            last.join(", ")
        )
    }

    /// The first switching instant in [a, b] (b is the exact end of the segment), or None.
    #[allow(clippy::too_many_arguments)]
    fn first_switch<E: Exosystem + ?Sized>(
        &mut self,
        data: &ModeData,
        curvature: &CurvatureBound,
        mode: Mode,
        phase: u64,
        step: f64,
        exo: &E,
        a: Point,
        b: Point,
        a_sides: Option<DVector<f64>>,
    ) -> Result<Option<Point>, String> {
        let tol = self.settings.time_tolerance;
        let n = data.dynamics.a.nrows();
        let k = data.h.nrows();
        let width = b.time - a.time;
        let mut a_sides = a_sides;
        // intervals still to examine, the earliest last: (start, end, length)
        let mut pending = vec![(a, b, width)];
        let mut examined = 0;
        while let Some((a, b, width)) = pending.pop() {
            examined += 1;
            if examined > MAX_SEARCH_INTERVALS {
                return Err(format!(
                    "the search for a switching instant between t = {} s and {} s examined more than \
                     {MAX_SEARCH_INTERVALS} sub-intervals: an indicator stays too close to its surface",
                    a.time, b.time
                ));
            }
            let mut bound = data.bound_over(curvature, &a.z);
            data.taylor(curvature, &mut bound, &a.z, &b.z, width);
            let sa = a_sides.take().unwrap_or_else(|| data.sides_at(a.z.as_slice()));
            let sb = data.sides_at(b.z.as_slice());
            let (ga, da) = (sa.rows(0, k), sa.rows(k, k));
            let (gb, db) = (sb.rows(0, k), sb.rows(k, k));
            let mut active = 0;
            let mut changed = None;
            let mut any_changed = false;
            let mut tightened = false;
            for j in 0..ga.len() {
                let on = bit(mode, j);
                let sigma = if on { 1.0 } else { -1.0 };
                if positive(gb[j], db[j], on) != on {
                    active += 1;
                    any_changed = true;
                    changed = Some(j);
                    continue;
                }
                let certified = |bound: &DVector<f64>| {
                    let low = lower_bound(sigma * ga[j], sigma * da[j], sigma * gb[j], sigma * db[j], bound[j], width);
                    // a NaN bound (an overflowing exponential) certifies nothing
                    low >= 0.0
                };
                if certified(&bound) {
                    continue;
                }
                // the direct series over a short interval may be tighter: computed once, if needed
                if !tightened {
                    tightened = true;
                    if let Some(tighter) = data.tighter(&bound, &a.z, width) {
                        bound = tighter;
                    }
                    if certified(&bound) {
                        continue;
                    }
                }
                active += 1;
            }
            if active == 0 {
                continue;
            }
            if width <= tol {
                if any_changed {
                    return Ok(Some(b));
                }
                continue; // a touch without a crossing
            }
            if let (1, Some(j)) = (active, changed) {
                let (d0, d1) = (da[j], db[j]);
                if d0 * d1 > 0.0 && d0.abs() + d1.abs() > bound[j] * width {
                    let point = self.refine(data, mode, phase, step, exo, j, bit(mode, j), &a, &b, width)?;
                    return Ok(Some(point));
                }
            }
            let half = 0.5 * width;
            let mid_time = a.time + half;
            let x_mid = if data.f_norm * half <= SERIES_REACH {
                series_advance(&data.f, &a.z, half).rows(0, n).into_owned()
            } else {
                let transition = self.transition(data, mode, phase, half)?;
                &transition.top * &a.z
            };
            let m = data.dynamics.s.nrows();
            let mid = Point { time: mid_time, z: stack(x_mid.as_slice(), value_of(exo, mid_time, m).as_slice()) };
            pending.push((mid.clone(), b, half));
            pending.push((a, mid, half));
        }
        Ok(None)
    }

    /// The single crossing of surface `j` in [a, a + width], to a bracket of `time_tolerance`:
    /// the point at its far end.
    #[allow(clippy::too_many_arguments)]
    fn refine<E: Exosystem + ?Sized>(
        &mut self,
        data: &ModeData,
        mode: Mode,
        phase: u64,
        step: f64,
        exo: &E,
        j: usize,
        on: bool,
        a: &Point,
        b: &Point,
        width: f64,
    ) -> Result<Point, String> {
        let tol = self.settings.time_tolerance;
        let sigma = if on { 1.0 } else { -1.0 };
        let h = data.hd.row(j);
        let hf = data.hd.row(data.h.nrows() + j);
        let (mut lo, mut z_lo) = (0.0, a.z.clone());
        let (mut hi, mut z_hi) = (width, b.z.clone());
        let p_lo = sigma * h.dot(&z_lo.transpose());
        let p_hi = sigma * h.dot(&z_hi.transpose());
        let mut s = if p_lo - p_hi > 0.0 { width * p_lo / (p_lo - p_hi) } else { 0.5 * width };
        // Newton's step must at least halve from one iteration to the next, else bisect
        // (the safeguard of Numerical Recipes' rtsafe)
        let mut step_before = width;
        for _ in 0..MAX_REFINEMENTS {
            if hi - lo <= tol {
                break;
            }
            if !(s > lo && s < hi) {
                s = 0.5 * (lo + hi);
            }
            // the exact state at a + s: the series from the nearer end of the bracket where that
            // is cheap (it runs backwards as exactly as forwards), else the cached halves of
            // the step from its lower end
            let (base, ds) = if s - lo <= hi - s { (&z_lo, s - lo) } else { (&z_hi, s - hi) };
            let x = if data.f_norm * ds.abs() <= SERIES_REACH * CHAINED_SERIES {
                data.flow(base, ds)?
            } else {
                let n = data.dynamics.a.nrows();
                let x_lo = z_lo.rows(0, n).into_owned();
                self.compose(data, mode, phase, exo, a.time + lo, a.time + s, step, &x_lo)?
            };
            let m = data.dynamics.s.nrows();
            let z = stack(x.as_slice(), value_of(exo, a.time + s, m).as_slice());
            let g = h.dot(&z.transpose());
            let d = hf.dot(&z.transpose());
            let crossed = positive(g, d, on) != on;
            if crossed {
                hi = s;
                z_hi = z;
            } else {
                lo = s;
                z_lo = z;
            }
            let newton = -g / d;
            let mut next = s + newton;
            if newton.abs() < 0.5 * tol {
                // a converged iterate (an exact root among them): push it across the crossing so
                // that the bracket closes at once
                next = if crossed { s - 0.5 * tol } else { s + 0.5 * tol };
            } else if !(next > lo && next < hi) || (2.0 * newton).abs() > step_before.abs() {
                next = 0.5 * (lo + hi);
            }
            step_before = next - s;
            s = next;
        }
        Ok(Point { time: a.time + hi, z: z_hi })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x' = sum of the exosystem's columns, one surface g = c . [x; w] (a scalar or oscillator).
    struct Single {
        a: DMatrix<f64>,
        g_pos: DMatrix<f64>,
        g_neg: DMatrix<f64>,
        s: DMatrix<f64>,
        h: DMatrix<f64>,
    }

    impl PiecewiseAffine for Single {
        fn state_count(&self) -> usize {
            self.a.nrows()
        }
        fn exo_count(&self) -> usize {
            self.s.nrows()
        }
        fn surface_count(&self) -> usize {
            self.h.nrows()
        }
        fn surface_name(&self, surface: usize) -> String {
            format!("surface {surface}")
        }
        fn dynamics(&self, mode: Mode, _phase: u64) -> AffineDynamics {
            let g = if mode & 1 == 1 { &self.g_pos } else { &self.g_neg };
            AffineDynamics { a: self.a.clone(), g: g.clone(), s: self.s.clone() }
        }
        fn indicator_rows(&self, _phase: u64) -> DMatrix<f64> {
            self.h.clone()
        }
    }

    /// w = [1]: constant.
    struct Constant;

    impl Exosystem for Constant {
        fn value(&self, _time: f64, out: &mut [f64]) {
            out.fill(1.0);
        }
        fn phase(&self, _from: f64, _to: f64) -> u64 {
            0
        }
        fn breakpoints(&self, _from: f64, _to: f64, _out: &mut Vec<f64>) {}
    }

    fn run(
        system: &Single,
        settings: PwaSettings,
        x: &mut [f64],
        from: f64,
        to: f64,
        step: f64,
    ) -> Result<Vec<Event>, String> {
        let mut stepper = PwaStepper::new(settings)?;
        let mut mode = mode_at(system, 0, x, &[1.0], 0)?;
        let mut events = Vec::new();
        let mut t = from;
        while t < to - 1e-12 {
            stepper.step(system, &Constant, t, step, x, &mut mode, &mut events)?;
            t += step;
        }
        Ok(events)
    }

    #[test]
    fn a_ramp_switches_at_its_exact_crossing_time() {
        // x' = 1 below x = 0.3 and x' = -2 x above: crossing at t = 0.3 - x0 exactly
        let system = Single {
            a: DMatrix::zeros(1, 1),
            g_pos: DMatrix::from_element(1, 1, 0.5),
            g_neg: DMatrix::from_element(1, 1, 1.0),
            s: DMatrix::zeros(1, 1),
            h: DMatrix::from_row_slice(1, 2, &[1.0, -0.3]),
        };
        let mut x = [0.1];
        let events = run(&system, PwaSettings::default(), &mut x, 0.0, 1.0, 0.25).unwrap();
        assert_eq!(events.len(), 1, "{events:?}");
        assert!((events[0].time - 0.2).abs() <= 1e-12, "{events:?}");
        assert!(events[0].entered);
        // after the switch x' = 0.5 for the remaining 0.8 s
        assert!((x[0] - (0.3 + 0.5 * 0.8)).abs() < 1e-12, "{}", x[0]);
    }

    #[test]
    fn a_double_crossing_inside_one_step_is_found() {
        // x = sin t (x' = v, v' = -x) against the surface x = 0.999: out at asin(0.999) and back
        // 0.0895 s later, both inside one step of length pi that starts and ends below it.
        let system = Single {
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]),
            g_pos: DMatrix::zeros(2, 1),
            g_neg: DMatrix::zeros(2, 1),
            s: DMatrix::zeros(1, 1),
            h: DMatrix::from_row_slice(1, 3, &[1.0, 0.0, -0.999]),
        };
        let mut x = [0.0, 1.0];
        let events =
            run(&system, PwaSettings::default(), &mut x, 0.0, std::f64::consts::PI, std::f64::consts::PI).unwrap();
        let up = 0.999f64.asin();
        let down = std::f64::consts::PI - up;
        assert_eq!(events.len(), 2, "{events:?}");
        assert!(events[0].entered && !events[1].entered);
        assert!((events[0].time - up).abs() < 1e-11, "{} vs {up}", events[0].time);
        assert!((events[1].time - down).abs() < 1e-11, "{} vs {down}", events[1].time);
        assert!(x[0].abs() < 1e-12 && (x[1] + 1.0).abs() < 1e-12, "{x:?}");
    }

    #[test]
    fn a_grazing_touch_of_the_surface_is_no_switch() {
        // x = sin t touches x = 1 at pi/2 without crossing it: no event, and no endless search
        let system = Single {
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]),
            g_pos: DMatrix::zeros(2, 1),
            g_neg: DMatrix::zeros(2, 1),
            s: DMatrix::zeros(1, 1),
            h: DMatrix::from_row_slice(1, 3, &[1.0, 0.0, -1.0 - 1e-9]),
        };
        let mut x = [0.0, 1.0];
        let events = run(&system, PwaSettings::default(), &mut x, 0.0, 3.0, 0.5).unwrap();
        assert!(events.is_empty(), "{events:?}");
    }

    #[test]
    fn a_relay_chatters_into_an_error() {
        // x' = -1 above 0, +1 below: sliding at x = 0 from t = 0.5
        let system = Single {
            a: DMatrix::zeros(1, 1),
            g_pos: DMatrix::from_element(1, 1, -1.0),
            g_neg: DMatrix::from_element(1, 1, 1.0),
            s: DMatrix::zeros(1, 1),
            h: DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        };
        let mut x = [0.5];
        let before = x;
        let error =
            run(&system, PwaSettings { max_switches: 8, ..PwaSettings::default() }, &mut x, 0.0, 1.0, 1.0).unwrap_err();
        assert!(error.contains("more than 8 mode switches") && error.contains("chatters"), "{error}");
        assert_eq!(x, before, "a refused step leaves the state alone");
    }

    #[test]
    fn the_mode_at_a_surface_follows_the_derivative() {
        let system = Single {
            a: DMatrix::zeros(1, 1),
            g_pos: DMatrix::from_element(1, 1, 1.0),
            g_neg: DMatrix::from_element(1, 1, -1.0),
            s: DMatrix::zeros(1, 1),
            h: DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        };
        let w = [1.0];
        // on the surface, moving up (mode 1 dynamics: x' = 1): set; moving down: clear
        assert_eq!(mode_at(&system, 0, &[0.0], &w, 1).unwrap(), 1);
        assert_eq!(mode_at(&system, 0, &[0.0], &w, 0).unwrap(), 0);
        assert_eq!(mode_at(&system, 0, &[1e-300], &w, 0).unwrap(), 1);
        assert_eq!(indicators(&system, 0, &[0.25], &w)[0], 0.25);
    }

    #[test]
    fn nonsense_settings_are_refused() {
        let bad = [
            PwaSettings { max_switches: 0, ..PwaSettings::default() },
            PwaSettings { time_tolerance: 0.0, ..PwaSettings::default() },
            PwaSettings { time_tolerance: f64::NAN, ..PwaSettings::default() },
        ];
        for settings in bad {
            assert!(PwaStepper::new(settings.clone()).is_err(), "{settings:?}");
        }
    }

    #[test]
    fn the_lower_bound_is_exact_for_the_worst_curvature() {
        // p(s) = 0.3 - (s - 0.5)^2 on [0, 1] has p'' = -M: the bound is its minimum, 0.05
        let p = |c: f64, s: f64| c - (s - 0.5) * (s - 0.5);
        let dp = |s: f64| -2.0 * (s - 0.5);
        let low = lower_bound(p(0.3, 0.0), dp(0.0), p(0.3, 1.0), dp(1.0), 2.0, 1.0);
        assert!((low - 0.05).abs() < 1e-15, "{low}");
        let low = lower_bound(p(0.2, 0.0), dp(0.0), p(0.2, 1.0), dp(1.0), 2.0, 1.0);
        assert!(low < 0.0, "{low}");
        // a convex dip below zero between positive ends is never certified
        let q = |s: f64| (s - 0.5) * (s - 0.5) - 0.01;
        let dq = |s: f64| 2.0 * (s - 0.5);
        assert!(lower_bound(q(0.0), dq(0.0), q(1.0), dq(1.0), 2.0, 1.0) < -0.01);
    }
}
