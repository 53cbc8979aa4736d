//! `fls sim serve` + `fls fly` over a real TCP socket on 127.0.0.1 (issue 5, "What must hold"):
//! the flight, its Δ_Traj against the in-process `fls illuminate`, the failsafes, bad input, and
//! pymavlink as an independent peer. Real time: each flight takes 20–30 s; every child process is
//! killed on drop; ports are free ones; the shared-memory record lives in a temporary folder.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, plan_n, text, Kill};

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Starts `fls sim serve` on a free port with the record in `dir`; returns it with its port.
fn serve(dir: &Path, extra: &[&str]) -> (Kill, u16) {
    common::sim_serve(|c| {
        c.arg("--shm").arg(dir.join("shm")).args(extra);
    })
}

fn fly(dir: &Path, port: u16, traj: &Path, extra: &[&str]) -> Child {
    Command::new(fls())
        .args(["fly", "--connect", &format!("tcp:127.0.0.1:{port}"), "--trajectory"])
        .arg(traj)
        .arg("--position-source")
        .arg(format!("shm:{}", dir.join("shm").display()))
        .args(extra)
        // Without --log, fly writes a new runs/fly-<timestamp>: keep it in the test's folder.
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn wait(child: Child, timeout: Duration) -> Output {
    common::wait_output(child, timeout)
}

#[test]
fn fly_n_over_tcp_lands_and_matches_illuminate() {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let (_sim, port) = serve(dir.path(), &["--seed", "1", "--out", dir.path().join("sim").to_str().unwrap()]);
    let log = dir.path().join("fly");
    let out = wait(
        fly(dir.path(), port, &traj, &["--repeat", "1", "--log", log.to_str().unwrap()]),
        Duration::from_secs(90),
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("Δ_Traj of the flight controller's position estimate"), "{}", text(&out));
    let rows = std::fs::read_to_string(log.join("flight.csv")).unwrap();
    assert!(rows.lines().count() > 100 * 20, "at least 100 rows per second");
    for phase in ["takeoff", "approach", "hold", "trajectory", "return", "land"] {
        assert!(rows.contains(&format!(",{phase},")), "phase {phase}");
    }
    // Airborne: the estimated height (est_z_m, letter frame: 0 at the takeoff altitude) reached the
    // letter, well above the floor at -1 m.
    let z_col = rows.lines().next().unwrap().split(',').position(|h| h == "est_z_m").expect("est_z_m column");
    let top = rows
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(z_col)?.parse::<f64>().ok())
        .fold(f64::MIN, f64::max);
    assert!(top > 0.3, "highest estimated z {top:.2} m");
    assert!(std::fs::metadata(log.join("mavlink.tlog")).unwrap().len() > 10_000);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(log.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["landed"], true);
    // `fls fly` connected as the server booted — the start-up that crashed ArduCopter SITL before
    // issue 11 — and the server's event log shows the sequence real ArduCopter needs: the origin
    // taken only after the EKF initialised, home set by the autopilot from its EKF position (never
    // by command), then arming, LAND and disarming; and no warning of anything that would fault
    // ArduCopter.
    assert_start_up_as_ardupilot_needs(&dir.path().join("sim/events.jsonl"), &summary);
    // The flight's true positions (the simulator's vicon.json) in the log's trajectory window.
    std::thread::sleep(Duration::from_millis(1200));
    let start = summary["start_unix_s"].as_f64().unwrap();
    let w = &summary["trajectory_window_s"];
    let window = format!("{}:{}", start + w[0].as_f64().unwrap(), start + w[1].as_f64().unwrap());
    let m = Command::new(fls())
        .args(["metric", "--json", "--window", &window, "--flight"])
        .arg(dir.path().join("sim/vicon.json"))
        .arg("--trajectory")
        .arg(&traj)
        .output()
        .unwrap();
    assert!(m.status.success(), "{}", text(&m));
    let metric: serde_json::Value = serde_json::from_slice(&m.stdout).unwrap();
    let flown = find_number(&metric, "delta_traj_mm").expect("delta_traj_mm in fls metric --json");
    // The endpoint sent its truth (SIM_STATE): the log's positions are the true path, whose Δ_Traj
    // agrees with the motion-capture log's (11 mm latitude steps and other sample times aside), and
    // the estimate's Δ_Traj is printed and kept beside it.
    assert_eq!(summary["true_positions"], true, "{summary}");
    let by_sim_state = summary["delta_traj_mm"].as_f64().unwrap();
    let estimate = summary["delta_traj_estimate_mm"].as_f64().unwrap();
    eprintln!("Δ_Traj true path by SIM_STATE {by_sim_state:.2} mm, by vicon.json {flown:.2} mm, estimate {estimate:.2} mm");
    assert!(
        (by_sim_state - flown).abs() <= 0.15 * flown + 1.0,
        "SIM_STATE {by_sim_state:.1} vs vicon {flown:.1} mm"
    );
    assert!(
        estimate > 0.0 && (estimate - by_sim_state).abs() > 1e-6,
        "estimate {estimate} is its own figure"
    );
    assert!(text(&out).contains(&format!("of the true path {by_sim_state:.1} mm")), "{}", text(&out));
    let ill_dir = dir.path().join("ill");
    let i = Command::new(fls())
        .args([
            "illuminate",
            "N",
            "--localization",
            "truth",
            "--speed",
            "0.25",
            "--accel",
            "0",
            "--fps",
            "30",
            "--repeat",
            "1",
            "--seed",
            "1",
            // What `fls plan` wrote and `fls fly` flew: the exact profile with its feed-forward and
            // no tracking levers.
            "--profile",
            "exact",
            "--levers",
            "ff",
            "--quiet",
            "--json",
            "--out",
        ])
        .arg(&ill_dir)
        .output()
        .unwrap();
    assert!(i.status.success(), "{}", text(&i));
    let ill: serde_json::Value = serde_json::from_slice(&i.stdout).unwrap();
    let reference = ill["letters"][0]["delta_traj_mm"].as_f64().unwrap();
    eprintln!("Δ_Traj over MAVLink {flown:.1} mm (truth), in process {reference:.1} mm");
    assert!(
        (flown - reference).abs() <= 0.10 * reference,
        "Δ_Traj {flown:.1} mm vs illuminate {reference:.1} mm"
    );
    // A second flight on the same autopilot, without rebooting it (as in a lab): its EKF already
    // holds the first flight's origin, refuses a new one ("origin already set"), and fls fly must
    // take the one it has.
    let again = wait(
        fly(dir.path(), port, &traj, &["--repeat", "1", "--log", dir.path().join("fly2").to_str().unwrap()]),
        Duration::from_secs(90),
    );
    assert!(again.status.success(), "second flight: {}", text(&again));
    let texts = std::fs::read_to_string(dir.path().join("fly2/summary.json")).unwrap();
    assert!(texts.contains("origin already set"), "the FC kept its origin: {texts}");
}

#[test]
fn the_gains_lever_sets_the_flight_controller_for_the_flight_and_puts_it_back() {
    gains_on(None, ["PSC_POSXY_P", "PSC_VELXY_P", "PSC_VELXY_D"]);
}

#[test]
fn the_gains_lever_finds_the_gains_under_the_names_of_arducopter_4_8() {
    // Regression: on ArduCopter 4.8.0-dev SITL `fls fly --levers ...,gains` stopped before arming
    // with "the flight controller does not report the parameter PSC_POSXY_P": 4.7 renamed it
    // PSC_NE_POS_P, and the live path asked for the 4.5 name only.
    gains_on(Some("4.8.0"), ["PSC_NE_POS_P", "PSC_NE_VEL_P", "PSC_NE_VEL_D"]);
}

/// `fls fly --levers gains` against `fls sim serve` (as ArduCopter `firmware` names its
/// parameters, default the drone's 4.5.7): each gain is set under the firmware's name `names`
/// before the flight, read back and put back after it.
fn gains_on(firmware: Option<&str>, names: [&str; 3]) {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let sim_dir = dir.path().join("sim");
    let mut args = vec!["--seed", "1", "--out"];
    args.push(sim_dir.to_str().unwrap());
    if let Some(f) = firmware {
        args.extend(["--firmware", f]);
    }
    let (_sim, port) = serve(dir.path(), &args);
    let log = dir.path().join("fly");
    let out = wait(
        fly(dir.path(), port, &traj, &["--repeat", "1", "--levers", "gains", "-o", log.to_str().unwrap()]),
        Duration::from_secs(90),
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains(&format!("set for this flight: {} 1.5 → 2", names[0])), "{}", text(&out));
    assert!(text(&out).contains("parameters put back"), "{}", text(&out));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(log.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["levers"], serde_json::json!(["gains"]));
    let set = summary["fc_params_set"].as_array().unwrap();
    let recorded: Vec<&str> = set.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(recorded, names);
    assert_eq!((set[1]["old"].as_f64(), set[1]["new"].as_f64()), (Some(2.0), Some(6.0)));
    // The simulated ArduCopter took each new value before the flight and the old ones after it,
    // under its own names (and answered nothing under the others).
    let events: Vec<serde_json::Value> = std::fs::read_to_string(sim_dir.join("events.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .filter(|e: &serde_json::Value| e["event"] == "param_set")
        // The geofence's FENCE_* are set and put back too (fc_fence.rs tests them).
        .filter(|e| !e["name"].as_str().unwrap().starts_with("FENCE_"))
        .collect();
    let seen: Vec<(String, f64, String)> = events
        .iter()
        .map(|e| {
            (e["name"].as_str().unwrap().to_string(), e["value"].as_f64().unwrap(), e["result"].to_string())
        })
        .collect();
    assert!(seen.iter().all(|(n, _, r)| names.contains(&n.as_str()) && r.contains("accepted")), "{seen:?}");
    let accepted =
        |name: &str, v: f64| seen.iter().position(|(n, x, r)| n == name && *x == v && r.contains("accepted"));
    for (name, old, new) in [(names[0], 1.5, 2.0), (names[1], 2.0, 6.0), (names[2], 0.5, 1.0)] {
        let (set_at, back_at) = (accepted(name, new), accepted(name, old));
        assert!(set_at.is_some() && back_at.is_some() && set_at < back_at, "{name}: {seen:?}");
    }
}

fn assert_start_up_as_ardupilot_needs(events: &Path, fly_summary: &serde_json::Value) {
    let ev: Vec<serde_json::Value> =
        std::fs::read_to_string(events).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let at = |pred: &dyn Fn(&serde_json::Value) -> bool| ev.iter().position(pred);
    let warnings: Vec<_> = ev.iter().filter(|e| e["event"] == "warning").collect();
    assert!(warnings.is_empty(), "fls sim serve warned: {warnings:?}");
    let init = at(&|e| e["event"] == "statustext" && e["text"] == "EKF3 IMU0 initialised").expect("EKF init");
    let origin = at(&|e| e["event"] == "set_gps_global_origin" && e["result"] == "set").expect("origin set");
    let home = at(&|e| e["event"] == "home").expect("home");
    let armed = at(&|e| e["event"] == "armed").expect("armed");
    let land = at(&|e| e["event"] == "mode" && e["to"] == "LAND").expect("LAND");
    let disarmed = at(&|e| e["event"] == "disarmed").expect("disarmed");
    assert!(init < origin && origin < home && home < armed && armed < land && land < disarmed, "{ev:?}");
    assert_eq!(ev[home]["why"], "EKF position", "home comes from the autopilot, not a command");
    assert!(!ev.iter().any(|e| e["command"] == "MAV_CMD_DO_SET_HOME"), "fls fly sends no DO_SET_HOME");
    let texts = fly_summary["statustext"].as_array().unwrap();
    assert!(!texts.iter().any(|t| t.as_str().unwrap_or("").contains("WARNING")), "{texts:?}");
}

fn find_number(v: &serde_json::Value, key: &str) -> Option<f64> {
    match v {
        serde_json::Value::Object(o) => {
            o.get(key).and_then(|x| x.as_f64()).or_else(|| o.values().find_map(|x| find_number(x, key)))
        }
        serde_json::Value::Array(a) => a.iter().find_map(|x| find_number(x, key)),
        _ => None,
    }
}

#[test]
fn low_battery_lands_and_names_the_battery() {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let (_sim, port) = serve(dir.path(), &["--initial-battery-v", "7.55"]);
    let log = dir.path().join("fly");
    let out = wait(
        fly(dir.path(), port, &traj, &["--repeat", "3", "--log", log.to_str().unwrap()]),
        Duration::from_secs(120),
    );
    let t = text(&out);
    assert_eq!(out.status.code(), Some(3), "a failsafe that landed exits 3: {t}");
    assert!(t.contains("battery") && t.contains("landed and disarmed"), "{t}");
    let summary = std::fs::read_to_string(log.join("summary.json")).unwrap();
    assert!(summary.contains("\"failsafe\": \"battery\""), "{summary}");
}

#[test]
fn localization_blackout_lands() {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let (_sim, port) = serve(dir.path(), &["--localization-blackout", "12:5"]);
    let log = dir.path().join("fly");
    let out = wait(
        fly(dir.path(), port, &traj, &["--repeat", "1", "--levers", "gains", "--log", log.to_str().unwrap()]),
        Duration::from_secs(90),
    );
    let t = text(&out);
    assert_eq!(out.status.code(), Some(3), "a failsafe that landed exits 3: {t}");
    assert!(t.contains("localization failsafe") && t.contains("landed and disarmed"), "{t}");
    // A flight cut short by a failsafe still puts the flight controller's parameters back.
    assert!(t.contains("parameters put back"), "{t}");
    assert!(std::fs::read_to_string(log.join("summary.json"))
        .unwrap()
        .contains("\"failsafe\": \"localization\""));
}

#[test]
fn silent_flight_controller_gives_up_within_5_s() {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let (sim, port) = serve(dir.path(), &[]);
    let child = fly(dir.path(), port, &traj, &["--repeat", "1"]);
    std::thread::sleep(Duration::from_secs(12));
    let pid = sim.0.id().to_string();
    assert!(Command::new("kill").args(["-STOP", &pid]).status().unwrap().success());
    let t0 = Instant::now();
    let out = wait(child, Duration::from_secs(30));
    let waited = t0.elapsed();
    let _ = Command::new("kill").args(["-CONT", &pid]).status();
    let t = text(&out);
    assert!(!out.status.success(), "{t}");
    assert!(t.contains("HEARTBEAT"), "{t}");
    assert!(waited < Duration::from_secs(5), "gave up after {waited:?}");
}

#[test]
fn sigterm_lands_then_exits() {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let (_sim, port) = serve(dir.path(), &[]);
    let log = dir.path().join("fly");
    let child = fly(dir.path(), port, &traj, &["--repeat", "3", "--log", log.to_str().unwrap()]);
    std::thread::sleep(Duration::from_secs(12));
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let out = wait(child, Duration::from_secs(40));
    let t = text(&out);
    assert!(!out.status.success(), "{t}");
    assert!(t.contains("interrupted") && t.contains("landed and disarmed"), "{t}");
    let csv = std::fs::read_to_string(log.join("flight.csv")).unwrap();
    assert!(csv.contains(",land,"));
    assert!(std::fs::read_to_string(log.join("summary.json"))
        .unwrap()
        .contains("\"failsafe\": \"interrupt\""));
}

#[test]
fn bad_input_is_refused_before_connecting() {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let run = |args: &[&str]| {
        let o = Command::new(fls()).arg("fly").args(args).output().unwrap();
        (o.status.code(), text(&o))
    };
    let t = traj.to_str().unwrap();
    // Port 9 on loopback: nothing listens, and nothing is contacted since every case fails first.
    for (connect, needle) in [
        ("tcp:127.0.0.1", "HOST:PORT"),
        ("carrier-pigeon:1:2", "unknown scheme"),
        ("serial:/dev/ttyAMA0:fast", "baud"),
        ("udpin:127.0.0.1:99999", "port"),
    ] {
        let (code, msg) = run(&["--connect", connect, "--trajectory", t]);
        assert_eq!(code, Some(2), "{connect}: {msg}");
        assert!(msg.contains(needle) && msg.contains("--connect"), "{connect}: {msg}");
    }
    let (code, msg) = run(&["--connect", "tcp:127.0.0.1:9", "--trajectory", "/nonexistent/N.json"]);
    assert_eq!(code, Some(2), "{msg}");
    assert!(msg.contains("/nonexistent/N.json"), "{msg}");
    let broken = dir.path().join("broken.json");
    std::fs::write(&broken, "{\"fps\": 30, \"segments\": [").unwrap();
    let (code, msg) = run(&["--connect", "tcp:127.0.0.1:9", "--trajectory", broken.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{msg}");
    // Too fast: the N planned at 15 m/s.
    let fast = dir.path().join("fast.json");
    let s = Command::new(fls())
        .args(["plan", "N", "--speed", "15", "--accel", "0", "-o"])
        .arg(&fast)
        .output()
        .unwrap();
    if s.status.success() {
        let (code, msg) = run(&["--connect", "tcp:127.0.0.1:9", "--trajectory", fast.to_str().unwrap()]);
        assert_eq!(code, Some(2), "{msg}");
        assert!(msg.contains("m/s"), "{msg}");
    }
    // Out of the flight volume: a 2 m tall letter.
    let tall = dir.path().join("tall.json");
    let s = Command::new(fls())
        .args(["plan", "N", "--height", "2", "--speed", "0.25", "--accel", "0", "-o"])
        .arg(&tall)
        .output()
        .unwrap();
    assert!(s.status.success(), "{}", text(&s));
    let (code, msg) = run(&["--connect", "tcp:127.0.0.1:9", "--trajectory", tall.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{msg}");
    assert!(msg.contains("--max-altitude"), "{msg}");
    let (code, msg) = run(&["--connect", "tcp:127.0.0.1:9", "--trajectory", t, "--position-source", "shm:"]);
    assert_eq!(code, Some(2), "{msg}");
    for (flag, value) in [("--led-color", "255,0"), ("--led-brightness", "1.5"), ("--led", "neon")] {
        let (code, msg) = run(&["--connect", "tcp:127.0.0.1:9", "--trajectory", t, flag, value]);
        assert_eq!(code, Some(2), "{flag} {value}: {msg}");
    }
    let (code, msg) = run(&["--connect", "tcp:127.0.0.1:9", "--trajectory", t, "--dry-run"]);
    assert_eq!(code, Some(0), "{msg}");
    assert!(msg.contains("setpoints"), "{msg}");
}

/// The independent peer must be there: a missing pymavlink fails the test (scripts/test installs
/// it), it never skips silently.
fn pymavlink() -> bool {
    let ok = Command::new("python3").args(["-c", "import pymavlink"]).status().is_ok_and(|s| s.success());
    assert!(ok, "pymavlink is missing: run scripts/test, or `python3 -m pip install pymavlink`");
    ok
}

#[test]
fn pymavlink_drives_sim_serve_and_decodes_what_fly_sends() {
    if !pymavlink() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // 1. pymavlink (the shared checks' peer) flies `fls sim serve`: GUIDED, takeoff refused while
    // disarmed, arm, takeoff to 1 m, land, disarm.
    let (sim, port) = serve(dir.path(), &["--seed", "2"]);
    // As the acceptance check does: the peer arms at once, so let the autopilot's EKF align first
    // (1.5 s after boot; ArduCopter SITL takes 5.7 s).
    std::thread::sleep(Duration::from_secs(2));
    let peer = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/mav_peer.py");
    let o = Command::new("python3").arg(&peer).arg(format!("tcp:127.0.0.1:{port}")).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    drop(sim);
    // 2. Everything `fls fly` sent and received, decoded by pymavlink from its .tlog.
    let traj = plan_n(dir.path());
    let (_sim, port) = serve(dir.path(), &[]);
    let log = dir.path().join("fly");
    let child = fly(dir.path(), port, &traj, &["--repeat", "1", "--log", log.to_str().unwrap()]);
    std::thread::sleep(Duration::from_secs(11));
    let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    let out = wait(child, Duration::from_secs(40));
    assert!(text(&out).contains("landed"), "{}", text(&out));
    let script = r#"
import sys
from pymavlink import mavutil
m = mavutil.mavlink_connection(sys.argv[1], dialect="ardupilotmega")
seen = {}
bad = 0
accel = 0
while True:
    msg = m.recv_match()
    if msg is None:
        break
    t = msg.get_type()
    if t == "BAD_DATA":
        bad += 1
        continue
    if msg.get_srcComponent() == 191:
        seen[t] = seen.get(t, 0) + 1
        if t == "SET_POSITION_TARGET_LOCAL_NED":
            # fls plan's exact profile carries its acceleration: position + velocity + acceleration,
            # yaw commanded (2048).
            assert msg.type_mask == 0b100000000000 and msg.coordinate_frame == 1, msg
            accel += abs(msg.afx) + abs(msg.afy) + abs(msg.afz) > 1e-3
        if t == "ODOMETRY":
            assert msg.frame_id == 20 and msg.child_frame_id == 12, msg
need = {"HEARTBEAT", "ODOMETRY", "SET_POSITION_TARGET_LOCAL_NED", "COMMAND_LONG", "SET_GPS_GLOBAL_ORIGIN", "PARAM_REQUEST_READ"}
missing = need - set(seen)
print(sorted(seen.items()), "bad", bad, "with acceleration", accel)
sys.exit(1 if missing or bad or accel < 10 else 0)
"#;
    let o = Command::new("python3").args(["-c", script]).arg(log.join("mavlink.tlog")).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn sim_serve_skips_garbage_and_keeps_serving() {
    use std::io::{Read, Write};
    let dir = tempfile::tempdir().unwrap();
    let (mut sim, port) = serve(dir.path(), &[]);
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    // Random-looking bytes with false start bytes (0xFD, 0xFE) and a frame with a broken CRC.
    let mut junk: Vec<u8> = (0..4000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
    junk.extend([0xFD, 0x09, 0, 0, 0, 1, 1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 0xAA, 0xBB]);
    s.write_all(&junk).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut frames = fls_offboard::link::FrameReader::new(s.try_clone().unwrap());
    let t0 = Instant::now();
    let mut heartbeats = 0;
    while heartbeats < 2 && t0.elapsed() < Duration::from_secs(5) {
        if let Ok((_, fls_mavlink::ardupilot::MavMessage::HEARTBEAT(_))) = frames.next_frame() {
            heartbeats += 1;
        }
    }
    assert_eq!(heartbeats, 2, "the server kept sending heartbeats after the garbage");
    let mut buf = [0u8; 1];
    assert!(s.read(&mut buf).is_ok());
    assert!(sim.0.try_wait().unwrap().is_none(), "sim serve is still running");
}
