//! The pre-flight check of the offboard computer: before any connection or flight, a trajectory
//! the vehicle cannot follow (setpoints too far apart for `GUID_TIMEOUT`, faster or harder than the
//! vehicle's [`MotionLimits`]) or that leaves the lab's flight volume is refused. `fls fly` runs it
//! against the flight controller's parameters, `fls illuminate` against the simulated vehicle's.

use std::fmt::Write as _;

use fls_core::params::MotionLimits;
use fls_core::Trajectory;

use crate::mission::MissionConfig;

/// A trajectory the vehicle cannot fly, or that leaves the flight volume.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name}: {reason}")]
pub struct Infeasible {
    /// The trajectory (a letter or a file).
    pub name: String,
    /// What is wrong, with the figure and the limit.
    pub reason: String,
}

/// Where a trajectory may fly: the letter's bottom at the takeoff altitude, and the lab's limits.
#[derive(Debug, Clone, Copy)]
pub struct FlightVolume {
    /// Takeoff altitude, m; also the letter's bottom.
    pub takeoff_altitude_m: f64,
    /// Highest allowed altitude of any setpoint, m.
    pub max_altitude_m: f64,
    /// Largest allowed sideways distance of any setpoint from the takeoff point, m.
    pub max_lateral_m: f64,
}

/// The window over which the acceleration a trajectory asks for is judged, s. ArduCopter's
/// position controller shapes each target with its jerk and acceleration limits, so a corner of a
/// constant-speed letter (a velocity step between two setpoints) is flown as a short curve; what it
/// cannot follow is a velocity change larger than its acceleration limit allows over a few tenths of
/// a second.
const ACCEL_WINDOW_S: f64 = 0.5;

/// Refuses, before any flight or connection, a trajectory the vehicle cannot fly or that leaves the volume.
///
/// # Errors
/// [`Infeasible`], naming the trajectory (`name`), the setpoint's speed, acceleration or place and
/// the limit (with the parameter or flag it comes from).
pub fn check_feasible(
    name: &str,
    t: &Trajectory,
    limits: &MotionLimits,
    volume: &FlightVolume,
) -> Result<(), Infeasible> {
    let bad = |reason: String| Infeasible { name: name.to_string(), reason };
    let tau = t.tau_s();
    if tau >= limits.guided_timeout_s {
        return Err(bad(format!(
            "fps {} puts setpoints {tau:.2} s apart, beyond GUID_TIMEOUT {} s",
            t.fps, limits.guided_timeout_s
        )));
    }
    let pts = t.all_points();
    for p in &pts {
        let alt = volume.takeoff_altitude_m + p.z;
        if alt > volume.max_altitude_m {
            return Err(bad(format!(
                "a setpoint reaches {alt:.2} m altitude, above the flight volume's --max-altitude {} m",
                volume.max_altitude_m
            )));
        }
        if alt < 0.3 {
            return Err(bad(format!(
                "a setpoint comes within {alt:.2} m of the floor (at least 0.3 m); raise --takeoff-altitude"
            )));
        }
        let lateral = p.x.abs().max(p.y.abs());
        if lateral > volume.max_lateral_m {
            return Err(bad(format!(
                "a setpoint is {lateral:.2} m sideways, beyond the flight volume's --max-lateral {} m",
                volume.max_lateral_m
            )));
        }
    }
    for w in pts.windows(2) {
        let d = w[1] - w[0];
        let horizontal = (d.x * d.x + d.y * d.y).sqrt() / tau;
        let vertical = d.z / tau;
        if horizontal > limits.max_horizontal_speed_mps {
            return Err(bad(format!("a setpoint moves sideways at {horizontal:.2} m/s, faster than the vehicle flies ({:.2} m/s, WPNAV_SPEED and drag at ANGLE_MAX); lower --speed", limits.max_horizontal_speed_mps)));
        }
        if vertical > limits.max_climb_mps || -vertical > limits.max_descent_mps {
            return Err(bad(format!("a setpoint moves vertically at {:.2} m/s, beyond climb {:.2} / descent {:.2} m/s (WPNAV_SPEED_UP/DN); lower --speed", vertical.abs(), limits.max_climb_mps, limits.max_descent_mps)));
        }
    }
    let n = ((ACCEL_WINDOW_S / tau).round() as usize).max(1);
    let max_accel = limits.max_horizontal_accel_mps2.max(limits.max_vertical_accel_mps2);
    for (i, w) in pts.windows(n + 2).enumerate() {
        let v0 = (w[1] - w[0]) / tau;
        let v1 = (w[n + 1] - w[n]) / tau;
        let a = (v1 - v0).norm() / (n as f64 * tau);
        if a > max_accel {
            return Err(bad(format!("around setpoint {i} the velocity changes at {a:.2} m/s² over {ACCEL_WINDOW_S} s, beyond the vehicle's {max_accel:.2} m/s² (WPNAV_ACCEL, ANGLE_MAX)")));
        }
    }
    Ok(())
}

/// A pixel margin every marker LED keeps inside the image for the view check.
pub const VIEW_MARGIN_PX: f64 = 10.0;

/// Refuses a trajectory whose setpoints take the floor marker (at the NED origin, under the
/// takeoff spot) out of the downward camera's view, for `fls fly --position-source camera`: at every
/// setpoint, level, at altitude `takeoff_altitude_m + z`, the marker's farthest LED is projected
/// through `camera` (its distortion included) at its horizontal distance in every direction (every
/// 15°, so whatever the camera's yaw on the body) and must land [`VIEW_MARGIN_PX`] inside an image
/// of `image_px`.
///
/// # Errors
/// [`Infeasible`] naming the first setpoint out of view.
pub fn check_marker_in_view(
    name: &str,
    t: &Trajectory,
    takeoff_altitude_m: f64,
    camera: &fls_vision::camera::CameraConfig,
    image_px: (u32, u32),
) -> Result<(), Infeasible> {
    let (w, h) = (f64::from(image_px.0), f64::from(image_px.1));
    let m = VIEW_MARGIN_PX;
    // Each marker as (centre in the letter frame's x, y; its LEDs' reach about it): the config's one
    // marker under the letter's origin, or the map's (marker x = east = letter x, y = south = −letter y).
    let markers: Vec<(f64, f64, f64)> = match &camera.map {
        None => {
            vec![(0.0, 0.0, camera.marker_points_m.iter().map(|p| p.coords.xy().norm()).fold(0.0, f64::max))]
        }
        Some(map) => map
            .markers()
            .iter()
            .map(|mk| {
                let c = mk.centre_m();
                (c.x, -c.y, mk.points_m.iter().map(|p| (p - c).xy().norm()).fold(0.0, f64::max))
            })
            .collect(),
    };
    for (i, p) in t.all_points().iter().enumerate() {
        let height = takeoff_altitude_m + p.z;
        let seen = markers.iter().any(|&(cx, cy, reach)| {
            let rho = (p.x - cx).hypot(p.y - cy) + reach;
            (0..24).all(|k| {
                let a = f64::from(k) * std::f64::consts::PI / 12.0;
                let cam = nalgebra::Point3::new(rho * a.cos(), rho * a.sin(), height);
                camera
                    .camera
                    .project(&cam)
                    .is_some_and(|q| q.x >= m && q.x <= w - m && q.y >= m && q.y <= h - m)
            })
        });
        if !seen {
            let what = if camera.map.is_some() {
                "leaves no marker of the camera config's marker_map wholly in the camera's view"
            } else {
                "takes the floor marker out of the camera's view"
            };
            return Err(Infeasible {
                name: name.to_string(),
                reason: format!(
                    "setpoint {i} at x {:.2} m, y {:.2} m, altitude {height:.2} m {what} ({}×{} px, every LED {m} px \
                     inside, whatever the yaw): draw smaller, fly higher (--takeoff-altitude) or lay more markers",
                    p.x, p.y, image_px.0, image_px.1
                ),
            });
        }
    }
    Ok(())
}

/// What a flight of `t` will do, as `fls fly --dry-run` prints it: the connection, the setpoints,
/// the passes, the procedure's timing, the letter's extent and altitude, the position source.
pub fn plan_text(
    t: &Trajectory,
    mission: &MissionConfig,
    connect: &str,
    trajectory: &str,
    source: &str,
) -> String {
    let mut s = String::new();
    let pts = t.all_points();
    let Some(&first) = pts.first() else { return s };
    let (mut lo, mut hi) = (first, first);
    for p in &pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let pass_s = t.duration_s();
    let total = mission.approach_s
        + mission.hold_s
        + pass_s * f64::from(mission.repeat)
        + mission.return_s
        + mission.hover_s;
    let _ = writeln!(s, "plan for {} (not connecting: --dry-run)", trajectory);
    let _ = writeln!(s, "  connect            {connect}");
    let _ = writeln!(
        s,
        "  setpoints          {} at {} Hz ({:.1} s per pass, lit {:.1} s)",
        t.setpoint_count(),
        t.fps,
        pass_s,
        t.lit_duration_s()
    );
    let _ = writeln!(s, "  passes             {} (the last without its return)", mission.repeat);
    let _ = writeln!(
        s,
        "  takeoff            {:.2} m, approach {} s, hold {} s, return {} s, hover {} s, land",
        mission.takeoff_altitude_m, mission.approach_s, mission.hold_s, mission.return_s, mission.hover_s
    );
    let _ = writeln!(
        s,
        "  letter extent      x {:.3}…{:.3} m, z {:.3}…{:.3} m (altitude {:.2}…{:.2} m)",
        lo.x,
        hi.x,
        lo.z,
        hi.z,
        mission.takeoff_altitude_m + lo.z,
        mission.takeoff_altitude_m + hi.z
    );
    let _ = writeln!(s, "  time in the air    ≈ {total:.0} s plus takeoff and landing");
    let _ = writeln!(s, "  position source    {}", source);
    let _ = writeln!(s, "  checks             speed, acceleration and flight volume: ok");
    s
}

/// One vehicle of several in [`fleet_plan_text`].
pub struct FleetMemberPlan<'a> {
    /// Its address as given (`--connect`).
    pub connect: &'a str,
    /// Its trajectory's file.
    pub trajectory_name: String,
    /// Its trajectory.
    pub trajectory: &'a Trajectory,
    /// Where its position estimates come from, in words (`shm:PATH`, `none`).
    pub source: String,
}

/// What a flight of several FLSs together will do, as `fls fly --dry-run` prints it: each
/// vehicle's address, trajectory, pass and lit time and the spot it stands on (below its start),
/// the timed plan's separation (`separation`, in words), the passes.
pub fn fleet_plan_text(members: &[FleetMemberPlan], separation: &str, repeat: u32) -> String {
    let mut s = format!("plan for {} FLSs flown together (not connecting: --dry-run)\n", members.len());
    for (i, m) in members.iter().enumerate() {
        let (t, start) = (m.trajectory, m.trajectory.start_position);
        let _ = writeln!(
            s,
            "  FLS {}  {}  {}  {:.1} s a pass, lit {:.1} s; stands at north {:.2}, east {:.2} m (below its start); positions {}",
            i + 1,
            m.connect,
            m.trajectory_name,
            t.duration_s(),
            t.lit_duration_s(),
            start.y,
            start.x,
            m.source
        );
    }
    let _ = writeln!(s, "  separation         {separation}");
    let _ = writeln!(s, "  passes             {repeat}, each flying its return (they stay in step)");
    let _ = writeln!(s, "  checks             speed, acceleration, flight volume and separation: ok");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use fls_core::params::Params;
    use fls_core::{Fragment, SegmentState};
    use nalgebra::{Point3, Vector3};

    #[test]
    fn the_marker_stays_in_view_of_a_letter_and_leaves_it_for_a_wide_drawing() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../fls-vision/tests/fixtures/innomaker_gs_camera_config.json"
        );
        let camera = fls_vision::camera::CameraConfig::load(std::path::Path::new(path)).unwrap();
        // A letter's 0.4 m width at 1 m: in view; a 3 m line from the marker: not, named.
        assert_eq!(check_marker_in_view("N", &line(0.5, 0.2, 0.3), 1.0, &camera, (640, 480)), Ok(()));
        let e = check_marker_in_view("wide", &line(0.5, 3.0, 0.3), 1.0, &camera, (640, 480)).unwrap_err();
        assert!(e.to_string().contains("out of the camera's view") && e.to_string().contains("wide"), "{e}");
        // The same line seen from higher up stays in view longer: the first setpoint out is later.
        let first = |alt: f64| {
            let e = check_marker_in_view("w", &line(0.5, 3.0, 0.3), alt, &camera, (640, 480)).unwrap_err();
            e.reason.split_whitespace().nth(1).unwrap().parse::<usize>().unwrap()
        };
        assert!(first(2.0) > first(1.0));
    }

    #[test]
    fn over_a_marker_map_a_long_line_stays_in_view_of_some_marker() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../fls-vision/tests/fixtures/innomaker_gs_camera_config.json"
        );
        let mut camera = fls_vision::camera::CameraConfig::load(std::path::Path::new(path)).unwrap();
        let map = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/examples/marker-map-3x1.json");
        camera.map = Some(fls_vision::MarkerMap::load(std::path::Path::new(map)).unwrap());
        // 1.2 m along x from the origin at 1.3 m: the letters' row of markers is under it all.
        assert_eq!(check_marker_in_view("row", &line(0.5, 1.2, 0.3), 1.0, &camera, (640, 480)), Ok(()));
        // 3 m: past the row's last marker at x = 1.2 m, named as the map's.
        let e = check_marker_in_view("far", &line(0.5, 3.0, 0.3), 1.0, &camera, (640, 480)).unwrap_err();
        assert!(e.to_string().contains("marker_map") && e.to_string().contains("far"), "{e}");
    }

    /// A straight lit line along letter x at `speed` m/s, 30 setpoints a second, from the origin.
    fn line(speed: f64, length_m: f64, z_m: f64) -> Trajectory {
        let fps = 30.0;
        let n = (length_m / speed * fps).round() as usize;
        let positions = (1..=n).map(|i| Point3::new(i as f64 * speed / fps, 0.0, z_m)).collect();
        let velocities = vec![Vector3::new(speed, 0.0, 0.0); n];
        Trajectory {
            fps,
            reference_duration_s: length_m / speed,
            start_position: Point3::new(0.0, 0.0, z_m),
            fragments: vec![Fragment::new(SegmentState::Lit, positions, velocities)],
            meta: Default::default(),
        }
    }

    #[test]
    fn refusals_name_the_trajectory_the_figure_and_the_limit() {
        let limits = MotionLimits::from_params(&Params::fls_default()).unwrap();
        let volume = FlightVolume { takeoff_altitude_m: 1.0, max_altitude_m: 2.5, max_lateral_m: 1.0 };
        assert_eq!(check_feasible("N", &line(0.25, 0.4, 0.2), &limits, &volume), Ok(()));
        let e = check_feasible("fast", &line(50.0, 20.0, 0.2), &limits, &volume).unwrap_err();
        assert_eq!(e.name, "fast");
        assert!(e.to_string().starts_with("fast: a setpoint") && e.reason.contains("--max-lateral"), "{e}");
        let e = check_feasible("fast", &line(30.0, 0.9, 0.2), &limits, &volume).unwrap_err();
        assert!(e.reason.contains("sideways at 30.00 m/s") && e.reason.contains("WPNAV_SPEED"), "{e}");
        let e = check_feasible("low", &line(0.25, 0.4, -0.8), &limits, &volume).unwrap_err();
        assert!(e.reason.contains("of the floor"), "{e}");
        let e = check_feasible("high", &line(0.25, 0.4, 1.7), &limits, &volume).unwrap_err();
        assert!(e.reason.contains("--max-altitude 2.5"), "{e}");
    }

    #[test]
    fn a_fleet_plan_names_every_vehicle_and_where_it_stands() {
        let a = line(0.25, 0.4, 0.2);
        let mut b = line(0.25, 0.4, 0.2);
        b.start_position = Point3::new(0.5, 0.0, 0.2);
        let members = [
            FleetMemberPlan {
                connect: "tcp:127.0.0.1:5760",
                trajectory_name: "a.json".into(),
                trajectory: &a,
                source: "none".into(),
            },
            FleetMemberPlan {
                connect: "tcp:127.0.0.1:5770",
                trajectory_name: "b.json".into(),
                trajectory: &b,
                source: "shm:/dev/shm/b".into(),
            },
        ];
        let text = fleet_plan_text(&members, "closest 0.500 m", 3);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "plan for 2 FLSs flown together (not connecting: --dry-run)");
        assert!(
            lines[1].starts_with("  FLS 1  tcp:127.0.0.1:5760  a.json  1.6 s a pass, lit 1.6 s"),
            "{}",
            lines[1]
        );
        assert!(
            lines[2].contains("north 0.00, east 0.50 m (below its start); positions shm:/dev/shm/b"),
            "{}",
            lines[2]
        );
        assert_eq!(lines[3], "  separation         closest 0.500 m");
        assert!(lines[4].starts_with("  passes             3,"));
    }
}
