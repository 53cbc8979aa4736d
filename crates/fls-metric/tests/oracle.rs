//! Δ_Traj of this crate against an independent computation (tests/oracle/delta_traj_oracle.py:
//! numpy + scipy's cKDTree, cross-checked by brute force) on a synthetic flight of a real letter
//! (the golden N trajectory in tests/fixtures). Agreement is required to 1e-9 mm.
//!
//! python3 with numpy and scipy is a requirement of this test (scripts/test installs them); when
//! they are missing the test fails with a message saying so — it never skips.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

use fls_core::flight_log::{write_flight_csv, FlightRow, Phase, ViconFrame, ViconLog};
use fls_core::{SegmentState, Trajectory};
use fls_metric::{lit_form, paper_form, vicon_form, DeltaOptions, DeltaReport, FlownLog, Window};
use nalgebra::{Point3, Vector3};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)
}

/// A small deterministic generator (SplitMix64), so the synthetic flight is the same every run.
struct Rng(u64);
impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// Three passes of the trajectory logged at 120 Hz: the flown point lags the setpoints a little,
/// carries a slow offset and per-sample noise of a few mm; hold and return rows around it.
fn synthetic_flight(t: &Trajectory) -> Vec<FlightRow> {
    let mut rng = Rng(42);
    let sps: Vec<_> = t.setpoints().collect();
    let log_dt = 1.0 / 120.0;
    let mut rows = Vec::new();
    let mut time = 0.0;
    let mut push = |time: f64, p: Point3<f64>, sp: Point3<f64>, led: u8, phase: Phase, pass: u32| {
        rows.push(FlightRow {
            led,
            battery_v: 8.0,
            mode: "GUIDED".into(),
            pass,
            ..FlightRow::at(time, p, phase).with_setpoint(sp)
        });
    };
    for _ in 0..120 {
        push(time, t.start_position + Vector3::new(0.0, 0.0, -0.3), t.start_position, 0, Phase::Hold, 0);
        time += log_dt;
    }
    let passes = 3;
    for pass in 1..=passes {
        let last = pass == passes;
        let n = sps.iter().filter(|s| !(last && s.state == SegmentState::Return)).count();
        let duration = n as f64 * t.tau_s();
        let mut local = 0.0;
        while local < duration {
            let k = ((local / t.tau_s()).floor() as usize).min(n - 1);
            let sp = &sps[k];
            let prev = if k == 0 { t.start_position } else { sps[k - 1].position };
            let frac = local / t.tau_s() - k as f64;
            let on_path = prev + (sp.position - prev) * frac;
            let wobble = Vector3::new(0.004 * (time * 0.7).sin(), 0.002 * (time * 0.3).cos(), -0.003);
            let noise = Vector3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 0.006;
            let led = u8::from(sp.state == SegmentState::Lit);
            push(time, on_path + wobble + noise, sp.position, led, Phase::Trajectory, pass);
            local += log_dt;
            time += log_dt;
        }
    }
    for _ in 0..120 {
        push(time, Point3::new(0.0, 0.0, 0.2), Point3::new(0.0, 0.0, 0.0), 0, Phase::Return, 0);
        time += log_dt;
    }
    rows
}

fn run_oracle(traj: &Path, log_flag: &str, log: &Path, window: Option<&str>) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/oracle/delta_traj_oracle.py");
    let mut cmd = Command::new("python3");
    cmd.arg(&script).arg(traj).arg(log_flag).arg(log);
    if let Some(w) = window {
        cmd.arg("--window").arg(w);
    }
    let out = match cmd.output() {
        Ok(out) => out,
        Err(e) => panic!("this test needs python3 with numpy and scipy (scripts/test installs them): cannot run python3: {e}"),
    };
    assert!(
        out.status.success(),
        "the Δ_Traj oracle failed; it needs python3 with numpy and scipy (scripts/test installs them):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("oracle prints JSON")
}

fn assert_matches(ours: &DeltaReport, oracle: &serde_json::Value, what: &str) {
    let tol_mm = 1e-9;
    assert_eq!(oracle["flown_samples"].as_u64(), Some(ours.flown_samples as u64), "{what}: flown samples");
    assert_eq!(
        oracle["trajectory_points"].as_u64(),
        Some(ours.trajectory_points as u64),
        "{what}: trajectory points"
    );
    for (key, mine_m) in [
        ("delta_traj_mm", ours.delta_traj_m),
        ("reverse_rms_mm", ours.reverse_rms_m),
        ("chamfer_mm", ours.chamfer_m),
        ("hausdorff_mm", ours.hausdorff_m),
    ] {
        let theirs = oracle[key].as_f64().expect("number");
        let mine = mine_m * 1e3;
        assert!((mine - theirs).abs() <= tol_mm, "{what}: {key} ours {mine} vs oracle {theirs}");
    }
}

#[test]
fn flight_csv_and_vicon_match_the_independent_oracle() {
    let traj_path = fixture("N_0.4x0.6m_fps30_speed0.75_accel0.1.json");
    let traj = Trajectory::read_reference_file(&traj_path).unwrap();
    let rows = synthetic_flight(&traj);
    let dir = tempfile::tempdir().unwrap();
    let flight_path = dir.path().join("flight.csv");
    write_flight_csv(&rows, std::fs::File::create(&flight_path).unwrap()).unwrap();
    let vicon = ViconLog {
        frames: rows.iter().map(|r| ViconFrame { t_s: r.t_s, tvec: [r.x_m, r.y_m, r.z_m] }).collect(),
    };
    let vicon_path = dir.path().join("vicon.json");
    vicon.write_json(std::fs::File::create(&vicon_path).unwrap()).unwrap();

    // Read back through the same path the CLI uses, so the oracle and we see identical numbers.
    let FlownLog::Flight(back) =
        FlownLog::parse(&std::fs::read(&flight_path).unwrap(), "flight.csv").unwrap()
    else {
        panic!("flight.csv not recognised")
    };
    let FlownLog::Vicon(vback) = FlownLog::parse(&std::fs::read(&vicon_path).unwrap(), "vicon.json").unwrap()
    else {
        panic!("vicon.json not recognised")
    };
    let opts = DeltaOptions::default();

    let oracle = run_oracle(&traj_path, "--flight", &flight_path, None);
    let paper = paper_form(&back, &traj, &opts, None).unwrap();
    assert_matches(&paper, &oracle["paper"], "flight.csv paper form");
    assert_matches(&lit_form(&back, &traj, &opts, None).unwrap(), &oracle["lit"], "flight.csv lit form");
    // A plausible error for a few mm of noise and lag; guards against comparing two zeros.
    assert!(paper.delta_traj_m > 1e-3 && paper.delta_traj_m < 2e-2, "{paper:?}");

    let oracle = run_oracle(&traj_path, "--flight", &flight_path, Some("3:9.5"));
    let w = Window::new(3.0, 9.5).unwrap();
    assert_matches(
        &paper_form(&back, &traj, &opts, Some(&w)).unwrap(),
        &oracle["paper"],
        "windowed paper form",
    );
    assert_matches(&lit_form(&back, &traj, &opts, Some(&w)).unwrap(), &oracle["lit"], "windowed lit form");

    let oracle = run_oracle(&traj_path, "--vicon", &vicon_path, None);
    assert_matches(
        &vicon_form(&vback, &traj, &opts, None).unwrap(),
        &oracle["paper"],
        "vicon.json, all frames",
    );
    let oracle = run_oracle(&traj_path, "--vicon", &vicon_path, Some("1.0:8"));
    let w = Window::new(1.0, 8.0).unwrap();
    assert_matches(
        &vicon_form(&vback, &traj, &opts, Some(&w)).unwrap(),
        &oracle["paper"],
        "vicon.json, window",
    );
}
