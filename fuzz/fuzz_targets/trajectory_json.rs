//! Trajectory reference JSON (`--trajectory`, `fls metric`, `fls fly`): fls-core's
//! `Trajectory::read_reference_json`. What it accepts must be sampled and written, and what it
//! writes must read back.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(traj) = fls_core::Trajectory::read_reference_json(data, "fuzz.json") else { return };
    let _ = traj.duration_s();
    let _ = traj.setpoints().count();
    let mut out = Vec::new();
    if traj.write_reference_json(&mut out).is_ok() {
        if let Err(e) = fls_core::Trajectory::read_reference_json(out.as_slice(), "written") {
            panic!("a trajectory read from a file was written and does not read back: {e}");
        }
    }
});
