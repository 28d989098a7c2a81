//! A figure file: tumble_core::fuzz::figure must return normally on any bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| tumble_core::fuzz::figure(data));
