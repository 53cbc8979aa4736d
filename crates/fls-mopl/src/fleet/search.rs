//! The search over assignments of pieces to FLSs: every assignment with its lower bound on the
//! illumination time, and the trajectories of one candidate for the timing step.

use nalgebra::Point3;

use super::{drone_path, line, parked, segment_ticks, Piece, SAME_POINT_M};
use crate::letters::Shape;
use crate::plan::{plan_path, PathOptions};
use crate::{PlanError, PlannerSettings};
use fls_core::{SegmentState, Trajectory};

/// A lower-bounded assignment of pieces to FLSs.
#[derive(Debug, Clone)]
pub(super) struct Candidate {
    pub set: usize,
    pub owner: Vec<usize>,
    pub bound_ticks: usize,
    pub total_ticks: usize,
}

/// Every assignment of `n` pieces to `k` FLSs, with its bound. An FLS may get none: it stays
/// parked (dark, at its spot) when fewer FLSs draw the letter faster, e.g. a third FLS that could
/// only wait for the other two; the planner then answers "how many" by leaving it out.
fn bound_assignments(
    set: usize,
    pieces: &[Piece],
    k: usize,
    lit: &[usize],
    dark: &[Vec<usize>],
    out: &mut Vec<Candidate>,
) -> usize {
    let n = pieces.len();
    let total = k.pow(n as u32);
    let mut owner = vec![0usize; n];
    for code in 0..total {
        let mut c = code;
        for o in owner.iter_mut() {
            *o = c % k;
            c /= k;
        }
        out.push(candidate(set, owner.clone(), k, lit, dark));
    }
    total
}

/// The candidate of an assignment with its bound: each FLS's span is its pieces' lit ticks and the
/// dark moves between the pieces it draws one after the other; the bound is the longest span.
fn candidate(set: usize, owner: Vec<usize>, k: usize, lit: &[usize], dark: &[Vec<usize>]) -> Candidate {
    let mut span = vec![0usize; k];
    let mut last: Vec<Option<usize>> = vec![None; k];
    for (p, &d) in owner.iter().enumerate() {
        if let Some(q) = last[d] {
            span[d] += dark[q][p];
        }
        span[d] += lit[p];
        last[d] = Some(p);
    }
    Candidate {
        set,
        owner,
        bound_ticks: span.iter().copied().max().unwrap_or(0),
        total_ticks: span.iter().sum(),
    }
}

/// The most assignments enumerated for one piece set (4⁸, a letter cut into 8 pieces for 4 FLSs);
/// a set with more (a text's dozens of strokes) is searched over contiguous runs instead.
pub(super) const EXHAUSTIVE_MAX: usize = 65_536;

/// Candidates of each number of drawing FLSs timed in full after a contiguous search.
pub(super) const CONTIGUOUS_TIMED: usize = 4;

/// Whether `n` pieces among `k` FLSs are searched exhaustively (else over contiguous runs).
pub(super) fn exhaustive(n: usize, k: usize) -> bool {
    u32::try_from(n).ok().and_then(|n| k.checked_pow(n)).is_some_and(|total| total <= EXHAUSTIVE_MAX)
}

/// Every split of the `n` pieces, in the designer's order, into `a` ≤ `k` contiguous runs, run `j`
/// flown by the `j`-th of `a` FLSs spread over the `k` spots left to right (the others parked):
/// Σₐ C(n−1, a−1) candidates (9,139 for 40 pieces and 4 FLSs), each bounded like an assignment.
/// A text's strokes go glyph by glyph from left to right, so each FLS gets a stretch of the text
/// and its neighbours work elsewhere; an exhaustive search of kⁿ assignments does not scale past a
/// letter, and a split that interleaves FLSs along a line of text only adds dark moves between
/// them.
fn bound_contiguous(
    set: usize,
    pieces: &[Piece],
    k: usize,
    lit: &[usize],
    dark: &[Vec<usize>],
    out: &mut Vec<Candidate>,
) -> usize {
    let n = pieces.len();
    let mut count = 0;
    for active in 1..=k.min(n) {
        let fls_of =
            |j: usize| if active == 1 { k / 2 } else { (j * (k - 1) + (active - 1) / 2) / (active - 1) };
        // Cut positions c₁ < … < c_{a−1} in 1..n, as a combination walked in lexicographic order.
        let mut cuts: Vec<usize> = (1..active).collect();
        loop {
            let mut owner = vec![0usize; n];
            let mut start = 0;
            for (j, &end) in cuts.iter().chain(std::iter::once(&n)).enumerate() {
                owner[start..end].fill(fls_of(j));
                start = end;
            }
            out.push(candidate(set, owner, k, lit, dark));
            count += 1;
            // The next combination: the rightmost cut that can move right does, those after it follow.
            let m = cuts.len();
            let Some(i) = (0..m).rev().find(|&i| cuts[i] < n - (m - i)) else { break };
            cuts[i] += 1;
            for j in i + 1..m {
                cuts[j] = cuts[j - 1] + 1;
            }
        }
    }
    count
}

/// Every assignment of every piece set to `k` FLSs with its bound (each piece's lit ticks, and the
/// dark move between two pieces an FLS draws one after the other), and how many there were.
pub(super) fn bound_candidates(
    sets: &[Vec<Piece>],
    k: usize,
    settings: &PlannerSettings,
    path_options: &PathOptions,
) -> Result<(Vec<Candidate>, usize), PlanError> {
    let mut candidates = Vec::new();
    let mut assignments = 0;
    for (si, pieces) in sets.iter().enumerate() {
        let lit: Vec<usize> = pieces
            .iter()
            .enumerate()
            .map(|(i, p)| -> Result<usize, PlanError> {
                Ok(segment_ticks(p.segment(i)?, settings, path_options))
            })
            .collect::<Result<_, _>>()?;
        let exhaustive = exhaustive(pieces.len(), k);
        // The contiguous search needs only the moves from each piece to the next.
        let dark: Vec<Vec<usize>> = pieces
            .iter()
            .enumerate()
            .map(|(i, a)| {
                pieces
                    .iter()
                    .enumerate()
                    .map(|(j, b)| {
                        if !exhaustive && j != i + 1 || (b.start() - a.end()).norm() < SAME_POINT_M {
                            0
                        } else {
                            segment_ticks(
                                line(SegmentState::Dark, a.end(), b.start()),
                                settings,
                                path_options,
                            )
                        }
                    })
                    .collect()
            })
            .collect();
        assignments += if exhaustive {
            bound_assignments(si, pieces, k, &lit, &dark, &mut candidates)
        } else {
            bound_contiguous(si, pieces, k, &lit, &dark, &mut candidates)
        };
    }
    Ok((candidates, assignments))
}

/// Each FLS's trajectory of a candidate, planned once: (piece set, FLS, its pieces) → trajectory.
/// The same share of a letter recurs in many candidates (the other FLSs' shares differing).
pub(super) type PlannedShares = std::collections::HashMap<(usize, usize, Vec<usize>), Trajectory>;

/// The trajectories of candidate `cand` over `pieces`: each FLS flies its pieces from its spot, an
/// FLS without pieces stays parked there; `None` when no FLS draws. Each FLS's share is planned
/// once over all candidates (`planned`).
pub(super) fn candidate_trajectories(
    shape: &Shape,
    pieces: &[Piece],
    cand: &Candidate,
    spots: &[Point3<f64>],
    settings: &PlannerSettings,
    path_options: &PathOptions,
    planned: &mut PlannedShares,
) -> Result<Option<Vec<Trajectory>>, PlanError> {
    let mut trajs: Vec<Option<Trajectory>> = Vec::with_capacity(spots.len());
    for (d, spot) in spots.iter().enumerate() {
        let mine: Vec<usize> =
            cand.owner.iter().enumerate().filter(|(_, o)| **o == d).map(|(i, _)| i).collect();
        if mine.is_empty() {
            trajs.push(None);
            continue;
        }
        let key = (cand.set, d, mine);
        if let Some(t) = planned.get(&key) {
            trajs.push(Some(t.clone()));
            continue;
        }
        let share: Vec<&Piece> = key.2.iter().map(|&i| &pieces[i]).collect();
        let path = drone_path(*spot, &share)?;
        let t =
            plan_path(&format!("{} FLS {}", shape.name, d + 1), path, 0.0, settings, path_options).trajectory;
        planned.insert(key, t.clone());
        trajs.push(Some(t));
    }
    let Some(template) = trajs.iter().flatten().next().cloned() else { return Ok(None) };
    Ok(Some(
        trajs.into_iter().zip(spots).map(|(t, spot)| t.unwrap_or_else(|| parked(&template, *spot))).collect(),
    ))
}
