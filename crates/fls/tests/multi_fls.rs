//! Several FLSs per letter (issue 14) through the binary and the fleet runner: one clock, the
//! separation kept in the true positions, every lit setpoint of the letter drawn, `--fls 1` the
//! single-FLS run byte for byte, determinism, refusals with exit 2, and a failsafe of one FLS
//! landing all.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::path::Path;

use assert_cmd::Command;
use fls_core::flight_log::{read_flight_csv, FlightRow};
use fls_core::Trajectory;
use fls_mopl::fleet::{plan_fleet, FleetOptions};
use fls_mopl::{letters, PathOptions, PlannerSettings, Profile};
use fls_offboard::{fly_fleet, Failsafe, MissionConfig};
use fls_sim::{SimConfig, SimVehicle};

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

fn rows(path: &Path) -> Vec<FlightRow> {
    read_flight_csv(std::fs::File::open(path).unwrap(), &path.display().to_string()).unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn three_flss_draw_e_on_one_clock_apart_and_completely() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("k3");
    fls()
        .args(["illuminate", "E", "--fls", "3", "--localization", "truth", "--quiet", "--out"])
        .arg(&out)
        .assert()
        .success();
    let e = out.join("E");
    let s = json(&e.join("summary.json"));
    assert_eq!(s["fls"], 3);
    assert_eq!(s["landed"], true);
    assert!(s["failsafe"].is_null());
    assert_eq!(s["drones"].as_array().unwrap().len(), 3);
    assert!(e.join("long_exposure.png").is_file());
    let logs: Vec<Vec<FlightRow>> = (1..=3).map(|i| rows(&e.join(format!("fls-{i}/flight.csv")))).collect();
    for i in 1..=3 {
        Trajectory::read_file(&e.join(format!("fls-{i}/trajectory.json"))).unwrap();
    }
    // One clock: rows at the same times (to the millisecond) in every log.
    let by_t: Vec<HashMap<i64, &FlightRow>> =
        logs.iter().map(|l| l.iter().map(|r| ((r.t_s * 1000.0).round() as i64, r)).collect()).collect();
    let common: Vec<i64> =
        by_t[0].keys().copied().filter(|t| by_t[1].contains_key(t) && by_t[2].contains_key(t)).collect();
    assert!(
        common.len() as f64 >= 0.9 * logs.iter().map(Vec::len).min().unwrap() as f64,
        "{} shared rows",
        common.len()
    );
    // The separation, from the true positions.
    let mut closest = f64::INFINITY;
    for t in &common {
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            let (p, q) = (by_t[a][t], by_t[b][t]);
            let d = ((p.x_m - q.x_m).powi(2) + (p.y_m - q.y_m).powi(2) + (p.z_m - q.z_m).powi(2)).sqrt();
            closest = closest.min(d);
        }
    }
    assert!(closest >= 0.25, "closest {closest:.3} m");
    assert!(
        (s["min_separation_m"].as_f64().unwrap() - closest).abs() < 1e-9,
        "summary says {}",
        s["min_separation_m"]
    );
    // Coverage: every lit setpoint of the single-FLS letter has a lit sample of some FLS within 40 mm.
    let letter = Trajectory::read_file(&e.join("trajectory.json")).unwrap();
    let lit: Vec<[f64; 3]> =
        logs.iter().flatten().filter(|r| r.led != 0).map(|r| [r.x_m, r.y_m, r.z_m]).collect();
    let targets: Vec<[f64; 3]> = letter
        .fragments
        .iter()
        .filter(|f| f.state == fls_core::SegmentState::Lit)
        .flat_map(|f| f.positions.iter().map(|p| [p.x, p.y, p.z]))
        .collect();
    let covered = targets
        .iter()
        .filter(|t| {
            lit.iter().any(|l| {
                (l[0] - t[0]).powi(2) + (l[1] - t[1]).powi(2) + (l[2] - t[2]).powi(2) <= 0.04f64.powi(2)
            })
        })
        .count();
    assert!(covered as f64 >= 0.98 * targets.len() as f64, "{covered}/{} covered", targets.len());
    // The letter folder reads as one picture of all three FLSs' light.
    let res = fls().arg("legibility").arg("--flight").arg(&e).arg("--json").output().unwrap();
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    let res: serde_json::Value = serde_json::from_slice(&res.stdout).unwrap();
    assert_eq!(res.as_array().unwrap().len(), 1, "{res}");
    assert_eq!(res[0]["intended"], "E");
    assert_eq!(res[0]["candidates"][0]["char"], "E", "{res}");
    assert_eq!(s["legibility"]["read"], "E");
    // Faster than one FLS.
    let one = dir.path().join("k1");
    fls()
        .args(["illuminate", "E", "--localization", "truth", "--quiet", "--out"])
        .arg(&one)
        .assert()
        .success();
    let single = json(&one.join("E/summary.json"));
    let (k3, k1) = (s["illumination_s"].as_f64().unwrap(), single["illumination_s"].as_f64().unwrap());
    assert!(k3 < 0.7 * k1, "{k3} s with 3 FLSs vs {k1} s alone");
}

#[test]
fn fls_1_is_the_single_run_and_fleets_repeat_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        fls()
            .args(["illuminate", "N", "--localization", "truth", "--repeat", "1", "--quiet", "--out"])
            .arg(&out)
            .args(extra)
            .assert()
            .success();
        out.join("N")
    };
    let (plain, one) = (run("plain", &[]), run("one", &["--fls", "1"]));
    for f in ["summary.json", "flight.csv", "trajectory.json", "long_exposure.png"] {
        assert_eq!(std::fs::read(plain.join(f)).unwrap(), std::fs::read(one.join(f)).unwrap(), "{f} differs");
    }
    let (a, b) = (run("a", &["--fls", "2"]), run("b", &["--fls", "2"]));
    for f in ["summary.json", "fls-1/flight.csv", "fls-2/flight.csv"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs between runs"
        );
    }
}

#[test]
fn impossible_requests_exit_2_naming_the_setting() {
    for (args, needle) in [
        (vec!["--fls", "5"], "--fls"),
        (vec!["--fls", "0"], "--fls"),
        (vec!["--fls", "4", "--min-separation", "1.4"], "--min-separation"),
        (vec!["--fls", "2", "--attribute"], "--attribute"),
        (vec!["--fls", "2", "--downwash-depth", "-1"], "--downwash-depth"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = fls()
            .args(["illuminate", "I", "--localization", "truth", "--quiet", "--out"])
            .arg(dir.path())
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!dir.path().join("I").join("summary.json").exists(), "{args:?} wrote a summary");
    }
}

#[test]
fn several_flss_fly_truth_localization_and_refuse_the_one_marker_camera_loop() {
    let dir = tempfile::tempdir().unwrap();
    let out = fls()
        .args(["illuminate", "I", "--fls", "2", "--localization", "camera", "--quiet", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--localization camera") && err.contains("--localization truth"), "{err}");
    fls()
        .args(["illuminate", "I", "--fls", "2", "--repeat", "1", "--quiet", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    assert_eq!(json(&dir.path().join("I/summary.json"))["localization"], "truth");
}

#[test]
fn a_failsafe_of_one_fls_lands_them_all() {
    let settings = PlannerSettings { profile: Profile::Reference, ..PlannerSettings::default() };
    let fleet = plan_fleet(
        &letters::builtin('H').unwrap(),
        &settings,
        &PathOptions::default(),
        &FleetOptions { drones: 2, ..FleetOptions::default() },
    )
    .unwrap();
    let trajectories: Vec<Trajectory> = fleet.drones.iter().map(|d| d.trajectory.clone()).collect();
    let mission = MissionConfig {
        repeat: 2,
        start_at_s: Some(12.5),
        last_pass_return: true,
        ..MissionConfig::default()
    };
    // FLS 2 loses its position estimates 16 s in; FLS 1 never would.
    let report = fly_fleet(
        &trajectories,
        &mission,
        |i| -> Result<SimVehicle, fls_offboard::OffboardError> {
            let spot = fleet.drones[i].spot;
            let sim = SimConfig {
                seed: 1 + i as u64,
                takeoff_spot_ne_m: [spot.y, spot.x],
                blackout: (i == 1).then_some((16.0, 3.0)),
                ..SimConfig::default()
            };
            Ok(SimVehicle::new(sim).unwrap())
        },
        |_, _| {},
    )
    .unwrap();
    let (culprit, at_s, why) = report.first_failsafe.unwrap();
    assert_eq!((culprit, why), (1, Failsafe::Localization));
    assert!(at_s > 16.0 && at_s < 18.5, "fired at {at_s}");
    let other = &report.reports[0];
    assert_eq!(other.failsafe, Some(Failsafe::Interrupt));
    assert!(other.landed && report.reports[1].landed);
    // FLS 1 started landing when FLS 2's failsafe fired, not at the end of its passes.
    let land = other.rows.iter().find(|r| r.phase == fls_core::flight_log::Phase::Land).unwrap();
    assert!((land.t_s - at_s).abs() < 0.05, "FLS 1 lands at {} s, the failsafe fired at {at_s} s", land.t_s);
}

#[test]
fn a_fleet_exports_as_one_skybrush_show_on_whole_milliseconds() {
    let dir = tempfile::tempdir().unwrap();
    fls()
        .args([
            "illuminate",
            "E",
            "--fls",
            "3",
            "--localization",
            "truth",
            "--repeat",
            "1",
            "--quiet",
            "--out",
        ])
        .arg(dir.path())
        .assert()
        .success();
    let e = dir.path().join("E");
    let show_path = dir.path().join("e3.skyc");
    let mut cmd = fls();
    cmd.args(["export", "skyc", "-o"]).arg(&show_path).args(["--repeat", "1", "--title", "E"]);
    for i in 1..=3 {
        cmd.arg("--trajectory").arg(e.join(format!("fls-{i}/trajectory.json")));
    }
    cmd.assert().success();
    let show = fls_render::skyc::read_skyc(std::fs::File::open(&show_path).unwrap(), "e3.skyc").unwrap();
    assert_eq!(show.drones.len(), 3);
    let pass1 = show.cues.iter().find(|(_, n)| n == "pass 1").unwrap().0;
    for (i, d) in show.drones.iter().enumerate() {
        // Every keyframe on a whole millisecond, so durations stored in whole milliseconds (as
        // Skybrush's upload encoder stores them, rounding down) lose nothing.
        let ms: Vec<i64> = d.points.iter().map(|(t, _)| (t * 1000.0).round() as i64).collect();
        assert!(
            d.points.iter().zip(&ms).all(|((t, _), m)| (t * 1000.0 - *m as f64).abs() < 1e-6),
            "{}",
            d.name
        );
        let floored: i64 =
            d.points.windows(2).map(|w| ((w[1].0 - w[0].0) * 1000.0 + 1e-6).floor() as i64).sum();
        assert_eq!(floored, ms[ms.len() - 1] - ms[0], "{}", d.name);
        // Every drone's first pass starts together, from its own spot.
        let t = Trajectory::read_file(&e.join(format!("fls-{}/trajectory.json", i + 1))).unwrap();
        let at = d.points.iter().find(|(tt, _)| (tt - pass1).abs() < 1e-9).unwrap().1;
        let want = [t.start_position.x, t.start_position.y, t.start_position.z + 1.0];
        assert!(at.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-9), "{}: {at:?} vs {want:?}", d.name);
    }
    let homes: Vec<[f64; 3]> = show.drones.iter().map(|d| d.home).collect();
    assert!(homes.windows(2).all(|w| (w[0][0] - w[1][0]).abs() > 0.25), "{homes:?}");
    // For Crazyflies: fewer keyframes, each drone within its 4 KiB.
    let cf_path = dir.path().join("e3cf.skyc");
    let mut cmd = fls();
    cmd.args(["export", "skyc", "--crazyflie", "--repeat", "1", "-o"]).arg(&cf_path);
    for i in 1..=3 {
        cmd.arg("--trajectory").arg(e.join(format!("fls-{i}/trajectory.json")));
    }
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let cf = fls_render::skyc::read_skyc(std::fs::File::open(&cf_path).unwrap(), "e3cf.skyc").unwrap();
    for d in &cf.drones {
        let bytes = fls_render::skyc::encoded_sizes(d).crazyflie_trajectory_bytes;
        assert!(bytes <= fls_render::skyc::CRAZYFLIE_TRAJECTORY_MEMORY_BYTES, "{}: {bytes} bytes", d.name);
    }

    // The same plan as a Blender scene: one light per FLS, one clock, a colour each.
    let script = dir.path().join("e3.py");
    let mut cmd = fls();
    cmd.args(["export", "blender", "--colour-per-fls", "-o"]).arg(&script);
    for i in 1..=3 {
        cmd.arg("--trajectory").arg(e.join(format!("fls-{i}/trajectory.json")));
    }
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("3 FLSs"));
    let text = std::fs::read_to_string(&script).unwrap();
    let line = text.lines().find(|l| l.starts_with("DATA = json.loads(")).unwrap();
    let literal = line.trim_start_matches("DATA = json.loads(").trim_end_matches(')');
    let data: serde_json::Value =
        serde_json::from_str(&serde_json::from_str::<String>(literal).unwrap()).unwrap();
    let drones = data["drones"].as_array().unwrap();
    let names: Vec<&str> = drones.iter().map(|d| d["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["FLS 1", "FLS 2", "FLS 3"]);
    let frames: Vec<usize> = drones.iter().map(|d| d["positions"].as_array().unwrap().len()).collect();
    assert!(frames.windows(2).all(|w| w[0] == w[1]), "{frames:?}");
    let colours: std::collections::HashSet<String> = drones.iter().map(|d| d["color"].to_string()).collect();
    assert_eq!(colours.len(), 3);
}
