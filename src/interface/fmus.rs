//! Every FMU of the crate: its identity, default experiment and variables, block by block.
//!
//! Value references are positions in this list (the first variable of the first part is 0); the
//! derivative `der(x)` of each state is appended after the last declared variable. The FMU's
//! documentation page is `src/interface/pages/<modelIdentifier>.html`, the files it ships in its
//! `resources/` are those of `src/interface/resources/<modelIdentifier>/`. A default that is a fact
//! of a standard comes from the design library's constant (build.rs compiles that module at the
//! same path).

use super::blocks::*;
use super::spec::*;
use super::vehicle::*;
use crate::design::ride::iso8608_band::STANDARD_BAND as ISO8608_BAND;

/// Accepted values of a design parameter that must be strictly positive and has no natural bound.
const POSITIVE: f64 = f64::MIN_POSITIVE;

const STOP_TIME: f64 = 10.0;

/// The switching surfaces of the honest half car, one event indicator each, in this order: tyre
/// front, tyre rear, compression front, extension front, compression rear, extension rear, upper
/// front, lower front, upper rear, lower rear (`crate::halfcar::physical::Surface`).
pub const HALF_CAR_SURFACES: usize = 10;

// ------------------------------------------------------------------------------------ HalfCar

const ROAD_BUMP: Block = Block {
    rust_name: "RoadBump",
    variables: &[
        BUMP_HEIGHT,
        BUMP_LENGTH,
        SPEED,
        BUMP_TIME,
        boolean_parameter(
            "rear_delay_enabled",
            true,
            "true: the rear wheel meets the bump (b1+b2)/speed after the front; false: at the same time",
        ),
    ],
};

const PLANT_INPUTS: Block = Block {
    rust_name: "PlantInputs",
    variables: &[
        input("u1", "N", "Front actuator force, pushing the body up and the front wheel down"),
        input("u2", "N", "Rear actuator force, pushing the body up and the rear wheel down"),
        input("road_front", "m", "Extra road height under the front tyre, added to the built-in bump"),
        input("road_rear", "m", "Extra road height under the rear tyre, added to the built-in bump"),
    ],
};

const PLANT_OUTPUTS: Block = Block {
    rust_name: "PlantOutputs",
    variables: &[
        output("x_f", "m", "Front wheel vertical displacement (state 1)").state(),
        output("v_f", "m/s", "Front wheel vertical velocity (state 2)").state(),
        output("x_r", "m", "Rear wheel vertical displacement (state 3)").state(),
        output("v_r", "m/s", "Rear wheel vertical velocity (state 4)").state(),
        output("phi", "rad", "Body pitch angle (state 5, output 2)").state(),
        output("phi_dot", "rad/s", "Body pitch rate (state 6)").state(),
        output("x_b", "m", "Body heave displacement at the centre of mass (state 7, output 1)").state(),
        output("v_b", "m/s", "Body heave velocity (state 8)").state(),
        output("suspension_deflection_front", "m", "Front suspension extension x_b - b1 phi - x_f"),
        output("suspension_deflection_rear", "m", "Rear suspension extension x_b + b2 phi - x_r"),
        output(
            "tyre_deflection_front",
            "m",
            "Front tyre extension x_f - road height; the tyre lifts off when it exceeds the static compression",
        )
        .depends_on(Dependencies::Inputs(&["road_front"])),
        output("tyre_deflection_rear", "m", "Rear tyre extension x_r - road height")
            .depends_on(Dependencies::Inputs(&["road_rear"])),
        output("a_b", "m/s2", "Body heave acceleration dv_b/dt").depends_on(Dependencies::Inputs(&["u1", "u2"])),
        output("road_height_front", "m", "Road height under the front tyre: bump plus road_front")
            .depends_on(Dependencies::Inputs(&["road_front"])),
        output("road_height_rear", "m", "Road height under the rear tyre: delayed bump plus road_rear")
            .depends_on(Dependencies::Inputs(&["road_rear"])),
    ],
};

/// The physically honest options (docs/VEHICLE.md): every option off by default, which is the
/// paper's linear plant bit for bit. The limits are used only when their option is on.
const VEHICLE_PARAMETERS: Block = Block {
    rust_name: "VehicleParameters",
    variables: &[
        boolean_parameter(
            "unilateral_tyres",
            false,
            "true: a tyre only pushes, and leaves the road once its extension x_w - road exceeds its static compression N/k_t (front 54.79 mm, rear 44.36 mm at the defaults); c_tr acts only in contact. false: the paper's linear tyre, which also pulls",
        ),
        boolean_parameter(
            "travel_limits",
            false,
            "true: a bump stop acts beyond clearance_compression_* and a rebound stop beyond clearance_extension_* of suspension travel",
        ),
        boolean_parameter("actuator_saturation", false, "true: each commanded force u1, u2 is clamped to +-force_limit_*"),
        boolean_parameter(
            "actuator_lag",
            false,
            "true: the applied force follows the (clamped) command through a first-order lag of actuator_time_constant (states actuator_force_lag_*)",
        ),
        parameter(
            "clearance_compression_front",
            CLEARANCE_COMPRESSION_FRONT,
            "m",
            "Front suspension compression from the static position at which the bump stop engages: the zero of the secant of the DYNA4 SUV_Volvo_XC90 front jounce-bumper curve (docs/VEHICLE.md)",
        )
        .range(0.0, 1.0),
        parameter(
            "clearance_extension_front",
            FULL_REBOUND,
            "m",
            "Front suspension extension from the static position at which the rebound stop engages: the DYNA4 SUV_Volvo_XC90 full rebound",
        )
        .range(0.0, 1.0),
        parameter(
            "clearance_compression_rear",
            CLEARANCE_COMPRESSION_REAR,
            "m",
            "Rear bump-stop clearance: the zero of the secant of the DYNA4 SUV_Volvo_XC90 rear jounce-bumper curve",
        )
        .range(0.0, 1.0),
        parameter("clearance_extension_rear", FULL_REBOUND, "m", "Rear rebound-stop clearance: the DYNA4 SUV_Volvo_XC90 full rebound")
            .range(0.0, 1.0),
        parameter(
            "bump_stop_stiffness_front",
            BUMP_STOP_STIFFNESS_FRONT,
            "N/m",
            "Stiffness of both front stops beyond their clearance, the two corners together: twice the slope of the secant of the front jounce-bumper curve",
        )
        .range(0.0, 1e10),
        parameter(
            "bump_stop_stiffness_rear",
            BUMP_STOP_STIFFNESS_REAR,
            "N/m",
            "Stiffness of both rear stops beyond their clearance: twice the slope of the secant of the rear jounce-bumper curve",
        )
        .range(0.0, 1e10),
        parameter(
            "force_limit_front",
            ACTUATOR_FORCE_LIMIT,
            "N",
            "Largest force of the front axle's actuators: +-5300 N peak force per corner (East et al. 2021, doi:10.1177/1045389X21991237), two corners",
        )
        .range(POSITIVE, 1e7),
        parameter("force_limit_rear", ACTUATOR_FORCE_LIMIT, "N", "Largest force of the rear axle's actuators (as the front)")
            .range(POSITIVE, 1e7),
        parameter(
            "actuator_time_constant",
            ACTUATOR_TIME_CONSTANT,
            "s",
            "Time constant of the first-order actuator lag: 1/(2 pi 92 Hz), from the 92 Hz blocked-output force bandwidth of the same actuator",
        )
        .range(1e-6, 10.0),
        parameter("gravity", GRAVITY, "m/s2", "Gravity for the static tyre loads N_f, N_r (standard gravity)").range(0.1, 100.0),
        integer_parameter(
            "max_switches",
            32,
            "Most mode switches (lift-off, touch-down, stop, saturation) inside one communication step; more is refused with fmi2Error (chattering)",
        )
        .range(1.0, 1e6),
        parameter(
            "switch_time_tolerance",
            1e-12,
            "s",
            "Width of the bracket to which fmi2DoStep refines each switching instant before it restarts the exact step there",
        )
        .range(1e-15, 1e-6),
    ],
};

/// What happened, for the honest options (with every option off: the linear plant's values).
const VEHICLE_OUTPUTS: Block = Block {
    rust_name: "VehicleOutputs",
    variables: &[
        output(
            "tyre_force_front",
            "N",
            "Total vertical force of the road on the front tyre, static load included (not the perturbation); 0 while airborne",
        )
        .depends_on(Dependencies::Inputs(&["road_front"])),
        output("tyre_force_rear", "N", "Total vertical force of the road on the rear tyre; 0 while airborne")
            .depends_on(Dependencies::Inputs(&["road_rear"])),
        output("contact_front", "1", "Contact flag: 1 while the front tyre is on the road, 0 while it is airborne"),
        output("contact_rear", "1", "Contact flag: 1 while the rear tyre is on the road, 0 while it is airborne"),
        output(
            "bump_stop_force_front",
            "N",
            "Force of the front bump or rebound stop, pushing the body up and the wheel down (0 off the stops)",
        ),
        output("bump_stop_force_rear", "N", "Force of the rear bump or rebound stop, pushing the body up and the wheel down"),
        output(
            "actuator_force_front",
            "N",
            "Force the front actuators actually apply (u1 clamped, lagged), pushing the body up and the wheel down",
        )
        .depends_on(Dependencies::Inputs(&["u1"])),
        output("actuator_force_rear", "N", "Force the rear actuators actually apply (u2 clamped, lagged)")
            .depends_on(Dependencies::Inputs(&["u2"])),
        local_state(
            "actuator_force_lag_front",
            "N",
            "State of the front actuator lag, the applied force (actuator_lag = true); constant 0 otherwise",
        ),
        local_state("actuator_force_lag_rear", "N", "State of the rear actuator lag; constant 0 when actuator_lag = false"),
    ],
};

pub const HALF_CAR: Fmu = Fmu {
    model_identifier: "HalfCar",
    model_exchange: true,
    description: "Linear active half-car suspension (front/rear wheel, body heave and pitch) over a cosine road bump, from 'Design and Comparative Analysis of Multiple MIMO Controllers for a Half-Car Suspension System', eq. (1)-(4)",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 1e-3 },
    event_indicators: HALF_CAR_SURFACES,
    parts: &[
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&ROAD_BUMP),
        Part::Block(&PLANT_INPUTS),
        Part::Block(&PLANT_OUTPUTS),
        Part::Block(&VEHICLE_PARAMETERS),
        Part::Block(&VEHICLE_OUTPUTS),
    ],
};

// --------------------------------------------------------------------------------------- Road

/// The kinds of road profile, the values of the Integer parameter `profile` (docs/ROAD.md).
pub mod profile_kind {
    pub const FLAT: i32 = 0;
    pub const BUMP: i32 = 1;
    pub const SINE: i32 = 2;
    pub const CHIRP: i32 = 3;
    pub const ISO8608: i32 = 4;
    pub const TABLE: i32 = 5;
}

const ROAD_VEHICLE: Block = Block {
    rust_name: "RoadVehicle",
    variables: &[
        integer_parameter(
            "profile",
            profile_kind::BUMP,
            "Road profile: 0 flat, 1 cosine bump of eq. (1) (a pothole when bump_height < 0), 2 sine, 3 swept sine (chirp), 4 ISO 8608 random road, 5 measured (distance, height) table",
        )
        .range(profile_kind::FLAT as f64, profile_kind::TABLE as f64),
        SPEED,
        parameter(
            "wheelbase",
            B1 + B2,
            "m",
            "Distance from the front to the rear wheel (the plant's default b1 + b2): the rear wheel sees the road this far behind the front one",
        )
        .range(0.0, 20.0),
        parameter(
            "start_distance",
            0.0,
            "m",
            "Distance along the road of the front wheel at t = 0: it is at start_distance + speed t at time t",
        )
        .range(-1e6, 1e6),
    ],
};

const ROAD_BUMP_PROFILE: Block =
    Block { rust_name: "RoadBumpProfile", variables: &[BUMP_HEIGHT, BUMP_LENGTH, BUMP_TIME] };

const ROAD_SINE: Block = Block {
    rust_name: "RoadSine",
    variables: &[
        parameter("sine_amplitude", 0.01, "m", "Sine (profile 2): h(x) = sine_amplitude sin(2 pi x / sine_wavelength)")
            .range(-1.0, 1.0),
        parameter(
            "sine_wavelength",
            5.0,
            "m",
            "Sine (profile 2): wavelength; the wheel sees speed / sine_wavelength Hz (3.33 Hz at the defaults)",
        )
        .range(1e-3, 1e4),
    ],
};

const ROAD_CHIRP: Block = Block {
    rust_name: "RoadChirp",
    variables: &[
        parameter("chirp_amplitude", 0.01, "m", "Chirp (profile 3): amplitude A of h = A sin(theta(s))").range(-1.0, 1.0),
        parameter(
            "chirp_start_frequency",
            0.03,
            "1/m",
            "Chirp (profile 3): spatial frequency at the start of the sweep, cycles/m (0.5 Hz at 60 km/h)",
        )
        .range(1e-4, 100.0),
        parameter(
            "chirp_end_frequency",
            1.8,
            "1/m",
            "Chirp (profile 3): spatial frequency reached after chirp_length, cycles/m (30 Hz at 60 km/h)",
        )
        .range(1e-4, 100.0),
        parameter("chirp_length", 1000.0, "m", "Chirp (profile 3): length S of the sweep along the road").range(1e-2, 1e6),
        boolean_parameter(
            "chirp_logarithmic",
            true,
            "Chirp (profile 3): true: frequency n(s) = n_a (n_b/n_a)^(s/S), equal distance per octave; false: linear in s",
        ),
        parameter("chirp_time", 0.0, "s", "Chirp (profile 3): time at which the front wheel reaches the start of the sweep")
            .range(0.0, 1e6),
    ],
};

const ROAD_ISO8608: Block = Block {
    rust_name: "RoadIso8608",
    variables: &[
        integer_parameter(
            "iso_class",
            2,
            "ISO 8608 road (profile 4): class 0 A, 1 B, 2 C, 3 D, 4 E, 5 F, 6 G, 7 H; Gd(0.1 cycles/m) = 16e-6 m3 x 4^class",
        )
        .range(0.0, 7.0),
        integer_parameter(
            "iso_seed",
            1,
            "ISO 8608 road (profile 4): seed of the random phases (the ride library's u64 seed, 0 .. 2^31 - 1); one seed gives the same road bit for bit",
        )
        .range(0.0, i32::MAX as f64),
        parameter(
            "iso_length",
            1000.0,
            "m",
            "ISO 8608 road (profile 4): the road is at least this long before it repeats (period: the next power of two of 1/32 m samples, see iso_period)",
        )
        .range(1.0, 5e5),
        parameter(
            "iso_band_low",
            ISO8608_BAND.0,
            "1/m",
            "ISO 8608 road (profile 4): lowest spatial frequency with power, cycles/m (default: the low end of the standard's band)",
        )
        .range(1e-4, 16.0),
        parameter(
            "iso_band_high",
            ISO8608_BAND.1,
            "1/m",
            "ISO 8608 road (profile 4): highest spatial frequency with power, cycles/m (default: the high end of the standard's band; below 16, the Nyquist frequency of the 1/32 m samples)",
        )
        .range(1e-4, 16.0),
    ],
};

const ROAD_TABLE: Block = Block {
    rust_name: "RoadTable",
    variables: &[string_parameter(
        "table_file",
        "road_profile.csv",
        "Table (profile 5): CSV file of (distance m, height m) rows; a relative path is looked up in the FMU's resources folder, which ships road_profile.csv (a Watts-profile road hump)",
    )],
};

const ROAD_OUTPUTS: Block = Block {
    rust_name: "RoadOutputs",
    variables: &[
        output(
            "road_front",
            "m",
            "Road height under the front wheel, h(start_distance + speed t); connect to HalfCar road_front",
        ),
        output(
            "road_rear",
            "m",
            "Road height under the rear wheel, h(start_distance + speed t - wheelbase); connect to HalfCar road_rear",
        ),
    ],
};

const ROAD_REPORT: Block = Block {
    rust_name: "RoadReport",
    variables: &[
        calculated("rear_delay", "s", "wheelbase / speed: the rear wheel sees what the front wheel saw this long before"),
        calculated(
            "iso_period",
            "m",
            "ISO 8608 road (profile 4): the period of the generated road, after which it repeats (0 for the other profiles)",
        ),
    ],
};

pub const ROAD: Fmu = Fmu {
    model_identifier: "Road",
    model_exchange: true,
    description: "Road heights under the front and rear wheel of a vehicle at constant speed, with their time derivatives: the paper's cosine bump (eq. 1) or a pothole, a sine, a swept sine, an ISO 8608 random road of class A-H from a seed, or a measured table; the rear wheel sees the same profile a wheelbase later in space",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 1e-3 },
    event_indicators: 0,
    parts: &[
        Part::Block(&ROAD_VEHICLE),
        Part::Block(&ROAD_BUMP_PROFILE),
        Part::Block(&ROAD_SINE),
        Part::Block(&ROAD_CHIRP),
        Part::Block(&ROAD_ISO8608),
        Part::Block(&ROAD_TABLE),
        Part::Block(&ROAD_OUTPUTS),
        Part::Block(&ROAD_REPORT),
    ],
};

// ------------------------------------------------------------------------------ controllers

/// The controller states x_c of a design with `count` of them (Model Exchange).
const fn controller_states(count: usize) -> Part {
    Part::States {
        prefix: "xc_",
        count,
        description: "Controller state (mixed units: see the design in docs/DESIGNS.md)",
    }
}

const OUTPUT_FEEDBACK_INPUTS: [&str; 4] = ["x_b", "phi", "x_b_ref", "phi_ref"];

const CENTRALIZED_PI_DESIGN: Block = Block {
    rust_name: "CentralizedPiDesign",
    variables: &[
        boolean_parameter(
            "use_printed_gains",
            true,
            "true: the gains printed in eq. (8), (9); false: the method with kp1, kp2, eps",
        ),
        parameter("kp1", 6.0, "", "Method: Kp = (C A B)^-1 diag(kp1, kp2), x_b channel (paper: 6; unit 1/s2)")
            .range(1e-6, 1e6),
        parameter("kp2", 7.0, "", "Method: phi channel of Kp (paper: 7; unit 1/s2)").range(1e-6, 1e6),
        parameter("eps", 0.2, "1/s", "Method: Ki = eps G(0)^-1 (paper: 0.2)").range(1e-6, 1e3),
    ],
};

const CENTRALIZED_PI_GAINS: Block = Block {
    rust_name: "CentralizedPiGains",
    variables: &[
        calculated("Kp_11", "N/m", "Proportional gain from e_x_b to u1"),
        calculated("Kp_12", "N/rad", "Proportional gain from e_phi to u1"),
        calculated("Kp_21", "N/m", "Proportional gain from e_x_b to u2"),
        calculated("Kp_22", "N/rad", "Proportional gain from e_phi to u2"),
        calculated("Ki_11", "N/(m.s)", "Integral gain from e_x_b to u1"),
        calculated("Ki_12", "N/(rad.s)", "Integral gain from e_phi to u1"),
        calculated("Ki_21", "N/(m.s)", "Integral gain from e_x_b to u2"),
        calculated("Ki_22", "N/(rad.s)", "Integral gain from e_phi to u2"),
    ],
};

const CENTRALIZED_PI_FORCES: Block = Block {
    rust_name: ACTUATOR_FORCES,
    variables: &actuator_forces(
        Dependencies::Inputs(&OUTPUT_FEEDBACK_INPUTS),
        Dependencies::Inputs(&OUTPUT_FEEDBACK_INPUTS),
    ),
};

pub const CENTRALIZED_PI: Fmu = Fmu {
    model_identifier: "CentralizedPI",
    model_exchange: true,
    description: "Centralized PI controller u = Kp e + Ki integral(e), e = r - y, of section 3.1.1 (eq. 6-9): the printed gains of eq. (8), (9), or Kp = (C A B)^-1 diag(kp1, kp2), Ki = eps G(0)^-1 designed for the plant parameters",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 2e-3 },
    event_indicators: 0,
    parts: &[
        Part::Block(&CENTRALIZED_PI_DESIGN),
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&MEASURED_OUTPUTS),
        Part::Block(&REFERENCES),
        Part::Block(&CENTRALIZED_PI_FORCES),
        Part::Block(&CENTRALIZED_PI_GAINS),
        Part::Block(&CLOSED_LOOP_REPORT),
        controller_states(2),
        Part::Block(&OUTPUT_LIMITS),
    ],
};

const INVERSE_DESIGN: Block = Block {
    rust_name: "InverseDecouplingDesign",
    variables: &[
        parameter("p", 1000.0, "rad/s", "Fast filter pole: F(s) = p^2/(s + p)^2 per channel makes the inverse proper")
            .range(1.0, 1e7),
        parameter(
            "k_i",
            500.0,
            "rad/s",
            "Integrator gain k_i/s of each decoupled loop (each loop is stable for k_i below 2 p)",
        )
        .range(1e-3, 1e7),
    ],
};

const NO_FEEDTHROUGH: Block =
    Block { rust_name: ACTUATOR_FORCES, variables: &actuator_forces(Dependencies::None, Dependencies::None) };

pub const DECENTRALIZED_PI_INVERSE: Fmu = Fmu {
    model_identifier: "DecentralizedPIInverse",
    model_exchange: true,
    description: "Decentralized PI, method 1 (section 3.2.1): K(s) = G(s)^-1 p^2/(s+p)^2 k_i/s, the plant inverted with two fast poles per channel, so that G K = diag(k_i p^2/(s (s+p)^2)); cancels the plant's undamped zero at 47.9 rad/s (the front wheel keeps oscillating)",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 5e-4 },
    event_indicators: 0,
    parts: &[
        Part::Block(&INVERSE_DESIGN),
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&MEASURED_OUTPUTS),
        Part::Block(&REFERENCES),
        Part::Block(&NO_FEEDTHROUGH),
        Part::Block(&CLOSED_LOOP_REPORT),
        controller_states(10),
        Part::Block(&OUTPUT_LIMITS),
    ],
};

const STATE_FEEDBACK_DESIGN: Block = Block {
    rust_name: "StateFeedbackDesign",
    variables: &[parameter(
        "w_c",
        10.0,
        "rad/s",
        "Outer loops: s^3 + kd s^2 + kp s + ki = (s + w_c)^3 on each channel",
    )
    .range(1e-3, 1e5)],
};

const STATE_FEEDBACK_GAINS: Block = Block {
    rust_name: "StateFeedbackGains",
    variables: &[
        calculated("kp", "", "Outer-loop proportional gain 3 w_c^2 (1/s2), both channels"),
        calculated("ki", "", "Outer-loop integral gain w_c^3 (1/s3), both channels"),
        calculated("kd", "1/s", "Outer-loop rate gain 3 w_c, both channels"),
    ],
};

/// u = (B*)^-1 (-B-bar x + v) (eq. 13): the front force feeds back the front wheel's states, the rear
/// force the rear wheel's, both the body's and both channels' references.
const STATE_FEEDBACK_FORCES: Block = Block {
    rust_name: ACTUATOR_FORCES,
    variables: &actuator_forces(
        Dependencies::Inputs(&["x_f", "v_f", "phi", "phi_dot", "x_b", "v_b", "x_b_ref", "phi_ref"]),
        Dependencies::Inputs(&["x_r", "v_r", "phi", "phi_dot", "x_b", "v_b", "x_b_ref", "phi_ref"]),
    ),
};

pub const DECENTRALIZED_PI_STATE_FEEDBACK: Fmu = Fmu {
    model_identifier: "DecentralizedPIStateFeedback",
    model_exchange: true,
    description: "Decentralized PI, method 2 (section 3.2.2, eq. 13): state-feedback decoupling u = (B*)^-1 (-B-bar x + v), y'' = v, and per channel v = kp e + ki integral(e) - kd y' with all three poles at -w_c; the road does not reach x_b, phi in continuous time (C A E = 0)",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 5e-4 },
    event_indicators: 0,
    parts: &[
        Part::Block(&STATE_FEEDBACK_DESIGN),
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&MEASURED_STATES),
        Part::Block(&REFERENCES),
        Part::Block(&STATE_FEEDBACK_FORCES),
        Part::Block(&STATE_FEEDBACK_GAINS),
        Part::Block(&CLOSED_LOOP_REPORT),
        controller_states(2),
        Part::Block(&OUTPUT_LIMITS),
    ],
};

const DECENTRALIZED_PID_DESIGN: Block = Block {
    rust_name: "PidTuningParameters",
    variables: &[
        parameter("z1", 1.0, "rad/s", "First PID zero: C(s) = K_n (s + z1)(s + z2)/(s (s + N))").range(1e-3, 1e5),
        parameter("z2", 5.0, "rad/s", "Second PID zero").range(1e-3, 1e5),
        parameter("N", 2000.0, "rad/s", "Derivative filter pole of both PIDs").range(1.0, 1e8),
        parameter("w_c1", 200.0, "rad/s", "Crossover of loop 1: |G C| = 1 there (u1 from x_b on G11)").range(1e-3, 1e6),
        parameter("w_c2", 200.0, "rad/s", "Crossover of loop 2 (u2 from phi on G22)").range(1e-3, 1e6),
    ],
};

const DECENTRALIZED_PID_LOOPS: Block = Block {
    rust_name: PID_LOOPS,
    variables: &[
        calculated("P1", "N/m", "Loop 1 (u1 from x_b): proportional gain P of P + I/s + D N s/(s + N)"),
        calculated("I1", "N/(m.s)", "Loop 1 (u1 from x_b): integral gain I"),
        calculated("D1", "N.s/m", "Loop 1 (u1 from x_b): derivative gain D"),
        calculated("N1", "rad/s", "Loop 1 (u1 from x_b): derivative filter N"),
        calculated(
            "phase_margin1",
            "",
            "Loop 1 (u1 from x_b): phase margin of the SISO design loop at its crossover, degrees",
        ),
        calculated("P2", "N/rad", "Loop 2 (u2 from phi): proportional gain P of P + I/s + D N s/(s + N)"),
        calculated("I2", "N/(rad.s)", "Loop 2 (u2 from phi): integral gain I"),
        calculated("D2", "N.s/rad", "Loop 2 (u2 from phi): derivative gain D"),
        calculated("N2", "rad/s", "Loop 2 (u2 from phi): derivative filter N"),
        calculated(
            "phase_margin2",
            "",
            "Loop 2 (u2 from phi): phase margin of the SISO design loop at its crossover, degrees",
        ),
    ],
};

const DECENTRALIZED_PID_FORCES: Block = Block {
    rust_name: ACTUATOR_FORCES,
    variables: &actuator_forces(Dependencies::Inputs(&["x_b", "x_b_ref"]), Dependencies::Inputs(&["phi", "phi_ref"])),
};

pub const DECENTRALIZED_PID: Fmu = Fmu {
    model_identifier: "DecentralizedPID",
    model_exchange: true,
    description: "Decentralized PID (section 3.2.3): u1 from e_x_b on G11 and u2 from e_phi on G22, each P + I/s + D N s/(s+N) with zeros at z1, z2, filter pole N and crossover w_c (the paper's gains, eq. 14, are not printed)",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 2e-4 },
    event_indicators: 0,
    parts: &[
        Part::Block(&DECENTRALIZED_PID_DESIGN),
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&MEASURED_OUTPUTS),
        Part::Block(&REFERENCES),
        Part::Block(&DECENTRALIZED_PID_FORCES),
        Part::Block(&DECENTRALIZED_PID_LOOPS),
        Part::Block(&CLOSED_LOOP_REPORT),
        controller_states(4),
        Part::Block(&OUTPUT_LIMITS),
    ],
};

const SEQUENTIAL_PID_DESIGN: Block = Block {
    rust_name: "SequentialPidDesign",
    variables: &[
        boolean_parameter(
            "use_printed_gains",
            false,
            "true: the gains printed in eq. (19) (loop 1) and (18) (loop 2), unstable with this plant; false: the design method",
        ),
        parameter("z1", 1.0, "rad/s", "First PID zero: C(s) = K_n (s + z1)(s + z2)/(s (s + N))").range(1e-3, 1e5),
        parameter("z2", 5.0, "rad/s", "Second PID zero").range(1e-3, 1e5),
        parameter("N", 2000.0, "rad/s", "Derivative filter pole of both PIDs").range(1.0, 1e8),
        parameter("w_c1", 200.0, "rad/s", "Crossover of loop 1: |G C| = 1 there (u2 from x_b on G12)").range(1e-3, 1e6),
        parameter("w_c2", 200.0, "rad/s", "Crossover of loop 2 (u1 from phi on G21 with loop 1 closed)")
            .range(1e-3, 1e6),
    ],
};

const SEQUENTIAL_PID_LOOPS: Block = Block {
    rust_name: PID_LOOPS,
    variables: &[
        calculated("P1", "N/m", "Loop 1 (u2 from x_b): proportional gain P of P + I/s + D N s/(s + N)"),
        calculated("I1", "N/(m.s)", "Loop 1 (u2 from x_b): integral gain I"),
        calculated("D1", "N.s/m", "Loop 1 (u2 from x_b): derivative gain D"),
        calculated("N1", "rad/s", "Loop 1 (u2 from x_b): derivative filter N"),
        calculated(
            "phase_margin1",
            "",
            "Loop 1 (u2 from x_b): phase margin of the SISO design loop at its crossover, degrees",
        ),
        calculated("P2", "N/rad", "Loop 2 (u1 from phi): proportional gain P of P + I/s + D N s/(s + N)"),
        calculated("I2", "N/(rad.s)", "Loop 2 (u1 from phi): integral gain I"),
        calculated("D2", "N.s/rad", "Loop 2 (u1 from phi): derivative gain D"),
        calculated("N2", "rad/s", "Loop 2 (u1 from phi): derivative filter N"),
        calculated(
            "phase_margin2",
            "",
            "Loop 2 (u1 from phi): phase margin of the SISO design loop at its crossover, degrees",
        ),
    ],
};

const SEQUENTIAL_PID_FORCES: Block = Block {
    rust_name: ACTUATOR_FORCES,
    variables: &actuator_forces(Dependencies::Inputs(&["phi", "phi_ref"]), Dependencies::Inputs(&["x_b", "x_b_ref"])),
};

pub const SEQUENTIAL_PID: Fmu = Fmu {
    model_identifier: "SequentialPID",
    model_exchange: true,
    description: "Sequential PID (section 3.3): loop 1 u2 from e_x_b on G12 closed first, loop 2 u1 from e_phi on the plant with loop 1 closed; designed by the PID zero-placement method, or the printed gains of eq. (18), (19), which are unstable with this plant",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 2e-4 },
    event_indicators: 0,
    parts: &[
        Part::Block(&SEQUENTIAL_PID_DESIGN),
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&MEASURED_OUTPUTS),
        Part::Block(&REFERENCES),
        Part::Block(&SEQUENTIAL_PID_FORCES),
        Part::Block(&SEQUENTIAL_PID_LOOPS),
        Part::Block(&CLOSED_LOOP_REPORT),
        controller_states(4),
        Part::Block(&OUTPUT_LIMITS),
    ],
};

const CENTRALIZED_HINF_DESIGN: Block = Block {
    rust_name: "CentralizedHinfDesign",
    variables: &[
        parameter(
            "ws_gain",
            0.066667,
            "1",
            "Gain of the performance weight w(s) = ws_gain ((s + ws_zero)/(s + ws_pole))^ws_order (eq. 10: 0.066667 = 1/M, M = 15)",
        )
        .range(1e-6, 1e6),
        parameter(
            "ws_zero",
            11.45,
            "rad/s",
            "Zero of the performance weight (eq. 10: 11.45 = omega_B M^(1/3), omega_B = 4.643 rad/s)",
        )
        .range(1e-6, 1e9),
        parameter("ws_pole", 0.2154, "rad/s", "Pole of the performance weight (eq. 10: 0.2154 = omega_B A^(1/3), A = 1e-4)")
            .range(1e-6, 1e9),
        integer_parameter("ws_order", 3, "Order n of the performance weight (number of repeated zero/pole pairs)")
            .range(1.0, 8.0),
        parameter("wu", 1e-11, "1", "Control weight Wu = wu I of eq. (11), (16)").range(1e-15, 1e3),
        parameter(
            "gamma_tolerance",
            1e-6,
            "1",
            "Relative tolerance of the gamma bisection: gamma_opt is achievable, gamma_opt (1 - gamma_tolerance) is not",
        )
        .range(1e-12, 0.1),
        parameter(
            "gamma_factor",
            1.0094,
            "1",
            "The controller is the central one at gamma = gamma_factor x gamma_opt; 1.0094 reproduces the printed controller of eq. (12)",
        )
        .range(1.0, 100.0),
    ],
};

pub const CENTRALIZED_HINF: Fmu = Fmu {
    model_identifier: "CentralizedHinf",
    model_exchange: true,
    description: "Centralized H-infinity (section 3.1.2, eq. 10-12): S/KS mixed sensitivity with Ws = diag(w, w), w = 0.066667 (s+11.45)^3/(s+0.2154)^3, Wu = 1e-11 I, central controller at 1.0094 gamma_opt, which reproduces eq. (12)",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 5e-4 },
    event_indicators: 0,
    parts: &[
        Part::Block(&CENTRALIZED_HINF_DESIGN),
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&MEASURED_OUTPUTS),
        Part::Block(&REFERENCES),
        Part::Block(&NO_FEEDTHROUGH),
        Part::Block(&CLOSED_LOOP_REPORT),
        Part::Block(&HINF_REPORT),
        controller_states(14),
        Part::Block(&OUTPUT_LIMITS),
    ],
};

const DECENTRALIZED_HINF_DESIGN: Block = Block {
    rust_name: "DecentralizedHinfDesign",
    variables: &[
        parameter("p", 1000.0, "rad/s", "Fast filter pole of the decoupler: Dec = G^-1 p^2/(s + p)^2 per channel")
            .range(1.0, 1e7),
        parameter("ws_M", 2.0, "1", "Skogestad weight: high-frequency bound, |S| <= gamma M there").range(POSITIVE, 1e6),
        parameter("ws_A", 1e-4, "1", "Skogestad weight: low-frequency bound, |S(0)| <= gamma A").range(POSITIVE, 1e6),
        parameter("ws_omega_B", 100.0, "rad/s", "Skogestad weight: bandwidth omega_B (|w| crosses 1 near it)")
            .range(1e-3, 1e9),
        integer_parameter("ws_order", 1, "Skogestad weight: order n").range(1.0, 8.0),
        parameter("wu", 1e-11, "1", "Control weight Wu = wu I of eq. (11), (16)").range(1e-15, 1e3),
        parameter(
            "gamma_tolerance",
            1e-6,
            "1",
            "Relative tolerance of the gamma bisection: gamma_opt is achievable, gamma_opt (1 - gamma_tolerance) is not",
        )
        .range(1e-12, 0.1),
        parameter(
            "gamma_factor",
            1.01,
            "1",
            "The SISO controller is the central one at gamma = gamma_factor x gamma_opt (gamma_opt is the weight's bound 1/M here, where the formulas break down)",
        )
        .range(1.0, 100.0),
        parameter(
            "reduction_cutoff",
            1e6,
            "rad/s",
            "SISO controller modes faster than this (|pole|) are residualized (replaced by their static gain); with wu = 1e-11 they are a roll-off pair near 4e8 rad/s",
        )
        .range(1.0, 1e12),
    ],
};

const DECENTRALIZED_HINF_REPORT: Block = Block {
    rust_name: "DecentralizedHinfReport",
    variables: &[
        calculated_integer(
            "siso_order_full",
            "Order of each SISO H-infinity controller as synthesized (before the residualization)",
        ),
        calculated(
            "fastest_discarded_pole",
            "rad/s",
            "Largest |pole| of the residualized SISO controller modes (0 if none)",
        ),
        calculated(
            "crossover",
            "rad/s",
            "Gain crossover of each decoupled loop g k (the MIMO loop broken at either channel is exactly this loop)",
        ),
        calculated("phase_margin", "", "Phase margin of each decoupled loop at its crossover, degrees"),
        calculated(
            "loop_change_at_crossover",
            "1",
            "|L_reduced / L_full - 1| of the decoupled loop at the crossover: the change the residualization causes",
        ),
    ],
};

const DECENTRALIZED_HINF_FORCES: Block = Block {
    rust_name: ACTUATOR_FORCES,
    variables: &actuator_forces(
        Dependencies::Inputs(&OUTPUT_FEEDBACK_INPUTS),
        Dependencies::Inputs(&OUTPUT_FEEDBACK_INPUTS),
    ),
};

pub const DECENTRALIZED_HINF: Fmu = Fmu {
    model_identifier: "DecentralizedHinf",
    model_exchange: true,
    description: "Decentralized H-infinity (section 3.2.4, eq. 15-17): inverse decoupler with fast poles p, one SISO S/KS design per loop (Skogestad weight M = 2, A = 1e-4, omega_B = 100 rad/s, Wu = 1e-11), roll-off poles near 4e8 rad/s residualized; cancels the plant's undamped zero at 47.9 rad/s (the front wheel keeps oscillating)",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 2e-4 },
    event_indicators: 0,
    parts: &[
        Part::Block(&DECENTRALIZED_HINF_DESIGN),
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&MEASURED_OUTPUTS),
        Part::Block(&REFERENCES),
        Part::Block(&DECENTRALIZED_HINF_FORCES),
        Part::Block(&CLOSED_LOOP_REPORT),
        Part::Block(&HINF_REPORT),
        Part::Block(&DECENTRALIZED_HINF_REPORT),
        controller_states(10),
        Part::Block(&OUTPUT_LIMITS),
    ],
};

// --------------------------------------------------------------------------------- baselines

const LQR_DESIGN: Block = Block {
    rust_name: "LqrDesign",
    variables: &[
        parameter(
            "accel_max",
            1.0,
            "m/s2",
            "Bryson bound on the body accelerations a_b and pitch_factor phi'': the comfort target, the one free knob",
        )
        .range(1e-3, 1e3),
        parameter(
            "pitch_factor",
            0.4,
            "m/rad",
            "Weight of the pitch acceleration against the heave acceleration (ISO 2631-1: 0.4 m/rad for pitch on a seat)",
        )
        .range(0.0, 100.0),
        parameter(
            "travel_max",
            0.0535,
            "m",
            "Bryson bound on both suspension deflections (53.5 mm: the smallest bump-stop clearance of docs/VEHICLE.md)",
        )
        .range(1e-4, 10.0),
        parameter(
            "force_max",
            10600.0,
            "N",
            "Bryson bound on each actuator force (10.6 kN: two 5.3 kN corner actuators per axle, docs/VEHICLE.md)",
        )
        .range(1.0, 1e8),
    ],
};

const LQR_GAINS: Block = Block {
    rust_name: "LqrGains",
    variables: &[
        calculated("K1_x_f", "N/m", "LQR gain u = -K x + N r: row u1, state x_f"),
        calculated("K1_v_f", "N.s/m", "LQR gain: row u1, state v_f"),
        calculated("K1_x_r", "N/m", "LQR gain: row u1, state x_r"),
        calculated("K1_v_r", "N.s/m", "LQR gain: row u1, state v_r"),
        calculated("K1_phi", "N/rad", "LQR gain: row u1, state phi"),
        calculated("K1_phi_dot", "N.s/rad", "LQR gain: row u1, state phi_dot"),
        calculated("K1_x_b", "N/m", "LQR gain: row u1, state x_b"),
        calculated("K1_v_b", "N.s/m", "LQR gain: row u1, state v_b"),
        calculated("K2_x_f", "N/m", "LQR gain: row u2, state x_f"),
        calculated("K2_v_f", "N.s/m", "LQR gain: row u2, state v_f"),
        calculated("K2_x_r", "N/m", "LQR gain: row u2, state x_r"),
        calculated("K2_v_r", "N.s/m", "LQR gain: row u2, state v_r"),
        calculated("K2_phi", "N/rad", "LQR gain: row u2, state phi"),
        calculated("K2_phi_dot", "N.s/rad", "LQR gain: row u2, state phi_dot"),
        calculated("K2_x_b", "N/m", "LQR gain: row u2, state x_b"),
        calculated("K2_v_b", "N.s/m", "LQR gain: row u2, state v_b"),
        calculated(
            "lqr_riccati_residual",
            "1",
            "Relative residual of the LQR Riccati equation as solved (refused above 1e-9)",
        ),
    ],
};

/// A force from every input: full-state and body-velocity feedback with the reference feedforward,
/// and the sampled UKF-STC, whose first sample (at the first communication point) reads every input.
const FORCES_FROM_ALL_INPUTS: Block =
    Block { rust_name: ACTUATOR_FORCES, variables: &actuator_forces(Dependencies::AllInputs, Dependencies::AllInputs) };

pub const LQR: Fmu = Fmu {
    model_identifier: "LQR",
    model_exchange: true,
    description: "Baseline LQR: full-state feedback u = -K x + N r minimizing the ride cost of body heave and pitch acceleration (ISO 2631-1 pitch factor), suspension and tyre deflections and force, weighted by Bryson's rule (docs/DESIGNS.md section 8)",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 1e-4 },
    event_indicators: 0,
    parts: &[
        Part::Block(&LQR_DESIGN),
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&MEASURED_STATES),
        Part::Block(&REFERENCES),
        Part::Block(&FORCES_FROM_ALL_INPUTS),
        Part::Block(&LQR_GAINS),
        Part::Block(&REFERENCE_FEEDFORWARD),
        Part::Block(&CLOSED_LOOP_REPORT),
        Part::Block(&OUTPUT_LIMITS),
    ],
};

const SKYHOOK_DESIGN: Block = Block {
    rust_name: "SkyhookDesign",
    variables: &[parameter(
        "zeta_sky",
        std::f64::consts::FRAC_1_SQRT_2,
        "1",
        "Skyhook damping ratio of each axle's share of the body on its ride rate: c = 2 zeta sqrt(RR m); 1/sqrt(2): no resonant peak",
    )
    .range(1e-3, 100.0)],
};

const SKYHOOK_GAINS: Block = Block {
    rust_name: "SkyhookGains",
    variables: &[
        calculated("c_sky_front", "N.s/m", "Front skyhook coefficient: u1 = -c_sky_front (v_b - b1 phi_dot) + N r"),
        calculated("c_sky_rear", "N.s/m", "Rear skyhook coefficient: u2 = -c_sky_rear (v_b + b2 phi_dot) + N r"),
    ],
};

pub const SKYHOOK: Fmu = Fmu {
    model_identifier: "Skyhook",
    model_exchange: true,
    description: "Baseline skyhook (Karnopp 1974), the ideal active form per axle: u1 = -c_f (v_b - b1 phi_dot), u2 = -c_r (v_b + b2 phi_dot), each axle's share of the body damped to zeta_sky on its ride rate (docs/DESIGNS.md section 9)",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 1e-3 },
    event_indicators: 0,
    parts: &[
        Part::Block(&SKYHOOK_DESIGN),
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&BODY_VELOCITIES),
        Part::Block(&REFERENCES),
        Part::Block(&FORCES_FROM_ALL_INPUTS),
        Part::Block(&SKYHOOK_GAINS),
        Part::Block(&REFERENCE_FEEDFORWARD),
        Part::Block(&CLOSED_LOOP_REPORT),
        Part::Block(&OUTPUT_LIMITS),
    ],
};

const UKF_STC_DESIGN: Block = Block {
    rust_name: "UkfStcDesign",
    variables: &[
        parameter(
            "sample_time",
            1e-3,
            "s",
            "Sample period T of the controller (filter and super-twisting); samples at T from the first communication point",
        )
        .range(1e-6, 0.1),
        parameter("lambda_x_b", 10.0, "1/s", "Sliding surface of the heave channel: s = e' + lambda e, e = x_b - x_b_ref")
            .range(1e-3, 1e5),
        parameter("lambda_phi", 10.0, "1/s", "Sliding surface of the pitch channel: s = e' + lambda e, e = phi - phi_ref")
            .range(1e-3, 1e5),
        parameter(
            "L_x_b",
            15.0,
            "m/s3",
            "Bound L on the rate of the heave channel's perturbation: k1 = 1.5 sqrt(L), k2 = 1.1 (3 L + 2 L^2/k1^2)",
        )
        .range(1e-6, 1e9),
        parameter("L_phi", 12.0, "rad/s3", "Bound L on the rate of the pitch channel's perturbation").range(1e-6, 1e9),
        parameter(
            "boundary_layer_x_b",
            0.0,
            "m/s",
            "Boundary layer of the heave channel: sgn(s) -> sat(s/eps); 0: the super-twisting algorithm itself",
        )
        .range(0.0, 1e3),
        parameter("boundary_layer_phi", 0.0, "rad/s", "Boundary layer of the pitch channel (0: none)").range(0.0, 1e3),
        parameter(
            "road_rate_intensity",
            0.8624191920397228,
            "m2/s",
            "Filter model: intensity q of the white road rates under each wheel; 2 pi^2 Gd(n0) n0^2 v of ISO 8608 class H at 60 km/h",
        )
        .range(1e-12, 1e9),
        parameter(
            "sensor_noise_position",
            1e-4,
            "m",
            "Filter model: standard deviation of the measured x_b, suspension_deflection_front and _rear",
        )
        .range(1e-12, 1.0),
        parameter("sensor_noise_pitch", 1e-4, "rad", "Filter model: standard deviation of the measured phi")
            .range(1e-12, 1.0),
    ],
};

const UKF_STC_GAINS: Block = Block {
    rust_name: "SuperTwistingGains",
    variables: &[
        calculated("k1_x_b", "", "Super-twisting gain k1 = 1.5 sqrt(L_x_b) of the heave channel (unit m^0.5/s^1.5)"),
        calculated("k2_x_b", "m/s3", "Super-twisting gain k2 = 1.1 (3 L + 2 L^2/k1^2) of the heave channel"),
        calculated("k1_phi", "", "Super-twisting gain k1 = 1.5 sqrt(L_phi) of the pitch channel (unit rad^0.5/s^1.5)"),
        calculated("k2_phi", "rad/s3", "Super-twisting gain k2 of the pitch channel"),
    ],
};

const UKF_STC_REPORT: Block = Block {
    rust_name: "SlidingModeReport",
    variables: &[
        calculated_integer(
            "controller_order",
            "Number of discrete states of the controller: 10 filter states (8 plant, 2 road) and 2 super-twisting integrators",
        ),
        calculated(
            "sliding_slowest_pole",
            "1/s",
            "Largest real part of the poles of the ideal sliding motion (exact states, s' = -lambda s): -lambda and the plant's zero dynamics",
        ),
        calculated(
            "wheel_hop_pole_real",
            "1/s",
            "Real part of the ideal sliding motion's pole nearest j sqrt(k_tf/m_wf) (a transmission zero of the plant)",
        ),
        calculated("wheel_hop_pole_imag", "rad/s", "Imaginary part of the sliding motion's pole nearest j sqrt(k_tf/m_wf)"),
        calculated("wheel_hop_damping", "1", "Damping ratio -Re/|p| of the sliding motion's pole nearest j sqrt(k_tf/m_wf)"),
    ],
};

pub const UKF_STC: Fmu = Fmu {
    model_identifier: "UKF_STC",
    model_exchange: false,
    description: "Baseline UKF-STC (the comparison of the paper's Table IV): super-twisting sliding-mode control of the decoupled x_b and phi channels on the states an unscented Kalman filter estimates from x_b, phi and the suspension deflections; sampled at sample_time, co-simulation only (docs/DESIGNS.md section 10)",
    default_experiment: Experiment { stop_time: STOP_TIME, step_size: 1e-3 },
    event_indicators: 0,
    parts: &[
        Part::Block(&UKF_STC_DESIGN),
        Part::Block(&PLANT_PARAMETERS),
        Part::Block(&MEASURED_OUTPUTS),
        Part::Block(&SUSPENSION_DEFLECTIONS),
        Part::Block(&REFERENCES),
        Part::Block(&FORCES_FROM_ALL_INPUTS),
        Part::Block(&UKF_STC_GAINS),
        Part::Block(&UKF_STC_REPORT),
    ],
};

/// Every FMU the crate packages: the plant, the controllers, the road.
pub const ALL: &[&Fmu] = &[
    &HALF_CAR,
    &CENTRALIZED_PI,
    &DECENTRALIZED_PI_INVERSE,
    &DECENTRALIZED_PI_STATE_FEEDBACK,
    &DECENTRALIZED_PID,
    &SEQUENTIAL_PID,
    &CENTRALIZED_HINF,
    &DECENTRALIZED_HINF,
    &ROAD,
    &LQR,
    &SKYHOOK,
    &UKF_STC,
];
