// The variable table of BouncingBall: the one source of truth for every FMI variable (entry
// `i` has value reference `i`). Compiled by build.rs (modelDescription.xml, GUID, `vr::`
// constants) and into the library (get/set dispatch and range checks).

use model_description::Deps::{All, Of};
use model_description::{Capabilities, LogCategory, ModelInfo, UnitDef, VarDef};

pub const MODEL_INFO: ModelInfo = ModelInfo {
    model_name: "BouncingBall",
    model_identifier: "BouncingBall",
    description: "A bouncing ball: the smallest FMU on the TramcarBrake FMI layer",
    author: "TramcarBrake developers",
    version: env!("CARGO_PKG_VERSION"),
    units: &[
        UnitDef::new("m", 0, 1, 0, 0, 0),
        UnitDef::new("m/s", 0, 1, -1, 0, 0),
        UnitDef::new("m/s2", 0, 1, -2, 0, 0),
        UnitDef::new("1", 0, 0, 0, 0, 0),
    ],
    log_categories: &[
        (
            LogCategory::StatusError,
            "Calls that return the status Error or Fatal",
        ),
        (
            LogCategory::StatusWarning,
            "Calls that return the status Warning or Discard",
        ),
        (
            LogCategory::Events,
            "Each bounce, and the ball coming to rest",
        ),
        (LogCategory::Calls, "Every FMI function call (verbose)"),
    ],
    default_start_time: 0.0,
    default_stop_time: 3.0,
    default_tolerance: 1e-6,
    default_step_size: 0.01,
    capabilities: Capabilities {
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: false,
        max_output_derivative_order: 0,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
    },
    model_exchange: None,
};

pub const VARIABLES: &[VarDef] = &[
    VarDef::real_parameter(
        0,
        "ball.height0",
        "m",
        1.0,
        0.0,
        1000.0,
        "Height the ball is dropped from",
    ),
    VarDef::real_parameter(
        1,
        "ball.restitution",
        "1",
        0.7,
        0.0,
        0.99,
        "Coefficient of restitution: rebound speed / impact speed",
    ),
    VarDef::real_parameter(
        2,
        "gravity",
        "m/s2",
        9.81,
        0.1,
        100.0,
        "Gravitational acceleration",
    ),
    VarDef::real_output(
        3,
        "ball.height",
        "m",
        Of(&[]),
        All,
        "Height of the ball above the ground",
    ),
    VarDef::real_output(
        4,
        "ball.velocity",
        "m/s",
        Of(&[]),
        All,
        "Velocity of the ball, upwards positive",
    ),
    VarDef::real_output(5, "bounces", "1", Of(&[]), All, "Number of bounces so far"),
];
