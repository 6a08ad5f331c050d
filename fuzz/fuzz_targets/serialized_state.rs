//! Fuzz target: serialized FMU states (FMI 2.0 and 3.0, Co-Simulation and Model Exchange)
//! with the checksum fixed up, restored, stepped and serialized again (see `harness`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::serialized_state(data));
