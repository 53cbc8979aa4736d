//! LED plan files (`--led-plan`): fls-offboard's `led_plan_file::combine`, which parses the file
//! (`parse_led_plan`) and validates the plan as `fls fly` and `fls illuminate` do.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = fls_offboard::led_plan_file::combine(Some(text), "--led-plan fuzz.json", None, None);
});
