//! Fuzz target `nastran`: see `plate_tests::fuzzing::nastran` (the f06 import, which must
//! never panic).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| plate_tests::fuzzing::nastran(data));
