//! `halfcar`: the main job. Loads the packaged FMUs from `fmu/` through their C ABI, runs the
//! road-bump scenario for the open loop and every controller FMU found there, prints a table like
//! the paper's Tables III and IV with the physics beside it, and writes traces, the table (CSV,
//! JSON, Markdown) and plots.

mod html;
mod paper;
mod plots;
mod report;
mod roads;
mod vehicle;

use halfcar_fmu::design::analysis::{damping_ratio, nearest_pole};
use halfcar_fmu::design::linalg::eigenvalues;
use halfcar_fmu::design::ride::response::RideResponse;
use halfcar_fmu::design::transfer::C64;
use halfcar_fmu::fmi2::variables::StartValue;
use halfcar_fmu::generated::halfcar::VARIABLES as PLANT_VARIABLES;
use halfcar_fmu::halfcar::parameters::HalfCarParameters;
use halfcar_fmu::interface::fmus::ALL as DECLARED_FMUS;
use halfcar_fmu::master::fmu::{FmuCache, ModelDescription};
use halfcar_fmu::master::{default_step, run_bump, Coupling, Run, Scenario};
use roads::RoadOutcome;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;
use vehicle::Vehicle;

/// The command-line help. The step table is read from each FMU's declared DefaultExperiment
/// (`src/interface/fmus.rs`), the one place a default step is stated.
fn help() -> String {
    let mut steps = String::new();
    for fmu in DECLARED_FMUS {
        let plant = fmu.model_identifier == "HalfCar";
        let run = if plant { "open loop (HalfCar)" } else { fmu.model_identifier };
        let note = if plant { "the plant alone: its step is exact for any h" } else { "" };
        let line = format!("  {run:<30} {:<9} {note}", format!("{:e} s", fmu.default_experiment.step_size));
        steps.push_str(line.trim_end());
        steps.push('\n');
    }
    let road_options = roads::help();
    format!(
        "\
halfcar: co-simulate the HalfCar FMU over the paper's road bump, open loop and in closed loop
with every controller FMU in fmu/, loading the .fmu files through their FMI 2.0 C ABI (unzip,
dlopen, fmi2* calls) like any importing tool; then every loop over an ISO 8608 class C road
(Road.fmu). Prints a table like the paper's Tables III/IV with the paper's own figures and the
physics beside it, and the ride table of the road; writes traces, the tables and plots to the
output folder.

USAGE: cargo run --release -- [OPTIONS]

OPTIONS:
  --controllers A,B    controller FMUs to run, by model identifier (fmu/<A>.fmu); 'none': the open
                       loop only (default: every .fmu in --fmu-dir except HalfCar and Road)
  --no-open-loop       skip the open-loop run
  --step SECONDS       one communication step for every run (default: per FMU, see below)
  --hold               hold every input over a step (zero-order hold) instead of passing first-order
                       input derivatives (fmi2GetRealOutputDerivatives -> fmi2SetRealInputDerivatives)
                       on every connection where both FMUs declare them; for comparison
  --end SECONDS        end time (default: 10)
  --speed M_PER_S      vehicle speed in m/s (default: 16.6667, i.e. 60 km/h)
  --bump-height M      bump height H (default: 0.1; negative: a pothole)
  --bump-length M      bump length L along the road (default: 0.5)
  --bump-time SECONDS  time at which the front wheel meets the bump (default: 3)
  --out DIR            output folder (default: results)
  --record SECONDS     sampling interval of the written traces and plots (default: 0.001, or the
                       step if larger; the table uses every communication point)
  --jobs N             runs in parallel (default: the number of CPUs)
{road_options}  --report FILE        also write one self-contained HTML page (plots inline, no network) with
                       every table, the bump and road traces and the transmissibility of every
                       loop (with the road runs, even after --no-roads)
  --no-plots           write no PNG
  --vehicle V          paper: the paper's linear plant; physical: the honest vehicle (unilateral
                       tyres, bump stops, actuators saturating at their force limits, every
                       controller limited to the same forces with anti-windup; docs/VEHICLE.md);
                       both (default): the paper's first, then the honest one
  --fmu-dir DIR        where the packaged FMUs are (default: fmu)
  --set FMU.NAME=VALUE a parameter of one FMU (Real, or Integer such as DecentralizedHinf.preset=2),
                       set before its initialization; repeatable. HalfCar.NAME sets a plant
                       parameter, which the controllers that share it get too (like --speed)
  -h, --help           this text

DEFAULT COMMUNICATION STEPS: the DefaultExperiment stepSize of the controller FMU (of HalfCar for the
open loop). For this crate's controllers it is the largest step of the series 1, 2, 5 x 10^k s at
which this master, passing input derivatives, keeps x_b, phi, u1 and u2 within 1 % of the loop's
continuous-time reference (peaks and traces) and every figure of the table within 1 % of its
converged value (tests/python/test_default_steps.py):
{steps}  any other controller FMU       its own DefaultExperiment stepSize
With --hold the same steps are used unless --step is given. Holding the inputs needs steps 5 to 250
times smaller for the same accuracy (docs/MAIN_JOB.md): its sampling error is first order in the
step, with input derivatives second order.

OUTPUT (in --out):
  table.csv, table.json, table.md   the figures below, one row per run (full precision in CSV/JSON)
  roads.md, roads.json              the ride figures of every road run (docs/RIDE.md)
  transmissibility.json             the frequency responses of the linear loops
  <run>.csv                         trace: time, every plant output, u1, u2 (open loop: open_loop.csv)
  <run>.png                         x_b, phi, u1, u2 over time
  overlay.png                       |x_b| and |phi| of every run, log scale
  physical/                         the same files for the honest vehicle, and <run>_vehicle.png:
                                    tyre forces against zero, suspension travel against the stops

FIGURES: peaks are of |.| over every communication point; RMS over the run from t = 0 (the
paper's \"RMSE\": the reference is zero). Required power: peak over time of
|u1 s_f'| + |u2 s_r'| with the suspension deflection rates s_f' = v_b - b1 phi_dot - v_f,
s_r' = v_b + b2 phi_dot - v_r. 2 % settling: last time |x_b| > 2 % of its peak. Tyre lift-off:
the tyre extends beyond its static compression. zeta: damping ratio of the closed-loop pole nearest
47.9j (the controller's wheel_hop_damping; open loop: from the plant's A). End: max over the last
second of |x_f| and |u1|.
"
    )
}

pub struct Options {
    fmu_dir: PathBuf,
    out: PathBuf,
    step: Option<f64>,
    pub coupling: Coupling,
    end: f64,
    record: f64,
    controllers: Option<Vec<String>>,
    open_loop: bool,
    plots: bool,
    jobs: usize,
    plant_parameters: Vec<(String, f64)>,
    /// --set: (controller model identifier, parameter, value).
    controller_parameters: Vec<(String, String, f64)>,
    road: roads::RoadOptions,
    report: Option<PathBuf>,
    vehicles: Vec<Vehicle>,
}

fn parse(args: &[String]) -> Result<Option<Options>, String> {
    let mut options = Options {
        fmu_dir: "fmu".into(),
        out: "results".into(),
        step: None,
        coupling: Coupling::Interpolate,
        end: 10.0,
        record: 1e-3,
        controllers: None,
        open_loop: true,
        plots: true,
        jobs: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        plant_parameters: Vec::new(),
        controller_parameters: Vec::new(),
        road: roads::RoadOptions::default(),
        report: None,
        vehicles: vec![Vehicle::Paper, Vehicle::Physical],
    };
    let mut i = 0;
    while i < args.len() {
        let flag = args[i].as_str();
        match flag {
            "-h" | "--help" => return Ok(None),
            "--no-open-loop" => {
                options.open_loop = false;
                i += 1;
                continue;
            }
            "--no-plots" => {
                options.plots = false;
                i += 1;
                continue;
            }
            "--hold" => {
                options.coupling = Coupling::Hold;
                i += 1;
                continue;
            }
            "--roads" => {
                options.road.all();
                i += 1;
                continue;
            }
            "--no-roads" => {
                options.road.enabled = false;
                i += 1;
                continue;
            }
            _ => {}
        }
        if !VALUE_OPTIONS.contains(&flag) && !roads::VALUE_OPTIONS.contains(&flag) {
            return Err(format!("unknown option {flag} (see --help)"));
        }
        let value = args.get(i + 1).ok_or_else(|| format!("{flag} needs a value (see --help)"))?;
        let number = || match value.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!("{flag}: '{value}' is not a number")),
        };
        match flag {
            "--fmu-dir" => options.fmu_dir = value.into(),
            "--out" => options.out = value.into(),
            "--step" => options.step = Some(number()?),
            "--end" => options.end = number()?,
            "--record" => options.record = number()?,
            "--jobs" => {
                options.jobs = value.parse().map_err(|_| format!("--jobs: '{value}' is not a whole number"))?;
            }
            "--controllers" => {
                let names: Vec<String> = value
                    .split(',')
                    .map(|s| s.trim().trim_end_matches(".fmu").to_string())
                    .filter(|s| !s.is_empty())
                    .collect();
                options.controllers = Some(if names == ["none"] { Vec::new() } else { names });
            }
            "--speed" => options.plant_parameters.push(("speed".into(), number()?)),
            "--bump-height" => options.plant_parameters.push(("bump_height".into(), number()?)),
            "--bump-length" => options.plant_parameters.push(("bump_length".into(), number()?)),
            "--bump-time" => options.plant_parameters.push(("bump_time".into(), number()?)),
            "--set" => {
                let (fmu, name, v) = parse_setting(value)?;
                if fmu == "HalfCar" {
                    options.plant_parameters.push((name, v));
                } else {
                    options.controller_parameters.push((fmu, name, v));
                }
            }
            "--report" => {
                options.report = Some(value.into());
                options.road.enabled = true;
            }
            "--vehicle" => options.vehicles = Vehicle::parse(value)?,
            _ => match roads::parse_flag(&mut options.road, flag, value) {
                Some(result) => result?,
                None => return Err(format!("unknown option {flag} (see --help)")),
            },
        }
        i += 2;
    }
    if options.report.is_some() {
        options.road.enabled = true;
    }
    // The plant's own checks (its declared ranges), once here rather than once per run.
    for (name, value) in &options.plant_parameters {
        if let Some(variable) = PLANT_VARIABLES.iter().find(|v| v.name == name) {
            variable.check_range(*value).map_err(|e| format!("--{}: {e}", name.replace('_', "-")))?;
        }
    }
    if let Some(step) = options.step {
        if !(step > 0.0 && step < options.end) {
            return Err(format!("--step {step} must be positive and below --end {}", options.end));
        }
    }
    if options.end <= 0.0 {
        return Err(format!("--end {} must be positive", options.end));
    }
    if options.record <= 0.0 {
        return Err(format!("--record {} must be positive", options.record));
    }
    if options.jobs == 0 {
        return Err("--jobs must be at least 1".into());
    }
    Ok(Some(options))
}

/// The options that take a value.
const VALUE_OPTIONS: [&str; 14] = [
    "--fmu-dir",
    "--vehicle",
    "--report",
    "--set",
    "--out",
    "--step",
    "--end",
    "--record",
    "--jobs",
    "--controllers",
    "--speed",
    "--bump-height",
    "--bump-length",
    "--bump-time",
];

/// The most communication steps of one run: the master keeps |x_b| of every step (8 bytes each)
/// for the settling time, so this bounds its memory (160 MB).
pub const MAX_STEPS: f64 = 2e7;
/// The most rows of one run's trace (about 40 Reals each: 320 MB).
const MAX_RECORDED: f64 = 1e6;
/// The longest communication step that resolves the bump: a tenth of the time a wheel is on it.
const BUMP_SAMPLES: f64 = 10.0;

/// Refuses runs whose memory would not be bounded, and returns the warnings on runs whose table
/// cannot mean what it says (undersampled bump, bump outside the run), with whether the bump is
/// undersampled.
fn check_runs(options: &Options, jobs: &[Option<String>]) -> Result<(Vec<String>, bool), String> {
    let steps: Vec<f64> = jobs.iter().map(|job| step_for(options, job.as_deref()).0).collect();
    let smallest = steps.iter().copied().fold(f64::INFINITY, f64::min);
    let largest = steps.iter().copied().fold(0.0, f64::max);
    let end = options.end;
    if end / smallest > MAX_STEPS {
        return Err(format!(
            "--end {end} s at a step of {smallest} s is {:.3e} communication steps per run: at most {MAX_STEPS:e} (memory)",
            end / smallest
        ));
    }
    if end / options.record.max(smallest) > MAX_RECORDED {
        return Err(format!(
            "--end {end} s recorded every {} s is {:.3e} trace rows per run: at most {MAX_RECORDED:e}; raise --record",
            options.record,
            end / options.record.max(smallest)
        ));
    }
    let mut warnings = Vec::new();
    let speed = plant_parameter(options, "speed");
    let on_bump = plant_parameter(options, "bump_length") / speed;
    let front = plant_parameter(options, "bump_time");
    let rear_leaves = front + (plant_parameter(options, "b1") + plant_parameter(options, "b2")) / speed + on_bump;
    if end <= front {
        warnings.push(format!(
            "the front wheel meets the bump at t = {front} s, at or after --end {end} s: the runs see no bump and the table shows none"
        ));
    } else if end < rear_leaves {
        warnings.push(format!(
            "the rear wheel leaves the bump at t = {rear_leaves:.4} s, after --end {end} s: the table covers part of the bump"
        ));
    }
    let undersampled = largest > on_bump / BUMP_SAMPLES;
    if undersampled {
        warnings.push(format!(
            "a communication step of {largest} s is longer than a tenth of the {on_bump:.4} s a wheel is on the bump: \
             the bump is undersampled and the table does not describe the response to it"
        ));
    }
    Ok((warnings, undersampled))
}

/// `FMU.NAME=VALUE` of --set.
fn parse_setting(text: &str) -> Result<(String, String, f64), String> {
    let bad = || format!("--set: '{text}' is not FMU.NAME=VALUE (e.g. DecentralizedHinf.preset=2)");
    let (target, value) = text.split_once('=').ok_or_else(bad)?;
    let (fmu, name) = target.split_once('.').ok_or_else(bad)?;
    let (fmu, name) = (fmu.trim(), name.trim());
    if fmu.is_empty() || name.is_empty() {
        return Err(bad());
    }
    match value.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok((fmu.to_string(), name.to_string(), v)),
        _ => Err(format!("--set {target}: '{value}' is not a number")),
    }
}

/// A plant parameter as the run uses it: the override, else the modelDescription default.
fn plant_parameter(options: &Options, name: &str) -> f64 {
    if let Some((_, v)) = options.plant_parameters.iter().rev().find(|(n, _)| n == name) {
        return *v;
    }
    match PLANT_VARIABLES.iter().find(|v| v.name == name).and_then(|v| v.start) {
        Some(StartValue::Real(v)) => v,
        _ => f64::NAN,
    }
}

/// Damping ratio of the open-loop pole nearest the front wheel-hop frequency, from the plant's A
/// (the run overrides no physical parameter, so these are the declared defaults).
fn open_loop_wheel_hop_damping() -> Option<f64> {
    let parameters = HalfCarParameters::default();
    let poles = eigenvalues(parameters.matrices().system.a()).ok()?;
    nearest_pole(&poles, C64::new(0.0, parameters.wheel_hop_frequency())).map(damping_ratio)
}

/// The controller FMUs to run: the ones asked for, else every .fmu in the folder but HalfCar and Road.
fn controllers(options: &Options) -> Result<Vec<String>, String> {
    if let Some(names) = &options.controllers {
        for name in names {
            let path = options.fmu_dir.join(format!("{name}.fmu"));
            if !path.is_file() {
                return Err(format!(
                    "{} not found (--controllers takes names of .fmu files in {})",
                    path.display(),
                    options.fmu_dir.display()
                ));
            }
        }
        return Ok(names.clone());
    }
    let entries = std::fs::read_dir(&options.fmu_dir)
        .map_err(|e| format!("{}: {e} (run `cargo build --release` to package the FMUs)", options.fmu_dir.display()))?;
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .filter(|n| n != "HalfCar" && n != halfcar_fmu::interface::fmus::ROAD.model_identifier && !n.starts_with('.'))
        .collect();
    // The crate's own controllers in the order they are declared (the paper's), then the rest
    // alphabetically.
    let rank = |n: &str| DECLARED_FMUS.iter().position(|f| f.model_identifier == n).unwrap_or(DECLARED_FMUS.len());
    names.sort_by(|a, b| rank(a).cmp(&rank(b)).then(a.cmp(b)));
    Ok(names)
}

/// The communication step of a run and where it comes from: `--step`, else the DefaultExperiment
/// of the controller FMU (of the plant for the open loop).
fn step_for(options: &Options, controller: Option<&str>) -> (f64, &'static str) {
    match options.step {
        Some(step) => (step, "--step"),
        None => default_experiment_step(options, controller),
    }
}

/// The DefaultExperiment step of the controller FMU (of the plant for the open loop).
fn default_experiment_step(options: &Options, controller: Option<&str>) -> (f64, &'static str) {
    let fmu = options.fmu_dir.join(format!("{}.fmu", controller.unwrap_or("HalfCar")));
    match default_step(&fmu) {
        Ok(step) => (step, "DefaultExperiment"),
        Err(_) => (f64::NAN, "no DefaultExperiment"),
    }
}

/// One run of the job list and what came of it.
pub struct Outcome {
    pub name: String,
    pub controller: Option<String>,
    pub step: f64,
    pub step_source: &'static str,
    pub wall_seconds: f64,
    pub result: Result<Run, String>,
}

fn run_one(options: &Options, cache: &mut FmuCache, controller: Option<&str>, vehicle: Vehicle) -> Outcome {
    let (step, step_source) = step_for(options, controller);
    let started = Instant::now();
    let result = (|| {
        let plant = cache.get(&options.fmu_dir.join("HalfCar.fmu"))?;
        let controller_fmu = match controller {
            Some(name) => Some(cache.get(&options.fmu_dir.join(format!("{name}.fmu")))?),
            None => None,
        };
        let scenario = Scenario {
            step,
            coupling: options.coupling,
            end_time: options.end,
            plant_parameters: [options.plant_parameters.clone(), vehicle.plant_parameters()].concat(),
            // The force limits go to every controller that has them (UKF_STC's sampled law has none);
            // then the --set values of this controller, which override them.
            controller_parameters: vehicle
                .controller_parameters(|name| plant_parameter(options, name))
                .into_iter()
                .filter(|(name, _)| controller_fmu.as_ref().is_some_and(|f| f.description.variables.contains_key(name)))
                .chain(
                    options
                        .controller_parameters
                        .iter()
                        .filter(|(fmu, _, _)| Some(fmu.as_str()) == controller)
                        .map(|(_, name, v)| (name.clone(), *v)),
                )
                .collect(),
            record_every: ((options.record / step).round() as usize).max(1),
        };
        run_bump(&plant, controller_fmu.as_deref(), &scenario, |name| plant_parameter(options, name))
    })();
    Outcome {
        name: controller.unwrap_or("open loop").to_string(),
        controller: controller.map(str::to_string),
        step,
        step_source,
        wall_seconds: started.elapsed().as_secs_f64(),
        result,
    }
}

/// The files of one finished bump run: its trace `<run>.csv` and, with plots, `<run>.png` (and on
/// the honest vehicle `<run>_vehicle.png`).
fn write_run_files(options: &Options, vehicle: Vehicle, outcome: &Outcome) -> Result<(), String> {
    let out = vehicle.out_dir(&options.out);
    if let Ok(run) = &outcome.result {
        write(&out.join(format!("{}.csv", report::file_stem(&outcome.name))), &run.trace.to_csv())?;
    }
    if options.plots {
        let bump_time = plant_parameter(options, "bump_time");
        plots::write_run(outcome, &out, bump_time)?;
        if vehicle == Vehicle::Physical {
            vehicle::write_plots(std::slice::from_ref(outcome), &out, bump_time, |name| {
                plant_parameter(options, name)
            })?;
        }
    }
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// One task of the job list: the bump run of `job` on `vehicle`, its run over `road`, or the
/// frequency response of its linear loop (one for every vehicle: the linear model has no honest
/// vehicle).
#[derive(Clone, Copy, Debug)]
enum Task {
    Bump { vehicle: usize, job: usize },
    Road { vehicle: usize, job: usize, road: usize },
    Response { job: usize },
}

impl Task {
    fn vehicle(self) -> usize {
        match self {
            Task::Bump { vehicle, .. } | Task::Road { vehicle, .. } => vehicle,
            Task::Response { .. } => 0,
        }
    }
    fn job(self) -> usize {
        match self {
            Task::Bump { job, .. } | Task::Road { job, .. } | Task::Response { job } => job,
        }
    }
}

/// What a task gave; a bump run, also the error of writing its files.
enum Done {
    Bump(Outcome, Result<(), String>),
    Road(RoadOutcome),
    Response(Result<Vec<RideResponse>, String>),
}

/// The cost of one communication step of the honest vehicle over that of the paper's, roughly
/// (its contact and stop switching; the main job's runs of LQR: 18 against 3.8 µs per step). Only
/// the order of the runs depends on it.
const HONEST_STEP_COST: f64 = 5.0;

/// Runs `tasks` on `threads` threads, each with its own [`FmuCache`] (an FMU is loaded once per
/// thread, never shared between threads), the longest first so that the threads finish together
/// (Graham's LPT rule): a task's cost is its communication steps, times [`HONEST_STEP_COST`] on the
/// honest vehicle, plus 100 n^3 for a controller of n states (its design at initialization: the
/// H-infinity syntheses); a road run's cost is rescaled from the wall time of the same loop's bump
/// run once that is known, since the steps of one loop cost alike. Results in the order of `tasks`.
fn run_tasks(options: &Options, jobs: &[Option<String>], roads: &[roads::Road], tasks: &[Task]) -> Vec<Done> {
    let vehicles = &options.vehicles;
    let states: Vec<f64> = jobs
        .iter()
        .map(|job| {
            job.as_ref().map_or(0.0, |name| {
                let fmu = options.fmu_dir.join(format!("{name}.fmu"));
                ModelDescription::of_fmu(&fmu).map_or(0.0, |d| d.continuous_states as f64)
            })
        })
        .collect();
    let steps: Vec<f64> = tasks
        .iter()
        .map(|task| {
            let controller = jobs[task.job()].as_deref();
            match task {
                Task::Bump { .. } => options.end / step_for(options, controller).0,
                Task::Road { .. } => options.road.end_time() / roads::step(options, controller).0,
                // The linearization: a design at the controller's defaults, a few hundred solves.
                Task::Response { .. } => 1e3,
            }
        })
        .collect();
    let estimates: Vec<f64> = tasks
        .iter()
        .zip(&steps)
        .map(|(task, steps)| {
            let factor = if vehicles[task.vehicle()] == Vehicle::Physical { HONEST_STEP_COST } else { 1.0 };
            steps * factor + 100.0 * states[task.job()].powi(3)
        })
        .collect();
    let bump_of: Vec<Option<usize>> = tasks
        .iter()
        .map(|task| {
            tasks.iter().position(
                |t| matches!(t, Task::Bump { vehicle, job } if *vehicle == task.vehicle() && *job == task.job()),
            )
        })
        .collect();
    struct Queue {
        waiting: Vec<usize>,
        /// Seconds per step of each (vehicle, job)'s bump run, once it is done.
        per_step: Vec<Option<f64>>,
    }
    let queue = Mutex::new(Queue { waiting: (0..tasks.len()).collect(), per_step: vec![None; tasks.len()] });
    let finished = AtomicUsize::new(0);
    let runs = tasks.iter().filter(|t| !matches!(t, Task::Response { .. })).count();
    let results: Mutex<Vec<Option<Done>>> = Mutex::new((0..tasks.len()).map(|_| None).collect());
    // Costs in seconds: a road run's from its loop's bump run once measured, the others from
    // their estimate times the fewest seconds per unit of estimate measured so far.
    let next = |queue: &mut Queue| -> Option<usize> {
        let rate = (0..tasks.len())
            .filter_map(|i| queue.per_step[i].map(|s| s * steps[i] / estimates[i]))
            .fold(f64::INFINITY, f64::min);
        let rate = if rate.is_finite() { rate } else { 1.0 };
        let cost = |i: usize| -> f64 {
            match (tasks[i], bump_of[i].and_then(|b| queue.per_step[b])) {
                (Task::Road { .. }, Some(per_step)) => per_step * steps[i],
                _ => estimates[i] * rate,
            }
        };
        let best =
            (0..queue.waiting.len()).max_by(|a, b| cost(queue.waiting[*a]).total_cmp(&cost(queue.waiting[*b])))?;
        Some(queue.waiting.swap_remove(best))
    };
    std::thread::scope(|scope| {
        for _ in 0..options.jobs.min(tasks.len()) {
            scope.spawn(|| {
                let mut cache = FmuCache::default();
                loop {
                    let Some(i) = next(&mut queue.lock().unwrap_or_else(|e| e.into_inner())) else { break };
                    let task = tasks[i];
                    let vehicle = vehicles[task.vehicle()];
                    let controller = jobs[task.job()].as_deref();
                    let started = Instant::now();
                    let (done, line) = match task {
                        Task::Bump { .. } => {
                            let outcome = run_one(options, &mut cache, controller, vehicle);
                            let line = report::progress_line(&outcome);
                            // The run's own files now, while the other runs go on.
                            let written = write_run_files(options, vehicle, &outcome);
                            (Done::Bump(outcome, written), Some(line))
                        }
                        Task::Road { road, .. } => {
                            let outcome = roads::run_one(options, &mut cache, controller, &roads[road], vehicle);
                            let line = roads::progress_line(&outcome);
                            (Done::Road(outcome), Some(line))
                        }
                        Task::Response { .. } => (Done::Response(html::response(options, controller)), None),
                    };
                    if matches!(task, Task::Bump { .. }) {
                        let seconds = started.elapsed().as_secs_f64();
                        queue.lock().unwrap_or_else(|e| e.into_inner()).per_step[i] = Some(seconds / steps[i]);
                    }
                    if let Some(line) = line {
                        let count = finished.fetch_add(1, Ordering::Relaxed) + 1;
                        let which =
                            if vehicles.len() > 1 && vehicle == Vehicle::Physical { "   (honest vehicle)" } else { "" };
                        println!("  [{count}/{runs}] {line}{which}");
                    }
                    results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(done);
                }
            });
        }
    });
    results.into_inner().unwrap_or_else(|e| e.into_inner()).into_iter().flatten().collect()
}

/// The open loop and the controllers of this run.
fn job_list(options: &Options) -> Result<Vec<Option<String>>, String> {
    let mut jobs: Vec<Option<String>> = Vec::new();
    if options.open_loop {
        jobs.push(None);
    }
    jobs.extend(controllers(options)?.into_iter().map(Some));
    for (fmu, name, _) in &options.controller_parameters {
        if !jobs.iter().any(|j| j.as_deref() == Some(fmu.as_str())) {
            return Err(format!("--set {fmu}.{name}: {fmu} is not one of the controllers of this run"));
        }
    }
    if jobs.is_empty() {
        return Err("nothing to run".into());
    }
    Ok(jobs)
}

/// Every run of every vehicle asked for (bump and roads) on one pool of threads, then the tables
/// and files of each vehicle in turn.
fn run(options: &Options) -> Result<bool, String> {
    let plant_path = options.fmu_dir.join("HalfCar.fmu");
    if !plant_path.is_file() {
        return Err(format!("{} not found: run `cargo build --release` (it packages the FMUs)", plant_path.display()));
    }
    let jobs = job_list(options)?;
    let (warnings, undersampled) = check_runs(options, &jobs)?;
    let road_list = if options.road.enabled { roads::check(options, &jobs)? } else { Vec::new() };
    for vehicle in &options.vehicles {
        let out = vehicle.out_dir(&options.out);
        std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    }
    for (fmu, name, value) in &options.controller_parameters {
        println!("{fmu}: {name} = {value}");
    }
    for warning in &warnings {
        eprintln!("halfcar: warning: {warning}");
    }
    println!(
        "bump: H = {} m, L = {} m, v = {:.4} m/s ({:.1} km/h), front wheel at t = {} s, rear {:.4} s later; end {} s",
        plant_parameter(options, "bump_height"),
        plant_parameter(options, "bump_length"),
        plant_parameter(options, "speed"),
        plant_parameter(options, "speed") * 3.6,
        plant_parameter(options, "bump_time"),
        (plant_parameter(options, "b1") + plant_parameter(options, "b2")) / plant_parameter(options, "speed"),
        options.end
    );
    if !road_list.is_empty() {
        println!("{}", roads::summary_line(options, &road_list));
    }
    let coupling = match options.coupling {
        Coupling::Interpolate => "inputs interpolated (first-order input derivatives)",
        Coupling::Hold => "inputs held over each step (--hold)",
    };
    let vehicles: Vec<&str> = options.vehicles.iter().map(|v| v.name()).collect();
    let mut tasks = Vec::new();
    for vehicle in 0..options.vehicles.len() {
        tasks.extend((0..jobs.len()).map(|job| Task::Bump { vehicle, job }));
        for road in 0..road_list.len() {
            tasks.extend((0..jobs.len()).map(|job| Task::Road { vehicle, job, road }));
        }
    }
    let runs = tasks.len();
    if options.road.enabled {
        tasks.extend((0..jobs.len()).map(|job| Task::Response { job }));
    }
    println!(
        "{runs} runs ({} loops x {} vehicle(s): {}; the bump{}) on {} thread(s), {coupling}:",
        jobs.len(),
        options.vehicles.len(),
        vehicles.join(", "),
        if road_list.is_empty() { String::new() } else { format!(" and {} road(s)", road_list.len()) },
        options.jobs.min(tasks.len())
    );
    let started = Instant::now();
    let results = run_tasks(options, &jobs, &road_list, &tasks);
    let total = started.elapsed().as_secs_f64();
    println!("\nall runs in {total:.1} s");
    let mut by_vehicle: Vec<(Vec<Outcome>, Vec<RoadOutcome>)> =
        options.vehicles.iter().map(|_| (Vec::new(), Vec::new())).collect();
    let mut response_results = Vec::new();
    for (task, done) in tasks.iter().zip(results) {
        let (outcomes, road_outcomes) = &mut by_vehicle[task.vehicle()];
        match done {
            Done::Bump(o, written) => {
                written?;
                outcomes.push(o);
            }
            Done::Road(o) => road_outcomes.push(o),
            Done::Response(r) => response_results.push(r),
        }
    }
    let responses = html::responses(&jobs, response_results);
    let mut all_ok = true;
    for (vehicle, (outcomes, road_outcomes)) in options.vehicles.iter().zip(&by_vehicle) {
        all_ok &= report_vehicle(options, *vehicle, &jobs, outcomes, road_outcomes, &responses, undersampled, total)?;
    }
    Ok(all_ok)
}

/// The tables, files and report of one vehicle's runs.
#[allow(clippy::too_many_arguments)]
fn report_vehicle(
    options: &Options,
    vehicle: Vehicle,
    jobs: &[Option<String>],
    outcomes: &[Outcome],
    road_outcomes: &[RoadOutcome],
    responses: &html::Responses,
    undersampled: bool,
    total: f64,
) -> Result<bool, String> {
    let out = vehicle.out_dir(&options.out);
    println!("\n{}\n", vehicle.title());
    let open_loop_zeta = open_loop_wheel_hop_damping();
    let rows = report::rows(outcomes, open_loop_zeta);
    print!("{}", report::text_tables(&rows));
    if vehicle == Vehicle::Physical {
        print!("\n{}", vehicle::text_table(outcomes));
    }
    write(&out.join("table.csv"), &report::csv(&rows))?;
    write(&out.join("table.json"), &report::json(&rows, options, total))?;
    write(&out.join("table.md"), &report::markdown(&rows))?;
    let bump_time = plant_parameter(options, "bump_time");
    if options.plots {
        plots::write_overlay(outcomes, &out, bump_time)?;
    }
    println!(
        "\nwritten to {}/: table.csv, table.json, table.md, one trace <run>.csv{} per run",
        out.display(),
        if options.plots { " and <run>.png, overlay.png" } else { "" }
    );
    // The paper's open-loop remark, when this is the paper's bump and the run saw all of it.
    let paper_bump =
        ["speed", "bump_height", "bump_length"].iter().all(|n| !options.plant_parameters.iter().any(|(m, _)| m == n));
    let open_loop = rows.iter().find(|r| r.controller.is_none() && r.diverged_at.is_none());
    let whole_bump = options.end >= plant_parameter(options, "bump_time") + 1.0 && !undersampled;
    let paper_vehicle = vehicle == Vehicle::Paper;
    if let Some(open) = open_loop.filter(|_| paper_vehicle && paper_bump && whole_bump) {
        println!(
            "The paper (Fig. 3) says the uncontrolled body moves \"approximately 7 cm\" over this bump; the model\n\
             it prints gives {:.3} mm, about {:.0} times less (docs/REPRODUCTION.md).",
            open.summary.peak_x_b * 1e3,
            0.07 / open.summary.peak_x_b
        );
    }
    let mut road_ok = true;
    if options.road.enabled {
        println!();
        roads::report(options, road_outcomes, &out, total)?;
        road_ok = road_outcomes.iter().all(|o| o.result.is_ok());
        html::write_responses(options, responses, &out)?;
        if let Some(path) = options.report.as_ref().map(|p| vehicle.report_path(p)) {
            html::write(&path, vehicle, options, jobs, &rows, outcomes, road_outcomes, responses)?;
            println!("report written to {}", path.display());
        }
    }
    let failed: Vec<&Outcome> = outcomes.iter().filter(|o| o.result.is_err()).collect();
    for outcome in &failed {
        if let Err(e) = &outcome.result {
            eprintln!("halfcar: {}: {e}", outcome.name);
        }
    }
    Ok(failed.is_empty() && road_ok)
}

fn main() {
    // A closed pipe (`halfcar | head`) ends the program quietly, as it does every Unix filter,
    // instead of making the next print panic (Rust ignores SIGPIPE by default).
    #[cfg(unix)]
    // SAFETY: restores the default disposition before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    match parse(&args) {
        Ok(None) => print!("{}", help()),
        Ok(Some(options)) => match run(&options) {
            Ok(true) => {}
            Ok(false) => std::process::exit(1),
            Err(e) => {
                eprintln!("halfcar: {e}");
                std::process::exit(1);
            }
        },
        Err(e) => {
            eprintln!("halfcar: {e}");
            std::process::exit(2);
        }
    }
}
