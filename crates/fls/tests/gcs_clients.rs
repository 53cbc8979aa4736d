//! Real ground-station clients on `fls sim serve` see what they see on ArduCopter (issue 28).
//!
//! - MAVProxy (non-interactive, 20 s connected): it downloads the parameters and announces nothing
//!   that ArduCopter 4.8 SITL does not make it announce. It used to say "fence breach" (SYS_STATUS
//!   had no geofence health bit) and "Flight battery warning" (`battery_remaining` −1), and asked
//!   MAV_CMD_GET_HOME_POSITION again and again (answered UNSUPPORTED; ArduCopter: FAILED before a
//!   home).
//! - MAVSDK-Python: `arm()` then `takeoff()` at 1 m, then `land()`, ends on the ground and
//!   disarmed, with a landed state all along. It used to fail at `arm()` (sim serve armed only in
//!   GUIDED; ArduCopter arms in STABILIZE) and never had a landed state (EXTENDED_SYS_STATE denied).
//!
//! Both peers are pip-installed by scripts/test; a missing one fails these tests, never skips them.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, Kill};

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// `fls sim serve` on a free loopback port with a private shared-memory record and its event log
/// in `dir`, once it listens.
fn serve(dir: &Path, shm: &Path) -> (Kill, u16) {
    let port = common::free_port();
    let child = Command::new(fls())
        .args(["sim", "serve", "--listen", &format!("tcp:127.0.0.1:{port}"), "--shm"])
        .arg(shm)
        .arg("--out")
        .arg(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    common::wait_listening_quietly(port, "sim serve");
    (Kill(child), port)
}

/// A shared-memory path of this test alone, removed when dropped.
struct Shm(PathBuf);

impl Shm {
    fn new(tag: &str) -> Self {
        Self(PathBuf::from(format!("/dev/shm/fls-gcs-{tag}-{}", std::process::id())))
    }
}

impl Drop for Shm {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Fails loudly when a Python package the test runs is missing.
fn need(module: &str) {
    let o = Command::new("python3").args(["-c", &format!("import {module}")]).output().expect("python3");
    assert!(
        o.status.success(),
        "the peer {module} is missing: run scripts/test (it pip-installs MAVProxy and mavsdk), or `python3 -m pip install MAVProxy mavsdk`\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Waits for `child` up to `limit`, then kills it; returns its stdout and stderr.
fn bounded(mut child: std::process::Child, limit: Duration) -> String {
    let deadline = Instant::now() + limit;
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let o = child.wait_with_output().unwrap();
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// What MAVProxy announces that ArduCopter 4.8 SITL does not make it announce at connect (its
/// `say` texts, lower case): none of these came on SITL.
const ALARMS: &[&str] =
    &["fence breach", "battery warning", "link 1 down", "no link", "fence disabled", "fls sim: warning"];

#[test]
fn mavproxy_on_sim_serve_announces_nothing_sitl_does_not() {
    need("MAVProxy");
    let dir = tempfile::tempdir().unwrap();
    let shm = Shm::new("mavproxy");
    let (_sim, port) = serve(dir.path(), &shm.0);
    let state = dir.path().join("mavproxy");
    std::fs::create_dir_all(&state).unwrap();
    let mut child = Command::new("python3")
        .args(["-m", "MAVProxy.mavproxy", &format!("--master=tcp:127.0.0.1:{port}"), "--non-interactive"])
        .arg(format!("--state-basedir={}", state.display()))
        .current_dir(&state)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 -m MAVProxy.mavproxy");
    let mut stdin = child.stdin.take().unwrap();
    std::thread::sleep(Duration::from_secs(20));
    let _ = stdin.write_all(b"exit\n");
    drop(stdin);
    let out = bounded(child, Duration::from_secs(15));
    let lower = out.to_lowercase();
    let alarms: Vec<&&str> = ALARMS.iter().filter(|a| lower.contains(**a)).collect();
    assert!(
        alarms.is_empty(),
        "MAVProxy announced {alarms:?}, which ArduCopter SITL does not make it say:\n{out}"
    );
    assert!(out.contains("Received 1") && out.contains(" parameters"), "no parameter download:\n{out}");
    // From MAVProxy's own tlog: SYS_STATUS and BATTERY_STATUS as on SITL, and
    // MAV_CMD_GET_HOME_POSITION never UNSUPPORTED.
    let tlog = state.join("mav.tlog");
    let script = r#"
import json, sys
from pymavlink import mavutil
m = mavutil.mavlink_connection(sys.argv[1], dialect="ardupilotmega")
r = {"remaining": [], "fault": [], "home_acks": [], "fence_health": []}
while True:
    x = m.recv_match(type=["SYS_STATUS", "BATTERY_STATUS", "COMMAND_ACK"])
    if x is None:
        break
    t = x.get_type()
    if t == "SYS_STATUS":
        r["remaining"].append(x.battery_remaining)
        r["fence_health"].append(bool(x.onboard_control_sensors_health & mavutil.mavlink.MAV_SYS_STATUS_GEOFENCE))
    elif t == "BATTERY_STATUS":
        r["fault"].append(x.fault_bitmask)
    elif x.command == mavutil.mavlink.MAV_CMD_GET_HOME_POSITION:
        r["home_acks"].append(x.result)
print(json.dumps(r))
"#;
    let o = Command::new("python3").args(["-c", script]).arg(&tlog).output().unwrap();
    let r: serde_json::Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|_| panic!("reading {}: {}", tlog.display(), String::from_utf8_lossy(&o.stderr)));
    let all = |k: &str, ok: &dyn Fn(&serde_json::Value) -> bool| {
        let v = r[k].as_array().unwrap();
        !v.is_empty() && v.iter().all(ok)
    };
    assert!(all("remaining", &|v| (0..=100).contains(&v.as_i64().unwrap())), "{r}");
    assert!(all("fault", &|v| v == 0), "{r}");
    assert!(all("fence_health", &|v| v == true), "{r}");
    // MAV_RESULT_UNSUPPORTED is 3; before a home ArduCopter answers FAILED (4).
    assert!(r["home_acks"].as_array().unwrap().iter().all(|v| v != 3), "{r}");
}

#[test]
fn mavsdk_arms_takes_off_to_1_m_lands_and_disarms_on_sim_serve() {
    need("mavsdk");
    let dir = tempfile::tempdir().unwrap();
    let shm = Shm::new("mavsdk");
    let (_sim, port) = serve(dir.path(), &shm.0);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/mavsdk_flight.py");
    let child = Command::new("python3")
        .arg(script)
        .arg(format!("127.0.0.1:{port}"))
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3");
    let out = bounded(child, Duration::from_secs(170));
    let line = out.lines().rev().find(|l| l.starts_with('{')).unwrap_or_default();
    let r: serde_json::Value =
        serde_json::from_str(line).unwrap_or_else(|_| panic!("the MAVSDK script printed no result:\n{out}"));
    for step in ["arm", "set_takeoff_altitude", "takeoff", "land"] {
        assert_eq!(r[step], "ok", "MAVSDK {step}: {r}");
    }
    // (MAVSDK's flight-mode stream had not reported by then: `mode_before` is not asserted.)
    assert_eq!(r["landed_state_before"], "ON_GROUND", "{r}");
    let remaining = r["battery_remaining_percent"].as_f64().unwrap_or(-1.0);
    assert!((0.0..=100.0).contains(&remaining), "battery remaining {remaining}: {r}");
    let alt = r["relative_altitude_m"].as_f64().unwrap_or(0.0);
    assert!((0.8..1.3).contains(&alt), "took off to {alt} m, not 1 m: {r}");
    // Still climbing to its 1 m at 0.8 m: ArduCopter says TAKEOFF until the take-off completes
    // (GCS_MAVLink_Copter.cpp `landed_state`), IN_AIR after.
    let in_air = r["landed_state_in_air"].as_str().unwrap_or_default();
    assert!(["TAKING_OFF", "IN_AIR"].contains(&in_air), "{r}");
    assert_eq!(r["landed_and_disarmed"], true, "{r}");
    let states: Vec<&str> =
        r["landed_states"].as_array().unwrap().iter().filter_map(|s| s.as_str()).collect();
    assert!(states.contains(&"TAKING_OFF") && states.contains(&"LANDING"), "landed states {states:?}");
    // The simulator warned of nothing ArduCopter would fault on.
    let events = std::fs::read_to_string(dir.path().join("events.jsonl")).unwrap_or_default();
    assert!(!events.contains("\"warning\""), "{events}");
}
