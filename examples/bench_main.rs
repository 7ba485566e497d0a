//! Benchmark of the main job (not a test): `cargo run --release --example bench_main`.
//!
//! 1. Wall time of the whole default main job (`target/release/halfcar`, every FMU in fmu/, 10 s
//!    bump, default steps, plots included), best of `--repeat` runs (default 1).
//! 2. Per FMU, the cost of one fmi2DoStep through the C ABI at the main job's step for it (its
//!    DefaultExperiment), with the inputs held (controllers: a small constant error), over the
//!    10 s scenario (the plant: its steps across the bump included), single-threaded; and the cost
//!    of one whole communication point of the closed loop as the main job runs it (values and
//!    first-order derivatives both ways, two doSteps), single-threaded.
//!
//! Prints a Markdown table for docs/BENCHMARKS.md, with `nproc` and the first lines of `lscpu`.

use halfcar_fmu::master::fmu::LoadedFmu;
use halfcar_fmu::master::{default_step, run_bump, Coupling, Scenario};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn shell(command: &str) -> String {
    Command::new("sh")
        .args(["-c", command])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_default()
}

/// Seconds per fmi2DoStep of `fmu` at step `h` over [0, end] (inputs held at their set values).
fn do_step_cost(path: &Path, h: f64, end: f64) -> Result<(f64, usize), String> {
    let fmu = LoadedFmu::load(path)?;
    let mut slave = fmu.instantiate("bench")?;
    slave.initialize(0.0, &[])?;
    let inputs: Vec<(String, u32)> = fmu
        .description
        .all
        .iter()
        .filter(|v| v.causality == "input")
        .map(|v| (v.name.clone(), v.value_reference))
        .collect();
    // A controller sees a small error (1 mm, 1 mrad); the plant gets no force (the bump drives it).
    let values: Vec<f64> = inputs.iter().map(|(n, _)| if n == "x_b" || n == "phi" { 1e-3 } else { 0.0 }).collect();
    let references: Vec<u32> = inputs.iter().map(|(_, r)| *r).collect();
    slave.set(&references, &values)?;
    let steps = (end / h).round() as usize;
    let started = Instant::now();
    for k in 0..steps {
        slave.do_step(k as f64 * h, h)?;
    }
    let seconds = started.elapsed().as_secs_f64();
    slave.terminate()?;
    Ok((seconds / steps as f64, steps))
}

/// Seconds per fmi2GetReal of every output of `fmu` at once, after initialization.
fn get_outputs_cost(path: &Path) -> Result<(f64, usize), String> {
    let fmu = LoadedFmu::load(path)?;
    let mut slave = fmu.instantiate("bench")?;
    slave.initialize(0.0, &[])?;
    let names: Vec<&str> = fmu.description.outputs.iter().map(String::as_str).collect();
    let references = slave.references(&names)?;
    let mut values = vec![0.0; references.len()];
    let calls = 200_000;
    let started = Instant::now();
    for _ in 0..calls {
        slave.get(&references, &mut values)?;
    }
    let seconds = started.elapsed().as_secs_f64();
    slave.terminate()?;
    Ok((seconds / f64::from(calls), references.len()))
}

fn main() -> Result<(), String> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let fmu_dir = root.join("fmu");
    let binary = root.join("target").join("release").join("halfcar");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let repeat: usize = match args.iter().position(|a| a == "--repeat") {
        Some(i) => args.get(i + 1).and_then(|v| v.parse().ok()).ok_or("--repeat needs a whole number")?,
        None => 1,
    };
    if !binary.is_file() {
        return Err(format!("{} missing: run `cargo build --release` first", binary.display()));
    }
    println!("machine: nproc = {}", shell("nproc").trim());
    for line in shell("lscpu | head -n 16").lines() {
        println!("    {line}");
    }

    let out = std::env::temp_dir().join(format!("halfcar-bench-{}", std::process::id()));
    let mut best = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        if repeat == 0 {
            break;
        }
        let started = Instant::now();
        let status = Command::new(&binary)
            .args(["--out"])
            .arg(&out)
            .current_dir(&root)
            .stdout(std::process::Stdio::null())
            .status()
            .map_err(|e| format!("{}: {e}", binary.display()))?;
        if !status.success() {
            return Err("the main job failed".into());
        }
        best = best.min(started.elapsed().as_secs_f64());
    }
    let _ = std::fs::remove_dir_all(&out);
    println!("\nmain job, default run (`cargo run --release` after the build): {best:.1} s wall (best of {repeat})\n");

    let mut names: Vec<String> = std::fs::read_dir(&fmu_dir)
        .map_err(|e| format!("{}: {e}", fmu_dir.display()))?
        .filter_map(std::result::Result::ok)
        .filter_map(|e| {
            e.path()
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .filter(|_| e.path().extension().is_some_and(|x| x == "fmu"))
        })
        .collect();
    names.sort();
    println!(
        "| FMU | step h | fmi2DoStep (µs) | fmi2GetReal of all outputs (µs) | loop, one communication point (µs) | loop, 10 s run (s) | of which initialization (s) |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    let plant = fmu_dir.join("HalfCar.fmu");
    for name in &names {
        let controller = (name != "HalfCar").then_some(name.as_str());
        let h = default_step(&fmu_dir.join(format!("{name}.fmu")))?;
        let end = 10.0;
        let (cost, _) = do_step_cost(&fmu_dir.join(format!("{name}.fmu")), h, end)?;
        let (get, outputs) = get_outputs_cost(&fmu_dir.join(format!("{name}.fmu")))?;
        let (point, total, initialization) = match controller {
            None => ("-".to_string(), "-".to_string(), "-".to_string()),
            Some(c) => {
                let plant_fmu = LoadedFmu::load(&plant)?;
                let controller_fmu = LoadedFmu::load(&fmu_dir.join(format!("{c}.fmu")))?;
                // The whole run, and the same run 10 times shorter: their difference is the
                // stepping alone, without loading, initialization (the design) and finishing.
                let time_run = |end_time: f64| -> Result<(f64, usize), String> {
                    let scenario = Scenario {
                        step: h,
                        coupling: Coupling::Interpolate,
                        end_time,
                        plant_parameters: Vec::new(),
                        controller_parameters: Vec::new(),
                        record_every: 1000,
                    };
                    let started = Instant::now();
                    let run = run_bump(&plant_fmu, Some(&controller_fmu), &scenario, |_| 1.0)?;
                    Ok((started.elapsed().as_secs_f64(), run.steps))
                };
                let (seconds, steps) = time_run(end)?;
                let (short, short_steps) = time_run(end / 10.0)?;
                let per_point = (seconds - short) / (steps - short_steps).max(1) as f64;
                let initialization = (seconds - per_point * steps as f64).max(0.0);
                (format!("{:.2}", per_point * 1e6), format!("{seconds:.2}"), format!("{initialization:.2}"))
            }
        };
        println!(
            "| {name} | {h:e} s | {:.2} | {:.2} ({outputs}) | {point} | {total} | {initialization} |",
            cost * 1e6,
            get * 1e6
        );
    }
    Ok(())
}
