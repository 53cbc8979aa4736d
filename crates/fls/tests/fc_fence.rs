//! The flight controller's geofence from the drawing (issue 28), against `fls sim serve` over TCP:
//! `fls fly` sets ArduCopter's circle and ceiling from the flight's box before arming and puts the
//! vehicle's values back after landing (read back over MAVLink's parameter protocol); and a flight
//! that leaves the flight controller's fence is landed by the flight controller, the summary naming
//! the breach. Real time: each flight takes 20–40 s.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{fls, plan_n, text, Kill};

use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use fls_offboard::budget::{LinkNeeds, LinkPlan};
use fls_offboard::flight_record::{Ending, LogFolder};
use fls_offboard::led::LogLed;
use fls_offboard::link::Address;
use fls_offboard::mavlink_vehicle::{LinkConfig, MavlinkVehicle};
use fls_offboard::sortie::{Craft, Progress, Sortie};
use fls_offboard::tracking::Levers;
use fls_offboard::MissionConfig;

/// `fls sim serve` on a free port, its event log in `dir/sim`.
fn serve(dir: &Path) -> (Kill, u16) {
    common::sim_serve(|c| {
        c.args(["--seed", "1", "--shm"]).arg(dir.join("shm")).arg("--out").arg(dir.join("sim"));
    })
}

/// The `FENCE_*` values the vehicle holds now, read over a fresh MAVLink link (PARAM_REQUEST_READ).
fn fence_params(port: u16) -> Vec<(String, f64)> {
    let address = Address::parse(&format!("tcp:127.0.0.1:{port}")).unwrap();
    let v = MavlinkVehicle::connect(&address, LinkConfig::default(), None, Box::new(LogLed::default()), None)
        .unwrap();
    let names =
        ["FENCE_ENABLE", "FENCE_TYPE", "FENCE_ACTION", "FENCE_RADIUS", "FENCE_ALT_MAX", "FENCE_MARGIN"];
    let got = names
        .iter()
        .map(|n| (n.to_string(), v.read_param_as(n, 5.0).unwrap_or_else(|| panic!("{n} not read"))))
        .collect();
    let _ = v.close();
    got
}

/// The drone's own values (fls_v5.3.params): the fence off, FENCE_TYPE 7, a 300 m circle, 2 m margin.
const DRONE_FENCE: [(&str, f64); 6] = [
    ("FENCE_ENABLE", 0.0),
    ("FENCE_TYPE", 7.0),
    ("FENCE_ACTION", 1.0),
    ("FENCE_RADIUS", 300.0),
    ("FENCE_ALT_MAX", 100.0),
    ("FENCE_MARGIN", 2.0),
];

fn events(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("sim/events.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn fls_fly_sets_the_fence_from_the_drawing_and_puts_the_vehicles_values_back() {
    let dir = tempfile::tempdir().unwrap();
    let traj = plan_n(dir.path());
    let (_sim, port) = serve(dir.path());
    let log = dir.path().join("fly");
    let child = Command::new(fls())
        .args(["fly", "--connect", &format!("tcp:127.0.0.1:{port}"), "--repeat", "1", "--trajectory"])
        .arg(&traj)
        .arg("--position-source")
        .arg(format!("shm:{}", dir.path().join("shm").display()))
        .arg("-o")
        .arg(&log)
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = common::wait_output(child, Duration::from_secs(120));
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("the flight controller's fence: circle"), "{}", text(&out));
    let s = common::summary(&log);
    let fence = &s["fc_fence"];
    let (radius, alt_max) = (fence["radius_m"].as_f64().unwrap(), fence["alt_max_m"].as_f64().unwrap());
    // N is 0.6 m across at 1.6 m hover (DESIGN §5), the box grown by the default 0.5 m margin: a
    // circle of about a metre and a half, a ceiling above the letter's top, both over the 0.2 m margin.
    assert!((0.8..3.0).contains(&radius), "{fence}");
    assert!((2.0..4.0).contains(&alt_max), "{fence}");
    assert_eq!((fence["fence_type"].as_u64(), fence["action"].as_u64()), (Some(3), Some(2)), "{fence}");
    assert!(fence["breach"].is_null(), "{fence}");
    let set: Vec<(&str, f64, f64)> = fence["set"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["name"].as_str().unwrap(), c["old"].as_f64().unwrap(), c["new"].as_f64().unwrap()))
        .collect();
    assert_eq!(set.last().map(|c| (c.0, c.2)), Some(("FENCE_ENABLE", 1.0)), "enabled last: {set:?}");
    for (name, old) in DRONE_FENCE {
        assert!(set.iter().any(|c| c.0 == name && c.1 == old), "{name}: {set:?}");
    }
    // The simulated ArduCopter armed with the fence on and was given its own values after the disarm.
    let ev = events(dir.path());
    let at = |pred: &dyn Fn(&serde_json::Value) -> bool| ev.iter().position(pred);
    let enabled =
        at(&|e| e["event"] == "param_set" && e["name"] == "FENCE_ENABLE" && e["value"] == 1.0).unwrap();
    let armed = at(&|e| e["event"] == "armed").unwrap();
    let disarmed = at(&|e| e["event"] == "disarmed").unwrap();
    let disabled =
        at(&|e| e["event"] == "param_set" && e["name"] == "FENCE_ENABLE" && e["value"] == 0.0).unwrap();
    assert!(enabled < armed && disarmed < disabled, "{enabled} {armed} {disarmed} {disabled}");
    assert!(!ev.iter().any(|e| e["event"] == "fence_breach"), "the letter stays inside its own fence");
    // And it holds them now, read back over MAVLink.
    let now = fence_params(port);
    for ((name, want), (got_name, got)) in DRONE_FENCE.iter().zip(&now) {
        assert_eq!((name, *want), (&got_name.as_str(), *got), "{now:?}");
    }
}

#[test]
fn a_flight_that_leaves_the_flight_controllers_fence_is_landed_by_it_and_the_summary_says_so() {
    // The flight controller's circle is made smaller than fls's own box (a test-only setting of the
    // library), so the flight controller's fence is the one that acts.
    let dir = tempfile::tempdir().unwrap();
    let traj_path = plan_n(dir.path());
    let trajectory = fls_lab::files::read_trajectory(&traj_path).unwrap();
    let (_sim, port) = serve(dir.path());
    let connect = format!("tcp:127.0.0.1:{port}");
    let address = Address::parse(&connect).unwrap();
    let needs =
        LinkNeeds { forwards_positions: false, ekf_uses_external_velocity: false, setpoint_rate_hz: 30.0 };
    let craft = Craft {
        connect: connect.clone(),
        address: address.clone(),
        trajectory_name: "N.json".into(),
        trajectory,
        source: None,
        camera: None,
        led: Box::new(LogLed::default()),
        link: LinkPlan::choose(&address, &needs).unwrap(),
    };
    let mission = MissionConfig { repeat: 1, fc_fence_radius_m: Some(0.1), ..MissionConfig::default() };
    let heard = Mutex::new(Vec::new());
    let progress = |p: Progress| heard.lock().unwrap().push(p.to_string());
    let interrupt = Arc::new(AtomicBool::new(false));
    let levers = Levers::default();
    let log = dir.path().join("fly");
    let sortie = Sortie {
        mission: &mission,
        levers: &levers,
        log: LogFolder::open(Some(&log)).unwrap(),
        interrupt: &interrupt,
        progress: &progress,
    };
    let ending = sortie.fly(vec![craft]).unwrap();
    let heard = heard.into_inner().unwrap().join("\n");
    let said = format!("{ending:?}");
    assert!(matches!(ending, Ending::Failsafe(_)), "{said}\n{heard}");
    assert!(said.contains("flight-controller failsafe") && said.contains("Circle fence breached"), "{said}");
    let s = common::summary(&log);
    assert_eq!(s["failsafe"], "flight_controller", "{s}");
    assert_eq!(s["landed"], true, "{s}");
    // N is 0.4 m wide above its takeoff spot: it reaches 0.2 m from home.
    assert_eq!(
        (s["fc_fence"]["radius_m"].as_f64(), s["fc_fence"]["margin_m"].as_f64()),
        (Some(0.1), Some(0.05)),
        "{s}"
    );
    assert_eq!(s["fc_fence"]["breach"], "Circle fence breached", "{s}");
    assert!(s["error"].as_str().unwrap().contains("switched to LAND on its own"), "{s}");
    assert!(s["statustext"].as_array().unwrap().iter().any(|t| t == "Circle fence breached"), "{s}");
    // The simulated ArduCopter breached its circle in the air and landed itself.
    let ev = events(dir.path());
    let breach = ev.iter().find(|e| e["event"] == "fence_breach").expect("a fence breach");
    assert_eq!((breach["fences"].as_str(), breach["action"].as_str()), (Some("Circle fence"), Some("land")));
    assert!(breach["from_home_m"].as_f64().unwrap() >= 0.1, "{breach}");
    assert!(ev.iter().any(|e| e["event"] == "mode" && e["to"] == "LAND"), "LAND");
    assert!(heard.contains("parameters put back"), "{heard}");
    assert_eq!(fence_params(port)[0], ("FENCE_ENABLE".to_string(), 0.0));
}

#[test]
fn sim_serve_refuses_to_arm_with_the_drones_fence_margin_around_a_letter_sized_circle() {
    // What fls must avoid: the drone's FENCE_MARGIN 2 m with a 1 m circle fails ArduCopter's
    // pre-arm check (AC_Fence.cpp `pre_arm_check_circle`), hence FENCE_MARGIN 0.2 for the flight.
    let dir = tempfile::tempdir().unwrap();
    let (_sim, port) = serve(dir.path());
    let address = Address::parse(&format!("tcp:127.0.0.1:{port}")).unwrap();
    let mut v =
        MavlinkVehicle::connect(&address, LinkConfig::default(), None, Box::new(LogLed::default()), None)
            .unwrap();
    v.prepare_interruptible(&AtomicBool::new(false)).unwrap();
    let set = [("FENCE_RADIUS", 1.0), ("FENCE_TYPE", 3.0), ("FENCE_ENABLE", 1.0)];
    fls_offboard::mavlink_vehicle::AppliedTuning::apply(&v, &set).unwrap();
    use fls_core::vehicle::{FlightMode, Vehicle};
    v.set_mode(FlightMode::Guided).unwrap();
    assert!(v.arm().is_err(), "armed with FENCE_MARGIN 2 > FENCE_RADIUS 1");
    std::thread::sleep(Duration::from_millis(300));
    let texts = v.statustexts();
    // 53 characters: a STATUSTEXT holds 50 (ArduPilot's check_failed formats into 50 + 1 and cuts
    // the rest; sim serve sends the rest as a second chunk).
    assert!(
        texts.iter().any(|t| t.starts_with("Arm: Circle FENCE_MARGIN is greater than FENCE_RAD")),
        "{texts:?}"
    );
    // With the margin fls sets, it arms.
    v.set_param("FENCE_MARGIN", 0.2, 3.0).unwrap();
    assert!(v.arm().is_ok(), "{:?}", v.statustexts());
    let _ = v.close();
}
