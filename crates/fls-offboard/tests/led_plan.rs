//! The LED plan in flight: a fake vehicle that goes wherever it is told records every setpoint and
//! LED command in the order they arrive, so the test can say exactly which command came at which
//! fragment boundary and what the light showed during every setpoint.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use fls_core::flight_log::Phase;
use fls_core::frames::ned_from_letter;
use fls_core::vehicle::{FlightMode, LedCommand, NedSetpoint, Vehicle, VehicleState};
use fls_core::{Fragment, SegmentState, Trajectory, TrajectoryMeta};
use fls_offboard::led::{FragmentStyle, Led, LedPlan, LedStyle, LogLed};
use fls_offboard::{summarize, Localization, MissionConfig, MissionRunner, RunContext};
use nalgebra::{Point3, Vector3};

#[derive(Debug, thiserror::Error)]
#[error("fake: never fails")]
struct Never;

/// What reached the vehicle, in order.
#[derive(Debug, Clone, PartialEq)]
enum Sent {
    Setpoint(Point3<f64>),
    Led(LedCommand),
}

/// A vehicle that is wherever its last setpoint (or takeoff, or landing) put it, with a perfect
/// position estimate. Its LED is a [`LogLed`], as `fls fly --led log` uses.
struct Teleport {
    time_s: f64,
    armed: bool,
    mode: FlightMode,
    pos: Point3<f64>,
    led: LogLed,
    sent: Vec<Sent>,
}

impl Teleport {
    fn new() -> Self {
        Self {
            time_s: 0.0,
            armed: false,
            mode: FlightMode::Disarmed,
            pos: Point3::origin(),
            led: LogLed::default(),
            sent: Vec::new(),
        }
    }
}

impl Vehicle for Teleport {
    type Error = Never;
    fn arm(&mut self) -> Result<(), Never> {
        self.armed = true;
        Ok(())
    }
    fn set_mode(&mut self, mode: FlightMode) -> Result<(), Never> {
        self.mode = mode;
        Ok(())
    }
    fn takeoff(&mut self, altitude_m: f64) -> Result<(), Never> {
        self.pos.z = -altitude_m;
        Ok(())
    }
    fn send_setpoint(&mut self, setpoint: &NedSetpoint) -> Result<(), Never> {
        self.pos = setpoint.position_m;
        self.sent.push(Sent::Setpoint(setpoint.position_m));
        Ok(())
    }
    fn land(&mut self) -> Result<(), Never> {
        self.pos.z = 0.0;
        self.armed = false;
        self.mode = FlightMode::Disarmed;
        Ok(())
    }
    fn set_led(&mut self, led: LedCommand) -> Result<(), Never> {
        self.led.set(led).unwrap();
        self.sent.push(Sent::Led(led));
        Ok(())
    }
    fn state(&mut self) -> Result<VehicleState, Never> {
        Ok(VehicleState {
            time_s: self.time_s,
            armed: self.armed,
            mode: self.mode,
            position_ned_m: self.pos,
            velocity_ned_mps: Vector3::zeros(),
            true_position_ned_m: Some(self.pos),
            battery_v: 8.2,
            battery_cells: 2,
            position_estimate_age_s: Some(0.0),
            landed: !self.armed,
        })
    }
    fn wait_until(&mut self, time_s: f64) -> Result<(), Never> {
        self.time_s = self.time_s.max(time_s);
        Ok(())
    }
}

/// LIT up, LIT across (no dark gap: the light changes colour in place), DARK down, LIT across,
/// RETURN back, at 30 fps. Fragments 0, 1, 3 are lit 0, 1, 2. Every setpoint is distinct.
fn letter() -> Trajectory {
    let fps = 30.0;
    let tau = 1.0 / fps;
    let line = |from: Point3<f64>, to: Point3<f64>, n: usize, state| {
        let positions: Vec<Point3<f64>> =
            (1..=n).map(|i| from + (to - from) * (i as f64 / n as f64)).collect();
        Fragment {
            state,
            velocities: vec![(to - from) / (n as f64 * tau); n],
            positions,
            accelerations: None,
        }
    };
    let (a, b, c, d, e) = (
        Point3::new(-0.2, 0.0, 0.0),
        Point3::new(-0.2, 0.0, 0.6),
        Point3::new(0.2, 0.0, 0.6),
        Point3::new(0.0, 0.0, 0.3),
        Point3::new(0.2, 0.0, 0.3),
    );
    Trajectory {
        fps,
        reference_duration_s: 0.0,
        start_position: a,
        fragments: vec![
            line(a, b, 30, SegmentState::Lit),
            line(b, c, 20, SegmentState::Lit),
            line(c, d, 15, SegmentState::Dark),
            line(d, e, 10, SegmentState::Lit),
            line(e, a, 25, SegmentState::Return),
        ],
        meta: TrajectoryMeta { letter: Some("Z".into()), ..Default::default() },
    }
}

const RED: LedCommand = LedCommand { on: true, rgb: [255, 0, 0], brightness: 1.0 };
const BLUE_HALF: LedCommand = LedCommand { on: true, rgb: [0, 0, 255], brightness: 0.5 };

/// Two colours: red (the default) on lit 0 and on fragment 3 (lit 2), blue at half brightness on
/// lit 1.
fn two_colours() -> LedPlan {
    LedPlan {
        default: LedStyle { rgb: [255, 0, 0], brightness: 1.0 },
        fragments: vec![FragmentStyle {
            lit: Some(1),
            rgb: Some([0, 0, 255]),
            brightness: Some(0.5),
            ..Default::default()
        }],
    }
}

#[test]
fn a_two_colour_plan_switches_the_led_at_exactly_the_fragment_boundaries() {
    let t = letter();
    let mut v = Teleport::new();
    let cfg = MissionConfig { led: two_colours(), ..MissionConfig::default() };
    let r = MissionRunner::new(cfg).fly(&mut v, &t).unwrap();
    assert!(r.landed && r.failsafe.is_none(), "{r:?}");

    // The commands, in order: per pass red at the first setpoint of fragment 0, blue at fragment 1
    // (straight from red, no off between adjacent lit fragments), off at the dark fragment 2, red
    // again at fragment 3, off at the RETURN — the last pass has no RETURN, so its off comes when
    // the passes end. Nothing else: no command within a fragment, none at the landing.
    let pass = [RED, BLUE_HALF, LedCommand::OFF, RED, LedCommand::OFF];
    let want: Vec<LedCommand> = pass.iter().cycle().take(15).copied().collect();
    assert_eq!(v.led.commands, want);

    // Each command arrives just before the first setpoint of its fragment.
    let ned = |p: &Point3<f64>| ned_from_letter(p, 1.0);
    let firsts: Vec<Point3<f64>> = t.fragments.iter().map(|f| ned(&f.positions[0])).collect();
    let mut commands = 0;
    for (i, s) in v.sent.iter().enumerate() {
        if let Sent::Led(cmd) = s {
            commands += 1;
            let next = v.sent.get(i + 1);
            if commands == 15 {
                // The last off: after the last setpoint of pass 3 (fragment 3's last), before the
                // return to the hover point.
                let Some(Sent::Setpoint(prev)) = v.sent.get(i - 1) else { panic!("no setpoint before {i}") };
                assert_eq!(*prev, ned(t.fragments[3].positions.last().unwrap()));
                continue;
            }
            let fragment = [0, 1, 2, 3, 4][(commands - 1) % 5];
            assert_eq!(next, Some(&Sent::Setpoint(firsts[fragment])), "command {commands} ({cmd:?})");
        }
    }

    // During every setpoint of the passes the light shows its fragment's style; off for the
    // approach, hold, return and hover setpoints.
    let styles = [RED, BLUE_HALF, LedCommand::OFF, RED, LedCommand::OFF];
    let mut light = LedCommand::OFF;
    let mut in_pass = 0;
    for s in &v.sent {
        match s {
            Sent::Led(cmd) => light = *cmd,
            Sent::Setpoint(p) => {
                let owner = t.fragments.iter().position(|f| f.positions.iter().any(|q| ned(q) == *p));
                match owner {
                    // The start position (fragment 4's last) is also the hold point: off either way.
                    Some(f) => {
                        in_pass += 1;
                        assert_eq!(light, styles[f], "setpoint {p} of fragment {f}");
                    }
                    None => assert_eq!(light, LedCommand::OFF, "setpoint {p} outside the passes"),
                }
            }
        }
    }
    assert!(in_pass >= 3 * 75 + 2 * 25, "{in_pass}");

    // The report's events and the log agree with what the vehicle saw.
    assert_eq!(r.led_commands.iter().map(|e| e.command).collect::<Vec<_>>(), want);
    let fragments: Vec<Option<usize>> = r.led_commands.iter().map(|e| e.fragment).collect();
    let pass_frags = [Some(0), Some(1), Some(2), Some(3)];
    let mut want_frags = Vec::new();
    for p in 1..=3 {
        want_frags.extend(pass_frags);
        want_frags.push(if p < 3 { Some(4) } else { None });
    }
    assert_eq!(fragments, want_frags);
    assert!(r.led_commands.iter().all(|e| (1..=3).contains(&e.pass)));
    let per_row = r.led_per_row();
    assert_eq!(per_row.len(), r.rows.len());
    for (row, cmd) in r.rows.iter().zip(&per_row) {
        assert_eq!(row.led, u8::from(cmd.on), "row at {}", row.t_s);
        if row.led == 1 {
            assert_eq!(row.phase, Phase::Trajectory);
        }
    }
    for e in &r.led_commands {
        assert_eq!(per_row[e.row], e.command);
        assert_ne!(per_row[e.row - 1], e.command);
        assert!(r.rows[e.row].t_s >= e.t_s - 1e-9 && r.rows[e.row - 1].t_s < e.t_s + 1e-9);
    }
    // Rows lit in blue show setpoints of fragment 1 only.
    let blue: Vec<Point3<f64>> = t.fragments[1].positions.clone();
    for (row, cmd) in r.rows.iter().zip(&per_row) {
        if *cmd == BLUE_HALF {
            assert!(blue.contains(&Point3::new(row.sp_x_m, row.sp_y_m, row.sp_z_m)), "row at {}", row.t_s);
        }
    }

    // The summary says what the run showed.
    let ctx = RunContext {
        letter: "Z".into(),
        seed: 1,
        localization: Localization::Truth,
        pipeline: None,
        levers: vec![],
    };
    let s = serde_json::to_value(summarize(&r, &t, &ctx)).unwrap();
    assert_eq!(
        s["led_fragments"],
        serde_json::json!([
            {"fragment": 0, "lit": 0, "rgb": [255, 0, 0], "brightness": 1.0},
            {"fragment": 1, "lit": 1, "rgb": [0, 0, 255], "brightness": 0.5},
            {"fragment": 3, "lit": 2, "rgb": [255, 0, 0], "brightness": 1.0},
        ])
    );
}

#[test]
fn the_default_plan_sends_white_once_per_lit_run() {
    // Regression guard: with one style, adjacent lit fragments (0 and 1) share one command.
    let t = letter();
    let mut v = Teleport::new();
    let r = MissionRunner::new(MissionConfig::default()).fly(&mut v, &t).unwrap();
    assert!(r.landed);
    let pass = [LedCommand::WHITE, LedCommand::OFF, LedCommand::WHITE, LedCommand::OFF];
    let want: Vec<LedCommand> = pass.iter().cycle().take(12).copied().collect();
    assert_eq!(v.led.commands, want);
    assert_eq!(r.led_fragments.len(), 3);
    assert!(r.led_fragments.iter().all(|f| f.rgb == [255, 255, 255] && f.brightness == 1.0));
}

#[test]
fn a_plan_that_names_a_missing_or_dark_fragment_is_refused_before_arming() {
    let t = letter();
    for (o, want) in [
        (FragmentStyle { lit: Some(3), rgb: Some([1, 2, 3]), ..Default::default() }, "fragments[0].lit"),
        (FragmentStyle { fragment: Some(2), rgb: Some([1, 2, 3]), ..Default::default() }, "DARK"),
        (
            FragmentStyle { lit: Some(0), brightness: Some(2.0), ..Default::default() },
            "fragments[0].brightness",
        ),
    ] {
        let mut v = Teleport::new();
        let cfg =
            MissionConfig { led: LedPlan { fragments: vec![o], ..Default::default() }, ..Default::default() };
        let e = MissionRunner::new(cfg).fly(&mut v, &t).unwrap_err().to_string();
        assert!(e.contains("`led`") && e.contains(want), "{e}");
        assert!(v.sent.is_empty() && !v.armed);
    }
}
