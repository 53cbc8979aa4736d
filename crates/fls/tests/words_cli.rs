//! Texts as one drawing through `fls illuminate`: flown and summarised as one drawing, a drawing one
//! battery cannot fly refused before any flight with what would fit, and `--fls auto` flying it.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failed unwrap is a failed test

use assert_cmd::Command;

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

#[test]
fn a_text_flies_as_one_drawing_with_its_text_in_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    fls()
        .args(["illuminate", "--text", "Go 9", "--localization", "truth", "--repeat", "1", "--quiet", "-o"])
        .arg(dir.path())
        .assert()
        .success();
    // One folder, named safely (the space is `_`), with the text as given.
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("Go_9/summary.json")).unwrap()).unwrap();
    assert_eq!(s["text"], "Go 9");
    assert_eq!(s["landed"], true);
    let delta = s["delta_traj_mm"].as_f64().unwrap();
    assert!(delta < 15.0, "{delta} mm");
}

#[test]
fn a_text_too_long_for_one_battery_is_refused_and_auto_shares_it() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["illuminate", "--text", "ABCDEFGH", "--height", "0.2", "--width", "0.1333", "--repeat", "3"];
    let one = dir.path().join("one");
    let out = fls().args(args).args(["--localization", "truth", "--quiet", "-o"]).arg(&one).assert().code(2);
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(stderr.contains("battery") && stderr.contains("--fls"), "{stderr}");
    assert!(!one.join("ABCDEFGH/flight.csv").exists(), "flew before refusing");
    let auto = dir.path().join("auto");
    fls()
        .args(args)
        .args(["--localization", "truth", "--fls", "auto", "--quiet", "-o"])
        .arg(&auto)
        .assert()
        .success();
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(auto.join("ABCDEFGH/summary.json")).unwrap()).unwrap();
    assert!(s["fls"].as_u64().unwrap() >= 2, "{}", s["fls"]);
    assert_eq!(s["landed"], true);
    assert!(s["failsafe"].is_null(), "{}", s["failsafe"]);
}

#[test]
fn a_text_wider_than_the_markers_view_is_refused_on_the_camera() {
    let out = fls().args(["illuminate", "--text", "HELLO", "--repeat", "1", "--quiet"]).assert().code(2);
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        stderr.contains("out of the camera's view") && stderr.contains("--localization truth"),
        "{stderr}"
    );
}
