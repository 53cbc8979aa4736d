//! Timing one assignment: each FLS in turn takes the waits that keep it clear of those already
//! placed, over every order of the FLSs.
//!
//! Three things make it cheap without changing what it finds: an FLS's waits depend only on the
//! FLSs placed before it that it could ever come near (two FLSs whose paths stay apart — by the
//! bounding boxes of stretches of their timelines — never conflict, whatever they wait), so the
//! placement of one FLS after a given sequence of such neighbours is computed once for all the
//! orders that share it; a scan of conflicts skips, by one coordinate's difference, positions too
//! far apart to matter before it measures any distance; and a timeline grows move by move instead
//! of being rebuilt for every wait tried.

use std::collections::HashMap;

use nalgebra::Point3;

use super::separation::{conflict, timeline, SeparationRules};
use super::FleetOptions;
use fls_core::{SegmentState, Trajectory};

/// The rules with the planning margin, and how far apart two positions must be along one axis to
/// keep them whatever the other axes are.
struct Clearance<'a> {
    rules: &'a SeparationRules,
    margin: f64,
    /// |Δx| or |Δy| beyond this: both the distance and the horizontal distance are larger than any
    /// rule asks (the separation, the downwash cylinder's radius, each with the margin).
    reach_xy_m: f64,
    /// |Δz| beyond this: farther than the separation and below the downwash cylinder's depth.
    reach_z_m: f64,
}

impl<'a> Clearance<'a> {
    fn new(rules: &'a SeparationRules, margin: f64) -> Self {
        // The factor covers rounding: the computed distance of two points is their difference along
        // one axis up to a few ulps, so a difference this much larger decides the comparison the
        // same way [`conflict`] would.
        let slack = 1.0 + 1e-9;
        let separation = rules.min_separation_m + margin;
        let (radius, depth) = if rules.downwash_radius_m > 0.0 {
            (rules.downwash_radius_m + margin, rules.downwash_depth_m)
        } else {
            (0.0, 0.0)
        };
        Clearance {
            rules,
            margin,
            reach_xy_m: separation.max(radius) * slack,
            reach_z_m: separation.max(depth) * slack,
        }
    }

    /// Whether `a` and `b` break the rules (with the margin): [`conflict`], after the cheap test.
    fn conflict(&self, a: &Point3<f64>, b: &Point3<f64>) -> bool {
        if (a.x - b.x).abs() > self.reach_xy_m
            || (a.y - b.y).abs() > self.reach_xy_m
            || (a.z - b.z).abs() > self.reach_z_m
        {
            return false;
        }
        conflict(a, b, self.rules, self.margin).is_some()
    }

    /// Whether some position of `a` and some of `b` could break the rules: a box of one stretch of
    /// each within reach of the other on every axis. Non-finite positions count as near.
    fn near(&self, a: &[Bounds], b: &[Bounds]) -> bool {
        let gap = |lo_a: f64, hi_a: f64, lo_b: f64, hi_b: f64| (lo_b - hi_a).max(lo_a - hi_b).max(0.0);
        a.iter().any(|p| {
            b.iter().any(|q| {
                gap(p.lo.x, p.hi.x, q.lo.x, q.hi.x) <= self.reach_xy_m
                    && gap(p.lo.y, p.hi.y, q.lo.y, q.hi.y) <= self.reach_xy_m
                    && gap(p.lo.z, p.hi.z, q.lo.z, q.hi.z) <= self.reach_z_m
            })
        })
    }
}

/// The box of a stretch of positions.
struct Bounds {
    lo: Point3<f64>,
    hi: Point3<f64>,
}

/// Positions per box of [`stretches`].
const STRETCH: usize = 16;

/// Boxes of consecutive stretches of `points`; `None` when a position is not finite.
fn stretches(points: &[Point3<f64>]) -> Option<Vec<Bounds>> {
    if !points.iter().all(|p| p.iter().all(|v| v.is_finite())) {
        return None;
    }
    Some(
        points
            .chunks(STRETCH)
            .map(|c| Bounds {
                lo: c.iter().fold(c[0], |m, p| m.inf(p)),
                hi: c.iter().fold(c[0], |m, p| m.sup(p)),
            })
            .collect(),
    )
}

/// The group of each FLS: FLSs linked by a chain of [`neighbours`]. An FLS's waits depend on the
/// FLSs of its group placed before it and on nothing else.
fn groups(near: &[Vec<bool>]) -> Vec<usize> {
    let mut group: Vec<usize> = (0..near.len()).collect();
    // Few FLSs: relabel until every neighbour pair shares the smallest label of its group.
    loop {
        let mut changed = false;
        for i in 0..near.len() {
            for j in 0..near.len() {
                if near[i][j] && group[j] > group[i] {
                    group[j] = group[i];
                    changed = true;
                }
            }
        }
        if !changed {
            return group;
        }
    }
}

/// Which pairs of FLSs could ever conflict, whatever they wait (waits only hold positions of
/// their own paths): `near[i][j]`.
fn neighbours(trajs: &[Trajectory], clear: &Clearance) -> Vec<Vec<bool>> {
    let boxes: Vec<Option<Vec<Bounds>>> = trajs.iter().map(|t| stretches(&timeline(t))).collect();
    (0..trajs.len())
        .map(|i| {
            (0..trajs.len())
                .map(|j| match (&boxes[i], &boxes[j]) {
                    _ if i == j => false,
                    (Some(a), Some(b)) => clear.near(a, b),
                    _ => true,
                })
                .collect()
        })
        .collect()
}

/// The first tick from `from` on, before `horizon`, at which `a` (holding its end after it)
/// conflicts with any of `placed` (each holding its end), or `None`.
fn first_conflict(
    from: usize,
    a: &[Point3<f64>],
    placed: &[&[Point3<f64>]],
    horizon: usize,
    clear: &Clearance,
) -> Option<usize> {
    let at = |tl: &[Point3<f64>], t: usize| tl[t.min(tl.len() - 1)];
    (from..horizon).find(|&t| {
        let p = at(a, t);
        placed.iter().any(|tl| clear.conflict(&p, &at(tl, t)))
    })
}

/// All orders of `0..k`.
fn permutations(k: usize) -> Vec<Vec<usize>> {
    if k <= 1 {
        return vec![(0..k).collect()];
    }
    let mut out = Vec::new();
    for rest in permutations(k - 1) {
        for i in 0..=rest.len() {
            let mut p = rest.clone();
            p.insert(i, k - 1);
            out.push(p);
        }
    }
    out
}

/// A timed candidate: per FLS, the wait before each of its trajectory's fragments (ticks).
pub(super) struct Timed {
    pub(super) waits: Vec<Vec<usize>>,
    pub(super) window_ticks: usize,
    pub(super) length_ticks: usize,
}

/// One FLS's path as moves: its start, then each fragment's positions.
struct Moves<'a> {
    start: Point3<f64>,
    moves: Vec<&'a [Point3<f64>]>,
    lit: Vec<bool>,
}

impl<'a> Moves<'a> {
    fn of(t: &'a Trajectory) -> Self {
        Moves {
            start: t.start_position,
            moves: t.fragments.iter().map(|f| f.positions.as_slice()).collect(),
            lit: t.fragments.iter().map(|f| f.state == SegmentState::Lit).collect(),
        }
    }

    /// The timeline with `waits[m]` holds before move m: tick 0 the start, then one position per tick.
    fn timeline(&self, waits: &[usize]) -> Vec<Point3<f64>> {
        let mut out = vec![self.start];
        for (m, mv) in self.moves.iter().enumerate() {
            let here = out[out.len() - 1];
            out.extend(std::iter::repeat_n(here, waits.get(m).copied().unwrap_or(0)));
            out.extend_from_slice(mv);
        }
        out
    }

    /// First and last tick of a lit setpoint with these waits.
    fn lit_span(&self, waits: &[usize]) -> Option<(usize, usize)> {
        let mut t = 0;
        let (mut first, mut last) = (None, None);
        for (m, mv) in self.moves.iter().enumerate() {
            t += waits[m];
            if self.lit[m] && !mv.is_empty() {
                first.get_or_insert(t + 1);
                last = Some(t + mv.len());
            }
            t += mv.len();
        }
        Some((first?, last?))
    }
}

/// The waits (ticks, a multiple of `step` each) before each of `d`'s moves that keep it clear of
/// `placed` (timelines): move by move, the smallest wait whose move is clear; when the FLS cannot
/// even hold where it is, the previous move waits longer instead. `None` when nothing fits within
/// `limit` ticks of waiting, or when nothing can fit: the FLS conflicts while it holds its start
/// (a longer first wait holds it there longer), or its first move conflicts with an FLS that has
/// ended its path and rests there for good (a longer first wait only comes later).
///
/// A longer wait of a move is scanned in full only once the point of the move that conflicted
/// before is clear at its new tick (and the hold before the move still is): a wait at which that
/// point still conflicts would be rejected by the full scan too, so this finds the same waits.
fn place(
    d: &Moves,
    placed: &[&[Point3<f64>]],
    step: usize,
    limit: usize,
    clear: &Clearance,
) -> Option<Vec<usize>> {
    let n = d.moves.len();
    let mut waits = vec![0usize; n];
    let far = placed.iter().map(|t| t.len()).max().unwrap_or(0);
    let at = |tl: &[Point3<f64>], t: usize| tl[t.min(tl.len() - 1)];
    let hits = |p: &Point3<f64>, t: usize| placed.iter().any(|q| clear.conflict(p, &at(q, t)));
    let rests = |p: &Point3<f64>, t: usize| {
        placed.iter().any(|q| t + 1 >= q.len() && clear.conflict(p, &q[q.len() - 1]))
    };
    // The timeline up to the move being placed, and its length after each move placed so far: a
    // longer wait of move m changes nothing before it, so only move m's part is rebuilt.
    let mut tl = vec![d.start];
    let mut ends = vec![0usize; n];
    let mut m = 0;
    // Ticks before `clear_to` are known to be free of conflicts: the timeline before move m's wait
    // does not change while move m's wait grows.
    let mut clear_to = 0;
    while m < n {
        if waits.iter().sum::<usize>() > limit {
            return None;
        }
        let wait_start = if m == 0 { 1 } else { ends[m - 1] };
        tl.truncate(wait_start);
        let here = tl[wait_start - 1];
        tl.extend(std::iter::repeat_n(here, waits[m]));
        tl.extend_from_slice(d.moves[m]);
        ends[m] = tl.len();
        // Only up to the end of move m here; the last move also holds its end until all are done.
        let upto = if m + 1 == n { far.max(tl.len()) } else { tl.len() };
        let move_start = tl.len() - d.moves[m].len();
        let Some(t) = first_conflict(clear_to.min(wait_start), &tl, placed, upto, clear) else {
            clear_to = tl.len();
            m += 1;
            continue;
        };
        if t < move_start {
            if m == 0 {
                return None;
            }
            // It cannot even hold where move m − 1 left it: that move waits longer instead.
            waits[m] = 0;
            m -= 1;
            waits[m] += step;
            clear_to = 0;
            continue;
        }
        let point = at(&tl, t);
        if m == 0 && rests(&point, t) {
            return None;
        }
        // Longer waits of move m: the point that conflicted at `offset` ticks into the move must be
        // clear at its new tick, and the longer hold before the move clear, before a full scan.
        let offset = t - move_start;
        let others: usize = waits.iter().sum::<usize>() - waits[m];
        let mut wait = waits[m];
        let mut hold_to = move_start;
        loop {
            wait += step;
            if others + wait > limit {
                break;
            }
            let hold_ends = wait_start + wait;
            while hold_to < hold_ends && !hits(&here, hold_to) {
                hold_to += 1;
            }
            if hold_to < hold_ends {
                break;
            }
            let moved = hold_ends + offset;
            if !hits(&point, moved) {
                break;
            }
            if m == 0 && rests(&point, moved) {
                return None;
            }
        }
        waits[m] = wait;
        clear_to = clear_to.min(wait_start);
    }
    Some(waits)
}

/// Times one assignment: for each order of the FLSs (every order, or with `ends_only` left to
/// right and right to left, for a contiguous split whose FLSs mostly work apart), each in turn
/// takes the waits that keep it clear of those already placed ([`place`]); the order with the
/// shortest illumination wins (the first such order when several tie).
///
/// An FLS's waits depend only on the FLSs of its [`groups`] placed before it, in their order, so
/// each (FLS, sequence of its group before it) is placed once, against its [`neighbours`] among
/// them; a compaction depends only on the waits it starts from, so each is done once.
pub(super) fn time_assignment(
    trajs: &[Trajectory],
    opts: &FleetOptions,
    tau: f64,
    ends_only: bool,
) -> Option<Timed> {
    let rules = SeparationRules::from(opts);
    let clear = Clearance::new(&rules, opts.margin_m);
    let moves: Vec<Moves> = trajs.iter().map(Moves::of).collect();
    let near = neighbours(trajs, &clear);
    let group = groups(&near);
    let step = ((opts.delay_step_s / tau).round() as usize).max(1);
    let limit: usize = trajs.iter().map(|t| t.setpoint_count()).sum::<usize>() + 1;
    let orders = if ends_only {
        let forward: Vec<usize> = (0..trajs.len()).collect();
        vec![forward.iter().rev().copied().collect(), forward]
    } else {
        permutations(trajs.len())
    };
    // Each placement once: (FLS, its group placed before it) → index into `placements` (its
    // waits and its timeline with them), `None` when it cannot be placed.
    let mut placed_after: HashMap<(usize, Vec<usize>), Option<usize>> = HashMap::new();
    let mut placements: Vec<(Vec<usize>, Vec<Point3<f64>>)> = Vec::new();
    let mut compacted: HashMap<Vec<Vec<usize>>, Vec<Vec<usize>>> = HashMap::new();
    let mut best: Option<Timed> = None;
    'orders: for order in orders {
        let mut slot = vec![0usize; trajs.len()];
        for (i, &d) in order.iter().enumerate() {
            let before: Vec<usize> = order[..i].iter().copied().filter(|&q| group[q] == group[d]).collect();
            let key = (d, before);
            let placement = match placed_after.get(&key) {
                Some(p) => *p,
                None => {
                    let others: Vec<&[Point3<f64>]> = key
                        .1
                        .iter()
                        .filter(|&&q| near[d][q])
                        .map(|&q| placements[slot[q]].1.as_slice())
                        .collect();
                    let p = place(&moves[d], &others, step, limit, &clear).map(|w| {
                        let tl = moves[d].timeline(&w);
                        placements.push((w, tl));
                        placements.len() - 1
                    });
                    placed_after.insert(key, p);
                    p
                }
            };
            let Some(p) = placement else { continue 'orders };
            slot[d] = p;
        }
        let placed: Vec<Vec<usize>> = slot.iter().map(|&p| placements[p].0.clone()).collect();
        let waits = compacted
            .entry(placed)
            .or_insert_with_key(|placed| {
                let mut waits = placed.clone();
                compact(&moves, &mut waits, step, &clear);
                waits
            })
            .clone();
        // A parked FLS (no lit move) does not count in the illumination.
        let spans: Vec<(usize, usize)> =
            moves.iter().zip(&waits).filter_map(|(m, w)| m.lit_span(w)).collect();
        if spans.is_empty() {
            return None;
        }
        let first = spans.iter().map(|s| s.0).min().unwrap_or(0);
        let last = spans.iter().map(|s| s.1).max().unwrap_or(0);
        let length = moves.iter().zip(&waits).map(|(m, w)| m.timeline(w).len()).max().unwrap_or(0);
        let timed = Timed { waits, window_ticks: last + 1 - first, length_ticks: length };
        if best
            .as_ref()
            .is_none_or(|b| (timed.window_ticks, timed.length_ticks) < (b.window_ticks, b.length_ticks))
        {
            best = Some(timed);
        }
    }
    best
}

/// Shortens the illumination window: the FLS that lights up first, unless it is also the one that
/// lights last, waits longer at its spot before it starts (in `step`s) while that keeps it clear of
/// every other FLS and does not make it the last; repeated until nothing moves.
fn compact(moves: &[Moves], waits: &mut [Vec<usize>], step: usize, clear: &Clearance) {
    let mut tls: Vec<Vec<Point3<f64>>> = moves.iter().zip(waits.iter()).map(|(m, w)| m.timeline(w)).collect();
    for _ in 0..64 {
        let spans: Vec<Option<(usize, usize)>> =
            moves.iter().zip(waits.iter()).map(|(m, w)| m.lit_span(w)).collect();
        let last = spans.iter().flatten().map(|s| s.1).max().unwrap_or(0);
        let Some((d, span)) =
            spans.iter().enumerate().filter_map(|(i, s)| s.map(|s| (i, s))).min_by_key(|(_, s)| s.0)
        else {
            return;
        };
        if span.1 + step > last || waits[d].is_empty() {
            return;
        }
        let mut trial = waits[d].clone();
        trial[0] += step;
        let tl = moves[d].timeline(&trial);
        let others: Vec<&[Point3<f64>]> =
            (0..moves.len()).filter(|&j| j != d).map(|j| tls[j].as_slice()).collect();
        let horizon = others.iter().map(|t| t.len()).max().unwrap_or(0).max(tl.len());
        // The FLSs keep clear of each other with the waits they have, and the longer wait changes
        // this one's timeline only after its old start (before it, it holds its spot either way).
        if first_conflict(waits[d][0] + 1, &tl, &others, horizon, clear).is_some() {
            return;
        }
        waits[d] = trial;
        tls[d] = tl;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fls_core::{Fragment, TrajectoryMeta};

    fn line(from: Point3<f64>, to: Point3<f64>, ticks: usize) -> Vec<Point3<f64>> {
        (1..=ticks).map(|i| from + (to - from) * (i as f64 / ticks as f64)).collect()
    }

    fn path(start: Point3<f64>, moves: Vec<Vec<Point3<f64>>>) -> Trajectory {
        Trajectory {
            fps: 30.0,
            reference_duration_s: 0.0,
            start_position: start,
            fragments: moves.into_iter().map(|m| Fragment::new(SegmentState::Dark, m, Vec::new())).collect(),
            meta: TrajectoryMeta::default(),
        }
    }

    fn rules() -> SeparationRules {
        SeparationRules { min_separation_m: 0.25, downwash_radius_m: 0.15, downwash_depth_m: 0.5 }
    }

    #[test]
    fn an_fls_waits_before_the_move_that_would_meet_another_not_at_its_start() {
        // Another FLS holds at the origin for 30 ticks, then leaves along x. This one flies to
        // 0.5 m from the origin (clear of it) and then through the origin: it waits there, before
        // its second move, until the other has gone; its first move needs no wait.
        let o = Point3::origin();
        let away = Point3::new(3.0, 0.0, 0.0);
        let mut other = vec![o; 30];
        other.extend(line(o, away, 20));
        let (start, near) = (Point3::new(0.0, 2.0, 0.0), Point3::new(0.0, 0.5, 0.0));
        let t = path(start, vec![line(start, near, 10), line(near, Point3::new(0.0, -1.0, 0.0), 30)]);
        let (rules, d) = (rules(), Moves::of(&t));
        let clear = Clearance::new(&rules, 0.05);
        let waits = place(&d, &[&other], 6, 1000, &clear).unwrap();
        assert_eq!(waits[0], 0, "{waits:?}");
        assert!(waits[1] > 0, "{waits:?}");
        let tl = d.timeline(&waits);
        assert_eq!(first_conflict(0, &tl, &[&other], tl.len().max(other.len()), &clear), None);
        // One step less and it would meet the other.
        let sooner = [waits[0], waits[1] - 6];
        let tl = d.timeline(&sooner);
        assert!(first_conflict(0, &tl, &[&other], tl.len().max(other.len()), &clear).is_some());
    }

    #[test]
    fn an_fls_met_at_its_start_or_by_a_resting_one_cannot_be_placed() {
        let rules = rules();
        let clear = Clearance::new(&rules, 0.05);
        let start = Point3::new(0.0, 2.0, 0.0);
        let t = path(start, vec![line(start, Point3::new(0.0, 1.0, 0.0), 10)]);
        let d = Moves::of(&t);
        // Another FLS is beside its start when it begins and only then leaves: no wait at the start
        // avoids it (it holds its start while it waits).
        let beside = Point3::new(0.1, 2.0, 0.0);
        let mut leaving = vec![beside; 5];
        leaving.extend(line(beside, Point3::new(3.0, 2.0, 0.0), 20));
        assert_eq!(place(&d, &[&leaving], 6, 10_000, &clear), None);
        // Another rests for good on its way: no later start gets past it.
        let resting = vec![Point3::new(0.0, 1.5, 0.0)];
        assert_eq!(place(&d, &[&resting], 6, 10_000, &clear), None);
    }

    #[test]
    fn positions_far_apart_on_one_axis_never_conflict_and_the_cheap_test_agrees() {
        let rules =
            SeparationRules { min_separation_m: 0.25, downwash_radius_m: 0.15, downwash_depth_m: 0.5 };
        let clear = Clearance::new(&rules, 0.05);
        let a = Point3::new(0.0, 0.0, 1.0);
        // Over a grid of offsets around every threshold, the cheap test never changes the answer.
        for i in -80..=80 {
            for j in -80..=80 {
                for k in [-0.7, -0.5, -0.3001, -0.3, -0.2999, 0.0, 0.2, 0.49, 0.5, 0.51, 0.7] {
                    let b = Point3::new(i as f64 * 0.005, j as f64 * 0.005, 1.0 + k);
                    assert_eq!(clear.conflict(&a, &b), conflict(&a, &b, &rules, 0.05).is_some(), "{b:?}");
                }
            }
        }
        assert!(!clear.conflict(&a, &Point3::new(0.31, 0.0, 1.0)));
        assert!(clear.conflict(&a, &Point3::new(0.0, 0.0, 0.6)), "in the downwash below");
    }
}
