//! Ride metrics from simulated traces of the half car.
//!
//! ```text
//! seat acceleration        a_seat = a_b - l phi''                  (a point l ahead of the centre of mass)
//! dynamic tyre load        F_dyn = -k_t (x_w - road)               (the change of the contact force, + = more load)
//! static tyre loads        F_f = m_b g b2 / (b1 + b2) + m_wf g,   F_r = m_b g b1 / (b1 + b2) + m_wr g
//! road holding             RMS(F_dyn) / F_static, per axle
//! working space            RMS and peak |s| of the suspension deflection s, per axle
//! ```
//!
//! With the plant's conventions (phi positive nose down, the front attachment at x_b - b1 phi),
//! a point l ahead of the centre of mass is at x_b - l phi; the tyre deflections are the plant's
//! outputs tyre_deflection_front/rear = x_f - road, x_r - road, the suspension deflections its
//! suspension_deflection_front/rear = x_b - b1 phi - x_f, x_b + b2 phi - x_r. The dynamic tyre
//! load is the tyre spring's: the rear wheel's damping to ground c_tr (on the absolute wheel
//! velocity, `crate::halfcar::parameters`) is not a tyre force and is left out.

use super::state_space_parts;
use super::weighting::{rms, weighted_trace, WK};
use crate::halfcar::parameters::state::{PHI_DOT, V_B};
use crate::halfcar::{HalfCarMatrices, HalfCarParameters};

/// Gravity for the static loads, m/s^2 (the value the master's static tyre deflections use).
pub const GRAVITY: f64 = 9.81;

/// A value per axle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axles<T> {
    pub front: T,
    pub rear: T,
}

/// The static tyre loads, N.
#[must_use]
pub fn static_loads(p: &HalfCarParameters) -> Axles<f64> {
    let wheelbase = p.b1 + p.b2;
    Axles {
        front: p.m_b * GRAVITY * p.b2 / wheelbase + p.m_wf * GRAVITY,
        rear: p.m_b * GRAVITY * p.b1 / wheelbase + p.m_wr * GRAVITY,
    }
}

/// a_seat = a_b - l phi'' sample by sample, `l` (m) ahead of the centre of mass (behind: l < 0).
pub fn seat_acceleration(a_b: &[f64], phi_ddot: &[f64], l: f64) -> Result<Vec<f64>, String> {
    if a_b.len() != phi_ddot.len() {
        return Err(format!("{} heave and {} pitch acceleration samples: they must match", a_b.len(), phi_ddot.len()));
    }
    if !l.is_finite() {
        return Err(format!("seat position {l} m is not finite"));
    }
    Ok(a_b.iter().zip(phi_ddot).map(|(a, p)| a - l * p).collect())
}

/// The body's heave and pitch accelerations (a_b, phi'') from the plant state, the actuator
/// forces and the road: the rows v_b and phi_dot of x' = A x + B u + E d.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyAcceleration {
    /// Rows over [x; u; d] for a_b and phi''.
    heave: Vec<f64>,
    pitch: Vec<f64>,
    states: usize,
    inputs: usize,
}

impl BodyAcceleration {
    #[must_use]
    pub fn new(plant: &HalfCarMatrices) -> BodyAcceleration {
        let (a, b, _, _) = state_space_parts(&plant.system);
        let row = |i: usize| -> Vec<f64> {
            a.row(i).iter().chain(b.row(i).iter()).chain(plant.e.row(i).iter()).copied().collect()
        };
        BodyAcceleration { heave: row(V_B), pitch: row(PHI_DOT), states: a.ncols(), inputs: b.ncols() }
    }

    /// (a_b, phi'') at state `x`, actuator forces `u` and road heights `d` (front, rear).
    pub fn at(&self, x: &[f64], u: &[f64], d: &[f64]) -> Result<(f64, f64), String> {
        if x.len() != self.states || u.len() != self.inputs || self.heave.len() != x.len() + u.len() + d.len() {
            return Err(format!(
                "{} states, {} forces, {} road heights do not fit the plant",
                x.len(),
                u.len(),
                d.len()
            ));
        }
        let dot = |row: &[f64]| -> f64 { row.iter().zip(x.iter().chain(u).chain(d)).map(|(r, v)| r * v).sum() };
        Ok((dot(&self.heave), dot(&self.pitch)))
    }
}

/// F_dyn = -k_t (x_w - road) from the tyre deflections x_w - road, N.
#[must_use]
pub fn dynamic_tyre_load(tyre_stiffness: f64, tyre_deflection: &[f64]) -> Vec<f64> {
    tyre_deflection.iter().map(|t| -tyre_stiffness * t).collect()
}

/// RMS of the dynamic tyre load over the static load, per axle, from the tyre deflections.
#[must_use]
pub fn road_holding(p: &HalfCarParameters, tyre_deflection_front: &[f64], tyre_deflection_rear: &[f64]) -> Axles<f64> {
    let loads = static_loads(p);
    Axles {
        front: rms(&dynamic_tyre_load(p.k_tf, tyre_deflection_front)) / loads.front,
        rear: rms(&dynamic_tyre_load(p.k_tr, tyre_deflection_rear)) / loads.rear,
    }
}

/// The suspension working space used by a deflection trace, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkingSpace {
    pub rms: f64,
    /// max |s|.
    pub peak: f64,
}

/// RMS and peak |s| of a suspension deflection trace.
#[must_use]
pub fn working_space(deflection: &[f64]) -> WorkingSpace {
    WorkingSpace { rms: rms(deflection), peak: deflection.iter().fold(0.0, |m: f64, s| m.max(s.abs())) }
}

/// The traces a ride evaluation needs, sampled every `dt` from the same instants.
#[derive(Clone, Copy, Debug)]
pub struct RideTraces<'a> {
    /// Sample interval, s.
    pub dt: f64,
    /// Body heave acceleration a_b, m/s^2.
    pub a_b: &'a [f64],
    /// Body pitch acceleration phi'', rad/s^2.
    pub phi_ddot: &'a [f64],
    /// x_f - road, x_r - road, m.
    pub tyre_deflection: Axles<&'a [f64]>,
    /// x_b - b1 phi - x_f, x_b + b2 phi - x_r, m.
    pub suspension_deflection: Axles<&'a [f64]>,
}

/// Ride comfort, road holding and working space of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RideMetrics {
    /// Seat position ahead of the centre of mass, m.
    pub seat_offset: f64,
    /// RMS of a_seat, m/s^2.
    pub seat_rms: f64,
    /// Wk-weighted RMS of a_seat (ISO 2631-1 a_w), m/s^2.
    pub seat_weighted_rms: f64,
    /// RMS(F_dyn) / F_static.
    pub road_holding: Axles<f64>,
    pub working_space: Axles<WorkingSpace>,
}

/// Every metric of the module docs for a seat `seat_offset` (m) ahead of the centre of mass.
pub fn ride_metrics(p: &HalfCarParameters, seat_offset: f64, traces: &RideTraces) -> Result<RideMetrics, String> {
    let n = traces.a_b.len();
    let lengths = [
        traces.phi_ddot.len(),
        traces.tyre_deflection.front.len(),
        traces.tyre_deflection.rear.len(),
        traces.suspension_deflection.front.len(),
        traces.suspension_deflection.rear.len(),
    ];
    if lengths.iter().any(|l| *l != n) {
        return Err(format!("the ride traces differ in length: {n} and {lengths:?}"));
    }
    let seat = seat_acceleration(traces.a_b, traces.phi_ddot, seat_offset)?;
    Ok(RideMetrics {
        seat_offset,
        seat_rms: rms(&seat),
        seat_weighted_rms: rms(&weighted_trace(&WK, &seat, traces.dt)?),
        road_holding: road_holding(p, traces.tyre_deflection.front, traces.tyre_deflection.rear),
        working_space: Axles {
            front: working_space(traces.suspension_deflection.front),
            rear: working_space(traces.suspension_deflection.rear),
        },
    })
}
