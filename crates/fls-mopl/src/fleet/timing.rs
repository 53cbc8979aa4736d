//! Timing one assignment: each FLS in turn takes the waits that keep it clear of those already
//! placed, over every order of the FLSs.

use nalgebra::Point3;

use super::separation::{conflict, SeparationRules};
use super::FleetOptions;
use fls_core::{SegmentState, Trajectory};

/// The first tick at which drone `a` (shifted by `shift_a` ticks, holding its start before and its
/// end after) conflicts with any of `placed` (each with its shift), or `None`.
fn first_conflict(
    a: &[Point3<f64>],
    shift_a: usize,
    placed: &[(&[Point3<f64>], usize)],
    horizon: usize,
    rules: &SeparationRules,
    margin: f64,
) -> Option<usize> {
    first_conflict_from(0, a, shift_a, placed, horizon, rules, margin)
}

/// [`first_conflict`] from tick `from` on (the ticks before are known to be clear).
fn first_conflict_from(
    from: usize,
    a: &[Point3<f64>],
    shift_a: usize,
    placed: &[(&[Point3<f64>], usize)],
    horizon: usize,
    rules: &SeparationRules,
    margin: f64,
) -> Option<usize> {
    let at = |tl: &[Point3<f64>], shift: usize, t: usize| tl[t.saturating_sub(shift).min(tl.len() - 1)];
    (from..horizon).find(|&t| {
        let p = at(a, shift_a, t);
        placed.iter().any(|(tl, s)| conflict(&p, &at(tl, *s, t), rules, margin).is_some())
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
/// `placed`: move by move, the smallest wait whose move is clear; when the FLS cannot even hold
/// where it is, the previous move waits longer instead. `None` when nothing fits within `limit`
/// ticks of waiting.
fn place(
    d: &Moves,
    placed: &[(Vec<Point3<f64>>, usize)],
    step: usize,
    limit: usize,
    rules: &SeparationRules,
    margin: f64,
) -> Option<Vec<usize>> {
    let n = d.moves.len();
    let mut waits = vec![0usize; n];
    let others: Vec<(&[Point3<f64>], usize)> = placed.iter().map(|(t, s)| (t.as_slice(), *s)).collect();
    let far = placed.iter().map(|(t, s)| t.len() + s).max().unwrap_or(0);
    let mut m = 0;
    // Ticks before `clear` are known to be free of conflicts: the timeline before move m's wait
    // does not change while move m's wait grows.
    let mut clear = 0;
    while m < n {
        if waits.iter().sum::<usize>() > limit {
            return None;
        }
        let tl = d.timeline(&waits[..=m]);
        // Only up to the end of move m here; the last move also holds its end until all are done.
        let upto = if m + 1 == n { far.max(tl.len()) } else { tl.len() };
        let move_start = tl.len() - d.moves[m].len();
        let wait_start = move_start - waits[m];
        let Some(t) = first_conflict_from(clear.min(wait_start), &tl, 0, &others, upto, rules, margin) else {
            clear = tl.len();
            m += 1;
            continue;
        };
        if t >= move_start || m == 0 {
            waits[m] += step;
            clear = clear.min(wait_start);
        } else {
            // It cannot even hold where move m − 1 left it: that move waits longer instead.
            waits[m] = 0;
            m -= 1;
            waits[m] += step;
            clear = 0;
        }
    }
    Some(waits)
}

/// Times one assignment: for each order of the FLSs (every order, or with `ends_only` left to
/// right and right to left, for a contiguous split whose FLSs mostly work apart), each in turn
/// takes the waits that keep it clear of those already placed ([`place`]); the order with the
/// shortest illumination wins.
pub(super) fn time_assignment(
    trajs: &[Trajectory],
    opts: &FleetOptions,
    tau: f64,
    ends_only: bool,
) -> Option<Timed> {
    let rules = SeparationRules::from(opts);
    let moves: Vec<Moves> = trajs.iter().map(Moves::of).collect();
    let step = ((opts.delay_step_s / tau).round() as usize).max(1);
    let limit: usize = trajs.iter().map(|t| t.setpoint_count()).sum::<usize>() + 1;
    let mut best: Option<Timed> = None;
    let orders = if ends_only {
        let forward: Vec<usize> = (0..trajs.len()).collect();
        vec![forward.iter().rev().copied().collect(), forward]
    } else {
        permutations(trajs.len())
    };
    for order in orders {
        let mut waits: Vec<Vec<usize>> = moves.iter().map(|m| vec![0; m.moves.len()]).collect();
        let mut placed: Vec<(Vec<Point3<f64>>, usize)> = Vec::new();
        let mut ok = true;
        for &d in &order {
            let Some(w) = place(&moves[d], &placed, step, limit, &rules, opts.margin_m) else {
                ok = false;
                break;
            };
            placed.push((moves[d].timeline(&w), 0));
            waits[d] = w;
        }
        if !ok {
            continue;
        }
        compact(&moves, &mut waits, step, &rules, opts.margin_m);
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
fn compact(moves: &[Moves], waits: &mut [Vec<usize>], step: usize, rules: &SeparationRules, margin: f64) {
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
        let others: Vec<Vec<Point3<f64>>> =
            (0..moves.len()).filter(|&j| j != d).map(|j| moves[j].timeline(&waits[j])).collect();
        let refs: Vec<(&[Point3<f64>], usize)> = others.iter().map(|t| (t.as_slice(), 0)).collect();
        let horizon = others.iter().map(Vec::len).max().unwrap_or(0).max(tl.len());
        if first_conflict(&tl, 0, &refs, horizon, rules, margin).is_some() {
            return;
        }
        waits[d] = trial;
    }
}
