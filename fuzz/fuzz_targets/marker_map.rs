//! Marker maps (`--map`, issue 30): fls-vision's `MarkerMap::from_json_str`, and for a map that
//! parses the distinctness check (`check_distinct`, over every pair and relabelling) and a
//! localizer built over it, as `fls localize --map` does.
#![no_main]

use libfuzzer_sys::fuzz_target;

/// The innomaker camera of the fixtures (`fls localize --map` needs a camera config too).
const CAMERA: &str = r#"{"camera_matrix": [[670.11356945, 0, 305.8467491], [0, 669.75752644, 236.02306028], [0, 0, 1]],
    "dist_coeffs": [-0.464781215, 0.318018954, -0.00000758043836, -0.000240260303, -0.138414356],
    "marker_points": [[-0.02, -0.02, 0], [0.02, -0.02, 0], [0.02, 0.02, 0], [-0.02, 0.02, 0]]}"#;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(map) = fls_vision::MarkerMap::from_json_str(text, "fuzz.json") else { return };
    let _ = map.check_distinct(670.0, 2.0, 1.0);
    let Ok(camera) = fls_vision::CameraConfig::from_json_str(CAMERA, "camera") else { return };
    let _ = fls_vision::Localizer::with_map(&camera, &map, fls_vision::LocalizerParams::default());
});
