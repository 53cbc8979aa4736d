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

use std::io::{Seek, Write};

use base64::Engine as _;

use fls_core::Trajectory;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use crate::RenderError;

mod binary;
mod build;
mod describe;
mod lights;
mod read;

pub use binary::{encoded_sizes, EncodedSizes, CRAZYFLIE_TRAJECTORY_MEMORY_BYTES, MAX_BLOCK_BYTES};
use build::build_drone;
pub use lights::{decode_light_program, encode_light_program, LIGHT_TICKS_PER_S};
pub use read::read_skyc;

/// Base64 as the light program's `data` is stored (RFC 4648 standard alphabet; padding written,
/// optional when read).
pub(crate) const BASE64: base64::engine::GeneralPurpose = base64::engine::GeneralPurpose::new(
    &base64::alphabet::STANDARD,
    base64::engine::GeneralPurposeConfig::new()
        .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
);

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
    /// Lowest altitude while the letter is flown, m (default 0.3, clear of the ground effect;
    /// Skybrush's `minNavAltitude`).
    pub min_flight_altitude_m: f64,
    /// Also fit a Crazyflie: every drone's trajectory within its 4 KiB trajectory memory, and
    /// within ±32.767 m (default false: ArduPilot's show firmware, whose limit is Skybrush's 65,535
    /// bytes per block). Not stored in the show.
    #[serde(default)]
    pub crazyflie: bool,
}

impl Default for ShowLimits {
    fn default() -> Self {
        ShowLimits {
            max_speed_xy_mps: 1.0,
            max_speed_z_mps: 1.0,
            max_accel_mps2: 5.66,
            max_altitude_m: 2.5,
            min_flight_altitude_m: 0.3,
            crazyflie: false,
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
    /// Drop keyframes that stay within this distance of the segment over them at their time, m
    /// (default 0: every setpoint a keyframe). Fewer, longer segments make a small show: a
    /// Crazyflie needs one (`ShowLimits::crazyflie`).
    pub simplify_tolerance_m: f64,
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
            simplify_tolerance_m: 0.0,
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
        if !(self.simplify_tolerance_m.is_finite() && (0.0..=0.05).contains(&self.simplify_tolerance_m)) {
            return Err(RenderError::invalid(
                "simplify_tolerance_m",
                self.simplify_tolerance_m,
                "must be in [0, 0.05] m",
            ));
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
    /// `environment.cameras`: the views a player offers (ours: one facing the letter).
    pub cameras: Vec<ShowCamera>,
}

/// A camera of `environment.cameras` (Skybrush's convention, that of Blender: the identity
/// orientation looks down −z with +y up in the picture).
#[derive(Debug, Clone, PartialEq)]
pub struct ShowCamera {
    /// Its name.
    pub name: String,
    /// Position, show coordinates (m, z up).
    pub position: [f64; 3],
    /// Orientation, a unit quaternion `[w, x, y, z]`.
    pub orientation: [f64; 4],
    /// The view a player starts from.
    pub default: bool,
}

impl ShowCamera {
    /// A camera `distance_m` in front of (−y of) the point `at`, looking along +y at a letter
    /// drawn in the x–z plane, z up in the picture and +x to the right: the identity's −z view
    /// turned to +y by +90° about x.
    pub fn facing_letter(at: [f64; 3], distance_m: f64) -> Self {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        ShowCamera {
            name: "Facing the letter".into(),
            position: [at[0], at[1] - distance_m, at[2]],
            orientation: [h, h, 0.0, 0.0],
            default: true,
        }
    }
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
    /// Keyframes of the largest drone's trajectory.
    pub max_keyframes: usize,
    /// The largest drone's trajectory in Skybrush's binary show format, bytes (≤ 65,535).
    pub max_trajectory_block_bytes: usize,
    /// The largest drone's trajectory in a Crazyflie's memory, bytes (≤ 4,096 to fly there).
    pub max_crazyflie_trajectory_bytes: usize,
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
    crate::fleet_fps(trajectories, "show")?;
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
    let cameras = vec![letter_camera(&drones)];
    let show = Show {
        title: Some(opts.title.clone()),
        environment: "indoor".into(),
        cues,
        validation: Some(opts.limits.clone()),
        sources: opts.sources.clone(),
        drones,
        cameras,
    };
    let stats = validate_show(&show, &opts.limits)?;
    Ok((show, stats))
}

/// A camera facing the drones' lit keyframes from twice their extent away (at least 2 m): a
/// player's default indoor view looks along +x, which shows a letter in the x–z plane edge-on.
fn letter_camera(drones: &[ShowDrone]) -> ShowCamera {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for d in drones {
        for (t, p) in &d.points {
            if d.lights.iter().any(|l| l.color != [0, 0, 0] && *t > l.start_s && *t <= l.end_s) {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
    }
    if !lo[0].is_finite() {
        (lo, hi) = ([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]);
    }
    let extent = (hi[0] - lo[0]).max(hi[2] - lo[2]);
    let centre = [(lo[0] + hi[0]) / 2.0, lo[1], (lo[2] + hi[2]) / 2.0];
    ShowCamera::facing_letter(centre, (2.0 * extent).max(2.0))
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
                max_keyframes: a.max_keyframes.max(s.max_keyframes),
                max_trajectory_block_bytes: a.max_trajectory_block_bytes.max(s.max_trajectory_block_bytes),
                max_crazyflie_trajectory_bytes: a
                    .max_crazyflie_trajectory_bytes
                    .max(s.max_crazyflie_trajectory_bytes),
            },
        });
    }
    all.ok_or_else(|| RenderError::empty("show", "has no drone"))
}

/// The drone's show fits one block of the binary show format (and, for a Crazyflie, its memory).
fn check_sizes(drone: &ShowDrone, limits: &ShowLimits, stats: &mut ShowStats) -> Result<(), RenderError> {
    let sizes = encoded_sizes(drone);
    stats.max_trajectory_block_bytes = sizes.trajectory_block_bytes;
    stats.max_crazyflie_trajectory_bytes = sizes.crazyflie_trajectory_bytes;
    let fewer = "fewer keyframes (fls export skyc --simplify MM) or fewer passes";
    if sizes.trajectory_block_bytes > MAX_BLOCK_BYTES {
        return Err(RenderError::Validation(format!(
            "the trajectory takes {} bytes in Skybrush's binary show format ({} keyframes); one block holds at most {MAX_BLOCK_BYTES}, so the upload would fail: use {fewer}",
            sizes.trajectory_block_bytes,
            drone.points.len()
        )));
    }
    if sizes.light_block_bytes > MAX_BLOCK_BYTES {
        return Err(RenderError::Validation(format!(
            "the light program takes {} bytes; one block of Skybrush's binary show format holds at most {MAX_BLOCK_BYTES}",
            sizes.light_block_bytes
        )));
    }
    if limits.crazyflie && sizes.crazyflie_trajectory_bytes > CRAZYFLIE_TRAJECTORY_MEMORY_BYTES {
        return Err(RenderError::Validation(format!(
            "the trajectory needs {} bytes of a Crazyflie's trajectory memory ({} segments); it holds {CRAZYFLIE_TRAJECTORY_MEMORY_BYTES}: use {fewer}",
            sizes.crazyflie_trajectory_bytes,
            sizes.segments
        )));
    }
    if limits.crazyflie && sizes.scale != 1 {
        return Err(RenderError::Validation(format!(
            "the show reaches beyond ±32.767 m of its origin (scale {}); a Crazyflie takes scale 1 only",
            sizes.scale
        )));
    }
    Ok(())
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
        max_keyframes: pts.len(),
        max_trajectory_block_bytes: 0,
        max_crazyflie_trajectory_bytes: 0,
    };
    check_sizes(drone, limits, &mut stats)?;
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
                    "lights": {"version": 1, "data": BASE64.encode(encode_light_program(&d.lights))},
                }
            })
        })
        .collect();
    let mut settings = json!({
        "cues": {"version": 1, "items": show.cues.iter().map(|(t, n)| json!({"time": t, "name": n})).collect::<Vec<_>>()},
    });
    if let Some(v) = &show.validation {
        // Skybrush Studio's keys; ours has one acceleration limit for every direction.
        settings["validation"] = json!({
            "maxAltitude": v.max_altitude_m,
            "maxVelocityXY": v.max_speed_xy_mps,
            "maxVelocityZ": v.max_speed_z_mps,
            "maxAccelerationXY": v.max_accel_mps2,
            "maxAccelerationZ": v.max_accel_mps2,
            "minNavAltitude": v.min_flight_altitude_m,
        });
    }
    let mut environment = json!({"type": show.environment});
    if !show.cameras.is_empty() {
        let cameras: Vec<Value> = show
            .cameras
            .iter()
            .map(|c| {
                json!({"name": c.name, "type": "perspective", "position": c.position,
                       "orientation": c.orientation, "default": c.default})
            })
            .collect();
        environment["cameras"] = json!(cameras);
    }
    let mut meta = json!({"sources": show.sources});
    if let Some(title) = &show.title {
        meta["title"] = json!(title);
    }
    json!({
        "version": 1,
        "environment": environment,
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

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::build::rest_to_rest;
    use super::*;

    #[test]
    fn skybrush_light_data_decodes() {
        use base64::Engine as _;
        // The light program of Skybrush's own test show (skybrush.js show-format fixtures):
        // "B6MQAA==" is 7 (set white), 0xA3 0x10 (varuint 2083 frames of 20 ms), 0 (end).
        assert_eq!(BASE64.decode("B6MQAA==").unwrap(), vec![7, 0xA3, 0x10, 0]);
        assert_eq!(BASE64.decode("B6MQAA").unwrap(), vec![7, 0xA3, 0x10, 0], "padding is optional");
        assert_eq!(BASE64.encode([7u8, 0xA3, 0x10, 0]), "B6MQAA==");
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
