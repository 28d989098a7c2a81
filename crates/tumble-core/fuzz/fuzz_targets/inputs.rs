//! A plan's inputs as JSON (the first byte picks the task): tumble_core::fuzz::inputs must return normally on any bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| tumble_core::fuzz::inputs(data));
