//! Frequency responses from the road to the ride quantities of the linear half car, open loop or
//! closed with a [`Controller`]. The road reaches the rear tyre tau = (b1 + b2) / v after the
//! front one, so for a road profile with spectrum R(jw) under the front tyre
//!
//! ```text
//! H(jw) = H_front(jw) + H_rear(jw) e^(-jw tau)
//! ```
//!
//! where H_front, H_rear are the columns d1, d2 of the model's transfer matrix. The outputs
//! ([`RideOutput`]) are, over the state x of the plant (or [x; x_c] of the closed loop, from
//! `crate::design::interconnect::closed_loop` with r = 0) and d = [d1, d2]:
//!
//! ```text
//! x_b, phi                      rows of the state
//! a_b = v_b', phi''             rows v_b, phi_dot of x' = A_cl x + B_cl d
//! F_dyn,f = -k_tf (x_f - d1)    F_dyn,r = -k_tr (x_r - d2)        dynamic tyre loads, N
//! s_f = x_b - b1 phi - x_f      s_r = x_b + b2 phi - x_r          suspension deflections, m
//! ```

use super::{state_space, state_space_parts};
use crate::design::interconnect::closed_loop;
use crate::design::linalg::balance;
use crate::design::transfer::{evaluate, C64};
use crate::design::Controller;
use crate::halfcar::parameters::state::{COUNT, PHI, PHI_DOT, V_B, X_B, X_F, X_R};
use crate::halfcar::HalfCarParameters;
use crate::lti::StateSpace;
use nalgebra::DMatrix;
use std::f64::consts::TAU;

/// The outputs of a [`RideModel`], in the order of its rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RideOutput {
    /// x_b, m.
    BodyHeave,
    /// phi, rad.
    Pitch,
    /// a_b, m/s^2.
    BodyAcceleration,
    /// phi'', rad/s^2.
    PitchAcceleration,
    /// -k_tf (x_f - d1), N.
    TyreLoadFront,
    /// -k_tr (x_r - d2), N.
    TyreLoadRear,
    /// x_b - b1 phi - x_f, m.
    SuspensionFront,
    /// x_b + b2 phi - x_r, m.
    SuspensionRear,
}

impl RideOutput {
    pub const ALL: [RideOutput; 8] = [
        RideOutput::BodyHeave,
        RideOutput::Pitch,
        RideOutput::BodyAcceleration,
        RideOutput::PitchAcceleration,
        RideOutput::TyreLoadFront,
        RideOutput::TyreLoadRear,
        RideOutput::SuspensionFront,
        RideOutput::SuspensionRear,
    ];

    /// A short name (the keys of tests/reference/ride/ride_responses.json).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            RideOutput::BodyHeave => "x_b",
            RideOutput::Pitch => "phi",
            RideOutput::BodyAcceleration => "a_b",
            RideOutput::PitchAcceleration => "phi_ddot",
            RideOutput::TyreLoadFront => "tyre_load_front",
            RideOutput::TyreLoadRear => "tyre_load_rear",
            RideOutput::SuspensionFront => "suspension_front",
            RideOutput::SuspensionRear => "suspension_rear",
        }
    }
}

/// The delay of the rear road input, (b1 + b2) / v, s.
#[must_use]
pub fn wheelbase_delay(p: &HalfCarParameters, speed: f64) -> f64 {
    (p.b1 + p.b2) / speed
}

/// `count` frequencies from `lo` to `hi` (Hz), equally spaced in log f (both ends included).
#[must_use]
pub fn log_frequencies(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![lo],
        _ => (0..count).map(|k| lo * (hi / lo).powf(k as f64 / (count - 1) as f64)).collect(),
    }
}

/// The response of every [`RideOutput`] at one frequency, in [`RideOutput::ALL`] order.
#[derive(Clone, Debug, PartialEq)]
pub struct RideResponse {
    /// Hz.
    pub frequency: f64,
    pub values: [C64; 8],
}

impl RideResponse {
    #[must_use]
    pub fn get(&self, output: RideOutput) -> C64 {
        self.values[output as usize]
    }

    /// The seat acceleration a_b - l phi'' at a point `l` (m) ahead of the centre of mass.
    #[must_use]
    pub fn seat_acceleration(&self, l: f64) -> C64 {
        self.get(RideOutput::BodyAcceleration) - self.get(RideOutput::PitchAcceleration) * l
    }
}

/// The linear model from the road d = [d1, d2] to the [`RideOutput`]s.
#[derive(Clone, Debug, PartialEq)]
pub struct RideModel {
    system: StateSpace,
    /// The same with the outputs v_b and phi_dot appended (a_b and phi'' are evaluated as
    /// jw v_b(jw), jw phi_dot(jw), better conditioned than the rows of A_cl when a high-gain
    /// controller's terms cancel there), balanced.
    evaluation: StateSpace,
}

impl RideModel {
    /// The uncontrolled plant (u = 0).
    pub fn open_loop(p: &HalfCarParameters) -> Result<RideModel, String> {
        p.validate()?;
        let m = p.matrices();
        let (a, _, _, _) = state_space_parts(&m.system);
        Ok(RideModel::from_dynamics(p, a.clone(), m.e.clone()))
    }

    /// The plant closed with `controller` (references zero).
    pub fn closed_loop(p: &HalfCarParameters, controller: &Controller) -> Result<RideModel, String> {
        p.validate()?;
        let m = p.matrices();
        let system = closed_loop(&m.system, &m.e, controller)?;
        let (a, b, _, _) = state_space_parts(&system);
        let roads = m.e.ncols();
        let b_road = b.columns(b.ncols() - roads, roads).into_owned();
        Ok(RideModel::from_dynamics(p, a.clone(), b_road))
    }

    /// From x' = A x + B_d d whose first states are the plant's.
    fn from_dynamics(p: &HalfCarParameters, a: DMatrix<f64>, b_road: DMatrix<f64>) -> RideModel {
        let n = a.nrows();
        let outputs = RideOutput::ALL.len();
        let mut c = DMatrix::zeros(outputs, n);
        let mut d = DMatrix::zeros(outputs, b_road.ncols());
        debug_assert!(n >= COUNT);
        for output in RideOutput::ALL {
            let i = output as usize;
            match output {
                RideOutput::BodyHeave => c[(i, X_B)] = 1.0,
                RideOutput::Pitch => c[(i, PHI)] = 1.0,
                RideOutput::BodyAcceleration | RideOutput::PitchAcceleration => {
                    let row = if output == RideOutput::BodyAcceleration { V_B } else { PHI_DOT };
                    c.row_mut(i).copy_from(&a.row(row));
                    d.row_mut(i).copy_from(&b_road.row(row));
                }
                RideOutput::TyreLoadFront => {
                    c[(i, X_F)] = -p.k_tf;
                    d[(i, 0)] = p.k_tf;
                }
                RideOutput::TyreLoadRear => {
                    c[(i, X_R)] = -p.k_tr;
                    d[(i, 1)] = p.k_tr;
                }
                RideOutput::SuspensionFront => {
                    c[(i, X_B)] = 1.0;
                    c[(i, PHI)] = -p.b1;
                    c[(i, X_F)] = -1.0;
                }
                RideOutput::SuspensionRear => {
                    c[(i, X_B)] = 1.0;
                    c[(i, PHI)] = p.b2;
                    c[(i, X_R)] = -1.0;
                }
            }
        }
        let mut velocities = DMatrix::zeros(2, n);
        velocities[(0, V_B)] = 1.0;
        velocities[(1, PHI_DOT)] = 1.0;
        let mut c_eval = DMatrix::zeros(outputs + 2, n);
        c_eval.rows_mut(0, outputs).copy_from(&c);
        c_eval.rows_mut(outputs, 2).copy_from(&velocities);
        let mut d_eval = DMatrix::zeros(outputs + 2, b_road.ncols());
        d_eval.rows_mut(0, outputs).copy_from(&d);
        // D^-1 A D, D^-1 B, C D with the powers of two of Parlett-Reinsch balancing: the same
        // transfer function, exactly, and a better conditioned (s I - A) for the solve
        let mut a_eval = a.clone();
        let scale = balance(&mut a_eval, 100);
        let b_eval = DMatrix::from_fn(n, b_road.ncols(), |i, j| b_road[(i, j)] / scale[i]);
        let c_eval = DMatrix::from_fn(outputs + 2, n, |i, j| c_eval[(i, j)] * scale[j]);
        let evaluation = state_space(a_eval, b_eval, c_eval, d_eval);
        RideModel { system: state_space(a, b_road, c, d), evaluation }
    }

    /// The model: inputs [d1, d2], outputs [`RideOutput::ALL`].
    #[must_use]
    pub fn system(&self) -> &StateSpace {
        &self.system
    }

    /// (H_front, H_rear) at `frequency` (Hz): the responses to d1 and to d2 alone. `None` on a
    /// pole.
    #[must_use]
    pub fn axle_responses(&self, frequency: f64) -> Option<([C64; 8], [C64; 8])> {
        let s = C64::new(0.0, TAU * frequency);
        let g = evaluate(&self.evaluation, s)?;
        let (heave, pitch) = (RideOutput::BodyAcceleration as usize, RideOutput::PitchAcceleration as usize);
        let outputs = RideOutput::ALL.len();
        let column = |j: usize| -> [C64; 8] {
            std::array::from_fn(|i| match i {
                _ if i == heave => s * g[(outputs, j)],
                _ if i == pitch => s * g[(outputs + 1, j)],
                _ => g[(i, j)],
            })
        };
        Some((column(0), column(1)))
    }

    /// H_front + H_rear e^(-jw tau) at `frequency` (Hz) with the rear input `delay` (s) later.
    #[must_use]
    pub fn response(&self, frequency: f64, delay: f64) -> Option<RideResponse> {
        let (front, rear) = self.axle_responses(frequency)?;
        let shift = C64::from_polar(1.0, -TAU * frequency * delay);
        Some(RideResponse { frequency, values: std::array::from_fn(|i| front[i] + rear[i] * shift) })
    }

    /// [`RideModel::response`] at each frequency.
    pub fn sweep(&self, frequencies: &[f64], delay: f64) -> Result<Vec<RideResponse>, String> {
        frequencies
            .iter()
            .map(|&f| self.response(f, delay).ok_or_else(|| format!("the ride model has a pole at {f} Hz")))
            .collect()
    }
}
