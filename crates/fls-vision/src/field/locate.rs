//! Which blobs are which marker's LEDs, and one pose from all the markers found.
//!
//! **Identification.** Every blob's ray is levelled by the attitude prior (rotated by the camera's
//! roll and pitch, so the floor is parallel to the image plane; without a prior the camera is taken
//! as level, which for a few-centimetre marker changes its image by far less than a pixel at the
//! FLS's ≤ 10° tilts). On a levelled image the floor is seen through a similarity, so a group of
//! blobs is marker `m` when the best similarity taking `m`'s LEDs onto it (in the cyclic order the
//! image keeps: ascending `atan2` about the group's centre) leaves a small residual. Groups are
//! each blob with `k` of its nearest later neighbours (a marker's LEDs are closer to each other than
//! to other markers'); a group is a candidate when exactly one marker and relabelling fits it within
//! the gate and every other fits at least twice as badly. Candidates are then *assigned*: best
//! residual first, each blob and each marker at most once (a greedy matching on a few candidates,
//! where an optimal assignment solver would find the same and is not worth a dependency: a true
//! marker's residual is about 0.03 px, a false group's ≥ 1 px).
//!
//! **Pose.** All the identified markers' LEDs together: the attitude-aided solve (roll and pitch
//! from the prior, yaw and position from the image) refined in six degrees of freedom with the prior
//! as a Gaussian, or without a prior IPPE on the best marker refined by LM on all of them. A marker
//! that the joint pose reprojects worse than the localizer's gate is dropped and the pose solved
//! again, so one wrong group can not pull the others.

use super::{similarity_fit, MarkerMap, MAX_LEDS};
use nalgebra::Vector2;

/// A group of blobs identified as a marker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Identified {
    /// The marker's index in the map.
    pub marker: usize,
    /// For each of the marker's LEDs (map order), the blob's index.
    pub blobs: [usize; MAX_LEDS],
    /// The similarity residual, pixels RMS per LED (levelled image).
    pub residual_px: f64,
    /// The camera's height above the floor the similarity's scale implies, metres.
    pub height_m: f64,
}

/// Identification settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyParams {
    /// A group is a marker when its similarity residual is at most this, pixels RMS per LED.
    pub gate_px: f64,
    /// Each blob is grouped with this many of its nearest later neighbours beyond the marker's
    /// own other LEDs (room for stray spots among them).
    pub extra_neighbours: usize,
    /// Heights the similarity's scale may imply, metres.
    pub height_range_m: (f64, f64),
}

impl Default for IdentifyParams {
    fn default() -> Self {
        // 0.5 px: about 15× the blob detector's centroid error on the reference camera's LEDs and
        // half the 1 px a map's closest markers must differ by at its highest flight (the map
        // check); 2 extra neighbours: C(5, 3) = 10 groups a blob for four-LED markers.
        IdentifyParams { gate_px: 0.5, extra_neighbours: 2, height_range_m: (0.05, 20.0) }
    }
}

/// The map's layouts as [`identify`] uses them, and its reusable buffers (no allocation per frame
/// once they have grown).
#[derive(Debug, Clone)]
pub struct Identifier {
    models: Vec<Vec<Vector2<f64>>>,
    sizes: [bool; MAX_LEDS + 1],
    near: Vec<(f64, usize)>,
    near_idx: Vec<usize>,
    candidates: Vec<Identified>,
    used_blob: Vec<bool>,
    used_marker: Vec<bool>,
}

impl Identifier {
    /// For a map.
    pub fn new(map: &MarkerMap) -> Self {
        let mut sizes = [false; MAX_LEDS + 1];
        for m in map.markers() {
            sizes[m.points_m.len()] = true;
        }
        Identifier {
            models: map
                .markers()
                .iter()
                .map(|m| m.points_m.iter().map(|p| p.coords.xy()).collect())
                .collect(),
            sizes,
            near: Vec::new(),
            near_idx: Vec::new(),
            candidates: Vec::new(),
            used_blob: Vec::new(),
            used_marker: vec![false; map.markers().len()],
        }
    }
}

/// Identifies the map's markers among blobs given as levelled normalized image points (`None`
/// for a blob whose ray misses the floor). `focal_px` converts normalized residuals to pixels.
/// Writes the identified markers to `out`, best first, no blob or marker twice.
pub fn identify(
    id: &mut Identifier,
    levelled: &[Option<Vector2<f64>>],
    focal_px: f64,
    params: &IdentifyParams,
    out: &mut Vec<Identified>,
) {
    out.clear();
    let Identifier { models, sizes, near: scratch_near, near_idx, candidates, used_blob, used_marker } = id;
    candidates.clear();
    let n = levelled.len();
    for i in 0..n {
        let Some(qi) = levelled[i] else { continue };
        scratch_near.clear();
        scratch_near.extend((i + 1..n).filter_map(|j| levelled[j].map(|q| ((q - qi).norm_squared(), j))));
        let largest = (0..sizes.len()).rev().find(|&s| sizes[s]).unwrap_or(0);
        let k = (largest.saturating_sub(1) + params.extra_neighbours).min(scratch_near.len());
        if k > 0 && k < scratch_near.len() {
            scratch_near.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
        }
        scratch_near.truncate(k);
        near_idx.clear();
        near_idx.extend(scratch_near.iter().map(|&(_, j)| j));
        let near = &*near_idx;
        for size in (0..sizes.len()).filter(|&s| sizes[s] && s > 0) {
            for_each_combination(near.len(), size - 1, |combo| {
                let mut group = [0usize; MAX_LEDS];
                group[0] = i;
                for (g, &c) in group[1..size].iter_mut().zip(combo) {
                    *g = near[c];
                }
                if let Some(c) = fit_group(models, &group[..size], levelled, focal_px, params) {
                    candidates.push(c);
                }
            });
        }
    }
    candidates.sort_by(|a, b| a.residual_px.total_cmp(&b.residual_px));
    used_blob.clear();
    used_blob.resize(n, false);
    used_marker.fill(false);
    for c in candidates.iter() {
        let size = models[c.marker].len();
        if used_marker[c.marker] || c.blobs[..size].iter().any(|&b| used_blob[b]) {
            continue;
        }
        used_marker[c.marker] = true;
        for &b in &c.blobs[..size] {
            used_blob[b] = true;
        }
        out.push(*c);
    }
}

/// The marker (and relabelling) fitting a group of blobs, if exactly one fits within the gate
/// with a clear margin over every other.
fn fit_group(
    models: &[Vec<Vector2<f64>>],
    group: &[usize],
    levelled: &[Option<Vector2<f64>>],
    focal_px: f64,
    params: &IdentifyParams,
) -> Option<Identified> {
    let size = group.len();
    let mut pts = [Vector2::zeros(); MAX_LEDS];
    for (p, &g) in pts.iter_mut().zip(group) {
        *p = levelled[g]?;
    }
    let order = super::cyclic_order_n(&pts[..size]);
    let mut ordered = [Vector2::zeros(); MAX_LEDS];
    for (d, &o) in ordered.iter_mut().zip(&order[..size]) {
        *d = pts[o];
    }
    let ordered = &ordered[..size];
    // (residual px, marker, shift, height) of the best and the second best fit.
    let mut best: Option<(f64, usize, usize, f64)> = None;
    let mut second = f64::INFINITY;
    let mut shifted = [Vector2::zeros(); MAX_LEDS];
    for (m, model) in models.iter().enumerate().filter(|(_, model)| model.len() == size) {
        for k in 0..size {
            for (i, s) in shifted[..size].iter_mut().enumerate() {
                *s = model[(i + k) % size];
            }
            let Some((scale, rms)) = similarity_fit(&shifted[..size], ordered) else { continue };
            let px = rms * focal_px;
            let height = 1.0 / scale;
            if !(height >= params.height_range_m.0 && height <= params.height_range_m.1) {
                continue;
            }
            match best {
                Some(b) if b.0 <= px => second = second.min(px),
                _ => {
                    if let Some(b) = best {
                        second = second.min(b.0);
                    }
                    best = Some((px, m, k, height));
                }
            }
        }
    }
    let (px, marker, k, height_m) = best?;
    if !(px <= params.gate_px) || !(second >= (2.0 * px).max(params.gate_px)) {
        return None;
    }
    // image ordered[i] ↔ the model's LED (i + k) % size.
    let mut blobs = [usize::MAX; MAX_LEDS];
    for (i, &o) in order[..size].iter().enumerate() {
        blobs[(i + k) % size] = group[o];
    }
    Some(Identified { marker, blobs, residual_px: px, height_m })
}

/// Calls `f` with every `r`-element combination of `0..n` (ascending indices).
fn for_each_combination(n: usize, r: usize, mut f: impl FnMut(&[usize])) {
    if r > n {
        return;
    }
    let mut idx: Vec<usize> = (0..r).collect();
    loop {
        f(&idx);
        // The rightmost index that can still move right.
        let Some(i) = (0..r).rev().find(|&i| idx[i] < n - r + i) else { return };
        idx[i] += 1;
        for j in i + 1..r {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combinations_are_all_there_once() {
        let mut seen = Vec::new();
        for_each_combination(5, 3, |c| seen.push(c.to_vec()));
        assert_eq!(seen.len(), 10);
        assert_eq!(seen[0], vec![0, 1, 2]);
        assert_eq!(seen[9], vec![2, 3, 4]);
        let mut none = 0;
        for_each_combination(2, 3, |_| none += 1);
        assert_eq!(none, 0);
        let mut empty = 0;
        for_each_combination(4, 0, |c| {
            assert!(c.is_empty());
            empty += 1;
        });
        assert_eq!(empty, 1);
    }
}
