//! The HalfCar plant FMU: the linear half-car model (eq. 2-4) driven by the actuator forces, the
//! built-in road bump (eq. 1) and any extra road the master feeds in; with any honest option on
//! (`VehicleParameters`), the physically honest half car of [`physical`] instead ([`honest`]).

pub mod honest;
pub mod parameters;
pub mod physical;
pub mod response;
pub mod road;

pub use parameters::{HalfCarMatrices, HalfCarParameters};
pub use road::{BumpEncounter, RoadBump};

use crate::fmi2::variables::Values;
use crate::generated::halfcar as vr;
use crate::lti::{
    all_finite, apply_transition_fixed, one_norm, try_exosystem_transition, TransitionCache, EXPM_ROOT_LIMIT,
};
use crate::model::{DiscreteUpdate, Model};
use honest::{HonestModel, DECLARED};
use nalgebra::DMatrix;
use parameters::state::{self, COUNT};
use physical::{PhysicalHalfCar, VehicleOptions};

/// Exosystem of one step segment: w = [u1, u2, road_front, road_rear, 1, cos_f, sin_f, cos_r,
/// sin_r, du1/dt, du2/dt, droad_front/dt, droad_rear/dt], where (cos, sin) is the phase of each
/// wheel's bump and the last four are the input ramps (zero when inputs are held). It is exact
/// over any segment in which each wheel is either on the bump or off it for the whole segment.
const EXO: usize = 13;
/// Where the input rates start in w.
const RATES: usize = 9;
/// The inputs in the order of w (and of their rates).
const INPUTS: [usize; 4] = [vr::U1, vr::U2, vr::ROAD_FRONT, vr::ROAD_REAR];

#[derive(Clone, Debug)]
struct Plant {
    matrices: HalfCarMatrices,
    /// [A | B | E] (8 x 12): dx/dt = [A | B | E] [x; u; d].
    rhs: DMatrix<f64>,
    /// Row v_b of [A | B | E]: the body's heave acceleration.
    heave: [f64; COUNT + 4],
    bump: RoadBump,
    b1: f64,
    b2: f64,
    /// Per road segment (between two bump events), the nominal of each state.
    nominals: Vec<[f64; COUNT]>,
    segments: response::SegmentPeaks,
    /// Static tyre loads N_f, N_r (for the total tyre forces).
    loads: [f64; 2],
    k_t: [f64; 2],
    c_tr: f64,
}

/// How long after the last bump event the free response is followed for its peak, s (the body
/// modes of the default car have periods below 1 s).
const NOMINAL_TAIL: f64 = 2.0;

impl Plant {
    /// Road height under (front, rear) tyre: bump plus the master's extra road.
    fn road(&self, time: f64, values: &Values) -> (f64, f64) {
        (
            self.bump.front.height_at(time) + values.real(vr::ROAD_FRONT),
            self.bump.rear.height_at(time) + values.real(vr::ROAD_REAR),
        )
    }

    /// d/dt of the road height under (front, rear) tyre.
    fn road_rate(&self, time: f64, values: &Values) -> (f64, f64) {
        (
            self.bump.front.slope_at(time) + values.rate(vr::ROAD_FRONT),
            self.bump.rear.slope_at(time) + values.rate(vr::ROAD_REAR),
        )
    }

    /// Row v_b of A x + B u + E d: the heave acceleration dv_b/dt.
    fn heave_rate(&self, x: &[f64; COUNT], u: [f64; 2], d: (f64, f64)) -> f64 {
        let mut z = [0.0; COUNT + 4];
        z[..COUNT].copy_from_slice(x);
        z[COUNT..].copy_from_slice(&[u[0], u[1], d.0, d.1]);
        let mut sum = 0.0;
        for (a, zj) in self.heave.iter().zip(&z) {
            sum += a * zj;
        }
        sum
    }

    /// dx/dt = A x + B u + E d at `time` for the states `x` and the inputs in `values`.
    fn rate(&self, time: f64, x: &[f64], values: &Values, out: &mut [f64]) {
        let u = [values.real(vr::U1), values.real(vr::U2)];
        let d = self.road(time, values);
        self.rate_with(x, u, d, out);
    }

    /// dx/dt = [A | B | E] [x; u; d].
    fn rate_with(&self, x: &[f64], u: [f64; 2], d: (f64, f64), out: &mut [f64]) {
        let (Ok(x), Some(out)) = (<&[f64; COUNT]>::try_from(x), out.get_mut(..COUNT)) else { return };
        let mut dx = [0.0; COUNT];
        apply_transition_fixed(&self.rhs, x, &[u[0], u[1], d.0, d.1], &mut dx);
        out.copy_from_slice(&dx);
    }

    /// G and S of the exosystem for a segment with the given wheels on the bump.
    fn exosystem(&self, front_on: bool, rear_on: bool) -> (DMatrix<f64>, DMatrix<f64>) {
        let (b, e) = (self.matrices.system.b(), &self.matrices.e);
        let mut g = DMatrix::zeros(COUNT, EXO);
        g.columns_mut(0, 2).copy_from(b);
        g.columns_mut(2, 2).copy_from(e);
        let half_front = if front_on { 0.5 * self.bump.front.height } else { 0.0 };
        let half_rear = if rear_on { 0.5 * self.bump.rear.height } else { 0.0 };
        // d1 = half_front (1 - cos_f), d2 = half_rear (1 - cos_r)
        let constant = e.column(0) * half_front + e.column(1) * half_rear;
        g.column_mut(4).copy_from(&constant);
        g.column_mut(5).copy_from(&(e.column(0) * -half_front));
        g.column_mut(7).copy_from(&(e.column(1) * -half_rear));
        let mut s = DMatrix::zeros(EXO, EXO);
        for input in 0..4 {
            s[(input, RATES + input)] = 1.0;
        }
        for (cos, sin, omega) in [(5, 6, self.bump.front.angular_frequency), (7, 8, self.bump.rear.angular_frequency)] {
            s[(cos, sin)] = -omega;
            s[(sin, cos)] = omega;
        }
        (g, s)
    }
}

/// The HalfCar model behind the FMU: the linear plant (every honest option off), or the honest
/// vehicle. Its states are the `DECLARED` of the FMU: the plant's 8, then the actuator lag's 2
/// (constant 0 without the lag).
#[derive(Clone, Debug)]
pub struct HalfCarModel {
    states: Vec<f64>,
    plant: Option<Plant>,
    cache: TransitionCache,
    vehicle: Option<Box<HonestModel>>,
}

impl Default for HalfCarModel {
    fn default() -> Self {
        HalfCarModel { states: vec![0.0; DECLARED], plant: None, cache: TransitionCache::default(), vehicle: None }
    }
}

impl HalfCarModel {
    fn plant(&self) -> Result<&Plant, String> {
        self.plant.as_ref().ok_or_else(|| "the model is not initialized".to_string())
    }
}

impl Model for HalfCarModel {
    fn initialize(&mut self, values: &mut Values) -> Result<(), String> {
        let parameters = vr::plant_parameters(values);
        parameters.validate()?;
        let bump = vr::road_bump(values);
        bump.check()?;
        let road = RoadBump::from_block(&bump, parameters.b1 + parameters.b2);
        let matrices = parameters.matrices();
        // The stepping takes matrix exponentials of A h (lti::expm): a system whose time scales
        // are beyond what a step of 1 s can resolve is refused here, not in the first step.
        let norm = one_norm(matrices.system.a());
        if norm.is_nan() || norm > EXPM_ROOT_LIMIT {
            return Err(format!(
                "the parameters give a system matrix A of 1-norm {norm:e} 1/s (limit {EXPM_ROOT_LIMIT:e} 1/s): \
                 its time scales (down to {:e} s) cannot be computed",
                1.0 / norm
            ));
        }
        let (a, b, e) = (&matrices.system.a(), &matrices.system.b(), &matrices.e);
        let mut rhs = DMatrix::zeros(COUNT, COUNT + 4);
        rhs.columns_mut(0, COUNT).copy_from(a);
        rhs.columns_mut(COUNT, 2).copy_from(b);
        rhs.columns_mut(COUNT + 2, 2).copy_from(e);
        let mut heave = [0.0; COUNT + 4];
        for (j, slot) in heave.iter_mut().enumerate() {
            *slot = rhs[(state::V_B, j)];
        }
        let honest = vr::vehicle_parameters(values);
        honest.check()?;
        let options = VehicleOptions::from_parameters(&honest);
        options.validate()?;
        let g = options.gravity;
        let wheelbase = parameters.b1 + parameters.b2;
        let loads = [
            parameters.m_b * g * parameters.b2 / wheelbase + parameters.m_wf * g,
            parameters.m_b * g * parameters.b1 / wheelbase + parameters.m_wr * g,
        ];
        self.vehicle = if options.any() {
            let settings = VehicleOptions::settings_of(&honest)?;
            let car = PhysicalHalfCar::new(parameters.clone(), options, road.clone(), settings)?;
            Some(Box::new(HonestModel::new(car, parameters.b1, parameters.b2)))
        } else {
            None
        };
        self.states = vec![0.0; DECLARED];
        // Without the honest options both tyres are always on the road and no stop acts.
        values.set_real(vr::CONTACT_FRONT, 1.0);
        values.set_real(vr::CONTACT_REAR, 1.0);
        values.set_real(vr::BUMP_STOP_FORCE_FRONT, 0.0);
        values.set_real(vr::BUMP_STOP_FORCE_REAR, 0.0);
        // The nominal of each state in each road segment: its peak in the open-loop response to
        // the bump (response.rs), so that the nominals change at every bump event (reported by
        // fmi2NewDiscreteStates, which makes importers restart their integrator there). Before
        // the bump, where the car is at rest, its peak over the whole run: an importer that reads
        // the nominals once, when it sets up its integrator, keeps those absolute tolerances
        // (CVODE's CVodeReInit keeps the tolerances of CVodeSVtolerances, and fmusim and fmpy
        // re-read the nominals into their own copy only).
        let segments = response::bump_response_peaks(matrices.system.a(), &matrices.e, &road, NOMINAL_TAIL)?;
        let largest = segments.largest(COUNT);
        let nominals = segments
            .peaks
            .iter()
            .enumerate()
            .map(|(segment, peaks)| {
                std::array::from_fn(|i| {
                    let peak = if segment == 0 { segments.overall(i) } else { peaks[i] };
                    response::nominal_from_peak(peak, largest)
                })
            })
            .collect();
        self.plant = Some(Plant {
            matrices,
            rhs,
            heave,
            bump: road,
            b1: parameters.b1,
            b2: parameters.b2,
            nominals,
            segments,
            loads,
            k_t: [parameters.k_tf, parameters.k_tr],
            c_tr: parameters.c_tr,
        });
        self.cache.clear();
        Ok(())
    }

    fn states(&self) -> &[f64] {
        &self.states
    }

    fn set_states(&mut self, states: &[f64]) -> Result<(), String> {
        if states.len() != DECLARED {
            return Err(format!("{} states given, the half car has {DECLARED}", states.len()));
        }
        if let Some(vehicle) = self.vehicle.as_mut() {
            vehicle.set_states(states)?;
        }
        self.states.copy_from_slice(states);
        Ok(())
    }

    fn derivatives(&self, time: f64, states: &[f64], values: &Values, derivatives: &mut [f64]) {
        if let Some(vehicle) = &self.vehicle {
            return vehicle.derivatives(time, states, values, derivatives);
        }
        let Ok(plant) = self.plant() else { return };
        if states.len() == DECLARED && derivatives.len() == DECLARED {
            plant.rate(time, &states[..COUNT], values, derivatives);
            derivatives[COUNT..].fill(0.0);
        }
    }

    fn update_outputs(&self, time: f64, values: &mut Values) {
        if let Some(vehicle) = &self.vehicle {
            return vehicle.update_outputs(time, values);
        }
        let Ok(plant) = self.plant() else { return };
        let x = &self.states;
        let names = [vr::X_F, vr::V_F, vr::X_R, vr::V_R, vr::PHI, vr::PHI_DOT, vr::X_B, vr::V_B];
        for (name, value) in names.into_iter().zip(x) {
            values.set_real(name, *value);
        }
        let (b1, b2) = (plant.b1, plant.b2);
        let (front, rear) = plant.road(time, values);
        use state::*;
        values.set_real(vr::SUSPENSION_DEFLECTION_FRONT, x[X_B] - b1 * x[PHI] - x[X_F]);
        values.set_real(vr::SUSPENSION_DEFLECTION_REAR, x[X_B] + b2 * x[PHI] - x[X_R]);
        values.set_real(vr::TYRE_DEFLECTION_FRONT, x[X_F] - front);
        values.set_real(vr::TYRE_DEFLECTION_REAR, x[X_R] - rear);
        values.set_real(vr::ROAD_HEIGHT_FRONT, front);
        values.set_real(vr::ROAD_HEIGHT_REAR, rear);
        let u = [values.real(vr::U1), values.real(vr::U2)];
        if let Ok(x) = <&[f64; COUNT]>::try_from(&x[..COUNT]) {
            values.set_real(vr::A_B, plant.heave_rate(x, u, (front, rear)));
        }
        // the linear tyre's total force (it also pulls), the command applied as it is
        values.set_real(vr::TYRE_FORCE_FRONT, plant.loads[0] + plant.k_t[0] * (front - x[X_F]));
        values.set_real(vr::TYRE_FORCE_REAR, plant.loads[1] + plant.k_t[1] * (rear - x[X_R]) - plant.c_tr * x[V_R]);
        values.set_real(vr::ACTUATOR_FORCE_FRONT, u[0]);
        values.set_real(vr::ACTUATOR_FORCE_REAR, u[1]);
    }

    /// First derivatives of the outputs that are not states (those come from `derivatives`).
    fn output_derivative(&self, time: f64, values: &Values, output: usize) -> Option<f64> {
        if let Some(vehicle) = &self.vehicle {
            return vehicle.output_derivative(time, values, output);
        }
        let plant = self.plant.as_ref()?;
        let mut dx = [0.0; COUNT];
        plant.rate(time, &self.states[..COUNT], values, &mut dx);
        let (b1, b2) = (plant.b1, plant.b2);
        let (road_front, road_rear) = plant.road_rate(time, values);
        use state::*;
        Some(match output {
            vr::SUSPENSION_DEFLECTION_FRONT => dx[X_B] - b1 * dx[PHI] - dx[X_F],
            vr::SUSPENSION_DEFLECTION_REAR => dx[X_B] + b2 * dx[PHI] - dx[X_R],
            vr::TYRE_DEFLECTION_FRONT => dx[X_F] - road_front,
            vr::TYRE_DEFLECTION_REAR => dx[X_R] - road_rear,
            vr::ROAD_HEIGHT_FRONT => road_front,
            vr::ROAD_HEIGHT_REAR => road_rear,
            // d(a_b)/dt = row v_b of (A dx/dt + B du/dt + E dd/dt)
            vr::A_B => plant.heave_rate(&dx, [values.rate(vr::U1), values.rate(vr::U2)], (road_front, road_rear)),
            vr::TYRE_FORCE_FRONT => plant.k_t[0] * (road_front - dx[X_F]),
            vr::TYRE_FORCE_REAR => plant.k_t[1] * (road_rear - dx[X_R]) - plant.c_tr * dx[V_R],
            vr::ACTUATOR_FORCE_FRONT => values.rate(vr::U1),
            vr::ACTUATOR_FORCE_REAR => values.rate(vr::U2),
            vr::BUMP_STOP_FORCE_FRONT | vr::BUMP_STOP_FORCE_REAR | vr::CONTACT_FRONT | vr::CONTACT_REAR => 0.0,
            _ => return None,
        })
    }

    /// The peak of each state in the open-loop response to the bump over the road segment that
    /// `time` lies in (its peak over the whole run before the bump, where the car is at rest); 1
    /// for the actuator lag's states.
    fn nominals(&self, time: f64, nominals: &mut [f64]) {
        nominals.fill(1.0);
        if let Some(row) = self.plant.as_ref().and_then(|p| p.nominals.get(p.segments.segment(time))) {
            nominals.iter_mut().zip(row).for_each(|(n, v)| *n = *v);
        }
    }

    /// The next time a wheel gets on or off the bump (a time event for Model Exchange).
    fn next_time_event(&self, time: f64) -> Option<f64> {
        self.plant.as_ref()?.bump.breakpoints().into_iter().filter(|t| *t > time).min_by(f64::total_cmp)
    }

    /// Exact over the step: split where a wheel gets on or off the bump, and propagate each
    /// segment with the matrix exponential of the plant and its exosystem.
    fn do_step(&mut self, time: f64, step: f64, values: &Values) -> Result<(), String> {
        if let Some(vehicle) = self.vehicle.as_mut() {
            vehicle.do_step(time, step, values)?;
            vehicle.copy_states(&mut self.states);
            return Ok(());
        }
        let plant = self.plant.as_ref().ok_or("the model is not initialized")?;
        let end = time + step;
        let (cuts, count) = plant.bump.cuts(time, end);
        let rates = INPUTS.map(|input| values.rate(input));
        let mut x = [0.0; COUNT];
        x.copy_from_slice(&self.states[..COUNT]);
        let mut next = [0.0; COUNT];
        for pair in cuts[..count].windows(2) {
            let (from, to) = (pair[0], pair[1]);
            // An unsplit step has exactly the step's length ((t + h) - t need not be h), so a
            // fixed step always hits the cache.
            let tau = if count == 2 { step } else { to - from };
            let middle = 0.5 * (from + to);
            let (front_on, rear_on) = (plant.bump.front.is_on_bump(middle), plant.bump.rear.is_on_bump(middle));
            // A wheel off the bump does not feel its phase (its columns of the transition are zero).
            let (cos_f, sin_f) = if front_on { plant.bump.front.phase(from) } else { (0.0, 0.0) };
            let (cos_r, sin_r) = if rear_on { plant.bump.rear.phase(from) } else { (0.0, 0.0) };
            // The inputs at the segment's start, on their ramps from the communication point.
            let at = |k: usize| values.real(INPUTS[k]) + rates[k] * (from - time);
            let w =
                [at(0), at(1), at(2), at(3), 1.0, cos_f, sin_f, cos_r, sin_r, rates[0], rates[1], rates[2], rates[3]];
            let kind = u64::from(front_on) | (u64::from(rear_on) << 1);
            let transition = self.cache.try_get_or_compute(kind, tau, || {
                let (g, s) = plant.exosystem(front_on, rear_on);
                try_exosystem_transition(plant.matrices.system.a(), &g, &s, tau)
            })?;
            apply_transition_fixed(transition, &x, &w, &mut next);
            x = next;
        }
        if !all_finite(&x) {
            return Err("the state became non-finite".into());
        }
        self.states[..COUNT].copy_from_slice(&x);
        Ok(())
    }
    /// One indicator per surface of `physical::Surface::ALL`; all -1 (never crossed) for the
    /// linear plant.
    fn event_indicators(&self, time: f64, values: &Values, out: &mut [f64]) -> Result<(), String> {
        match &self.vehicle {
            Some(vehicle) => vehicle.event_indicators(time, values, out),
            None => {
                out.fill(-1.0);
                Ok(())
            }
        }
    }

    fn update_discrete_states(&mut self, time: f64, values: &Values) -> Result<DiscreteUpdate, String> {
        match self.vehicle.as_mut() {
            Some(vehicle) => vehicle.update_discrete_states(time, values),
            None => Ok(DiscreteUpdate::default()),
        }
    }

    fn discrete_state(&self) -> u64 {
        self.vehicle.as_ref().map_or(0, |v| v.discrete_state())
    }

    fn set_discrete_state(&mut self, state: u64) -> Result<(), String> {
        match self.vehicle.as_mut() {
            Some(vehicle) => vehicle.set_discrete_state(state),
            None if state == 0 => Ok(()),
            None => Err(format!("discrete state {state:#x}: the linear half car has no mode")),
        }
    }

    fn step_report(&self) -> String {
        self.vehicle.as_ref().map_or_else(String::new, |v| v.step_report())
    }
}
