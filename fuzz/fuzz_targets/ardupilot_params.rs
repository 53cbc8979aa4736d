//! ArduPilot parameter files (`.parm`, `.params`; `--params`): fls-core's `Params::parse`, the
//! motion limits taken from them, and the defaults-file translation between firmware names.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(params) = fls_core::params::Params::parse(text) {
        let _ = fls_core::params::MotionLimits::from_params(&params);
    }
    let _ = fls_core::params::translate_defaults(text, "fuzz.parm", &|name| name.starts_with('A'));
});
