//! The published data the honest vehicle's defaults come from, and the defaults derived from them
//! (docs/VEHICLE.md, "Defaults and where they come from"). `const`, so that the interface
//! declaration (`super::fmus`) and the model (`crate::halfcar::physical`) share one derivation.
//!
//! ```text
//! bump stop (per axle)   the line through the jounce curve's point carrying STATIC_CORNER_LOAD and
//!                        its last point: clearance = its zero, stiffness = CORNERS_PER_AXLE x slope
//! rebound stop           clearance FULL_REBOUND, the axle's bump-stop stiffness
//! actuator (per axle)    force limit = CORNERS_PER_AXLE x 5300 N,  lag T = 1/(2 pi 92 Hz)
//! ```

use std::f64::consts::PI;

/// Jounce-bumper curve of the front axle (compression m, force N per corner): Vector DYNA4 vehicle
/// data set "SUV_Volvo_XC90".
pub const JOUNCE_CURVE_FRONT: [(f64, f64); 12] = [
    (0.0218, 0.0),
    (0.0243, 0.0),
    (0.0298, 250.0),
    (0.0348, 500.0),
    (0.0398, 800.0),
    (0.0418, 1150.0),
    (0.0498, 2200.0),
    (0.0548, 4500.0),
    (0.0578, 8500.0),
    (0.0598, 12800.0),
    (0.0638, 30000.0),
    (0.0646, 35000.0),
];
/// The same data set's rear-axle jounce-bumper curve.
pub const JOUNCE_CURVE_REAR: [(f64, f64); 9] = [
    (0.017, 0.0),
    (0.027, 250.0),
    (0.037, 550.0),
    (0.047, 800.0),
    (0.057, 1400.0),
    (0.067, 2100.0),
    (0.077, 4700.0),
    (0.0805, 8500.0),
    (0.0905, 30000.0),
];
/// The same data set's rear spring force at design position, N: where the secant starts.
pub const STATIC_CORNER_LOAD: f64 = 4756.0;
/// The same data set's full rebound travel from design position, m.
pub const FULL_REBOUND: f64 = 0.0745;
/// The half car lumps the two corners of an axle (its m_b is the whole body).
pub const CORNERS_PER_AXLE: f64 = 2.0;
/// Peak force of one corner's actuator, N (East et al. 2021).
pub const ACTUATOR_PEAK_FORCE_PER_CORNER: f64 = 5300.0;
/// Blocked-output force bandwidth of the same actuator, Hz.
pub const ACTUATOR_BANDWIDTH: f64 = 92.0;
/// Standard gravity for the static loads, m/s^2.
pub const GRAVITY: f64 = 9.81;

/// The straight line through the curve's point carrying `load` (linearly interpolated) and its
/// last point: (its zero, its slope) = (clearance, stiffness). NaN if no segment carries `load`.
#[must_use]
pub const fn secant_stop(curve: &[(f64, f64)], load: f64) -> (f64, f64) {
    if curve.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mut x_load = f64::NAN;
    let mut i = 0;
    while i + 1 < curve.len() {
        let ((x0, f0), (x1, f1)) = (curve[i], curve[i + 1]);
        if f0 <= load && load <= f1 && f1 > f0 {
            x_load = x0 + (x1 - x0) * (load - f0) / (f1 - f0);
            break;
        }
        i += 1;
    }
    let (x_end, f_end) = curve[curve.len() - 1];
    let stiffness = (f_end - load) / (x_end - x_load);
    (x_load - load / stiffness, stiffness)
}

const FRONT_STOP: (f64, f64) = secant_stop(&JOUNCE_CURVE_FRONT, STATIC_CORNER_LOAD);
const REAR_STOP: (f64, f64) = secant_stop(&JOUNCE_CURVE_REAR, STATIC_CORNER_LOAD);

/// Default suspension compression at which the front bump stop engages, m (53.48 mm).
pub const CLEARANCE_COMPRESSION_FRONT: f64 = FRONT_STOP.0;
/// Default rear bump-stop clearance, m (74.52 mm).
pub const CLEARANCE_COMPRESSION_REAR: f64 = REAR_STOP.0;
/// Default front stop stiffness per axle, N/m (6.296e6).
pub const BUMP_STOP_STIFFNESS_FRONT: f64 = CORNERS_PER_AXLE * FRONT_STOP.1;
/// Default rear stop stiffness per axle, N/m (3.754e6).
pub const BUMP_STOP_STIFFNESS_REAR: f64 = CORNERS_PER_AXLE * REAR_STOP.1;
/// Default force limit of an axle's actuators, N (10.6 kN).
pub const ACTUATOR_FORCE_LIMIT: f64 = CORNERS_PER_AXLE * ACTUATOR_PEAK_FORCE_PER_CORNER;
/// Default time constant of the first-order actuator lag, s (1.730 ms).
pub const ACTUATOR_TIME_CONSTANT: f64 = 1.0 / (2.0 * PI * ACTUATOR_BANDWIDTH);
