//! The study's responses CSV (`fls study analyze --csv`): fls-study's `analysis::read_csv`, then
//! the analysis, its text tables and the box plot, as the command does.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(rows) = fls_study::analysis::read_csv(data, "fuzz.csv") else { return };
    let acceptance = fls_study::analysis::Acceptance::paper();
    let report = fls_study::analysis::analyze(&rows, &acceptance);
    let _ = fls_study::report_text::tables(&report);
    let _ = serde_json::to_string(&report);
    let durations = fls_study::analysis::correct_durations_by_sequence(&rows, &acceptance);
    let _ = fls_study::analysis::boxplot_svg(&durations, "fuzz");
});
