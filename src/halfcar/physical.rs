//! The physically honest half car: the paper's linear plant (`crate::halfcar::parameters`) with
//! optional unilateral tyres, suspension travel limits (bump stops) and actuator force limits and
//! lag, stepped exactly by [`crate::pwa`]. Every option off gives today's linear plant bit for
//! bit. The equations, the defaults and their sources: `docs/VEHICLE.md`.
//!
//! Perturbation coordinates around the static equilibrium, x = [x_f, v_f, x_r, v_r, phi,
//! phi_dot, x_b, v_b] (+ [f_1, f_2], the applied actuator forces, with the lag), up positive,
//! phi nose down; s_f = x_b - b1 phi - x_f, s_r = x_b + b2 phi - x_r (extension positive):
//!
//! ```text
//! N_f = m_b g b2/(b1 + b2) + m_wf g,  N_r = m_b g b1/(b1 + b2) + m_wr g,  delta = N / k_t
//! T_f = N_f + k_tf (d_f - x_f)            while x_f - d_f <= delta_f, else 0 (unilateral)
//! T_r = N_r + k_tr (d_r - x_r) - c_tr v_r while x_r - d_r <= delta_r, else 0
//! B   = -k_b (s + c_c) for s < -c_c,  -k_b (s - c_e) for s > c_e,  else 0   (per axle)
//! a_i = clamp(u_i, -F_i, F_i)   or   f_i' = (clamp(u_i, -F_i, F_i) - f_i) / T, a_i = f_i
//! m_wf v_f'  = (linear plant without k_tf, u1) - B_f - a_1 + (T_f - N_f)       (and the rear)
//! I phi_dot' = (linear) - b1 (B_f + a_1) + b2 (B_r + a_2)
//! m_b v_b'   = (linear) + B_f + B_r + a_1 + a_2
//! ```
//!
//! Surfaces (positive side: airborne / on the stop / saturated), in this order when enabled:
//! tyre front, tyre rear, compression front, extension front, compression rear, extension rear,
//! upper front, lower front, upper rear, lower rear.

use crate::generated::blocks::VehicleParameters;
use crate::halfcar::parameters::state::*;
use crate::halfcar::{HalfCarMatrices, HalfCarParameters, RoadBump};
use crate::pwa::{self, AffineDynamics, Event, Exosystem, Mode, PiecewiseAffine, PwaSettings, PwaStepper, SparseRows};
use nalgebra::{DMatrix, DVector};

/// Exosystem layout (the linear plant's): w = [u1, u2, road_front, road_rear, 1, cos_f, sin_f,
/// cos_r, sin_r, du1/dt, du2/dt, droad_front/dt, droad_rear/dt].
const EXO: usize = 13;
const W_U: usize = 0;
const W_ROAD: usize = 2;
const W_ONE: usize = 4;
const W_COS_F: usize = 5;
const W_COS_R: usize = 7;
const W_RATES: usize = 9;
/// The most states of the vehicle: the plant's and the actuator lag's.
pub const MAX_STATES: usize = COUNT + 2;

/// The published data and the defaults derived from them, shared with the interface declaration.
pub use crate::interface::vehicle::{
    secant_stop, ACTUATOR_BANDWIDTH, ACTUATOR_PEAK_FORCE_PER_CORNER, CORNERS_PER_AXLE, FULL_REBOUND, GRAVITY,
    JOUNCE_CURVE_FRONT, JOUNCE_CURVE_REAR, STATIC_CORNER_LOAD,
};

/// How the tyre meets the road.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TyreContact {
    /// The paper's linear spring, which also pulls (today's plant).
    Linear,
    /// Pushes only: zero force once the tyre's extension passes its static compression.
    Unilateral,
}

/// One axle's travel and actuator limits.
#[derive(Clone, Debug, PartialEq)]
pub struct AxleLimits {
    /// Suspension compression from the static position at which the bump stop engages, m.
    pub clearance_compression: f64,
    /// Suspension extension from the static position at which the rebound stop engages, m.
    pub clearance_extension: f64,
    /// Stiffness of both stops beyond their clearance, N/m (the axle's two corners together).
    pub bump_stop_stiffness: f64,
    /// The largest force the axle's actuators apply, N.
    pub force_limit: f64,
}

/// The physically honest options. `Default`: every option off (today's linear plant), the
/// limits at their sourced values for when an option is switched on.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleOptions {
    pub tyre_contact: TyreContact,
    pub travel_limits: bool,
    pub actuator_saturation: bool,
    pub actuator_lag: bool,
    pub front: AxleLimits,
    pub rear: AxleLimits,
    /// First-order lag of the applied force behind the (saturated) command, s.
    pub actuator_time_constant: f64,
    /// For the static loads, m/s^2.
    pub gravity: f64,
}

impl Default for VehicleOptions {
    /// The declared start values of the HalfCar FMU's `VehicleParameters` block.
    fn default() -> Self {
        VehicleOptions::from_parameters(&VehicleParameters::default())
    }
}

impl VehicleOptions {
    /// The options of the HalfCar FMU's `VehicleParameters` block.
    pub fn from_parameters(p: &VehicleParameters) -> VehicleOptions {
        VehicleOptions {
            tyre_contact: if p.unilateral_tyres { TyreContact::Unilateral } else { TyreContact::Linear },
            travel_limits: p.travel_limits,
            actuator_saturation: p.actuator_saturation,
            actuator_lag: p.actuator_lag,
            front: AxleLimits {
                clearance_compression: p.clearance_compression_front,
                clearance_extension: p.clearance_extension_front,
                bump_stop_stiffness: p.bump_stop_stiffness_front,
                force_limit: p.force_limit_front,
            },
            rear: AxleLimits {
                clearance_compression: p.clearance_compression_rear,
                clearance_extension: p.clearance_extension_rear,
                bump_stop_stiffness: p.bump_stop_stiffness_rear,
                force_limit: p.force_limit_rear,
            },
            actuator_time_constant: p.actuator_time_constant,
            gravity: p.gravity,
        }
    }

    /// The limits of the search for switching instants in the same block.
    pub fn settings_of(p: &VehicleParameters) -> Result<PwaSettings, String> {
        let max_switches = usize::try_from(p.max_switches)
            .map_err(|_| format!("max_switches = {} is out of range: it must be >= 1", p.max_switches))?;
        let settings = PwaSettings { max_switches, time_tolerance: p.switch_time_tolerance };
        settings.validate()?;
        Ok(settings)
    }

    /// Any option on: the vehicle is not the paper's linear plant.
    pub fn any(&self) -> bool {
        self.tyre_contact == TyreContact::Unilateral
            || self.travel_limits
            || self.actuator_saturation
            || self.actuator_lag
    }

    /// Every option on, at the default limits.
    pub fn honest() -> VehicleOptions {
        VehicleOptions {
            tyre_contact: TyreContact::Unilateral,
            travel_limits: true,
            actuator_saturation: true,
            actuator_lag: true,
            ..VehicleOptions::default()
        }
    }

    /// Refuses limits that give no physical model (checked whether or not the option is on).
    pub fn validate(&self) -> Result<(), String> {
        for (axle, limits) in [("front", &self.front), ("rear", &self.rear)] {
            let non_negative = [
                ("clearance_compression", limits.clearance_compression, "m"),
                ("clearance_extension", limits.clearance_extension, "m"),
                ("bump_stop_stiffness", limits.bump_stop_stiffness, "N/m"),
            ];
            for (name, value, unit) in non_negative {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(format!("{name}_{axle} = {value} {unit} is out of range: it must be >= 0"));
                }
            }
            let limit = limits.force_limit;
            if !(limit.is_finite() && limit > 0.0) {
                return Err(format!("force_limit_{axle} = {limit} N is out of range: it must be > 0"));
            }
        }
        let positive =
            [("actuator_time_constant", self.actuator_time_constant, "s"), ("gravity", self.gravity, "m/s2")];
        for (name, value, unit) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!("{name} = {value} {unit} is out of range: it must be > 0"));
            }
        }
        Ok(())
    }
}

/// The switching surfaces (positive side: airborne, on the stop, saturated).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    TyreFront,
    TyreRear,
    CompressionFront,
    ExtensionFront,
    CompressionRear,
    ExtensionRear,
    UpperFront,
    LowerFront,
    UpperRear,
    LowerRear,
}

impl Surface {
    /// Every surface, in the order of the HalfCar FMU's event indicators (and of the mode bits
    /// when every option is on).
    pub const ALL: [Surface; 10] = [
        Surface::TyreFront,
        Surface::TyreRear,
        Surface::CompressionFront,
        Surface::ExtensionFront,
        Surface::CompressionRear,
        Surface::ExtensionRear,
        Surface::UpperFront,
        Surface::LowerFront,
        Surface::UpperRear,
        Surface::LowerRear,
    ];

    /// What entering its positive side means.
    pub fn entered(self) -> &'static str {
        match self {
            Surface::TyreFront | Surface::TyreRear => "lifts off",
            Surface::CompressionFront | Surface::CompressionRear => "hits the bump stop",
            Surface::ExtensionFront | Surface::ExtensionRear => "hits the rebound stop",
            _ => "saturates",
        }
    }

    /// What leaving its positive side means.
    pub fn left(self) -> &'static str {
        match self {
            Surface::TyreFront | Surface::TyreRear => "touches down",
            Surface::CompressionFront | Surface::CompressionRear => "leaves the bump stop",
            Surface::ExtensionFront | Surface::ExtensionRear => "leaves the rebound stop",
            _ => "leaves saturation",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Surface::TyreFront => "tyre_front",
            Surface::TyreRear => "tyre_rear",
            Surface::CompressionFront => "compression_front",
            Surface::ExtensionFront => "extension_front",
            Surface::CompressionRear => "compression_rear",
            Surface::ExtensionRear => "extension_rear",
            Surface::UpperFront => "upper_front",
            Surface::LowerFront => "lower_front",
            Surface::UpperRear => "upper_rear",
            Surface::LowerRear => "lower_rear",
        }
    }
}

/// The inputs over a step: values at `time` and their rates (zero when held).
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleInputs {
    pub time: f64,
    /// Commanded actuator forces u1, u2, N.
    pub force: [f64; 2],
    pub force_rate: [f64; 2],
    /// Extra road height under the front / rear tyre (added to the bump), m.
    pub road: [f64; 2],
    pub road_rate: [f64; 2],
}

impl VehicleInputs {
    /// Inputs held at their values from `time` on.
    pub fn held(time: f64, force: [f64; 2], road: [f64; 2]) -> VehicleInputs {
        VehicleInputs { time, force, force_rate: [0.0; 2], road, road_rate: [0.0; 2] }
    }

    fn validate(&self) -> Result<(), String> {
        let all = [self.time, self.force[0], self.force[1], self.force_rate[0], self.force_rate[1]]
            .into_iter()
            .chain([self.road[0], self.road[1], self.road_rate[0], self.road_rate[1]]);
        if all.into_iter().any(|v| !v.is_finite()) {
            return Err(format!("the inputs must be finite: {self:?}"));
        }
        Ok(())
    }
}

/// What the honest vehicle shows at an instant (the future FMU outputs).
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// Total vertical force of the road on each tyre (not the perturbation), N; 0 in the air.
    pub tyre_force: [f64; 2],
    pub contact: [bool; 2],
    /// Force of each axle's bump or rebound stop, pushing the body up and the wheel down, N.
    pub bump_stop_force: [f64; 2],
    /// Force each axle's actuators actually apply (saturated, lagged), N.
    pub actuator_force: [f64; 2],
    /// s_f, s_r (extension positive), m.
    pub suspension_deflection: [f64; 2],
    /// Wheel minus road height, m (the tyre lifts off beyond its static compression).
    pub tyre_extension: [f64; 2],
    pub road_height: [f64; 2],
    /// dv_b/dt, m/s^2.
    pub body_acceleration: f64,
}

/// The vehicle's modes as a piecewise-affine system.
#[derive(Clone, Debug)]
struct VehicleSystem {
    p: HalfCarParameters,
    options: VehicleOptions,
    matrices: HalfCarMatrices,
    /// Static tyre loads and compressions, front and rear.
    load: [f64; 2],
    compression: [f64; 2],
    /// H/2 of each wheel's bump and its angular frequency.
    half_height: [f64; 2],
    omega: [f64; 2],
    surfaces: Vec<Surface>,
    /// The mode bit of each surface of [`Surface::ALL`] (None: not enabled).
    bits: [Option<usize>; Surface::ALL.len()],
    states: usize,
    /// The indicator rows of the four phases (which wheels are on the bump).
    rows: Vec<DMatrix<f64>>,
    /// The same by their non-zero entries.
    sparse_rows: Vec<SparseRows>,
}

impl VehicleSystem {
    fn new(p: HalfCarParameters, options: VehicleOptions, bump: &RoadBump) -> Result<VehicleSystem, String> {
        p.validate()?;
        options.validate()?;
        let matrices = p.matrices();
        if matrices.system.a().iter().any(|v| !v.is_finite()) {
            return Err("the parameters give a non-finite system matrix".into());
        }
        let g = options.gravity;
        let wheelbase = p.b1 + p.b2;
        let load = [p.m_b * g * p.b2 / wheelbase + p.m_wf * g, p.m_b * g * p.b1 / wheelbase + p.m_wr * g];
        let unilateral = options.tyre_contact == TyreContact::Unilateral;
        for (name, k) in [("k_tf", p.k_tf), ("k_tr", p.k_tr)] {
            if unilateral && k <= 0.0 {
                return Err(format!("{name} = {k} N/m: unilateral tyres need a tyre stiffness > 0"));
            }
        }
        let compression = [load[0] / p.k_tf, load[1] / p.k_tr];
        let mut surfaces = Vec::new();
        if unilateral {
            surfaces.extend([Surface::TyreFront, Surface::TyreRear]);
        }
        if options.travel_limits {
            surfaces.extend([
                Surface::CompressionFront,
                Surface::ExtensionFront,
                Surface::CompressionRear,
                Surface::ExtensionRear,
            ]);
        }
        if options.actuator_saturation {
            surfaces.extend([Surface::UpperFront, Surface::LowerFront, Surface::UpperRear, Surface::LowerRear]);
        }
        let states = COUNT + if options.actuator_lag { 2 } else { 0 };
        let mut system = VehicleSystem {
            p,
            options,
            matrices,
            load,
            compression,
            half_height: [0.5 * bump.front.height, 0.5 * bump.rear.height],
            omega: [bump.front.angular_frequency, bump.rear.angular_frequency],
            bits: Surface::ALL.map(|surface| surfaces.iter().position(|s| *s == surface)),
            surfaces,
            states,
            rows: Vec::new(),
            sparse_rows: Vec::new(),
        };
        system.rows = (0..4).map(|phase| system.build_indicator_rows(phase)).collect();
        system.sparse_rows = system.rows.iter().map(SparseRows::new).collect();
        Ok(system)
    }

    fn active(&self, mode: Mode, surface: Surface) -> bool {
        self.bits[surface as usize].is_some_and(|j| mode >> j & 1 == 1)
    }

    fn limits(&self, axle: usize) -> &AxleLimits {
        if axle == 0 {
            &self.options.front
        } else {
            &self.options.rear
        }
    }

    /// -1, 0, +1: the command clamped at the lower limit, free, at the upper limit.
    fn saturation(&self, mode: Mode, axle: usize) -> f64 {
        let (upper, lower) = if axle == 0 {
            (Surface::UpperFront, Surface::LowerFront)
        } else {
            (Surface::UpperRear, Surface::LowerRear)
        };
        if self.active(mode, upper) {
            1.0
        } else if self.active(mode, lower) {
            -1.0
        } else {
            0.0
        }
    }

    fn airborne(&self, mode: Mode, axle: usize) -> bool {
        self.active(mode, if axle == 0 { Surface::TyreFront } else { Surface::TyreRear })
    }

    /// The stop engaged on an axle: (sign of the clearance in B = -k (s + c), clearance) or None.
    fn stop(&self, mode: Mode, axle: usize) -> Option<f64> {
        let (compression, extension) = if axle == 0 {
            (Surface::CompressionFront, Surface::ExtensionFront)
        } else {
            (Surface::CompressionRear, Surface::ExtensionRear)
        };
        let limits = self.limits(axle);
        if self.active(mode, compression) {
            Some(limits.clearance_compression)
        } else if self.active(mode, extension) {
            Some(-limits.clearance_extension)
        } else {
            None
        }
    }

    /// The suspension deflection as a row over the first 8 states.
    fn deflection_row(&self, axle: usize) -> [f64; COUNT] {
        let mut row = [0.0; COUNT];
        row[X_B] = 1.0;
        if axle == 0 {
            row[PHI] = -self.p.b1;
            row[X_F] = -1.0;
        } else {
            row[PHI] = self.p.b2;
            row[X_R] = -1.0;
        }
        row
    }
}

impl PiecewiseAffine for VehicleSystem {
    fn state_count(&self) -> usize {
        self.states
    }

    fn exo_count(&self) -> usize {
        EXO
    }

    fn surface_count(&self) -> usize {
        self.surfaces.len()
    }

    fn surface_name(&self, surface: usize) -> String {
        self.surfaces.get(surface).map_or("?", |s| s.name()).to_string()
    }

    fn dynamics(&self, mode: Mode, phase: u64) -> AffineDynamics {
        let (n, p) = (self.states, &self.p);
        let (b, e) = (&self.matrices.system.b(), &self.matrices.e);
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (COUNT, COUNT)).copy_from(self.matrices.system.a());
        let mut g = DMatrix::zeros(n, EXO);
        // actuators: B times the applied force (the command, the limit, or the lag state)
        for axle in 0..2 {
            let saturation = self.saturation(mode, axle);
            let limit = self.limits(axle).force_limit;
            if self.options.actuator_lag {
                let (row, tau) = (COUNT + axle, self.options.actuator_time_constant);
                a.view_mut((0, row), (COUNT, 1)).copy_from(&b.column(axle));
                a[(row, row)] = -1.0 / tau;
                if saturation == 0.0 {
                    g[(row, W_U + axle)] = 1.0 / tau;
                } else {
                    g[(row, W_ONE)] = saturation * limit / tau;
                }
            } else if saturation == 0.0 {
                g.view_mut((0, W_U + axle), (COUNT, 1)).copy_from(&b.column(axle));
            }
        }
        // road through the tyres in contact: d = road + half (1 - cos) while on the bump
        let front_on = phase & 1 == 1;
        let rear_on = phase & 2 == 2;
        let contact = |axle: usize| {
            if self.airborne(mode, axle) {
                e.column(axle) * 0.0
            } else {
                e.column(axle).into_owned()
            }
        };
        let (e0, e1) = (contact(0), contact(1));
        g.view_mut((0, W_ROAD), (COUNT, 1)).copy_from(&e0);
        g.view_mut((0, W_ROAD + 1), (COUNT, 1)).copy_from(&e1);
        let half_front = if front_on { self.half_height[0] } else { 0.0 };
        let half_rear = if rear_on { self.half_height[1] } else { 0.0 };
        let mut constant = &e0 * half_front + &e1 * half_rear;
        g.view_mut((0, W_COS_F), (COUNT, 1)).copy_from(&(&e0 * -half_front));
        g.view_mut((0, W_COS_R), (COUNT, 1)).copy_from(&(&e1 * -half_rear));
        // an airborne wheel loses its tyre spring (and c_tr) and carries its static load down
        if self.airborne(mode, 0) {
            a[(V_F, X_F)] = -p.k_sf / p.m_wf;
            constant[V_F] -= self.load[0] / p.m_wf;
        }
        if self.airborne(mode, 1) {
            a[(V_R, X_R)] = -p.k_sr / p.m_wr;
            a[(V_R, V_R)] = -p.c_sr / p.m_wr;
            constant[V_R] -= self.load[1] / p.m_wr;
        }
        // an engaged stop: B_axle = -k (s + c) enters like the axle's actuator force
        for axle in 0..2 {
            let Some(clearance) = self.stop(mode, axle) else {
                continue;
            };
            let k = self.limits(axle).bump_stop_stiffness;
            let row = self.deflection_row(axle);
            for i in 0..COUNT {
                for (j, s) in row.iter().enumerate() {
                    a[(i, j)] -= b[(i, axle)] * k * s;
                }
                constant[i] -= b[(i, axle)] * k * clearance;
            }
        }
        for axle in 0..2 {
            let saturation = self.saturation(mode, axle);
            if saturation != 0.0 && !self.options.actuator_lag {
                let limit = self.limits(axle).force_limit;
                for i in 0..COUNT {
                    constant[i] += b[(i, axle)] * saturation * limit;
                }
            }
        }
        g.view_mut((0, W_ONE), (COUNT, 1)).copy_from(&constant);
        let mut s = DMatrix::zeros(EXO, EXO);
        for input in 0..4 {
            s[(input, W_RATES + input)] = 1.0;
        }
        for (cos, omega) in [(W_COS_F, self.omega[0]), (W_COS_R, self.omega[1])] {
            s[(cos, cos + 1)] = -omega;
            s[(cos + 1, cos)] = omega;
        }
        AffineDynamics { a, g, s }
    }

    fn indicator_rows(&self, phase: u64) -> DMatrix<f64> {
        self.rows.get(phase as usize).cloned().unwrap_or_else(|| self.build_indicator_rows(phase))
    }
}

impl VehicleSystem {
    /// h of every enabled surface in `phase` (module docs: the surfaces).
    fn build_indicator_rows(&self, phase: u64) -> DMatrix<f64> {
        let n = self.states;
        let mut h = DMatrix::zeros(self.surfaces.len(), n + EXO);
        let half = [
            if phase & 1 == 1 { self.half_height[0] } else { 0.0 },
            if phase & 2 == 2 { self.half_height[1] } else { 0.0 },
        ];
        for (j, surface) in self.surfaces.iter().enumerate() {
            let mut set_deflection = |axle: usize, sign: f64, clearance: f64| {
                for (i, v) in self.deflection_row(axle).iter().enumerate() {
                    h[(j, i)] = sign * v;
                }
                h[(j, n + W_ONE)] = -clearance;
            };
            match surface {
                Surface::CompressionFront => set_deflection(0, -1.0, self.options.front.clearance_compression),
                Surface::ExtensionFront => set_deflection(0, 1.0, self.options.front.clearance_extension),
                Surface::CompressionRear => set_deflection(1, -1.0, self.options.rear.clearance_compression),
                Surface::ExtensionRear => set_deflection(1, 1.0, self.options.rear.clearance_extension),
                Surface::TyreFront | Surface::TyreRear => {
                    // x_w - road - half (1 - cos) - delta
                    let axle = usize::from(*surface == Surface::TyreRear);
                    let (wheel, cos) = if axle == 0 { (X_F, W_COS_F) } else { (X_R, W_COS_R) };
                    h[(j, wheel)] = 1.0;
                    h[(j, n + W_ROAD + axle)] = -1.0;
                    h[(j, n + W_ONE)] = -half[axle] - self.compression[axle];
                    h[(j, n + cos)] = half[axle];
                }
                Surface::UpperFront | Surface::LowerFront | Surface::UpperRear | Surface::LowerRear => {
                    let axle = usize::from(matches!(surface, Surface::UpperRear | Surface::LowerRear));
                    let sign = if matches!(surface, Surface::UpperFront | Surface::UpperRear) { 1.0 } else { -1.0 };
                    h[(j, n + W_U + axle)] = sign;
                    h[(j, n + W_ONE)] = -self.limits(axle).force_limit;
                }
            }
        }
        h
    }
}

/// The inputs and the bump over one step, as the exosystem.
struct VehicleExosystem<'a> {
    bump: &'a RoadBump,
    inputs: &'a VehicleInputs,
}

impl Exosystem for VehicleExosystem<'_> {
    fn value(&self, time: f64, out: &mut [f64]) {
        out.copy_from_slice(&self.values(time));
    }

    fn phase(&self, from: f64, to: f64) -> u64 {
        let middle = 0.5 * (from + to);
        u64::from(self.bump.front.is_on_bump(middle)) | (u64::from(self.bump.rear.is_on_bump(middle)) << 1)
    }

    fn breakpoints(&self, from: f64, to: f64, out: &mut Vec<f64>) {
        let (cuts, count) = self.bump.cuts(from, to);
        out.extend_from_slice(&cuts[1..count - 1]);
    }
}

impl VehicleExosystem<'_> {
    /// w at `time` (the layout of [`EXO`]).
    fn values(&self, time: f64) -> [f64; EXO] {
        let i = self.inputs;
        // a wheel off the bump does not feel its phase (its columns of G and h are zero there)
        let phase = |wheel: &crate::halfcar::BumpEncounter| {
            if wheel.is_on_bump(time) {
                wheel.phase(time)
            } else {
                (0.0, 0.0)
            }
        };
        let (cos_f, sin_f) = phase(&self.bump.front);
        let (cos_r, sin_r) = phase(&self.bump.rear);
        // the inputs at `time`, on their ramps from the communication point
        let dt = time - i.time;
        [
            i.force[0] + i.force_rate[0] * dt,
            i.force[1] + i.force_rate[1] * dt,
            i.road[0] + i.road_rate[0] * dt,
            i.road[1] + i.road_rate[1] * dt,
            1.0,
            cos_f,
            sin_f,
            cos_r,
            sin_r,
            i.force_rate[0],
            i.force_rate[1],
            i.road_rate[0],
            i.road_rate[1],
        ]
    }

    /// [x; w] at `time` for the states `x` (at most [`MAX_STATES`]): the first `x.len() + EXO`
    /// entries.
    fn stacked(&self, time: f64, x: &[f64]) -> [f64; MAX_STATES + EXO] {
        let mut z = [0.0; MAX_STATES + EXO];
        let n = x.len().min(MAX_STATES);
        z[..n].copy_from_slice(&x[..n]);
        z[n..n + EXO].copy_from_slice(&self.values(time));
        z
    }
}

/// The physically honest half car.
#[derive(Clone, Debug)]
pub struct PhysicalHalfCar {
    system: VehicleSystem,
    bump: RoadBump,
    stepper: PwaStepper,
    states: Vec<f64>,
    mode: Mode,
    events: Vec<Event>,
}

impl PhysicalHalfCar {
    /// At the static equilibrium (zero states, every tyre on the road, no stop, no saturation).
    pub fn new(
        parameters: HalfCarParameters,
        options: VehicleOptions,
        bump: RoadBump,
        settings: PwaSettings,
    ) -> Result<PhysicalHalfCar, String> {
        let system = VehicleSystem::new(parameters, options, &bump)?;
        let states = vec![0.0; system.states];
        Ok(PhysicalHalfCar { system, bump, stepper: PwaStepper::new(settings)?, states, mode: 0, events: Vec::new() })
    }

    pub fn options(&self) -> &VehicleOptions {
        &self.system.options
    }

    /// The enabled switching surfaces, in mode-bit order.
    pub fn surfaces(&self) -> &[Surface] {
        &self.system.surfaces
    }

    /// Static tyre loads N_f, N_r, N.
    pub fn static_tyre_load(&self) -> [f64; 2] {
        self.system.load
    }

    /// Static tyre compressions N / k_t (front, rear), m: the lift-off extensions.
    pub fn static_compression(&self) -> [f64; 2] {
        self.system.compression
    }

    /// x (8 states, 10 with the actuator lag).
    pub fn states(&self) -> &[f64] {
        &self.states
    }

    /// Overwrites the states; the mode follows their signs at the next step.
    pub fn set_states(&mut self, states: &[f64]) -> Result<(), String> {
        if states.len() != self.states.len() {
            return Err(format!("{} states given, the vehicle has {}", states.len(), self.states.len()));
        }
        if states.iter().any(|v| !v.is_finite()) {
            return Err(format!("the states must be finite: {states:?}"));
        }
        self.states.copy_from_slice(states);
        Ok(())
    }

    /// The current mode (bit j set: `surfaces()[j]` is on its positive side).
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The switches of the last [`PhysicalHalfCar::step`].
    pub fn last_events(&self) -> &[Event] {
        &self.events
    }

    /// d/dt of the road height under (front, rear) tyre at `time`: the bump's slope plus the
    /// extra road's ramp.
    pub fn road_rate(&self, time: f64, inputs: &VehicleInputs) -> [f64; 2] {
        [self.bump.front.slope_at(time) + inputs.road_rate[0], self.bump.rear.slope_at(time) + inputs.road_rate[1]]
    }

    /// Overwrites the mode (restoring a state); bits beyond the enabled surfaces are refused.
    pub fn set_mode(&mut self, mode: Mode) -> Result<(), String> {
        let count = self.system.surfaces.len();
        if count < 64 && mode >> count != 0 {
            return Err(format!("mode {mode:#x} sets bits beyond the {count} enabled switching surfaces"));
        }
        self.mode = mode;
        Ok(())
    }

    /// The mode at `time` by the sign rule of `crate::pwa` from the current states and `inputs`
    /// (ties broken by the current mode): the mode the next step starts in.
    pub fn mode_now(&self, time: f64, inputs: &VehicleInputs) -> Result<Mode, String> {
        if self.system.surfaces.is_empty() {
            return Ok(0);
        }
        let exo = self.exosystem(inputs);
        let phase = exo.phase(time, time);
        let rows = self.system.sparse_rows.get(phase as usize).ok_or("no such phase")?;
        let n = self.states.len();
        let z = exo.stacked(time, &self.states);
        let mut mode = 0;
        for j in 0..rows.rows() {
            let g = rows.row_dot(j, &z[..n + EXO]);
            if g == 0.0 {
                // on a surface: the side follows the derivative (the full sign rule)
                return pwa::mode_at(&self.system, phase, &self.states, &z[n..n + EXO], self.mode);
            }
            mode |= u64::from(g > 0.0) << j;
        }
        Ok(mode)
    }

    /// One indicator per surface of [`Surface::ALL`] (the FMU's fixed layout): g of an enabled
    /// surface, -1 (never crossed) for a disabled one.
    pub fn indicators_of_all(
        &self,
        time: f64,
        states: &[f64],
        inputs: &VehicleInputs,
        out: &mut [f64],
    ) -> Result<(), String> {
        if out.len() != Surface::ALL.len() {
            return Err(format!("{} event indicators asked for, the half car has {}", out.len(), Surface::ALL.len()));
        }
        let g = self.event_indicators(time, states, inputs)?;
        for (slot, surface) in out.iter_mut().zip(Surface::ALL) {
            *slot = match self.system.surfaces.iter().position(|s| *s == surface) {
                Some(j) => g[j],
                None => -1.0,
            };
        }
        Ok(())
    }

    fn exosystem<'a>(&'a self, inputs: &'a VehicleInputs) -> VehicleExosystem<'a> {
        VehicleExosystem { bump: &self.bump, inputs }
    }

    /// Exact step from `time` to `time + step`; returns the mode changes inside it (those at
    /// `time` come from inputs that jumped). An error leaves the vehicle as it was.
    pub fn step(&mut self, time: f64, step: f64, inputs: &VehicleInputs) -> Result<&[Event], String> {
        inputs.validate()?;
        let exo = VehicleExosystem { bump: &self.bump, inputs };
        let mut events = std::mem::take(&mut self.events);
        let before = events.len();
        let result = self.stepper.step(&self.system, &exo, time, step, &mut self.states, &mut self.mode, &mut events);
        if result.is_ok() {
            // the switches of this step only
            events.drain(..before);
        }
        self.events = events;
        result?;
        Ok(&self.events)
    }

    /// dx/dt at `time` for `states` in `mode` (Model Exchange keeps the mode between events).
    pub fn derivatives(
        &self,
        time: f64,
        states: &[f64],
        inputs: &VehicleInputs,
        mode: Mode,
    ) -> Result<Vec<f64>, String> {
        let mut rate = vec![0.0; self.states.len()];
        self.derivatives_into(time, states, inputs, mode, &mut rate)?;
        Ok(rate)
    }

    /// [`PhysicalHalfCar::derivatives`] into `out` (as many as the states), without allocating
    /// once the mode has been met by a step.
    pub fn derivatives_into(
        &self,
        time: f64,
        states: &[f64],
        inputs: &VehicleInputs,
        mode: Mode,
        out: &mut [f64],
    ) -> Result<(), String> {
        let n = self.states.len();
        if states.len() != n || out.len() != n {
            return Err(format!("{} states given, the vehicle has {n}", states.len()));
        }
        let exo = self.exosystem(inputs);
        let phase = exo.phase(time, time);
        let z = exo.stacked(time, states);
        if !self.stepper.cached_rate(mode, phase, &z[..n + EXO], out) {
            let d = self.system.dynamics(mode, phase);
            let rate = &d.a * DVector::from_column_slice(states) + &d.g * DVector::from_column_slice(&z[n..n + EXO]);
            out.copy_from_slice(rate.as_slice());
        }
        Ok(())
    }

    /// One event indicator per surface (`surfaces()` order); a sign change is a mode change.
    pub fn event_indicators(&self, time: f64, states: &[f64], inputs: &VehicleInputs) -> Result<Vec<f64>, String> {
        if states.len() != self.states.len() {
            return Err(format!("{} states given, the vehicle has {}", states.len(), self.states.len()));
        }
        let exo = self.exosystem(inputs);
        let phase = exo.phase(time, time);
        let g = pwa::indicators(&self.system, phase, states, &exo.values(time));
        Ok(g.iter().copied().collect())
    }

    /// The mode update at an event: the sign rule of `crate::pwa` at the current states.
    pub fn update_mode(&mut self, time: f64, inputs: &VehicleInputs) -> Result<Vec<Event>, String> {
        let exo = self.exosystem(inputs);
        let new = pwa::mode_at(&self.system, exo.phase(time, time), &self.states, &exo.values(time), self.mode)?;
        let events = (0..self.system.surfaces.len())
            .filter(|j| (self.mode ^ new) >> j & 1 == 1)
            .map(|surface| Event { time, surface, entered: new >> surface & 1 == 1 })
            .collect();
        self.mode = new;
        Ok(events)
    }

    /// The observables at `time` from the current states and mode.
    pub fn observe(&self, time: f64, inputs: &VehicleInputs) -> Observation {
        self.observe_in(time, inputs, self.mode)
    }

    /// The observables at `time` from the current states in `mode`.
    pub fn observe_in(&self, time: f64, inputs: &VehicleInputs, mode: Mode) -> Observation {
        let (s, p, x) = (&self.system, &self.system.p, &self.states);
        let exo = self.exosystem(inputs);
        let w = exo.values(time);
        let road = [self.bump.front.height_at(time) + w[W_ROAD], self.bump.rear.height_at(time) + w[W_ROAD + 1]];
        let contact = [!s.airborne(mode, 0), !s.airborne(mode, 1)];
        let tyre_force = [
            if contact[0] { s.load[0] + p.k_tf * (road[0] - x[X_F]) } else { 0.0 },
            if contact[1] { s.load[1] + p.k_tr * (road[1] - x[X_R]) - p.c_tr * x[V_R] } else { 0.0 },
        ];
        let deflection = |axle: usize| s.deflection_row(axle).iter().zip(x.iter()).map(|(r, v)| r * v).sum::<f64>();
        let suspension_deflection = [deflection(0), deflection(1)];
        let bump_stop_force = [0, 1].map(|axle| match s.stop(mode, axle) {
            Some(clearance) => -s.limits(axle).bump_stop_stiffness * (suspension_deflection[axle] + clearance),
            None => 0.0,
        });
        let actuator_force = [0, 1].map(|axle| {
            if s.options.actuator_lag {
                x[COUNT + axle]
            } else {
                let sign = s.saturation(mode, axle);
                if sign == 0.0 {
                    w[W_U + axle]
                } else {
                    sign * s.limits(axle).force_limit
                }
            }
        });
        // m_b v_b' = F_f + F_r + B_f + B_r + a_1 + a_2 (module docs): the linear plant's row of
        // A on the states, the stop and actuator forces through its row of B
        let (a, b) = (&s.matrices.system.a(), &s.matrices.system.b());
        let suspension: f64 = (0..COUNT).map(|j| a[(V_B, j)] * x[j]).sum();
        let body_acceleration = suspension
            + b[(V_B, 0)] * (bump_stop_force[0] + actuator_force[0])
            + b[(V_B, 1)] * (bump_stop_force[1] + actuator_force[1]);
        Observation {
            tyre_force,
            contact,
            bump_stop_force,
            actuator_force,
            suspension_deflection,
            tyre_extension: [x[X_F] - road[0], x[X_R] - road[1]],
            road_height: road,
            body_acceleration,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bump() -> RoadBump {
        let p = HalfCarParameters::default();
        RoadBump::new(0.1, 0.5, 30.0 / 3.6, 3.0, p.b1 + p.b2, true)
    }

    #[test]
    fn the_static_compressions_are_the_documented_ones() {
        let car = PhysicalHalfCar::new(
            HalfCarParameters::default(),
            VehicleOptions::honest(),
            bump(),
            PwaSettings::default(),
        )
        .unwrap();
        let [front, rear] = car.static_compression();
        assert!((front - 0.05479259).abs() < 1e-8 && (rear - 0.04436363).abs() < 1e-8, "{front} {rear}");
    }

    #[test]
    fn at_rest_the_tyres_carry_the_static_loads_and_nothing_moves() {
        let mut car = PhysicalHalfCar::new(
            HalfCarParameters::default(),
            VehicleOptions::honest(),
            bump(),
            PwaSettings::default(),
        )
        .unwrap();
        let inputs = VehicleInputs::held(0.0, [0.0; 2], [0.0; 2]);
        car.step(0.0, 1.0, &inputs).unwrap();
        assert!(car.states().iter().all(|v| *v == 0.0), "{:?}", car.states());
        let seen = car.observe(1.0, &inputs);
        assert_eq!(seen.tyre_force, car.static_tyre_load());
        assert_eq!(seen.contact, [true, true]);
        assert_eq!(seen.bump_stop_force, [0.0, 0.0]);
    }

    #[test]
    fn a_held_command_beyond_the_limit_applies_the_limit_through_the_lag() {
        let options = VehicleOptions { actuator_saturation: true, actuator_lag: true, ..VehicleOptions::default() };
        let limit = options.front.force_limit;
        let tau = options.actuator_time_constant;
        let mut car =
            PhysicalHalfCar::new(HalfCarParameters::default(), options, bump(), PwaSettings::default()).unwrap();
        let inputs = VehicleInputs::held(0.0, [3.0 * limit, -0.5 * limit], [0.0; 2]);
        let events = car.step(0.0, tau, &inputs).unwrap().to_vec();
        // saturated from the start (a jump at the communication point), f = F (1 - e^{-t/T})
        assert_eq!(events.len(), 1);
        assert_eq!((car.surfaces()[events[0].surface], events[0].entered), (Surface::UpperFront, true));
        let expected = limit * (1.0 - (-1.0f64).exp());
        assert!((car.states()[8] - expected).abs() < 1e-9 * limit, "{} vs {expected}", car.states()[8]);
        let expected_rear = -0.5 * limit * (1.0 - (-1.0f64).exp());
        assert!((car.states()[9] - expected_rear).abs() < 1e-9 * limit);
        assert_eq!(car.observe(tau, &inputs).actuator_force, [car.states()[8], car.states()[9]]);
    }

    #[test]
    fn the_default_limits_follow_the_published_curves() {
        let o = VehicleOptions::default();
        // the secant through (54.99 mm, 4756 N) and (64.6 mm, 35000 N) per front corner
        assert!((o.front.clearance_compression - 0.053481).abs() < 1e-6, "{}", o.front.clearance_compression);
        assert!((o.front.bump_stop_stiffness - 2.0 * 3.1478e6).abs() < 1e3, "{}", o.front.bump_stop_stiffness);
        assert!((o.rear.clearance_compression - 0.074518).abs() < 1e-6, "{}", o.rear.clearance_compression);
        assert_eq!(o.front.force_limit, 10600.0);
        assert!((o.actuator_time_constant - 1.72995e-3).abs() < 1e-8);
        assert!(o == VehicleOptions { tyre_contact: TyreContact::Linear, ..VehicleOptions::honest() }.with_all_off());
    }

    impl VehicleOptions {
        fn with_all_off(self) -> VehicleOptions {
            VehicleOptions { travel_limits: false, actuator_saturation: false, actuator_lag: false, ..self }
        }
    }
}
