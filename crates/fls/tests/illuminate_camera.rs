//! `fls illuminate --localization camera`: the simulated FLS localizes itself from rendered frames.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use assert_cmd::Command;
use predicates::prelude::PredicateBooleanExt;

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

/// Flies N once through the camera loop with `--attitude-error DEG`; returns its Δ_Traj and the
/// σ its camera_loop.json records.
fn camera_n(deg: &str) -> (f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    Command::cargo_bin("fls")
        .unwrap()
        .args(["illuminate", "N", "--localization", "camera", "--repeat", "1", "--seed", "1"])
        .args(["--attitude-error", deg, "--quiet", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    let s = json(&dir.path().join("N").join("summary.json"));
    let c = json(&dir.path().join("N").join("camera_loop.json"));
    (s["delta_traj_mm"].as_f64().unwrap(), c["attitude_error_sigma_deg"].as_f64().unwrap())
}

#[test]
fn the_attitude_prior_error_reaches_the_localizer_and_moves_the_letter() {
    // Height × angle: 1.5° at 1.0–1.6 m is 26–42 mm of slow position error, which the flight
    // controller follows; the true attitude leaves the camera's noise only.
    let (exact, exact_sigma) = camera_n("0");
    let (poor, poor_sigma) = camera_n("1.5");
    assert_eq!(exact_sigma, 0.0);
    assert!((poor_sigma - 1.5).abs() < 1e-9, "{poor_sigma}");
    assert!(poor > 2.0 * exact, "N with a 1.5° prior error {poor} mm, with the true attitude {exact} mm");
}

#[test]
fn a_bad_attitude_error_is_bad_input() {
    for bad in ["-0.1", "45", "NaN"] {
        let dir = tempfile::tempdir().unwrap();
        Command::cargo_bin("fls")
            .unwrap()
            .args([
                "illuminate",
                "N",
                "--localization",
                "camera",
                "--attitude-error",
                bad,
                "--quiet",
                "--out",
            ])
            .arg(dir.path())
            .assert()
            .code(2)
            .stderr(predicates::str::contains("--attitude-error"));
        assert!(!dir.path().join("N").exists(), "{bad}: nothing flown");
    }
}

/// Over the shipped 3 × 1 m marker map every FLS of a fleet flies on its own camera (issue 30):
/// E with three FLSs lands, each FLS localized by the camera loop, apart by the separation.
#[test]
fn a_fleet_flies_on_its_own_cameras_over_a_marker_map() {
    let dir = tempfile::tempdir().unwrap();
    let map =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/marker-map-3x1.json");
    let run = |extra: &[&str]| {
        let mut c = Command::cargo_bin("fls").unwrap();
        c.args(["illuminate", "E", "--fls", "3", "--repeat", "1", "--quiet", "-o"])
            .arg(dir.path())
            .args(extra);
        c
    };
    // Without a map the camera loop still refuses a fleet, and says what would do.
    run(&["--localization", "camera"]).assert().code(2).stderr(predicates::str::contains("--map"));
    run(&["--map", map.to_str().unwrap()]).assert().success();
    let s = json(&dir.path().join("E").join("summary.json"));
    assert_eq!(s["landed"], true, "{s}");
    assert_eq!(s["localization"], "camera");
    let drones = s["drones"].as_array().unwrap();
    assert_eq!(drones.len(), 3);
    assert!(drones.iter().all(|d| d["localization"] == "camera"), "{s}");
    assert!(s["min_separation_m"].as_f64().unwrap() >= 0.25, "{s}");
    assert!(s["delta_traj_mm"].as_f64().unwrap() < 15.0, "{s}");
}

/// A single letter over the map; a drawing that leaves every marker's view is refused before it
/// flies, naming the setpoint and the map.
#[test]
fn a_letter_flies_over_the_map_and_a_drawing_off_the_map_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/marker-map-3x1.json");
    let m = map.to_str().unwrap();
    Command::cargo_bin("fls")
        .unwrap()
        .args(["illuminate", "N", "--map", m, "--repeat", "1", "--quiet", "-o"])
        .arg(dir.path().join("n"))
        .assert()
        .success();
    let s = json(&dir.path().join("n").join("N").join("summary.json"));
    assert_eq!(s["localization"], "camera");
    assert!(s["delta_traj_mm"].as_f64().unwrap() < 15.0, "{s}");
    // A map of only its marker at x = -1.2 m: N, drawn at |x| <= 0.2 m from 1 m up, never sees it.
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&map).unwrap()).unwrap();
    v["markers"] = serde_json::json!([v["markers"][0].clone()]);
    let far = dir.path().join("far.json");
    std::fs::write(&far, v.to_string()).unwrap();
    Command::cargo_bin("fls")
        .unwrap()
        .args(["illuminate", "N", "--map", far.to_str().unwrap(), "--quiet", "-o"])
        .arg(dir.path().join("far"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("no marker of the map").and(predicates::str::contains("--map")));
    // A map that is not one is bad input naming the flag.
    Command::cargo_bin("fls")
        .unwrap()
        .args(["illuminate", "N", "--map", "/nonexistent.json", "--quiet", "-o"])
        .arg(dir.path().join("x"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--map"));
}
