//! From a shape and settings to a sampled trajectory.

use nalgebra::{Point3, Vector3};

use crate::letters::Shape;
use crate::path::{line_length, Curve, Segment, WritingPath};
use crate::profile::{
    exact_distances, exact_distances_curved, linspace01, reference_constant_count, reference_distances,
};
use crate::{PlanError, PlannerSettings, Profile};
use fls_core::trajectory::Animation;
use fls_core::{Fragment, SegmentState, Trajectory, TrajectoryMeta};

/// The result of planning one shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The shape's name.
    pub name: String,
    /// The settings used.
    pub settings: PlannerSettings,
    /// The writing path (letter frame, before centring).
    pub path: WritingPath,
    /// Each segment's samples (its sampled path, first sample included; before centring).
    pub samples: Vec<Vec<Point3<f64>>>,
    /// The x offset added to trajectory positions (−width/2 for design shapes).
    pub x_offset_m: f64,
    /// With the exact profile: each segment's sample distances along its curve, m (sample k is the
    /// curve's point at `distances_m[segment][k]`). `None` for the reference profile, which samples
    /// constant-speed splines by parameter rather than distance.
    pub distances_m: Option<Vec<Vec<f64>>>,
    /// The trajectory.
    pub trajectory: Trajectory,
}

impl Plan {
    /// The reference animation data: each segment's whole sampled path, no offset.
    pub fn animation(&self) -> Animation {
        Animation {
            duration_s: self.trajectory.reference_duration_s,
            segments: self
                .path
                .segments
                .iter()
                .zip(&self.samples)
                .map(|(seg, s)| (seg.state, s.clone()))
                .collect(),
        }
    }

    /// Control points of each lit segment, centred like the trajectory (for figures).
    pub fn centred_control_points(&self) -> Vec<Vec<Point3<f64>>> {
        let off = Vector3::new(self.x_offset_m, 0.0, 0.0);
        self.path
            .segments
            .iter()
            .filter(|s| s.state == SegmentState::Lit)
            .map(|s| s.control_points.iter().map(|p| p + off).collect())
            .collect()
    }

    /// Each segment's state and sampled path, centred like the trajectory (for figures).
    pub fn centred_segments(&self) -> Vec<(SegmentState, Vec<Point3<f64>>)> {
        let off = Vector3::new(self.x_offset_m, 0.0, 0.0);
        self.path
            .segments
            .iter()
            .zip(&self.samples)
            .map(|(seg, s)| (seg.state, s.iter().map(|p| p + off).collect()))
            .collect()
    }
}

/// The exact profile's distances along a segment's curve.
fn exact_segment_distances(curve: &Curve, settings: &PlannerSettings) -> Vec<f64> {
    let length = curve.length();
    match curve {
        Curve::Spline(c) if settings.accel_mps2 > 0.0 => {
            // Cells of about 2 mm: the speed limit from curvature is sampled finely enough for the
            // tightest turns of letter strokes (radii of a centimetre and more); the acceleration
            // limit holds exactly whatever the cell size.
            let cells = ((length / 2e-3).ceil() as usize).clamp(64, 20_000);
            exact_distances_curved(
                length,
                settings.speed_mps,
                settings.accel_mps2,
                settings.tau_s(),
                cells,
                |s| c.curvature(c.u_at_length_approx(s)),
            )
        }
        _ => exact_distances(length, settings.speed_mps, settings.accel_mps2, settings.tau_s()),
    }
}

/// Samples one segment's curve under the settings; with the exact profile also returns the
/// samples' distances along the curve.
fn sample_segment(
    segment: &Segment,
    settings: &PlannerSettings,
    options: &PathOptions,
) -> (Vec<Point3<f64>>, Option<Vec<f64>>) {
    let curve = &segment.curve;
    match settings.profile {
        Profile::Exact => {
            let distances = exact_segment_distances(curve, settings);
            let mut points: Vec<Point3<f64>> = distances.iter().map(|&s| curve.point_at_length(s)).collect();
            // Both ends exactly at the segment's control points (the spline reaches them only up to
            // rounding).
            if let (Some(first), Some(p)) = (points.first_mut(), segment.control_points.first()) {
                *first = *p;
            }
            if let (Some(last), Some(p)) = (points.last_mut(), segment.control_points.last()) {
                *last = *p;
            }
            (points, Some(distances))
        }
        Profile::Reference => (sample_reference(curve, settings, options.even_spacing), None),
    }
}

/// The original planner's sampling of one segment (reference/mopl/ALGORITHM.md). With `even` a
/// constant-speed spline keeps the original's number of samples but spreads them evenly along its
/// length instead of evenly in the spline's parameter (which makes the speed vary along the curve).
fn sample_reference(curve: &Curve, settings: &PlannerSettings, even: bool) -> Vec<Point3<f64>> {
    let dt = settings.tau_s();
    let accelerating = settings.accel_mps2 > 0.0;
    match (accelerating, curve) {
        (true, _) => match curve {
            Curve::Line { from, to } => {
                let length = line_length(from, to);
                if length < 1e-6 {
                    return vec![*from];
                }
                let direction = (to - from) / length;
                reference_distances(length, settings.speed_mps, settings.accel_mps2, dt)
                    .into_iter()
                    .map(|d| from + direction * d)
                    .collect()
            }
            Curve::Spline(c) => {
                // The original tabulates |C'(u)| at 2000 equally spaced u, integrates cumulatively
                // with the trapezoid rule, and maps distances to u by linear interpolation.
                let us = linspace01(2000);
                let speeds: Vec<f64> = us.iter().map(|&u| c.speed(u)).collect();
                let mut table = Vec::with_capacity(us.len());
                table.push(0.0);
                for i in 1..us.len() {
                    let prev = table[i - 1];
                    table.push(prev + (us[i] - us[i - 1]) * (speeds[i] + speeds[i - 1]) / 2.0);
                }
                let length = table[table.len() - 1];
                reference_distances(length, settings.speed_mps, settings.accel_mps2, dt)
                    .into_iter()
                    .map(|d| c.spline.point(interp(d, &table, &us)))
                    .collect()
            }
        },
        (false, _) => match curve {
            Curve::Line { from, to } => {
                let n = reference_constant_count(line_length(from, to), settings.speed_mps, settings.fps);
                let delta = to - from;
                linspace01(n).into_iter().map(|t| from + delta * t).collect()
            }
            Curve::Spline(c) => {
                let n = reference_constant_count(c.length_adaptive(), settings.speed_mps, settings.fps);
                if even {
                    let length = c.length();
                    let mut points: Vec<Point3<f64>> =
                        linspace01(n).into_iter().map(|f| curve.point_at_length(f * length)).collect();
                    if let Some(last) = points.last_mut() {
                        *last = c.spline.point(1.0);
                    }
                    points
                } else {
                    linspace01(n).into_iter().map(|u| c.spline.point(u)).collect()
                }
            }
        },
    }
}

/// numpy's `interp(x, xp, fp)` for increasing `xp`: clamps outside, linear inside.
fn interp(x: f64, xp: &[f64], fp: &[f64]) -> f64 {
    let n = xp.len();
    if x <= xp[0] {
        return fp[0];
    }
    if x >= xp[n - 1] {
        return fp[n - 1];
    }
    let j = xp.partition_point(|&v| v <= x) - 1;
    let (x0, x1) = (xp[j], xp[j + 1]);
    if x1 == x0 {
        return fp[j];
    }
    let slope = (fp[j + 1] - fp[j]) / (x1 - x0);
    slope * (x - x0) + fp[j]
}

/// Plans one shape: writing path, per-segment samples, trajectory.
pub fn plan_shape(shape: &Shape, settings: &PlannerSettings) -> Result<Plan, PlanError> {
    plan_shape_with(shape, settings, &PathOptions::default())
}

/// Choices about the writing path beyond the paper's (the fls pipeline's planner levers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PathOptions {
    /// Make the RETURN move a curve tangent to the strokes it joins
    /// ([`WritingPath::smooth_return`]). Default false (the paper's straight return).
    pub smooth_return: bool,
    /// With the reference profile at constant speed: keep the original's number of setpoints per
    /// spline (so its timing) but space them evenly along the curve, not evenly in the spline
    /// parameter. Default false (the original's sampling).
    pub even_spacing: bool,
}

/// [`plan_shape`] with path options.
pub fn plan_shape_with(
    shape: &Shape,
    settings: &PlannerSettings,
    options: &PathOptions,
) -> Result<Plan, PlanError> {
    settings.validate()?;
    let strokes = shape.scaled_strokes(settings.width_m, settings.height_m);
    let mut path = WritingPath::from_named_strokes(&strokes, &shape.name)?;
    if options.smooth_return {
        path.smooth_return()?;
    }
    check_path_length(&path, settings, &shape.name)?;
    Ok(plan_path(&shape.name, path, shape.x_offset_m(settings.width_m), settings, options))
}

/// The most setpoints a plan may have: at 30 fps, 55 minutes of flight, where a letter takes a few
/// hundred and a battery lasts minutes. Sampling a long spline grows faster than its setpoints
/// (found fuzzing, issue 31: a 3-point stroke reaching 6.7 km out, 534 000 samples, took 16 s to
/// plan in a release build; a 2.4 km one at the bound, 0.4 s), so a longer path is refused before
/// it is sampled.
pub const MAX_SETPOINTS: usize = 100_000;

/// Refuses a path whose setpoints at the cruise speed alone (acceleration only adds more) would be
/// more than [`MAX_SETPOINTS`].
///
/// # Errors
/// [`PlanError::TooLong`] naming the shape, the length and the count.
pub fn check_path_length(
    path: &WritingPath,
    settings: &PlannerSettings,
    what: &str,
) -> Result<(), PlanError> {
    let length_m: f64 = path.segments.iter().map(|s| s.curve.length()).sum();
    let setpoints = length_m / (settings.speed_mps * settings.tau_s());
    // Also refuses NaN (a curve whose length could not be computed).
    if setpoints.is_nan() || setpoints > MAX_SETPOINTS as f64 {
        return Err(PlanError::TooLong {
            what: what.to_string(),
            length_m,
            setpoints,
            speed_mps: settings.speed_mps,
        });
    }
    Ok(())
}

/// Plans a writing path built by the caller (e.g. one FLS's share of a letter, [`crate::fleet`]):
/// per-segment samples and the trajectory, positions offset by `x_offset_m` in x. The path's
/// options other than sampling (`smooth_return`) are the caller's to apply first.
pub fn plan_path(
    name: &str,
    path: WritingPath,
    x_offset_m: f64,
    settings: &PlannerSettings,
    options: &PathOptions,
) -> Plan {
    let mut samples = Vec::with_capacity(path.segments.len());
    let mut distances = Vec::with_capacity(path.segments.len());
    for segment in &path.segments {
        let (points, along) = sample_segment(segment, settings, options);
        samples.push(points);
        distances.push(along);
    }
    let distances_m = distances.into_iter().collect::<Option<Vec<Vec<f64>>>>();
    let trajectory = assemble(&path, &samples, x_offset_m, settings, name);
    Plan { name: name.to_string(), settings: *settings, path, samples, x_offset_m, distances_m, trajectory }
}

/// Builds the trajectory from segment samples (reference/mopl/ALGORITHM.md, "From segment samples
/// to the trajectory file"): offset, drop each fragment's first sample, cyclic forward-difference
/// velocities, the reference `duration`.
fn assemble(
    path: &WritingPath,
    samples: &[Vec<Point3<f64>>],
    x_offset_m: f64,
    settings: &PlannerSettings,
    name: &str,
) -> Trajectory {
    let offset = Vector3::new(x_offset_m, 0.0, 0.0);
    let dt = settings.tau_s();
    let start_position = samples.first().and_then(|s| s.first()).map_or(Point3::origin(), |p| p + offset);
    let mut fragments: Vec<Fragment> = path
        .segments
        .iter()
        .zip(samples)
        .map(|(seg, s)| Fragment {
            state: seg.state,
            positions: s.iter().skip(1).map(|p| p + offset).collect(),
            velocities: Vec::new(),
            accelerations: None,
        })
        .collect();
    fill_velocities(&mut fragments, dt);
    let polyline: f64 = samples.iter().map(|s| s.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>()).sum();
    let mut trajectory = Trajectory {
        fps: settings.fps,
        reference_duration_s: polyline / settings.speed_mps,
        start_position,
        fragments,
        meta: TrajectoryMeta {
            letter: Some(name.to_string()),
            profile: Some(settings.profile.as_str().to_string()),
            speed_mps: Some(settings.speed_mps),
            accel_mps2: Some(settings.accel_mps2),
            width_m: Some(settings.width_m),
            height_m: Some(settings.height_m),
        },
    };
    // The exact profile carries its acceleration feed-forward; the reference profile stays what the
    // original planner wrote (position and velocity only).
    if settings.profile == Profile::Exact {
        trajectory.derive_accelerations();
    }
    trajectory
}

/// Sets each fragment's velocities to the reference's cyclic forward difference over the
/// concatenated positions: `velocity[i] = (position[i+1] − position[i]) / dt`, the last pointing at
/// the first (DESIGN §3).
pub(crate) fn fill_velocities(fragments: &mut [Fragment], dt: f64) {
    let flat: Vec<Point3<f64>> = fragments.iter().flat_map(|f| f.positions.iter().copied()).collect();
    let mut k = 0;
    for f in fragments.iter_mut() {
        f.velocities = (0..f.positions.len())
            .map(|i| {
                let next = flat[(k + i + 1) % flat.len()];
                (next - f.positions[i]) / dt
            })
            .collect();
        k += f.positions.len();
    }
}

/// The original's file name for a plan: `N_0.4x0.6m_fps30_speed0.75_accel0.1`, without the accel
/// part for constant speed.
pub fn reference_name(name: &str, s: &PlannerSettings) -> String {
    let accel = if s.accel_mps2 > 0.0 { format!("_accel{}", py_num(s.accel_mps2)) } else { String::new() };
    format!(
        "{name}_{}x{}m_fps{}_speed{}{accel}",
        py_num(s.width_m),
        py_num(s.height_m),
        py_num(s.fps),
        py_num(s.speed_mps)
    )
}

fn py_num(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}
