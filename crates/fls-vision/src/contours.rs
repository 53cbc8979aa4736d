//! Border following (Suzuki & Abe 1985, "Topological structural analysis of digitized binary
//! images by border following", CVGIP 30(1), algorithm 1) and the moments of the border polygon.
//!
//! OpenCV's `findContours` implements this algorithm; the original localizer filtered its blobs
//! by the *contour polygon's* area (`cv2.moments(contour)['m00'] > 3`) and used the polygon's
//! centroid. Reproducing that (for `--method reference`) needs the same border pixels in the same
//! cyclic order. The polygon's moments do not depend on CHAIN_APPROX_SIMPLE's dropping of
//! collinear vertices, so the full chain is traced and integrated on the fly (no point storage).
//!
//! Neighbour directions are numbered counter-clockwise *as seen on screen* (y down):
//! 0 = E, 1 = NE, 2 = N, 3 = NW, 4 = W, 5 = SW, 6 = S, 7 = SE.

/// (dx, dy) of the 8 neighbour directions.
const DIRS: [(isize, isize); 8] = [(1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1), (0, 1), (1, 1)];

/// Moments of a closed polygon through pixel centres, accumulated by Green's theorem the way
/// `cv::moments` documents them for contours: m00 = ½Σ(xᵢyᵢ₊₁ − xᵢ₊₁yᵢ), m10 = ⅙Σ(xᵢ + xᵢ₊₁)(…),
/// m01 = ⅙Σ(yᵢ + yᵢ₊₁)(…). Integer sums are exact in f64 for any frame size.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PolygonMoments {
    a00: f64,
    a10: f64,
    a01: f64,
}

impl PolygonMoments {
    fn edge(&mut self, (x0, y0): (isize, isize), (x1, y1): (isize, isize)) {
        let cross = (x0 * y1 - x1 * y0) as f64;
        self.a00 += cross;
        self.a10 += cross * (x0 + x1) as f64;
        self.a01 += cross * (y0 + y1) as f64;
    }

    /// The polygon's area (always ≥ 0; the orientation is dropped as `cv::moments` does).
    pub fn area(&self) -> f64 {
        (self.a00 * 0.5).abs()
    }

    /// The polygon's centroid `(m10/m00, m01/m00)`, or `None` for a degenerate (zero-area) polygon.
    pub fn centroid(&self) -> Option<(f64, f64)> {
        if self.a00 == 0.0 {
            return None;
        }
        // Same scaling as OpenCV's contour moments (½ and ⅙ with the orientation's sign), so that
        // the integer truncation of the reference centroid sees the same doubles.
        let s = if self.a00 > 0.0 { 1.0 } else { -1.0 };
        let m00 = self.a00 * (s * 0.5);
        let m10 = self.a10 * (s * (1.0 / 6.0));
        let m01 = self.a01 * (s * (1.0 / 6.0));
        Some((m10 / m00, m01 / m00))
    }
}

/// Traces the outer border of the 8-connected component whose first pixel in raster order is
/// `start`, with `fg(x, y)` telling foreground (it must be false outside the image), and returns
/// its polygon moments. Needs no marks: only one border is followed. `max_steps` bounds the work.
pub fn outer_border_moments(
    fg: impl Fn(isize, isize) -> bool,
    start: (isize, isize),
    max_steps: usize,
) -> PolygonMoments {
    let mut m = PolygonMoments::default();
    // Step 3.1: from the west neighbour (background, as `start` is first in raster order) look
    // clockwise for a foreground neighbour.
    let Some(d1) = (0..8).map(|k| (4 + 8 - k) % 8).find(|&d| fg(start.0 + DIRS[d].0, start.1 + DIRS[d].1))
    else {
        return m; // isolated pixel: a one-point contour of area 0
    };
    let p1 = (start.0 + DIRS[d1].0, start.1 + DIRS[d1].1);
    let mut p3 = start;
    // Direction from p3 to p2.
    let mut d2 = d1;
    let mut steps = 0;
    loop {
        // Step 3.3: counter-clockwise from the element after p2.
        let mut d4 = d2;
        for k in 1..=8 {
            let d = (d2 + k) % 8;
            if fg(p3.0 + DIRS[d].0, p3.1 + DIRS[d].1) {
                d4 = d;
                break;
            }
        }
        let p4 = (p3.0 + DIRS[d4].0, p3.1 + DIRS[d4].1);
        m.edge(p3, p4);
        // Step 3.5.
        if p4 == start && p3 == p1 {
            break;
        }
        steps += 1;
        if steps > max_steps {
            break;
        }
        d2 = (d4 + 4) % 8; // p2 := p3, seen from p4
        p3 = p4;
    }
    m
}

/// All borders (outer and hole, as RETR_TREE returns them) of a binary image, with reusable
/// storage. The marks live in a padded `i32` image (Suzuki & Abe's `f`), which also gives the
/// one-pixel zero frame that the algorithm assumes around the image.
#[derive(Debug, Default, Clone)]
pub struct BorderTracer {
    f: Vec<i32>,
    w: usize,
    h: usize,
    // Padded rows of `f` that may hold non-zero values (to clear on the next frame).
    dirty: Vec<bool>,
    moments: Vec<PolygonMoments>,
}

impl BorderTracer {
    /// A tracer with no storage yet (it grows on the first frame).
    pub fn new() -> Self {
        Self::default()
    }

    /// Traces every border of `binary(x, y)` over a `width`×`height` image, stopping after
    /// `max_borders` borders (a flooded frame must not stall the loop). Returns the moments of the
    /// borders in discovery order, and whether the cap was hit.
    pub fn trace(
        &mut self,
        width: usize,
        height: usize,
        binary: impl Fn(usize, usize) -> bool,
        max_borders: usize,
    ) -> (&[PolygonMoments], bool) {
        let (w, h) = (width + 2, height + 2);
        self.w = w;
        self.h = h;
        self.f.clear();
        self.f.resize(w * h, 0);
        for y in 0..height {
            let row = &mut self.f[(y + 1) * w + 1..(y + 1) * w + 1 + width];
            for (x, v) in row.iter_mut().enumerate() {
                *v = i32::from(binary(x, y));
            }
        }
        self.dirty.clear();
        self.dirty.resize(h, true);
        self.scan(max_borders)
    }

    /// [`Self::trace`] for `pixel > threshold` on a frame, faster: only rows with a bright pixel
    /// are binarized and scanned (an all-zero row starts no border), and only the rows dirtied by
    /// the previous frame are cleared. Same borders, same order.
    pub fn trace_frame(
        &mut self,
        frame: &crate::frame::GrayView<'_>,
        threshold: u8,
        max_borders: usize,
    ) -> (&[PolygonMoments], bool) {
        let (width, height) = (frame.width(), frame.height());
        let (w, h) = (width + 2, height + 2);
        if self.w != w || self.h != h || self.f.len() != w * h || self.dirty.len() != h {
            self.w = w;
            self.h = h;
            self.f.clear();
            self.f.resize(w * h, 0);
            self.dirty.clear();
            self.dirty.resize(h, false);
        }
        for y in 0..h {
            if self.dirty[y] {
                self.f[y * w..(y + 1) * w].fill(0);
                self.dirty[y] = false;
            }
        }
        for y in 0..height {
            let row = frame.row(y);
            if row.iter().fold(0u8, |m, &b| m.max(b)) <= threshold {
                continue;
            }
            self.dirty[y + 1] = true;
            let dst = &mut self.f[(y + 1) * w + 1..(y + 1) * w + 1 + width];
            for (d, &v) in dst.iter_mut().zip(row) {
                *d = i32::from(v > threshold);
            }
        }
        self.scan(max_borders)
    }

    fn scan(&mut self, max_borders: usize) -> (&[PolygonMoments], bool) {
        let (w, h) = (self.w, self.h);
        self.moments.clear();
        let mut nbd: i32 = 1;
        let mut capped = false;
        'scan: for y in 1..h.saturating_sub(1) {
            if !self.dirty[y] {
                continue;
            }
            for x in 1..w - 1 {
                let i = y * w + x;
                let v = self.f[i];
                if v == 0 {
                    continue;
                }
                let from = if v == 1 && self.f[i - 1] == 0 {
                    4 // outer border: p2 = west neighbour
                } else if v >= 1 && self.f[i + 1] == 0 {
                    0 // hole border: p2 = east neighbour
                } else {
                    continue;
                };
                if self.moments.len() >= max_borders {
                    capped = true;
                    break 'scan;
                }
                nbd = nbd.saturating_add(1);
                let m = self.follow(x as isize, y as isize, from, nbd);
                self.moments.push(m);
            }
        }
        (&self.moments, capped)
    }

    #[inline]
    fn at(&self, x: isize, y: isize) -> i32 {
        self.f[y as usize * self.w + x as usize]
    }

    fn follow(&mut self, x: isize, y: isize, from: usize, nbd: i32) -> PolygonMoments {
        let mut m = PolygonMoments::default();
        let start = (x, y);
        let Some(d1) =
            (0..8).map(|k| (from + 8 - k) % 8).find(|&d| self.at(x + DIRS[d].0, y + DIRS[d].1) != 0)
        else {
            // Step 3.1, no neighbour: an isolated pixel.
            self.f[y as usize * self.w + x as usize] = -nbd;
            return m;
        };
        let p1 = (x + DIRS[d1].0, y + DIRS[d1].1);
        let mut p3 = start;
        let mut d2 = d1;
        // A border visits each pixel at most 4 times; the bound only guards against a logic error.
        let max_steps = 4 * self.f.len() + 8;
        for _ in 0..max_steps {
            let mut d4 = d2;
            let mut east_examined_zero = false;
            for k in 1..=8 {
                let d = (d2 + k) % 8;
                if self.at(p3.0 + DIRS[d].0, p3.1 + DIRS[d].1) != 0 {
                    d4 = d;
                    break;
                }
                if d == 0 {
                    east_examined_zero = true;
                }
            }
            // Step 3.4: mark p3.
            let idx = p3.1 as usize * self.w + p3.0 as usize;
            if east_examined_zero {
                self.f[idx] = -nbd;
            } else if self.f[idx] == 1 {
                self.f[idx] = nbd;
            }
            let p4 = (p3.0 + DIRS[d4].0, p3.1 + DIRS[d4].1);
            // Padded coordinates are one more than image coordinates; the translation does not
            // change the area but does change m10/m01, so integrate in image coordinates.
            m.edge((p3.0 - 1, p3.1 - 1), (p4.0 - 1, p4.1 - 1));
            if p4 == start && p3 == p1 {
                break;
            }
            d2 = (d4 + 4) % 8;
            p3 = p4;
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(rows: &[&str]) -> (usize, usize, Vec<bool>) {
        let h = rows.len();
        let w = rows[0].len();
        let v = rows.iter().flat_map(|r| r.bytes().map(|b| b == b'#')).collect();
        (w, h, v)
    }

    #[test]
    fn rectangle_4x2_has_polygon_area_3() {
        // The reference README's example: 8 pixels, polygon area 3, dropped by m00 > 3.
        let (w, h, v) = img(&["......", ".####.", ".####.", "......"]);
        let mut t = BorderTracer::new();
        let (m, capped) = t.trace(w, h, |x, y| v[y * w + x], 100);
        assert!(!capped);
        assert_eq!(m.len(), 1);
        assert_eq!(m[0].area(), 3.0);
        assert_eq!(m[0].centroid(), Some((2.5, 1.5)));
        let fg = |x: isize, y: isize| {
            x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h && v[y as usize * w + x as usize]
        };
        assert_eq!(outer_border_moments(fg, (1, 1), 1000), m[0]);
    }

    #[test]
    fn matches_opencv_on_a_blob_with_a_hole_and_an_image_corner() {
        // Cross-checked with cv2.findContours(RETR_TREE, CHAIN_APPROX_SIMPLE) + cv2.moments:
        // outer 5x4 block at the corner: m00 12, m10 24; its one-pixel hole: m00 2; block at
        // (6..9, 5..7): m00 6, m10 45.
        let (w, h, v) = img(&[
            "#####.....",
            "##.##.....",
            "#####.....",
            "#####.....",
            "..........",
            "......####",
            "......####",
            "......####",
        ]);
        let mut t = BorderTracer::new();
        let (m, _) = t.trace(w, h, |x, y| v[y * w + x], 100);
        let got: Vec<(f64, f64)> =
            m.iter().map(|m| (m.area(), m.area() * m.centroid().map_or(0.0, |c| c.0))).collect();
        assert_eq!(got, vec![(12.0, 24.0), (2.0, 4.0), (6.0, 45.0)]);
    }

    #[test]
    fn flooded_frame_is_capped() {
        let w = 64;
        let v: Vec<bool> = (0..w * w).map(|i| (i / w + i % w) % 2 == 0 && (i / w) % 2 == 0).collect();
        let mut t = BorderTracer::new();
        let (m, capped) = t.trace(w, w, |x, y| v[y * w + x], 10);
        assert!(capped);
        assert_eq!(m.len(), 10);
    }
}
