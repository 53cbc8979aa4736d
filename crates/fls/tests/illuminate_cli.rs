//! `fls illuminate` through the binary: files and summary, determinism, failsafes, bad input.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failed unwrap is a failed test

mod common;

use assert_cmd::Command;

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

fn summary(dir: &std::path::Path, letter: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(letter).join("summary.json")).unwrap()).unwrap()
}

#[test]
fn n_flies_lands_and_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    fls().args(["illuminate", "N", "--seed", "3", "--quiet", "--out"]).arg(dir.path()).assert().success();
    let n = dir.path().join("N");
    for f in [
        "trajectory.json",
        "flight.csv",
        "vicon.json",
        "summary.json",
        "flight_over_plan.png",
        "long_exposure.png",
        "delta_traj_over_time.png",
    ] {
        assert!(n.join(f).exists(), "missing {f}");
    }
    let s = summary(dir.path(), "N");
    assert_eq!(s["landed"], true);
    assert!(s["failsafe"].is_null());
    // The default since the camera loop flies all 26 letters without failsafe.
    assert_eq!(s["localization"], "camera");
    let d = s["delta_traj_mm"].as_f64().unwrap();
    assert!(d > 1.0 && d < 100.0, "Δ_Traj {d} mm");
    // The log has phases, passes and ≥ 100 rows per second.
    let csv = std::fs::read_to_string(n.join("flight.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    let last_t: f64 = rows.last().unwrap().split(',').next().unwrap().parse().unwrap();
    assert!(rows.len() as f64 >= 100.0 * last_t);
    for pass in 1..=3 {
        assert!(rows.iter().any(|r| r.ends_with(&format!(",trajectory,{pass}"))), "no pass {pass}");
    }
    // `fls metric` on the run's own files gives the summary's number.
    let m = common::metric_json(&n.join("flight.csv"), &n.join("trajectory.json"));
    assert!((m["delta_traj_mm"].as_f64().unwrap() - d).abs() < 1e-9);
    let table = std::fs::read_to_string(dir.path().join("table.md")).unwrap();
    assert!(table.contains("| N |"));
}

#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    let dir = tempfile::tempdir().unwrap();
    for (name, seed) in [("a", "5"), ("b", "5"), ("c", "6")] {
        fls()
            .args(["illuminate", "N", "--repeat", "1", "--quiet", "--seed", seed, "--out"])
            .arg(dir.path().join(name))
            .assert()
            .success();
    }
    let read = |n: &str| std::fs::read(dir.path().join(n).join("N/flight.csv")).unwrap();
    assert_eq!(read("a"), read("b"));
    assert_ne!(read("a"), read("c"));
}

#[test]
fn battery_and_localization_failsafes_land_and_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let bat = dir.path().join("bat");
    fls()
        .args(["illuminate", "N", "--quiet", "--initial-battery-v", "7.55", "--out"])
        .arg(&bat)
        .assert()
        .code(3)
        .stderr(predicates::str::contains("battery failsafe"));
    let s = summary(&bat, "N");
    // Every file is still written, and the table marks the letter.
    assert!(bat.join("table.md").exists() && bat.join("N/flight.csv").exists());
    assert!(std::fs::read_to_string(bat.join("table.md")).unwrap().contains("| battery |"));
    assert_eq!((s["failsafe"].as_str(), s["landed"].as_bool()), (Some("battery"), Some(true)));
    let blk = dir.path().join("blk");
    fls()
        .args(["illuminate", "N", "--quiet", "--localization-blackout", "25:2", "--out"])
        .arg(&blk)
        .assert()
        .code(3);
    let s = summary(&blk, "N");
    assert_eq!((s["failsafe"].as_str(), s["landed"].as_bool()), (Some("localization"), Some(true)));
}

#[test]
fn impossible_settings_are_refused_before_any_flight() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (&["Q7"], "unknown letter"),
        (&["N", "--speed", "30", "--accel", "0"], "lower --speed"),
        (&["N", "--height", "3"], "flight volume"),
        (&["N", "--width", "5"], "flight volume"),
        (&["N", "--localization-blackout", "soon"], "START_S:DURATION_S"),
        (&["N", "--initial-battery-v", "12"], "initial_battery_v"),
    ];
    for (args, want) in cases {
        let out = dir.path().join("never");
        let a = fls().arg("illuminate").args(args).arg("--out").arg(&out).assert().code(2);
        let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} created the output folder");
    }
}

#[test]
fn a_reader_that_goes_away_stops_fls_quietly() {
    // `fls illuminate N | head -0`: the table is printed after the flight, when the pipe's reader
    // has already closed it. No panic report; the shell's status for a SIGPIPE'd tool (141).
    let dir = tempfile::tempdir().unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_fls"))
        .args(["illuminate", "N", "--localization", "truth", "--out"])
        .arg(dir.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(dir.path().join("N/summary.json").exists(), "the work is done before the table is printed");
}

#[test]
fn the_gains_lever_stiffens_the_flight_controller_against_the_air_currents() {
    // N stops at every corner, so what is left with the feed-forward is the air currents' push,
    // which the stiffer position and velocity loops reject (docs/notes/accuracy.md: 10.2 → 5.8 mm).
    let dir = tempfile::tempdir().unwrap();
    let mut mm = Vec::new();
    for levers in ["ff", "ff,gains"] {
        let out = dir.path().join(levers);
        fls()
            .args(["illuminate", "N", "--localization", "truth", "--quiet", "--levers", levers, "--out"])
            .arg(&out)
            .assert()
            .success();
        let s = summary(&out, "N");
        assert_eq!(s["levers"].as_array().unwrap().last().unwrap(), levers.rsplit(',').next().unwrap());
        mm.push(s["delta_traj_mm"].as_f64().unwrap());
    }
    assert!(mm[1] < 0.75 * mm[0], "ff {:.1} mm, ff,gains {:.1} mm", mm[0], mm[1]);
}

#[test]
fn pipelines_are_one_flag_apart_and_recorded() {
    let dir = tempfile::tempdir().unwrap();
    for p in ["paper", "fls"] {
        fls()
            .args(["illuminate", "O", "--localization", "truth", "--quiet", "--pipeline", p, "--out"])
            .arg(dir.path().join(p))
            .assert()
            .success();
    }
    // The fls pipeline without its levers flies exactly what the paper's does.
    fls()
        .args(["illuminate", "O", "--localization", "truth", "--quiet", "--levers", "none", "--out"])
        .arg(dir.path().join("none"))
        .assert()
        .success();
    let csv = |p: &str| std::fs::read(dir.path().join(p).join("O/flight.csv")).unwrap();
    assert_eq!(csv("none"), csv("paper"), "--levers none must fly the paper pipeline byte for byte");
    let paper = summary(&dir.path().join("paper"), "O");
    let ours = summary(&dir.path().join("fls"), "O");
    assert_eq!(paper["pipeline"], "paper");
    assert_eq!(ours["pipeline"], "fls");
    // Both sample the path with the paper's timing (so the same illumination duration).
    assert_eq!(paper["planner"]["profile"], "reference");
    assert_eq!(ours["planner"]["profile"], "reference");
    assert_eq!(paper["illumination_s"], ours["illumination_s"]);
    assert!(paper.get("levers").is_none());
    let levers: Vec<&str> = ours["levers"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(levers, ["ff", "smooth", "even", "fullpass", "rehearsal", "lead", "gains"]);
    // O's horizontal loop lags (measured 0.19 s), its vertical one hardly (−0.005 s).
    let lead = ours["lead_s"]["horizontal_s"].as_f64().unwrap();
    assert!(lead > 0.05 && lead < 0.6, "{lead}");
    assert_eq!(paper["feed_forward"], false);
    assert_eq!(ours["feed_forward"], true);
    // The paper's trajectory file carries no acceleration; ours does, one per setpoint.
    let traj = |p: &str| std::fs::read_to_string(dir.path().join(p).join("O/trajectory.json")).unwrap();
    assert!(!traj("paper").contains("acceleration"));
    let t: serde_json::Value = serde_json::from_str(&traj("fls")).unwrap();
    for seg in t["segments"].as_array().unwrap() {
        assert_eq!(seg["acceleration"].as_array().unwrap().len(), seg["position"].as_array().unwrap().len());
    }
    // The fls pipeline takes at least half off O's error (measured 52.7 → 12.2 mm, seed 1).
    let (dp, df) = (paper["delta_traj_mm"].as_f64().unwrap(), ours["delta_traj_mm"].as_f64().unwrap());
    assert!(df < 0.5 * dp, "fls {df} mm vs paper {dp} mm");
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("fls/summary.json")).unwrap()).unwrap();
    assert_eq!(run["pipeline"], "fls");
    // The paper's pipeline flies the reference profile: asking for another is refused.
    fls()
        .args(["illuminate", "O", "--pipeline", "paper", "--profile", "exact", "--quiet", "--out"])
        .arg(dir.path().join("x"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--pipeline paper"));
    for (bad, says) in [("ff,warp", "warp"), ("lead", "rehearsal")] {
        fls()
            .args(["illuminate", "O", "--levers", bad, "--quiet", "--out"])
            .arg(dir.path().join("y"))
            .assert()
            .code(2)
            .stderr(predicates::str::contains(says));
    }
}

#[test]
fn attribution_components_add_up_to_the_summary_error_and_repeat_exactly() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["a", "b"] {
        fls()
            .args([
                "illuminate",
                "SN",
                "--localization",
                "truth",
                "--attribute",
                "--quiet",
                "--seed",
                "2",
                "--out",
            ])
            .arg(dir.path().join(name))
            .assert()
            .success();
    }
    for letter in ["S", "N"] {
        let path = dir.path().join("a").join(letter).join("attribution.json");
        let a: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let s = summary(&dir.path().join("a"), letter);
        let full = a["full_mm"].as_f64().unwrap();
        assert_eq!(full, s["delta_traj_mm"].as_f64().unwrap(), "{letter}: full = the summary's Δ_Traj");
        let c = &a["components_mm"];
        let parts: Vec<f64> = ["localization", "disturbances", "controller", "planner"]
            .iter()
            .map(|k| c[k].as_f64().unwrap_or_else(|| panic!("{letter}: {k} missing")))
            .collect();
        assert!(parts.iter().all(|v| v.is_finite() && *v >= 0.0), "{letter}: {parts:?}");
        // The chain telescopes: the sum is the full error plus what was clamped (stated tolerance:
        // the clamped amount, reported in the file).
        let clamped = a["clamped_mm"].as_f64().unwrap();
        let sum: f64 = parts.iter().sum();
        assert!((sum - full - clamped).abs() < 1e-9, "{letter}: {sum} vs {full} + {clamped}");
        assert!(clamped <= 0.15 * full, "{letter}: clamped {clamped} of {full}");
        // The chain's errors are the ablations' Δ_Traj, each > 0 (an ideal tracker still leaves the
        // setpoint spacing).
        let chain: Vec<f64> = a["chain_mm"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(chain[0], full);
        assert!(chain[3] > 0.0 && chain[3] < chain[2], "{letter}: {chain:?}");
        // Same seed, same attribution, byte for byte.
        let b = std::fs::read(dir.path().join("b").join(letter).join("attribution.json")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b);
    }
    let table = std::fs::read_to_string(dir.path().join("a/table.md")).unwrap();
    assert!(table.contains("Attribution") && table.contains("| S |"), "{table}");
    let png = std::fs::read(dir.path().join("a/attribution.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn two_runs_started_together_get_two_folders() {
    let dir = tempfile::tempdir().unwrap();
    let spawn = |letter: &str| {
        std::process::Command::new(assert_cmd::cargo::cargo_bin("fls"))
            .args(["illuminate", letter, "--localization", "truth", "--repeat", "1", "--quiet"])
            .current_dir(dir.path())
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    let (mut a, mut b) = (spawn("N"), spawn("O"));
    assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
    let runs: Vec<_> =
        std::fs::read_dir(dir.path().join("runs")).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(runs.len(), 2, "{runs:?}");
    let letters: Vec<bool> = runs.iter().map(|r| r.join("N/summary.json").exists()).collect();
    assert_eq!(letters.iter().filter(|x| **x).count(), 1, "each run keeps its own letter: {runs:?}");
    for r in &runs {
        assert!(r.join("summary.json").exists() && r.join("table.md").exists(), "{r:?}");
    }
}
