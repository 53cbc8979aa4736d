//! The reference animation JSON: fls-core's `Animation::read_json`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = fls_core::trajectory::Animation::read_json(data, "fuzz.animation.json");
});
