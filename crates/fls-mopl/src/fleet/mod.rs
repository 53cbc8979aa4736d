//! Several FLSs per letter (the paper's second future-work item): split a letter's lit strokes
//! among k FLSs, time them on one clock, and check their separation over the whole timed plan.
//!
//! **Pieces.** The letter's strokes, and — while there are fewer than [`FleetOptions::max_pieces`]
//! — the longest one cut in two at the middle of its length (a line at its midpoint, a curve into
//! two halves sampled on the curve itself). Every piece set from "no cuts" to "max cuts" is
//! searched.
//!
//! **Who draws what.** Each FLS has a parking spot in a lane [`FleetOptions::park_depth_m`] in front
//! of the letter's plane (letter y < 0) at the letter's bottom height, spots
//! [`FleetOptions::park_spacing_m`] apart in x. Its writing path keeps the paper's semantics: a
//! DARK move from its spot to its first piece, its pieces in the designer's stroke order (LIT),
//! DARK moves between them where they do not join, and a RETURN to its spot; an FLS with no piece
//! stays parked at its spot. For a piece set of n pieces, every assignment of pieces to the k FLSs
//! is enumerated while kⁿ ≤ 65 536 (a letter: at most 4⁸); a set with more (a text's dozens of
//! strokes) is split instead into contiguous runs of the designer's order, run j flown by the j-th
//! of the drawing FLSs spread over the spots from the left (Σₐ C(n−1, a−1) splits). Each is bounded below by its longest FLS's
//! own lit span (first LED on to last LED off of that FLS alone, from the sampled profile). That
//! bound is exact for an assignment whose FLSs never have to wait for each other.
//!
//! **When.** For each number of drawing FLSs, the best [`FleetOptions::candidates`] assignments by
//! that bound (4 after a contiguous split) are timed: for each order of the FLSs (k! ≤ 24; left to
//! right and right to left after a contiguous split), each FLS in turn takes, move by move, the
//! smallest wait before each move (a multiple of [`FleetOptions::delay_step_s`]: before its first
//! move at its parking spot, off the letter's plane, later dark at the end of its previous move)
//! that keeps the move clear of the FLSs already placed — centres at least
//! `min_separation + margin` apart, and never inside the downwash cylinder below another FLS
//! (radius and depth + margin) — and when it cannot even hold where it is, its previous move waits
//! longer. Then the FLS that lights first waits longer at its spot while that shortens the
//! illumination and keeps it clear. The plan kept is the one with the shortest illumination (first
//! LED on of any FLS to the last LED off), then the shortest flight; every FLS's trajectory is
//! padded at its spot to the same length, so all passes of all FLSs start together. The timing
//! gives what this describes at a fraction of its direct cost (docs/benchmarks.md): FLSs whose
//! paths never come within reach of each other (boxes of stretches of their paths) do not depend on
//! each other's order, so each FLS is placed once per sequence of the FLSs before it that it can
//! meet, directly or through others; a longer wait is scanned in full only once the point that
//! conflicted is clear at its new tick; and each FLS's share of a piece set is planned once for
//! all the candidates it appears in.
//!
//! **Optimality gap.** The result is at least the smallest lower bound over all assignments of all
//! piece sets; [`FleetPlan::lower_bound_s`] reports it, so the gap of each plan is known. The
//! search is exact over assignments for the bound (over contiguous splits for a text); waits placed
//! one FLS at a time, only the best-bounded assignments timed and cuts only in halves are where a
//! better plan could be missed.
//!
//! [`check_separation`] checks any set of trajectories on one clock and names the FLSs, the time
//! and the distance of the first violation.

use nalgebra::{Point3, Vector3};

use crate::letters::Shape;
use crate::path::{Curve, Segment, WritingPath};
use crate::plan::{fill_velocities, plan_path, PathOptions};
use crate::{PlanError, PlannerSettings};
use fls_core::{Fragment, SegmentState, Trajectory};

mod search;
mod separation;
mod timing;

use search::{bound_candidates, candidate_trajectories, Candidate, PlannedShares};
pub use separation::{check_separation, SeparationRules};
use timing::{time_assignment, Timed};

/// Two points closer than this are the same (as the writing path's rule).
const SAME_POINT_M: f64 = 1e-9;

/// How a letter is shared among several FLSs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetOptions {
    /// FLSs per letter, 1–4.
    pub drones: usize,
    /// Closest two FLSs may come, centre to centre, m. Default 0.25 (the 153 g FLS).
    pub min_separation_m: f64,
    /// Radius of the downwash cylinder below each FLS, m. Default 0.15 (see docs/notes/multi-fls.md).
    pub downwash_radius_m: f64,
    /// Depth of the downwash cylinder below each FLS, m. Default 0.5.
    pub downwash_depth_m: f64,
    /// Planned on top of the separation and the cylinder, for the tracking error, m. Default 0.05.
    pub margin_m: f64,
    /// Distance of the parking lane in front of the letter's plane, m. Default 0.6.
    pub park_depth_m: f64,
    /// Spacing of parking spots along the lane, m. Default 0.45.
    pub park_spacing_m: f64,
    /// Most pieces a letter is cut into. Default 8.
    pub max_pieces: usize,
    /// Half the flight volume's width (|x| of every parking spot), m. Default 1.5.
    pub volume_half_width_m: f64,
    /// The flight volume's depth in front of the letter (the parking lane must fit), m. Default 1.5.
    pub volume_depth_m: f64,
    /// Granularity of start delays, s. Default 0.2.
    pub delay_step_s: f64,
    /// Assignments timed in full (the best by lower bound). Default 40.
    pub candidates: usize,
    /// Acceleration used when the letter's settings ask for constant speed (0), m/s²: an FLS's
    /// pieces and moves start and stop, which a constant-speed profile would ask it to do
    /// instantly. Default 0.1 (the paper's other letters).
    pub ramp_accel_mps2: f64,
}

impl FleetOptions {
    /// The defaults for `drones` FLSs under these separation rules.
    pub fn with_rules(drones: usize, rules: &SeparationRules) -> Self {
        FleetOptions {
            drones,
            min_separation_m: rules.min_separation_m,
            downwash_radius_m: rules.downwash_radius_m,
            downwash_depth_m: rules.downwash_depth_m,
            ..FleetOptions::default()
        }
    }
}

impl Default for FleetOptions {
    fn default() -> Self {
        FleetOptions {
            drones: 1,
            min_separation_m: 0.25,
            downwash_radius_m: 0.15,
            downwash_depth_m: 0.5,
            margin_m: 0.05,
            park_depth_m: 0.6,
            park_spacing_m: 0.45,
            max_pieces: 8,
            volume_half_width_m: 1.5,
            volume_depth_m: 1.5,
            delay_step_s: 0.2,
            candidates: 40,
            ramp_accel_mps2: 0.1,
        }
    }
}

fn fleet_err(setting: &'static str, value: impl std::fmt::Display, problem: impl Into<String>) -> PlanError {
    PlanError::Fleet { setting, value: value.to_string(), problem: problem.into() }
}

impl FleetOptions {
    /// Checks every field; the error names the setting (as on the command line) and its value.
    pub fn validate(&self) -> Result<(), PlanError> {
        if !(1..=4).contains(&self.drones) {
            return Err(fleet_err(
                "--fls",
                self.drones,
                "must be 1 to 4 (the split search is exact up to 4 FLSs)",
            ));
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        for (setting, v) in [
            ("--min-separation", self.min_separation_m),
            ("--downwash-radius", self.downwash_radius_m),
            ("--downwash-depth", self.downwash_depth_m),
            ("park_depth_m", self.park_depth_m),
            ("park_spacing_m", self.park_spacing_m),
            ("volume_half_width_m", self.volume_half_width_m),
            ("volume_depth_m", self.volume_depth_m),
            ("delay_step_s", self.delay_step_s),
            ("ramp_accel_mps2", self.ramp_accel_mps2),
        ] {
            if !positive(v) {
                return Err(fleet_err(setting, v, "must be a positive number"));
            }
        }
        if !(self.margin_m.is_finite() && self.margin_m >= 0.0) {
            return Err(fleet_err("margin_m", self.margin_m, "must be ≥ 0"));
        }
        if !(2..=8).contains(&self.max_pieces) || self.candidates == 0 {
            return Err(fleet_err(
                "max_pieces",
                self.max_pieces,
                "must be 2 to 8, with at least one candidate",
            ));
        }
        Ok(())
    }

    /// The separation planned for: the minimum plus the margin.
    fn planned_separation_m(&self) -> f64 {
        self.min_separation_m + self.margin_m
    }
}

/// One piece of a letter's lit strokes.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// The stroke it comes from (0-based, designer order).
    pub stroke: usize,
    /// Which part of that stroke (0-based) of how many.
    pub part: usize,
    /// Parts the stroke was cut into.
    pub parts: usize,
    /// Control points, letter frame (centred like the trajectory), m.
    pub points: Vec<Point3<f64>>,
}

impl Piece {
    fn start(&self) -> Point3<f64> {
        self.points[0]
    }

    fn end(&self) -> Point3<f64> {
        self.points[self.points.len() - 1]
    }

    /// Its LIT segment, numbered `stroke` in the path it belongs to.
    fn segment(&self, stroke: usize) -> Result<Segment, PlanError> {
        Ok(Segment {
            state: SegmentState::Lit,
            control_points: self.points.clone(),
            stroke: Some(stroke),
            curve: Curve::through(&self.points, stroke)?,
        })
    }

    fn length_m(&self) -> f64 {
        self.points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }
}

/// One FLS's share of the letter.
#[derive(Debug, Clone, PartialEq)]
pub struct DronePlan {
    /// 1-based.
    pub index: usize,
    /// Its parking spot (the hover point above its takeoff spot; letter frame, z = 0), m.
    pub spot: Point3<f64>,
    /// The pieces it draws (indices into [`FleetPlan::pieces`]), in flight order.
    pub pieces: Vec<usize>,
    /// How long it waits at its spot before its first move, s.
    pub start_delay_s: f64,
    /// How long it waits in all (at its spot and between moves), s.
    pub wait_s: f64,
    /// Its trajectory: DARK from its spot (after the wait), LIT pieces, DARK between, RETURN to
    /// its spot (padded there so every FLS's trajectory has the same length).
    pub trajectory: Trajectory,
}

/// The closest approach in a timed plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestApproach {
    /// The smallest centre-to-centre distance, m.
    pub distance_m: f64,
    /// When, s after the plan's start.
    pub t_s: f64,
    /// The two FLSs (1-based).
    pub drones: (usize, usize),
}

impl ClosestApproach {
    /// In words, with the rules it was checked against: `closest 0.383 m (FLS 1 and 3 at 4.20 s of
    /// a pass); rules: 0.25 m, downwash 0.15 × 0.5 m`.
    pub fn describe(&self, rules: &SeparationRules) -> String {
        format!(
            "closest {:.3} m (FLS {} and {} at {:.2} s of a pass); rules: {} m, downwash {} × {} m",
            self.distance_m,
            self.drones.0,
            self.drones.1,
            self.t_s,
            rules.min_separation_m,
            rules.downwash_radius_m,
            rules.downwash_depth_m
        )
    }
}

/// A letter shared among several FLSs.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetPlan {
    /// The letter.
    pub letter: String,
    /// The pieces its lit strokes were cut into.
    pub pieces: Vec<Piece>,
    /// One plan per FLS.
    pub drones: Vec<DronePlan>,
    /// First LED on (any FLS) to last LED off (any FLS) in one pass, s.
    pub illumination_s: f64,
    /// The smallest lower bound over every assignment searched, s: no split of these pieces can
    /// illuminate faster (with these cuts and profiles).
    pub lower_bound_s: f64,
    /// The closest two FLSs come in the planned setpoints.
    pub closest: ClosestApproach,
    /// Assignments bounded, over all piece sets.
    pub assignments: usize,
    /// Assignments timed in full.
    pub timed: usize,
}

/// The lit strokes of `shape` as pieces in the trajectory's frame (centred in x).
fn strokes_of(shape: &Shape, settings: &PlannerSettings) -> Vec<Piece> {
    let off = Vector3::new(shape.x_offset_m(settings.width_m), 0.0, 0.0);
    shape
        .scaled_strokes(settings.width_m, settings.height_m)
        .into_iter()
        .enumerate()
        .map(|(i, s)| Piece { stroke: i, part: 0, parts: 1, points: s.iter().map(|p| p + off).collect() })
        .collect()
}

/// Cuts `piece` in two at the middle of its length: a line at its midpoint; a curve (≥ 3 control
/// points) into two halves of 7 points each taken on the curve the planner draws through it, so
/// each half, interpolated again, follows the same curve (and can be cut again). `None` when the
/// curve cannot be computed.
fn cut(piece: &Piece) -> Option<(Piece, Piece)> {
    let pts = &piece.points;
    let (a, b) = if pts.len() == 2 {
        let mid = Point3::from((pts[0].coords + pts[1].coords) / 2.0);
        (vec![pts[0], mid], vec![mid, pts[1]])
    } else {
        let curve = Curve::through(pts, piece.stroke).ok()?;
        let length = curve.length();
        let at = |i: usize| curve.point_at_length(length * i as f64 / 12.0);
        let mut a: Vec<Point3<f64>> = (0..=6).map(at).collect();
        let mut b: Vec<Point3<f64>> = (6..=12).map(at).collect();
        // The ends stay exactly where the stroke's are.
        a[0] = pts[0];
        b[6] = pts[pts.len() - 1];
        (a, b)
    };
    let half = |points, part| Piece { stroke: piece.stroke, part, parts: piece.parts * 2, points };
    Some((half(a, piece.part * 2), half(b, piece.part * 2 + 1)))
}

/// The piece sets searched: the strokes, then one more cut of the longest cuttable piece at a time.
fn piece_sets(strokes: Vec<Piece>, max_pieces: usize) -> Vec<Vec<Piece>> {
    let mut sets = vec![strokes];
    loop {
        let last = &sets[sets.len() - 1];
        if last.len() >= max_pieces {
            break;
        }
        let longest = last
            .iter()
            .enumerate()
            .filter(|(_, p)| cut(p).is_some())
            .max_by(|a, b| a.1.length_m().total_cmp(&b.1.length_m()));
        let Some((i, _)) = longest else { break };
        let Some((a, b)) = cut(&last[i]) else { break };
        let mut next = last.clone();
        next.splice(i..=i, [a, b]);
        sets.push(next);
    }
    sets
}

fn line(state: SegmentState, from: Point3<f64>, to: Point3<f64>) -> Segment {
    Segment { state, control_points: vec![from, to], stroke: None, curve: Curve::Line { from, to } }
}

/// One FLS's writing path: spot → pieces in order → spot.
fn drone_path(spot: Point3<f64>, pieces: &[&Piece]) -> Result<WritingPath, PlanError> {
    let mut segments = Vec::new();
    let mut at = spot;
    for (k, p) in pieces.iter().enumerate() {
        if (p.start() - at).norm() >= SAME_POINT_M {
            segments.push(line(SegmentState::Dark, at, p.start()));
        }
        segments.push(p.segment(k)?);
        at = p.end();
    }
    segments.push(line(SegmentState::Return, at, spot));
    Ok(WritingPath { segments })
}

/// The trajectory of an FLS that draws nothing: one RETURN setpoint at its spot — it stays there,
/// dark, and the plan pads it to the others' length — timed and planned like `template`.
fn parked(template: &Trajectory, spot: Point3<f64>) -> Trajectory {
    let mut t = Trajectory {
        start_position: spot,
        fragments: vec![Fragment::new(SegmentState::Return, vec![spot], Vec::new())],
        ..template.clone()
    };
    let tau = t.tau_s();
    fill_velocities(&mut t.fragments, tau);
    if template.has_accelerations() {
        t.derive_accelerations();
    }
    t
}

/// Setpoints of one segment planned alone (the first sample dropped, as in a trajectory).
fn segment_ticks(segment: Segment, settings: &PlannerSettings, options: &PathOptions) -> usize {
    let plan = plan_path("piece", WritingPath { segments: vec![segment] }, 0.0, settings, options);
    plan.trajectory.setpoint_count()
}

/// Per-FLS parking spots, centred on the letter: x = (i − (k−1)/2)·spacing, y = −depth, z = 0.
fn spots(opts: &FleetOptions) -> Result<Vec<Point3<f64>>, PlanError> {
    let k = opts.drones;
    let spacing = opts.park_spacing_m.max(opts.planned_separation_m() + 0.05);
    let depth = opts.park_depth_m.max(opts.planned_separation_m() + 0.1);
    let half = spacing * (k as f64 - 1.0) / 2.0;
    if half > opts.volume_half_width_m || depth > opts.volume_depth_m {
        return Err(fleet_err(
            "--min-separation",
            opts.min_separation_m,
            format!(
                "{k} parking spots {spacing:.2} m apart, {depth:.2} m in front of the letter, do not fit the flight \
                 volume (±{:.2} m wide, {:.2} m deep)",
                opts.volume_half_width_m, opts.volume_depth_m
            ),
        ));
    }
    Ok((0..k).map(|i| Point3::new(i as f64 * spacing - half, -depth, 0.0)).collect())
}

/// `t` with `waits[m]` hold setpoints before fragment m (in a non-lit fragment: the previous one,
/// or a DARK one of their own before a lit fragment that follows a lit one), padded at its end to
/// `length` setpoints; velocities (and accelerations, when `t` has them) recomputed.
fn with_waits(t: &Trajectory, waits: &[usize], length: usize) -> Trajectory {
    let mut fragments: Vec<Fragment> = Vec::new();
    let mut here = t.start_position;
    for (m, f) in t.fragments.iter().enumerate() {
        let w = waits.get(m).copied().unwrap_or(0);
        let holds = vec![here; w];
        if w > 0 {
            if f.state != SegmentState::Lit {
                let mut g = Fragment::new(f.state, holds, Vec::new());
                g.positions.extend_from_slice(&f.positions);
                fragments.push(g);
                here = f.positions.last().copied().unwrap_or(here);
                continue;
            }
            match fragments.last_mut() {
                Some(prev) if prev.state != SegmentState::Lit => prev.positions.extend(holds),
                _ => fragments.push(Fragment::new(SegmentState::Dark, holds, Vec::new())),
            }
        }
        fragments.push(Fragment::new(f.state, f.positions.clone(), Vec::new()));
        here = f.positions.last().copied().unwrap_or(here);
    }
    let have: usize = fragments.iter().map(|f| f.positions.len()).sum();
    if let Some(last) = fragments.last_mut() {
        last.positions.extend(std::iter::repeat_n(here, length.saturating_sub(have)));
    }
    let mut out = Trajectory { fragments, ..t.clone() };
    fill_velocities(&mut out.fragments, t.tau_s());
    if t.has_accelerations() {
        out.derive_accelerations();
    }
    out
}

/// Shares `shape` among `opts.drones` FLSs (see the module docs). Each FLS's trajectory is planned
/// with `settings` and `options` (the return stays straight: it ends at the FLS's spot).
pub fn plan_fleet(
    shape: &Shape,
    settings: &PlannerSettings,
    options: &PathOptions,
    opts: &FleetOptions,
) -> Result<FleetPlan, PlanError> {
    settings.validate()?;
    opts.validate()?;
    let ramped = PlannerSettings {
        accel_mps2: if settings.accel_mps2 > 0.0 { settings.accel_mps2 } else { opts.ramp_accel_mps2 },
        ..*settings
    };
    ramped.validate()?;
    let settings = &ramped;
    // The whole shape's path bounds what its FLSs fly together: refused before any piece is sampled.
    let whole = WritingPath::from_named_strokes(
        &shape.scaled_strokes(settings.width_m, settings.height_m),
        &shape.name,
    )?;
    crate::plan::check_path_length(&whole, settings, &shape.name)?;
    let k = opts.drones;
    let spots = spots(opts)?;
    let sets = piece_sets(strokes_of(shape, settings), opts.max_pieces);
    let most = sets.last().map_or(0, Vec::len);
    if k > most {
        return Err(fleet_err(
            "--fls",
            k,
            format!("{} can be cut into at most {most} lit pieces here, fewer than {k} FLSs", shape.name),
        ));
    }
    let path_options = PathOptions { smooth_return: false, ..*options };
    let (mut candidates, assignments) = bound_candidates(&sets, k, settings, &path_options)?;
    // Best bound first; within a second of bound, fewer cuts first (each cut adds a stop and a
    // start), so the timed candidates are not all fine cuts of the same few ideas.
    let per_second = (1.0 / settings.tau_s()).round().max(1.0) as usize;
    // (A key borrowing each owner list: `sort_by_key` would clone it for every comparison.)
    fn key(c: &Candidate, per_second: usize) -> (usize, usize, usize, usize, &[usize]) {
        (c.bound_ticks / per_second, c.set, c.bound_ticks, c.total_ticks, &c.owner)
    }
    candidates.sort_by(|a, b| key(a, per_second).cmp(&key(b, per_second)));
    let tau = settings.tau_s();
    let lower_bound_ticks = candidates.first().map_or(0, |c| c.bound_ticks);
    let mut best: Option<(Timed, Vec<Trajectory>, &Candidate)> = None;
    let mut timed = 0;
    // The best by bound of each number of FLSs that draw: a bound cannot see the waits that make a
    // third FLS slow, so the best two-FLS splits are timed too, not crowded out by three-FLS ones.
    let active = |c: &Candidate| {
        let mut owners = c.owner.clone();
        owners.sort_unstable();
        owners.dedup();
        owners.len()
    };
    // A contiguous split's bound is close to its timing (its FLSs work on different stretches and
    // rarely wait), so fewer are timed: each timing of a text's long trajectories costs far more.
    let contiguous = sets.iter().any(|s| !search::exhaustive(s.len(), k));
    let per_count = if contiguous { opts.candidates.min(search::CONTIGUOUS_TIMED) } else { opts.candidates };
    let to_time: Vec<&Candidate> =
        (1..=k).flat_map(|a| candidates.iter().filter(move |c| active(c) == a).take(per_count)).collect();
    let mut planned = PlannedShares::new();
    for cand in to_time {
        let Some(trajs) = candidate_trajectories(
            shape,
            &sets[cand.set],
            cand,
            &spots,
            settings,
            &path_options,
            &mut planned,
        )?
        else {
            continue;
        };
        timed += 1;
        let Some(t) = time_assignment(&trajs, opts, tau, contiguous) else { continue };
        if best
            .as_ref()
            .is_none_or(|(b, _, _)| (t.window_ticks, t.length_ticks) < (b.window_ticks, b.length_ticks))
        {
            best = Some((t, trajs, cand));
        }
    }
    let Some((t, trajs, cand)) = best else {
        return Err(fleet_err(
            "--min-separation",
            opts.min_separation_m,
            format!("no timing of the {} best splits keeps the FLSs this far apart and out of each other's downwash", timed),
        ));
    };
    let drones = drone_plans(&shape.name, &trajs, &t, cand, &spots, tau);
    let all: Vec<Trajectory> = drones.iter().map(|d| d.trajectory.clone()).collect();
    let closest = check_separation(&all, &SeparationRules::from(opts))?;
    Ok(FleetPlan {
        letter: shape.name.clone(),
        pieces: sets[cand.set].clone(),
        drones,
        illumination_s: t.window_ticks as f64 * tau,
        lower_bound_s: lower_bound_ticks as f64 * tau,
        closest,
        assignments,
        timed,
    })
}

/// Each FLS's plan of the timed assignment `t` of `cand`: its trajectory with its waits, its
/// spot, its pieces, its start delay and total wait.
fn drone_plans(
    letter: &str,
    trajs: &[Trajectory],
    t: &Timed,
    cand: &Candidate,
    spots: &[Point3<f64>],
    tau: f64,
) -> Vec<DronePlan> {
    trajs
        .iter()
        .enumerate()
        .map(|(d, tr)| {
            let mut trajectory = with_waits(tr, &t.waits[d], t.length_ticks - 1);
            trajectory.meta.letter = Some(letter.to_string());
            DronePlan {
                index: d + 1,
                spot: spots[d],
                pieces: cand.owner.iter().enumerate().filter(|(_, o)| **o == d).map(|(i, _)| i).collect(),
                start_delay_s: t.waits[d].first().copied().unwrap_or(0) as f64 * tau,
                wait_s: t.waits[d].iter().sum::<usize>() as f64 * tau,
                trajectory,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_carry_the_separation_rules_both_ways() {
        let rules = SeparationRules { min_separation_m: 0.4, downwash_radius_m: 0.2, downwash_depth_m: 0.7 };
        let o = FleetOptions::with_rules(3, &rules);
        assert_eq!((o.drones, o.margin_m), (3, FleetOptions::default().margin_m));
        assert_eq!(SeparationRules::from(&o), rules);
    }
    use crate::letters;

    fn plan(letter: char, k: usize) -> FleetPlan {
        let shape = letters::builtin(letter).unwrap();
        let opts = FleetOptions { drones: k, ..Default::default() };
        plan_fleet(&shape, &PlannerSettings::default(), &PathOptions::default(), &opts).unwrap()
    }

    #[test]
    fn every_piece_is_drawn_by_exactly_one_fls_and_the_plan_keeps_its_rules() {
        for (letter, k) in [('E', 2), ('E', 3), ('N', 3), ('O', 2), ('S', 2), ('H', 4)] {
            let p = plan(letter, k);
            let mut owners = vec![0; p.pieces.len()];
            for d in &p.drones {
                for &i in &d.pieces {
                    owners[i] += 1;
                }
            }
            assert!(owners.iter().all(|&o| o == 1), "{letter} k={k}: {owners:?}");
            let all: Vec<Trajectory> = p.drones.iter().map(|d| d.trajectory.clone()).collect();
            let rules = SeparationRules::from(&FleetOptions::default());
            let closest = check_separation(&all, &rules).unwrap();
            assert!(closest.distance_m >= 0.25 + 0.05 - 1e-9, "{letter} k={k}: {closest:?}");
            let n = all[0].setpoint_count();
            assert!(all.iter().all(|t| t.setpoint_count() == n), "{letter}: one length for all");
            assert!(
                p.illumination_s >= p.lower_bound_s - 1e-9,
                "{letter}: {} < {}",
                p.illumination_s,
                p.lower_bound_s
            );
            for d in &p.drones {
                let t = &d.trajectory;
                assert_eq!(
                    d.pieces.is_empty(),
                    !t.fragments.iter().any(|f| f.state.is_lit()),
                    "{letter} k={k}"
                );
                assert_eq!(t.start_position, d.spot);
                assert_eq!(t.fragments.last().map(|f| f.state), Some(SegmentState::Return));
                assert!((t.fragments.last().unwrap().positions.last().unwrap() - d.spot).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn more_flss_illuminate_a_letter_faster() {
        let single = plan_fleet(
            &letters::builtin('E').unwrap(),
            &PlannerSettings::default(),
            &PathOptions::default(),
            &FleetOptions { drones: 1, ..Default::default() },
        )
        .unwrap();
        let three = plan('E', 3);
        assert!(
            three.illumination_s < 0.75 * single.illumination_s,
            "{} vs {}",
            three.illumination_s,
            single.illumination_s
        );
    }

    #[test]
    fn a_third_fls_that_could_only_wait_stays_parked() {
        // E with three FLSs: two draw, one stays at its spot, and the letter takes no longer than
        // with two (the bound cannot see the waits a third would need, so fewer are timed too).
        let (two, three) = (plan('E', 2), plan('E', 3));
        assert!(
            three.illumination_s <= two.illumination_s + 1e-9,
            "{} vs {}",
            three.illumination_s,
            two.illumination_s
        );
        assert_eq!(three.drones.iter().filter(|d| d.pieces.is_empty()).count(), 1);
    }

    #[test]
    fn impossible_requests_name_their_setting() {
        let shape = letters::builtin('I').unwrap();
        let s = PlannerSettings::default();
        let err = |opts| plan_fleet(&shape, &s, &PathOptions::default(), &opts).unwrap_err().to_string();
        assert!(err(FleetOptions { drones: 5, ..Default::default() }).contains("--fls = 5"));
        let e = err(FleetOptions { drones: 4, min_separation_m: 1.4, ..Default::default() });
        assert!(e.contains("--min-separation = 1.4"), "{e}");
        let e = err(FleetOptions { drones: 2, downwash_depth_m: f64::NAN, ..Default::default() });
        assert!(e.contains("--downwash-depth"), "{e}");
    }

    #[test]
    fn a_violation_names_both_flss_the_time_and_the_distance() {
        let p = plan('E', 2);
        let mut a = p.drones[0].trajectory.clone();
        let b = p.drones[1].trajectory.clone();
        // Move FLS 1 onto FLS 2's spot from the 10th setpoint on.
        let spot = p.drones[1].spot + Vector3::new(0.1, 0.0, 0.0);
        let mut k = 0;
        for f in &mut a.fragments {
            for q in &mut f.positions {
                k += 1;
                if k >= 10 {
                    *q = spot;
                }
            }
        }
        let e = check_separation(&[a, b], &SeparationRules::from(&FleetOptions::default()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("FLS 1 and FLS 2") && e.contains("t = 0.33 s") && e.contains("0.100 m"), "{e}");
    }

    #[test]
    fn cuts_keep_the_stroke() {
        let line = Piece {
            stroke: 0,
            part: 0,
            parts: 1,
            points: vec![Point3::origin(), Point3::new(0.4, 0.0, 0.0)],
        };
        let (a, b) = cut(&line).unwrap();
        assert_eq!(a.end(), b.start());
        assert!((a.length_m() + b.length_m() - 0.4).abs() < 1e-12);
        assert_eq!((a.parts, b.part), (2, 1));
        let arc: Vec<Point3<f64>> = (0..=4)
            .map(|i| Point3::new((i as f64 * 0.4).cos() * 0.2, 0.0, (i as f64 * 0.4).sin() * 0.2))
            .collect();
        let curve = Piece { stroke: 0, part: 0, parts: 1, points: arc.clone() };
        let (a, b) = cut(&curve).unwrap();
        assert_eq!((a.start(), b.end()), (arc[0], arc[4]));
        assert!((a.end() - b.start()).norm() < 1e-12);
        // Both halves lie on the circle the control points are on (the spline follows it closely).
        for p in a.points.iter().chain(&b.points) {
            assert!(((p.x * p.x + p.z * p.z).sqrt() - 0.2).abs() < 2e-3, "{p:?}");
        }
        assert!(cut(&a).is_some(), "a half can be cut again");
    }
}
