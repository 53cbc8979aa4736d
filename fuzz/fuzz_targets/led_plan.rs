//! LED plan files (`--led-plan`): fls-offboard's `led_plan_file::combine`, which parses the file
//! (`parse_led_plan`) and validates the plan as `fls fly` and `fls illuminate` do, then
//! `LedPlan::resolve` against the reference N (three lit fragments and the return), as a flight does.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;

fn trajectory() -> &'static fls_core::Trajectory {
    static N: OnceLock<fls_core::Trajectory> = OnceLock::new();
    N.get_or_init(|| {
        let json =
            include_str!("../../crates/fls-offboard/tests/fixtures/N_0.4x0.6m_fps30_speed0.75_accel0.1.json");
        fls_core::Trajectory::read_reference_json(json.as_bytes(), "N").expect("the fixture reads")
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(plan) = fls_offboard::led_plan_file::combine(Some(text), "--led-plan fuzz.json", None, None)
    else {
        return;
    };
    if let Ok(resolved) = plan.resolve(trajectory()) {
        let _ = resolved.lit_styles();
    }
});
