//! Fuzz target: programs of FMI calls over two instances, every exported function, hostile
//! counts, pointers and values (see `harness`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::call_program(data));
