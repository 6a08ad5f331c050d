// The variable table of HoistWinch: the one source of truth for every FMI variable.
//
// Compiled twice: by `build.rs` (modelDescription.xml, GUID, value-reference constants,
// documentation) and into the library (get/set dispatch and range checks), so it may only use
// `model_description` items.
//
// Rule: entry `i` has value reference `i` (checked by build.rs). Signs: one coordinate along the
// incline, positive downhill (the same as TramcarBrake's); the drum stands uphill of the car.
// Rope speeds and pay-out are positive when the drum lets rope out (the car goes down),
// negative while it hauls in; drum speed and motor torque are positive in the pay-out sense.

use model_description::Deps::Of;
use model_description::{Capabilities, LogCategory, ModelInfo, UnitDef, VarDef};

pub const MODEL_INFO: ModelInfo = ModelInfo {
    model_name: "HoistWinch",
    model_identifier: "HoistWinch",
    description: "Mine hoist on an inclined shaft: a drum driven by a PI speed-controlled motor with a torque limit hauls a car through an elastic hoist rope that fails at failureTime",
    author: "TramcarBrake developers",
    version: env!("CARGO_PKG_VERSION"),
    units: UNITS,
    log_categories: &[
        (LogCategory::StatusError, "Calls that return the status Error or Fatal"),
        (LogCategory::StatusWarning, "Calls that return the status Warning or Discard"),
        (LogCategory::Events, "Model events: rope failure, rope slack/taut, motor torque limit reached/left"),
        (LogCategory::Calls, "Every FMI function call (verbose)"),
    ],
    default_start_time: 0.0,
    default_stop_time: 10.0,
    // The model integrates with a fixed sub-step (see the documentation); the tolerance is
    // not used.
    default_tolerance: 1e-6,
    default_step_size: 0.001,
    capabilities: Capabilities {
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: false,
        max_output_derivative_order: 0,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
    },
    // Co-Simulation only.
    model_exchange: None,
};

pub const UNITS: &[UnitDef] = &[
    //           name          kg  m   s   K  rad
    UnitDef::new("m", 0, 1, 0, 0, 0),
    UnitDef::new("s", 0, 0, 1, 0, 0),
    UnitDef::new("m/s", 0, 1, -1, 0, 0),
    UnitDef::new("rad/s", 0, 0, -1, 0, 1),
    UnitDef::new("kg.m2", 1, 2, 0, 0, 0),
    UnitDef::new("N", 1, 1, -2, 0, 0),
    UnitDef::new("N/m", 1, 0, -2, 0, 0),
    UnitDef::new("N.s/m", 1, 0, -1, 0, 0),
    UnitDef::new("N.m", 1, 2, -2, 0, 0),
    UnitDef::new("N.m.s/rad", 1, 2, -1, 0, -1),
    UnitDef::new("N.m/rad", 1, 2, -2, 0, -1),
    UnitDef::new("W", 1, 2, -3, 0, 0),
];

/// What the motor torque at t = 0 depends on (holding torque, PI output, torque limit).
const TORQUE_DEPS: &[&str] = &[
    "drum.radius",
    "motor.maxTorque",
    "motor.proportionalGain",
    "hoist.speedSetpoint",
    "hoist.rampTime",
    "rope.initialTension",
    "rope.damping",
    "failureTime",
    "car.velocity",
];

/// What the rope tension at t = 0 depends on: the initial tension plus the damping force of
/// the car's initial velocity, or nothing if the rope has already failed.
const TENSION_DEPS: &[&str] = &[
    "rope.initialTension",
    "rope.damping",
    "failureTime",
    "car.velocity",
];

pub const VARIABLES: &[VarDef] = &[
    // ---- parameters: drum and motor
    VarDef::real_parameter(0, "drum.radius", "m", 1.0, 0.01, 20.0,
        "Radius R of the drum (rope speed at the drum = R * drum speed)")
        .feeds("drum_radius"),
    VarDef::real_parameter(1, "drum.inertia", "kg.m2", 500.0, 1.0e-3, 1.0e8,
        "Moment of inertia J of the drum with the motor rotor and gearbox reduced to the drum shaft")
        .feeds("drum_inertia"),
    VarDef::real_parameter(2, "motor.maxTorque", "N.m", 25000.0, 0.0, 1.0e9,
        "Torque limit of the motor at the drum shaft, the same in both directions")
        .feeds("max_torque"),
    VarDef::real_parameter(3, "motor.proportionalGain", "N.m.s/rad", 20000.0, 1.0e-6, 1.0e10,
        "Proportional gain Kp of the PI speed controller (torque per drum-speed error)")
        .feeds("proportional_gain"),
    VarDef::real_parameter(4, "motor.integralGain", "N.m/rad", 40000.0, 0.0, 1.0e10,
        "Integral gain Ki of the PI speed controller (with back-calculation anti-windup, tracking time Kp/Ki); 0 = P control")
        .feeds("integral_gain"),
    VarDef::real_parameter(5, "hoist.speedSetpoint", "m/s", -1.0, -20.0, 20.0,
        "Rope-speed setpoint at the drum along the incline, downhill positive: negative hauls the car up, 0 holds it, positive lowers it")
        .feeds("speed_setpoint"),
    VarDef::real_parameter(6, "hoist.rampTime", "s", 2.0, 0.0, 1.0e4,
        "The speed reference ramps linearly from 0 at t = 0 to the setpoint at t = rampTime (0: a step)")
        .feeds("ramp_time"),
    // ---- parameters: hoist rope
    VarDef::real_parameter(7, "rope.axialStiffness", "N", 2.0e7, 1.0, 1.0e12,
        "Axial stiffness EA of the hoist rope (span stiffness EA / free length)")
        .feeds("rope_axial_stiffness"),
    VarDef::real_parameter(8, "rope.freeLength", "m", 100.0, 0.1, 1.0e5,
        "Unstretched free length l0 of the hoist rope between drum and car at t = 0")
        .feeds("rope_free_length"),
    VarDef::real_parameter(9, "rope.damping", "N.s/m", 5000.0, 0.0, 1.0e9,
        "Damping coefficient c of the rope span (bounded so that the rope only pulls)")
        .feeds("rope_damping"),
    VarDef::real_parameter(10, "rope.initialTension", "N", 10000.0, 0.0, 1.0e9,
        "Rope tension at t = 0, the drum holding the car at rest; to start TramcarBrake's car at rest choose it between m g (sin a - f cos a) and m g (sin a + f cos a)")
        .feeds("rope_initial_tension"),
    VarDef::real_parameter(11, "failureTime", "s", 6.0, 0.0, 1.0e9,
        "Time after the start of the simulation at which the rope (coupling pin) fails: from then on the rope carries no force")
        .feeds("failure_time"),
    // ---- calculated parameters
    VarDef::calculated_parameter(12, "rope.stiffness", "N/m",
        Of(&["rope.axialStiffness", "rope.freeLength"]),
        "Initial span stiffness k0 = EA / l0 of the hoist rope"),
    VarDef::calculated_parameter(13, "motor.maxRopePull", "N",
        Of(&["drum.radius", "motor.maxTorque"]),
        "Largest rope tension the motor can hold: maxTorque / radius"),
    // ---- inputs
    VarDef::real_input(14, "car.position", "m", 0.0, -1.0e5, 1.0e5,
        "Car position along the incline, downhill positive (connect TramcarBrake tramcar.position); its value at initialization fixes where the rope starts"),
    VarDef::real_input(15, "car.velocity", "m/s", 0.0, -1.0e3, 1.0e3,
        "Car velocity along the incline, downhill positive (connect TramcarBrake tramcar.velocity); the car position is extrapolated with it over a step"),
    // ---- outputs
    VarDef::real_output(16, "hoistForce", "N", Of(&[]), Of(TENSION_DEPS),
        "Force of the hoist rope on the car along the incline, downhill positive: -tension, negative while the rope pulls (connect to TramcarBrake externalForce)"),
    VarDef::real_output(17, "rope.tension", "N", Of(&[]), Of(TENSION_DEPS),
        "Tension of the hoist rope (>= 0; 0 when slack or failed)"),
    VarDef::real_output(18, "rope.peakTension", "N", Of(&[]), Of(TENSION_DEPS),
        "Largest tension of the hoist rope so far"),
    VarDef::real_output(19, "rope.stretch", "m", Of(&[]), Of(&["rope.initialTension", "rope.axialStiffness", "rope.freeLength"]),
        "Elastic stretch of the rope span: free span minus unstretched length (the rope is slack where it is <= 0)"),
    VarDef::real_output(20, "rope.payout", "m", Of(&[]), Of(&[]),
        "Rope paid out from the drum since t = 0 (R * drum angle), negative while hauling in"),
    VarDef::real_output(21, "drum.speed", "rad/s", Of(&[]), Of(&[]),
        "Angular velocity of the drum, positive when paying out"),
    VarDef::real_output(22, "drum.ropeSpeed", "m/s", Of(&[]), Of(&[]),
        "Rope speed at the drum along the incline, downhill positive (R * drum speed; negative while hauling)"),
    VarDef::real_output(23, "hoist.speedReference", "m/s", Of(&[]), Of(&["hoist.speedSetpoint", "hoist.rampTime"]),
        "The ramped rope-speed reference of the speed controller at this time"),
    VarDef::real_output(24, "motor.torque", "N.m", Of(&[]), Of(TORQUE_DEPS),
        "Motor torque at the drum shaft, positive in the pay-out sense (negative while hauling or holding)"),
    VarDef::real_output(25, "motor.power", "W", Of(&[]), Of(&[]),
        "Mechanical power the motor delivers, torque * drum speed (> 0 while hauling)"),
    VarDef::boolean_output(26, "rope.slack", Of(TENSION_DEPS),
        "True while the rope carries no tension: the span is slack (the bounded damping never lets it push) or the rope has failed"),
    VarDef::boolean_output(27, "rope.failed", Of(&["failureTime"]),
        "True from failureTime on: the rope (coupling pin) has failed and carries no force"),
    // the switch of the torque demand at the start against the limit (a switch shows a known
    // only where it flips: tests/dependencies.rs checks this list one-sided)
    VarDef::boolean_output(28, "motor.saturated", Of(TORQUE_DEPS),
        "True while the speed controller asks for more than motor.maxTorque (the torque is limited)"),
];
