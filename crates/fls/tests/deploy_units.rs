//! The systemd units of `deploy/systemd` (docs/real-fls.md, "Starting on boot") are valid for
//! systemd (`systemd-analyze verify`, with the binary under test in place of /usr/local/bin/fls),
//! and the flight waits for the localizer and for `fls doctor`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::process::Command;

#[test]
fn the_units_verify_and_the_flight_starts_after_the_localizer_and_the_doctor() {
    let units = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/systemd");
    let dir = tempfile::tempdir().unwrap();
    let bin = common::fls();
    let mut paths = Vec::new();
    for name in ["fls-localizer.service", "fls-flight.service"] {
        let text = std::fs::read_to_string(units.join(name)).unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, text.replace("/usr/local/bin/fls", bin.to_str().unwrap())).unwrap();
        paths.push(path);
    }
    let o = Command::new("systemd-analyze")
        .arg("verify")
        .args(&paths)
        .output()
        .expect("systemd-analyze (Debian systemd) is on the machine");
    let said = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{said}");
    assert!(!said.contains(".service:"), "no complaint about either unit: {said}");
    let flight = std::fs::read_to_string(units.join("fls-flight.service")).unwrap();
    for want in [
        "Requires=fls-localizer.service",
        "After=fls-localizer.service",
        "ExecStartPre=/usr/local/bin/fls doctor",
    ] {
        assert!(flight.contains(want), "{want}");
    }
    let env = std::fs::read_to_string(units.join("flight.env")).unwrap();
    assert!(env.contains("FLS_CONNECT=serial:/dev/ttyAMA0:115200"), "{env}");
}
