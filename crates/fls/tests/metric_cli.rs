//! `fls metric` on a `vicon.json` and a `flight.csv` equals an independent computation
//! (crates/fls-metric/tests/oracle/delta_traj_oracle.py: numpy + scipy cKDTree, cross-checked by
//! brute force) to 1e-9 mm; bad input exits 2 naming the argument.
//!
//! python3 with numpy and scipy is required (scripts/test installs them): when missing, this test
//! fails with a message saying so, it never skips.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use assert_cmd::Command;

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fls-metric/tests/fixtures/N_0.4x0.6m_fps30_speed0.75_accel0.1.json")
}

fn oracle(args: &[&str]) -> serde_json::Value {
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../fls-metric/tests/oracle/delta_traj_oracle.py");
    let out = std::process::Command::new("python3").arg(script).args(args).output().unwrap_or_else(|e| {
        panic!("this test needs python3 with numpy and scipy (scripts/test installs them): cannot run python3: {e}")
    });
    assert!(
        out.status.success(),
        "the Δ_Traj oracle failed; it needs python3 with numpy and scipy (scripts/test installs them):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn fls_metric_json(args: &[&str]) -> serde_json::Value {
    let out = Command::cargo_bin("fls").unwrap().arg("metric").args(args).arg("--json").output().unwrap();
    assert!(out.status.success(), "fls metric failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn close(ours: &serde_json::Value, theirs: &serde_json::Value, what: &str) {
    for key in ["delta_traj_mm", "reverse_rms_mm", "chamfer_mm", "hausdorff_mm"] {
        let (a, b) = (ours[key].as_f64().unwrap(), theirs[key].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-9, "{what}: {key} fls {a} vs oracle {b}");
    }
    assert_eq!(ours["flown_samples"], theirs["flown_samples"], "{what}");
}

/// A flown version of the trajectory: every setpoint twice (half a step behind, then on it), with
/// a deterministic few-mm wobble; LED on in LIT fragments.
fn synthetic(traj: &serde_json::Value) -> Vec<([f64; 3], bool)> {
    let num =
        |v: &serde_json::Value| v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect::<Vec<_>>();
    let mut prev = num(&traj["start_position"]);
    let mut out = Vec::new();
    let mut i = 0u32;
    for seg in traj["segments"].as_array().unwrap() {
        let lit = seg["state"] == "LIT";
        for p in seg["position"].as_array().unwrap() {
            let p = num(p);
            for half in [0.5, 1.0] {
                let f = f64::from(i);
                let q = [
                    prev[0] + half * (p[0] - prev[0]) + 0.003 * (f * 0.37).sin(),
                    0.002 * (f * 0.11).cos(),
                    prev[2] + half * (p[2] - prev[2]) + 0.004 * (f * 0.05).sin() - 0.002,
                ];
                out.push((q, lit));
                i += 1;
            }
            prev = p;
        }
    }
    out
}

#[test]
fn vicon_and_flight_logs_match_the_oracle() {
    let traj_path = fixture();
    let traj: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&traj_path).unwrap()).unwrap();
    let flown = synthetic(&traj);
    let dir = tempfile::tempdir().unwrap();

    let frames: Vec<serde_json::Value> = flown
        .iter()
        .enumerate()
        .map(|(i, (q, _))| serde_json::json!({"t_s": i as f64 / 120.0, "tvec": q}))
        .collect();
    let vicon = dir.path().join("vicon.json");
    std::fs::write(&vicon, serde_json::to_string(&serde_json::json!({ "frames": frames })).unwrap()).unwrap();

    let mut csv = String::from(
        "t_s,x_m,y_m,z_m,est_x_m,est_y_m,est_z_m,sp_x_m,sp_y_m,sp_z_m,led,battery_v,mode,phase,pass\n",
    );
    csv.push_str("0,0,0,-1,0,0,-1,0,0,-1,0,8.2,DISARMED,ground,0\n");
    for (i, (q, lit)) in flown.iter().enumerate() {
        let t = (i + 1) as f64 / 120.0;
        csv.push_str(&format!(
            "{t},{},{},{},{0},{1},{2},{0},{1},{2},{},8.0,GUIDED,trajectory,1\n",
            q[0],
            q[1],
            q[2],
            u8::from(*lit)
        ));
    }
    let flight = dir.path().join("flight.csv");
    std::fs::write(&flight, csv).unwrap();

    let (t, v, f) = (traj_path.to_str().unwrap(), vicon.to_str().unwrap(), flight.to_str().unwrap());
    let ours = fls_metric_json(&["--flight", v, "--trajectory", t]);
    let theirs = oracle(&[t, "--vicon", v]);
    close(&ours["paper"], &theirs["paper"], "vicon.json");
    assert_eq!(ours["delta_traj_mm"], ours["paper"]["delta_traj_mm"]);
    assert!(ours["delta_traj_lit_mm"].is_null());

    let ours = fls_metric_json(&["--flight", v, "--trajectory", t, "--window", "2:9"]);
    close(&ours["paper"], &oracle(&[t, "--vicon", v, "--window", "2:9"])["paper"], "vicon.json window");

    let ours = fls_metric_json(&["--flight", f, "--trajectory", t]);
    let theirs = oracle(&[t, "--flight", f]);
    close(&ours["paper"], &theirs["paper"], "flight.csv paper");
    close(&ours["lit"], &theirs["lit"], "flight.csv lit");
    assert_eq!(ours["delta_traj_lit_mm"], ours["lit"]["delta_traj_mm"]);
    let d = ours["delta_traj_mm"].as_f64().unwrap();
    assert!(d > 0.5 && d < 20.0, "{d}");

    // The trajectory CSV gives the same numbers as the reference JSON it was written from.
    let tr = fls_core::Trajectory::read_reference_file(&traj_path).unwrap();
    let traj_csv = dir.path().join("trajectory.csv");
    tr.write_csv(std::fs::File::create(&traj_csv).unwrap()).unwrap();
    let from_csv = fls_metric_json(&["--flight", f, "--trajectory", traj_csv.to_str().unwrap()]);
    assert_eq!(from_csv["delta_traj_mm"], ours["delta_traj_mm"]);
    assert_eq!(from_csv["delta_traj_lit_mm"], ours["delta_traj_lit_mm"]);

    // The human table names both forms.
    let out = Command::cargo_bin("fls")
        .unwrap()
        .args(["metric", "--flight", f, "--trajectory", t])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("paper") && text.contains("lit") && text.contains("Δ_Traj"), "{text}");
}

#[test]
fn bad_input_exits_2_and_names_it() {
    let t = fixture();
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, r#"{"frames": [{"t_s": 0, "tvec": [1, 2]}]}"#).unwrap();
    let good = dir.path().join("good.json");
    std::fs::write(&good, r#"{"frames": [{"t_s": 0, "tvec": [1, 2, 3]}]}"#).unwrap();
    let empty = dir.path().join("empty.json");
    std::fs::write(&empty, r#"{"frames": []}"#).unwrap();
    let t = t.to_str().unwrap();
    for (args, needle) in [
        (vec!["--flight", bad.to_str().unwrap(), "--trajectory", t], "bad.json"),
        (vec!["--flight", empty.to_str().unwrap(), "--trajectory", t], "frames"),
        (vec!["--flight", "/nonexistent/flight.csv", "--trajectory", t], "--flight"),
        (vec!["--flight", good.to_str().unwrap(), "--trajectory", "/nonexistent/t.json"], "t.json"),
        (vec!["--flight", good.to_str().unwrap(), "--trajectory", t, "--window", "9:1"], "--window"),
        (vec!["--flight", good.to_str().unwrap(), "--trajectory", t, "--window", "5:6"], "no samples"),
    ] {
        let out = Command::cargo_bin("fls").unwrap().arg("metric").args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
