//! Strokes files (`fls plan --strokes`): fls-mopl's `parse_strokes`, then the planner on what it
//! accepts (small shapes only, so that one input stays well under the time limit).
#![no_main]

use libfuzzer_sys::fuzz_target;

/// The most control points planned per input: planning is what the CLI does next with a strokes
/// file, but a spline over thousands of points would make each run slow, not find more.
const MAX_PLANNED_POINTS: usize = 64;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(shape) = fls_mopl::letters::parse_strokes(text, "fuzz", "fuzz.json") else { return };
    if shape.strokes.iter().map(Vec::len).sum::<usize>() <= MAX_PLANNED_POINTS {
        let _ = fls_mopl::plan_shape(&shape, &fls_mopl::PlannerSettings::default());
    }
});
