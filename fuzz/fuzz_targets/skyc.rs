//! Skybrush `.skyc` shows (a zip of JSON and binary trajectories and light programs): fls-render's
//! `read_skyc`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = fls_render::skyc::read_skyc(std::io::Cursor::new(data), "fuzz.skyc");
});
