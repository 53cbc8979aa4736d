//! Camera frames as files (`fls localize` and the frame sources): fls-vision's `decode_gray`, the
//! decoding `load_gray` does, seeded with PNG frames (the format is guessed from the bytes).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = fls_vision::source::decode_gray(data, std::path::Path::new("fuzz.png"));
});
