//! The Raspberry Pi 5 build (issue 28): the aarch64 `fls` that `scripts/build-pi` cross-compiles,
//! run under user-mode emulation (`qemu-aarch64 -L /usr/aarch64-linux-gnu`, Debian `qemu-user` and
//! `libc6-arm64-cross`; on an aarch64 machine it runs directly), against this x86 build:
//!
//! ```sh
//! scripts/build-pi
//! FLS_PI_BINARY=target/aarch64-unknown-linux-gnu/release/fls \
//!     cargo test -p fls --test pi_build -- --ignored --nocapture
//! ```
//!
//! `scripts/test` does this (installing qemu-user when it is missing) and says plainly whether it
//! ran. Without `FLS_PI_BINARY` these tests are `#[ignore]`d, so cargo counts them as ignored;
//! asked to run without it (`--ignored`) they fail rather than pass.
//!
//! Checked: `--version`; `fls localize` on the fixture frames gives the x86 binary's files,
//! verdicts and poses (positions within [`POSITION_TOL_M`]); `fls fly --dry-run` on a plan made by
//! the x86 binary exits 0 with the x86 binary's plan text; and the drone's features are compiled in
//! (`v4l2`, `spidev`: no "build with `--features …`" answer, and the camera dry run is accepted).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, text};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The largest difference allowed between the two builds' positions, metres (issue 28's limit;
/// they differ only where the two C libraries' `sin`, `atan2`, … round differently in the last bit).
const POSITION_TOL_M: f64 = 1e-6;
/// The same for the camera's roll, pitch and yaw, radians.
const ROTATION_TOL_RAD: f64 = 1e-6;

/// Where Debian's `libc6-arm64-cross` puts the aarch64 C library (qemu's `-L`).
const SYSROOT: &str = "/usr/aarch64-linux-gnu";

/// The aarch64 binary (a relative path is taken from the workspace root, where scripts/build-pi
/// runs), or a panic that says what to set (an opt-in test asked to run must not pass without
/// its binary).
fn pi_binary() -> PathBuf {
    let bin = std::env::var_os("FLS_PI_BINARY").map(PathBuf::from).expect(
        "FLS_PI_BINARY is not set: these tests need the aarch64 build \
         (scripts/build-pi; FLS_PI_BINARY=target/aarch64-unknown-linux-gnu/release/fls); they did not run",
    );
    let bin = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(bin);
    assert!(bin.is_file(), "FLS_PI_BINARY={} is not a file", bin.display());
    bin
}

/// A command running the aarch64 binary: directly on an aarch64 machine, else under qemu.
fn pi() -> Command {
    let bin = pi_binary();
    if cfg!(target_arch = "aarch64") {
        Command::new(bin)
    } else {
        let mut c = Command::new("qemu-aarch64");
        c.arg("-L").arg(SYSROOT).arg(bin);
        c
    }
}

/// Runs a command, naming what was missing if it could not start (qemu-user not installed).
fn run(mut c: Command) -> Output {
    c.output().unwrap_or_else(|e| {
        panic!(
            "could not run {c:?}: {e} (qemu-aarch64 comes with Debian's qemu-user; scripts/test installs it)"
        )
    })
}

fn x86() -> Command {
    Command::new(fls())
}

fn vision_fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fls-vision/tests/fixtures")
}

fn camera_config() -> PathBuf {
    vision_fixtures().join("innomaker_gs_camera_config.json")
}

/// N planned by the x86 binary (the plan the Pi would be given).
fn plan_n(dir: &Path) -> PathBuf {
    let out = dir.join("N.json");
    let o = run({
        let mut c = x86();
        c.args(["plan", "N", "-o"]).arg(&out);
        c
    });
    assert!(o.status.success(), "{}", text(&o));
    out
}

fn fly_dry_run(mut c: Command, trajectory: &Path, extra: &[&str]) -> Output {
    c.args(["fly", "--connect", "tcp:127.0.0.1:5760", "--dry-run", "--trajectory"])
        .arg(trajectory)
        .args(extra);
    run(c)
}

/// `fls localize` over the fixture frames (the 14 dataset frames: valid, saturated, bright, edge,
/// decoy, empty; and the 3 frames where the reference pipeline's AP3P root choice is close),
/// with `method` (and `--timing` over one pass when `timing`); the JSON lines, and stdout.
fn localize(
    mut c: Command,
    dir: &Path,
    name: &str,
    method: &str,
    timing: bool,
) -> (Vec<serde_json::Value>, String) {
    let out = dir.join(format!("{name}.jsonl"));
    c.args(["localize", "--method", method, "--config"])
        .arg(camera_config())
        .arg("-o")
        .arg(&out)
        .arg(vision_fixtures().join("frames"))
        .arg(vision_fixtures().join("root_choice"));
    if timing {
        c.args(["--timing", "--timing-passes", "1"]);
    }
    let o = run(c);
    assert!(o.status.success(), "{name}: {}", text(&o));
    let rows =
        std::fs::read_to_string(&out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    (rows, String::from_utf8_lossy(&o.stdout).into_owned())
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().map(|a| a.iter().map(|x| x.as_f64().unwrap()).collect()).unwrap_or_default()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
#[ignore = "needs the aarch64 build: set FLS_PI_BINARY (scripts/test runs scripts/build-pi, then this)"]
fn the_pi_binary_reports_the_same_version() {
    let pi = run({
        let mut c = pi();
        c.arg("--version");
        c
    });
    assert!(pi.status.success(), "{}", text(&pi));
    let host = run({
        let mut c = x86();
        c.arg("--version");
        c
    });
    assert_eq!(String::from_utf8_lossy(&pi.stdout), String::from_utf8_lossy(&host.stdout));
}

#[test]
#[ignore = "needs the aarch64 build: set FLS_PI_BINARY (scripts/test runs scripts/build-pi, then this)"]
fn the_pi_binary_localizes_the_fixture_frames_as_the_x86_binary_does() {
    let dir = tempfile::tempdir().unwrap();
    for method in ["fls", "reference"] {
        let (host, _) = localize(x86(), dir.path(), &format!("x86-{method}"), method, false);
        // Timed for a sanity figure only: this is emulation, not the Pi 5 (docs/benchmarks.md).
        let (arm, stdout) = localize(pi(), dir.path(), &format!("pi-{method}"), method, true);
        assert_eq!(host.len(), 17, "{method}: the 14 dataset frames and 3 root-choice frames");
        assert_eq!(arm.len(), host.len(), "{method}");
        let (mut valid, mut worst_m, mut worst_rad) = (0, 0.0_f64, 0.0_f64);
        for (h, a) in host.iter().zip(&arm) {
            let file = h["file"].as_str().unwrap();
            assert_eq!(a["file"], h["file"], "{method}");
            for k in ["valid", "status", "yaw_ambiguous"] {
                assert_eq!(a[k], h[k], "{method} {file}: {k}");
            }
            assert_eq!(a["blobs"].as_array().map(Vec::len), h["blobs"].as_array().map(Vec::len), "{file}");
            if h["valid"] == true {
                valid += 1;
                worst_m = worst_m.max(max_abs_diff(&floats(&h["position_m"]), &floats(&a["position_m"])));
                worst_rad = worst_rad
                    .max(max_abs_diff(&floats(&h["rotation_rpy_rad"]), &floats(&a["rotation_rpy_rad"])));
            }
        }
        // fls: 6 of the dataset frames; reference: 9 (localize_cli.rs); each + the 3 root-choice frames.
        assert!(valid >= 9, "{method}: only {valid} valid frames to compare");
        assert!(worst_m <= POSITION_TOL_M, "{method}: positions differ by {worst_m:e} m");
        assert!(worst_rad <= ROTATION_TOL_RAD, "{method}: rotations differ by {worst_rad:e} rad");
        let timing = stdout.lines().find(|l| l.starts_with("median_us=")).unwrap_or("no timing line");
        eprintln!(
            "pi_build: localize --method {method}: {valid} valid of {} frames, max |Δposition| {worst_m:.1e} m, \
             max |Δrotation| {worst_rad:.1e} rad; under qemu (emulation, sanity only): {timing}",
            host.len()
        );
    }
}

#[test]
#[ignore = "needs the aarch64 build: set FLS_PI_BINARY (scripts/test runs scripts/build-pi, then this)"]
fn the_pi_binary_dry_runs_an_x86_plan_with_the_same_plan_text() {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let arm = fly_dry_run(pi(), &traj, &[]);
    assert!(arm.status.success(), "{}", text(&arm));
    let host = fly_dry_run(x86(), &traj, &[]);
    assert!(host.status.success(), "{}", text(&host));
    assert_eq!(String::from_utf8_lossy(&arm.stdout), String::from_utf8_lossy(&host.stdout));
}

#[test]
#[ignore = "needs the aarch64 build: set FLS_PI_BINARY (scripts/test runs scripts/build-pi, then this)"]
fn the_pi_binary_has_the_camera_and_the_spi_led() {
    // A build without the features answers these with "build with `--features v4l2`" (or
    // `spidev`) and exit 2 (camera_cli.rs, led_plan_cli.rs).
    let dir = tempfile::tempdir().unwrap();
    let o = run({
        let mut c = pi();
        c.args(["localize", "--device", "/dev/video-fls-missing-42", "--frames", "1", "--config"])
            .arg(camera_config());
        c
    });
    let t = text(&o);
    assert!(!t.contains("--features"), "built without v4l2: {t}");
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("/dev/video-fls-missing-42"), "{t}");

    let traj = plan_n(dir.path());
    let cam = camera_config();
    let camera = [
        "--position-source",
        "camera",
        "--camera-config",
        cam.to_str().unwrap(),
        "--camera-device",
        "/dev/video-fls-missing-42",
    ];
    let o = fly_dry_run(pi(), &traj, &camera);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("position source    camera"), "{}", text(&o));

    let o = fly_dry_run(pi(), &traj, &["--led", "spi:/dev/spidev-fls-missing:8"]);
    let t = text(&o);
    assert!(!t.contains("--features"), "built without spidev: {t}");
    // With `spidev` the LED is opened before anything else, dry run or not, and the missing device
    // is named.
    assert!(t.contains("/dev/spidev-fls-missing"), "{t}");
}
