//! Generates everything that derives from the variable table (`src/variables.rs`) with the
//! writer, validator and documentation functions of the `model-description` crate:
//! `OUT_DIR/modelDescription.xml`, `OUT_DIR/index.html` and `OUT_DIR/generated.rs` (the XML,
//! its GUID, the documentation page, the Markdown variable table and one value-reference
//! constant per variable), included by the library as `crate::generated`.

#[path = "src/variables.rs"]
mod variables;

use model_description::{write_build_outputs, DocNotes};
use std::path::PathBuf;

/// The prose of `documentation/index.html`; the variables, units and capabilities come from
/// the table.
const DOC_NOTES: DocNotes = DocNotes {
    overview: &[
        "A hoist (winch) at the top of an inclined mine shaft hauls a car through an elastic \
         hoist rope. The drum (radius drum.radius, inertia drum.inertia with motor and gearbox) \
         is driven by a motor under PI speed control with a torque limit: the rope-speed \
         reference ramps from 0 to hoist.speedSetpoint over hoist.rampTime. The rope has axial \
         stiffness and damping, only pulls, and fails at failureTime (rope or coupling pin): \
         from then on it carries no force and the car runs away.",
        "The car is not part of this FMU: its position and velocity are inputs, and the force \
         of the rope on the car is the output hoistForce. Couple it with TramcarBrake: \
         tramcar.position -> car.position, tramcar.velocity -> car.velocity, hoistForce -> \
         externalForce. The car position at initialization is where the rope starts, at \
         tension rope.initialTension; set the inputs before initialization mode is left.",
        "Within a communication step the car position is extrapolated with the car velocity \
         input (first-order hold). The drum and controller are integrated with the classical \
         fourth-order Runge-Kutta method in fixed sub-steps of at most 0.1 ms, cut at \
         failureTime and at the end of the ramp; the tolerance of the experiment is not \
         used. The outputs at a communication point depend on the inputs of the step before \
         (no direct feedthrough).",
    ],
    conventions: &[
        "One coordinate along the incline, positive downhill, the same as TramcarBrake's. \
         hoistForce is the force on the car, downhill positive: minus the rope tension, so \
         negative while the rope hauls or holds the car.",
        "Rope speed, pay-out, drum speed and motor torque are positive in the pay-out \
         (lowering) sense: hoist.speedSetpoint < 0 hauls the car up, 0 holds it, > 0 lowers \
         it. The motor torque is negative while hauling or holding; motor.power = torque x \
         drum speed is positive while the motor drives the drum.",
        "rope.tension >= 0; rope.stretch is the elastic elongation of the span (<= 0: slack).",
        "failureTime counts from the start of the simulation; at t >= failureTime the rope \
         force is exactly 0.",
    ],
    diagram: Some(
        r"
 Schematic, not to scale.

   drum (radius R, motor torque tau, PI speed control)
   (O)~~~~~~~~~~~~~~~~~~~~~~~ hoist rope, tension T (fails at failureTime) ~~~~~~~~~~~~~[car]
  ------------------------------------------------------------------------------------------> x
   uphill                                         force on the car: hoistForce = -T  downhill
",
    ),
    example_start_values: &[
        ("hoist.speedSetpoint", -1.5),
        ("failureTime", 4.0),
        ("motor.maxTorque", 30000.0),
    ],
    example_outputs: &[
        "hoistForce",
        "drum.ropeSpeed",
        "motor.torque",
        "rope.failed",
    ],
};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/variables.rs");
    println!("cargo:rerun-if-changed=../modelDescription/src");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    write_build_outputs(
        &out,
        "hoist/src/variables.rs",
        &variables::MODEL_INFO,
        variables::VARIABLES,
        &DOC_NOTES,
    );
}
