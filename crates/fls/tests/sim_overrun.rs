//! A simulator that says when it falls behind (issue 31): `fls sim serve` stopped (SIGSTOP) for
//! 0.4 s in the middle of a flight of I warns of it (events.jsonl, STATUSTEXT), `fls fly` marks its
//! summary, and the flight still lands. Real time: one short flight (≈ 25 s).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, free_port, text, Kill};

use std::process::{Command, Stdio};
use std::time::Duration;

#[test]
fn a_stalled_simulator_says_so_and_the_flight_is_marked_and_lands() {
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("I.json");
    let s = Command::new(fls()).args(["plan", "I", "-o"]).arg(&traj).output().unwrap();
    assert!(s.status.success(), "{}", text(&s));
    let port = free_port();
    let (shm, sim) = (dir.path().join("shm"), dir.path().join("sim"));
    let child = Command::new(fls())
        .args(["sim", "serve", "--listen", &format!("tcp:127.0.0.1:{port}"), "--shm"])
        .arg(&shm)
        .arg("-o")
        .arg(&sim)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id().to_string();
    let _serve = Kill(child);
    common::wait_listening(port, "sim serve");
    let log = dir.path().join("fly");
    let fly = Command::new(fls())
        .args(["fly", "--connect", &format!("tcp:127.0.0.1:{port}"), "--repeat", "1", "--trajectory"])
        .arg(&traj)
        .arg(format!("--position-source=shm:{}", shm.display()))
        .arg("-o")
        .arg(&log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // 12 s in, the vehicle is flying the letter: stop the simulator for 0.4 s.
    std::thread::sleep(Duration::from_secs(12));
    assert!(Command::new("kill").args(["-STOP", &pid]).status().unwrap().success());
    std::thread::sleep(Duration::from_millis(400));
    assert!(Command::new("kill").args(["-CONT", &pid]).status().unwrap().success());
    let o = common::wait_output(fly, Duration::from_secs(120));
    assert!(o.status.success(), "{}", text(&o));
    let summary = common::summary(&log);
    assert_eq!(summary["landed"], true, "{summary}");
    let behind = summary["simulator_fell_behind"].as_u64().unwrap_or(0);
    assert!(behind >= 1, "the summary does not mark the stall: {summary}");
    let events = std::fs::read_to_string(sim.join("events.jsonl")).unwrap();
    let overrun =
        events.lines().find(|l| l.contains("\"overrun\"")).unwrap_or_else(|| panic!("no overrun event"));
    let e: serde_json::Value = serde_json::from_str(overrun).unwrap();
    let gap = e["behind_s"].as_f64().or_else(|| e["data"]["behind_s"].as_f64()).unwrap_or(0.0);
    assert!((0.3..2.0).contains(&gap), "{overrun}");
}
