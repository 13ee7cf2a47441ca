//! Fuzz target `spec`: see `plate_tests::fuzzing::spec_bytes`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| plate_tests::fuzzing::spec_bytes(data));
