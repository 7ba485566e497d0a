//! The small co-simulation master the command line uses. It loads packaged FMUs through their C
//! ABI (`fmu::LoadedFmu`) and runs a fixed communication step:
//!
//! ```text
//! at each communication point t:
//!   y = plant outputs -> controller inputs (connected by name)
//!   u = controller outputs (direct feedthrough) -> plant inputs u1, u2
//!   interpolating: dy/dt (fmi2GetRealOutputDerivatives of the plant, now that it has u)
//!                  -> fmi2SetRealInputDerivatives of the controller;
//!                  du/dt (of the controller, now that it has dy/dt) -> the plant
//!   record; then both do a step of length h from t
//! ```
//!
//! With a road FMU ([`RoadInput`], e.g. `Road.fmu`), each communication point starts with its
//! outputs `road_front`, `road_rear` -> the plant inputs of the same names (and, interpolating,
//! their first derivatives), before the plant's outputs are read; the road steps with the others.
//!
//! Interpolating, each FMU integrates its inputs over the step as the first-order ramps
//! y(t) + dy/dt (s - t) (FMI 2.0 section 4.1.2, fmi2SetRealInputDerivatives), on every connection
//! whose producer declares maxOutputDerivativeOrder >= 1 and whose consumer declares
//! canInterpolateInputs; elsewhere, and on every connection with [`Coupling::Hold`], the input is
//! held (zero-order hold). Holding, the loop's sampling error is first order in the step h;
//! interpolating, it is second order.
//!
//! `tests/python/support/cosim.py` makes the same fmi2 calls in the same order through fmpy, so both
//! masters give the same numbers to rounding. `run_bump` computes the figures (`Summary`) over
//! every communication point while it keeps only every n-th in the trace, so that runs of millions
//! of steps stay small in memory. A loop that blows up ends its run (`Run::diverged_at`) instead
//! of handing non-finite values to an FMU.

pub mod fmu;
pub mod vehicle;

use fmu::{LoadedFmu, Slave};
use vehicle::{VehicleAccumulator, VehicleSummary};

/// Gravity for the static tyre deflections, m/s^2.
const GRAVITY: f64 = 9.81;

/// The communication step of a run: the DefaultExperiment step of the controller FMU (the step at
/// which its documented loop is within its stated accuracy), or of the plant for the open loop.
pub fn default_step(fmu: &std::path::Path) -> Result<f64, String> {
    let description = fmu::ModelDescription::of_fmu(fmu)?;
    description
        .default_step
        .ok_or_else(|| format!("{}: the modelDescription states no DefaultExperiment stepSize", fmu.display()))
}

/// How the master hands a value from one FMU to the other over a communication step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Coupling {
    /// First-order input derivatives wherever both sides declare them (module docs); a
    /// zero-order hold elsewhere.
    #[default]
    Interpolate,
    /// A zero-order hold on every connection.
    Hold,
}

/// The bump run: plant parameters to override, communication step, end time.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub step: f64,
    pub coupling: Coupling,
    pub end_time: f64,
    pub plant_parameters: Vec<(String, f64)>,
    /// Parameters of the controller FMU (Real, Integer or Boolean, by name: its output limits, the
    /// main job's --set), set before its initialization after the plant parameters it shares.
    pub controller_parameters: Vec<(String, f64)>,
    /// Keep every `record_every`-th communication point in the trace (and the last one); the
    /// figures of `Run::summary` use every point all the same. 0 or 1: keep all.
    pub record_every: usize,
}

/// A road FMU driving the plant's inputs `road_front`, `road_rear` (connected by name), with the
/// parameters to set on it before initialization.
pub struct RoadInput<'a> {
    pub fmu: &'a LoadedFmu,
    /// Real, Integer or Boolean parameters (`Slave::set_parameter`).
    pub parameters: Vec<(String, f64)>,
    /// String parameters (a table profile's file).
    pub strings: Vec<(String, String)>,
}

/// The names of the road connections: road FMU output -> plant input of the same name.
pub const ROAD_CONNECTIONS: [&str; 2] = ["road_front", "road_rear"];

/// A co-simulated bump: the (thinned) trace, the figures over every communication point, and
/// what the controller reports about itself.
#[derive(Clone, Debug)]
pub struct Run {
    pub trace: Trace,
    pub summary: Summary,
    /// Communication steps done.
    pub steps: usize,
    /// The time at which the loop blew up (a non-finite output or |x_b| > 1e6 m), if it did;
    /// the run stops there and the figures cover what was done.
    pub diverged_at: Option<f64>,
    /// The controller's calculated parameters after initialization (order, gains, analysis).
    pub controller_parameters: Vec<(String, f64)>,
    /// What the honest vehicle did (None: the plant has no vehicle outputs).
    pub vehicle: Option<VehicleSummary>,
}

impl Run {
    pub fn controller_parameter(&self, name: &str) -> Option<f64> {
        self.controller_parameters.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
}

/// Samples of named signals at communication points.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub names: Vec<String>,
    pub time: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
}

impl Trace {
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let index = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[index]).collect())
    }

    /// time, then every signal; values round-trip exactly (the shortest representation, Ryu).
    pub fn to_csv(&self) -> String {
        let mut out = format!("time,{}\n", self.names.join(","));
        out.reserve(self.time.len() * (self.names.len() + 1) * 12);
        let mut buffer = ryu::Buffer::new();
        for (t, row) in self.time.iter().zip(&self.rows) {
            out.push_str(buffer.format(*t));
            for v in row {
                out.push(',');
                out.push_str(buffer.format(*v));
            }
            out.push('\n');
        }
        out
    }
}

/// Connections between a controller and the plant, by variable name.
struct Wiring {
    plant_outputs: Vec<u32>,
    plant_output_names: Vec<String>,
    /// (index into plant outputs, controller input reference)
    controller_inputs: Vec<(usize, u32)>,
    /// controller output reference -> plant input reference
    controller_outputs: Vec<u32>,
    plant_inputs: Vec<u32>,
}

fn wire(plant: &Slave, controller: Option<&Slave>) -> Result<Wiring, String> {
    let plant_output_names = plant.description().outputs.clone();
    let plant_outputs = plant.references(&plant_output_names.iter().map(String::as_str).collect::<Vec<_>>())?;
    let mut wiring = Wiring {
        plant_outputs,
        plant_output_names,
        controller_inputs: Vec::new(),
        controller_outputs: Vec::new(),
        plant_inputs: Vec::new(),
    };
    if let Some(controller) = controller {
        for (name, (reference, causality)) in &controller.description().variables {
            if causality == "input" {
                if let Some(index) = wiring.plant_output_names.iter().position(|n| n == name) {
                    wiring.controller_inputs.push((index, *reference));
                }
            }
            if causality == "output" {
                if let Some((plant_input, plant_causality)) = plant.description().variables.get(name) {
                    if plant_causality == "input" {
                        wiring.controller_outputs.push(*reference);
                        wiring.plant_inputs.push(*plant_input);
                    }
                }
            }
        }
        wiring.controller_inputs.sort();
        if wiring.controller_outputs.is_empty() {
            return Err(format!(
                "{} has no output named like a plant input",
                controller.description().model_identifier
            ));
        }
    }
    Ok(wiring)
}

/// Runs the plant alone (`controller` None) or in closed loop with a controller FMU; the trace
/// keeps every communication point.
pub fn co_simulate(
    plant_fmu: &LoadedFmu,
    controller_fmu: Option<&LoadedFmu>,
    scenario: &Scenario,
) -> Result<Trace, String> {
    let scenario = Scenario { record_every: 1, ..scenario.clone() };
    let run = run_bump(plant_fmu, controller_fmu, &scenario, |_| f64::NAN)?;
    match run.diverged_at {
        Some(t) => Err(format!("the loop diverged at t = {t} s")),
        None => Ok(run.trace),
    }
}

/// |x_b| above this (m) counts as a diverged loop.
const DIVERGED: f64 = 1e6;

/// The co-simulation of the module docs, with the figures computed over every communication
/// point. `parameter` gives the plant parameters the figures need (b1, b2, masses, tyre
/// stiffnesses) as the run uses them.
pub fn run_bump(
    plant_fmu: &LoadedFmu,
    controller_fmu: Option<&LoadedFmu>,
    scenario: &Scenario,
    parameter: impl Fn(&str) -> f64,
) -> Result<Run, String> {
    run_loop(plant_fmu, controller_fmu, None, scenario, parameter)
}

/// [`run_bump`] with the plant's road inputs driven by a road FMU (module docs): the three-FMU
/// system road -> plant <-> controller. The caller sets the plant's own bump to zero if the road
/// FMU is to be the only road (`Scenario::plant_parameters`).
pub fn run_loop(
    plant_fmu: &LoadedFmu,
    controller_fmu: Option<&LoadedFmu>,
    road_input: Option<&RoadInput>,
    scenario: &Scenario,
    parameter: impl Fn(&str) -> f64,
) -> Result<Run, String> {
    if !(scenario.step > 0.0 && scenario.end_time > 0.0 && scenario.step.is_finite() && scenario.end_time.is_finite()) {
        return Err(format!("step {} and end time {} must be positive", scenario.step, scenario.end_time));
    }
    let mut plant = plant_fmu.instantiate("plant")?;
    let parameters: Vec<(&str, f64)> = scenario.plant_parameters.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    plant.initialize(0.0, &parameters)?;
    let mut controller_parameters = Vec::new();
    let mut controller = match controller_fmu {
        Some(fmu) => {
            let mut slave = fmu.instantiate("controller")?;
            // The controller designs for the same vehicle: pass it the plant parameters it knows.
            let mut shared: Vec<(&str, f64)> =
                parameters.iter().filter(|(n, _)| slave.description().variables.contains_key(*n)).copied().collect();
            shared.extend(scenario.controller_parameters.iter().map(|(n, v)| (n.as_str(), *v)));
            slave.initialize(0.0, &shared)?;
            controller_parameters = slave.calculated_parameters()?;
            Some(slave)
        }
        None => None,
    };
    let mut road = match road_input {
        Some(input) => {
            let mut slave = input.fmu.instantiate("road")?;
            for (name, text) in &input.strings {
                slave.set_string(name, text)?;
            }
            let parameters: Vec<(&str, f64)> = input.parameters.iter().map(|(n, v)| (n.as_str(), *v)).collect();
            slave.initialize(0.0, &parameters)?;
            Some(slave)
        }
        None => None,
    };
    let wiring = wire(&plant, controller.as_ref())?;
    // Which connections carry first-order derivatives: the producer gives them, the consumer
    // takes them (the modelDescriptions' CoSimulation attributes).
    let interpolates = |producer: &Slave, consumer: &Slave| {
        scenario.coupling == Coupling::Interpolate
            && producer.description().max_output_derivative_order >= 1
            && consumer.description().can_interpolate_inputs
    };
    let (ramp_to_controller, ramp_to_plant) = match controller.as_ref() {
        Some(c) => (interpolates(&plant, c), interpolates(c, &plant)),
        None => (false, false),
    };
    let (road_outputs, road_inputs) = match road.as_ref() {
        Some(r) => (r.references(&ROAD_CONNECTIONS)?, plant.references(&ROAD_CONNECTIONS)?),
        None => (Vec::new(), Vec::new()),
    };
    let ramp_road = road.as_ref().is_some_and(|r| interpolates(r, &plant));
    let mut heights = [0.0; 2];
    let mut height_rates = [0.0; 2];
    let mut names = wiring.plant_output_names.clone();
    names.extend(["u1".to_string(), "u2".to_string()]);
    let mut accumulator = Accumulator::new(&names, scenario.end_time, &parameter)?;
    let limits = [parameter("force_limit_front"), parameter("force_limit_rear")];
    let mut vehicle = VehicleAccumulator::new(&names, scenario.step, limits);
    let mut trace = Trace { names, ..Trace::default() };
    let steps = (scenario.end_time / scenario.step).round() as usize;
    let every = scenario.record_every.max(1);
    let x_b = trace.names.iter().position(|n| n == "x_b").ok_or("the plant has no output x_b")?;
    let mut y = vec![0.0; wiring.plant_outputs.len()];
    let mut u = vec![0.0; wiring.controller_outputs.len()];
    let mut du = vec![0.0; wiring.controller_outputs.len()];
    let (u1, u2) = (plant.references(&["u1"])?[0], plant.references(&["u2"])?[0]);
    let mut row = vec![0.0; trace.names.len()];
    let input_references: Vec<u32> = wiring.controller_inputs.iter().map(|(_, r)| *r).collect();
    let linked_outputs: Vec<u32> = wiring.controller_inputs.iter().map(|(i, _)| wiring.plant_outputs[*i]).collect();
    let mut input_values = vec![0.0; input_references.len()];
    let mut input_rates = vec![0.0; input_references.len()];
    accumulator.abs_x_b.reserve(steps + 1);
    trace.time.reserve(steps / every + 2);
    trace.rows.reserve(steps / every + 2);
    let mut diverged_at = None;
    let mut done = 0;
    for k in 0..=steps {
        let time = k as f64 * scenario.step;
        if let Some(road) = road.as_mut() {
            road.get(&road_outputs, &mut heights)?;
            plant.set(&road_inputs, &heights)?;
            if ramp_road {
                road.get_output_derivatives(&road_outputs, &mut height_rates)?;
                plant.set_input_derivatives(&road_inputs, &height_rates)?;
            }
        }
        plant.get(&wiring.plant_outputs, &mut y)?;
        if let Some(controller) = controller.as_mut() {
            if y.iter().any(|v| !v.is_finite()) {
                diverged_at = Some(time);
                break;
            }
            for (value, (i, _)) in input_values.iter_mut().zip(&wiring.controller_inputs) {
                *value = y[*i];
            }
            controller.set(&input_references, &input_values)?;
            controller.get(&wiring.controller_outputs, &mut u)?;
            if u.iter().any(|v| !v.is_finite()) {
                diverged_at = Some(time);
                break;
            }
            plant.set(&wiring.plant_inputs, &u)?;
            // fmi2SetReal ends an input's ramp: the derivatives go after the values, and dy/dt
            // after the plant has u(t), du/dt after the controller has dy/dt (du/dt = ... + D_c dy/dt).
            if ramp_to_controller {
                plant.get_output_derivatives(&linked_outputs, &mut input_rates)?;
                if input_rates.iter().any(|v| !v.is_finite()) {
                    diverged_at = Some(time);
                    break;
                }
                controller.set_input_derivatives(&input_references, &input_rates)?;
            }
            if ramp_to_plant {
                controller.get_output_derivatives(&wiring.controller_outputs, &mut du)?;
                if du.iter().any(|v| !v.is_finite()) {
                    diverged_at = Some(time);
                    break;
                }
                plant.set_input_derivatives(&wiring.plant_inputs, &du)?;
            }
            plant.get(&wiring.plant_outputs, &mut y)?;
        }
        let mut forces = [0.0; 2];
        plant.get(&[u1, u2], &mut forces)?;
        row[..y.len()].copy_from_slice(&y);
        row[y.len()..].copy_from_slice(&forces);
        accumulator.add(time, &row);
        if let Some(vehicle) = vehicle.as_mut().filter(|_| k < steps) {
            vehicle.add(&row);
        }
        if k % every == 0 || k == steps {
            trace.time.push(time);
            trace.rows.push(row.clone());
        }
        if row[x_b].abs() > DIVERGED || row.iter().any(|v| !v.is_finite()) {
            diverged_at = Some(time);
            break;
        }
        if k == steps {
            break;
        }
        plant.do_step(time, scenario.step)?;
        if let Some(controller) = controller.as_mut() {
            controller.do_step(time, scenario.step)?;
        }
        if let Some(road) = road.as_mut() {
            road.do_step(time, scenario.step)?;
        }
        done += 1;
    }
    plant.terminate()?;
    if let Some(controller) = controller.as_mut() {
        controller.terminate()?;
    }
    if let Some(road) = road.as_mut() {
        road.terminate()?;
    }
    let summary = accumulator.finish(&parameter);
    Ok(Run { trace, summary, steps: done, diverged_at, controller_parameters, vehicle: vehicle.map(|v| v.finish()) })
}

/// The figures of a bump run. Peaks are of the absolute value, over every communication point
/// from t = 0; RMS values are over the same points (the paper's "RMSE" of Table IV: the reference
/// is zero).
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    pub peak_x_b: f64,
    pub peak_x_b_time: f64,
    pub peak_phi: f64,
    pub peak_phi_time: f64,
    pub rms_x_b: f64,
    pub rms_phi: f64,
    pub peak_u1: f64,
    pub peak_u2: f64,
    /// Required power: the peak over time of |u1 s_f'| + |u2 s_r'|, the summed magnitudes of the
    /// power each actuator puts into (or takes from) its suspension, with the deflection rates
    /// s_f' = v_b - b1 phi_dot - v_f and s_r' = v_b + b2 phi_dot - v_r. W.
    pub peak_power: f64,
    pub peak_power_time: f64,
    /// Last time |x_b| exceeds 2% of its peak (the end time if it still does there).
    pub settling_time: f64,
    /// The last time of the run.
    pub end_time: f64,
    pub peak_suspension_travel_front: f64,
    pub peak_suspension_travel_rear: f64,
    /// Largest tyre extension beyond the road (positive: the tyre unloads).
    pub peak_tyre_extension_front: f64,
    pub peak_tyre_extension_rear: f64,
    /// Static compression of each tyre under the vehicle's weight: above it the tyre lifts off.
    pub static_tyre_deflection_front: f64,
    pub static_tyre_deflection_rear: f64,
    pub peak_a_b: f64,
    pub rms_a_b: f64,
    pub peak_x_f: f64,
    /// What is still moving at the end: max |x_f| and |u1| over the last second of the run
    /// (t >= end - 1 s).
    pub end_x_f: f64,
    pub end_u1: f64,
}

/// Streaming computation of a `Summary`, one communication point at a time.
struct Accumulator {
    columns: [usize; 14],
    window_start: f64,
    b1: f64,
    b2: f64,
    count: usize,
    abs_x_b: Vec<(f64, f64)>,
    peak: [(f64, f64); 8],
    squares: [f64; 3],
    tyre: [f64; 2],
    end: [f64; 2],
    peak_x_f: f64,
    last_time: f64,
}

const COLUMNS: [&str; 14] = [
    "x_b",
    "phi",
    "u1",
    "u2",
    "a_b",
    "suspension_deflection_front",
    "suspension_deflection_rear",
    "tyre_deflection_front",
    "tyre_deflection_rear",
    "v_b",
    "phi_dot",
    "v_f",
    "v_r",
    "x_f",
];

/// The trailing window of "what is still moving at the end", s.
pub const END_WINDOW: f64 = 1.0;

impl Accumulator {
    fn new(names: &[String], end_time: f64, parameter: &impl Fn(&str) -> f64) -> Result<Accumulator, String> {
        let mut columns = [0; 14];
        for (slot, name) in columns.iter_mut().zip(COLUMNS) {
            *slot = names.iter().position(|n| n == name).ok_or_else(|| format!("the trace has no {name}"))?;
        }
        Ok(Accumulator {
            columns,
            window_start: end_time - END_WINDOW,
            b1: parameter("b1"),
            b2: parameter("b2"),
            count: 0,
            abs_x_b: Vec::new(),
            peak: [(0.0, 0.0); 8],
            squares: [0.0; 3],
            tyre: [f64::NEG_INFINITY; 2],
            end: [0.0; 2],
            peak_x_f: 0.0,
            last_time: 0.0,
        })
    }

    fn add(&mut self, time: f64, row: &[f64]) {
        let v = |i: usize| row[self.columns[i]];
        let (x_b, phi, u1, u2, a_b) = (v(0), v(1), v(2), v(3), v(4));
        let rate_front = v(9) - self.b1 * v(10) - v(11);
        let rate_rear = v(9) + self.b2 * v(10) - v(12);
        let power = (u1 * rate_front).abs() + (u2 * rate_rear).abs();
        let peaks = [x_b, phi, u1, u2, power, v(5), v(6), a_b];
        for (p, value) in self.peak.iter_mut().zip(peaks) {
            if value.abs() > p.0 {
                *p = (value.abs(), time);
            }
        }
        for (s, value) in self.squares.iter_mut().zip([x_b, phi, a_b]) {
            *s += value * value;
        }
        self.tyre[0] = self.tyre[0].max(v(7));
        self.tyre[1] = self.tyre[1].max(v(8));
        if time >= self.window_start {
            self.end[0] = self.end[0].max(v(13).abs());
            self.end[1] = self.end[1].max(u1.abs());
        }
        self.peak_x_f = self.peak_x_f.max(v(13).abs());
        self.abs_x_b.push((time, x_b.abs()));
        self.count += 1;
        self.last_time = time;
    }
}

impl Accumulator {
    fn finish(self, parameter: &impl Fn(&str) -> f64) -> Summary {
        let count = self.count.max(1) as f64;
        let rms = |i: usize| (self.squares[i] / count).sqrt();
        let peak_x_b = self.peak[0].0;
        let settling_time =
            self.abs_x_b.iter().filter(|(_, v)| *v > 0.02 * peak_x_b).map(|(t, _)| *t).fold(0.0, f64::max);
        let (m_b, b1, b2) = (parameter("m_b"), parameter("b1"), parameter("b2"));
        Summary {
            peak_x_b,
            peak_x_b_time: self.peak[0].1,
            peak_phi: self.peak[1].0,
            peak_phi_time: self.peak[1].1,
            rms_x_b: rms(0),
            rms_phi: rms(1),
            peak_u1: self.peak[2].0,
            peak_u2: self.peak[3].0,
            peak_power: self.peak[4].0,
            peak_power_time: self.peak[4].1,
            settling_time,
            end_time: self.last_time,
            peak_suspension_travel_front: self.peak[5].0,
            peak_suspension_travel_rear: self.peak[6].0,
            peak_tyre_extension_front: self.tyre[0],
            peak_tyre_extension_rear: self.tyre[1],
            static_tyre_deflection_front: (m_b * GRAVITY * b2 / (b1 + b2) + parameter("m_wf") * GRAVITY)
                / parameter("k_tf"),
            static_tyre_deflection_rear: (m_b * GRAVITY * b1 / (b1 + b2) + parameter("m_wr") * GRAVITY)
                / parameter("k_tr"),
            peak_a_b: self.peak[7].0,
            rms_a_b: rms(2),
            peak_x_f: self.peak_x_f,
            end_x_f: self.end[0],
            end_u1: self.end[1],
        }
    }
}

impl Summary {
    /// Figures of a trace (every row counts); `parameter` gives the plant parameters (b1, b2 for
    /// the deflection rates, masses and tyre stiffnesses for the static tyre loads).
    pub fn of(trace: &Trace, parameter: impl Fn(&str) -> f64) -> Result<Summary, String> {
        let end_time = trace.time.last().copied().unwrap_or(0.0);
        let mut accumulator = Accumulator::new(&trace.names, end_time, &parameter)?;
        for (t, row) in trace.time.iter().zip(&trace.rows) {
            accumulator.add(*t, row);
        }
        Ok(accumulator.finish(&parameter))
    }

    pub fn front_tyre_lifts_off(&self) -> bool {
        self.peak_tyre_extension_front > self.static_tyre_deflection_front
    }

    pub fn rear_tyre_lifts_off(&self) -> bool {
        self.peak_tyre_extension_rear > self.static_tyre_deflection_rear
    }

    /// |x_b| is still above 2% of its peak at the end of the run.
    pub fn settled(&self) -> bool {
        self.settling_time < self.end_time
    }
}
