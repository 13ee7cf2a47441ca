//! Fuzz target `derivation`: see `plate_tests::fuzzing::derivation`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| plate_tests::fuzzing::derivation(data));
