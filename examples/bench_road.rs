//! Benchmark (not a test): the time to generate 1 km of ISO 8608 class C road (seed 1, the
//! default 1/32 m resolution and standard band), and the cost of one evaluation of h and dh/dx
//! of that road, of a measured-table road and of the cosine bump.
//! Run: cargo run --release --example bench_road [-- --repeat N]
//!
//! `--dump DIR` writes DIR/iso8608_<class>.csv (x, h) of the 8192 m profiles of the PSD test
//! (class X with seed index + 1), for tests/reference/ride/iso8608_welch_check.py.

use halfcar_fmu::design::ride::iso8608::{Iso8608Road, RoadClass};
use halfcar_fmu::design::ride::road::{CosineBump, Profile, TableProfile};
use std::io::Write;
use std::time::Instant;

fn seconds<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    let start = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(f());
    }
    start.elapsed().as_secs_f64() / reps as f64
}

/// Nanoseconds per call of `height_and_slope` over `count` distances spread over [0, span).
fn evaluation_ns(profile: &dyn Profile, span: f64, count: usize) -> f64 {
    let xs: Vec<f64> = (0..count).map(|k| (k as f64 * 0.618_033_988_749_895 % 1.0) * span).collect();
    let start = Instant::now();
    let mut sum = 0.0;
    for x in &xs {
        let (h, s) = profile.height_and_slope(*x);
        sum += h + s;
    }
    std::hint::black_box(sum);
    start.elapsed().as_secs_f64() / count as f64 * 1e9
}

fn dump(dir: &str) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{dir}: {e}"))?;
    for (i, class) in RoadClass::ALL.iter().enumerate() {
        let road = Iso8608Road::new(*class, i as u64 + 1, 8192.0);
        let profile = road.generate()?;
        let path = format!("{dir}/iso8608_{}.csv", class.letter());
        let mut file = std::io::BufWriter::new(std::fs::File::create(&path).map_err(|e| format!("{path}: {e}"))?);
        for (j, h) in profile.heights().iter().enumerate() {
            writeln!(file, "{},{h:e}", j as f64 * road.step).map_err(|e| format!("{path}: {e}"))?;
        }
        println!("wrote {path}");
    }
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    if let Some(dir) = value("--dump") {
        if let Err(e) = dump(&dir) {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
        return;
    }
    let repeat: usize = value("--repeat").and_then(|r| r.parse().ok()).unwrap_or(20);
    let road = Iso8608Road::new(RoadClass::C, 1, 1000.0);
    let generate = seconds(repeat, || road.generate().map(|p| p.heights().len()));
    let Ok(profile) = road.generate() else {
        eprintln!("error: the ISO road could not be generated");
        std::process::exit(1);
    };
    println!(
        "ISO 8608 class C, 1 km (K = {} samples of {} m, {} lines): generate {:.2} ms (mean of {repeat})",
        profile.heights().len(),
        road.step,
        road.lines().map_or(0, |l| l.len()),
        generate * 1e3
    );
    let n = 10_000_000;
    println!("h and dh/dx, ISO road (uniform Hermite): {:.1} ns per evaluation", evaluation_ns(&profile, 1000.0, n));
    let xs: Vec<f64> = (0..1000).map(|k| f64::from(k) * 0.1).collect();
    let hs: Vec<f64> = xs.iter().map(|x| 0.01 * (x * 1.3).sin()).collect();
    if let Ok(table) = TableProfile::new(xs, hs) {
        println!(
            "h and dh/dx, 1000-row table (binary search + Hermite): {:.1} ns per evaluation",
            evaluation_ns(&table, 100.0, n)
        );
    }
    if let Ok(bump) = CosineBump::new(0.1, 0.5, 0.0) {
        println!("h and dh/dx, cosine bump: {:.1} ns per evaluation", evaluation_ns(&bump, 0.5, n));
    }
}
