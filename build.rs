//! Generates everything that derives from the variable table (`src/variables.rs`):
//! `OUT_DIR/modelDescription.xml` and `OUT_DIR/generated.rs` (the XML, its GUID, the
//! documentation page, the variable table of docs/variables.md and one value-reference
//! constant per variable), included by the library as `crate::generated`.

#[path = "src/variables.rs"]
mod variables;

use model_description::{write_build_outputs, DocNotes};
use std::path::PathBuf;

/// The prose of `documentation/index.html`; the variables, units and capabilities come from
/// the table.
const DOC_NOTES: DocNotes = DocNotes {
    overview: &[
        "A runaway tramcar on an inclined mine shaft hits an intercepting door. The door is \
         held by braking ropes, one per energy absorber; each rope is wound on a roller that a \
         stack of friction plates, clamped by disc springs, brakes. The FMU computes the arrest: \
         the plastic impact of car and door, the elastic rope (it only pulls; it can go slack, \
         run out of reserve or break), the stick/slip friction of the absorbers and the track \
         resistance, until car and rollers come to rest.",
        "Two degrees of freedom during braking: the car position x and the rope pay-out p from \
         one roller (all N absorbers are loaded alike). Before the impact (startPosition < 0) \
         the car runs alone down the incline. The model is integrated with an event-locating \
         Runge-Kutta (Dormand-Prince 8(5,3)) scheme inside each communication step, so the \
         results do not depend on how the master cuts the run into steps.",
        "The headline results are brakingDistance (the greatest displacement past the door), \
         peakRopeForce (per rope), arrestTime (impact to first stop), peakDeceleration and \
         absorber.absorbedEnergy; the Booleans say whether the car was arrested and whether a \
         rope broke or ran out. estimatedBrakingDistance is a closed-form estimate of the \
         braking distance, available right after initialization.",
    ],
    conventions: &[
        "One coordinate along the incline, positive downhill. Positions, velocities, \
         accelerations and forces on the car (externalForce) are positive in the downhill \
         direction; a hoist rope hauling the car pulls negative.",
        "The intercepting door stands at x = 0. tramcar.startPosition = 0 means the car hits \
         the door at t = 0 with tramcar.initialVelocity; a negative start position is a run-up \
         of that many metres above the door.",
        "The rope pay-out p (rope.payout) is measured from one roller, p = roller radius x \
         roller angle, and only grows (a rope cannot push the roller back).",
        "Rope forces are tensions of one rope (>= 0); peakDeceleration is the largest -dv/dt \
         after the impact (a positive number while braking). absorbedEnergy counts all N \
         absorbers.",
        "shaft.angle is in degrees (unit deg, 1 deg = pi/180 rad); everything else is SI.",
    ],
    diagram: Some(
        r"
 Schematic, not to scale; one of the N absorber/rope pairs is drawn.

   energy absorber: roller (O) braked by a friction-plate stack [|||]
   [|||](O)~~~~~~~~~~~~~~~~~~~ braking rope, free span l = l0 + p ~~~~~~~~~~~~~~~~+
                                                                                 |
   uphill                     tramcar, velocity v                              door    downhill
  ----------------------------[=========]--> ----------------------------------||------------> x
                                                                             x = 0
   shaft inclined at shaft.angle to the horizontal; gravity drives the car downhill (x grows)
",
    ),
    example_start_values: &[
        ("tramcar.mass", 4000.0),
        ("tramcar.initialVelocity", 6.0),
        ("absorber.springPreload", 25000.0),
        ("absorber.frictionCoefficient", 0.28),
        ("rope.preload", 1500.0),
    ],
    example_outputs: &["brakingDistance", "peakRopeForce", "arrestTime", "arrested"],
};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/variables.rs");
    println!("cargo:rerun-if-changed=modelDescription/src");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    write_build_outputs(
        &out,
        "src/variables.rs",
        &variables::MODEL_INFO,
        variables::VARIABLES,
        &DOC_NOTES,
    );
}
