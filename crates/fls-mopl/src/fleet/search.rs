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
        let mut span = vec![0usize; k];
        let mut last: Vec<Option<usize>> = vec![None; k];
        for (p, &d) in owner.iter().enumerate() {
            if let Some(q) = last[d] {
                span[d] += dark[q][p];
            }
            span[d] += lit[p];
            last[d] = Some(p);
        }
        out.push(Candidate {
            set,
            owner: owner.clone(),
            bound_ticks: span.iter().copied().max().unwrap_or(0),
            total_ticks: span.iter().sum(),
        });
    }
    total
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
        let dark: Vec<Vec<usize>> = pieces
            .iter()
            .map(|a| {
                pieces
                    .iter()
                    .map(|b| {
                        if (b.start() - a.end()).norm() < SAME_POINT_M {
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
        assignments += bound_assignments(si, pieces, k, &lit, &dark, &mut candidates);
    }
    Ok((candidates, assignments))
}

/// The trajectories of candidate `cand` over `pieces`: each FLS flies its pieces from its spot, an
/// FLS without pieces stays parked there; `None` when no FLS draws.
pub(super) fn candidate_trajectories(
    shape: &Shape,
    pieces: &[Piece],
    cand: &Candidate,
    spots: &[Point3<f64>],
    settings: &PlannerSettings,
    path_options: &PathOptions,
) -> Result<Option<Vec<Trajectory>>, PlanError> {
    let mut trajs: Vec<Option<Trajectory>> = Vec::with_capacity(spots.len());
    for (d, spot) in spots.iter().enumerate() {
        let mine: Vec<&Piece> =
            pieces.iter().zip(&cand.owner).filter(|(_, o)| **o == d).map(|(p, _)| p).collect();
        if mine.is_empty() {
            trajs.push(None);
            continue;
        }
        let path = drone_path(*spot, &mine)?;
        trajs.push(Some(
            plan_path(&format!("{} FLS {}", shape.name, d + 1), path, 0.0, settings, path_options).trajectory,
        ));
    }
    let Some(template) = trajs.iter().flatten().next().cloned() else { return Ok(None) };
    Ok(Some(
        trajs.into_iter().zip(spots).map(|(t, spot)| t.unwrap_or_else(|| parked(&template, *spot))).collect(),
    ))
}
