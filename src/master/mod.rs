//! The small co-simulation master the command line uses. It loads packaged FMUs through their C
//! ABI (`fmu::LoadedFmu`) and runs a fixed communication step:
//!
//! ```text
//! at each communication point t:
//!   plant outputs -> controller inputs (connected by name)
//!   controller outputs (direct feedthrough) -> plant inputs u1, u2
//!   record; then both do a step of length h from t
//! ```

pub mod fmu;

use fmu::{LoadedFmu, Slave};

/// Gravity for the static tyre deflections, m/s^2.
const GRAVITY: f64 = 9.81;

/// The bump run: plant parameters to override, communication step, end time.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub step: f64,
    pub end_time: f64,
    pub plant_parameters: Vec<(String, f64)>,
}

/// Samples of named signals at every communication point.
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

    pub fn to_csv(&self) -> String {
        let mut out = format!("time,{}\n", self.names.join(","));
        for (t, row) in self.time.iter().zip(&self.rows) {
            let values: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
            out.push_str(&format!("{t},{}\n", values.join(",")));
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
            return Err(format!("{} has no output named like a plant input", controller.description().model_identifier));
        }
    }
    Ok(wiring)
}

/// Runs the plant alone (`controller` None) or in closed loop with a controller FMU.
pub fn co_simulate(plant_fmu: &LoadedFmu, controller_fmu: Option<&LoadedFmu>, scenario: &Scenario) -> Result<Trace, String> {
    if !(scenario.step > 0.0 && scenario.end_time > 0.0) {
        return Err(format!("step {} and end time {} must be positive", scenario.step, scenario.end_time));
    }
    let mut plant = plant_fmu.instantiate("plant")?;
    let parameters: Vec<(&str, f64)> = scenario.plant_parameters.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    plant.initialize(0.0, &parameters)?;
    let mut controller = match controller_fmu {
        Some(fmu) => {
            let mut slave = fmu.instantiate("controller")?;
            // The controller designs for the same vehicle: pass it the plant parameters it knows.
            let shared: Vec<(&str, f64)> =
                parameters.iter().filter(|(n, _)| slave.description().variables.contains_key(*n)).copied().collect();
            slave.initialize(0.0, &shared)?;
            Some(slave)
        }
        None => None,
    };
    let wiring = wire(&plant, controller.as_ref())?;
    let mut names = wiring.plant_output_names.clone();
    names.extend(["u1".to_string(), "u2".to_string()]);
    let mut trace = Trace { names, ..Trace::default() };
    let steps = (scenario.end_time / scenario.step).round() as usize;
    let mut y = vec![0.0; wiring.plant_outputs.len()];
    let mut u = vec![0.0; wiring.controller_outputs.len()];
    let (u1, u2) = (plant.references(&["u1"])?[0], plant.references(&["u2"])?[0]);
    for k in 0..=steps {
        let time = k as f64 * scenario.step;
        plant.get(&wiring.plant_outputs, &mut y)?;
        if let Some(controller) = controller.as_mut() {
            let (references, values): (Vec<u32>, Vec<f64>) =
                wiring.controller_inputs.iter().map(|(i, r)| (*r, y[*i])).unzip();
            controller.set(&references, &values)?;
            controller.get(&wiring.controller_outputs, &mut u)?;
            plant.set(&wiring.plant_inputs, &u)?;
            plant.get(&wiring.plant_outputs, &mut y)?;
        }
        let mut forces = [0.0; 2];
        plant.get(&[u1, u2], &mut forces)?;
        let mut row = y.clone();
        row.extend(forces);
        trace.time.push(time);
        trace.rows.push(row);
        if k == steps {
            break;
        }
        plant.do_step(time, scenario.step)?;
        if let Some(controller) = controller.as_mut() {
            controller.do_step(time, scenario.step)?;
        }
    }
    plant.terminate()?;
    if let Some(controller) = controller.as_mut() {
        controller.terminate()?;
    }
    Ok(trace)
}

/// The figures of a bump run.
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
    /// Last time |x_b| exceeds 2% of its peak.
    pub settling_time: f64,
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
}

fn peak_with_time(time: &[f64], values: &[f64]) -> (f64, f64) {
    values.iter().zip(time).fold((0.0, 0.0), |(p, pt), (v, t)| if v.abs() > p { (v.abs(), *t) } else { (p, pt) })
}

fn rms(values: &[f64]) -> f64 {
    (values.iter().map(|v| v * v).sum::<f64>() / values.len().max(1) as f64).sqrt()
}

impl Summary {
    /// Figures of a trace; `parameter` gives the plant parameters (for the static tyre loads).
    pub fn of(trace: &Trace, parameter: impl Fn(&str) -> f64) -> Result<Summary, String> {
        let column = |name: &str| trace.column(name).ok_or_else(|| format!("the trace has no {name}"));
        let (x_b, phi, a_b) = (column("x_b")?, column("phi")?, column("a_b")?);
        let (peak_x_b, peak_x_b_time) = peak_with_time(&trace.time, &x_b);
        let (peak_phi, peak_phi_time) = peak_with_time(&trace.time, &phi);
        let settling_time =
            trace.time.iter().zip(&x_b).filter(|(_, v)| v.abs() > 0.02 * peak_x_b).map(|(t, _)| *t).fold(0.0, f64::max);
        let peak = |name: &str| column(name).map(|v| v.iter().fold(0.0f64, |m, x| m.max(x.abs())));
        let max = |name: &str| column(name).map(|v| v.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x)));
        let (m_b, b1, b2) = (parameter("m_b"), parameter("b1"), parameter("b2"));
        Ok(Summary {
            peak_x_b,
            peak_x_b_time,
            peak_phi,
            peak_phi_time,
            rms_x_b: rms(&x_b),
            rms_phi: rms(&phi),
            peak_u1: peak("u1")?,
            peak_u2: peak("u2")?,
            settling_time,
            peak_suspension_travel_front: peak("suspension_deflection_front")?,
            peak_suspension_travel_rear: peak("suspension_deflection_rear")?,
            peak_tyre_extension_front: max("tyre_deflection_front")?,
            peak_tyre_extension_rear: max("tyre_deflection_rear")?,
            static_tyre_deflection_front: (m_b * GRAVITY * b2 / (b1 + b2) + parameter("m_wf") * GRAVITY) / parameter("k_tf"),
            static_tyre_deflection_rear: (m_b * GRAVITY * b1 / (b1 + b2) + parameter("m_wr") * GRAVITY) / parameter("k_tr"),
            peak_a_b: peak("a_b")?,
            rms_a_b: rms(&a_b),
        })
    }

    pub fn front_tyre_lifts_off(&self) -> bool {
        self.peak_tyre_extension_front > self.static_tyre_deflection_front
    }

    pub fn rear_tyre_lifts_off(&self) -> bool {
        self.peak_tyre_extension_rear > self.static_tyre_deflection_rear
    }
}
