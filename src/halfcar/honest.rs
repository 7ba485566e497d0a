//! The HalfCar FMU when any honest option is on: the `Model` calls on the physically honest half
//! car of [`super::physical`], stepped exactly by `crate::pwa` (docs/VEHICLE.md).
//!
//! Co-simulation: every switching instant inside a step is found and the exact step restarts
//! there; the outputs at a communication point are those of the mode the next step starts in
//! (the sign rule at the current states and inputs). Model Exchange: the mode is held between
//! events; the importer finds the events from the ten event indicators (one per surface of
//! [`Surface::ALL`]), and fmi2NewDiscreteStates re-derives the mode. No switch moves a continuous
//! state, so valuesOfContinuousStatesChanged stays false.

use super::parameters::state::{self, COUNT};
use super::physical::{PhysicalHalfCar, Surface, VehicleInputs, MAX_STATES};
use crate::fmi2::variables::Values;
use crate::generated::halfcar as vr;
use crate::model::DiscreteUpdate;
use crate::pwa::Event;
use std::fmt::Write as _;

/// The honest vehicle behind the FMU, with the FMU's view of its states (`DECLARED` of them: the
/// actuator-lag states are 0 without the lag).
#[derive(Clone, Debug)]
pub struct HonestModel {
    car: PhysicalHalfCar,
    b1: f64,
    b2: f64,
}

/// The states the HalfCar FMU declares: the plant's 8 and the actuator lag's 2.
pub const DECLARED: usize = COUNT + 2;

/// The inputs at `time` with their ramps, from the FMU's values.
fn inputs(time: f64, values: &Values) -> VehicleInputs {
    VehicleInputs {
        time,
        force: [values.real(vr::U1), values.real(vr::U2)],
        force_rate: [values.rate(vr::U1), values.rate(vr::U2)],
        road: [values.real(vr::ROAD_FRONT), values.real(vr::ROAD_REAR)],
        road_rate: [values.rate(vr::ROAD_FRONT), values.rate(vr::ROAD_REAR)],
    }
}

/// "t = 3.041834763 s: compression_front hits the bump stop" for each switch.
fn describe(events: &[Event], surfaces: &[Surface]) -> String {
    let mut out = String::new();
    for e in events {
        let Some(surface) = surfaces.get(e.surface) else { continue };
        let what = if e.entered { surface.entered() } else { surface.left() };
        if !out.is_empty() {
            out.push_str("; ");
        }
        let _ = write!(out, "t = {} s: {} {what}", e.time, surface.name());
    }
    out
}

impl HonestModel {
    pub fn new(car: PhysicalHalfCar, b1: f64, b2: f64) -> HonestModel {
        HonestModel { car, b1, b2 }
    }

    pub fn car(&self) -> &PhysicalHalfCar {
        &self.car
    }

    /// The car's states into the FMU's `DECLARED` (zeros for absent lag states).
    pub fn copy_states(&self, out: &mut [f64]) {
        out.fill(0.0);
        for (slot, x) in out.iter_mut().zip(self.car.states()) {
            *slot = *x;
        }
    }

    /// The FMU's states into the car (the lag states only when the car has them).
    pub fn set_states(&mut self, states: &[f64]) -> Result<(), String> {
        if states.len() != DECLARED {
            return Err(format!("{} states given, the half car has {DECLARED}", states.len()));
        }
        let n = self.car.states().len();
        self.car.set_states(&states[..n])
    }

    pub fn derivatives(&self, time: f64, states: &[f64], values: &Values, out: &mut [f64]) {
        let n = self.car.states().len();
        if states.len() < n {
            return;
        }
        out.fill(0.0);
        if let Some(out) = out.get_mut(..n) {
            // a refusal (a wrong number of states) leaves the zeros
            let _ = self.car.derivatives_into(time, &states[..n], &inputs(time, values), self.car.mode(), out);
        }
    }

    pub fn update_outputs(&self, time: f64, values: &mut Values) {
        let u = inputs(time, values);
        let mode = self.car.mode_now(time, &u).unwrap_or(self.car.mode());
        let seen = self.car.observe_in(time, &u, mode);
        let x = self.car.states();
        let names = [vr::X_F, vr::V_F, vr::X_R, vr::V_R, vr::PHI, vr::PHI_DOT, vr::X_B, vr::V_B];
        for (name, value) in names.into_iter().zip(x) {
            values.set_real(name, *value);
        }
        use state::*;
        let (b1, b2) = (self.b1, self.b2);
        let [front, rear] = seen.road_height;
        values.set_real(vr::SUSPENSION_DEFLECTION_FRONT, x[X_B] - b1 * x[PHI] - x[X_F]);
        values.set_real(vr::SUSPENSION_DEFLECTION_REAR, x[X_B] + b2 * x[PHI] - x[X_R]);
        values.set_real(vr::TYRE_DEFLECTION_FRONT, x[X_F] - front);
        values.set_real(vr::TYRE_DEFLECTION_REAR, x[X_R] - rear);
        values.set_real(vr::ROAD_HEIGHT_FRONT, front);
        values.set_real(vr::ROAD_HEIGHT_REAR, rear);
        values.set_real(vr::A_B, seen.body_acceleration);
        values.set_real(vr::TYRE_FORCE_FRONT, seen.tyre_force[0]);
        values.set_real(vr::TYRE_FORCE_REAR, seen.tyre_force[1]);
        values.set_real(vr::CONTACT_FRONT, f64::from(u8::from(seen.contact[0])));
        values.set_real(vr::CONTACT_REAR, f64::from(u8::from(seen.contact[1])));
        values.set_real(vr::BUMP_STOP_FORCE_FRONT, seen.bump_stop_force[0]);
        values.set_real(vr::BUMP_STOP_FORCE_REAR, seen.bump_stop_force[1]);
        values.set_real(vr::ACTUATOR_FORCE_FRONT, seen.actuator_force[0]);
        values.set_real(vr::ACTUATOR_FORCE_REAR, seen.actuator_force[1]);
    }

    /// First derivatives of the deflections and road heights (those of the states come from
    /// `derivatives`); the forces and a_b have none across a switch, and none is given.
    pub fn output_derivative(&self, time: f64, values: &Values, output: usize) -> Option<f64> {
        let u = inputs(time, values);
        let mode = self.car.mode_now(time, &u).ok()?;
        let n = self.car.states().len();
        let mut dx = [0.0; MAX_STATES];
        self.car.derivatives_into(time, self.car.states(), &u, mode, dx.get_mut(..n)?).ok()?;
        let (b1, b2) = (self.b1, self.b2);
        let road = self.car.road_rate(time, &u);
        use state::*;
        Some(match output {
            vr::SUSPENSION_DEFLECTION_FRONT => dx[X_B] - b1 * dx[PHI] - dx[X_F],
            vr::SUSPENSION_DEFLECTION_REAR => dx[X_B] + b2 * dx[PHI] - dx[X_R],
            vr::TYRE_DEFLECTION_FRONT => dx[X_F] - road[0],
            vr::TYRE_DEFLECTION_REAR => dx[X_R] - road[1],
            vr::ROAD_HEIGHT_FRONT => road[0],
            vr::ROAD_HEIGHT_REAR => road[1],
            _ => return None,
        })
    }

    pub fn do_step(&mut self, time: f64, step: f64, values: &Values) -> Result<(), String> {
        self.car.step(time, step, &inputs(time, values))?;
        Ok(())
    }

    pub fn event_indicators(&self, time: f64, values: &Values, out: &mut [f64]) -> Result<(), String> {
        self.car.indicators_of_all(time, self.car.states(), &inputs(time, values), out)
    }

    pub fn update_discrete_states(&mut self, time: f64, values: &Values) -> Result<DiscreteUpdate, String> {
        let events = self.car.update_mode(time, &inputs(time, values))?;
        Ok(DiscreteUpdate { states_changed: false, report: describe(&events, self.car.surfaces()) })
    }

    pub fn discrete_state(&self) -> u64 {
        self.car.mode()
    }

    pub fn set_discrete_state(&mut self, state: u64) -> Result<(), String> {
        self.car.set_mode(state)
    }

    pub fn step_report(&self) -> String {
        describe(self.car.last_events(), self.car.surfaces())
    }
}
