//! Compiles the packager's C logger (`c/logger.c`): the printf-style `fmi2CallbackLogger`
//! that the packager hands to the FMU when it runs the default scenario.

fn main() {
    println!("cargo:rerun-if-changed=c/logger.c");
    cc::Build::new()
        .file("c/logger.c")
        .compile("fmu_packager_logger");
}
