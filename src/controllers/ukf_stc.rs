//! The UKF_STC FMU (DESIGNS.md section 10): the sampled-data controller of
//! `crate::design::ukf_stc`, its own [`Model`] (it is not LTI).
//!
//! Sample instants t_k = t_0 + k T, t_0 the first communication point the FMU sees. At a
//! communication point on a sample instant the outputs are those of that sample, computed from the
//! inputs as set (direct feedthrough, like the LTI controllers); between instants they hold the
//! last sample's forces. fmi2DoStep from t over h runs every sample instant in [t, t + h): the one
//! at t with the inputs as set, later ones with the inputs held, or on their ramps when the master
//! gave input derivatives. So at any step h that divides T the loop is the sampled-data loop of
//! the design, exactly; a larger step feeds the filter stale (or extrapolated) measurements.
//!
//! No continuous states (no Model Exchange: the filter is a discrete-time one). `states()` packs
//! the whole discrete state instead, which is what a serialized FMU state carries.

use crate::design::ukf_stc::{UkfStcDesign, UkfStcSpec, UkfStcState, MEASURED, STATES};
use crate::fmi2::variables::Values;
use crate::generated::blocks::{SlidingModeReport, SuperTwistingGains};
use crate::generated::ukf_stc as vr;
use crate::model::Model;

/// The measured inputs in the design's order [x_b, phi, s_f, s_r], then the references.
const MEASUREMENTS: [usize; MEASURED] =
    [vr::X_B, vr::PHI, vr::SUSPENSION_DEFLECTION_FRONT, vr::SUSPENSION_DEFLECTION_REAR];
const REFERENCES: [usize; 2] = [vr::X_B_REF, vr::PHI_REF];
const FORCES: [usize; 2] = [vr::U1, vr::U2];

/// A communication point within this fraction of T of a sample instant is on it.
const INSTANT_TOLERANCE: f64 = 1e-6;

/// Most samples one fmi2DoStep runs (a step of 10 s at T = 1 us): a longer step is refused.
const MAX_SAMPLES_PER_STEP: f64 = 1e7;

/// Length of the packed discrete state: filter mean and covariance, the two integrators, the held
/// forces, the sample clock (t_0 or NaN before the first sample, and k).
const PACKED: usize = STATES + STATES * STATES + 2 + 2 + 2;

#[derive(Clone, Debug)]
struct Running {
    design: UkfStcDesign,
    state: UkfStcState,
    held: [f64; 2],
    origin: Option<f64>,
    next: u64,
}

#[derive(Clone, Debug, Default)]
pub struct UkfStcModel {
    running: Option<Running>,
    packed: Vec<f64>,
}

#[must_use]
pub fn new_model() -> Box<dyn Model> {
    Box::new(UkfStcModel::default())
}

impl Running {
    #[allow(clippy::cast_precision_loss)] // a sample count, exact far beyond any run
    fn instant(&self, origin: f64) -> f64 {
        origin + self.next as f64 * self.design.spec.period
    }

    fn tolerance(&self) -> f64 {
        INSTANT_TOLERANCE * self.design.spec.period
    }

    /// Whether the next sample falls at `time` (the first one falls at the first point seen).
    fn due(&self, time: f64) -> bool {
        self.origin.is_none_or(|origin| time >= self.instant(origin) - self.tolerance())
    }

    /// The measurement and references at `at`, `at - time` after the point whose inputs are set.
    fn inputs(values: &Values, time: f64, at: f64) -> ([f64; MEASURED], [f64; 2]) {
        let dt = at - time;
        let read = |vr: usize| values.real(vr) + values.rate(vr) * dt;
        (MEASUREMENTS.map(read), REFERENCES.map(read))
    }

    /// Runs the next sample at `at` and moves the clock on.
    fn sample(&mut self, values: &Values, time: f64, at: f64) -> Result<(), String> {
        let (z, r) = Self::inputs(values, time, at);
        let sample = self.design.sample(&mut self.state, &z, &r)?;
        self.held = sample.u;
        self.origin.get_or_insert(at);
        self.next += 1;
        Ok(())
    }
}

impl UkfStcModel {
    fn pack(&mut self) {
        let Some(running) = &self.running else {
            self.packed.clear();
            return;
        };
        self.packed.clear();
        let filter = &running.state.filter;
        self.packed.extend(filter.x.iter());
        self.packed.extend(filter.p.iter());
        self.packed.extend(running.state.integrators);
        self.packed.extend(running.held);
        self.packed.push(running.origin.unwrap_or(f64::NAN));
        #[allow(clippy::cast_precision_loss)]
        self.packed.push(running.next as f64);
    }
}

fn spec_of(values: &Values) -> UkfStcSpec {
    let d = vr::ukf_stc_design(values);
    UkfStcSpec {
        period: d.sample_time,
        lambda: [d.lambda_x_b, d.lambda_phi],
        perturbation_bound: [d.l_x_b, d.l_phi],
        boundary_layer: [d.boundary_layer_x_b, d.boundary_layer_phi],
        road_rate_intensity: d.road_rate_intensity,
        position_noise: d.sensor_noise_position,
        pitch_noise: d.sensor_noise_pitch,
    }
}

impl Model for UkfStcModel {
    fn initialize(&mut self, values: &mut Values) -> Result<(), String> {
        self.running = None;
        let parameters = vr::plant_parameters(values);
        super::plant_of(&parameters)?;
        let design =
            UkfStcDesign::new(&parameters, spec_of(values)).map_err(|e| format!("the UKF-STC design failed: {e}"))?;
        let state = design.initial_state()?;
        let [x_b, phi] = design.gains;
        vr::set_super_twisting_gains(
            values,
            &SuperTwistingGains { k1_x_b: x_b.k1, k2_x_b: x_b.k2, k1_phi: phi.k1, k2_phi: phi.k2 },
        );
        let (slowest, near, zeta) = design.sliding_report(parameters.wheel_hop_frequency())?;
        let order = i32::try_from(STATES + 2).map_err(|_| "the controller order does not fit an Integer")?;
        vr::set_sliding_mode_report(
            values,
            &SlidingModeReport {
                controller_order: order,
                sliding_slowest_pole: slowest,
                wheel_hop_pole_real: near.re,
                wheel_hop_pole_imag: near.im,
                wheel_hop_damping: zeta,
            },
        );
        self.running = Some(Running { design, state, held: [0.0; 2], origin: None, next: 0 });
        self.packed = Vec::with_capacity(PACKED);
        self.pack();
        Ok(())
    }

    fn states(&self) -> &[f64] {
        &self.packed
    }

    fn set_states(&mut self, states: &[f64]) -> Result<(), String> {
        let Some(running) = &mut self.running else {
            return if states.is_empty() { Ok(()) } else { Err("the controller is not designed yet".into()) };
        };
        if states.len() != PACKED {
            return Err(format!("{} state values given, the controller keeps {PACKED}", states.len()));
        }
        let (x, rest) = states.split_at(STATES);
        let (p, rest) = rest.split_at(STATES * STATES);
        let filter = &mut running.state.filter;
        filter.x.iter_mut().zip(x).for_each(|(slot, v)| *slot = *v);
        filter.p.iter_mut().zip(p).for_each(|(slot, v)| *slot = *v);
        let [w1, w2, u1, u2, origin, next] = <[f64; 6]>::try_from(rest).map_err(|_| "internal: packed state length")?;
        running.state.integrators = [w1, w2];
        running.held = [u1, u2];
        running.origin = (!origin.is_nan()).then_some(origin);
        if !(next >= 0.0 && next.fract() == 0.0 && next < 9.0e15) {
            return Err(format!("the sample count {next} is not a count"));
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // checked just above
        {
            running.next = next as u64;
        }
        self.pack();
        Ok(())
    }

    fn derivatives(&self, _time: f64, _states: &[f64], _values: &Values, _derivatives: &mut [f64]) {}

    fn update_outputs(&self, time: f64, values: &mut Values) {
        let Some(running) = &self.running else { return };
        let mut u = running.held;
        if running.due(time) {
            // the sample at this point, from the inputs as set (committed by the next step)
            let mut trial = running.state.clone();
            let (z, r) = Running::inputs(values, time, time);
            if let Ok(sample) = running.design.sample(&mut trial, &z, &r) {
                u = sample.u;
            }
        }
        for (vr, force) in FORCES.iter().zip(u) {
            values.set_real(*vr, force);
        }
    }

    /// The forces are held between samples.
    fn output_derivative(&self, _time: f64, _values: &Values, vr: usize) -> Option<f64> {
        FORCES.contains(&vr).then_some(0.0)
    }

    fn do_step(&mut self, time: f64, step: f64, values: &Values) -> Result<(), String> {
        let running = self.running.as_mut().ok_or("the controller is not designed yet")?;
        let period = running.design.spec.period;
        if step / period > MAX_SAMPLES_PER_STEP {
            return Err(format!(
                "a step of {step} s spans more than {MAX_SAMPLES_PER_STEP:e} samples of sample_time = {period} s: take smaller steps"
            ));
        }
        let end = time + step - running.tolerance();
        loop {
            let at = running.origin.map_or(time, |origin| running.instant(origin));
            if at >= end {
                break;
            }
            // an instant the previous steps left behind (only if a step ended off the grid
            // by less than the tolerance) runs now
            running.sample(values, time, at.max(time))?;
        }
        self.pack();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generated::ukf_stc::VARIABLES;

    fn initialized() -> (UkfStcModel, Values) {
        let mut values = Values::new(VARIABLES);
        let mut model = UkfStcModel::default();
        model.initialize(&mut values).unwrap();
        (model, values)
    }

    #[test]
    fn the_forces_are_held_between_samples_and_follow_the_inputs_at_a_sample() {
        let (mut model, mut values) = initialized();
        values.set_real(vr::X_B, 1e-3);
        model.update_outputs(0.0, &mut values);
        let at_sample = [values.real(vr::U1), values.real(vr::U2)];
        assert!(at_sample.iter().all(|u| u.abs() > 1.0), "{at_sample:?}");
        // steps of T/4: the forces of the sample at 0 are held, whatever the inputs, until T
        let period = 1e-3;
        for k in 0..4 {
            let t = f64::from(k) * period / 4.0;
            model.do_step(t, period / 4.0, &values).unwrap();
            values.set_real(vr::X_B, -5e-3);
            model.update_outputs(t + period / 4.0, &mut values);
            let now = [values.real(vr::U1), values.real(vr::U2)];
            if k < 3 {
                assert_eq!(now, at_sample, "t = {}", t + period / 4.0);
            } else {
                assert_ne!(now, at_sample, "a new sample at T");
            }
        }
    }

    #[test]
    fn a_step_over_several_samples_is_the_same_as_a_step_per_sample_with_held_inputs() {
        let (mut one, mut values) = initialized();
        let (mut many, _) = initialized();
        values.set_real(vr::X_B, 2e-3);
        values.set_real(vr::PHI, -1e-3);
        one.do_step(0.0, 5e-3, &values).unwrap();
        for k in 0..5 {
            many.do_step(f64::from(k) * 1e-3, 1e-3, &values).unwrap();
        }
        assert_eq!(one.states(), many.states());
    }

    #[test]
    fn a_step_over_too_many_samples_is_refused_with_the_reason() {
        let (mut model, values) = initialized();
        let e = model.do_step(0.0, 1e5, &values).unwrap_err();
        assert!(e.contains("take smaller steps"), "{e}");
        model.do_step(0.0, 1e-3, &values).unwrap();
    }

    #[test]
    fn the_packed_state_restores_the_controller() {
        let (mut model, mut values) = initialized();
        values.set_real(vr::X_B, 2e-3);
        model.do_step(0.0, 3e-3, &values).unwrap();
        let saved = model.states().to_vec();
        let (mut restored, _) = initialized();
        restored.set_states(&saved).unwrap();
        model.do_step(3e-3, 2e-3, &values).unwrap();
        restored.do_step(3e-3, 2e-3, &values).unwrap();
        assert_eq!(model.states(), restored.states());
        assert!(restored.set_states(&saved[1..]).is_err());
    }
}
