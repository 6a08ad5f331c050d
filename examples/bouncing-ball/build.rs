//! Writes what derives from the variable table (`src/variables.rs`) into OUT_DIR:
//! modelDescription.xml, its GUID, the documentation page and one `vr::` constant per
//! variable (`generated.rs`, included by the library).

#[path = "src/variables.rs"]
mod variables;

use model_description::{write_build_outputs, DocNotes};

const NOTES: DocNotes = DocNotes {
    overview: &[
        "A ball dropped from ball.height0 bounces on the ground, losing speed at each \
                 bounce (coefficient of restitution ball.restitution), until it rests.",
    ],
    conventions: &["Heights and velocities are positive upwards; the ground is at height 0."],
    diagram: None,
    example_start_values: &[("ball.height0", 2.0)],
    example_outputs: &["ball.height", "bounces"],
};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/variables.rs");
    let out = std::path::PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    write_build_outputs(
        &out,
        "src/variables.rs",
        &variables::MODEL_INFO,
        variables::VARIABLES,
        &NOTES,
    );
}
