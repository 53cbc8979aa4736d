//! One writer per localizer record, and positions that belong to this vehicle (issue 28): a second
//! `fls sim serve` or `fls localize --shm` on a record already being written is refused naming the
//! record and the other writer; `fls fly` flying vehicle A on vehicle B's record (A's record is
//! its own, but the operator points fly at B's) finds the estimate not following A, stops
//! forwarding, lands, and exits non-zero naming the position source, with A's true path never more
//! than 0.5 m above the planned top. Real time: one short flight of I (≈ 20 s).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, free_port, text, Kill};

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn serve(port: u16, shm: &Path, seed: &str, out: Option<&Path>) -> Kill {
    let mut c = Command::new(fls());
    c.args(["sim", "serve", "--listen", &format!("tcp:127.0.0.1:{port}"), "--seed", seed, "--shm"]).arg(shm);
    if let Some(out) = out {
        c.arg("-o").arg(out);
    }
    let child = c.stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    common::wait_listening(port, "sim serve");
    Kill(child)
}

#[test]
fn a_second_writer_of_a_record_is_refused_naming_the_record_and_the_first() {
    let dir = tempfile::tempdir().unwrap();
    let shm = dir.path().join("pos_shared_mem");
    let _first = serve(free_port(), &shm, "1", None);
    let started = Instant::now();
    let o = Command::new(fls())
        .args(["sim", "serve", "--listen", &format!("tcp:127.0.0.1:{}", free_port()), "--shm"])
        .arg(&shm)
        .output()
        .unwrap();
    assert!(started.elapsed() < Duration::from_secs(5));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let e = text(&o);
    assert!(e.contains(&shm.display().to_string()) && e.contains("fls sim serve --listen tcp:"), "{e}");
    let vision = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fls-vision/tests/fixtures");
    let o = Command::new(fls())
        .args(["localize", "--config"])
        .arg(vision.join("innomaker_gs_camera_config.json"))
        .arg(format!("--shm={}", shm.display()))
        .arg(vision.join("frames"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("already has a writer"), "{}", text(&o));
    // The record keeps the reference's 40-byte layout; the lock is a file of its own beside it.
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(std::fs::metadata(&shm).unwrap().len(), 40);
    assert!(dir.path().join("pos_shared_mem.lock").exists());
}

#[test]
fn flying_on_another_vehicles_record_lands_low_and_names_the_position_source() {
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("I.json");
    let s = Command::new(fls()).args(["plan", "I", "-o"]).arg(&traj).output().unwrap();
    assert!(s.status.success(), "{}", text(&s));
    let (port_a, port_b) = (free_port(), free_port());
    let sim_a = dir.path().join("A");
    let _a = serve(port_a, &dir.path().join("shm-a"), "1", Some(&sim_a));
    let _b = serve(port_b, &dir.path().join("shm-b"), "2", None);
    let log = dir.path().join("fly");
    let started = Instant::now();
    let o = Command::new(fls())
        .args(["fly", "--connect", &format!("tcp:127.0.0.1:{port_a}"), "--repeat", "1", "--trajectory"])
        .arg(&traj)
        .arg(format!("--position-source=shm:{}", dir.path().join("shm-b").display()))
        .arg("-o")
        .arg(&log)
        .output()
        .unwrap();
    assert!(started.elapsed() < Duration::from_secs(120), "took {:?}", started.elapsed());
    let out = text(&o);
    assert!(!o.status.success(), "a flight on another vehicle's positions is no success: {out}");
    assert!(out.contains("position-source failsafe") && out.contains("shm-b"), "{out}");
    let summary = common::summary(&log);
    assert_eq!(summary["failsafe"], "position_source", "{summary}");
    assert_eq!(summary["landed"], true, "{summary}");
    // A's true path (vicon.json: letter frame of the 1 m takeoff altitude) never rose more than
    // 0.5 m above the planned top.
    std::thread::sleep(Duration::from_millis(1500));
    let vicon: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sim_a.join("vicon.json")).unwrap()).unwrap();
    let top_z = vicon["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["tvec"][2].as_f64().unwrap())
        .fold(f64::MIN, f64::max);
    let plan: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&traj).unwrap()).unwrap();
    let plan_top = plan["segments"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| s["position"].as_array().unwrap().iter().map(|p| p[2].as_f64().unwrap()))
        .fold(f64::MIN, f64::max);
    assert!(top_z <= plan_top + 0.5, "true top {top_z:.2} m against the planned {plan_top:.2} m");
    let last = vicon["frames"].as_array().unwrap().last().unwrap()["tvec"][2].as_f64().unwrap();
    assert!(last < -0.95, "ended on the floor (z -1 m in the letter frame): {last:.2}");
}
