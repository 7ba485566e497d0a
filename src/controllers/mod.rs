//! The controller FMUs (docs/DESIGNS.md): each a thin [`Model`] around a design of
//! `crate::design`, sharing one LTI-controller model ([`LtiControllerModel`]).
//!
//! The design runs in `Model::initialize`, i.e. when the FMU leaves initialization mode, for the
//! plant parameters of the FMU (the `PlantParameters` block every controller shares with the plant)
//! and writes its calculated parameters. The controller x_c' = A_c x_c + B_c m, u = C_c x_c + D_c m,
//! with m the FMU's inputs in the order of the design ([z; r]), is integrated exactly over each
//! communication step for the held (or ramped) inputs (the matrix exponential of the controller and
//! its input exosystem, `lti::exosystem_transition`, cached per step size). The outputs are computed
//! from the current inputs in `update_outputs`, so they are right as soon as the master has set the
//! inputs, before the step (direct feedthrough D_c, declared in the interface).
//!
//! The baselines on the same plant: [`lqr`] and [`skyhook`] are static LTI controllers of the
//! same model; [`ukf_stc`], a sampled-data nonlinear controller, has a model of its own.

pub mod centralized_hinf;
pub mod centralized_pi;
pub mod decentralized_hinf;
pub mod decentralized_pi_inverse;
pub mod decentralized_pi_state_feedback;
pub mod decentralized_pid;
pub mod limited;
pub mod lqr;
pub mod sequential_pid;
pub mod skyhook;
pub mod ukf_stc;

use crate::design::analysis::analyze_poles;
use crate::design::Controller;
use crate::fmi2::variables::Values;
use crate::generated::blocks::{ClosedLoopReport, PlantParameters};
use crate::halfcar::HalfCarMatrices;
use crate::lti::{
    all_finite, apply_columns, ramp_exosystem, try_exosystem_transition, PackedMatrix, TransitionCache, TwoRows,
};
use crate::model::Model;
use nalgebra::DMatrix;

/// A designed controller with the linear plant, and the plant parameters, it was designed for.
pub struct Design {
    pub controller: Controller,
    pub plant: HalfCarMatrices,
    pub parameters: PlantParameters,
}

/// Designs the controller from the FMU's parameter values and writes the calculated parameters.
pub type DesignFn = fn(&mut Values) -> Result<Design, String>;

/// How long after the last bump event the closed loop's free response is followed for the peaks
/// that give the controller states' nominals, s.
const NOMINAL_TAIL: f64 = 2.0;

/// The nominal of each controller state: its peak in the continuous closed loop of the controller
/// and the linear plant it was designed for, driven by the HalfCar FMU's default bump (the
/// `RoadBump` block's start values: the documented use) over the whole run
/// (crate::halfcar::response): capped at FMI's default 1, and 1 for a state the bump does not reach.
pub fn state_nominals(design: &Design) -> Result<Vec<f64>, String> {
    let plant = &design.plant;
    let closed = crate::design::interconnect::closed_loop(&plant.system, &plant.e, &design.controller)
        .map_err(|e| e.to_string())?;
    let n = plant.system.states();
    let references = closed.b().ncols() - plant.e.ncols();
    let road = closed.b().columns(references, plant.e.ncols()).into_owned();
    let bump = crate::halfcar::RoadBump::from_block(
        &crate::generated::blocks::RoadBump::default(),
        design.parameters.b1 + design.parameters.b2,
    );
    let peaks = crate::halfcar::response::bump_response_peaks(closed.a(), &road, &bump, NOMINAL_TAIL)?;
    let plant_scale = peaks.largest(n);
    Ok((n..closed.states())
        .map(|i| crate::halfcar::response::nominal_from_peak(peaks.overall(i), plant_scale))
        .collect())
}

/// The plant of the FMU's plant parameters (validated).
pub fn plant_of(parameters: &PlantParameters) -> Result<HalfCarMatrices, String> {
    parameters.validate()?;
    let m = parameters.matrices();
    if m.system.a().iter().chain(m.system.b().iter()).any(|v| !v.is_finite()) {
        return Err("the plant parameters give a non-finite system matrix".into());
    }
    Ok(m)
}

/// A preset sets some tuning parameters itself, and never silently overrides one the user set:
/// `fields` pairs each parameter `preset` = `number` (`name`) sets with whether it is still at its
/// declared default (its exact start value).
///
/// # Errors
/// The parameters not at their defaults, named, with what to do instead.
pub fn refuse_set_beside_preset(number: i32, name: &str, sets: &str, fields: &[(&str, bool)]) -> Result<(), String> {
    let set: Vec<&str> = fields.iter().filter(|(_, at_default)| !at_default).map(|(field, _)| *field).collect();
    if set.is_empty() {
        return Ok(());
    }
    let (verb, pronoun) = if set.len() == 1 { ("is", "it") } else { ("are", "them") };
    Err(format!(
        "preset = {number} ({name}) sets the {sets}, but {} {verb} set too: leave {pronoun} at the default or use preset = 0",
        set.join(", ")
    ))
}

/// What every controller reports about its closed loop with the linear plant: order, slowest
/// closed-loop pole and the pole nearest j sqrt(k_tf / m_wf), the front wheel-hop frequency.
pub fn closed_loop_report(
    parameters: &PlantParameters,
    plant: &HalfCarMatrices,
    controller: &Controller,
) -> Result<ClosedLoopReport, String> {
    let analysis = analyze_poles(&plant.system, &plant.e, controller, parameters.wheel_hop_frequency())
        .map_err(|e| format!("the closed-loop analysis failed: {e}"))?;
    Ok(ClosedLoopReport {
        controller_order: i32::try_from(controller.order())
            .map_err(|_| "the controller order does not fit an Integer")?,
        closed_loop_slowest_pole: analysis.slowest.re,
        wheel_hop_pole_real: analysis.near_wheel_hop.re,
        wheel_hop_pole_imag: analysis.near_wheel_hop.im,
        wheel_hop_damping: analysis.near_wheel_hop_damping,
    })
}

/// Most inputs a controller FMU may have (the state-feedback one has 10): its input vector is
/// gathered on the stack.
const MAX_INPUTS: usize = 16;

/// A designed controller, ready to step: its matrices, D_c and, for the
/// output derivatives, [C_c A_c | C_c B_c | D_c] (du/dt from [x_c; m; dm/dt], 2 rows,
/// column-major).
#[derive(Clone, Debug)]
struct Ready {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: TwoRows,
    output_rates: Vec<f64>,
    /// A_c, B_c, C_c of the active states only (the stepped system).
    stepped: (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
    /// The nominal of each state (`state_nominals`).
    nominals: Vec<f64>,
}

/// The number of states before the trailing inert ones: a state is inert when its row and column
/// of A_c, its row of B_c and its column of C_c are zero (x' = 0, no input, no output), so that it
/// keeps its value over any step whatever the others do.
fn active_states(k: &crate::lti::StateSpace) -> usize {
    let inert = |i: usize| {
        k.a()
            .row(i)
            .iter()
            .chain(k.a().column(i).iter())
            .chain(k.b().row(i).iter())
            .chain(k.c().column(i).iter())
            .all(|v| *v == 0.0)
    };
    (0..k.states()).rev().find(|i| !inert(*i)).map_or(0, |i| i + 1)
}

/// [M | N | ...] of matrices with the same rows, column-major.
fn packed_columns(blocks: &[&DMatrix<f64>]) -> Vec<f64> {
    blocks.iter().flat_map(|m| m.as_slice().iter().copied()).collect()
}

/// The model behind every controller FMU.
///
/// A step computes x_c(t + h) = [Phi | Gamma] [x_c; m; dm/dt] and, in the same product, the
/// free part of the next outputs C_c x_c(t + h) = C_c [Phi | Gamma] [x_c; m; dm/dt]: the cached
/// transition is [C_c Phi | C_c Gamma] stacked on [Phi | Gamma]. Reading the outputs then adds
/// D_c m for the inputs set since.
#[derive(Clone, Debug)]
pub struct LtiControllerModel {
    design_fn: DesignFn,
    /// Value references of the controller's inputs m, in the design's order [z; r].
    inputs: &'static [usize],
    /// Value references of u1, u2.
    outputs: [usize; 2],
    ready: Option<Ready>,
    /// The number of states n (the FMU's).
    order: usize,
    /// The states the design has, the first `active` of the n: the others are inert (x' = 0, no
    /// input, no output; a design of lower order than the FMU declares) and are not stepped.
    active: usize,
    /// [C_c x_a; x_a; m; dm/dt]: the free part of the outputs, the active states, and the
    /// step's exosystem value, so that [x_a; m; dm/dt] is one contiguous vector.
    current: Vec<f64>,
    /// With inert states: all n states, the active ones copied after each step.
    padded: Vec<f64>,
    /// Room for the next [C_c x_c; x_c] (no allocation per step); swapped with `current`.
    next: Vec<f64>,
    cache: TransitionCache<PackedMatrix>,
}

impl LtiControllerModel {
    pub fn new(design_fn: DesignFn, inputs: &'static [usize], outputs: [usize; 2]) -> Self {
        LtiControllerModel {
            design_fn,
            inputs,
            outputs,
            ready: None,
            order: 0,
            active: 0,
            current: vec![0.0; 2],
            padded: Vec::new(),
            next: vec![0.0; 2],
            cache: TransitionCache::default(),
        }
    }

    /// The input vector m gathered on the stack.
    fn gather(&self, values: &Values) -> ([f64; MAX_INPUTS], usize) {
        let mut m = [0.0; MAX_INPUTS];
        for (slot, vr) in m.iter_mut().zip(self.inputs) {
            *slot = values.real(*vr);
        }
        (m, self.inputs.len().min(MAX_INPUTS))
    }

    /// C_c x_c for the current states.
    fn refresh_free_outputs(&mut self) {
        let (free, rest) = self.current.split_at_mut(2);
        free.fill(0.0);
        if let (Some(ready), Some(x)) = (&self.ready, rest.get(..self.active)) {
            apply_columns(ready.c.as_slice(), x, &[], free);
        }
    }
}

impl Model for LtiControllerModel {
    fn initialize(&mut self, values: &mut Values) -> Result<(), String> {
        self.ready = None;
        let design = (self.design_fn)(values)?;
        let nominals = state_nominals(&design)?;
        let controller = design.controller;
        let k = &controller.system;
        let (n, m) = (k.states(), self.inputs.len());
        let shapes_ok = m <= MAX_INPUTS && k.inputs() == m && k.outputs() == 2;
        if !shapes_ok {
            return Err(format!("internal error: the designed controller does not fit the {m} inputs of the FMU"));
        }
        if !k.is_finite() {
            return Err("the design gives a controller with non-finite entries".into());
        }
        let active = active_states(k);
        self.order = n;
        self.active = active;
        self.current = vec![0.0; 2 + active + 2 * m];
        self.next = vec![0.0; 2 + active + 2 * m];
        self.padded = if active < n { vec![0.0; n] } else { Vec::new() };
        self.cache.clear();
        let ca = k.c() * k.a();
        let cb = k.c() * k.b();
        self.ready = Some(Ready {
            a: k.a().clone(),
            b: k.b().clone(),
            c: k.c().clone(),
            stepped: (
                k.a().view((0, 0), (active, active)).into_owned(),
                k.b().rows(0, active).into_owned(),
                k.c().columns(0, active).into_owned(),
            ),
            d: TwoRows::new(k.d()),
            output_rates: packed_columns(&[&ca, &cb, k.d()]),
            nominals,
        });
        Ok(())
    }

    fn states(&self) -> &[f64] {
        if self.active < self.order {
            &self.padded
        } else {
            self.current.get(2..2 + self.order).unwrap_or(&[])
        }
    }

    fn set_states(&mut self, states: &[f64]) -> Result<(), String> {
        let (n, active) = (self.order, self.active);
        match self.current.get_mut(2..2 + active) {
            Some(x) if states.len() == n => x.copy_from_slice(&states[..active]),
            _ => return Err(format!("{} states given, the controller has {n}", states.len())),
        }
        if active < n {
            self.padded.copy_from_slice(states);
        }
        self.refresh_free_outputs();
        Ok(())
    }

    fn derivatives(&self, _time: f64, states: &[f64], values: &Values, derivatives: &mut [f64]) {
        let Some(ready) = &self.ready else { return };
        if states.len() != ready.a.nrows() {
            return;
        }
        let (m, count) = self.gather(values);
        for (row, out) in derivatives.iter_mut().enumerate().take(states.len()) {
            let on_states: f64 = ready.a.row(row).iter().zip(states).map(|(a, x)| a * x).sum();
            let on_inputs: f64 = ready.b.row(row).iter().zip(&m[..count]).map(|(b, u)| b * u).sum();
            *out = on_states + on_inputs;
        }
    }

    fn nominals(&self, _time: f64, nominals: &mut [f64]) {
        match &self.ready {
            Some(ready) if ready.nominals.len() == nominals.len() => nominals.copy_from_slice(&ready.nominals),
            _ => nominals.fill(1.0),
        }
    }

    #[inline]
    fn update_outputs(&self, _time: f64, values: &mut Values) {
        let Some(ready) = &self.ready else { return };
        let forced = ready.d.product(self.inputs.iter().map(|vr| values.real(*vr)));
        if let [free_u1, free_u2, ..] = *self.current {
            values.set_real(self.outputs[0], free_u1 + forced[0]);
            values.set_real(self.outputs[1], free_u2 + forced[1]);
        }
    }

    /// du/dt = C_c dx_c/dt + D_c dm/dt = (C_c A_c) x_c + (C_c B_c) m + D_c dm/dt, with dm/dt the
    /// input derivatives the master gave.
    fn output_derivative(&self, _time: f64, values: &Values, vr: usize) -> Option<f64> {
        let row = self.outputs.iter().position(|o| *o == vr)?;
        let ready = self.ready.as_ref()?;
        let m = self.inputs.len().min(MAX_INPUTS);
        let mut exo = [0.0; 2 * MAX_INPUTS];
        for (i, vr) in self.inputs.iter().take(m).enumerate() {
            exo[i] = values.real(*vr);
            exo[m + i] = values.rate(*vr);
        }
        let mut rates = [0.0; 2];
        apply_columns(&ready.output_rates, self.states(), &exo[..2 * m], &mut rates);
        rates.get(row).copied()
    }

    #[inline]
    fn do_step(&mut self, _time: f64, step: f64, values: &Values) -> Result<(), String> {
        let ready = self.ready.as_ref().ok_or("the controller is not designed yet")?;
        let (n, m) = (self.active, self.inputs.len());
        if n == 0 {
            return Ok(());
        }
        // The inputs and their rates (a first-order ramp when the master gives derivatives).
        let Some(exo) = self.current.get_mut(2 + n..2 + n + 2 * m) else {
            return Err("internal error: the controller's buffers do not fit its order".into());
        };
        let (inputs, input_rates) = exo.split_at_mut(m);
        for (value, vr) in inputs.iter_mut().zip(self.inputs) {
            *value = values.real(*vr);
        }
        let mut ramped = false;
        if values.ramped() {
            for (rate, vr) in input_rates.iter_mut().zip(self.inputs) {
                *rate = values.rate(*vr);
                ramped |= *rate != 0.0;
            }
        }
        let transition = self.cache.try_get_or_compute(0, step, || {
            let (a, b, c) = &ready.stepped;
            let (g, s) = ramp_exosystem(b);
            let transition = try_exosystem_transition(a, &g, &s, step)?;
            Ok(PackedMatrix::stacked(&(c * &transition), &transition))
        })?;
        // [x_c; m; dm/dt]; with held inputs the ramp columns multiply zeros and are left out.
        let z = &self.current[2..2 + n + if ramped { 2 * m } else { m }];
        let next = &mut self.next[..2 + n];
        transition.apply(z, next);
        if !all_finite(next) {
            return Err("the controller state became non-finite".into());
        }
        std::mem::swap(&mut self.current, &mut self.next);
        if let (Some(padded), Some(x)) = (self.padded.get_mut(..n), self.current.get(2..2 + n)) {
            padded.copy_from_slice(x);
        }
        Ok(())
    }
}
