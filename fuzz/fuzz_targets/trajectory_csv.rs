//! Trajectory CSV: fls-core's `Trajectory::read_csv`. What it accepts must be written and read back.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(traj) = fls_core::Trajectory::read_csv(data, "fuzz.csv") else { return };
    let _ = traj.duration_s();
    let mut out = Vec::new();
    if traj.write_csv(&mut out).is_ok() {
        if let Err(e) = fls_core::Trajectory::read_csv(out.as_slice(), "written") {
            panic!("a trajectory read from a CSV was written and does not read back: {e}");
        }
    }
});
