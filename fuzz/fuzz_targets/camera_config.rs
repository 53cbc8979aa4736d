//! Camera configs (`--camera-config`, with the marker's points: the marker map of one marker):
//! fls-vision's `CameraConfig::from_json_str`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = fls_vision::camera::CameraConfig::from_json_str(text, "fuzz.json");
});
