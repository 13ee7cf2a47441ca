//! Fuzz target `modal_data`: see `plate_tests::fuzzing::modal_data_bytes` (the reader of
//! modal-data files, which must never panic).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| plate_tests::fuzzing::modal_data_bytes(data));
