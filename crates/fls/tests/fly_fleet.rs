//! `fls fly` driving several vehicles at once (issue 14, "Real drones"): two `fls sim serve`
//! endpoints, each standing on its FLS's parking spot with its own localizer record, flown by one
//! `fls fly` from `fls illuminate --fls 2`'s trajectories. Real time: each flight takes ≈ 40 s.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, text, Kill};

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// `fls illuminate V --fls 2` (in-process simulator, fast) for its two timed trajectories.
fn plan_two(dir: &Path) -> [PathBuf; 2] {
    let out = dir.join("plan");
    let o = Command::new(fls())
        .args(["illuminate", "V", "--fls", "2", "--localization", "truth", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    [1, 2].map(|i| out.join(format!("V/fls-{i}/trajectory.json")))
}

/// The trajectory's start in the letter frame: (north, east) = (y, x).
fn spot(trajectory: &Path) -> String {
    let t: serde_json::Value = serde_json::from_slice(&std::fs::read(trajectory).unwrap()).unwrap();
    let s = t["start_position"].as_array().unwrap();
    format!("{},{}", s[1].as_f64().unwrap(), s[0].as_f64().unwrap())
}

/// `fls sim serve` for FLS `i` on its spot, record and vicon.json in `dir/sim-<i>`.
fn serve(dir: &Path, i: usize, trajectory: &Path, extra: &[&str]) -> (Kill, u16) {
    let own = dir.join(format!("sim-{i}"));
    common::sim_serve(|c| {
        c.args(["--seed", &i.to_string()]).arg("--shm").arg(own.join("shm")).arg("--out").arg(&own);
        c.args(["--takeoff-spot", &spot(trajectory)]).args(extra);
    })
}

fn fly_two(dir: &Path, ports: [u16; 2], trajectories: &[PathBuf; 2], extra: &[&str]) -> Output {
    let mut cmd = Command::new(fls());
    cmd.arg("fly");
    for (i, (port, t)) in ports.iter().zip(trajectories).enumerate() {
        cmd.args(["--connect", &format!("tcp:127.0.0.1:{port}"), "--trajectory"]).arg(t);
        cmd.arg("--position-source").arg(format!("shm:{}", dir.join(format!("sim-{}/shm", i + 1)).display()));
    }
    let child = cmd.args(extra).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let id = child.id();
    let watchdog = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_secs(150));
        let _ = Command::new("kill").arg("-9").arg(id.to_string()).status();
    });
    let out = child.wait_with_output().unwrap();
    drop(watchdog);
    out
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .unwrap()
}

/// The true positions `fls sim serve --out` recorded: (Unix time, [x, y, z]) in the letter frame.
fn vicon(dir: &Path) -> Vec<(f64, [f64; 3])> {
    let file = std::fs::File::open(dir.join("vicon.json")).unwrap();
    let log = fls_core::flight_log::ViconLog::read_json(file, "vicon.json").unwrap();
    log.frames.iter().map(|f| (f.t_s, f.tvec)).collect()
}

#[test]
fn two_sim_serve_endpoints_fly_one_letter_together_and_keep_apart() {
    let dir = tempfile::tempdir().unwrap();
    let trajectories = plan_two(dir.path());
    let (_a, pa) = serve(dir.path(), 1, &trajectories[0], &[]);
    let (_b, pb) = serve(dir.path(), 2, &trajectories[1], &[]);
    let log = dir.path().join("fly");
    let out =
        fly_two(dir.path(), [pa, pb], &trajectories, &["--repeat", "1", "--log", log.to_str().unwrap()]);
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(t.contains("2 FLSs flew 1/1 pass(es) together and landed"), "{t}");
    let s = json(&log.join("summary.json"));
    assert_eq!(s["format"], "fls-fly-fleet");
    assert_eq!(s["landed"], true, "{s}");
    assert!(s["first_failsafe"].is_null(), "{s}");
    // One clock: both first passes start at the same log time (the gate), to a log tick.
    let starts: Vec<f64> = (0..2).map(|i| s["drones"][i]["first_pass_t_s"].as_f64().unwrap()).collect();
    assert!((starts[0] - starts[1]).abs() <= 1.5 / 120.0, "passes started at {starts:?}");
    for i in 1..=2 {
        for f in ["flight.csv", "summary.json", "mavlink.tlog"] {
            assert!(log.join(format!("fls-{i}/{f}")).is_file(), "fls-{i}/{f} missing");
        }
        // Each simulator sent its truth (SIM_STATE) on its own link: each log holds its true path
        // and both Δ_Traj figures are printed.
        let one = json(&log.join(format!("fls-{i}/summary.json")));
        assert_eq!(one["true_positions"], true, "{one}");
        assert!(one["delta_traj_estimate_mm"].as_f64().is_some_and(|v| v > 0.0), "{one}");
        assert!(
            t.contains(&format!("fls fly: FLS {i}: Δ_Traj of the flight controller's position estimate")),
            "{t}"
        );
    }
    assert_eq!(t.matches("of the true path").count(), 2, "{t}");
    // The true positions of both simulators, matched in Unix time: never closer than the rule.
    let (a, b) = (vicon(&dir.path().join("sim-1")), vicon(&dir.path().join("sim-2")));
    assert!(a.len() > 100 && b.len() > 100, "{} and {} vicon samples", a.len(), b.len());
    let mut closest = f64::INFINITY;
    let mut airborne_pairs = 0;
    for (t, p) in &a {
        let k = b.partition_point(|(u, _)| u < t);
        let Some((u, q)) = b.get(k) else { continue };
        if (u - t).abs() > 0.02 || p[2] < -0.5 {
            continue;
        }
        airborne_pairs += 1;
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        closest = closest.min(d);
    }
    assert!(airborne_pairs > 100, "{airborne_pairs} time-matched airborne samples");
    assert!(closest >= 0.25, "the two FLSs came {closest:.3} m apart");
}

#[test]
fn one_fls_failing_safe_lands_both() {
    let dir = tempfile::tempdir().unwrap();
    let trajectories = plan_two(dir.path());
    let (_a, pa) = serve(dir.path(), 1, &trajectories[0], &[]);
    let (_b, pb) = serve(dir.path(), 2, &trajectories[1], &["--localization-blackout", "14:5"]);
    let log = dir.path().join("fly");
    let out =
        fly_two(dir.path(), [pa, pb], &trajectories, &["--repeat", "1", "--log", log.to_str().unwrap()]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(3), "a failsafe that landed every FLS exits 3: {t}");
    assert!(t.contains("FLS 2's localization failsafe") && t.contains("all landed and disarmed"), "{t}");
    let s = json(&log.join("summary.json"));
    assert_eq!(s["first_failsafe"]["fls"], 2, "{s}");
    assert_eq!(s["first_failsafe"]["reason"], "localization", "{s}");
    assert_eq!(s["drones"][0]["failsafe"], "interrupt", "FLS 1 was landed by the fleet: {s}");
    assert_eq!(s["landed"], true, "{s}");
    assert_eq!(s["drones"][0]["passes_completed"], 0, "{s}");
}

#[test]
fn fleet_flags_are_checked_before_connecting() {
    let dir = tempfile::tempdir().unwrap();
    let [a, b] = plan_two(dir.path());
    let run = |args: &[&str]| {
        let o = Command::new(fls()).arg("fly").args(args).output().unwrap();
        (o.status.code(), text(&o))
    };
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let (c1, c2) = ("tcp:127.0.0.1:9", "tcp:127.0.0.1:10");
    let (code, msg) = run(&["--connect", c1, "--connect", c2, "--trajectory", a]);
    assert_eq!(code, Some(2), "{msg}");
    assert!(msg.contains("--connect given 2 times but --trajectory 1 times"), "{msg}");
    let (code, msg) = run(&["--connect", c1, "--connect", c2, "--trajectory", a, "--trajectory", b]);
    assert_eq!(code, Some(2), "{msg}");
    assert!(msg.contains("give one per --connect"), "{msg}");
    let same = ["--position-source", "shm:/tmp/x", "--position-source", "shm:/tmp/x"];
    let (code, msg) =
        run(&[&["--connect", c1, "--connect", c2, "--trajectory", a, "--trajectory", b], &same[..]].concat());
    assert_eq!(code, Some(2), "{msg}");
    assert!(msg.contains("is given for two vehicles"), "{msg}");
    // Both vehicles, these trajectories, no position source, and `extra`.
    let pair = |t1: &str, t2: &str, extra: &[&str]| {
        let base = ["--connect", c1, "--connect", c2, "--trajectory", t1, "--trajectory", t2];
        run(&[&base[..], &["--position-source", "none"], extra].concat())
    };
    // The same trajectory twice: both FLSs in one place at once.
    let (code, msg) = pair(a, a, &[]);
    assert_eq!(code, Some(2), "{msg}");
    assert!(msg.contains("FLS 1 and FLS 2") && msg.contains("closer than the minimum separation"), "{msg}");
    // Two setpoint rates: the FLSs of one plan send their setpoints on one clock.
    let other = dir.path().join("v25.json");
    let o = Command::new(fls()).args(["plan", "V", "--fps", "25", "-o"]).arg(&other).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let other = other.to_str().unwrap();
    let (code, msg) = pair(a, other, &[]);
    assert_eq!(code, Some(2), "{msg}");
    assert!(
        msg.contains(&format!("--trajectory {other}: 25 Hz, but {a} is")) && msg.contains("one clock"),
        "{msg}"
    );
    // A good pair: the dry run names each vehicle's spot and the separation.
    let (code, msg) = pair(a, b, &["--dry-run"]);
    assert_eq!(code, Some(0), "{msg}");
    assert!(
        msg.contains("plan for 2 FLSs") && msg.contains("stands at north -0.60") && msg.contains("closest"),
        "{msg}"
    );
}
