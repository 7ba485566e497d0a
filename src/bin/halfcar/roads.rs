//! The main job's road scenario (`--roads`): the three-FMU loop Road.fmu -> HalfCar.fmu (its
//! built-in bump height 0) <-> controller, on ISO 8608 roads of the classes asked for, for the open
//! loop and every controller, with the ride figures of `halfcar_fmu::design::ride` over the
//! recorded trace after a warm-up:
//!
//! ```text
//! a_w            Wk-weighted RMS of a_b (centre of mass) and of a_b - l phi'' (seat l ahead), ISO 2631-1 eq. (1)
//! road holding   RMS(F_dyn) / F_static per axle, F_dyn = -k_t (x_w - road)
//! working space  RMS and peak |s| of the suspension deflection per axle
//! forces         RMS and peak |u1|, |u2|; mean power: the mean of |u1 s_f'| + |u2 s_r'|
//! ```
//!
//! The Wk filter runs over the whole trace from rest at t = 0 and its RMS is taken over
//! t >= warm-up, so that neither the start of the road (its height at x = 0 is not 0: the wheels
//! start off the road by that much) nor the filter's own start counts. phi'' is the pitch row of
//! x' = A x + B u + E d of the plant's linear model at its declared parameters
//! (`metrics::BodyAcceleration`) from the recorded states, forces and road heights; a_b is the
//! plant's output.

use super::report::{file_stem, si};
use super::vehicle::Vehicle;
use super::{default_experiment_step, plant_parameter, Options, MAX_STEPS};
use halfcar_fmu::design::ride::comfort;
use halfcar_fmu::design::ride::iso8608::RoadClass;
use halfcar_fmu::design::ride::metrics::{
    dynamic_tyre_load, static_loads, working_space, BodyAcceleration, WorkingSpace,
};
use halfcar_fmu::design::ride::road::TableProfile;
use halfcar_fmu::design::ride::weighting::{rms, weighted_trace, WK};
use halfcar_fmu::halfcar::parameters::HalfCarParameters;
use halfcar_fmu::interface::fmus::profile_kind;
use halfcar_fmu::master::fmu::FmuCache;
use halfcar_fmu::master::{run_loop, RoadInput, Run, Scenario, Trace};
use std::fmt::Write as _;
use std::time::Instant;

/// Simulated time of a road run after the warm-up, s: the shortest of 5, 10, 20, 40, 80 s that
/// keeps a_w of the settling loops within the tolerance of docs/RIDE.md ("How long a run must
/// be") of a 320 s run.
pub const DEFAULT_DURATION: f64 = 30.0;
/// Time before the figures start, s: the loops' response to the road's start has decayed.
pub const DEFAULT_WARMUP: f64 = 2.0;
/// Seat position ahead of the centre of mass, m.
pub const DEFAULT_SEAT: f64 = 0.5;
/// The class every run drives by default.
pub const DEFAULT_CLASSES: &str = "C";
/// The classes of `--roads`.
pub const ALL_CLASSES: &str = "A,B,C,D";

/// The communication step of the road runs of a loop (controller model identifier; `HalfCar`:
/// the open loop): the largest of the series 1, 2, 5 x 10^k s at which every ride figure of the
/// class C road at 60 km/h stays within 1 % of its value at a step 4 times smaller
/// (tests/python/test_road_steps.py; docs/RIDE.md "The road step"). The road is smooth (its
/// spectrum ends at 2.83 cycles/m, 47 Hz at 60 km/h), so the loops that need their small bump step
/// for the bump's sharp edges (LQR, the open loop) do not need it here; the high-gain loops do.
/// A loop not listed runs at its bump step (its DefaultExperiment).
pub const ROAD_STEPS: [(&str, f64); 11] = [
    ("HalfCar", 2e-3),
    ("CentralizedPI", 2e-3),
    ("DecentralizedPIInverse", 5e-4),
    ("DecentralizedPIStateFeedback", 2e-4),
    ("DecentralizedPID", 2e-4),
    ("SequentialPID", 2e-4),
    ("CentralizedHinf", 5e-4),
    ("DecentralizedHinf", 5e-4),
    ("LQR", 2e-3),
    ("Skyhook", 2e-3),
    ("UKF_STC", 1e-3),
];

/// What `--roads` and its options ask for.
#[derive(Clone, Debug)]
pub struct RoadOptions {
    pub enabled: bool,
    pub classes: Vec<RoadClass>,
    /// `--road-classes` was given (`--roads` then leaves the classes alone).
    pub classes_given: bool,
    /// `--road-step`: one step for every road run.
    pub step: Option<f64>,
    /// `--road-length`: the ISO road's length before it repeats, m (Road.fmu's `iso_length`);
    /// None: speed x run time, so that it does not repeat within the run.
    pub length: Option<f64>,
    /// A measured profile (Road.fmu's `table_file`): run after the classes.
    pub table: Option<String>,
    /// m/s; None: the plant's speed (its `--speed` or default).
    pub speed: Option<f64>,
    pub seed: u64,
    pub duration: f64,
    pub warmup: f64,
    pub seat: f64,
}

impl Default for RoadOptions {
    fn default() -> RoadOptions {
        RoadOptions {
            enabled: true,
            classes: parse_classes(DEFAULT_CLASSES).unwrap_or_default(),
            classes_given: false,
            step: None,
            length: None,
            table: None,
            speed: None,
            seed: 1,
            duration: DEFAULT_DURATION,
            warmup: DEFAULT_WARMUP,
            seat: DEFAULT_SEAT,
        }
    }
}

/// One road of the scenario.
#[derive(Clone, Debug, PartialEq)]
pub enum Road {
    /// ISO 8608 random road of the class (Road.fmu profile 4).
    Iso(RoadClass),
    /// A (distance, height) table (Road.fmu profile 5): the file as the Road FMU is given it.
    Table(String),
}

impl Road {
    /// "C", or "table": the `class` of roads.json.
    pub fn key(&self) -> String {
        match self {
            Road::Iso(class) => class.letter().to_string(),
            Road::Table(_) => "table".into(),
        }
    }

    /// "class C" or "table <file>".
    pub fn label(&self) -> String {
        match self {
            Road::Iso(class) => format!("class {}", class.letter()),
            Road::Table(file) => format!("table {file}"),
        }
    }
}

impl RoadOptions {
    /// The classes, then the table.
    pub fn roads(&self) -> Vec<Road> {
        self.classes.iter().map(|c| Road::Iso(*c)).chain(self.table.clone().map(Road::Table)).collect()
    }

    /// `--roads`: every class of [`ALL_CLASSES`] unless `--road-classes` chose them.
    pub fn all(&mut self) {
        self.enabled = true;
        if !self.classes_given {
            self.classes = parse_classes(ALL_CLASSES).unwrap_or_default();
        }
    }

    /// The simulated time of a road run, s.
    pub fn end_time(&self) -> f64 {
        self.warmup + self.duration
    }
}

/// The communication step of the road runs of `controller` (None: the open loop) and where it
/// comes from: `--road-step`, else [`ROAD_STEPS`], else its DefaultExperiment (`--step` is the
/// bump's).
pub fn step(options: &Options, controller: Option<&str>) -> (f64, &'static str) {
    if let Some(step) = options.road.step {
        return (step, "--road-step");
    }
    let id = controller.unwrap_or("HalfCar");
    match ROAD_STEPS.iter().find(|(name, _)| *name == id) {
        Some((_, step)) => (*step, "ROAD_STEPS"),
        None => default_experiment_step(options, controller),
    }
}

/// The help lines of the road options.
pub fn help() -> String {
    let steps: Vec<String> = ROAD_STEPS.iter().map(|(id, h)| format!("{id} {h:e}")).collect();
    let mut steps_text = String::new();
    let mut line = String::from("                      ");
    for (i, item) in steps.iter().enumerate() {
        let item = if i + 1 < steps.len() { format!(" {item},") } else { format!(" {item})") };
        if line.len() + item.len() > 100 {
            steps_text.push_str(&line);
            steps_text.push('\n');
            line = String::from("                      ");
        }
        line.push_str(&item);
    }
    steps_text.push_str(&line);
    format!(
        "  --road-classes A,B   the ISO 8608 classes every loop also drives over (Road.fmu -> HalfCar with its bump
                       height 0 <-> controller), with ride comfort (ISO 2631-1 Wk), road holding,
                       working space and forces per road (A .. H; 'none': only --road-table;
                       default: {DEFAULT_CLASSES})
  --roads              the classes {ALL_CLASSES} (unless --road-classes says otherwise)
  --no-roads           no road runs: the bump only
  --road-table FILE    also a measured road: a CSV of (distance m, height m) rows (Road.fmu's table_file;
                       a name that is not a file here is looked up in the FMU's resources, which ship
                       road_profile.csv, a road hump at 10 m)
  --road-speed M_PER_S speed on the roads (default: --speed, i.e. 60 km/h)
  --road-seed N        seed of the random road, 0 .. 2^31 - 1 (default: 1)
  --road-time SECONDS  time over which the figures are taken (default: {DEFAULT_DURATION})
  --road-length M      the ISO road's length before it repeats (default: speed x run time); the same
                       seed and length give the same road whatever the run time
  --road-warmup SECONDS
                       time before it, left out of the figures (default: {DEFAULT_WARMUP})
  --road-step SECONDS  one communication step for every road run (default, per loop: the largest step
                       keeping the ride figures within 1 % of a 4 times smaller one; --step is the bump's:
{steps_text}
  --seat M             seat position ahead of the centre of mass for a_w at the seat (default: {DEFAULT_SEAT})
"
    )
}

fn parse_classes(text: &str) -> Result<Vec<RoadClass>, String> {
    if text.trim() == "none" {
        return Ok(Vec::new());
    }
    let classes: Result<Vec<RoadClass>, String> = text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            let mut chars = s.chars();
            match (chars.next().map(|c| c.to_ascii_uppercase()), chars.next()) {
                (Some(c), None) => RoadClass::from_letter(c),
                _ => None,
            }
            .ok_or_else(|| format!("--road-classes: '{s}' is not an ISO 8608 class (A .. H)"))
        })
        .collect();
    let classes = classes?;
    if classes.is_empty() {
        return Err("--road-classes: no class given".into());
    }
    Ok(classes)
}

/// The road options that take a value (those of [`parse_flag`]).
pub const VALUE_OPTIONS: [&str; 9] = [
    "--road-classes",
    "--road-length",
    "--road-speed",
    "--road-seed",
    "--road-time",
    "--road-warmup",
    "--road-table",
    "--road-step",
    "--seat",
];

/// Parses the road option `flag` with `value`; None if `flag` is not one of them.
pub fn parse_flag(options: &mut RoadOptions, flag: &str, value: &str) -> Option<Result<(), String>> {
    let number = || match value.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{flag}: '{value}' is not a number")),
    };
    let result = match flag {
        "--road-classes" => parse_classes(value).map(|c| {
            options.classes = c;
            options.classes_given = true;
        }),
        "--road-length" => number().and_then(|v| {
            if v >= 1.0 {
                options.length = Some(v);
                Ok(())
            } else {
                Err(format!("--road-length {v} must be at least 1 m"))
            }
        }),
        "--road-step" => number().and_then(|v| {
            if v > 0.0 {
                options.step = Some(v);
                Ok(())
            } else {
                Err(format!("--road-step {v} must be positive"))
            }
        }),
        "--road-speed" => number().and_then(|v| {
            if v > 0.0 {
                options.speed = Some(v);
                Ok(())
            } else {
                Err(format!("--road-speed {v} must be positive"))
            }
        }),
        "--road-seed" => match value.parse::<u64>() {
            Ok(v) if v <= i32::MAX as u64 => {
                options.seed = v;
                Ok(())
            }
            _ => Err(format!("--road-seed: '{value}' is not a whole number from 0 to 2147483647")),
        },
        "--road-time" => number().and_then(|v| {
            if v > 0.0 {
                options.duration = v;
                Ok(())
            } else {
                Err(format!("--road-time {v} must be positive"))
            }
        }),
        "--road-warmup" => number().and_then(|v| {
            if v >= 0.0 {
                options.warmup = v;
                Ok(())
            } else {
                Err(format!("--road-warmup {v} must not be negative"))
            }
        }),
        "--seat" => number().map(|v| options.seat = v),
        "--road-table" => {
            // A file here is read as the Road FMU will read it, so that a malformed one is refused
            // now, with its line; a bare name is left to the FMU's resources folder.
            let path = std::path::Path::new(value);
            if path.is_file() {
                match (TableProfile::from_csv_file(path), std::path::absolute(path)) {
                    (Ok(_), Ok(absolute)) => {
                        options.table = Some(absolute.to_string_lossy().into_owned());
                        Ok(())
                    }
                    (Err(e), _) => Err(format!("--road-table: {e}")),
                    (_, Err(e)) => Err(format!("--road-table {value}: {e}")),
                }
            } else if path.components().count() > 1 {
                Err(format!("--road-table: {value}: no such file"))
            } else {
                options.table = Some(value.to_string());
                Ok(())
            }
        }
        _ => return None,
    };
    Some(result)
}

/// The ride figures of one road run.
#[derive(Clone, Debug, PartialEq)]
pub struct RoadFigures {
    /// Wk-weighted RMS of a_b and of the seat acceleration, m/s^2.
    pub a_w_centre: f64,
    pub a_w_seat: f64,
    /// Unweighted RMS a_b, m/s^2.
    pub rms_a_b: f64,
    /// RMS dynamic tyre load, N, and over the static load.
    pub tyre_load: [f64; 2],
    pub tyre_load_ratio: [f64; 2],
    pub working_space: [WorkingSpace; 2],
    pub rms_force: [f64; 2],
    pub peak_force: [f64; 2],
    /// Mean of |u1 s_f'| + |u2 s_r'|, W.
    pub mean_power: f64,
    /// Share of the samples with the tyre extended beyond its static compression (F_dyn below
    /// -F_static: a real tyre leaves the road, the linear one pulls on it).
    pub lift_off: [f64; 2],
    /// RMS(F_dyn) over the second half of the window over that of the first half, the larger of
    /// the two axles: about 1 for a stationary response, above 1 while it still grows (a lightly
    /// damped or undamped mode driven by the road, whose variance grows with time).
    pub growth: f64,
    /// Recorded samples the figures use and their interval, s.
    pub samples: usize,
    pub dt: f64,
}

/// One road run and what came of it.
pub struct RoadOutcome {
    pub name: String,
    pub road: Road,
    pub step: f64,
    pub wall_seconds: f64,
    /// The run, and its figures unless it diverged.
    pub result: Result<(Run, Option<RoadFigures>), String>,
}

fn column(trace: &Trace, name: &str) -> Result<Vec<f64>, String> {
    trace.column(name).ok_or_else(|| format!("the trace has no {name}"))
}

/// The figures of the module docs from a trace recorded at equal intervals from t = 0.
pub fn figures(trace: &Trace, warmup: f64, seat: f64, p: &HalfCarParameters) -> Result<RoadFigures, String> {
    let n = trace.time.len();
    if n < 3 {
        return Err(format!("{n} recorded samples: too few for ride figures"));
    }
    let dt = trace.time[1] - trace.time[0];
    // The last point is recorded even off the recording grid: keep only the equally spaced ones.
    let uniform =
        trace.time.iter().enumerate().take_while(|(k, t)| (**t - *k as f64 * dt).abs() <= 1e-9 * dt.max(**t)).count();
    let start = trace.time.iter().position(|t| *t >= warmup - 1e-9 * dt).unwrap_or(uniform);
    if uniform < start + 2 {
        return Err(format!("the run ends before the warm-up of {warmup} s is over"));
    }
    let window = start..uniform;
    let a_b = column(trace, "a_b")?[..uniform].to_vec();
    let names = ["x_f", "v_f", "x_r", "v_r", "phi", "phi_dot", "x_b", "v_b"];
    let states: Vec<Vec<f64>> = names.iter().map(|s| column(trace, s)).collect::<Result<_, _>>()?;
    let [u1, u2] = [column(trace, "u1")?, column(trace, "u2")?];
    let roads = [column(trace, "road_height_front")?, column(trace, "road_height_rear")?];
    let body = BodyAcceleration::new(&p.matrices());
    let mut phi_ddot = Vec::with_capacity(uniform);
    for k in 0..uniform {
        let x: Vec<f64> = states.iter().map(|s| s[k]).collect();
        phi_ddot.push(body.at(&x, &[u1[k], u2[k]], &[roads[0][k], roads[1][k]])?.1);
    }
    let seat_trace: Vec<f64> = a_b.iter().zip(&phi_ddot).map(|(a, q)| a - seat * q).collect();
    let weighted = |a: &[f64]| -> Result<f64, String> { Ok(rms(&weighted_trace(&WK, a, dt)?[window.clone()])) };
    let loads = static_loads(p);
    let tyre = |name: &str, k_t: f64| -> Result<f64, String> {
        Ok(rms(&dynamic_tyre_load(k_t, &column(trace, name)?[window.clone()])))
    };
    let tyre_load = [tyre("tyre_deflection_front", p.k_tf)?, tyre("tyre_deflection_rear", p.k_tr)?];
    let extension = [column(trace, "tyre_deflection_front")?, column(trace, "tyre_deflection_rear")?];
    let static_deflection = [loads.front / p.k_tf, loads.rear / p.k_tr];
    let lift_off: [f64; 2] = std::array::from_fn(|a| {
        extension[a][window.clone()].iter().filter(|e| **e > static_deflection[a]).count() as f64 / window.len() as f64
    });
    let middle = window.start + window.len() / 2;
    let growth = (0..2)
        .map(|a| rms(&extension[a][middle..window.end]) / rms(&extension[a][window.start..middle]))
        .fold(0.0, f64::max);
    let space =
        |name: &str| -> Result<WorkingSpace, String> { Ok(working_space(&column(trace, name)?[window.clone()])) };
    let peak = |v: &[f64]| v.iter().fold(0.0, |m: f64, x| m.max(x.abs()));
    let [v_b, phi_dot, v_f, v_r] = [&states[7], &states[5], &states[1], &states[3]];
    let power: Vec<f64> = window
        .clone()
        .map(|k| {
            let rate_front = v_b[k] - p.b1 * phi_dot[k] - v_f[k];
            let rate_rear = v_b[k] + p.b2 * phi_dot[k] - v_r[k];
            (u1[k] * rate_front).abs() + (u2[k] * rate_rear).abs()
        })
        .collect();
    Ok(RoadFigures {
        a_w_centre: weighted(&a_b)?,
        a_w_seat: weighted(&seat_trace)?,
        rms_a_b: rms(&a_b[window.clone()]),
        tyre_load,
        tyre_load_ratio: [tyre_load[0] / loads.front, tyre_load[1] / loads.rear],
        working_space: [space("suspension_deflection_front")?, space("suspension_deflection_rear")?],
        rms_force: [rms(&u1[window.clone()]), rms(&u2[window.clone()])],
        peak_force: [peak(&u1[window.clone()]), peak(&u2[window.clone()])],
        mean_power: power.iter().sum::<f64>() / power.len() as f64,
        lift_off,
        growth,
        samples: window.len(),
        dt,
    })
}

/// The speed on the roads, m/s.
pub fn speed(options: &Options) -> f64 {
    options.road.speed.unwrap_or_else(|| plant_parameter(options, "speed"))
}

/// The run of `controller` (None: the open loop) over `road_kind` on `vehicle`.
pub fn run_one(
    options: &Options,
    cache: &mut FmuCache,
    controller: Option<&str>,
    road_kind: &Road,
    vehicle: Vehicle,
) -> RoadOutcome {
    let (step, _) = step(options, controller);
    let road = &options.road;
    let started = Instant::now();
    let result = (|| {
        let plant = cache.get(&options.fmu_dir.join("HalfCar.fmu"))?;
        let road_fmu = cache.get(&options.fmu_dir.join(format!("{ROAD_ID}.fmu")))?;
        let controller_fmu = match controller {
            Some(name) => Some(cache.get(&options.fmu_dir.join(format!("{name}.fmu")))?),
            None => None,
        };
        let v = speed(options);
        let mut plant_parameters = [options.plant_parameters.clone(), vehicle.plant_parameters()].concat();
        plant_parameters.push(("bump_height".into(), 0.0));
        plant_parameters.push(("speed".into(), v));
        let end_time = road.end_time();
        let record_every = ((options.record / step).round() as usize).max(1);
        let scenario = Scenario {
            step,
            coupling: options.coupling,
            end_time,
            plant_parameters,
            // The force limits go to every controller that has them (UKF_STC's sampled law has none).
            controller_parameters: vehicle
                .controller_parameters(|name| plant_parameter(options, name))
                .into_iter()
                .filter(|(name, _)| controller_fmu.as_ref().is_some_and(|f| f.description.variables.contains_key(name)))
                .collect(),
            record_every,
        };
        let input = match road_kind {
            Road::Iso(class) => RoadInput {
                fmu: &road_fmu,
                parameters: vec![
                    ("profile".into(), f64::from(profile_kind::ISO8608)),
                    ("iso_class".into(), *class as usize as f64),
                    ("iso_seed".into(), road.seed as f64),
                    ("speed".into(), v),
                    // By default the road does not repeat within the run.
                    ("iso_length".into(), road.length.unwrap_or((v * end_time).max(1.0))),
                ],
                strings: Vec::new(),
            },
            Road::Table(file) => RoadInput {
                fmu: &road_fmu,
                parameters: vec![("profile".into(), f64::from(profile_kind::TABLE)), ("speed".into(), v)],
                strings: vec![("table_file".into(), file.clone())],
            },
        };
        let run =
            run_loop(&plant, controller_fmu.as_deref(), Some(&input), &scenario, |n| plant_parameter(options, n))?;
        let figures = match run.diverged_at {
            Some(_) => None,
            None => Some(figures(&run.trace, road.warmup, road.seat, &HalfCarParameters::default())?),
        };
        Ok((run, figures))
    })();
    RoadOutcome {
        name: controller.unwrap_or("open loop").to_string(),
        road: road_kind.clone(),
        step,
        wall_seconds: started.elapsed().as_secs_f64(),
        result,
    }
}

const ROAD_ID: &str = halfcar_fmu::interface::fmus::ROAD.model_identifier;

/// The line printed when a road run ends.
pub fn progress_line(outcome: &RoadOutcome) -> String {
    let what = format!("{} {}", outcome.road.label(), outcome.name);
    match &outcome.result {
        Ok((run, Some(f))) => format!(
            "{what:<38} h = {:<7} {:>8} steps {:>6.2} s   a_w {:.4} m/s2",
            format!("{:e}", outcome.step),
            run.steps,
            outcome.wall_seconds,
            f.a_w_centre
        ),
        Ok((run, None)) => format!("{what:<38} DIVERGED at t = {:.4} s", run.diverged_at.unwrap_or(f64::NAN)),
        Err(e) => format!("{what:<38} FAILED: {e}"),
    }
}

/// The road table's header.
pub const HEADER: [&str; 15] = [
    "run",
    "a_w centre",
    "comfort (ISO 2631-1 C.2.3)",
    "a_w seat",
    "RMS a_b",
    "tyre load f RMS",
    "tyre load r RMS",
    "SWS f RMS / peak",
    "SWS r RMS / peak",
    "u1 RMS / peak",
    "u2 RMS / peak",
    "mean power",
    "tyre off road f / r",
    "RMS growth",
    "step",
];

/// A [`RoadFigures::growth`] above this marks a response that does not settle.
pub const GROWTH_LIMIT: f64 = 1.3;

/// The cells of one row: the figures, or one line saying why there are none.
pub fn cells(outcome: &RoadOutcome) -> Result<Vec<String>, String> {
    match &outcome.result {
        Ok((_, Some(f))) => {
            // m/s^2 throughout (the unit of ISO 2631-1's comfort ranges), 4 significant digits.
            let ms2 = |v: f64| if v >= 0.01 || v == 0.0 { format!("{v:.4} m/s²") } else { format!("{v:.3e} m/s²") };
            let share = |v: f64| if v == 0.0 { "0".to_string() } else { format!("{:.2} %", 100.0 * v) };
            let growth = if f.growth > GROWTH_LIMIT {
                format!("{:.2} NOT SETTLED", f.growth)
            } else {
                format!("{:.2}", f.growth)
            };
            Ok(vec![
                outcome.name.clone(),
                ms2(f.a_w_centre),
                comfort::describe(f.a_w_centre),
                ms2(f.a_w_seat),
                ms2(f.rms_a_b),
                format!("{} ({:.2} %)", si(f.tyre_load[0], "N"), 100.0 * f.tyre_load_ratio[0]),
                format!("{} ({:.2} %)", si(f.tyre_load[1], "N"), 100.0 * f.tyre_load_ratio[1]),
                format!("{} / {}", si(f.working_space[0].rms, "m"), si(f.working_space[0].peak, "m")),
                format!("{} / {}", si(f.working_space[1].rms, "m"), si(f.working_space[1].peak, "m")),
                format!("{} / {}", si(f.rms_force[0], "N"), si(f.peak_force[0], "N")),
                format!("{} / {}", si(f.rms_force[1], "N"), si(f.peak_force[1], "N")),
                si(f.mean_power, "W"),
                format!("{} / {}", share(f.lift_off[0]), share(f.lift_off[1])),
                growth,
                format!("{:e} s", outcome.step),
            ])
        }
        Ok((run, None)) => Err(format!(
            "{}: the loop diverged at t = {:.4} s: no figures",
            outcome.name,
            run.diverged_at.unwrap_or(f64::NAN)
        )),
        Err(e) => Err(format!("{}: failed: {e}", outcome.name)),
    }
}

/// The title of the table of one class.
pub fn title(options: &Options, road: &Road) -> String {
    let v = speed(options);
    let class = match road {
        Road::Iso(class) => *class,
        Road::Table(file) => {
            return format!(
                "Measured road {file}, {v:.4} m/s ({:.1} km/h), figures over {} s after {} s",
                v * 3.6,
                options.road.duration,
                options.road.warmup
            )
        }
    };
    format!(
        "ISO 8608 class {} (Gd(n0) = {} x 1e-6 m^3), {:.4} m/s ({:.1} km/h), seed {}, figures over {} s after {} s",
        class.letter(),
        class.gd_n0() * 1e6,
        v,
        v * 3.6,
        options.road.seed,
        options.road.duration,
        options.road.warmup
    )
}

/// The outcomes on `road`, in run order.
pub fn of_road<'a>(outcomes: &'a [RoadOutcome], road: &Road) -> Vec<&'a RoadOutcome> {
    outcomes.iter().filter(|o| &o.road == road).collect()
}

pub fn text_tables(options: &Options, outcomes: &[RoadOutcome]) -> String {
    let mut out = String::new();
    for road in options.road.roads() {
        let rows: Vec<&RoadOutcome> = of_road(outcomes, &road);
        let good: Vec<Vec<String>> = rows.iter().filter_map(|o| cells(o).ok()).collect();
        let widths: Vec<usize> = (0..HEADER.len())
            .map(|c| good.iter().map(|r| r[c].chars().count()).chain([HEADER[c].chars().count()]).max().unwrap_or(0))
            .collect();
        let line = |cells: &[String]| -> String {
            let padded: Vec<String> = cells
                .iter()
                .zip(&widths)
                .enumerate()
                .map(|(i, (c, w))| {
                    let pad = " ".repeat(w - c.chars().count());
                    if i == 0 || i == 2 {
                        format!("{c}{pad}")
                    } else {
                        format!("{pad}{c}")
                    }
                })
                .collect();
            padded.join("  ")
        };
        let _ = writeln!(out, "{}", title(options, &road));
        let _ = writeln!(out, "{}", line(&HEADER.map(String::from)));
        let _ = writeln!(out, "{}", "-".repeat(widths.iter().sum::<usize>() + 2 * (widths.len() - 1)));
        for row in &rows {
            match cells(row) {
                Ok(c) => {
                    let _ = writeln!(out, "{}", line(&c));
                }
                Err(e) => {
                    let _ = writeln!(out, "{e}");
                }
            }
        }
        let _ = writeln!(out);
    }
    let loads = static_loads(&HalfCarParameters::default());
    let _ = writeln!(
        out,
        "static tyre loads: front {}, rear {}; SWS: suspension working space (deflection); seat {} m ahead of the centre of mass;\n\
         tyre off road: share of the time the tyre is extended beyond its static compression (the linear tyre pulls on the road);\n\
         RMS growth: RMS tyre deflection over the second half of the window / the first half, above {GROWTH_LIMIT}: NOT SETTLED (the figures depend on the run length)",
        si(loads.front, "N"),
        si(loads.rear, "N"),
        options.road.seat
    );
    out
}

pub fn markdown(options: &Options, outcomes: &[RoadOutcome]) -> String {
    let mut out = String::new();
    for road in options.road.roads() {
        let _ = writeln!(out, "**{}**\n", title(options, &road));
        let _ = writeln!(out, "| {} |", HEADER.join(" | "));
        let _ = writeln!(out, "|{}", " --- |".repeat(HEADER.len()));
        for row in of_road(outcomes, &road) {
            match cells(row) {
                Ok(c) => {
                    let _ = writeln!(out, "| {} |", c.join(" | "));
                }
                Err(e) => {
                    let _ = writeln!(out, "| {e} |{}", " |".repeat(HEADER.len() - 1));
                }
            }
        }
        let _ = writeln!(out);
    }
    out
}

/// `{"speed": .., "runs": [{"class": "C", "run": "LQR", "a_w_centre": .., ...}]}`, exact values
/// (shortest round-trip representation), null where a run has no figures.
pub fn json(options: &Options, outcomes: &[RoadOutcome], total_seconds: f64) -> String {
    let number = |v: f64| if v.is_finite() { format!("{v:?}") } else { "null".into() };
    let mut out = String::new();
    let _ = write!(
        out,
        "{{\n  \"speed\": {},\n  \"seed\": {},\n  \"duration\": {},\n  \"warmup\": {},\n  \"seat\": {},\n  \"wall_seconds\": {},\n  \"runs\": [",
        number(speed(options)),
        options.road.seed,
        number(options.road.duration),
        number(options.road.warmup),
        number(options.road.seat),
        number(total_seconds)
    );
    for (i, o) in outcomes.iter().enumerate() {
        let _ = write!(
            out,
            "{}\n    {{\"class\": \"{}\", \"run\": \"{}\", \"file\": \"{}\", \"step\": {}",
            if i == 0 { "" } else { "," },
            o.road.key(),
            o.name,
            file_stem(&o.name),
            number(o.step)
        );
        match &o.result {
            Ok((run, figures)) => {
                let _ = write!(out, ", \"diverged_at\": {}", run.diverged_at.map_or("null".into(), number));
                if let Some(f) = figures {
                    let fields = [
                        ("a_w_centre", f.a_w_centre),
                        ("a_w_seat", f.a_w_seat),
                        ("rms_a_b", f.rms_a_b),
                        ("tyre_load_front", f.tyre_load[0]),
                        ("tyre_load_rear", f.tyre_load[1]),
                        ("tyre_load_ratio_front", f.tyre_load_ratio[0]),
                        ("tyre_load_ratio_rear", f.tyre_load_ratio[1]),
                        ("sws_rms_front", f.working_space[0].rms),
                        ("sws_peak_front", f.working_space[0].peak),
                        ("sws_rms_rear", f.working_space[1].rms),
                        ("sws_peak_rear", f.working_space[1].peak),
                        ("rms_u1", f.rms_force[0]),
                        ("peak_u1", f.peak_force[0]),
                        ("rms_u2", f.rms_force[1]),
                        ("peak_u2", f.peak_force[1]),
                        ("mean_power", f.mean_power),
                        ("lift_off_front", f.lift_off[0]),
                        ("lift_off_rear", f.lift_off[1]),
                        ("growth", f.growth),
                        ("dt", f.dt),
                    ];
                    for (name, value) in fields {
                        let _ = write!(out, ", \"{name}\": {}", number(value));
                    }
                    let _ = write!(out, ", \"samples\": {}", f.samples);
                }
            }
            Err(e) => {
                let _ = write!(out, ", \"error\": \"{}\"", e.replace('\\', "\\\\").replace('"', "\\\""));
            }
        }
        out.push('}');
    }
    out.push_str("\n  ]\n}\n");
    out
}

/// The roads to run, after checking that they can be: Road.fmu is there, there is a road, and no
/// run needs more communication steps than the master keeps in memory.
pub fn check(options: &Options, jobs: &[Option<String>]) -> Result<Vec<Road>, String> {
    if !options.fmu_dir.join(format!("{ROAD_ID}.fmu")).is_file() {
        return Err(format!("{}/{ROAD_ID}.fmu not found: run `cargo build --release`", options.fmu_dir.display()));
    }
    let roads = options.road.roads();
    if roads.is_empty() {
        return Err("no road to run: --road-classes none and no --road-table".into());
    }
    let end = options.road.end_time();
    for job in jobs {
        let (h, source) = step(options, job.as_deref());
        if end / h > MAX_STEPS {
            return Err(format!(
                "a road run of {end} s at a step of {h} s ({source}) is {:.3e} communication steps: at most {MAX_STEPS:e} (memory)",
                end / h
            ));
        }
    }
    Ok(roads)
}

/// The line that announces the road runs.
pub fn summary_line(options: &Options, roads: &[Road]) -> String {
    let labels: Vec<String> = roads.iter().map(Road::label).collect();
    format!(
        "roads: {} at {:.1} km/h, seed {}, {} s each ({} s warm-up + {} s of figures)",
        labels.join(", "),
        speed(options) * 3.6,
        options.road.seed,
        options.road.end_time(),
        options.road.warmup,
        options.road.duration
    )
}

/// Prints the road tables of one vehicle's runs and writes `roads.md`, `roads.json` to `out`; a
/// failed run is printed on one line.
pub fn report(options: &Options, outcomes: &[RoadOutcome], out: &std::path::Path, total: f64) -> Result<(), String> {
    print!("{}", text_tables(options, outcomes));
    let write = |name: &str, text: &str| {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
    };
    write("roads.md", &markdown(options, outcomes))?;
    write("roads.json", &json(options, outcomes, total))?;
    println!("written to {}/: roads.md, roads.json", out.display());
    for outcome in outcomes {
        if let Err(e) = &outcome.result {
            eprintln!("halfcar: road {}: {}: {e}", outcome.road.label(), outcome.name);
        }
    }
    Ok(())
}
