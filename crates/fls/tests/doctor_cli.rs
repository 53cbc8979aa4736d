//! `fls doctor` against `fls sim serve` (issue 28): with the drone's own parameters every check
//! passes (exit 0, a table of pass/warn rows); with `EK3_SRC1_POSXY 3` (GPS instead of
//! ExternalNav) it fails and names the parameter and the value it wants; with no localizer
//! writing the record it names the record's lock; bad flags are bad input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, free_port, text, Kill};

use std::path::Path;
use std::process::{Command, Output, Stdio};

fn drone_params() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fls-sim/tests/fixtures/fls_v5.3.params");
    std::fs::read_to_string(p).unwrap()
}

/// `fls doctor` against a fresh `fls sim serve` with `params` (a file's text), its record at `shm`.
fn doctor_against(dir: &Path, params: &str, shm: &Path, source: &str) -> Output {
    let file = dir.join("fc.params");
    std::fs::write(&file, params).unwrap();
    let port = free_port();
    let _sim = Kill(
        Command::new(fls())
            .args(["sim", "serve", "--listen", &format!("tcp:127.0.0.1:{port}"), "--params"])
            .arg(&file)
            .arg("--shm")
            .arg(shm)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    common::wait_listening(port, "sim serve");
    Command::new(fls())
        .args([
            "doctor",
            "--connect",
            &format!("tcp:127.0.0.1:{port}"),
            "--timeout",
            "10",
            "--position-source",
            source,
        ])
        .output()
        .unwrap()
}

#[test]
fn the_drones_parameters_pass_and_a_gps_source_fails_naming_ek3_src1_posxy() {
    let dir = tempfile::tempdir().unwrap();
    let shm = dir.path().join("shm");
    let source = format!("shm:{}", shm.display());
    let good = doctor_against(dir.path(), &drone_params(), &shm, &source);
    let t = text(&good);
    assert!(good.status.success(), "{t}");
    for row in [
        "| EK3_SRC1_POSXY | pass | 6 |",
        "| SERIAL1_BAUD | pass | 115 (115200 baud)",
        "| flight controller | pass |",
        "| battery | pass |",
        ": writer | pass | pid ",
    ] {
        assert!(t.contains(row), "{row:?} in\n{t}");
    }
    assert!(!t.contains("FAIL"), "{t}");

    let broken: String = drone_params()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            if f.len() >= 4 && f[2] == "EK3_SRC1_POSXY" {
                format!("{}\t{}\t{}\t3\t{}\n", f[0], f[1], f[2], f.get(4).unwrap_or(&"9"))
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert_ne!(broken, drone_params());
    let bad = doctor_against(dir.path(), &broken, &shm, &source);
    let t = text(&bad);
    assert_eq!(bad.status.code(), Some(1), "{t}");
    assert!(t.contains("| EK3_SRC1_POSXY | FAIL | 3, want 6 (ExternalNav) |"), "{t}");
    assert!(t.contains("not ready to fly: 1 failed: EK3_SRC1_POSXY"), "{t}");
}

#[test]
fn a_record_nobody_writes_fails_and_bad_flags_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    // The simulator writes no record (`--shm none`), so nobody holds this one.
    let stale = dir.path().join("stale");
    std::fs::write(&stale, [0u8; 40]).unwrap();
    let o =
        doctor_against(dir.path(), &drone_params(), Path::new("none"), &format!("shm:{}", stale.display()));
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(t.contains("stale.lock") && t.contains("unchanged for 0.3 s"), "{t}");
    for (args, needle) in [
        (vec!["doctor", "--connect", "tcp:127.0.0.1"], "--connect"),
        (vec!["doctor", "--connect", "serial:/dev/x:fast"], "baud"),
        (vec!["doctor", "--connect", "tcp:127.0.0.1:5760", "--timeout", "0"], "--timeout"),
        (vec!["doctor", "--connect", "tcp:127.0.0.1:5760", "--position-source", "usb"], "usb"),
    ] {
        let o = Command::new(fls()).args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(needle), "{args:?}: {}", text(&o));
    }
}
