//! The output limit of every controller FMU and its anti-windup (docs/DESIGNS.md, "Output limits
//! and anti-windup"). Without a limit (`limit_output = false`, the default) the FMU is the
//! [`LtiControllerModel`] of today, untouched.
//!
//! With a limit F_i on each output, v = C_c x + D_c m and u_i = sat(v_i) = clamp(v_i, -F_i, F_i).
//! Anti-windup by back-calculation (Åström and Hägglund, *Advanced PID Control*, 2006,
//! section 3.5) on the integrator states I, the states whose row of A_c is zero (x_I' = B_I m):
//!
//! ```text
//! x' = A_c x + B_c m + L (sat(v) - v),   L = [C_I^-1; 0] / T_t   (rows I; 0 on the others)
//! ```
//!
//! so that while output i is clamped its integral part C_I x_I is pulled to the limit as
//! e^{-t/T_t}, and the other output's is left alone (C_I L = I / T_t). A design without exactly
//! two integrator states (or with a singular C_I) gets plain saturation: its states run on as if
//! the output were not clamped. In each saturation pattern the controller is affine,
//!
//! ```text
//! x' = (A_c - sum_i L_i C_i) x + (B_c - sum_i L_i D_i) m + sum_i L_i s_i F_i   (s_i = +-1, clamped i)
//! ```
//!
//! a piecewise-affine system with the surfaces +-v_i - F_i = 0, stepped exactly by `crate::pwa`
//! over each communication step with the inputs held or ramped (exosystem w = [m; dm/dt; 1]).
//! Model Exchange needs no event for it: the right-hand side is continuous in x.

use super::{DesignFn, LtiControllerModel};
use crate::design::{Controller, DesignError};
use crate::fmi2::variables::Values;
use crate::generated::blocks::OutputLimits;
use crate::model::Model;
use crate::pwa::{AffineDynamics, Event, Exosystem, Mode, PiecewiseAffine, PwaSettings, PwaStepper};
use nalgebra::DMatrix;
use std::fmt::Write as _;

/// `anti_windup` values: plain saturation, back-calculation, conditional integration, the
/// self-conditioned form.
pub const PLAIN: i32 = 0;
pub const BACK_CALCULATION: i32 = 1;
pub const CONDITIONAL_INTEGRATION: i32 = 2;
pub const SELF_CONDITIONED: i32 = 3;

/// The surfaces, in mode-bit order: +v_1 - F_1, -v_1 - F_1, +v_2 - F_2, -v_2 - F_2.
const SURFACES: [&str; 4] = ["u1_upper", "u1_lower", "u2_upper", "u2_lower"];

/// The controller with its output limits, as a piecewise-affine system.
#[derive(Clone, Debug)]
pub struct LimitedSystem {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    limits: [f64; 2],
    scheme: Scheme,
}

/// How the states are kept from winding up while an output is clamped.
#[derive(Clone, Debug)]
enum Scheme {
    /// The states run on as if the output were not clamped.
    Plain,
    /// x' += L (sat(v) - v), L = [C_I^-1; 0] / T_t.
    BackCalculation(DMatrix<f64>),
    /// The integral part of a clamped output is frozen: the integrator rows of B become
    /// (I - C_I^-1 E_S C_I) B_I (E_S: 1 on the clamped channels).
    Conditional { integrators: Vec<usize>, c_i: DMatrix<f64>, c_i_inverse: DMatrix<f64> },
}

/// The integrator states of a realization: the rows of A that are zero.
#[must_use]
pub fn integrator_states(a: &DMatrix<f64>) -> Vec<usize> {
    (0..a.nrows()).filter(|i| a.row(*i).iter().all(|v| *v == 0.0)).collect()
}

/// The integrator states I, C_I (their columns of C_c) and C_I^-1, if there are two of them and
/// C_I is regular.
fn integrators(controller: &Controller) -> Option<(Vec<usize>, DMatrix<f64>, DMatrix<f64>)> {
    let k = &controller.system;
    let integrators = integrator_states(k.a());
    if integrators.len() != 2 || k.c().nrows() != 2 {
        return None;
    }
    let c_i = DMatrix::from_fn(2, 2, |r, j| k.c()[(r, integrators[j])]);
    let inverse = crate::design::linalg::checked_inverse("C_I", &c_i, DesignError::infeasible).ok()?;
    Some((integrators, c_i, inverse))
}

/// The self-conditioned (Hanus) gain L = B_r D_r^-1 on the references r (the last two inputs):
/// while an output is clamped the controller runs on the realizable reference, the one for which
/// its output is the clamped one (Hanus, Kinnaert and Henrotte, Automatica 23(6), 1987). None if
/// D_r is singular (a strictly proper controller).
pub fn self_conditioned_gain(controller: &Controller) -> Option<DMatrix<f64>> {
    let k = &controller.system;
    let m = k.b().ncols();
    if m < 2 || k.d().nrows() != 2 {
        return None;
    }
    let d_r = k.d().columns(m - 2, 2).into_owned();
    let inverse = crate::design::linalg::checked_inverse("D_r", &d_r, DesignError::infeasible).ok()?;
    Some(k.b().columns(m - 2, 2) * inverse)
}

/// L = [C_I^-1; 0] / T_t on the integrator states I, if there are two of them and C_I is regular.
#[must_use]
pub fn back_calculation_gain(controller: &Controller, tracking_time: f64) -> Option<DMatrix<f64>> {
    let k = &controller.system;
    let (integrators, _, inverse) = integrators(controller)?;
    let mut gain = DMatrix::zeros(k.a().nrows(), 2);
    for (row, state) in integrators.iter().enumerate() {
        for channel in 0..2 {
            gain[(*state, channel)] = inverse[(row, channel)] / tracking_time;
        }
    }
    Some(gain)
}

impl LimitedSystem {
    pub fn new(controller: &Controller, limits: &OutputLimits) -> LimitedSystem {
        let k = &controller.system;
        LimitedSystem {
            a: k.a().clone(),
            b: k.b().clone(),
            c: k.c().clone(),
            d: k.d().clone(),
            limits: [limits.u1_max, limits.u2_max],
            scheme: match limits.anti_windup {
                BACK_CALCULATION => back_calculation_gain(controller, limits.tracking_time)
                    .map_or(Scheme::Plain, Scheme::BackCalculation),
                CONDITIONAL_INTEGRATION => {
                    integrators(controller).map_or(Scheme::Plain, |(integrators, c_i, c_i_inverse)| {
                        Scheme::Conditional { integrators, c_i, c_i_inverse }
                    })
                }
                SELF_CONDITIONED => self_conditioned_gain(controller).map_or(Scheme::Plain, Scheme::BackCalculation),
                _ => Scheme::Plain,
            },
        }
    }

    /// The scheme in force: 0 plain saturation, 1 back-calculation, 2 conditional integration.
    #[must_use]
    pub fn scheme(&self) -> i32 {
        match self.scheme {
            Scheme::Plain => PLAIN,
            Scheme::BackCalculation(_) => BACK_CALCULATION,
            Scheme::Conditional { .. } => CONDITIONAL_INTEGRATION,
        }
    }

    /// B of the saturation pattern `mode` (conditional integration freezes the clamped channels'
    /// integral parts).
    fn input_matrix(&self, clamped: [bool; 2]) -> DMatrix<f64> {
        let mut b = self.b.clone();
        if let Scheme::Conditional { integrators, c_i, c_i_inverse } = &self.scheme {
            if clamped.iter().any(|c| *c) {
                let b_i = DMatrix::from_fn(2, b.ncols(), |r, j| self.b[(integrators[r], j)]);
                let mut frozen = b_i.clone();
                for channel in (0..2).filter(|c| clamped[*c]) {
                    frozen -= c_i_inverse.column(channel) * (c_i.row(channel) * &b_i);
                }
                for (r, state) in integrators.iter().enumerate() {
                    b.row_mut(*state).copy_from(&frozen.row(r));
                }
            }
        }
        b
    }

    fn inputs(&self) -> usize {
        self.b.ncols()
    }

    /// v = C x + D m, unclamped.
    fn unclamped(&self, x: &[f64], m: &[f64]) -> [f64; 2] {
        let mut v = [0.0; 2];
        for (i, slot) in v.iter_mut().enumerate() {
            let on_states: f64 = self.c.row(i).iter().zip(x).map(|(c, x)| c * x).sum();
            let on_inputs: f64 = self.d.row(i).iter().zip(m).map(|(d, m)| d * m).sum();
            *slot = on_states + on_inputs;
        }
        v
    }

    /// sat(v).
    fn clamp(&self, v: [f64; 2]) -> [f64; 2] {
        [v[0].clamp(-self.limits[0], self.limits[0]), v[1].clamp(-self.limits[1], self.limits[1])]
    }

    /// dx/dt of the scheme at x, m: A x + B m + L (sat(v) - v), or the frozen integral parts.
    fn rate(&self, x: &[f64], m: &[f64], out: &mut [f64]) {
        let v = self.unclamped(x, m);
        let u = self.clamp(v);
        let clamped = [v[0].abs() > self.limits[0], v[1].abs() > self.limits[1]];
        let b = self.input_matrix(clamped);
        for (i, slot) in out.iter_mut().enumerate().take(self.a.nrows()) {
            let on_states: f64 = self.a.row(i).iter().zip(x).map(|(a, x)| a * x).sum();
            let on_inputs: f64 = b.row(i).iter().zip(m).map(|(b, m)| b * m).sum();
            let correction = match &self.scheme {
                Scheme::BackCalculation(l) => l[(i, 0)] * (u[0] - v[0]) + l[(i, 1)] * (u[1] - v[1]),
                _ => 0.0,
            };
            *slot = on_states + on_inputs + correction;
        }
    }

    /// -1, 0, +1 per channel in `mode`.
    fn saturation(mode: Mode, channel: usize) -> f64 {
        if mode >> (2 * channel) & 1 == 1 {
            1.0
        } else if mode >> (2 * channel + 1) & 1 == 1 {
            -1.0
        } else {
            0.0
        }
    }
}

impl PiecewiseAffine for LimitedSystem {
    fn state_count(&self) -> usize {
        self.a.nrows()
    }

    fn exo_count(&self) -> usize {
        2 * self.inputs() + 1
    }

    fn surface_count(&self) -> usize {
        match self.scheme {
            Scheme::Plain => 0,
            _ => SURFACES.len(),
        }
    }

    fn surface_name(&self, surface: usize) -> String {
        SURFACES.get(surface).copied().unwrap_or("?").to_string()
    }

    fn dynamics(&self, mode: Mode, _phase: u64) -> AffineDynamics {
        let (n, k) = (self.a.nrows(), self.inputs());
        let mut a = self.a.clone();
        let mut g = DMatrix::zeros(n, 2 * k + 1);
        let clamped = [Self::saturation(mode, 0) != 0.0, Self::saturation(mode, 1) != 0.0];
        g.columns_mut(0, k).copy_from(&self.input_matrix(clamped));
        if let Scheme::BackCalculation(l) = &self.scheme {
            for channel in 0..2 {
                let sign = Self::saturation(mode, channel);
                if sign == 0.0 {
                    continue;
                }
                let column = l.column(channel);
                a -= column * self.c.row(channel);
                let mut inputs = g.columns_mut(0, k);
                inputs -= column * self.d.row(channel);
                let mut constant = g.column_mut(2 * k);
                constant += column * (sign * self.limits[channel]);
            }
        }
        let mut s = DMatrix::zeros(2 * k + 1, 2 * k + 1);
        for input in 0..k {
            s[(input, k + input)] = 1.0;
        }
        AffineDynamics { a, g, s }
    }

    fn indicator_rows(&self, _phase: u64) -> DMatrix<f64> {
        let (n, k) = (self.a.nrows(), self.inputs());
        let mut h = DMatrix::zeros(self.surface_count(), n + 2 * k + 1);
        for surface in 0..self.surface_count() {
            let (channel, sign) = (surface / 2, if surface % 2 == 0 { 1.0 } else { -1.0 });
            for j in 0..n {
                h[(surface, j)] = sign * self.c[(channel, j)];
            }
            for j in 0..k {
                h[(surface, n + j)] = sign * self.d[(channel, j)];
            }
            h[(surface, n + 2 * k)] = -self.limits[channel];
        }
        h
    }
}

/// The inputs over a step: held at `m`, or on ramps of slope `rates`, from `time`.
struct Ramps<'a> {
    time: f64,
    m: &'a [f64],
    rates: &'a [f64],
}

impl Exosystem for Ramps<'_> {
    fn value(&self, time: f64, out: &mut [f64]) {
        let k = self.m.len();
        let dt = time - self.time;
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = match i {
                i if i < k => self.m[i] + self.rates[i] * dt,
                i if i < 2 * k => self.rates[i - k],
                _ => 1.0,
            };
        }
    }

    fn phase(&self, _from: f64, _to: f64) -> u64 {
        0
    }

    fn breakpoints(&self, _from: f64, _to: f64, _out: &mut Vec<f64>) {}
}

/// A limited controller, ready to step.
#[derive(Clone, Debug)]
struct Limited {
    system: LimitedSystem,
    stepper: PwaStepper,
    states: Vec<f64>,
    mode: Mode,
    events: Vec<Event>,
    /// Room for the inputs and their rates.
    m: Vec<f64>,
    rates: Vec<f64>,
}

impl Limited {
    fn gather(&mut self, inputs: &[usize], values: &Values) {
        for ((m, r), vr) in self.m.iter_mut().zip(self.rates.iter_mut()).zip(inputs) {
            *m = values.real(*vr);
            *r = values.rate(*vr);
        }
    }
}

/// The model behind every controller FMU: today's [`LtiControllerModel`] without a limit, the
/// [`LimitedSystem`] with one.
#[derive(Clone, Debug)]
pub struct ControllerModel {
    linear: LtiControllerModel,
    design_fn: DesignFn,
    /// Value references of the controller's inputs m, in the design's order [z; r].
    inputs: &'static [usize],
    /// Value references of u1, u2.
    outputs: [usize; 2],
    /// First value reference of the FMU's `OutputLimits` block.
    limits: usize,
    limited: Option<Box<Limited>>,
    /// With a limit: the nominal of each state (`state_nominals`, of the unlimited loop).
    nominals: Vec<f64>,
}

impl ControllerModel {
    pub fn new(design_fn: DesignFn, inputs: &'static [usize], outputs: [usize; 2], limits: usize) -> ControllerModel {
        ControllerModel {
            linear: LtiControllerModel::new(design_fn, inputs, outputs),
            design_fn,
            inputs,
            outputs,
            limits,
            limited: None,
            nominals: Vec::new(),
        }
    }

    /// The input values m (not their rates).
    fn input_values(&self, values: &Values) -> Vec<f64> {
        self.inputs.iter().map(|vr| values.real(*vr)).collect()
    }
}

impl Model for ControllerModel {
    fn initialize(&mut self, values: &mut Values) -> Result<(), String> {
        let limits = OutputLimits::read(values, self.limits);
        limits.check()?;
        if !limits.limit_output {
            self.limited = None;
            return self.linear.initialize(values);
        }
        let design = (self.design_fn)(values)?;
        self.nominals = super::state_nominals(&design)?;
        let controller = design.controller;
        let k = &controller.system;
        let (n, m) = (k.states(), self.inputs.len());
        let shapes_ok =
            k.a().ncols() == n && k.b().shape() == (n, m) && k.c().shape() == (2, n) && k.d().shape() == (2, m);
        if !shapes_ok {
            return Err(format!("internal error: the designed controller does not fit the {m} inputs of the FMU"));
        }
        if k.a().iter().chain(k.b().iter()).chain(k.c().iter()).chain(k.d().iter()).any(|v| !v.is_finite()) {
            return Err("the design gives a controller with non-finite entries".into());
        }
        let system = LimitedSystem::new(&controller, &limits);
        self.limited = Some(Box::new(Limited {
            system,
            stepper: PwaStepper::new(PwaSettings::default())?,
            states: vec![0.0; n],
            mode: 0,
            events: Vec::new(),
            m: vec![0.0; m],
            rates: vec![0.0; m],
        }));
        Ok(())
    }

    fn states(&self) -> &[f64] {
        match &self.limited {
            Some(limited) => &limited.states,
            None => self.linear.states(),
        }
    }

    fn set_states(&mut self, states: &[f64]) -> Result<(), String> {
        let Some(limited) = self.limited.as_mut() else { return self.linear.set_states(states) };
        if states.len() != limited.states.len() {
            return Err(format!("{} states given, the controller has {}", states.len(), limited.states.len()));
        }
        limited.states.copy_from_slice(states);
        Ok(())
    }

    fn nominals(&self, time: f64, nominals: &mut [f64]) {
        match &self.limited {
            Some(_) if self.nominals.len() == nominals.len() => nominals.copy_from_slice(&self.nominals),
            Some(_) => nominals.fill(1.0),
            None => self.linear.nominals(time, nominals),
        }
    }

    fn derivatives(&self, time: f64, states: &[f64], values: &Values, derivatives: &mut [f64]) {
        let Some(limited) = &self.limited else { return self.linear.derivatives(time, states, values, derivatives) };
        if states.len() == limited.states.len() {
            limited.system.rate(states, &self.input_values(values), derivatives);
        }
    }

    fn update_outputs(&self, time: f64, values: &mut Values) {
        let Some(limited) = &self.limited else { return self.linear.update_outputs(time, values) };
        let system = &limited.system;
        let u = system.clamp(system.unclamped(&limited.states, &self.input_values(values)));
        values.set_real(self.outputs[0], u[0]);
        values.set_real(self.outputs[1], u[1]);
    }

    /// du/dt: 0 while clamped, else C_c dx/dt + D_c dm/dt.
    fn output_derivative(&self, time: f64, values: &Values, vr: usize) -> Option<f64> {
        let Some(limited) = &self.limited else { return self.linear.output_derivative(time, values, vr) };
        let channel = self.outputs.iter().position(|o| *o == vr)?;
        let system = &limited.system;
        let m = self.input_values(values);
        let v = system.unclamped(&limited.states, &m);
        if v[channel].abs() >= system.limits[channel] {
            return Some(0.0);
        }
        let mut dx = vec![0.0; limited.states.len()];
        system.rate(&limited.states, &m, &mut dx);
        let rates: Vec<f64> = self.inputs.iter().map(|vr| values.rate(*vr)).collect();
        Some(system.unclamped(&dx, &rates)[channel])
    }

    fn do_step(&mut self, time: f64, step: f64, values: &Values) -> Result<(), String> {
        let Some(limited) = self.limited.as_mut() else { return self.linear.do_step(time, step, values) };
        limited.gather(self.inputs, values);
        let Limited { system, stepper, states, mode, events, m, rates } = &mut **limited;
        let exo = Ramps { time, m: m.as_slice(), rates: rates.as_slice() };
        events.clear();
        stepper.step(system, &exo, time, step, states, mode, events)?;
        if states.iter().any(|v| !v.is_finite()) {
            return Err("the controller state became non-finite".into());
        }
        Ok(())
    }

    fn discrete_state(&self) -> u64 {
        self.limited.as_ref().map_or(0, |l| l.mode)
    }

    fn set_discrete_state(&mut self, state: u64) -> Result<(), String> {
        match self.limited.as_mut() {
            Some(limited) if state >> SURFACES.len() == 0 => {
                limited.mode = state;
                Ok(())
            }
            None if state == 0 => Ok(()),
            _ => Err(format!("discrete state {state:#x} is not a saturation pattern of this controller")),
        }
    }

    fn step_report(&self) -> String {
        let Some(limited) = &self.limited else { return String::new() };
        let mut out = String::new();
        for e in &limited.events {
            if !out.is_empty() {
                out.push_str("; ");
            }
            let what = if e.entered { "clamped" } else { "released" };
            let _ = write!(out, "t = {} s: {} {what}", e.time, SURFACES.get(e.surface).copied().unwrap_or("?"));
        }
        out
    }
}
