//! Laying one drone's show out: takeoff, hold, the ease into the letter, the passes with their
//! light spans, the ease out, hold and landing, as keyframes a whole number of τ after takeoff.

use fls_core::Trajectory;
use nalgebra::{Point3, Vector3};

use super::lights::quantize_lights;
use super::{binary, LightSpan, ShowDrone, SkycOptions};
use crate::RenderError;

/// A trapezoid (or triangle) move over `distance` m from rest to rest, sampled every `tau_s`:
/// the distance travelled at each sample after the start, the last exactly `distance`.
pub(super) fn rest_to_rest(distance: f64, speed: f64, accel: f64, tau_s: f64) -> Vec<f64> {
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
pub(super) fn keyframe_s(k: usize, tau: f64) -> f64 {
    (k as f64 * tau * 1000.0).round() / 1000.0
}

/// A show's cues: `(time_s, name)`.
type Cues = Vec<(f64, String)>;

/// A drone's keyframes as they are laid: every one a whole number of τ after takeoff (no summed
/// rounding errors).
struct Keyframes {
    tau: f64,
    k: usize,
    t: f64,
    pts: Vec<(f64, Point3<f64>)>,
}

impl Keyframes {
    /// The next keyframe, at `p`.
    fn push(&mut self, p: Point3<f64>) {
        self.k += 1;
        self.t = keyframe_s(self.k, self.tau);
        self.pts.push((self.t, p));
    }

    fn last(&self) -> Point3<f64> {
        self.pts[self.pts.len() - 1].1
    }
}

/// Adds the span `start..end` in `color`, joining it to the last span when that ends there in
/// the same colour.
fn push_light(lights: &mut Vec<LightSpan>, start: f64, end: f64, color: [u8; 3]) {
    if end <= start {
        return;
    }
    match lights.last_mut() {
        Some(last) if last.color == color && (last.end_s - start).abs() < 1e-9 => last.end_s = end,
        _ => lights.push(LightSpan { start_s: start, end_s: end, color }),
    }
}

const BLACK: [u8; 3] = [0, 0, 0];

/// One drone of a show: its keyframes and light program, the show's cues, and the keyframe at
/// which its first pass starts; `extra_hold` keyframes of hover are added before it eases in.
pub(super) fn build_drone(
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

    let mut kf = Keyframes { tau, k: 0, t: 0.0, pts: vec![(0.0, home)] };
    let mut lights: Vec<LightSpan> = Vec::new();
    let mut cues: Vec<(f64, String)> = vec![(0.0, "takeoff".into())];
    // Takeoff: straight up to the hover point.
    for d in rest_to_rest(hover.z, opts.climb_speed_mps, opts.ease_accel_mps2, tau) {
        kf.push(home + Vector3::new(0.0, 0.0, d));
    }
    // Hold, then ease in.
    let hold_steps = (opts.hold_s / tau).round() as usize;
    for _ in 0..hold_steps + extra_hold {
        kf.push(hover);
    }
    for p in ease_in.iter().skip(1) {
        kf.push(*p);
    }
    // The ease ends exactly at the start; without one (a trajectory starting at rest) fly there.
    if (kf.last() - p0).norm() > 1e-12 {
        kf.push(p0);
    }
    push_light(&mut lights, 0.0, kf.t, BLACK);
    let lead_in = kf.k;
    fly_passes(trajectory, opts, lift, &mut kf, &mut lights, &mut cues);
    // Ease out, hold, land.
    let n = kf.pts.len();
    let v_last = (kf.pts[n - 1].1 - kf.pts[n - 2].1) / tau;
    for p in ease(kf.last(), v_last, opts.ease_accel_mps2, tau, false).into_iter().skip(1) {
        kf.push(p);
    }
    let stop = kf.last();
    cues.push((kf.t, "landing".into()));
    for _ in 0..hold_steps {
        kf.push(stop);
    }
    for d in rest_to_rest(stop.z, opts.climb_speed_mps, opts.ease_accel_mps2, tau) {
        kf.push(stop - Vector3::new(0.0, 0.0, d));
    }
    let lights_end = lights.last().map_or(0.0, |l| l.end_s);
    push_light(&mut lights, lights_end, kf.t, BLACK);
    let land_at = kf.last();
    // The light clock ticks every 20 ms: keep the spans as the file will hold them, so what we
    // validate is what is written and a written show reads back equal.
    let lights = quantize_lights(&lights);

    let points: Vec<(f64, [f64; 3])> = kf.pts.into_iter().map(|(t, p)| (t, p.into())).collect();
    let drone = ShowDrone {
        name: name.into(),
        home: home.into(),
        land_at: land_at.into(),
        points: binary::simplify_keyframes(&points, opts.simplify_tolerance_m),
        lights,
    };
    Ok((drone, cues, lead_in))
}

/// The passes, each fragment's setpoints as keyframes and its light as a span; the last pass
/// without its return fragment (unless `last_pass_return`).
fn fly_passes(
    trajectory: &Trajectory,
    opts: &SkycOptions,
    lift: Vector3<f64>,
    kf: &mut Keyframes,
    lights: &mut Vec<LightSpan>,
    cues: &mut Cues,
) {
    let n_frag = trajectory.fragments.len();
    for pass in 1..=opts.repeat {
        cues.push((kf.t, format!("pass {pass}")));
        let last_pass = pass == opts.repeat;
        for (i, f) in trajectory.fragments.iter().enumerate() {
            if last_pass
                && !opts.last_pass_return
                && i + 1 == n_frag
                && f.state == fls_core::SegmentState::Return
                && n_frag > 1
            {
                break;
            }
            let start = kf.t;
            for p in &f.positions {
                kf.push(p + lift);
            }
            push_light(lights, start, kf.t, if f.state.is_lit() { opts.led_color } else { BLACK });
        }
    }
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
