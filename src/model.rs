//! The one trait every FMU implements. The FMI runtime (`crate::fmi2`) talks to models only
//! through it; models know nothing about C, value-reference checks or the state machine.
//!
//! The calls a communication step makes (`update_outputs`, `do_step`, `output_derivative`) must
//! not allocate once the model is initialized and the step size has been seen.

use crate::fmi2::variables::{ModelInfo, Values};
use std::path::Path;

/// A model behind an FMU: parameters and inputs come in through `Values` (indexed by the
/// generated value-reference constants), outputs go out through it.
pub trait Model: Send + ModelClone {
    /// Builds the model from its parameters (matrices, controller design) and writes its
    /// calculated parameters into `values`. Called when initialization ends, and earlier if
    /// outputs are read in initialization mode. An `Err` refuses the parameters with its message.
    /// Resizes the states if their number changed.
    fn initialize(&mut self, values: &mut Values) -> Result<(), String>;

    /// The continuous states, in the model's own order.
    fn states(&self) -> &[f64];

    /// Overwrites the continuous states (restoring an FMU state, Model Exchange).
    fn set_states(&mut self, states: &[f64]) -> Result<(), String>;

    /// The continuous-time right-hand side dx/dt = f(t, x, inputs) at the states `states`, for
    /// Model Exchange and for checking the stepping against an independent integration.
    fn derivatives(&self, time: f64, states: &[f64], values: &Values, derivatives: &mut [f64]);

    /// Writes the outputs at `time` from the states and the inputs.
    fn update_outputs(&self, time: f64, values: &mut Values);

    /// Advances the states from `time` to `time + step`, the inputs held or, where `values` has
    /// input derivatives, on their first-order ramps.
    fn do_step(&mut self, time: f64, step: f64, values: &Values) -> Result<(), String>;

    /// The first time derivative of the output `vr` at `time` (fmi2GetRealOutputDerivatives),
    /// for outputs that are not states; input derivatives are in `values.rate`.
    fn output_derivative(&self, time: f64, values: &Values, vr: usize) -> Option<f64> {
        let _ = (time, values, vr);
        None
    }

    /// The first time after `time` at which the model's own inputs change form (a time event
    /// for Model Exchange: the integrator must stop there).
    fn next_time_event(&self, time: f64) -> Option<f64> {
        let _ = time;
        None
    }

    /// The folder where the importer unpacked the FMU's `resources/` (fmi2Instantiate's
    /// fmuResourceLocation, when it is a file location), given before `initialize`.
    fn set_resources(&mut self, folder: Option<&Path>) {
        let _ = folder;
    }

    /// The nominal magnitude of each continuous state from `time` on, in the order of `states()`
    /// (fmi2GetNominalsOfContinuousStates; importers scale their absolute tolerances by it). A
    /// model whose nominals change at its time events reports it from fmi2NewDiscreteStates.
    /// Default: FMI's default nominal 1.
    fn nominals(&self, time: f64, nominals: &mut [f64]) {
        let _ = time;
        nominals.fill(1.0);
    }
    /// The event indicators at `time` for the current states and inputs (fmi2GetEventIndicators):
    /// `out` has `ModelInfo::event_indicators` entries; a sign change of one is a state event.
    fn event_indicators(&self, time: f64, values: &Values, out: &mut [f64]) -> Result<(), String> {
        let _ = (time, values);
        out.fill(1.0);
        Ok(())
    }

    /// The discrete update at an event (fmi2NewDiscreteStates): the model re-derives its discrete
    /// state (its mode) at `time` from the current states and inputs.
    fn update_discrete_states(&mut self, time: f64, values: &Values) -> Result<DiscreteUpdate, String> {
        let _ = (time, values);
        Ok(DiscreteUpdate::default())
    }

    /// The discrete state (a mode word) that an FMU state snapshot keeps beside the continuous
    /// states; 0 for a model without one.
    fn discrete_state(&self) -> u64 {
        0
    }

    /// Restores the discrete state of a snapshot.
    fn set_discrete_state(&mut self, state: u64) -> Result<(), String> {
        if state == 0 {
            Ok(())
        } else {
            Err(format!("discrete state {state:#x}: this model has none"))
        }
    }

    /// What the last `do_step` switched (for the log; empty: nothing). Called only when the
    /// importer has switched on the logEvents category.
    fn step_report(&self) -> String {
        String::new()
    }
}

/// What a discrete update changed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DiscreteUpdate {
    /// The continuous states jumped (fmi2EventInfo.valuesOfContinuousStatesChanged).
    pub states_changed: bool,
    /// The switches, for the log (empty: none).
    pub report: String,
}

/// Cloning a boxed model (FMU state snapshots are clones of the model).
pub trait ModelClone {
    fn clone_box(&self) -> Box<dyn Model>;
}

impl<T: Model + Clone + 'static> ModelClone for T {
    fn clone_box(&self) -> Box<dyn Model> {
        Box::new(self.clone())
    }
}

/// An FMU type: its generated interface and how to make a fresh model of it.
pub struct ModelEntry {
    pub info: &'static ModelInfo,
    pub create: fn() -> Box<dyn Model>,
}
