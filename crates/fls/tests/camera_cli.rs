//! The camera on the command line: `fls localize --device` and `fls fly --position-source camera`
//! (bad input and builds without the `v4l2` feature; there is no camera on the test machine), and
//! `fls localize`'s file path through the frame-source loop (`--timing` over every frame).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fls() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fls"))
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fls-vision/tests/fixtures")
}

fn camera_config() -> PathBuf {
    fixtures().join("innomaker_gs_camera_config.json")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// A trajectory `fls fly` accepts (N at 0.25 m/s, as the flight tests use).
fn plan_n(dir: &Path) -> PathBuf {
    let out = dir.join("N.json");
    let o = fls()
        .args(["plan", "N", "--fps", "30", "--speed", "0.25", "--accel", "0", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    out
}

fn fly(dir: &Path, extra: &[&str]) -> Output {
    let traj = plan_n(dir);
    fls()
        .args(["fly", "--connect", "tcp:127.0.0.1:9", "--dry-run", "--trajectory"])
        .arg(traj)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn localize_timing_over_files_still_times_every_preloaded_frame() {
    let o = fls()
        .args(["localize", "--timing", "--timing-passes", "1", "--config"])
        .arg(camera_config())
        .arg(fixtures().join("frames"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().filter(|l| l.starts_with('{')).count(), 14, "{out}");
    assert!(out.lines().any(|l| l.starts_with("median_us=") && l.ends_with("frames=14")), "{out}");
}

#[cfg(not(feature = "v4l2"))]
#[test]
fn localize_device_without_the_feature_exits_2_and_says_how_to_build() {
    let o = fls()
        .args(["localize", "--device", "/dev/video0", "--config"])
        .arg(camera_config())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let msg = text(&o);
    assert!(msg.contains("--device") && msg.contains("--features v4l2"), "{msg}");
}

#[cfg(feature = "v4l2")]
#[test]
fn localize_missing_device_exits_2_and_names_the_path() {
    let o = fls()
        .args(["localize", "--device", "/dev/video-fls-missing-42", "--config"])
        .arg(camera_config())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("/dev/video-fls-missing-42"), "{}", text(&o));
}

#[cfg(feature = "v4l2")]
#[test]
fn localize_device_with_a_bad_size_exits_2_and_names_the_size_flags() {
    let o = fls()
        .args(["localize", "--device", "/dev/video-fls-missing-42", "--width", "0", "--config"])
        .arg(camera_config())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--width/--height/--fps: setting `width_px` = 0"), "{}", text(&o));
}

#[test]
fn fly_camera_without_a_camera_config_exits_2_and_names_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let o = fly(dir.path(), &["--position-source", "camera"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--camera-config"), "{}", text(&o));
}

#[test]
fn fly_camera_with_a_bad_config_names_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("cam.json");
    std::fs::write(&bad, r#"{"camera_matrix": [[1,0,0],[0,1,0],[0,0,1]], "dist_coeffs": [0,0,0,0,0]}"#)
        .unwrap();
    let o = fly(dir.path(), &["--position-source", "camera", "--camera-config", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("marker_points"), "{}", text(&o));
}

#[test]
fn fly_camera_config_with_another_source_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let o =
        fly(dir.path(), &["--position-source", "none", "--camera-config", camera_config().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--camera-config is only used with --position-source camera"), "{}", text(&o));
}

#[cfg(not(feature = "v4l2"))]
#[test]
fn fly_camera_without_the_feature_exits_2_and_says_how_to_build() {
    let dir = tempfile::tempdir().unwrap();
    let o = fly(
        dir.path(),
        &["--position-source", "camera", "--camera-config", camera_config().to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--features v4l2"), "{}", text(&o));
}

#[cfg(feature = "v4l2")]
#[test]
fn fly_camera_dry_run_checks_the_config_and_opens_no_camera() {
    // The device is opened only when flying: a dry run on a machine without a camera passes.
    let dir = tempfile::tempdir().unwrap();
    let o = fly(
        dir.path(),
        &[
            "--position-source",
            "camera",
            "--camera-config",
            camera_config().to_str().unwrap(),
            "--camera-device",
            "/dev/video-fls-missing-42",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("position source    camera"), "{}", text(&o));
}

#[cfg(feature = "v4l2")]
#[test]
fn fly_camera_with_a_missing_device_exits_2_naming_the_flag_before_connecting() {
    // Port 9 (discard) has no autopilot: the camera must be refused before any connection attempt.
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let o = fls()
        .args(["fly", "--connect", "tcp:127.0.0.1:9", "--trajectory"])
        .arg(traj)
        .args(["--position-source", "camera", "--camera-config"])
        .arg(camera_config())
        .args(["--camera-device", "/dev/video-fls-test-missing"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("--camera-device") && t.contains("/dev/video-fls-test-missing"), "{t}");
}

#[test]
fn the_example_camera_config_localizes_the_dataset_frames() {
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/camera-config.json");
    let o =
        fls().args(["localize", "--config"]).arg(&example).arg(fixtures().join("frames")).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().filter(|l| l.starts_with('{')).count(), 14);
}
