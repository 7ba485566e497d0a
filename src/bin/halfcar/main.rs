//! `halfcar`: the main job. Loads the packaged FMUs from `fmu/` through their C ABI, runs the
//! road-bump scenario, prints the figures and writes the traces.

use halfcar_fmu::fmi2::variables::StartValue;
use halfcar_fmu::generated::halfcar::VARIABLES as PLANT_VARIABLES;
use halfcar_fmu::master::fmu::LoadedFmu;
use halfcar_fmu::master::{co_simulate, Scenario, Summary};
use std::path::PathBuf;
use std::time::Instant;

const HELP: &str = "\
halfcar: co-simulate the HalfCar FMU over the paper's road bump, loading fmu/*.fmu through
their FMI 2.0 C ABI (unzip, dlopen, fmi2* calls) like any importing tool.

USAGE: cargo run --release -- [OPTIONS]

OPTIONS:
  --fmu-dir DIR        where the packaged FMUs are (default: fmu)
  --out DIR            where to write the CSV traces (default: results)
  --step SECONDS       communication step (default: 0.001)
  --end SECONDS        end time (default: 10)
  --speed M_PER_S      vehicle speed (default: 16.6667, i.e. 60 km/h)
  --bump-height M      bump height H (default: 0.1)
  --bump-length M      bump length L (default: 0.5)
  -h, --help           this text
";

struct Options {
    fmu_dir: PathBuf,
    out: PathBuf,
    step: f64,
    end: f64,
    plant_parameters: Vec<(String, f64)>,
}

fn parse(args: &[String]) -> Result<Option<Options>, String> {
    let mut options =
        Options { fmu_dir: "fmu".into(), out: "results".into(), step: 1e-3, end: 10.0, plant_parameters: Vec::new() };
    let mut i = 0;
    while i < args.len() {
        let flag = args[i].as_str();
        if flag == "-h" || flag == "--help" {
            return Ok(None);
        }
        let value = args.get(i + 1).ok_or_else(|| format!("{flag} needs a value (see --help)"))?;
        let number = || value.parse::<f64>().map_err(|_| format!("{flag}: '{value}' is not a number"));
        match flag {
            "--fmu-dir" => options.fmu_dir = value.into(),
            "--out" => options.out = value.into(),
            "--step" => options.step = number()?,
            "--end" => options.end = number()?,
            "--speed" => options.plant_parameters.push(("speed".into(), number()?)),
            "--bump-height" => options.plant_parameters.push(("bump_height".into(), number()?)),
            "--bump-length" => options.plant_parameters.push(("bump_length".into(), number()?)),
            _ => return Err(format!("unknown option {flag} (see --help)")),
        }
        i += 2;
    }
    if !(options.step > 0.0 && options.end > options.step) {
        return Err(format!("--step {} must be positive and below --end {}", options.step, options.end));
    }
    Ok(Some(options))
}

/// A plant parameter as the run uses it: the override, else the modelDescription default.
fn plant_parameter(options: &Options, name: &str) -> f64 {
    if let Some((_, v)) = options.plant_parameters.iter().rev().find(|(n, _)| n == name) {
        return *v;
    }
    match PLANT_VARIABLES.iter().find(|v| v.name == name).and_then(|v| v.start.clone()) {
        Some(StartValue::Real(v)) => v,
        _ => f64::NAN,
    }
}

fn run(options: &Options) -> Result<(), String> {
    std::fs::create_dir_all(&options.out).map_err(|e| format!("{}: {e}", options.out.display()))?;
    let scenario = Scenario { step: options.step, end_time: options.end, plant_parameters: options.plant_parameters.clone() };
    let plant_path = options.fmu_dir.join("HalfCar.fmu");
    let plant = LoadedFmu::load(&plant_path)?;
    println!(
        "bump: H = {} m, L = {} m, v = {:.3} m/s ({:.1} km/h), front wheel at t = {} s; step {} s, end {} s",
        plant_parameter(options, "bump_height"),
        plant_parameter(options, "bump_length"),
        plant_parameter(options, "speed"),
        plant_parameter(options, "speed") * 3.6,
        plant_parameter(options, "bump_time"),
        options.step,
        options.end
    );
    let started = Instant::now();
    let trace = co_simulate(&plant, None, &scenario)?;
    let elapsed = started.elapsed();
    let summary = Summary::of(&trace, |name| plant_parameter(options, name))?;
    let csv = options.out.join("open_loop.csv");
    std::fs::write(&csv, trace.to_csv()).map_err(|e| format!("{}: {e}", csv.display()))?;

    println!("\nopen loop ({} communication steps in {:.1} ms, trace in {})", trace.time.len() - 1, elapsed.as_secs_f64() * 1e3, csv.display());
    println!("  peak |x_b|                  {:.4} mm at t = {:.3} s", summary.peak_x_b * 1e3, summary.peak_x_b_time);
    println!("  peak |phi|                  {:.4} mrad at t = {:.3} s", summary.peak_phi * 1e3, summary.peak_phi_time);
    println!("  RMS x_b, phi (0..end)       {:.4} mm, {:.4} mrad", summary.rms_x_b * 1e3, summary.rms_phi * 1e3);
    println!("  2% settling of x_b          t = {:.3} s", summary.settling_time);
    println!(
        "  peak suspension travel      front {:.2} mm, rear {:.2} mm",
        summary.peak_suspension_travel_front * 1e3,
        summary.peak_suspension_travel_rear * 1e3
    );
    println!(
        "  peak tyre extension         front {:.2} mm (static {:.2} mm{}), rear {:.2} mm (static {:.2} mm{})",
        summary.peak_tyre_extension_front * 1e3,
        summary.static_tyre_deflection_front * 1e3,
        if summary.front_tyre_lifts_off() { ": LIFTS OFF" } else { "" },
        summary.peak_tyre_extension_rear * 1e3,
        summary.static_tyre_deflection_rear * 1e3,
        if summary.rear_tyre_lifts_off() { ": LIFTS OFF" } else { "" }
    );
    println!("  body acceleration           peak {:.3} m/s^2, RMS {:.4} m/s^2", summary.peak_a_b, summary.rms_a_b);
    println!(
        "\nThe paper (Fig. 3) says the uncontrolled body moves \"approximately 7 cm\" over this bump; the\n\
         model it prints gives {:.2} mm, about {:.0} times less (see README).",
        summary.peak_x_b * 1e3,
        0.07 / summary.peak_x_b
    );
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match parse(&args) {
        Ok(None) => print!("{HELP}"),
        Ok(Some(options)) => {
            if let Err(e) = run(&options) {
                eprintln!("halfcar: {e}");
                std::process::exit(1);
            }
        }
        Err(e) => {
            eprintln!("halfcar: {e}");
            std::process::exit(2);
        }
    }
}
