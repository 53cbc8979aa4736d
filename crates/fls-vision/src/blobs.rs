//! Bright-blob detection on 8-bit frames: threshold, 8-connected components in one pass over the
//! frame (run-length encoding with union–find), an area filter on the border polygon (the
//! original's `m00 > 3`), and intensity-weighted sub-pixel centroids with background subtraction.
//! The pass reads every other row and only the rows around bright ones in full (see `detect`).
//!
//! Work is bounded whatever the frame: a cap on runs, on components and on blobs, so a flooded or
//! noisy frame returns [`Detection::Flooded`] quickly instead of stalling the 120 Hz loop. After the
//! first frames all buffers have their final capacity and detection allocates nothing.

use crate::contours::outer_border_moments;
use crate::error::{Result, VisionError};
use crate::frame::GrayView;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};

/// Blob-detection settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlobParams {
    /// A pixel is bright when its value is strictly greater than this. Default 204, the
    /// original's `0.8 · 255` with THRESH_BINARY (paper §2, DESIGN §5).
    pub threshold: u8,
    /// Blobs whose border polygon has an area ≤ this (pixels²) are dropped. Default 3, the
    /// original's `m00 > 3`, which removes the sensor's tiny saturated hot spots (up to 4×2 px).
    pub min_polygon_area_px2: f64,
    /// Drop components touching the outermost `border_margin_px` rows/columns: a cut-off LED's
    /// centroid is biased. Default 1.
    pub border_margin_px: usize,
    /// Margin around a blob's bounding box for the centroid window, pixels. Default 3, about two
    /// PSF sigmas beyond the threshold contour of the reference camera's LEDs (σ 1.2–2 px).
    pub window_margin_px: usize,
    /// At most this many blobs are kept; more means the frame is rejected. Default 16.
    pub max_blobs: usize,
    /// At most this many runs of bright pixels per frame; more means the frame is flooded (a
    /// white, saturated or very noisy frame). Default 4096.
    pub max_runs: usize,
}

impl Default for BlobParams {
    fn default() -> Self {
        BlobParams {
            threshold: 204,
            min_polygon_area_px2: 3.0,
            border_margin_px: 1,
            window_margin_px: 3,
            max_blobs: 16,
            max_runs: 4096,
        }
    }
}

impl BlobParams {
    /// Checks the bounds of every field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, value: String, reason: &str| {
            Err(VisionError::InvalidSetting { field, value, reason: reason.into() })
        };
        if !(self.min_polygon_area_px2 >= 0.0) {
            return bad("min_polygon_area_px2", self.min_polygon_area_px2.to_string(), "must be >= 0");
        }
        if self.max_blobs == 0 || self.max_blobs > 4096 {
            return bad("max_blobs", self.max_blobs.to_string(), "must be in 1..=4096");
        }
        if self.max_runs == 0 || self.max_runs > 1 << 24 {
            return bad("max_runs", self.max_runs.to_string(), "must be in 1..=16777216");
        }
        if self.border_margin_px > 64 {
            return bad("border_margin_px", self.border_margin_px.to_string(), "must be <= 64");
        }
        if self.window_margin_px > 32 {
            return bad("window_margin_px", self.window_margin_px.to_string(), "must be <= 32");
        }
        Ok(())
    }
}

/// One bright blob.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Sub-pixel centroid (background-subtracted, intensity-weighted over a window), pixels.
    pub centroid_px: Point2<f64>,
    /// Pixels above the threshold.
    pub pixels: u32,
    /// Area of the border polygon, pixels² (what the original filtered on).
    pub polygon_area_px2: f64,
    /// Sum of background-subtracted intensity over the window (DN·px).
    pub flux: f64,
}

/// The outcome of detection on one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detection {
    /// Blobs found (possibly none); see [`BlobDetector::blobs`].
    Ok,
    /// The frame has too many bright runs or blobs; detection stopped early.
    Flooded,
}

#[derive(Debug, Clone, Copy)]
struct Run {
    x0: u32,
    x1: u32, // inclusive
    label: u32,
}

#[derive(Debug, Clone, Copy)]
struct Comp {
    parent: u32,
    pixels: u32,
    x_min: u32,
    x_max: u32,
    y_min: u32,
    y_max: u32,
    // First pixel in raster order (the outer-border start).
    first_x: u32,
    first_y: u32,
}

/// A reusable blob detector: keep one per camera and call [`BlobDetector::detect`] per frame.
#[derive(Debug, Clone)]
pub struct BlobDetector {
    params: BlobParams,
    prev: Vec<Run>,
    cur: Vec<Run>,
    comps: Vec<Comp>,
    blobs: Vec<Blob>,
    border: Vec<u8>,
    hot: Vec<Option<(usize, usize)>>,
}

fn find(comps: &mut [Comp], mut i: u32) -> u32 {
    while comps[i as usize].parent != i {
        let p = comps[i as usize].parent;
        comps[i as usize].parent = comps[p as usize].parent; // path halving
        i = p;
    }
    i
}

fn union(comps: &mut [Comp], a: u32, b: u32) -> u32 {
    let (ra, rb) = (find(comps, a), find(comps, b));
    if ra == rb {
        return ra;
    }
    // Keep the lower index (the earlier component in raster order) as the root.
    let (root, child) = if ra < rb { (ra, rb) } else { (rb, ra) };
    let c = comps[child as usize];
    let r = &mut comps[root as usize];
    r.pixels += c.pixels;
    r.x_min = r.x_min.min(c.x_min);
    r.x_max = r.x_max.max(c.x_max);
    r.y_min = r.y_min.min(c.y_min);
    r.y_max = r.y_max.max(c.y_max);
    if (c.first_y, c.first_x) < (r.first_y, r.first_x) {
        r.first_y = c.first_y;
        r.first_x = c.first_x;
    }
    comps[child as usize].parent = root;
    root
}

impl BlobDetector {
    /// A detector with validated settings.
    pub fn new(params: BlobParams) -> Result<Self> {
        params.validate()?;
        Ok(BlobDetector {
            params,
            prev: Vec::new(),
            cur: Vec::new(),
            comps: Vec::new(),
            blobs: Vec::new(),
            border: Vec::new(),
            hot: Vec::new(),
        })
    }

    /// The settings.
    pub fn params(&self) -> &BlobParams {
        &self.params
    }

    /// The blobs of the last [`Self::detect`], in raster order of their first pixel.
    pub fn blobs(&self) -> &[Blob] {
        &self.blobs
    }

    /// Detects the blobs of `frame`.
    pub fn detect(&mut self, frame: &GrayView<'_>) -> Detection {
        self.blobs.clear();
        self.comps.clear();
        self.prev.clear();
        let thr = self.params.threshold;
        let (w, h) = (frame.width(), frame.height());
        let mut runs_total = 0usize;
        // Pass 1 reads every other row. A blob that can pass the area filter spans at least two
        // rows (a one-row polygon through pixel centres has area 0), and a connected blob has
        // pixels in every row between its first and last, so it has pixels in an even row. Pass 2
        // then scans the even rows' bright spans and, on the odd rows between, only the columns
        // next to those spans (a run on an odd row that belongs to a multi-row blob touches a
        // bright pixel of an adjacent even row; odd rows never touch each other), extending runs
        // that cross the span's ends. The same components as a full scan (an oracle test checks
        // this), reading half the bytes (the hardware prefetcher may fetch the odd rows anyway:
        // docs/benchmarks.md) and few cold cache lines on the odd rows.
        self.hot.clear();
        self.hot.extend((0..h).step_by(2).map(|y| bright_span(frame.row(y), thr)));
        let mut prev_row_y = usize::MAX;
        for y in 0..h {
            let span = if y % 2 == 0 {
                self.hot[y / 2]
            } else {
                let a = self.hot[y / 2];
                let b = self.hot.get(y / 2 + 1).copied().flatten();
                match (a, b) {
                    (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.max(b.1))),
                    (a, b) => a.or(b),
                }
                .map(|(lo, hi)| (lo.saturating_sub(1), (hi + 1).min(w - 1)))
            };
            let Some((lo, hi)) = span else { continue };
            let row = frame.row(y);
            if prev_row_y.wrapping_add(1) != y {
                self.prev.clear();
            }
            prev_row_y = y;
            self.cur.clear();
            let mut x = lo;
            // A run crossing the span's left end starts further left.
            while x > 0 && row[x] > thr && row[x - 1] > thr {
                x -= 1;
            }
            while x <= hi {
                if row[x] <= thr {
                    x += 1;
                    continue;
                }
                let x0 = x;
                while x < w && row[x] > thr {
                    x += 1;
                }
                runs_total += 1;
                if runs_total > self.params.max_runs {
                    return self.flooded();
                }
                let label = self.comps.len() as u32;
                self.comps.push(Comp {
                    parent: label,
                    pixels: (x - x0) as u32,
                    x_min: x0 as u32,
                    x_max: (x - 1) as u32,
                    y_min: y as u32,
                    y_max: y as u32,
                    first_x: x0 as u32,
                    first_y: y as u32,
                });
                self.cur.push(Run { x0: x0 as u32, x1: (x - 1) as u32, label });
            }
            self.join_previous_row();
        }
        self.keep_blobs(frame)
    }

    /// Joins the current row's runs with the touching runs of the row above, then makes the
    /// current row the previous one. 8-connectivity: runs [a, b] and [c, d] on adjacent rows touch
    /// when a <= d + 1 and c <= b + 1. Both lists are sorted, so one merge pass suffices.
    #[inline]
    fn join_previous_row(&mut self) {
        let mut j = 0usize;
        for i in 0..self.cur.len() {
            let r = self.cur[i];
            while j < self.prev.len() && self.prev[j].x1 + 1 < r.x0 {
                j += 1;
            }
            let mut k = j;
            while k < self.prev.len() && self.prev[k].x0 <= r.x1 + 1 {
                union(&mut self.comps, r.label, self.prev[k].label);
                k += 1;
            }
        }
        std::mem::swap(&mut self.prev, &mut self.cur);
    }

    /// The components that pass the filters (away from the border, large enough as a polygon),
    /// as blobs; `Flooded` when there are more than `max_blobs`.
    fn keep_blobs(&mut self, frame: &GrayView<'_>) -> Detection {
        let thr = self.params.threshold;
        let (w, h) = (frame.width(), frame.height());
        let m = self.params.border_margin_px as u32;
        for i in 0..self.comps.len() {
            if self.comps[i].parent != i as u32 {
                continue;
            }
            let c = self.comps[i];
            if c.x_min < m || c.y_min < m || c.x_max + m >= w as u32 || c.y_max + m >= h as u32 {
                continue;
            }
            // A polygon through pixel centres with area > A needs more than A pixels (Pick's
            // theorem: area = interior + boundary/2 − 1 < pixels), so tiny blobs skip the trace.
            if f64::from(c.pixels) <= self.params.min_polygon_area_px2 {
                continue;
            }
            let fg = |x: isize, y: isize| frame.get(x, y).is_some_and(|v| v > thr);
            let steps = 4 * c.pixels as usize + 8;
            let poly = outer_border_moments(fg, (c.first_x as isize, c.first_y as isize), steps);
            if poly.area() <= self.params.min_polygon_area_px2 {
                continue;
            }
            if self.blobs.len() >= self.params.max_blobs {
                return self.flooded();
            }
            let (centroid_px, flux) = self.window_centroid(frame, &c);
            self.blobs.push(Blob { centroid_px, pixels: c.pixels, polygon_area_px2: poly.area(), flux });
        }
        Detection::Ok
    }

    fn flooded(&mut self) -> Detection {
        self.blobs.clear();
        Detection::Flooded
    }

    /// Background-subtracted intensity-weighted centroid over the blob's bounding box grown by
    /// the window margin. The background is the median of the window's border pixels, so dim
    /// glare and the sensor's black level do not pull the centroid toward the window centre.
    fn window_centroid(&mut self, frame: &GrayView<'_>, c: &Comp) -> (Point2<f64>, f64) {
        let m = self.params.window_margin_px;
        let x0 = (c.x_min as usize).saturating_sub(m);
        let y0 = (c.y_min as usize).saturating_sub(m);
        let x1 = (c.x_max as usize + m).min(frame.width() - 1);
        let y1 = (c.y_max as usize + m).min(frame.height() - 1);
        self.border.clear();
        self.border.extend_from_slice(&frame.row(y0)[x0..=x1]);
        self.border.extend_from_slice(&frame.row(y1)[x0..=x1]);
        for y in y0 + 1..y1 {
            let r = frame.row(y);
            self.border.push(r[x0]);
            self.border.push(r[x1]);
        }
        let mid = self.border.len() / 2;
        let bg = *self.border.select_nth_unstable(mid).1;
        // Integer sums: the weights are whole numbers, so the sums are exact, and cheaper than f64
        // ones. Weights ≤ 255 over a window of n pixels with coordinates < n give s < 2⁸·n and
        // sx, sy < 2⁸·n², far inside u64 for any frame a GrayView can hold in memory.
        let (mut s, mut sx, mut sy) = (0u64, 0u64, 0u64);
        for y in y0..=y1 {
            let r = &frame.row(y)[x0..=x1];
            let (mut rs, mut rsx) = (0u64, 0u64);
            for (i, &v) in r.iter().enumerate() {
                let wgt = u64::from(v.saturating_sub(bg));
                rs += wgt;
                rsx += wgt * i as u64;
            }
            s += rs;
            sx += rsx;
            sy += rs * (y - y0) as u64;
        }
        if s == 0 {
            // Cannot happen for a blob above threshold with a darker border; fall back to the box centre.
            return (Point2::new((c.x_min + c.x_max) as f64 / 2.0, (c.y_min + c.y_max) as f64 / 2.0), 0.0);
        }
        let (s, sx, sy) = (s as f64, sx as f64, sy as f64);
        (Point2::new(x0 as f64 + sx / s, y0 as f64 + sy / s), s)
    }
}

/// The first and last column above `thr`, or `None` for a dark row.
#[inline]
fn bright_span(row: &[u8], thr: u8) -> Option<(usize, usize)> {
    // A max-reduction over the whole row vectorizes (pmaxub/umax) without a branch per pixel;
    // only the rare bright row is searched for its ends.
    if row.iter().fold(0u8, |m, &b| m.max(b)) <= thr {
        return None;
    }
    // Chunked, so the search for the ends also runs 16 bytes at a time.
    let bright = |c: &[u8]| c.iter().fold(0u8, |m, &b| m.max(b)) > thr;
    let first = row.chunks(16).position(bright)? * 16;
    let first = first + row[first..].iter().position(|&b| b > thr)?;
    let k = row.rchunks(16).position(bright)?;
    let (start, end) = (row.len().saturating_sub(16 * (k + 1)), row.len() - 16 * k);
    let last = start + row[start..end].iter().rposition(|&b| b > thr)?;
    Some((first, last))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gaussian_frame(w: usize, h: usize, spots: &[(f64, f64, f64, f64)]) -> Vec<u8> {
        let mut img = vec![10u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut v = 10.0;
                for &(cx, cy, sigma, peak) in spots {
                    let d2 = (x as f64 - cx).powi(2) + (y as f64 - cy).powi(2);
                    v += peak * (-d2 / (2.0 * sigma * sigma)).exp();
                }
                img[y * w + x] = v.min(255.0) as u8;
            }
        }
        img
    }

    #[test]
    fn finds_gaussian_spots_with_subpixel_centroids() {
        let spots = [(20.3, 15.7, 1.5, 900.0), (50.55, 30.1, 1.8, 600.0), (10.0, 40.0, 0.4, 300.0)];
        let img = gaussian_frame(64, 48, &spots);
        let view = GrayView::new(&img, 64, 48).unwrap();
        let mut d = BlobDetector::new(BlobParams::default()).unwrap();
        assert_eq!(d.detect(&view), Detection::Ok);
        // The third spot is a one-pixel hot spot: dropped by the area filter.
        assert_eq!(d.blobs().len(), 2);
        for (b, s) in d.blobs().iter().zip(&spots) {
            assert!((b.centroid_px - Point2::new(s.0, s.1)).norm() < 0.05, "{:?} vs {:?}", b, s);
        }
    }

    #[test]
    fn white_frame_is_one_border_blob_and_dropped() {
        let img = vec![255u8; 64 * 48];
        let view = GrayView::new(&img, 64, 48).unwrap();
        let mut d = BlobDetector::new(BlobParams::default()).unwrap();
        assert_eq!(d.detect(&view), Detection::Ok);
        assert!(d.blobs().is_empty());
    }

    #[test]
    fn checkerboard_floods() {
        let img: Vec<u8> =
            (0..640 * 480).map(|i| if (i % 640 + i / 640) % 2 == 0 { 255 } else { 0 }).collect();
        let view = GrayView::new(&img, 640, 480).unwrap();
        let mut d = BlobDetector::new(BlobParams::default()).unwrap();
        assert_eq!(d.detect(&view), Detection::Flooded);
    }

    #[test]
    fn u_shape_merges_into_one_component() {
        let mut img = vec![0u8; 20 * 12];
        for y in 2..10 {
            for x in [3usize, 4, 5, 12, 13, 14] {
                img[y * 20 + x] = 250;
            }
        }
        for x in 3..15 {
            img[9 * 20 + x] = 250;
            img[10 * 20 + x] = 250;
        }
        let view = GrayView::new(&img, 20, 12).unwrap();
        let mut d = BlobDetector::new(BlobParams::default()).unwrap();
        d.detect(&view);
        assert_eq!(d.blobs().len(), 1);
        assert_eq!(d.blobs()[0].pixels, 8 * 6 + 2 * 12 - 6);
    }
}
