//! The search behind the DecentralizedHinf presets (docs/LEVELS.md): which Skogestad weights reach
//! which level over the paper's bump, in continuous time, with every number checked.
//!
//! Run: `cargo run --release --example hinf_levels` (about a minute; prints Markdown).
//!
//! For every weight of the grid (n, omega_B, A, Wu; M = 2, p = 1000 rad/s, gamma = 1.01 gamma_opt)
//! it runs the library's decentralized design (`design::hinf::decentralized`: the synthesis refuses a
//! Riccati residual above 1e-9, a closed-loop norm above gamma and an unstable SISO loop), then
//! measures, over the bump of eq. (1) from rest (0..10 s, sampled every 1 ms):
//!
//! - the exact response of the MIMO closed loop plant + K (`design::bump::bump_response`, the matrix
//!   exponential of the closed loop and the bump's exosystem): peak and RMS of x_b and phi, peak u;
//! - the same outputs the ideal way: G Dec = diag(g) makes y = S(s) y_open exactly, with S = 1 / (1 + g k)
//!   the SISO sensitivity and y_open the open-loop response. The MIMO response and S y_open are two
//!   computations of one signal; how far they differ (relative to the peak) is how much double precision
//!   leaves of it;
//! - the MIMO closed-loop poles (all but the inverted zero's pair at ±47.9j must have Re < 0; that pair
//!   is on the axis, |Re| below 1e-6);
//! - the largest communication step at which the sampled master loop (both FMUs hold their inputs over
//!   the step; `design::analysis::sampled_poles`) is stable, to 2 %.
//!
//! A design "checks" when the synthesis succeeds, the closed loop is stable as above and the two
//! responses agree within 1 % of the peak. The presets are the grid points the rules at the end pick
//! (printed with the rule); `src/controllers/decentralized_hinf.rs` holds them, and this example says
//! whether they are still what the search finds.

use halfcar_fmu::controllers::decentralized_hinf::{preset, PRESETS};
use halfcar_fmu::design::analysis::sampled_poles;
use halfcar_fmu::design::bump::bump_response;
use halfcar_fmu::design::hinf::{decentralized, DecentralizedHinf, DecentralizedSpec, GammaSpec, Weight};
use halfcar_fmu::design::interconnect::closed_loop;
use halfcar_fmu::design::linalg::eigenvalues;
use halfcar_fmu::generated::blocks::{DecentralizedHinfDesign, RoadBump as RoadBumpBlock};
use halfcar_fmu::halfcar::road::RoadBump;
use halfcar_fmu::halfcar::{HalfCarMatrices, HalfCarParameters};
use nalgebra::DMatrix;

/// Table IV of the paper: RMS x_b and phi of the decentralized H-infinity loop (m, rad assumed).
const TABLE_IV: (f64, f64) = (8.4467e-11, 2.498e-11);
const END: f64 = 10.0;
const SAMPLE: f64 = 1e-3;

/// One weight of the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Candidate {
    order: usize,
    omega_b: f64,
    a: f64,
    wu: f64,
    /// reduction cutoff (rad/s): 1e6 with wu = 1e-11 (the FMU default's structure), else none.
    cutoff: f64,
}

/// What the search measured for one weight.
struct Measured {
    gamma_opt: f64,
    norm_over_gamma: f64,
    residual: f64,
    order: usize,
    crossover: f64,
    phase_margin: f64,
    /// The smallest factor the loop gain may drop to before the loop goes unstable (a phase
    /// crossover below the gain crossover: conditionally stable), 0 if there is none.
    gain_reduction: f64,
    fastest_pole: f64,
    peak: [f64; 2],
    rms: [f64; 2],
    peak_u: [f64; 2],
    /// max |MIMO - S y_open| / peak over x_b and phi.
    mismatch: f64,
    /// Largest Re of the closed-loop poles other than the inverted zero's pair, and that pair's |Re|.
    abscissa: f64,
    axis_pair: f64,
    /// Largest stable communication step of the sampled loop, s.
    step: f64,
}

impl Measured {
    fn checks(&self) -> bool {
        self.abscissa < 0.0 && self.axis_pair < 1e-6 && self.mismatch < 0.01
    }
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[allow(clippy::cast_precision_loss)]
fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn spec(c: Candidate) -> Result<DecentralizedSpec, String> {
    let defaults = DecentralizedHinfDesign::default();
    Ok(DecentralizedSpec {
        p: defaults.p,
        weight: Weight::skogestad(defaults.ws_m, c.a, c.omega_b, c.order)?,
        wu: c.wu,
        gamma: GammaSpec { tolerance: defaults.gamma_tolerance, factor: defaults.gamma_factor },
        reduction_cutoff: c.cutoff,
    })
}

/// y_i = S(s) y_open,i: the open-loop plant's output i into the SISO loop's sensitivity (states
/// [x; x_g; x_k], output e = y_open,i - g u).
fn ideal(plant: &HalfCarMatrices, d: &DecentralizedHinf, bump: &RoadBump, i: usize) -> Result<Vec<f64>, String> {
    let (g, k) = (&d.siso_plant, &d.siso_reduced);
    let (n0, ng, nk) = (plant.system.states(), g.states(), k.states());
    let n = n0 + ng + nk;
    let ci = plant.system.c().row(i).into_owned();
    let bgdk = g.b() * k.d();
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (n0, n0)).copy_from(plant.system.a());
    a.view_mut((n0, 0), (ng, n0)).copy_from(&(&bgdk * &ci));
    a.view_mut((n0, n0), (ng, ng)).copy_from(&(g.a() - &bgdk * g.c()));
    a.view_mut((n0, n0 + ng), (ng, nk)).copy_from(&(g.b() * k.c()));
    a.view_mut((n0 + ng, 0), (nk, n0)).copy_from(&(k.b() * &ci));
    a.view_mut((n0 + ng, n0), (nk, ng)).copy_from(&(-(k.b() * g.c())));
    a.view_mut((n0 + ng, n0 + ng), (nk, nk)).copy_from(k.a());
    let mut e = DMatrix::zeros(n, 2);
    e.view_mut((0, 0), (n0, 2)).copy_from(&plant.e);
    let response = bump_response(&a, &e, bump, END, SAMPLE)?;
    let mut row = vec![0.0; n];
    row[..n0].copy_from_slice(ci.as_slice());
    for j in 0..ng {
        row[n0 + j] = -g.c()[(0, j)];
    }
    Ok(response.output(&row))
}

/// Largest h in [1e-9, 1e-2] (to 2 %) at which the sampled loop has no pole with Re >= 0 other
/// than the inverted zero's pair (which sampling keeps within 1e-3 of the axis).
fn largest_stable_step(plant: &HalfCarMatrices, d: &DecentralizedHinf, wheel_hop: f64) -> f64 {
    let stable = |h: f64| {
        sampled_poles(&plant.system, &d.controller, h).is_ok_and(|poles| {
            poles.iter().all(|p| p.re < 0.0 || (p.re < 1e-3 && (p.im.abs() - wheel_hop).abs() < 1e-2))
        })
    };
    let (mut lo, mut hi) = (1e-9_f64, 1e-2_f64);
    if stable(hi) {
        return hi;
    }
    if !stable(lo) {
        return 0.0;
    }
    while hi / lo > 1.02 {
        let mid = (lo * hi).sqrt();
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

fn measure(plant: &HalfCarMatrices, bump: &RoadBump, wheel_hop: f64, c: Candidate) -> Result<Measured, String> {
    let d = decentralized(&plant.system, spec(c)?).map_err(|e| e.to_string())?;
    let cl = closed_loop(&plant.system, &plant.e, &d.controller).map_err(|e| e.to_string())?;
    let poles = eigenvalues(cl.a()).map_err(|e| e.to_string())?;
    let is_axis_pair = |p: &&halfcar_fmu::design::transfer::C64| (p.im.abs() - wheel_hop).abs() < 1e-2;
    let axis_pair = poles.iter().filter(is_axis_pair).map(|p| p.re.abs()).fold(0.0, f64::max);
    let abscissa = poles.iter().filter(|p| !is_axis_pair(p)).map(|p| p.re).fold(f64::NEG_INFINITY, f64::max);
    let road = cl.b().columns(2, 2).into_owned();
    let response = bump_response(cl.a(), &road, bump, END, SAMPLE).map_err(|e| e.to_string())?;
    let signal = |row: usize| response.output(cl.c().row(row).transpose().as_slice());
    let (x_b, phi, u1, u2) = (signal(0), signal(1), signal(2), signal(3));
    let mut mismatch: f64 = 0.0;
    for (i, y) in [&x_b, &phi].into_iter().enumerate() {
        let s = ideal(plant, &d, bump, i)?;
        let worst = s.iter().zip(y).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        mismatch = mismatch.max(worst / peak(&s));
    }
    let gain_reduction = d
        .margins
        .phase_crossovers
        .iter()
        .filter(|(w, g)| *g < 1.0 && d.margins.crossover.is_some_and(|wc| *w < wc))
        .map(|(_, g)| *g)
        .fold(0.0, f64::max);
    let fastest_pole =
        eigenvalues(d.siso_reduced.a()).map_err(|e| e.to_string())?.iter().map(|p| p.norm()).fold(0.0, f64::max);
    Ok(Measured {
        gamma_opt: d.search.gamma_opt,
        norm_over_gamma: d.design.closed_loop_norm / d.design.gamma,
        residual: d.design.x.relative_residual.max(d.design.y.relative_residual),
        order: d.controller.order(),
        crossover: d.margins.crossover.unwrap_or(f64::NAN),
        phase_margin: d.margins.phase_margin_deg.unwrap_or(f64::NAN),
        gain_reduction,
        fastest_pole,
        peak: [peak(&x_b), peak(&phi)],
        rms: [rms(&x_b), rms(&phi)],
        peak_u: [peak(&u1), peak(&u2)],
        mismatch,
        abscissa,
        axis_pair,
        step: largest_stable_step(plant, &d, wheel_hop),
    })
}

fn grid() -> Vec<Candidate> {
    let omegas = [1e2, 2e2, 3e2, 5e2, 7e2, 1e3, 2e3, 3e3, 5e3, 7e3, 1e4, 2e4, 3e4, 5e4, 7e4, 1e5, 2e5, 3e5];
    let mut out = Vec::new();
    for order in 1..=3 {
        for a in [1e-4, 1e-8] {
            for (wu, cutoff) in [(1e-11, 1e6), (1e-9, 1e12), (1e-7, 1e12), (1e-6, 1e12), (1e-5, 1e12)] {
                for omega_b in omegas {
                    out.push(Candidate { order, omega_b, a, wu, cutoff });
                }
            }
        }
    }
    out
}

fn si(v: f64, unit: &str) -> String {
    let prefixes = [(1e-15, "f"), (1e-12, "p"), (1e-9, "n"), (1e-6, "µ"), (1e-3, "m"), (1.0, ""), (1e3, "k")];
    let (scale, prefix) = prefixes.iter().rev().find(|(s, _)| v.abs() >= *s).copied().unwrap_or((1e-15, "f"));
    format!("{:.3} {prefix}{unit}", v / scale)
}

fn main() {
    let parameters = HalfCarParameters::default();
    let plant = parameters.matrices();
    let bump = RoadBump::from_block(&RoadBumpBlock::default(), parameters.b1 + parameters.b2);
    let wheel_hop = parameters.wheel_hop_frequency();
    let started = std::time::Instant::now();
    println!("| n | omega_B | A | Wu | reduced | gamma_opt | norm/gamma | Riccati res. | order | crossover | PM | gain down to | fastest pole | peak x_b | RMS x_b | RMS phi | peak u1 | S y_open vs MIMO | stable step | checks |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let mut results = Vec::new();
    for c in grid() {
        let reduced = if c.cutoff < 1e12 { "1e6" } else { "no" };
        let head = format!("| {} | {:.0e} | {:.0e} | {:.0e} | {reduced} |", c.order, c.omega_b, c.a, c.wu);
        match measure(&plant, &bump, wheel_hop, c) {
            Ok(m) => {
                println!(
                    "{head} {:.6} | {:.6} | {:.0e} | {} | {:.3e} | {:.1} | {} | {:.2e} | {} | {} | {} | {} | {:.1e} | {:.2e} | {} |",
                    m.gamma_opt,
                    m.norm_over_gamma,
                    m.residual,
                    m.order,
                    m.crossover,
                    m.phase_margin,
                    if m.gain_reduction > 0.0 { format!("{:.3}", m.gain_reduction) } else { "-".into() },
                    m.fastest_pole,
                    si(m.peak[0], "m"),
                    si(m.rms[0], "m"),
                    si(m.rms[1], "rad"),
                    si(m.peak_u[0], "N"),
                    m.mismatch,
                    m.step,
                    if m.checks() { "yes" } else { "**no**" }
                );
                results.push((c, m));
            }
            Err(e) => println!("{head} synthesis failed: {e} |||||||||||||||"),
        }
    }
    println!("\n{} weights in {:.0} s\n", grid().len(), started.elapsed().as_secs_f64());
    let checked: Vec<&(Candidate, Measured)> = results.iter().filter(|(_, m)| m.checks()).collect();
    let default_structure = |c: &Candidate| c.order == 1 && c.a == 1e-4 && c.wu == 1e-11;
    // Preset 1: the FMU's default design with omega_B raised, just enough for 0.1 mm.
    let p1 = checked
        .iter()
        .filter(|(c, m)| default_structure(c) && m.peak[0] < 1e-4)
        .min_by(|a, b| a.0.omega_b.total_cmp(&b.0.omega_b));
    // Presets 2 and 3 among the robust designs only: phase margin >= 45 degrees and no phase
    // crossover below the gain crossover (a conditionally stable loop goes unstable when its gain
    // drops, as it does when an actuator saturates), the largest stable step.
    let robust = |m: &Measured| m.phase_margin >= 45.0 && m.gain_reduction == 0.0;
    let largest_step = |a: &&&(Candidate, Measured), b: &&&(Candidate, Measured)| a.1.step.total_cmp(&b.1.step);
    // Preset 2: Table IV's RMS x_b and phi, both at or below.
    let p2 = checked
        .iter()
        .filter(|(_, m)| robust(m) && m.rms[0] <= TABLE_IV.0 && m.rms[1] <= TABLE_IV.1)
        .max_by(largest_step);
    let rules = [
        "the default's structure (n = 1, A = 1e-4, Wu = 1e-11, reduced at 1e6 rad/s), the smallest omega_B with peak |x_b| < 0.1 mm",
        "RMS x_b <= 8.4467e-11 m and RMS phi <= 2.498e-11 rad (Table IV), robust, the largest stable step",
    ];
    let mut stale = false;
    for (k, (found, rule)) in [p1, p2].into_iter().zip(rules).enumerate() {
        let number = k + 1;
        let Some((c, m)) = found else {
            println!("preset {number}: no weight of the grid meets: {rule}");
            stale = true;
            continue;
        };
        println!(
            "preset {number} ({}): {rule}: n = {}, omega_B = {:.0e}, A = {:.0e}, Wu = {:.0e}, reduction {}: peak x_b {}, RMS x_b {}, RMS phi {}, crossover {:.3e} rad/s, stable step {:.2e} s",
            PRESETS.get(k).map_or("?", |p| p.name),
            c.order,
            c.omega_b,
            c.a,
            c.wu,
            if c.cutoff < 1e12 { "at 1e6 rad/s" } else { "none" },
            si(m.peak[0], "m"),
            si(m.rms[0], "m"),
            si(m.rms[1], "rad"),
            m.crossover,
            m.step
        );
        let declared = preset(i32::try_from(number).unwrap_or(0));
        let same = declared.is_some_and(|p| {
            usize::try_from(p.ws_order).is_ok_and(|n| n == c.order)
                && p.ws_omega_b == c.omega_b
                && p.ws_a == c.a
                && p.wu == c.wu
                && p.reduction_cutoff == c.cutoff
        });
        if !same {
            println!("  the FMU's preset {number} is not this weight: update src/controllers/decentralized_hinf.rs");
            stale = true;
        }
    }
    if stale {
        std::process::exit(1);
    }
}
