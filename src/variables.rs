// The variable table of TramcarBrake: the one source of truth for every FMI variable.
//
// This file is compiled twice: by `build.rs` (which writes modelDescription.xml, the GUID, the
// value-reference constants and the documentation from it) and into the library (get/set
// dispatch and range checks). It may therefore only use `model_description` items.
//
// Rule: entry `i` has value reference `i` (checked by build.rs). Signs: one coordinate along the
// incline, positive downhill; the intercepting door stands at x = 0.

use model_description::Deps::Of;
use model_description::{Capabilities, LogCategory, ModelInfo, UnitDef, VarDef};

pub const MODEL_INFO: ModelInfo = ModelInfo {
    model_name: "TramcarBrake",
    model_identifier: "TramcarBrake",
    description: "Runaway tramcar on an inclined shaft arrested by an intercepting door, braking ropes and friction-plate energy absorbers",
    author: "TramcarBrake developers",
    version: env!("CARGO_PKG_VERSION"),
    units: UNITS,
    log_categories: &[
        (LogCategory::StatusError, "Calls that return the status Error or Fatal"),
        (LogCategory::StatusWarning, "Calls that return the status Warning or Discard"),
        (LogCategory::Events, "Model events: impact, break-away, re-stick, slack/taut, arrest, rope break and exhaustion"),
        (LogCategory::Calls, "Every FMI function call (verbose)"),
    ],
    default_start_time: 0.0,
    default_stop_time: 10.0,
    default_tolerance: 1e-8,
    default_step_size: 0.01,
    capabilities: Capabilities {
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: true,
        max_output_derivative_order: 2,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
    },
    // Model Exchange: 14 event indicators = physics::EVENT_INDICATORS (a literal, as build.rs
    // includes this file alone; tests/c_abi_model_exchange.rs checks that they agree).
    model_exchange: Some(model_description::ModelExchangeInfo { number_of_event_indicators: 14 }),
};

pub const UNITS: &[UnitDef] = &[
    //           name      kg  m   s   K  rad
    UnitDef::new("kg", 1, 0, 0, 0, 0),
    UnitDef::new("m", 0, 1, 0, 0, 0),
    UnitDef::new("s", 0, 0, 1, 0, 0),
    UnitDef::new("m/s", 0, 1, -1, 0, 0),
    UnitDef::new("m/s2", 0, 1, -2, 0, 0),
    UnitDef::new("rad", 0, 0, 0, 0, 1),
    UnitDef::new("deg", 0, 0, 0, 0, 1).with_factor(0.017453292519943295),
    UnitDef::new("1", 0, 0, 0, 0, 0),
    UnitDef::new("kg.m2", 1, 2, 0, 0, 0),
    UnitDef::new("N", 1, 1, -2, 0, 0),
    UnitDef::new("N/m", 1, 0, -2, 0, 0),
    UnitDef::new("N.s/m", 1, 0, -1, 0, 0),
    UnitDef::new("kg/m", 1, -1, 0, 0, 0),
    UnitDef::new("J", 1, 2, -2, 0, 0),
    UnitDef::new("J/K", 1, 2, -2, -1, 0),
    UnitDef::new("K", 0, 0, 0, 1, 0),
    UnitDef::new("1/K", 0, 0, 0, -1, 0),
    UnitDef::new("W", 1, 2, -3, 0, 0),
    UnitDef::new("K/s", 0, 0, -1, 1, 0),
];

// Dependencies of the continuous-time unknowns on the continuous states and the input
// (`ModelStructure/Outputs` and `Derivatives`), exact for every mode of the model.
const ROPE_DEPS: &[&str] = &[
    "tramcar.velocity",
    "rope.payout",
    "rope.payoutSpeed",
    "rope.stretch",
];
const ACCELERATION_DEPS: &[&str] = &[
    "externalForce",
    "tramcar.velocity",
    "rope.payout",
    "rope.payoutSpeed",
    "absorber.plateTemperature",
    "rope.stretch",
];
const FRICTION_DEPS: &[&str] = &["rope.payoutSpeed", "absorber.plateTemperature"];

const BRAKING_FORCE_DEPS: &[&str] = &[
    "absorber.rollerRadius",
    "absorber.frictionCoefficient",
    "absorber.frictionRadius",
    "absorber.springPreload",
    "absorber.frictionSurfaces",
];

// Dependencies of the initial unknowns (`ModelStructure/InitialUnknowns`) on the parameters
// and the input: what the values at the start time are computed from, exact (checked against
// the physics by tests/dependencies.rs, each known perturbed alone at several starts; issue 21:
// OMSimulator takes an initial unknown without a list to depend on every known, the input too,
// and reported an algebraic loop in HoistRunaway.ssp). With the default startPosition = 0 the
// impact is the first event, at the start: the values are those after it.
/// The car's velocity after the impact at the start (m v0 / (m + m_d)), or v0 before the door.
const START_VELOCITY_DEPS: &[&str] = &[
    "tramcar.mass",
    "tramcar.initialVelocity",
    "tramcar.startPosition",
    "door.mass",
];
/// The rope tension at the start: the preload, and after an impact at the start the damping
/// force of the stretch rate (up to the clamp at twice the elastic force).
const START_ROPE_FORCE_DEPS: &[&str] = &[
    "tramcar.mass",
    "tramcar.initialVelocity",
    "tramcar.startPosition",
    "door.mass",
    "rope.preload",
    "rope.axialStiffness",
    "rope.damping",
];
/// The accelerations at the start: the forces on car and rollers in the mode at the start.
const START_ACCELERATION_DEPS: &[&str] = &[
    "externalForce",
    "tramcar.mass",
    "tramcar.initialVelocity",
    "tramcar.startPosition",
    "shaft.angle",
    "shaft.travelResistance",
    "shaft.gravity",
    "door.mass",
    "absorber.count",
    "absorber.rollerRadius",
    "absorber.rollerInertia",
    "absorber.frictionSurfaces",
    "absorber.frictionCoefficient",
    "absorber.frictionRadius",
    "absorber.springPreload",
    "rope.preload",
    "rope.axialStiffness",
    "rope.freeLength",
    "rope.damping",
    "rope.linearDensity",
];
/// The roller's acceleration at the start (the rope's stiffness does not enter: the tension at
/// the start is the preload, or the clamp at twice it).
const START_PAYOUT_ACCELERATION_DEPS: &[&str] = &[
    "externalForce",
    "tramcar.mass",
    "tramcar.initialVelocity",
    "tramcar.startPosition",
    "shaft.angle",
    "shaft.travelResistance",
    "shaft.gravity",
    "door.mass",
    "absorber.count",
    "absorber.rollerRadius",
    "absorber.rollerInertia",
    "absorber.frictionSurfaces",
    "absorber.frictionCoefficient",
    "absorber.frictionRadius",
    "absorber.springPreload",
    "rope.preload",
    "rope.freeLength",
    "rope.damping",
    "rope.linearDensity",
];
/// The Booleans that say which mode the start is in (rollers slipping, car and rollers held):
/// switches of the forces at the start (START_ACCELERATION_DEPS) against the stiction limits
/// (track resistance, static friction ratio). A switch shows a known only where it flips, so
/// the check is one-sided for these: each must name every known that changed it.
const START_MODE_DEPS: &[&str] = &[
    "externalForce",
    "tramcar.mass",
    "tramcar.initialVelocity",
    "tramcar.startPosition",
    "shaft.angle",
    "shaft.travelResistance",
    "shaft.gravity",
    "door.mass",
    "absorber.count",
    "absorber.rollerRadius",
    "absorber.rollerInertia",
    "absorber.frictionSurfaces",
    "absorber.frictionCoefficient",
    "absorber.staticFrictionRatio",
    "absorber.frictionRadius",
    "absorber.springPreload",
    "rope.preload",
    "rope.axialStiffness",
    "rope.freeLength",
    "rope.damping",
    "rope.linearDensity",
];
/// Whether the rope is broken at the start: the tension at the start against the breaking force.
const START_BROKEN_DEPS: &[&str] = &[
    "tramcar.mass",
    "tramcar.initialVelocity",
    "tramcar.startPosition",
    "door.mass",
    "rope.preload",
    "rope.axialStiffness",
    "rope.damping",
    "rope.breakingForce",
];
/// Whether the rope is slack at the start: its elastic stretch (preload and span stiffness), or
/// broken.
const START_SLACK_DEPS: &[&str] = &[
    "tramcar.mass",
    "tramcar.initialVelocity",
    "tramcar.startPosition",
    "door.mass",
    "rope.preload",
    "rope.axialStiffness",
    "rope.freeLength",
    "rope.damping",
    "rope.breakingForce",
];
/// Whether the rope is exhausted at the start: the mode at the start and the reserve.
const START_EXHAUSTED_DEPS: &[&str] = &[
    "externalForce",
    "tramcar.mass",
    "tramcar.initialVelocity",
    "tramcar.startPosition",
    "shaft.angle",
    "shaft.travelResistance",
    "shaft.gravity",
    "door.mass",
    "absorber.count",
    "absorber.rollerRadius",
    "absorber.rollerInertia",
    "absorber.frictionSurfaces",
    "absorber.frictionCoefficient",
    "absorber.staticFrictionRatio",
    "absorber.frictionRadius",
    "absorber.springPreload",
    "rope.preload",
    "rope.axialStiffness",
    "rope.freeLength",
    "rope.damping",
    "rope.linearDensity",
    "rope.reserve",
];
/// The closed-form braking distance (docs/MODEL.md): every parameter of the car, the door, the
/// absorbers and the rope that enters the energy balance and the rope's elasticity.
const ESTIMATED_BRAKING_DISTANCE_DEPS: &[&str] = &[
    "tramcar.mass",
    "tramcar.initialVelocity",
    "shaft.angle",
    "shaft.travelResistance",
    "shaft.gravity",
    "door.mass",
    "absorber.count",
    "absorber.rollerRadius",
    "absorber.rollerInertia",
    "absorber.frictionSurfaces",
    "absorber.frictionCoefficient",
    "absorber.frictionRadius",
    "absorber.springPreload",
    "rope.preload",
    "rope.axialStiffness",
    "rope.freeLength",
    "rope.linearDensity",
];
/// Track-resistance power at the start: f M g cos(alpha) |v|.
const START_TRACK_POWER_DEPS: &[&str] = &[
    "tramcar.mass",
    "tramcar.initialVelocity",
    "shaft.angle",
    "shaft.travelResistance",
    "shaft.gravity",
    "door.mass",
];
/// External power at the start: externalForce times the velocity at the start.
const START_EXTERNAL_POWER_DEPS: &[&str] = &[
    "externalForce",
    "tramcar.mass",
    "tramcar.initialVelocity",
    "tramcar.startPosition",
    "door.mass",
];
/// Rope-damping power at the start: the damping force times the stretch rate, all ropes.
const START_DAMPING_POWER_DEPS: &[&str] = &[
    "tramcar.mass",
    "tramcar.initialVelocity",
    "tramcar.startPosition",
    "door.mass",
    "absorber.count",
    "rope.preload",
    "rope.axialStiffness",
    "rope.damping",
];

pub const VARIABLES: &[VarDef] = &[
    // ---- parameters: tramcar and shaft
    VarDef::real_parameter(0, "tramcar.mass", "kg", 3000.0, 1.0, 1.0e6,
        "Mass m of the runaway tramcar (car and load)")
        .feeds("mass"),
    VarDef::real_parameter(1, "tramcar.initialVelocity", "m/s", 5.0, 0.0, 50.0,
        "Car velocity v0 at t = 0, downhill positive; with startPosition = 0 the car hits the door at t = 0 with this velocity")
        .feeds("initial_velocity"),
    VarDef::real_parameter(2, "tramcar.startPosition", "m", 0.0, -10000.0, 0.0,
        "Car position at t = 0 along the incline, downhill positive, door at 0: 0 = impact at t = 0; -L = run-up over L metres above the door")
        .feeds("start_position"),
    VarDef::real_parameter(3, "shaft.angle", "deg", 20.0, 0.0, 89.0,
        "Inclination alpha of the shaft against the horizontal")
        .feeds("shaft_angle_deg"),
    VarDef::real_parameter(4, "shaft.travelResistance", "1", 0.015, 0.0, 1.0,
        "Travelling-resistance coefficient f of the car on the track (Coulomb, with stiction at rest)")
        .feeds("travel_resistance"),
    VarDef::real_parameter(5, "shaft.gravity", "m/s2", 9.81, 0.1, 100.0,
        "Gravitational acceleration g")
        .feeds("gravity"),
    VarDef::real_parameter(6, "door.mass", "kg", 200.0, 0.0, 1.0e5,
        "Mass m_d of the intercepting door; it rides with the car after the plastic impact")
        .feeds("door_mass"),
    // ---- parameters: energy absorbers
    VarDef::integer_parameter(7, "absorber.count", 2, 1, 100,
        "Number N of identical energy absorbers, one braking rope each, all loaded alike")
        .feeds("absorber_count"),
    VarDef::real_parameter(8, "absorber.rollerRadius", "m", 0.20, 0.001, 5.0,
        "Radius r of the roller the braking rope is wound on (rope pay-out p = r * roller angle)")
        .feeds("roller_radius"),
    VarDef::real_parameter(9, "absorber.rollerInertia", "kg.m2", 3.0, 1.0e-6, 1.0e5,
        "Moment of inertia J of one roller, including the rope wound on it")
        .feeds("roller_inertia"),
    VarDef::integer_parameter(10, "absorber.frictionSurfaces", 4, 1, 100,
        "Number n of friction surfaces in the plate stack of one absorber")
        .feeds("friction_surfaces"),
    VarDef::real_parameter(11, "absorber.frictionCoefficient", "1", 0.30, 0.0, 2.0,
        "Kinetic friction coefficient mu_k of the friction plates (at ambient temperature)")
        .feeds("friction_coefficient"),
    VarDef::real_parameter(12, "absorber.staticFrictionRatio", "1", 1.2, 1.0, 10.0,
        "Ratio mu_s/mu_k of static to kinetic friction (>= 1); break-away force = ratio * braking force")
        .feeds("static_friction_ratio"),
    VarDef::real_parameter(13, "absorber.frictionRadius", "m", 0.10, 1.0e-4, 5.0,
        "Mean friction radius r_f of the plates")
        .feeds("friction_radius"),
    VarDef::real_parameter(14, "absorber.springPreload", "N", 23700.0, 0.0, 1.0e7,
        "Disc-spring clamp force F_p on the plate stack of one absorber (the absorber's preload)")
        .feeds("spring_preload"),
    VarDef::real_parameter(15, "absorber.heatCapacity", "J/K", 9200.0, 1.0, 1.0e9,
        "Heat capacity C_th of the friction plates of one absorber (adiabatic heating)")
        .feeds("heat_capacity"),
    VarDef::real_parameter(16, "absorber.ambientTemperature", "K", 293.15, 0.0, 2000.0,
        "Plate temperature at t = 0")
        .feeds("ambient_temperature"),
    VarDef::real_parameter(17, "absorber.frictionFade", "1/K", 0.0, 0.0, 1.0,
        "Fade coefficient beta: mu_k(theta) = mu_k * max(0, 1 - beta * (theta - ambient)); 0 = no fade")
        .feeds("friction_fade"),
    // ---- parameters: braking ropes
    VarDef::real_parameter(18, "rope.preload", "N", 1000.0, 0.0, 1.0e7,
        "Pretension T0 of one braking rope at x = p = 0, set by the adjusting nut")
        .feeds("rope_preload"),
    VarDef::real_parameter(19, "rope.axialStiffness", "N", 12.75e6, 1.0, 1.0e12,
        "Axial stiffness EA of one braking rope (span stiffness k = EA / free length)")
        .feeds("rope_axial_stiffness"),
    VarDef::real_parameter(20, "rope.freeLength", "m", 15.0, 0.01, 1.0e4,
        "Initial free span l0 of one braking rope between door and roller")
        .feeds("rope_free_length"),
    VarDef::real_parameter(21, "rope.damping", "N.s/m", 2000.0, 0.0, 1.0e8,
        "Damping coefficient c of one rope span (bounded so that the rope only pulls)")
        .feeds("rope_damping"),
    VarDef::real_parameter(22, "rope.linearDensity", "kg/m", 1.2, 0.0, 1000.0,
        "Linear density rho of the braking rope (free-span mass rho * l)")
        .feeds("rope_linear_density"),
    VarDef::real_parameter(23, "rope.reserve", "m", 20.0, 0.0, 1.0e4,
        "Rope length available on the roller; when the pay-out reaches it the rope end is anchored")
        .feeds("rope_reserve"),
    VarDef::real_parameter(24, "rope.breakingForce", "N", 180000.0, 1.0, 1.0e9,
        "Breaking force of one braking rope; above it the rope breaks for good")
        .feeds("rope_breaking_force"),
    // ---- calculated parameters
    VarDef::calculated_parameter(25, "absorber.brakingForce", "N", Of(BRAKING_FORCE_DEPS),
        "Kinetic braking force F_k = n mu_k F_p r_f / r of one absorber at the rope (at ambient temperature)"),
    VarDef::calculated_parameter(26, "absorber.breakawayForce", "N",
        Of(&["absorber.rollerRadius", "absorber.frictionCoefficient", "absorber.staticFrictionRatio",
             "absorber.frictionRadius", "absorber.springPreload", "absorber.frictionSurfaces"]),
        "Static break-away force F_s = (mu_s/mu_k) F_k of one absorber at the rope"),
    VarDef::calculated_parameter(27, "rope.stiffness", "N/m",
        Of(&["rope.axialStiffness", "rope.freeLength"]),
        "Initial span stiffness k0 = EA / l0 of one braking rope"),
    VarDef::calculated_parameter(28, "gravityDrive", "N",
        Of(&["tramcar.mass", "shaft.angle", "shaft.travelResistance", "shaft.gravity", "door.mass"]),
        "Net downhill drive M g (sin alpha - f cos alpha) on car and door, M = m + m_d"),
    VarDef::calculated_parameter(29, "estimatedBrakingDistance", "m", Of(ESTIMATED_BRAKING_DISTANCE_DEPS),
        "Closed-form braking distance for startPosition = 0 and no external force; +inf when N F_k <= M g s_e (the absorbers cannot stop the car)"),
    // ---- input
    VarDef::real_input(30, "externalForce", "N", 0.0, -1.0e8, 1.0e8,
        "External force on the car along the incline, downhill positive (a hoist rope hauling the car pulls negative)"),
    // ---- outputs
    VarDef::real_output(31, "brakingDistance", "m", Of(&["tramcar.position"]), Of(&[]),
        "Greatest car displacement past the door so far, max(0, x)"),
    VarDef::real_output(32, "ropeForce", "N", Of(ROPE_DEPS), Of(START_ROPE_FORCE_DEPS),
        "Tension T of one braking rope (>= 0; 0 when slack or broken)"),
    VarDef::real_output(33, "peakRopeForce", "N", Of(&[]), Of(START_ROPE_FORCE_DEPS),
        "Largest tension of one braking rope so far"),
    VarDef::real_output(34, "tramcar.position", "m", Of(&["tramcar.position"]), Of(&["tramcar.startPosition"]),
        "Car position x along the incline, downhill positive, door at 0"),
    VarDef::real_output(35, "tramcar.velocity", "m/s", Of(&["tramcar.velocity"]), Of(START_VELOCITY_DEPS),
        "Car velocity v, downhill positive (after the impact: car and door together)")
        .derivative("tramcar.position", Of(&["tramcar.velocity"])),
    VarDef::real_output(36, "tramcar.acceleration", "m/s2", Of(ACCELERATION_DEPS), Of(START_ACCELERATION_DEPS),
        "Car acceleration dv/dt, downhill positive (negative while braking)")
        .derivative("tramcar.velocity", Of(ACCELERATION_DEPS)),
    VarDef::real_output(37, "peakDeceleration", "m/s2", Of(&[]), Of(&[]),
        "Largest deceleration -dv/dt after the impact so far (the impact's velocity jump is not counted)"),
    VarDef::real_output(38, "rope.payout", "m", Of(&["rope.payout"]), Of(&[]),
        "Rope paid out from one roller, p = r * roller angle (the field measure of braking length)"),
    VarDef::real_output(39, "rope.payoutSpeed", "m/s", Of(&["rope.payoutSpeed"]), Of(&[]),
        "Pay-out speed w = dp/dt of one roller (>= 0)")
        .derivative("rope.payout", Of(&["rope.payoutSpeed"])),
    VarDef::real_output(40, "absorber.absorbedEnergy", "J", Of(&["absorber.absorbedEnergy"]), Of(&[]),
        "Friction work of all N absorbers so far (heat in the plates)"),
    VarDef::real_output(41, "absorber.plateTemperature", "K", Of(&["absorber.plateTemperature"]), Of(&["absorber.ambientTemperature"]),
        "Friction-plate temperature of one absorber (adiabatic: ambient + work / heat capacity)"),
    VarDef::discrete_real_output(42, "arrestTime", "s", Of(&[]),
        "Time from the impact to the first stop of the car; 0 until that stop"),
    VarDef::boolean_output(43, "absorber.slipping", Of(START_MODE_DEPS),
        "True while the absorber rollers turn (kinetic friction); false while stuck"),
    VarDef::boolean_output(44, "rope.slack", Of(START_SLACK_DEPS),
        "True while the braking rope carries no tension (elastic stretch <= 0) or is broken"),
    VarDef::boolean_output(45, "arrested", Of(START_MODE_DEPS),
        "True when car and rollers have come to rest and are held (both stuck)"),
    VarDef::boolean_output(46, "rope.exhausted", Of(START_EXHAUSTED_DEPS),
        "True once the rope pay-out has reached rope.reserve (rope end anchored, roller stuck for good)"),
    VarDef::boolean_output(47, "rope.broken", Of(START_BROKEN_DEPS),
        "True once the rope tension has exceeded rope.breakingForce (no tension for the rest of the run)"),
    // ---- further continuous states and the state derivatives (Model Exchange; in
    // Co-Simulation they report the energy account and the rates at the communication point)
    VarDef::real_local(48, "rope.stretch", "m",
        "Elastic stretch delta = x - p + e0 of one braking rope (the rope pulls while > 0)")
        .initial_deps(Of(&["rope.preload", "rope.axialStiffness", "rope.freeLength"])),
    VarDef::real_local(49, "rope.stretchRate", "m/s", "d(rope.stretch)/dt = v - w")
        .derivative("rope.stretch", Of(&["tramcar.velocity", "rope.payoutSpeed"]))
        .initial_deps(Of(START_VELOCITY_DEPS)),
    VarDef::real_local(50, "rope.payoutAcceleration", "m/s2",
        "d(rope.payoutSpeed)/dt: angular acceleration of the roller times its radius")
        .derivative("rope.payoutSpeed", Of(ACCELERATION_DEPS))
        .initial_deps(Of(START_PAYOUT_ACCELERATION_DEPS)),
    VarDef::real_local(51, "absorber.absorbedPower", "W",
        "d(absorber.absorbedEnergy)/dt: friction power of all absorbers")
        .derivative("absorber.absorbedEnergy", Of(FRICTION_DEPS))
        .initial_deps(Of(&[])),
    VarDef::real_local(52, "absorber.heatingRate", "K/s",
        "d(absorber.plateTemperature)/dt")
        .derivative("absorber.plateTemperature", Of(FRICTION_DEPS))
        .initial_deps(Of(&[])),
    VarDef::real_local(53, "energy.trackResistance", "J",
        "Work of the track resistance on car (and door) so far (energy account)")
        .initial_deps(Of(&[])),
    VarDef::real_local(54, "energy.trackResistancePower", "W", "d(energy.trackResistance)/dt")
        .derivative("energy.trackResistance", Of(&["tramcar.velocity"]))
        .initial_deps(Of(START_TRACK_POWER_DEPS)),
    VarDef::real_local(55, "energy.externalWork", "J",
        "Work of externalForce on the car so far (energy account; positive when it drives the car)")
        .initial_deps(Of(&[])),
    VarDef::real_local(56, "energy.externalPower", "W", "d(energy.externalWork)/dt")
        .derivative("energy.externalWork", Of(&["externalForce", "tramcar.velocity"]))
        .initial_deps(Of(START_EXTERNAL_POWER_DEPS)),
    VarDef::real_local(57, "energy.ropeDamping", "J",
        "Energy dissipated by the damping of all braking ropes so far (energy account)")
        .initial_deps(Of(&[])),
    VarDef::real_local(58, "energy.ropeDampingPower", "W", "d(energy.ropeDamping)/dt")
        .derivative("energy.ropeDamping", Of(ROPE_DEPS))
        .initial_deps(Of(START_DAMPING_POWER_DEPS)),
    VarDef::real_local(59, "energy.neglectedTerms", "J",
        "Work of the terms the equations of motion neglect (the rope span's changing length), so far; small")
        .initial_deps(Of(&[])),
    VarDef::real_local(60, "energy.neglectedTermsPower", "W", "d(energy.neglectedTerms)/dt")
        .derivative("energy.neglectedTerms", Of(ROPE_DEPS))
        .initial_deps(Of(&[])),
];
