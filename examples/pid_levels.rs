//! The search behind the DecentralizedPID preset (docs/LEVELS.md): the smallest peak |x_b| over the
//! paper's bump that a decentralized PID with a derivative filter reaches on this plant under a
//! robustness floor, in continuous time.
//!
//! Run: `cargo run --release --example pid_levels` (a few minutes; prints Markdown).
//!
//! The controller is the FMU's: C_i(s) = K_i (s + z1)(s + z2) / (s (s + N)), K_i set so that
//! |G_ii C_i| = 1 at w_c,i (`design::pid::decentralized`, DESIGNS.md section 4). Over a grid of
//! (z1, z2, N, w_c1, w_c2), a design passes the floor when
//!
//! - the MIMO closed loop with the linear plant is stable;
//! - with the loop broken at either plant input (the other loop closed, `design::analysis::analyze`),
//!   every gain crossover in 1e-3 .. 1e6 rad/s has a phase margin of at least [`PM_FLOOR`] degrees;
//! - the closed-loop pole nearest j sqrt(k_tf / m_wf) is no less damped than the open loop's pole
//!   nearest it (the front wheel hop, zeta = c_sf / (2 sqrt((k_sf + k_tf) m_wf)) about 0.28).
//!
//! For each design that passes, the exact response of the MIMO closed loop to the bump of eq. (1)
//! (`design::bump::bump_response`, 0 .. 10 s every 1 ms) gives peak |x_b|, |phi|, |u1|, |u2|. The
//! table lists, per crossover pair, the design of the grid with the smallest peak |x_b|; the preset
//! is the smallest overall. The example exits 1 when the FMU's preset is not that design.

use halfcar_fmu::controllers::decentralized_pid::PRESET;
use halfcar_fmu::design::analysis::{analyze, analyze_poles, damping_ratio, nearest_pole};
use halfcar_fmu::design::bump::bump_response;
use halfcar_fmu::design::linalg::eigenvalues;
use halfcar_fmu::design::pid::decentralized;
use halfcar_fmu::design::transfer::C64;
use halfcar_fmu::generated::blocks::RoadBump as RoadBumpBlock;
use halfcar_fmu::halfcar::road::RoadBump;
use halfcar_fmu::halfcar::{HalfCarMatrices, HalfCarParameters};

/// Smallest phase margin accepted at any gain crossover of either broken loop, degrees.
const PM_FLOOR: f64 = 30.0;
const END: f64 = 10.0;
const SAMPLE: f64 = 1e-3;

#[derive(Clone, Copy, Debug)]
struct Candidate {
    z1: f64,
    z2: f64,
    n: f64,
    w_c1: f64,
    w_c2: f64,
}

struct Measured {
    phase_margin: f64,
    wheel_hop_damping: f64,
    peak: [f64; 4],
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// The floor's figures, None when the design fails it (or fails to design).
fn robust(plant: &HalfCarMatrices, wheel_hop: f64, open_damping: f64, c: Candidate) -> Option<(f64, f64)> {
    let d = decentralized(&plant.system, c.z1, c.z2, c.n, c.w_c1, c.w_c2).ok()?;
    // poles first: the margin sweep is the costly part, and most of the grid fails on the poles
    let poles = analyze_poles(&plant.system, &plant.e, &d.controller, wheel_hop).ok()?;
    if !poles.stable() || poles.near_wheel_hop_damping < open_damping {
        return None;
    }
    let a = analyze(&plant.system, &plant.e, &d.controller, wheel_hop).ok()?;
    let mut worst = f64::INFINITY;
    for m in &a.input_margins {
        if m.margins.gain_crossovers.is_empty() {
            return None;
        }
        worst = m.margins.gain_crossovers.iter().map(|(_, pm)| *pm).fold(worst, f64::min);
    }
    (worst >= PM_FLOOR).then_some((worst, a.near_wheel_hop_damping))
}

fn measure(
    plant: &HalfCarMatrices,
    bump: &RoadBump,
    wheel_hop: f64,
    open_damping: f64,
    c: Candidate,
) -> Option<Measured> {
    let (phase_margin, wheel_hop_damping) = robust(plant, wheel_hop, open_damping, c)?;
    let d = decentralized(&plant.system, c.z1, c.z2, c.n, c.w_c1, c.w_c2).ok()?;
    let cl = halfcar_fmu::design::interconnect::closed_loop(&plant.system, &plant.e, &d.controller).ok()?;
    let road = cl.b().columns(2, 2).into_owned();
    let r = bump_response(cl.a(), &road, bump, END, SAMPLE).ok()?;
    let signal = |row: usize| peak(&r.output(cl.c().row(row).transpose().as_slice()));
    Some(Measured { phase_margin, wheel_hop_damping, peak: [signal(0), signal(1), signal(2), signal(3)] })
}

fn logspace(from: f64, to: f64, count: usize) -> Vec<f64> {
    let (a, b) = (from.log10(), to.log10());
    (0..count).map(|k| 10f64.powf(a + (b - a) * k as f64 / (count - 1) as f64)).collect()
}

fn main() {
    let parameters = HalfCarParameters::default();
    let plant = parameters.matrices();
    let bump = RoadBump::from_block(&RoadBumpBlock::default(), parameters.b1 + parameters.b2);
    let wheel_hop = parameters.wheel_hop_frequency();
    let open_poles = eigenvalues(plant.system.a()).expect("the plant's poles");
    let open = nearest_pole(&open_poles, C64::new(0.0, wheel_hop)).expect("an open-loop pole");
    let open_damping = damping_ratio(open);
    println!(
        "Open loop: pole nearest j{wheel_hop:.2} is {:.3} {:+.3}j, zeta {open_damping:.4}; floor: stable, PM >= {PM_FLOOR} deg at every crossover of both broken loops, wheel-hop zeta >= {open_damping:.4}\n",
        open.re, open.im
    );
    let started = std::time::Instant::now();
    let crossovers = logspace(3.0, 3000.0, 16);
    let zeros = [0.1, 0.3, 1.0, 3.0, 10.0, 30.0];
    let ratios = [2.0, 5.0, 20.0];
    let filters = [100.0, 300.0, 1000.0, 3000.0, 1e4];
    let mut best: Option<(Candidate, Measured)> = None;
    let mut tried = 0usize;
    let mut passed = 0usize;
    println!("| w_c1 | w_c2 | z1 | z2 | N | worst PM | wheel-hop zeta | peak x_b | peak phi | peak u1 | peak u2 |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for &w_c1 in &crossovers {
        for &w_c2 in &crossovers {
            let mut cell: Option<(Candidate, Measured)> = None;
            for &z1 in &zeros {
                for &ratio in &ratios {
                    for &n in &filters {
                        let c = Candidate { z1, z2: z1 * ratio, n, w_c1, w_c2 };
                        tried += 1;
                        if let Some(m) = measure(&plant, &bump, wheel_hop, open_damping, c) {
                            passed += 1;
                            if cell.as_ref().is_none_or(|(_, b)| m.peak[0] < b.peak[0]) {
                                cell = Some((c, m));
                            }
                        }
                    }
                }
            }
            if let Some((c, m)) = cell {
                println!(
                    "| {:.3e} | {:.3e} | {} | {} | {:.0e} | {:.1} | {:.4} | {:.1} µm | {:.1} µrad | {:.0} N | {:.0} N |",
                    c.w_c1,
                    c.w_c2,
                    c.z1,
                    c.z2,
                    c.n,
                    m.phase_margin,
                    m.wheel_hop_damping,
                    m.peak[0] * 1e6,
                    m.peak[1] * 1e6,
                    m.peak[2],
                    m.peak[3]
                );
                if best.as_ref().is_none_or(|(_, b)| m.peak[0] < b.peak[0]) {
                    best = Some((c, m));
                }
            }
        }
    }
    println!("\n{tried} designs, {passed} pass the floor, in {:.0} s\n", started.elapsed().as_secs_f64());
    let Some((c, m)) = best else {
        println!("no design of the grid passes the floor");
        std::process::exit(1);
    };
    println!(
        "best: z1 = {}, z2 = {}, N = {:.0e}, w_c1 = {:.4e}, w_c2 = {:.4e}: peak x_b {:.1} µm, phi {:.1} µrad, u1 {:.0} N, u2 {:.0} N, worst PM {:.1} deg, wheel-hop zeta {:.4}",
        c.z1, c.z2, c.n, c.w_c1, c.w_c2, m.peak[0] * 1e6, m.peak[1] * 1e6, m.peak[2], m.peak[3], m.phase_margin, m.wheel_hop_damping
    );
    let close = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-3;
    let same = close(PRESET.z1, c.z1)
        && close(PRESET.z2, c.z2)
        && close(PRESET.n, c.n)
        && close(PRESET.w_c1, c.w_c1)
        && close(PRESET.w_c2, c.w_c2);
    if !same {
        println!("the FMU's preset is not this design: update src/controllers/decentralized_pid.rs");
        std::process::exit(1);
    }
}
