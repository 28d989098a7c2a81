//! A task file: tumble_core::fuzz::task must return normally on any bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| tumble_core::fuzz::task(data));
