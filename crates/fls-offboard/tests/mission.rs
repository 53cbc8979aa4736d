//! The mission runner against a small kinematic mock vehicle: a first-order position follower with
//! scripted battery, localization blackouts, arming failures and a stuck takeoff.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use fls_core::flight_log::{FlightRow, Phase};
use fls_core::frames::ned_from_letter;
use fls_core::vehicle::{FlightMode, LedCommand, NedSetpoint, Vehicle, VehicleState};
use fls_core::{Fragment, SegmentState, Trajectory, TrajectoryMeta};
use fls_offboard::{summarize, Failsafe, Localization, MissionConfig, MissionRunner, RunContext};
use nalgebra::{Point3, Vector3};

#[derive(Debug, thiserror::Error)]
#[error("mock: {0}")]
struct MockError(&'static str);

/// Kinematic mock: in GUIDED it follows the setpoint with velocity feed-forward and a first-order
/// lag (time constant 0.1 s); TAKEOFF climbs at 0.5 m/s; LAND descends at 0.5 m/s and disarms on
/// the floor. Position fixes arrive at 120 Hz except during the blackout.
struct Mock {
    time_s: f64,
    armed: bool,
    mode: FlightMode,
    pos: Point3<f64>,
    sp: Option<NedSetpoint>,
    takeoff_alt: Option<f64>,
    landed: bool,
    battery: Box<dyn Fn(f64) -> f64>,
    blackout: Option<(f64, f64)>,
    last_fix_s: Option<f64>,
    arm_failures: u32,
    takeoff_stuck: bool,
    /// The climb stops at this height, m (a takeoff that rises but never reaches its altitude).
    takeoff_ceiling_m: Option<f64>,
    /// The clock never advances (a broken vehicle): the runner must still finish.
    frozen: bool,
    /// From this vehicle time on, it flies east at 2 m/s whatever it is told (a fly-away).
    flyaway_from_s: Option<f64>,
    /// (time, setpoint, LED on when sent)
    sent: Vec<(f64, NedSetpoint, bool)>,
    led: LedCommand,
    led_changes: Vec<(f64, LedCommand)>,
}

impl Mock {
    fn new() -> Self {
        Self {
            time_s: 100.0, // the vehicle clock need not start at 0
            armed: false,
            mode: FlightMode::Disarmed,
            pos: Point3::new(0.0, 0.0, 0.0),
            sp: None,
            takeoff_alt: None,
            landed: true,
            battery: Box::new(|_| 8.2),
            blackout: None,
            last_fix_s: None,
            arm_failures: 0,
            takeoff_stuck: false,
            takeoff_ceiling_m: None,
            frozen: false,
            flyaway_from_s: None,
            sent: Vec::new(),
            led: LedCommand::OFF,
            led_changes: Vec::new(),
        }
    }

    fn step(&mut self, dt: f64) {
        let t = self.time_s;
        let dark = self.blackout.is_some_and(|(s, d)| t >= 100.0 + s && t < 100.0 + s + d);
        if !dark {
            self.last_fix_s = Some(t);
        }
        if !self.armed {
            return;
        }
        match self.mode {
            FlightMode::Land => {
                self.pos.z += 0.5 * dt;
                if self.pos.z >= 0.0 {
                    self.pos.z = 0.0;
                    self.landed = true;
                    self.armed = false;
                    self.mode = FlightMode::Disarmed;
                }
            }
            FlightMode::Guided if self.flyaway_from_s.is_some_and(|f| t >= f) => {
                self.pos.y += 2.0 * dt;
            }
            FlightMode::Guided => {
                if let Some(sp) = self.sp {
                    let v = sp.velocity_mps + (sp.position_m - self.pos) / 0.1;
                    self.pos += v * dt;
                } else if let Some(alt) = self.takeoff_alt {
                    let top = self.takeoff_ceiling_m.map_or(alt, |c| c.min(alt));
                    if !self.takeoff_stuck && -self.pos.z < top {
                        self.pos.z = (self.pos.z - 0.5 * dt).max(-top);
                        self.landed = false;
                    }
                }
            }
            _ => {}
        }
    }
}

impl Vehicle for Mock {
    type Error = MockError;
    fn arm(&mut self) -> Result<(), MockError> {
        if self.mode != FlightMode::Guided {
            return Err(MockError("arm outside GUIDED"));
        }
        if self.arm_failures > 0 {
            self.arm_failures -= 1;
            return Err(MockError("prearm check failed"));
        }
        self.armed = true;
        Ok(())
    }
    fn set_mode(&mut self, mode: FlightMode) -> Result<(), MockError> {
        self.mode = mode;
        Ok(())
    }
    fn takeoff(&mut self, altitude_m: f64) -> Result<(), MockError> {
        self.takeoff_alt = Some(altitude_m);
        Ok(())
    }
    fn send_setpoint(&mut self, setpoint: &NedSetpoint) -> Result<(), MockError> {
        self.sp = Some(*setpoint);
        self.sent.push((self.time_s, *setpoint, self.led.on));
        Ok(())
    }
    fn land(&mut self) -> Result<(), MockError> {
        self.mode = FlightMode::Land;
        Ok(())
    }
    fn set_led(&mut self, led: LedCommand) -> Result<(), MockError> {
        self.led = led;
        self.led_changes.push((self.time_s, led));
        Ok(())
    }
    fn state(&mut self) -> Result<VehicleState, MockError> {
        Ok(VehicleState {
            time_s: self.time_s,
            armed: self.armed,
            mode: self.mode,
            // The estimate is 1 mm off the truth, so the log shows which is which.
            position_ned_m: self.pos + Vector3::new(0.001, 0.0, 0.0),
            velocity_ned_mps: Vector3::zeros(),
            true_position_ned_m: Some(self.pos),
            battery_v: (self.battery)(self.time_s - 100.0),
            battery_cells: 2,
            position_estimate_age_s: self.last_fix_s.map(|f| self.time_s - f),
            landed: self.landed,
        })
    }
    fn wait_until(&mut self, time_s: f64) -> Result<(), MockError> {
        assert!(time_s >= self.time_s - 1e-9, "time went backwards: {time_s} < {}", self.time_s);
        if self.frozen {
            return Ok(());
        }
        while self.time_s < time_s {
            let dt = (time_s - self.time_s).min(1.0 / 1000.0);
            self.step(dt);
            self.time_s += dt;
        }
        Ok(())
    }
}

/// A small letter: LIT up, DARK across, LIT down, RETURN back, at 30 fps.
fn small_letter() -> Trajectory {
    let fps = 30.0;
    let tau = 1.0 / fps;
    let line = |from: Point3<f64>, to: Point3<f64>, n: usize, state| {
        let positions: Vec<Point3<f64>> =
            (1..=n).map(|i| from + (to - from) * (i as f64 / n as f64)).collect();
        let v = (to - from) / (n as f64 * tau);
        Fragment { state, velocities: vec![v; n], positions, accelerations: None }
    };
    let (a, b, c, d) = (
        Point3::new(-0.2, 0.0, 0.0),
        Point3::new(-0.2, 0.0, 0.6),
        Point3::new(0.2, 0.0, 0.6),
        Point3::new(0.2, 0.0, 0.0),
    );
    Trajectory {
        fps,
        reference_duration_s: 0.0,
        start_position: a,
        fragments: vec![
            line(a, b, 45, SegmentState::Lit),
            line(b, c, 30, SegmentState::Dark),
            line(c, d, 45, SegmentState::Lit),
            line(d, a, 40, SegmentState::Return),
        ],
        meta: TrajectoryMeta { letter: Some("U".into()), ..Default::default() },
    }
}

fn golden_n() -> Trajectory {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/N_0.4x0.6m_fps30_speed0.75_accel0.1.json");
    Trajectory::read_reference_file(&p).unwrap()
}

fn phases(rows: &[FlightRow]) -> Vec<Phase> {
    let mut v: Vec<Phase> = Vec::new();
    for r in rows {
        if v.last() != Some(&r.phase) {
            v.push(r.phase);
        }
    }
    v
}

/// The largest step between consecutive setpoints of the trajectory as flown (start → first, each
/// consecutive pair, and the RETURN's end → the first setpoint of the next pass).
fn trajectory_max_step(t: &Trajectory) -> f64 {
    let pts = t.all_points();
    let mut m = pts.windows(2).map(|w| (w[1] - w[0]).norm()).fold(0.0, f64::max);
    m = m.max((pts[1] - pts[pts.len() - 1]).norm());
    m
}

fn fly(t: &Trajectory, mock: &mut Mock, cfg: MissionConfig) -> fls_offboard::MissionReport {
    MissionRunner::new(cfg).fly(mock, t).unwrap()
}

#[test]
fn nominal_mission_flies_the_reference_procedure() {
    let t = small_letter();
    let mut mock = Mock::new();
    let cfg = MissionConfig::default();
    let r = fly(&t, &mut mock, cfg.clone());
    assert!(r.landed && r.failsafe.is_none() && r.error.is_none(), "{r:?}");
    assert_eq!(r.passes_completed, 3);
    use Phase::*;
    assert_eq!(phases(&r.rows), vec![Ground, Takeoff, Approach, Hold, Trajectory, Return, Land, Ground]);

    // Logged from before arming until after the disarm, at the log rate.
    let (first, last) = (&r.rows[0], r.rows.last().unwrap());
    assert_eq!((first.mode.as_str(), first.t_s), ("DISARMED", 0.0));
    assert_eq!(last.mode, "DISARMED");
    assert!(!mock.armed && mock.landed);
    for w in r.rows.windows(2) {
        assert!((w[1].t_s - w[0].t_s - 1.0 / 120.0).abs() < 1e-9, "uneven ticks at {}", w[0].t_s);
    }

    // Pass numbering: 1, 2, 3 in order during the trajectory phase, 0 elsewhere.
    let mut passes: Vec<u32> = Vec::new();
    for row in &r.rows {
        if row.phase == Trajectory {
            assert!(row.pass >= 1);
            if passes.last() != Some(&row.pass) {
                passes.push(row.pass);
            }
        } else {
            assert_eq!(row.pass, 0, "pass outside trajectory at {}", row.t_s);
        }
    }
    assert_eq!(passes, vec![1, 2, 3]);

    // Pass durations: the last pass has no RETURN fragment.
    let tau = t.tau_s();
    let span = |p: u32| {
        let ts: Vec<f64> = r.rows.iter().filter(|row| row.pass == p).map(|row| row.t_s).collect();
        ts[ts.len() - 1] - ts[0]
    };
    let n = t.setpoint_count() as f64;
    let n_return = t.fragments[3].positions.len() as f64;
    assert!((span(1) - n * tau).abs() <= 1.0 / 120.0 + 1e-9, "pass 1 lasts {}", span(1));
    assert!((span(3) - (n - n_return) * tau).abs() <= 1.0 / 120.0 + 1e-9, "pass 3 lasts {}", span(3));
    assert!((r.illumination_s - (n - n_return) * tau).abs() < 1e-12);

    // The setpoints of the passes: exactly the trajectory's, 3 × all minus one RETURN, each k·τ
    // apart, converted with ned_from_letter; the LED on exactly for the LIT ones.
    let pass1_start = mock
        .sent
        .iter()
        .position(|(_, sp, _)| sp.position_m == ned_from_letter(&t.fragments[0].positions[0], 1.0))
        .unwrap();
    let flown: Vec<_> = t.setpoints().collect();
    let mut expected = Vec::new();
    for pass in 1..=3 {
        for s in &flown {
            if !(pass == 3 && s.state == SegmentState::Return) {
                expected.push(*s);
            }
        }
    }
    let sent = &mock.sent[pass1_start..pass1_start + expected.len()];
    let t_first = sent[0].0;
    for (k, ((time, sp, led), want)) in sent.iter().zip(&expected).enumerate() {
        assert_eq!(sp.position_m, ned_from_letter(&want.position, 1.0), "setpoint {k}");
        assert!((time - t_first - k as f64 * tau).abs() < 1e-9, "setpoint {k} at {time}");
        assert_eq!(*led, want.state == SegmentState::Lit, "LED at setpoint {k} ({:?})", want.state);
    }
    // After the passes nothing is lit, and the LED was white when on.
    assert!(mock.sent[pass1_start + expected.len()..].iter().all(|(_, _, led)| !led));
    assert!(mock.sent[..pass1_start].iter().all(|(_, _, led)| !led));
    assert!(mock.led_changes.iter().filter(|(_, l)| l.on).all(|(_, l)| *l == LedCommand::WHITE));
    // Rows with the LED on show a lit setpoint.
    let lit = t.lit_points();
    for row in r.rows.iter().filter(|row| row.led == 1) {
        assert_eq!(row.phase, Trajectory);
        assert!(lit.contains(&Point3::new(row.sp_x_m, row.sp_y_m, row.sp_z_m)), "row at {}", row.t_s);
    }
    let lit_s = t.lit_duration_s();
    assert!((r.led_on_s - 3.0 * lit_s).abs() < 3.0 * 2.0 / 120.0, "LED on {} s", r.led_on_s);

    // The stream never jumps: no step larger than the trajectory's own or the approach's.
    let approach_bound = 1.5 * (t.start_position - Point3::new(0.0, 0.0, 0.0)).norm() * tau / cfg.approach_s;
    let bound = trajectory_max_step(&t).max(approach_bound) + 1e-9;
    assert!(r.max_setpoint_step_m <= bound, "{} > {bound}", r.max_setpoint_step_m);
    for w in mock.sent.windows(2) {
        assert!((w[1].1.position_m - w[0].1.position_m).norm() <= bound);
    }

    // True and estimated positions are both logged, in the letter frame (estimate 1 mm north = +y).
    let hold = r.rows.iter().rfind(|row| row.phase == Hold).unwrap();
    assert!((hold.est_y_m - hold.y_m - 0.001).abs() < 1e-12);
    assert!((hold.x_m - t.start_position.x).abs() < 0.01 && hold.z_m.abs() < 0.01, "{hold:?}");
}

#[test]
fn golden_n_summary_has_small_delta_traj() {
    let t = golden_n();
    let mut mock = Mock::new();
    let r = fly(&t, &mut mock, MissionConfig::default());
    assert!(r.landed && r.failsafe.is_none(), "{r:?}");
    let ctx = RunContext {
        letter: "N".into(),
        seed: 1,
        localization: Localization::Truth,
        pipeline: None,
        levers: vec![],
    };
    let s = summarize(&r, &t, &ctx);
    let json = serde_json::to_value(&s).unwrap();
    for key in [
        "letter",
        "delta_traj_mm",
        "delta_traj_lit_mm",
        "illumination_s",
        "flight_s",
        "repeats",
        "landed",
        "failsafe",
        "seed",
        "localization",
        "planner",
    ] {
        assert!(json.get(key).is_some(), "summary lacks {key}: {json}");
    }
    assert_eq!(json["failsafe"], serde_json::Value::Null);
    assert_eq!(json["localization"], "truth");
    assert_eq!(json["landed"], true);
    let (paper, lit) = (s.delta_traj_mm.unwrap(), s.delta_traj_lit_mm.unwrap());
    // The mock follows with velocity feed-forward, so it tracks to well under a centimetre.
    assert!(paper > 0.0 && paper < 10.0 && lit > 0.0 && lit < 10.0, "{paper} {lit}");
    assert!((s.illumination_s - 14.9).abs() < 0.05, "{}", s.illumination_s);
    assert!(s.flight_s > 3.0 * 18.0, "{}", s.flight_s);
    let span = r.rows.last().unwrap().t_s - r.rows[0].t_s;
    assert!(r.rows.len() as f64 >= 100.0 * span);

    // One writer for every summary: the trajectory window and a real flight's record are typed
    // fields, written at the top level with the keys sorted, and read back as they were.
    let mut s = s;
    let window = fls_offboard::summary::trajectory_window_s(&r.rows).unwrap();
    let in_window: Vec<f64> =
        r.rows.iter().filter(|row| row.phase == Phase::Trajectory).map(|row| row.t_s).collect();
    assert_eq!(window, [in_window[0], *in_window.last().unwrap()]);
    s.trajectory_window_s = Some(window);
    s.flown = Some(fls_offboard::summary::FlownRecord {
        positions: "as the flight controller reports them".into(),
        true_positions: false,
        delta_traj_estimate_mm: Some(12.5),
        delta_traj_estimate_lit_mm: None,
        statustext: vec!["EKF3 IMU0 origin set".into()],
        start_unix_s: 1.7e9,
        fc_params_set: vec![fls_offboard::summary::ParamChange {
            name: "PSC_POSXY_P".into(),
            old: 1.5,
            new: 2.0,
        }],
        fc_fence: None,
        link: Some(fls_offboard::summary::LinkRecord {
            baud: Some(115_200),
            position: Some("VISION_POSITION_ESTIMATE".into()),
            position_rate_hz: 120.0,
            position_budget_bps: Some(6093.0),
            telemetry_rate_hz: 50.0,
            truth_rate_hz: 10.0,
            up_bps: 7251.0,
            down_bps: 6051.0,
        }),
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("summary.json");
    fls_offboard::summary::write_summary(&path, &s).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(value["fc_params_set"][0]["new"], 2.0);
    assert_eq!(value["trajectory_window_s"][1], window[1]);
    let keys: Vec<&String> = value.as_object().unwrap().keys().collect();
    let mut sorted = keys.clone();
    sorted.sort();
    assert_eq!(keys, sorted);
    let back: fls_offboard::summary::RunSummary = serde_json::from_str(&text).unwrap();
    assert_eq!(back, s);
    assert!(!dir.path().join("summary.json.tmp").exists());

    // A good flight's verdict is `ok`; one whose Δ_Traj is over 100 mm is implausible, and a
    // flight that flew all its passes and landed is then a failure, not a success.
    use fls_offboard::flight_record::Ending;
    assert_eq!(s.verdict.as_deref(), Some("ok"));
    assert_eq!(value["verdict"], "ok");
    let flown = || Ending::Flown("flew 3 pass(es) and landed".into());
    assert_eq!(flown().judged(std::slice::from_ref(&s)), flown());
    let off = fls_offboard::summary::RunSummary {
        delta_traj_mm: Some(799.5),
        verdict: fls_offboard::summary::verdict_of(Some(799.5)),
        ..s.clone()
    };
    assert_eq!(off.verdict.as_deref(), Some("implausible"));
    match flown().judged(&[s.clone(), off]) {
        Ending::Failed(m) => assert!(m.starts_with("implausible flight: FLS 2: Δ_Traj 800 mm"), "{m}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(fls_offboard::summary::verdict_of(None), None);
}

#[test]
fn same_vehicle_same_log() {
    let t = small_letter();
    let a = fly(&t, &mut Mock::new(), MissionConfig::default());
    let b = fly(&t, &mut Mock::new(), MissionConfig::default());
    assert_eq!(a.rows, b.rows);
}

fn assert_landed_with(r: &fls_offboard::MissionReport, mock: &Mock, want: Failsafe) {
    assert_eq!(r.failsafe, Some(want), "{:?}", r.failsafe);
    assert!(r.landed, "not landed");
    assert!(!mock.armed && mock.landed);
    let p = phases(&r.rows);
    assert_eq!(&p[p.len() - 2..], &[Phase::Land, Phase::Ground], "{p:?}");
    // The LED is off once the failsafe fires.
    assert!(r.rows.iter().filter(|row| row.phase == Phase::Land).all(|row| row.led == 0));
    assert!(!mock.led.on);
}

#[test]
fn low_battery_lands_with_failsafe_battery() {
    let t = small_letter();
    let mut mock = Mock::new();
    // 3.65 V per cell from t = 12 s on; a single 0.1 s dip at t = 9 s must not count.
    mock.battery = Box::new(|t| if t >= 12.0 || (9.0..9.1).contains(&t) { 7.3 } else { 8.0 });
    let r = fly(&t, &mut mock, MissionConfig::default());
    assert_landed_with(&r, &mock, Failsafe::Battery);
    let land = r.rows.iter().find(|row| row.phase == Phase::Land).unwrap();
    assert!(land.t_s >= 12.5 && land.t_s < 12.5 + 0.02, "landing began at {}", land.t_s);
    assert!(r.passes_completed < 3);
}

#[test]
fn localization_blackout_lands_with_failsafe_localization() {
    let t = small_letter();
    let mut mock = Mock::new();
    mock.blackout = Some((15.0, 2.0));
    let r = fly(&t, &mut mock, MissionConfig::default());
    assert_landed_with(&r, &mock, Failsafe::Localization);
    let land = r.rows.iter().find(|row| row.phase == Phase::Land).unwrap();
    assert!(land.t_s > 16.0 && land.t_s < 16.05, "landing began at {}", land.t_s);
}

#[test]
fn short_blackout_is_tolerated() {
    let t = small_letter();
    let mut mock = Mock::new();
    mock.blackout = Some((15.0, 0.8));
    let r = fly(&t, &mut mock, MissionConfig::default());
    assert!(r.landed && r.failsafe.is_none(), "{:?}", r.failsafe);
}

#[test]
fn operator_interrupt_lands() {
    let t = small_letter();
    let mut mock = Mock::new();
    let flag = Arc::new(AtomicBool::new(false));
    let setter = flag.clone();
    let r = MissionRunner::new(MissionConfig::default())
        .with_interrupt(flag)
        .with_observer(move |row: &FlightRow| {
            if row.t_s > 11.0 {
                setter.store(true, Ordering::SeqCst);
            }
        })
        .fly(&mut mock, &t)
        .unwrap();
    assert_landed_with(&r, &mock, Failsafe::Interrupt);
}

#[test]
fn arming_is_retried() {
    let t = small_letter();
    let mut mock = Mock::new();
    mock.arm_failures = 2;
    let r = fly(&t, &mut mock, MissionConfig::default());
    assert!(r.landed && r.failsafe.is_none(), "{r:?}");
    assert_eq!(r.arm_attempts, 3);
}

#[test]
fn arming_that_never_succeeds_stays_on_the_ground() {
    let t = small_letter();
    let mut mock = Mock::new();
    mock.arm_failures = 100;
    let r = fly(&t, &mut mock, MissionConfig { arm_attempts: 3, ..Default::default() });
    assert_eq!(r.failsafe, Some(Failsafe::ArmFailed));
    // It never armed: on the ground, but not "landed" (nothing flew).
    assert!(!r.landed && !r.armed);
    assert!(r.rows.iter().all(|row| row.phase == Phase::Ground));
    assert_eq!(r.setpoints_sent, 0);
    assert_eq!(r.flight_s, 0.0);
}

#[test]
fn a_takeoff_whose_estimate_does_not_rise_is_a_position_source_failsafe() {
    let t = small_letter();
    let mut mock = Mock::new();
    mock.takeoff_stuck = true;
    let r = fly(&t, &mut mock, MissionConfig::default());
    assert_eq!(r.failsafe, Some(Failsafe::PositionSource));
    assert!(r.error.as_deref().unwrap().contains("rose 0.00 m in the 1.5 s"), "{:?}", r.error);
    assert!(r.landed && !mock.armed);
    // Caught 1.5 s after the takeoff command, not at the 15 s timeout.
    let takeoff_rows = r.rows.iter().filter(|row| row.phase == Phase::Takeoff).count();
    assert!((takeoff_rows as f64 - 1.5 * 120.0).abs() <= 2.0, "{takeoff_rows}");
}

#[test]
fn an_estimate_that_leaves_the_flights_box_lands_it() {
    let t = small_letter();
    let mut mock = Mock::new();
    // 10 s after the start: after the takeoff, in the approach or the passes.
    mock.flyaway_from_s = Some(110.0);
    let r = fly(&t, &mut mock, MissionConfig::default());
    assert_eq!(r.failsafe, Some(Failsafe::Fence), "{:?} {:?}", r.failsafe, r.error);
    let e = r.error.as_deref().unwrap();
    // East in NED is the letter frame's x.
    assert!(e.contains("left the flight's box: x ="), "{e}");
    assert!(r.landed && !mock.armed);
    // Caught within the margin's worth of flying: 0.5 m at 2 m/s, plus a tick.
    let x_max = r.rows.iter().map(|row| row.x_m).fold(f64::MIN, f64::max);
    let box_x = t.fragments.iter().flat_map(|f| f.positions.iter().map(|p| p.x)).fold(0.0f64, f64::max);
    assert!(x_max <= box_x + 0.5 + 0.05, "{x_max} against {box_x} + 0.5");
    let bad = MissionConfig { fence_margin_m: 0.0, ..Default::default() }.validate().unwrap_err().to_string();
    assert!(bad.contains("fence_margin_m"), "{bad}");
}

#[test]
fn takeoff_that_never_reaches_altitude_times_out_and_lands() {
    let t = small_letter();
    let mut mock = Mock::new();
    mock.takeoff_ceiling_m = Some(0.5);
    let r = fly(&t, &mut mock, MissionConfig { takeoff_timeout_s: 5.0, ..Default::default() });
    assert_eq!(r.failsafe, Some(Failsafe::TakeoffTimeout));
    assert!(r.landed && !mock.armed);
    let takeoff_rows = r.rows.iter().filter(|row| row.phase == Phase::Takeoff).count();
    assert!((takeoff_rows as f64 - 5.0 * 120.0).abs() <= 2.0, "{takeoff_rows}");
}

#[test]
fn a_vehicle_whose_clock_stalls_cannot_hang_the_runner() {
    // Regression guard: waits are bounded by the log schedule, not by the vehicle's clock.
    let t = small_letter();
    let mut mock = Mock::new();
    mock.frozen = true;
    mock.last_fix_s = Some(100.0);
    let r = fly(&t, &mut mock, MissionConfig::default());
    // Its frozen clock freezes its position too: the takeoff check finds it not rising.
    assert_eq!(r.failsafe, Some(Failsafe::PositionSource));
    assert!(!r.landed);
}

#[test]
fn no_position_estimate_before_takeoff_never_arms() {
    let t = small_letter();
    let mut mock = Mock::new();
    mock.blackout = Some((-1.0, 1000.0));
    let r = fly(&t, &mut mock, MissionConfig { preflight_timeout_s: 2.0, ..Default::default() });
    assert_eq!(r.failsafe, Some(Failsafe::Localization));
    // It never armed, so it did not land: it stayed on the ground.
    assert!(!r.landed && !r.armed && r.arm_attempts == 0 && !mock.armed);
}

#[test]
fn invalid_config_is_an_error_before_flight() {
    let t = small_letter();
    let mut mock = Mock::new();
    let e = MissionRunner::new(MissionConfig { takeoff_altitude_m: -1.0, ..Default::default() })
        .fly(&mut mock, &t)
        .unwrap_err()
        .to_string();
    assert!(e.contains("takeoff_altitude_m") && e.contains("-1"), "{e}");
    assert!(mock.sent.is_empty() && !mock.armed);
}

#[test]
fn the_rehearsal_is_dark_unmeasured_and_the_last_pass_can_fly_its_return() {
    use fls_offboard::tracking::{Lead, TrackingConfig};
    let t = small_letter();
    let mut mock = Mock::new();
    let tracking = TrackingConfig {
        rehearsal: true,
        lead: Lead::Identify,
        full_last_pass: true,
        outer: None,
        learn: false,
    };
    let r = fly(&t, &mut mock, MissionConfig { tracking, ..Default::default() });
    assert!(r.landed && r.failsafe.is_none(), "{:?}", r.failsafe);
    let rehearsal: Vec<&FlightRow> = r.rows.iter().filter(|row| row.phase == Phase::Rehearsal).collect();
    // One whole pass (160 setpoints at 30 Hz = 5.33 s) logged at 120 Hz, LED off, pass 0.
    assert!((rehearsal.len() as f64 - 160.0 * 4.0).abs() <= 2.0, "{}", rehearsal.len());
    assert!(rehearsal.iter().all(|row| row.led == 0 && row.pass == 0));
    // The order: hold, rehearsal, then the measured passes.
    let p = phases(&r.rows);
    let hold = p.iter().position(|x| *x == Phase::Hold).unwrap();
    let reh = p.iter().position(|x| *x == Phase::Rehearsal).unwrap();
    let traj = p.iter().position(|x| *x == Phase::Trajectory).unwrap();
    assert!(hold < reh && reh < traj, "{p:?}");
    // Every measured pass flies all 160 setpoints, the last one its return too.
    for pass in 1..=3 {
        let n = r.rows.iter().filter(|row| row.phase == Phase::Trajectory && row.pass == pass).count();
        assert!((n as f64 - 640.0).abs() <= 2.0, "pass {pass}: {n} rows");
    }
    // The mock follows with velocity feed-forward and no lag: the lead found is near zero.
    assert!(r.lead.horizontal_s < 0.05 && r.lead.vertical_s < 0.05, "{:?}", r.lead);
}

#[test]
fn a_lead_sends_each_axis_early_and_logs_the_plan() {
    use fls_offboard::tracking::{Lead, TrackingConfig};
    let t = small_letter();
    let mut mock = Mock::new();
    let lead = Lead::Fixed { horizontal_s: 0.0, vertical_s: 0.1 };
    let cfg = MissionConfig { tracking: TrackingConfig { lead, ..Default::default() }, ..Default::default() };
    let r = fly(&t, &mut mock, cfg);
    assert!(r.landed);
    assert_eq!(r.lead.vertical_s, 0.1);
    // Middle of the first LIT stroke (straight up at 0.6 m / 1.5 s = 0.4 m/s): the setpoint sent is
    // 0.1 s = 40 mm ahead in height (NED z lower), the log keeps the plan's point.
    let row = r
        .rows
        .iter()
        .find(|row| row.phase == Phase::Trajectory && row.pass == 2 && row.sp_z_m > 0.29 && row.sp_z_m < 0.31)
        .unwrap();
    let sent = mock
        .sent
        .iter()
        .rev()
        .find(|(time, _, _)| *time <= 100.0 + row.t_s + 1e-9)
        .map(|(_, sp, _)| sp.position_m)
        .unwrap();
    let sent_up = -sent.z - 1.0;
    assert!((sent_up - row.sp_z_m - 0.04).abs() < 0.002, "sent {sent_up} vs logged {}", row.sp_z_m);
    assert!((sent.y - row.sp_x_m).abs() < 1e-9, "no horizontal lead");
}

#[test]
fn a_common_start_time_holds_until_then_and_a_late_vehicle_fails_safe() {
    let t = small_letter();
    // On time: the first trajectory setpoint goes out at the start time exactly.
    let mut mock = Mock::new();
    let cfg = MissionConfig {
        repeat: 1,
        start_at_s: Some(20.0),
        last_pass_return: true,
        ..MissionConfig::default()
    };
    let r = fly(&t, &mut mock, cfg);
    assert!(r.failsafe.is_none() && r.landed, "{:?}", r.failsafe);
    let first = r.rows.iter().find(|row| row.phase == Phase::Trajectory).unwrap();
    assert!((first.t_s - 20.0).abs() < 0.01, "trajectory began at {}", first.t_s);
    // The last (only) pass flew its return: its last logged setpoint is within one setpoint step
    // (10 mm here) of the start, not at the last stroke's end 0.4 m away.
    let last = r.rows.iter().rfind(|row| row.phase == Phase::Trajectory).unwrap();
    let end = Point3::new(last.sp_x_m, last.sp_y_m, last.sp_z_m);
    assert!((end - t.start_position).norm() < 0.0101, "ended at {end:?}");
    // Too early to be ready: never starts the trajectory, lands with `late_start`.
    let mut mock = Mock::new();
    let r = fly(&t, &mut mock, MissionConfig { start_at_s: Some(2.0), ..MissionConfig::default() });
    assert_landed_with(&r, &mock, Failsafe::LateStart);
    assert!(r.rows.iter().all(|row| row.phase != Phase::Trajectory));
    let bad = MissionConfig { start_at_s: Some(f64::NAN), ..MissionConfig::default() };
    assert!(bad.validate().unwrap_err().to_string().contains("start_at_s"));
}
