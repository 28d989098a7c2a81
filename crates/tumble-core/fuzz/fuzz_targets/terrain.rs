//! A terrain file: tumble_core::fuzz::terrain must return normally on any bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| tumble_core::fuzz::terrain(data));
