//! Fuzz target `eval_state`: see `plate_tests::fuzzing::eval_state_bytes`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| plate_tests::fuzzing::eval_state_bytes(data));
