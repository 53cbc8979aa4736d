//! `fls illuminate --localization camera`: the simulated FLS localizes itself from rendered frames.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use assert_cmd::Command;

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn camera_loop_flies_o_lands_and_localizes_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    Command::cargo_bin("fls")
        .unwrap()
        .args([
            "illuminate",
            "O",
            "--localization",
            "camera",
            "--repeat",
            "1",
            "--seed",
            "2",
            "--quiet",
            "--out",
        ])
        .arg(dir.path())
        .assert()
        .success();
    let s = json(&dir.path().join("O").join("summary.json"));
    assert_eq!(s["localization"], "camera");
    assert_eq!(s["landed"], true);
    assert!(s["failsafe"].is_null(), "{}", s["failsafe"]);
    assert_eq!(json(&dir.path().join("summary.json"))["localization"], "camera");
    // Every 120 Hz frame of the flight was rendered and given to the localizer, and all but the
    // frames just after lift-off and before touchdown (marker not yet in view) were localized.
    let c = json(&dir.path().join("O").join("camera_loop.json"));
    let frames = c["counters"]["frames"].as_f64().unwrap();
    let flight_s = s["flight_s"].as_f64().unwrap();
    assert!(frames >= 120.0 * flight_s - 2.0, "{frames} frames in {flight_s} s");
    let rejected = c["counters"]["rejected_airborne"].as_f64().unwrap();
    let localized = c["counters"]["localized"].as_f64().unwrap();
    assert!(localized / (localized + rejected) > 0.98, "{c}");
    let d = s["delta_traj_mm"].as_f64().unwrap();
    assert!(d > 1.0 && d < 100.0, "Δ_Traj {d} mm");
}

#[test]
fn a_bad_marker_side_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    Command::cargo_bin("fls")
        .unwrap()
        .args(["illuminate", "O", "--localization", "camera", "--marker-side", "0", "--quiet", "--out"])
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(predicates::str::contains("marker_side_m"));
}
