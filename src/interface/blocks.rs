//! Blocks of variables that several FMUs share, declared once.
//!
//! Ranges are the values the FMUs accept (declared `min`/`max` in the modelDescription, checked by
//! fmi2SetReal and again at initialization): physically meaningful bounds wide enough for any road
//! vehicle, narrow enough that the model stays computable.

use super::spec::{
    boolean_parameter, calculated, calculated_integer, input, integer_parameter, output, parameter, Block,
    Dependencies, Variable,
};
use super::vehicle::ACTUATOR_FORCE_LIMIT;

/// The default b1 and b2 (docs/PLANT.md), named so that the default wheelbase b1 + b2 of the Road
/// FMU comes from the same declaration.
pub const B1: f64 = 1.271;
pub const B2: f64 = 1.71299;

/// The 13 physical parameters of the half car (docs/PLANT.md: they reproduce the paper's printed
/// A of eq. 4 and B*, B-bar of eq. 13). Every controller designs for them, so every controller FMU
/// has the same block with the same defaults.
pub const PLANT_PARAMETERS: Block = Block {
    rust_name: "PlantParameters",
    variables: &[
        parameter("m_b", 1794.01, "kg", "Body (sprung) mass").range(1.0, 1e5),
        parameter("I_pitch", 3443.06, "kg.m2", "Body pitch moment of inertia about the centre of mass").range(1.0, 1e6),
        parameter("b1", B1, "m", "Distance from the centre of mass to the front axle").range(0.01, 10.0),
        parameter("b2", B2, "m", "Distance from the centre of mass to the rear axle").range(0.01, 10.0),
        parameter("k_sf", 28949.6, "N/m", "Front suspension stiffness").range(0.0, 1e7),
        parameter("c_sf", 2497.98, "N.s/m", "Front suspension damping").range(0.0, 1e6),
        parameter("k_sr", 11115.7, "N/m", "Rear suspension stiffness").range(0.0, 1e7),
        parameter("c_sr", 2494.57, "N.s/m", "Rear suspension damping").range(0.0, 1e6),
        parameter("m_wf", 87.145, "kg", "Front unsprung (wheel) mass").range(0.1, 1e4),
        parameter("m_wr", 139.996, "kg", "Rear unsprung (wheel) mass").range(0.1, 1e4),
        parameter("k_tf", 199989.0, "N/m", "Front tyre stiffness").range(0.0, 1e8),
        parameter("k_tr", 199929.0, "N/m", "Rear tyre stiffness").range(0.0, 1e8),
        parameter(
            "c_tr",
            1509.3,
            "N.s/m",
            "Rear wheel damping to ground, on the absolute wheel velocity (needed by the printed A(4,4) = -28.6)",
        )
        .range(0.0, 1e6),
    ],
};

/// The plant outputs an output-feedback controller measures, named like the HalfCar outputs.
pub const MEASURED_OUTPUTS: Block = Block {
    rust_name: "MeasuredOutputs",
    variables: &[
        input("x_b", "m", "Body heave x_b, connect to the HalfCar output x_b (plant output 1)"),
        input("phi", "rad", "Body pitch phi, connect to the HalfCar output phi (plant output 2)"),
    ],
};

/// All eight plant states as measured inputs, in the plant's state order (state feedback).
pub const MEASURED_STATES: Block = Block {
    rust_name: "MeasuredStates",
    variables: &[
        input("x_f", "m", "Front wheel displacement, connect to HalfCar x_f"),
        input("v_f", "m/s", "Front wheel velocity, connect to HalfCar v_f"),
        input("x_r", "m", "Rear wheel displacement, connect to HalfCar x_r"),
        input("v_r", "m/s", "Rear wheel velocity, connect to HalfCar v_r"),
        input("phi", "rad", "Body pitch, connect to HalfCar phi"),
        input("phi_dot", "rad/s", "Body pitch rate, connect to HalfCar phi_dot"),
        input("x_b", "m", "Body heave, connect to HalfCar x_b"),
        input("v_b", "m/s", "Body heave velocity, connect to HalfCar v_b"),
    ],
};

/// The references of the two controlled outputs (default 0: hold the body level).
pub const REFERENCES: Block = Block {
    rust_name: "References",
    variables: &[
        input("x_b_ref", "m", "Reference of the body heave x_b"),
        input("phi_ref", "rad", "Reference of the body pitch phi"),
    ],
};

/// The two actuator forces a controller commands, with the inputs each depends on directly.
#[must_use]
pub const fn actuator_forces(front: Dependencies, rear: Dependencies) -> [Variable; 2] {
    [
        output("u1", "N", "Front actuator force, connect to the HalfCar input u1").depends_on(front),
        output("u2", "N", "Rear actuator force, connect to the HalfCar input u2").depends_on(rear),
    ]
}

/// The rust name of every actuator-force block (they differ only in their dependencies).
pub const ACTUATOR_FORCES: &str = "ActuatorForces";

/// What every controller reports about its closed loop with the linear plant of its parameters.
pub const CLOSED_LOOP_REPORT: Block = Block {
    rust_name: "ClosedLoopReport",
    variables: &[
        calculated_integer("controller_order", "Number of states of the controller as realized in this FMU"),
        calculated(
            "closed_loop_slowest_pole",
            "1/s",
            "Real part of the slowest pole (largest real part) of the continuous-time closed loop of this controller and the linear plant with the parameters above; negative: stable",
        ),
        calculated(
            "wheel_hop_pole_real",
            "1/s",
            "Real part of the closed-loop pole nearest the front wheel-hop frequency j sqrt(k_tf/m_wf) (47.9 rad/s at the defaults: the plant's undamped transmission zero)",
        ),
        calculated("wheel_hop_pole_imag", "rad/s", "Imaginary part of the closed-loop pole nearest j sqrt(k_tf/m_wf)"),
        calculated("wheel_hop_damping", "1", "Damping ratio -Re/|p| of the closed-loop pole nearest j sqrt(k_tf/m_wf)"),
    ],
};

/// What an H-infinity synthesis reports.
pub const HINF_REPORT: Block = Block {
    rust_name: "HinfReport",
    variables: &[
        calculated("gamma_opt", "1", "Smallest achievable gamma found by the bisection (to gamma_tolerance, relative)"),
        calculated("gamma", "1", "The gamma of the central controller in this FMU: gamma_factor x gamma_opt"),
        calculated(
            "closed_loop_norm",
            "1",
            "H-infinity norm of the weighted closed loop [Ws S; Wu K S] of the synthesized controller (at most gamma)",
        ),
        calculated(
            "riccati_residual",
            "1",
            "Largest relative residual of the X and Y Riccati equations of the synthesis (refused above 1e-9)",
        ),
    ],
};

/// The rust name of the two PID-loop report blocks (their descriptions name the pairing).
pub const PID_LOOPS: &str = "PidLoops";

/// The paper's road scenario (section 4): the vehicle speed and the cosine bump of eq. (1), shared by
/// the plant's built-in bump and the Road FMU.
pub const SPEED: Variable = parameter("speed", 60.0 / 3.6, "m/s", "Vehicle speed v (60 km/h)").range(0.1, 100.0);
pub const BUMP_HEIGHT: Variable =
    parameter("bump_height", 0.1, "m", "Bump height H (negative: a pothole)").range(-1.0, 1.0);
pub const BUMP_LENGTH: Variable = parameter("bump_length", 0.5, "m", "Bump length L along the road").range(1e-3, 1e3);
pub const BUMP_TIME: Variable =
    parameter("bump_time", 3.0, "s", "Time at which the front wheel meets the bump").range(0.0, 1e6);

/// The body's absolute velocities, in the plant's state order: what a skyhook damper measures.
pub const BODY_VELOCITIES: Block = Block {
    rust_name: "BodyVelocities",
    variables: &[
        input("phi_dot", "rad/s", "Body pitch rate, connect to HalfCar phi_dot"),
        input("v_b", "m/s", "Body heave velocity, connect to HalfCar v_b"),
    ],
};

/// The suspension deflections a ride-height sensor on each axle measures.
pub const SUSPENSION_DEFLECTIONS: Block = Block {
    rust_name: "SuspensionDeflections",
    variables: &[
        input(
            "suspension_deflection_front",
            "m",
            "Front suspension extension x_b - b1 phi - x_f, connect to HalfCar suspension_deflection_front",
        ),
        input(
            "suspension_deflection_rear",
            "m",
            "Rear suspension extension x_b + b2 phi - x_r, connect to HalfCar suspension_deflection_rear",
        ),
    ],
};

/// The reference feedforward N of a static feedback u = -K z + N r: the static gain from the
/// references to the forces that makes the closed loop's static gain from r to y the identity.
pub const REFERENCE_FEEDFORWARD: Block = Block {
    rust_name: "ReferenceFeedforward",
    variables: &[
        calculated("N_11", "N/m", "Reference feedforward N = -(C (A - B K)^-1 B)^-1: from x_b_ref to u1"),
        calculated("N_12", "N/rad", "Reference feedforward: from phi_ref to u1"),
        calculated("N_21", "N/m", "Reference feedforward: from x_b_ref to u2"),
        calculated("N_22", "N/rad", "Reference feedforward: from phi_ref to u2"),
    ],
};

/// Every controller's output force limit (default: none) and its anti-windup (docs/DESIGNS.md,
/// "Output limits and anti-windup").
pub const OUTPUT_LIMITS: Block = Block {
    rust_name: "OutputLimits",
    variables: &[
        boolean_parameter(
            "limit_output",
            false,
            "true: u1, u2 are clamped to +-u1_max, +-u2_max; false: no limit (the paper's controller)",
        ),
        parameter(
            "u1_max",
            ACTUATOR_FORCE_LIMIT,
            "N",
            "Limit of |u1| with limit_output: by default the HalfCar's force_limit_front (+-5300 N per corner, East et al. 2021, two corners)",
        )
        .range(f64::MIN_POSITIVE, 1e7),
        parameter("u2_max", ACTUATOR_FORCE_LIMIT, "N", "Limit of |u2| with limit_output: by default the HalfCar's force_limit_rear")
            .range(f64::MIN_POSITIVE, 1e7),
        integer_parameter(
            "anti_windup",
            1,
            "With limit_output, on the controller's integrator states (designs without two of them: plain saturation): 0 plain saturation (the states run on as if unlimited), 1 back-calculation with tracking_time, 2 conditional integration (a clamped output's integral part is frozen); 3 the self-conditioned (Hanus) form, on the references (designs whose feedthrough from the references is singular: plain saturation)",
        )
        .range(0.0, 3.0),
        parameter(
            "tracking_time",
            0.1,
            "s",
            "Back-calculation (anti_windup = 1) time constant T_t: while an output is clamped, its integral part is pulled to the limit as e^{-t/T_t}",
        )
        .range(1e-6, 1e3),
    ],
};
