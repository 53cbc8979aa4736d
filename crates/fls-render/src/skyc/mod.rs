//! Skybrush show export (`.skyc`, issue 7 item 3), so a show-control stack can fly the letter.
//!
//! The format follows Skybrush's compiled show specification as its reference loader and types
//! define it: skybrush-io/skybrush.js, `packages/show-format/src/types.ts` (`ShowSpecification`,
//! `DroneSpecification`, `Trajectory`, `LightProgram`, `ValidationSettings`) and `compiled.ts`
//! (the loader: a ZIP archive whose `show.json` is the root, `$ref`s resolved inside the archive),
//! with the light program's `ledctrl` bytecode as `lights.ts` decodes it. In short:
//!
//! - `show.json`: `{"version": 1, "environment": {"type": "indoor"|"outdoor"}, "settings":
//!   {"cues": {...}, "validation": {...}}, "swarm": {"drones": [{"type": "generic", "settings":
//!   {"name", "home", "landAt", "trajectory", "lights"}}]}, "meta": {"title", "sources"}}`;
//! - a trajectory is `{"version": 1, "points": [[t, [x, y, z], [control points…]], …],
//!   "takeoffTime", "landingTime"}`: each point is a segment's *end* at time t (s after takeoff);
//!   the first is the start and has no control points; we write straight segments (no control
//!   points) between setpoints τ apart, each time rounded to a whole millisecond (Skybrush's
//!   upload encoder stores segment durations in whole milliseconds);
//! - a light program is `{"version": 1, "data": BASE64}`, bytecode whose durations count frames
//!   of 1/50 s: `4 r g b d` (set colour for d), `6 d` (black for d), `0` (end); numbers `d` are
//!   unsigned LEB128 ("varuint").
//!
//! Show coordinates are metres with z up from the ground: letter (x, y, z) is flown at
//! (x, y, takeoff_altitude + z). The show takes off vertically from below the start, eases into
//! the trajectory (so a constant-speed letter does not ask for an instant jump to full speed),
//! flies `repeat` passes with the LED on exactly in lit fragments (the last pass without its
//! return, as the reference controller flies it, DESIGN §5), eases out to a stop, holds and lands.
//! [`validate_show`] checks the speed, acceleration and altitude limits of every drone before
//! anything is written. [`show_from_fleet`] builds one show of several FLSs flying one timed plan.

use std::io::{Read, Seek, Write};

use fls_core::Trajectory;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use crate::RenderError;

/// The limits a show must keep; [`validate_show`] checks them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ShowLimits {
    /// Maximum horizontal speed, m/s (default 1.0: above the paper's fastest planned speed,
    /// 0.75 m/s for E and N, with a margin; Skybrush's `maxVelocityXY`).
    pub max_speed_xy_mps: f64,
    /// Maximum vertical speed, m/s (default 1.0; Skybrush's `maxVelocityZ`).
    pub max_speed_z_mps: f64,
    /// Maximum acceleration, m/s² (default 5.66 = g·tan 30°, the most the FLS can accelerate at
    /// its lean limit `ANGLE_MAX` = 3000 cdeg in `fls_v5.3.params`).
    pub max_accel_mps2: f64,
    /// Maximum altitude above the ground, m (default 2.5: an indoor flight volume; Skybrush's
    /// `maxAltitude`).
    pub max_altitude_m: f64,
    /// Lowest altitude while the letter is flown, m (default 0.3, clear of the ground effect).
    pub min_flight_altitude_m: f64,
}

impl Default for ShowLimits {
    fn default() -> Self {
        ShowLimits {
            max_speed_xy_mps: 1.0,
            max_speed_z_mps: 1.0,
            max_accel_mps2: 5.66,
            max_altitude_m: 2.5,
            min_flight_altitude_m: 0.3,
        }
    }
}

impl ShowLimits {
    fn check(&self) -> Result<(), RenderError> {
        for (field, v) in [
            ("max_speed_xy_mps", self.max_speed_xy_mps),
            ("max_speed_z_mps", self.max_speed_z_mps),
            ("max_accel_mps2", self.max_accel_mps2),
            ("max_altitude_m", self.max_altitude_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(RenderError::invalid(field, v, "must be a positive number"));
            }
        }
        if !(self.min_flight_altitude_m.is_finite() && self.min_flight_altitude_m >= 0.0) {
            return Err(RenderError::invalid(
                "min_flight_altitude_m",
                self.min_flight_altitude_m,
                "must be ≥ 0",
            ));
        }
        Ok(())
    }
}

/// How a trajectory becomes a show.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SkycOptions {
    /// The show's title (`meta.title`) and the drone's name.
    pub title: String,
    /// Passes of the letter (default 3, as the reference flies; ≥ 1).
    pub repeat: u32,
    /// Altitude of the letter's z = 0, m (default 1.0, DESIGN §2).
    pub takeoff_altitude_m: f64,
    /// Speed of the vertical takeoff and landing, m/s (default 0.5).
    pub climb_speed_mps: f64,
    /// Acceleration of takeoff, landing and the easing into and out of the letter, m/s²
    /// (default 0.5).
    pub ease_accel_mps2: f64,
    /// Hover before the first and after the last pass, s (default 1.0, DESIGN §5).
    pub hold_s: f64,
    /// The LED's colour in lit fragments, RGB (default white: the FLS's LED).
    pub led_color: [u8; 3],
    /// The source file names recorded in `meta.sources`.
    pub sources: Vec<String>,
    /// The limits to validate against (also written as `settings.validation`).
    pub limits: ShowLimits,
    /// Fly the last pass's return too (default false, as the reference; several FLSs fly it, so
    /// every pass of every drone ends at its spot).
    pub last_pass_return: bool,
}

impl Default for SkycOptions {
    fn default() -> Self {
        SkycOptions {
            title: "FLS".into(),
            repeat: 3,
            takeoff_altitude_m: 1.0,
            climb_speed_mps: 0.5,
            ease_accel_mps2: 0.5,
            hold_s: 1.0,
            led_color: [255, 255, 255],
            sources: Vec::new(),
            limits: ShowLimits::default(),
            last_pass_return: false,
        }
    }
}

impl SkycOptions {
    fn check(&self) -> Result<(), RenderError> {
        if self.repeat == 0 || self.repeat > 1000 {
            return Err(RenderError::invalid("repeat", self.repeat, "must be between 1 and 1000"));
        }
        for (field, v) in [
            ("takeoff_altitude_m", self.takeoff_altitude_m),
            ("climb_speed_mps", self.climb_speed_mps),
            ("ease_accel_mps2", self.ease_accel_mps2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(RenderError::invalid(field, v, "must be a positive number"));
            }
        }
        if !(self.hold_s.is_finite() && (0.0..=600.0).contains(&self.hold_s)) {
            return Err(RenderError::invalid("hold_s", self.hold_s, "must be in [0, 600] s"));
        }
        self.limits.check()
    }
}

/// One constant-colour interval of a light program, times in s after takeoff.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LightSpan {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Colour, RGB.
    pub color: [u8; 3],
}

/// The drone of a show, as written to and read from `.skyc`.
#[derive(Debug, Clone, PartialEq)]
pub struct ShowDrone {
    /// `settings.name`.
    pub name: String,
    /// `settings.home`: where it takes off, show coordinates (m, z up).
    pub home: [f64; 3],
    /// `settings.landAt`.
    pub land_at: [f64; 3],
    /// Trajectory points `(t_s, position)`: segment ends, straight segments between them.
    pub points: Vec<(f64, [f64; 3])>,
    /// The light program as constant-colour spans in time order.
    pub lights: Vec<LightSpan>,
}

/// A show: what [`write_skyc`] writes and [`read_skyc`] reads.
#[derive(Debug, Clone, PartialEq)]
pub struct Show {
    /// `meta.title`.
    pub title: Option<String>,
    /// `environment.type` (`indoor` for our shows).
    pub environment: String,
    /// `settings.cues`: `(time_s, name)`.
    pub cues: Vec<(f64, String)>,
    /// `settings.validation` as written (Skybrush's `ValidationSettings` keys), if present.
    pub validation: Option<ShowLimits>,
    /// `meta.sources`.
    pub sources: Vec<String>,
    /// The drones (one for a letter).
    pub drones: Vec<ShowDrone>,
}

/// What a validated show reaches: worst values over the whole show.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShowStats {
    /// Duration from takeoff to landing, s.
    pub duration_s: f64,
    /// Highest horizontal speed, m/s.
    pub max_speed_xy_mps: f64,
    /// Highest vertical speed, m/s.
    pub max_speed_z_mps: f64,
    /// Highest acceleration, m/s².
    pub max_accel_mps2: f64,
    /// Highest altitude, m.
    pub max_altitude_m: f64,
    /// Lowest altitude while lit (the letter), m.
    pub min_lit_altitude_m: f64,
}

/// A trapezoid (or triangle) move over `distance` m from rest to rest, sampled every `tau_s`:
/// the distance travelled at each sample after the start, the last exactly `distance`.
fn rest_to_rest(distance: f64, speed: f64, accel: f64, tau_s: f64) -> Vec<f64> {
    if distance <= 0.0 {
        return Vec::new();
    }
    let t_acc = speed / accel;
    let (t_acc, t_cruise, v) = if accel * t_acc * t_acc >= distance {
        let t = (distance / accel).sqrt();
        (t, 0.0, accel * t)
    } else {
        (t_acc, (distance - accel * t_acc * t_acc) / speed, speed)
    };
    let total = 2.0 * t_acc + t_cruise;
    let n = (total / tau_s).ceil().max(1.0) as usize;
    (1..=n)
        .map(|k| {
            let t = (k as f64 * tau_s).min(total);
            if k == n {
                distance
            } else if t < t_acc {
                0.5 * accel * t * t
            } else if t < t_acc + t_cruise {
                0.5 * accel * t_acc * t_acc + v * (t - t_acc)
            } else {
                let r = total - t;
                distance - 0.5 * accel * r * r
            }
        })
        .collect()
}

/// Keyframe k's time, s: k·τ rounded to a whole millisecond. Skybrush's upload encoder stores
/// each segment's duration in whole milliseconds (rounding down), so keyframes 1/30 s apart would
/// each lose a third of a millisecond and the drone would run ahead of its light program (0.76 s
/// over a show of E); on whole milliseconds nothing is lost and no time is more than 0.5 ms off.
fn keyframe_s(k: usize, tau: f64) -> f64 {
    (k as f64 * tau * 1000.0).round() / 1000.0
}

/// Builds the show of a trajectory (see the module docs for its phases) and validates it.
pub fn show_from_trajectory(
    trajectory: &Trajectory,
    opts: &SkycOptions,
) -> Result<(Show, ShowStats), RenderError> {
    opts.check()?;
    let (drone, cues, _) = build_drone(trajectory, opts, &opts.title, 0)?;
    finish_show(vec![drone], cues, opts)
}

/// Builds one show of several FLSs flying one timed plan (`fls illuminate --fls K`'s
/// `fls-<i>/trajectory.json`, each starting and ending at its own parking spot): each drone takes
/// off below its spot, and the early ones hover longer so that every drone's first pass starts at
/// the same time. Drones are named `<title> <i>`. The trajectories must share one fps.
pub fn show_from_fleet(
    trajectories: &[Trajectory],
    opts: &SkycOptions,
) -> Result<(Show, ShowStats), RenderError> {
    opts.check()?;
    let Some(first) = trajectories.first() else {
        return Err(RenderError::empty("fleet", "has no trajectory"));
    };
    if let Some((i, t)) = trajectories.iter().enumerate().find(|(_, t)| (t.fps - first.fps).abs() > 1e-9) {
        return Err(RenderError::invalid(
            &format!("trajectories[{i}].fps"),
            t.fps,
            &format!("must equal the first trajectory's {} (one clock for the show)", first.fps),
        ));
    }
    let name = |i: usize| format!("{} {}", opts.title, i + 1);
    let lead_ins: Vec<usize> = trajectories
        .iter()
        .enumerate()
        .map(|(i, t)| build_drone(t, opts, &name(i), 0).map(|(_, _, k)| k))
        .collect::<Result<_, _>>()?;
    let latest = lead_ins.iter().copied().max().unwrap_or(0);
    let mut drones = Vec::with_capacity(trajectories.len());
    let mut cues = Vec::new();
    for (i, t) in trajectories.iter().enumerate() {
        let (d, c, _) = build_drone(t, opts, &name(i), latest - lead_ins[i])?;
        if i == 0 {
            cues = c;
        }
        drones.push(d);
    }
    finish_show(drones, cues, opts)
}

fn finish_show(
    drones: Vec<ShowDrone>,
    cues: Vec<(f64, String)>,
    opts: &SkycOptions,
) -> Result<(Show, ShowStats), RenderError> {
    let show = Show {
        title: Some(opts.title.clone()),
        environment: "indoor".into(),
        cues,
        validation: Some(opts.limits.clone()),
        sources: opts.sources.clone(),
        drones,
    };
    let stats = validate_show(&show, &opts.limits)?;
    Ok((show, stats))
}

/// A show's cues: `(time_s, name)`.
type Cues = Vec<(f64, String)>;

/// One drone of a show: its keyframes and light program, the show's cues, and the keyframe at
/// which its first pass starts; `extra_hold` keyframes of hover are added before it eases in.
fn build_drone(
    trajectory: &Trajectory,
    opts: &SkycOptions,
    name: &str,
    extra_hold: usize,
) -> Result<(ShowDrone, Cues, usize), RenderError> {
    let tau = trajectory.tau_s();
    let lift = Vector3::new(0.0, 0.0, opts.takeoff_altitude_m);
    let points = trajectory.all_points();
    if points.len() < 2 {
        return Err(RenderError::empty("trajectory", "needs at least one setpoint"));
    }
    let p0 = points[0] + lift;
    // Ease in: accelerate from rest along the first step's direction, arriving at the start with
    // the first step's velocity.
    let v_first = (points[1] - points[0]) / tau;
    let ease_in: Vec<Point3<f64>> = ease(p0, v_first, opts.ease_accel_mps2, tau, true);
    let hover = ease_in.first().copied().unwrap_or(p0);
    let home = Point3::new(hover.x, hover.y, 0.0);

    // Every point is a whole number of τ after takeoff (no summed rounding errors).
    let mut k = 0usize;
    let mut t = 0.0;
    let mut pts: Vec<(f64, Point3<f64>)> = vec![(0.0, home)];
    let mut lights: Vec<LightSpan> = Vec::new();
    let mut cues: Vec<(f64, String)> = vec![(0.0, "takeoff".into())];
    let black = [0u8, 0, 0];
    let push_light = |lights: &mut Vec<LightSpan>, start: f64, end: f64, color: [u8; 3]| {
        if end <= start {
            return;
        }
        match lights.last_mut() {
            Some(last) if last.color == color && (last.end_s - start).abs() < 1e-9 => last.end_s = end,
            _ => lights.push(LightSpan { start_s: start, end_s: end, color }),
        }
    };
    // Takeoff: straight up to the hover point.
    for d in rest_to_rest(hover.z, opts.climb_speed_mps, opts.ease_accel_mps2, tau) {
        k += 1;
        t = keyframe_s(k, tau);
        pts.push((t, home + Vector3::new(0.0, 0.0, d)));
    }
    // Hold, then ease in.
    let hold_steps = (opts.hold_s / tau).round() as usize;
    for _ in 0..hold_steps + extra_hold {
        k += 1;
        t = keyframe_s(k, tau);
        pts.push((t, hover));
    }
    for p in ease_in.iter().skip(1) {
        k += 1;
        t = keyframe_s(k, tau);
        pts.push((t, *p));
    }
    // The ease ends exactly at the start; without one (a trajectory starting at rest) fly there.
    let at_start = pts.last().is_some_and(|(_, p)| (p - p0).norm() <= 1e-12);
    if !at_start {
        k += 1;
        t = keyframe_s(k, tau);
        pts.push((t, p0));
    }
    push_light(&mut lights, 0.0, t, black);
    let lead_in = k;
    // The passes; the last one without its return fragment (unless `last_pass_return`).
    for pass in 1..=opts.repeat {
        cues.push((t, format!("pass {pass}")));
        let last_pass = pass == opts.repeat;
        let fragments = trajectory.fragments.iter();
        let n_frag = trajectory.fragments.len();
        for (i, f) in fragments.enumerate() {
            if last_pass
                && !opts.last_pass_return
                && i + 1 == n_frag
                && f.state == fls_core::SegmentState::Return
                && n_frag > 1
            {
                break;
            }
            let start = t;
            for p in &f.positions {
                k += 1;
                t = keyframe_s(k, tau);
                pts.push((t, p + lift));
            }
            push_light(&mut lights, start, t, if f.state.is_lit() { opts.led_color } else { black });
        }
    }
    // Ease out, hold, land.
    let n = pts.len();
    let v_last = (pts[n - 1].1 - pts[n - 2].1) / tau;
    let end = pts[n - 1].1;
    for p in ease(end, v_last, opts.ease_accel_mps2, tau, false).into_iter().skip(1) {
        k += 1;
        t = keyframe_s(k, tau);
        pts.push((t, p));
    }
    let stop = pts[pts.len() - 1].1;
    cues.push((t, "landing".into()));
    for _ in 0..hold_steps {
        k += 1;
        t = keyframe_s(k, tau);
        pts.push((t, stop));
    }
    for d in rest_to_rest(stop.z, opts.climb_speed_mps, opts.ease_accel_mps2, tau) {
        k += 1;
        t = keyframe_s(k, tau);
        pts.push((t, stop - Vector3::new(0.0, 0.0, d)));
    }
    let lights_end = lights.last().map_or(0.0, |l| l.end_s);
    push_light(&mut lights, lights_end, t, black);
    let land_at = pts[pts.len() - 1].1;
    // The light clock ticks every 20 ms: keep the spans as the file will hold them, so what we
    // validate is what is written and a written show reads back equal.
    let lights = quantize_lights(&lights);

    let drone = ShowDrone {
        name: name.into(),
        home: home.into(),
        land_at: land_at.into(),
        points: pts.into_iter().map(|(t, p)| (t, p.into())).collect(),
        lights,
    };
    Ok((drone, cues, lead_in))
}

/// Samples a constant-acceleration ease between rest and velocity `v` at point `at`, every `tau`
/// s: `into` gives the samples from rest up to `at` (inclusive, arriving with `v`), otherwise from
/// `at` (leaving with `v`) to rest. A negligible `v` gives just `[at]`.
fn ease(at: Point3<f64>, v: Vector3<f64>, accel: f64, tau: f64, into: bool) -> Vec<Point3<f64>> {
    let speed = v.norm();
    if speed < 1e-9 {
        return vec![at];
    }
    let steps = (speed / accel / tau).ceil().max(1.0) as usize;
    let duration = steps as f64 * tau;
    let a = v / duration; // reaches |v| in exactly `steps` samples
    (0..=steps)
        .map(|k| {
            let s = k as f64 * tau;
            if into {
                // Position relative to `at` at time s before arrival (s counts down to 0).
                let r = duration - s;
                at - v * r + a * (0.5 * r * r)
            } else {
                at + v * s - a * (0.5 * s * s)
            }
        })
        .collect()
}

/// Checks a show against the limits: speeds of each straight segment, accelerations between
/// segments (Δv over the mean of their durations, from and to rest at the ends), altitude (never
/// above the maximum, never below the ground, and at least the minimum while lit). The error names
/// the limit, the value reached, where and when.
pub fn validate_show(show: &Show, limits: &ShowLimits) -> Result<ShowStats, RenderError> {
    limits.check()?;
    if show.drones.is_empty() {
        return Err(RenderError::empty("show", "has no drone"));
    }
    let mut all: Option<ShowStats> = None;
    for drone in &show.drones {
        let s = validate_drone(drone, limits).map_err(|e| match e {
            RenderError::Validation(m) if show.drones.len() > 1 => {
                RenderError::Validation(format!("drone {:?}: {m}", drone.name))
            }
            other => other,
        })?;
        all = Some(match all {
            None => s,
            Some(a) => ShowStats {
                duration_s: a.duration_s.max(s.duration_s),
                max_speed_xy_mps: a.max_speed_xy_mps.max(s.max_speed_xy_mps),
                max_speed_z_mps: a.max_speed_z_mps.max(s.max_speed_z_mps),
                max_accel_mps2: a.max_accel_mps2.max(s.max_accel_mps2),
                max_altitude_m: a.max_altitude_m.max(s.max_altitude_m),
                min_lit_altitude_m: a.min_lit_altitude_m.min(s.min_lit_altitude_m),
            },
        });
    }
    all.ok_or_else(|| RenderError::empty("show", "has no drone"))
}

/// [`validate_show`] for one drone.
fn validate_drone(drone: &ShowDrone, limits: &ShowLimits) -> Result<ShowStats, RenderError> {
    let pts = &drone.points;
    if pts.len() < 2 {
        return Err(RenderError::empty("show trajectory", "needs at least two points"));
    }
    let fail = |what: &str, value: f64, limit_name: &str, limit: f64, t: f64, p: [f64; 3]| {
        RenderError::Validation(format!(
            "{what} {value:.3} at t = {t:.2} s (position [{:.3}, {:.3}, {:.3}] m) exceeds {limit_name} = {limit}",
            p[0], p[1], p[2]
        ))
    };
    let mut stats = ShowStats {
        duration_s: pts[pts.len() - 1].0 - pts[0].0,
        max_speed_xy_mps: 0.0,
        max_speed_z_mps: 0.0,
        max_accel_mps2: 0.0,
        max_altitude_m: f64::NEG_INFINITY,
        min_lit_altitude_m: f64::INFINITY,
    };
    let mut velocities: Vec<(f64, Vector3<f64>)> = Vec::with_capacity(pts.len() - 1);
    for w in pts.windows(2) {
        let dt = w[1].0 - w[0].0;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RenderError::Validation(format!(
                "time does not increase at t = {} s (step {dt} s)",
                w[0].0
            )));
        }
        let v = (Vector3::from(w[1].1) - Vector3::from(w[0].1)) / dt;
        let xy = v.x.hypot(v.y);
        stats.max_speed_xy_mps = stats.max_speed_xy_mps.max(xy);
        stats.max_speed_z_mps = stats.max_speed_z_mps.max(v.z.abs());
        if xy > limits.max_speed_xy_mps + 1e-9 {
            return Err(fail(
                "horizontal speed (m/s)",
                xy,
                "max_speed_xy_mps",
                limits.max_speed_xy_mps,
                w[1].0,
                w[1].1,
            ));
        }
        if v.z.abs() > limits.max_speed_z_mps + 1e-9 {
            return Err(fail(
                "vertical speed (m/s)",
                v.z.abs(),
                "max_speed_z_mps",
                limits.max_speed_z_mps,
                w[1].0,
                w[1].1,
            ));
        }
        velocities.push((dt, v));
    }
    // From rest into the first segment, between segments, and from the last segment to rest.
    let mut prev = (velocities[0].0, Vector3::zeros());
    for (i, cur) in velocities
        .iter()
        .chain(std::iter::once(&(velocities[velocities.len() - 1].0, Vector3::zeros())))
        .enumerate()
    {
        let accel = (cur.1 - prev.1).norm() / ((prev.0 + cur.0) / 2.0);
        stats.max_accel_mps2 = stats.max_accel_mps2.max(accel);
        if accel > limits.max_accel_mps2 + 1e-9 {
            let (t, p) = pts[i.min(pts.len() - 1)];
            return Err(fail("acceleration (m/s²)", accel, "max_accel_mps2", limits.max_accel_mps2, t, p));
        }
        prev = *cur;
    }
    for (t, p) in pts {
        stats.max_altitude_m = stats.max_altitude_m.max(p[2]);
        if p[2] > limits.max_altitude_m + 1e-9 {
            return Err(fail("altitude (m)", p[2], "max_altitude_m", limits.max_altitude_m, *t, *p));
        }
        if p[2] < -1e-9 {
            return Err(RenderError::Validation(format!(
                "altitude {:.3} m at t = {t:.2} s is below the ground",
                p[2]
            )));
        }
        let lit = drone.lights.iter().any(|l| l.color != [0, 0, 0] && *t > l.start_s && *t <= l.end_s + 1e-9);
        if lit {
            stats.min_lit_altitude_m = stats.min_lit_altitude_m.min(p[2]);
            if p[2] < limits.min_flight_altitude_m - 1e-9 {
                return Err(RenderError::Validation(format!(
                    "altitude {:.3} m at t = {t:.2} s (lit) is below min_flight_altitude_m = {}",
                    p[2], limits.min_flight_altitude_m
                )));
            }
        }
    }
    Ok(stats)
}

/// Rounds span boundaries to the light clock, drops empty spans and merges equal neighbours.
fn quantize_lights(spans: &[LightSpan]) -> Vec<LightSpan> {
    decode_light_program(&encode_light_program(spans), "light program").unwrap_or_default()
}

/// Frames of the light program's clock per second (ledctrl durations count 1/50 s).
pub const LIGHT_TICKS_PER_S: f64 = 50.0;

fn push_varuint(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// Encodes light spans as ledctrl bytecode. Span boundaries are rounded to the light clock
/// (20 ms) independently, so rounding never accumulates along the show.
pub fn encode_light_program(spans: &[LightSpan]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut tick = 0u64;
    for span in spans {
        let end = (span.end_s * LIGHT_TICKS_PER_S).round().max(0.0) as u64;
        if end <= tick {
            continue;
        }
        let duration = end - tick;
        // A long span is split so each duration stays a modest varuint.
        let [r, g, b] = span.color;
        if span.color == [0, 0, 0] {
            out.push(6);
        } else {
            out.extend_from_slice(&[4, r, g, b]);
        }
        push_varuint(&mut out, duration);
        tick = end;
    }
    out.push(0);
    out
}

/// Decodes ledctrl bytecode into constant-colour spans (commands: end, nop, sleep, set colour,
/// set grey, set black, set white); other commands (fades, loops, pyro) are refused by name.
pub fn decode_light_program(bytes: &[u8], what: &str) -> Result<Vec<LightSpan>, RenderError> {
    let err = |problem: String| RenderError::Format { what: what.into(), problem };
    let mut i = 0usize;
    let mut t = 0u64;
    let mut spans: Vec<LightSpan> = Vec::new();
    let mut current = [0u8, 0, 0];
    let read_byte = |i: &mut usize| -> Result<u8, RenderError> {
        let b = *bytes
            .get(*i)
            .ok_or_else(|| err(format!("light program ends inside a command at byte {}", *i)))?;
        *i += 1;
        Ok(b)
    };
    let read_varuint = |i: &mut usize| -> Result<u64, RenderError> {
        let mut value = 0u64;
        let mut shift = 0u32;
        loop {
            let b = *bytes
                .get(*i)
                .ok_or_else(|| err(format!("light program ends inside a number at byte {}", *i)))?;
            *i += 1;
            if shift > 56 {
                return Err(err(format!("number too long at byte {}", *i)));
            }
            value |= ((b & 0x7f) as u64) << shift;
            shift += 7;
            if b < 0x80 {
                return Ok(value);
            }
        }
    };
    let push = |spans: &mut Vec<LightSpan>, start: u64, end: u64, color: [u8; 3]| {
        if end > start {
            let (s, e) = (start as f64 / LIGHT_TICKS_PER_S, end as f64 / LIGHT_TICKS_PER_S);
            match spans.last_mut() {
                Some(last) if last.color == color && last.end_s == s => last.end_s = e,
                _ => spans.push(LightSpan { start_s: s, end_s: e, color }),
            }
        }
    };
    while i < bytes.len() {
        let at = i;
        let command = read_byte(&mut i)?;
        let (color, duration) = match command {
            0 => break,
            1 => continue,
            2 => (current, read_varuint(&mut i)?),
            4 => {
                let c = [read_byte(&mut i)?, read_byte(&mut i)?, read_byte(&mut i)?];
                (c, read_varuint(&mut i)?)
            }
            5 => {
                let g = read_byte(&mut i)?;
                ([g, g, g], read_varuint(&mut i)?)
            }
            6 => ([0, 0, 0], read_varuint(&mut i)?),
            7 => ([255, 255, 255], read_varuint(&mut i)?),
            other => return Err(err(format!("unsupported light command {other} at byte {at}"))),
        };
        current = color;
        push(&mut spans, t, t + duration, color);
        t += duration;
    }
    Ok(spans)
}

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 with padding (RFC 4648 §4), as the light program's `data` is stored.
pub fn base64_encode(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = ((b[0] as u32) << 16) | ((b[1] as u32) << 8) | b[2] as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(B64[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Decodes standard base64 (padding optional, whitespace ignored).
pub fn base64_decode(text: &str, what: &str) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    let mut acc = 0u32;
    let mut bits = 0u32;
    for (i, c) in text.bytes().enumerate() {
        if c == b'=' || c.is_ascii_whitespace() {
            continue;
        }
        let v = B64.iter().position(|&x| x == c).ok_or_else(|| RenderError::Format {
            what: what.into(),
            problem: format!("invalid base64 character {:?} at {i}", c as char),
        })? as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

fn show_json(show: &Show) -> Value {
    let drones: Vec<Value> = show
        .drones
        .iter()
        .map(|d| {
            let points: Vec<Value> = d.points.iter().map(|(t, p)| json!([t, p, []])).collect();
            let t_first = d.points.first().map_or(0.0, |p| p.0);
            let t_last = d.points.last().map_or(0.0, |p| p.0);
            json!({
                "type": "generic",
                "settings": {
                    "name": d.name,
                    "home": d.home,
                    "landAt": d.land_at,
                    "trajectory": {"version": 1, "points": points, "takeoffTime": t_first, "landingTime": t_last},
                    "lights": {"version": 1, "data": base64_encode(&encode_light_program(&d.lights))},
                }
            })
        })
        .collect();
    let mut settings = json!({
        "cues": {"version": 1, "items": show.cues.iter().map(|(t, n)| json!({"time": t, "name": n})).collect::<Vec<_>>()},
    });
    if let Some(v) = &show.validation {
        settings["validation"] = json!({
            "maxAltitude": v.max_altitude_m,
            "maxVelocityXY": v.max_speed_xy_mps,
            "maxVelocityZ": v.max_speed_z_mps,
        });
    }
    let mut meta = json!({"sources": show.sources});
    if let Some(title) = &show.title {
        meta["title"] = json!(title);
    }
    json!({
        "version": 1,
        "environment": {"type": show.environment},
        "settings": settings,
        "swarm": {"drones": drones},
        "meta": meta,
    })
}

/// Writes a show as `.skyc`: a ZIP archive with `show.json` (deflated), validating it first.
pub fn write_skyc<W: Write + Seek>(
    show: &Show,
    limits: &ShowLimits,
    writer: W,
) -> Result<ShowStats, RenderError> {
    let stats = validate_show(show, limits)?;
    let mut zip = zip::ZipWriter::new(writer);
    let options =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let zerr = |e: zip::result::ZipError| RenderError::Image(format!("zip: {e}"));
    zip.start_file("show.json", options).map_err(zerr)?;
    let text = serde_json::to_vec(&show_json(show))
        .map_err(|e| RenderError::Format { what: "show.json".into(), problem: e.to_string() })?;
    zip.write_all(&text).map_err(|source| RenderError::Io { path: "show.json".into(), source })?;
    zip.finish().map_err(zerr)?;
    Ok(stats)
}

/// Reads a `.skyc` show: `show.json` with `$ref`s to other members resolved, checked against the
/// structure of the specification (version 1, at least one drone, each with a version-1
/// trajectory whose points are `[t, [x, y, z], [...]]`, an optional version-1 light program).
pub fn read_skyc<R: Read + Seek>(reader: R, what: &str) -> Result<Show, RenderError> {
    let ferr = |problem: String| RenderError::Format { what: what.into(), problem };
    let mut zip = zip::ZipArchive::new(reader).map_err(|e| ferr(format!("not a ZIP archive: {e}")))?;
    let mut member = |name: &str| -> Result<Value, RenderError> {
        let name = name.trim_start_matches("./");
        let mut file = zip.by_name(name).map_err(|_| ferr(format!("has no member {name:?}")))?;
        let mut text = String::new();
        file.read_to_string(&mut text).map_err(|e| ferr(format!("{name}: {e}")))?;
        serde_json::from_str(&text).map_err(|e| ferr(format!("{name}: {e}")))
    };
    let mut root = member("show.json")?;
    resolve_refs(&mut root, &mut member, 0)?;
    let field = |path: &str| ferr(format!("show.json: {path}"));
    if root.get("version").and_then(Value::as_u64) != Some(1) {
        return Err(field(&format!(
            "version must be 1, got {}",
            root.get("version").unwrap_or(&Value::Null)
        )));
    }
    let drones_json = root
        .pointer("/swarm/drones")
        .and_then(Value::as_array)
        .ok_or_else(|| field("swarm.drones is missing"))?;
    if drones_json.is_empty() {
        return Err(field("swarm.drones is empty: a show needs a drone"));
    }
    let num3 = |v: &Value, path: &str| -> Result<[f64; 3], RenderError> {
        let a = v
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| field(&format!("{path} must be [x, y, z]")))?;
        let mut out = [0.0; 3];
        for (k, x) in a.iter().enumerate() {
            out[k] = x
                .as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| field(&format!("{path}[{k}] must be a finite number")))?;
        }
        Ok(out)
    };
    let mut drones = Vec::new();
    for (i, d) in drones_json.iter().enumerate() {
        let s = d.get("settings").ok_or_else(|| field(&format!("swarm.drones[{i}].settings is missing")))?;
        let tr = s
            .get("trajectory")
            .ok_or_else(|| field(&format!("swarm.drones[{i}].settings.trajectory is missing")))?;
        let tpath = format!("swarm.drones[{i}].settings.trajectory");
        if tr.get("version").and_then(Value::as_u64) != Some(1) {
            return Err(field(&format!("{tpath}.version must be 1")));
        }
        let pts = tr
            .get("points")
            .and_then(Value::as_array)
            .filter(|p| !p.is_empty())
            .ok_or_else(|| field(&format!("{tpath}.points must be a non-empty list")))?;
        let mut points = Vec::with_capacity(pts.len());
        for (k, p) in pts.iter().enumerate() {
            let a = p
                .as_array()
                .filter(|a| a.len() >= 2)
                .ok_or_else(|| field(&format!("{tpath}.points[{k}] must be [t, [x, y, z], [...]]")))?;
            let t = a[0]
                .as_f64()
                .filter(|t| t.is_finite())
                .ok_or_else(|| field(&format!("{tpath}.points[{k}][0] must be a time")))?;
            let pos = num3(&a[1], &format!("{tpath}.points[{k}][1]"))?;
            if let Some(controls) = a.get(2) {
                let c = controls
                    .as_array()
                    .ok_or_else(|| field(&format!("{tpath}.points[{k}][2] must be a list")))?;
                if k == 0 && !c.is_empty() {
                    return Err(field(&format!("{tpath}.points[0] (the start) must have no control points")));
                }
                if !c.is_empty() {
                    return Err(field(&format!("{tpath}.points[{k}] has Bézier control points; this reader takes straight segments only")));
                }
            }
            points.push((t, pos));
        }
        let lights = match s.get("lights") {
            None => Vec::new(),
            Some(l) => {
                let lpath = format!("swarm.drones[{i}].settings.lights");
                if l.get("version").and_then(Value::as_u64) != Some(1) {
                    return Err(field(&format!("{lpath}.version must be 1")));
                }
                let data = l
                    .get("data")
                    .and_then(Value::as_str)
                    .ok_or_else(|| field(&format!("{lpath}.data must be a base64 string")))?;
                decode_light_program(&base64_decode(data, what)?, what)?
            }
        };
        let home = match s.get("home") {
            Some(h) => num3(h, &format!("swarm.drones[{i}].settings.home"))?,
            None => points[0].1,
        };
        let land_at = match s.get("landAt") {
            Some(h) => num3(h, &format!("swarm.drones[{i}].settings.landAt"))?,
            None => points[points.len() - 1].1,
        };
        let name = s.get("name").and_then(Value::as_str).unwrap_or("").to_string();
        drones.push(ShowDrone { name, home, land_at, points, lights });
    }
    let environment =
        root.pointer("/environment/type").and_then(Value::as_str).unwrap_or("outdoor").to_string();
    if environment != "indoor" && environment != "outdoor" {
        return Err(field(&format!("environment.type must be indoor or outdoor, got {environment:?}")));
    }
    let cues = root
        .pointer("/settings/cues/items")
        .and_then(Value::as_array)
        .map(|items| {
            items
                .iter()
                .filter_map(|c| Some((c.get("time")?.as_f64()?, c.get("name")?.as_str()?.to_string())))
                .collect()
        })
        .unwrap_or_default();
    let validation = root.pointer("/settings/validation").map(|v| {
        let d = ShowLimits::default();
        let get = |k: &str, default: f64| v.get(k).and_then(Value::as_f64).unwrap_or(default);
        ShowLimits {
            max_altitude_m: get("maxAltitude", d.max_altitude_m),
            max_speed_xy_mps: get("maxVelocityXY", d.max_speed_xy_mps),
            max_speed_z_mps: get("maxVelocityZ", d.max_speed_z_mps),
            ..d
        }
    });
    let sources = root
        .pointer("/meta/sources")
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(|s| s.as_str().map(String::from)).collect())
        .unwrap_or_default();
    let title = root.pointer("/meta/title").and_then(Value::as_str).map(String::from);
    Ok(Show { title, environment, cues, validation, sources, drones })
}

/// Replaces `{"$ref": "./member.json#"}` objects by the member's JSON (as Skybrush's loader does
/// inside the archive), up to a small depth.
fn resolve_refs(
    value: &mut Value,
    member: &mut dyn FnMut(&str) -> Result<Value, RenderError>,
    depth: usize,
) -> Result<(), RenderError> {
    if depth > 8 {
        return Ok(());
    }
    if let Some(target) = value.get("$ref").and_then(Value::as_str).map(String::from) {
        let name = target.split('#').next().unwrap_or("").to_string();
        let mut resolved = member(&name)?;
        resolve_refs(&mut resolved, member, depth + 1)?;
        *value = resolved;
        return Ok(());
    }
    match value {
        Value::Object(map) => {
            for v in map.values_mut() {
                resolve_refs(v, member, depth)?;
            }
        }
        Value::Array(items) => {
            for v in items {
                resolve_refs(v, member, depth)?;
            }
        }
        _ => {}
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_and_matches_rfc4648() {
        assert_eq!(base64_encode(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64_encode(b"fo"), "Zm8=");
        assert_eq!(base64_encode(b"f"), "Zg==");
        for n in 0..40u8 {
            let bytes: Vec<u8> = (0..n).map(|i| i.wrapping_mul(37).wrapping_add(200)).collect();
            assert_eq!(base64_decode(&base64_encode(&bytes), "t").unwrap(), bytes);
        }
        // The light program of Skybrush's own test show (skybrush.js show-format fixtures):
        // "B6MQAA==" is 7 (set white), 0xA3 0x10 (varuint 2083 frames of 20 ms), 0 (end).
        assert_eq!(base64_decode("B6MQAA==", "t").unwrap(), vec![7, 0xA3, 0x10, 0]);
        let spans = decode_light_program(&[7, 0xA3, 0x10, 0], "t").unwrap();
        assert_eq!(spans, vec![LightSpan { start_s: 0.0, end_s: 2083.0 / 50.0, color: [255, 255, 255] }]);
    }

    #[test]
    fn light_program_round_trips_on_the_20_ms_clock() {
        let spans = vec![
            LightSpan { start_s: 0.0, end_s: 3.0, color: [0, 0, 0] },
            LightSpan { start_s: 3.0, end_s: 5.5, color: [255, 165, 0] },
            LightSpan { start_s: 5.5, end_s: 400.0, color: [0, 0, 0] },
        ];
        assert_eq!(decode_light_program(&encode_light_program(&spans), "t").unwrap(), spans);
        assert!(decode_light_program(&[8, 1, 2, 3, 4], "t").unwrap_err().to_string().contains("command 8"));
        assert!(decode_light_program(&[4, 1, 2], "t").unwrap_err().to_string().contains("ends inside"));
    }

    #[test]
    fn rest_to_rest_ends_exactly_and_keeps_its_limits() {
        let d = rest_to_rest(1.0, 0.5, 0.5, 1.0 / 30.0);
        assert_eq!(*d.last().unwrap(), 1.0);
        for w in d.windows(2) {
            assert!((w[1] - w[0]) * 30.0 <= 0.5 + 1e-9);
        }
    }
}
