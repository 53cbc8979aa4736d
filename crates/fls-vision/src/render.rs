//! A camera renderer: what the downward camera sees of the marker from a given pose. Each LED is
//! a Gaussian spot (the lens PSF) centred on its projection through the full lens model, with an
//! optional linear smear for motion over the exposure, a background level, Gaussian read noise and
//! 8-bit saturation — the same ingredients as the reference data set's generator describes
//! (`ground_truth.json` → `ranges`: σ 1.2–2 px, peak 700–2500 DN before clipping, read noise
//! 0.8–2 DN). Pure and seeded: the same inputs give the same frame.

use crate::camera::CameraConfig;
use crate::pose::Pose;
use crate::source::GrayFrame;
use nalgebra::{Point2, Point3};

/// Rendering settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderParams {
    /// PSF σ, pixels. Default 1.5.
    pub sigma_px: f64,
    /// Spot peak before 8-bit clipping, DN. Default 1200.
    pub peak_dn: f64,
    /// Background level, DN. Default 12.
    pub background_dn: f64,
    /// Read-noise σ, DN. Default 1.5.
    pub read_noise_dn: f64,
    /// Noise on every pixel (slow, ~ms per VGA frame) or only near the spots (default false: far
    /// from the spots the noise never reaches the threshold, so it cannot change the result).
    pub full_frame_noise: bool,
    /// Image-plane smear of each spot over the exposure, pixels (motion blur), `(du, dv)`.
    /// Default (0, 0).
    pub smear_px: (f64, f64),
    /// Extra bright spots (distractors) at these pixel positions, same PSF and peak.
    pub distractors_px: Vec<Point2<f64>>,
}

impl Default for RenderParams {
    fn default() -> Self {
        RenderParams {
            sigma_px: 1.5,
            peak_dn: 1200.0,
            background_dn: 12.0,
            read_noise_dn: 1.5,
            full_frame_noise: false,
            smear_px: (0.0, 0.0),
            distractors_px: Vec::new(),
        }
    }
}

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny seeded generator, enough for sensor noise.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal by Box–Muller.
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// The pixel centres of the marker's LEDs for a pose (`None` for an LED behind the camera).
pub fn led_pixels(config: &CameraConfig, pose: &Pose) -> Vec<Option<Point2<f64>>> {
    config.marker_points_m.iter().map(|p| config.camera.project(&pose.to_camera(p))).collect()
}

/// How one LED spot is drawn: a Gaussian of `sigma` px, smeared along the motion by averaging it
/// over `taps` positions, inside a square window of `reach` px around its centre.
#[derive(Debug, Clone, Copy)]
struct SpotShape {
    sigma: f64,
    reach: f64,
    taps: usize,
    smear_px: (f64, f64),
    peak_dn: f64,
}

impl SpotShape {
    fn of(params: &RenderParams) -> Self {
        let sigma = params.sigma_px.max(0.05);
        let reach = (4.0 * sigma).ceil() + params.smear_px.0.abs().max(params.smear_px.1.abs()).ceil();
        // Smear: average the spot over 9 positions along the motion.
        let taps = if params.smear_px == (0.0, 0.0) { 1 } else { 9 };
        SpotShape { sigma, reach, taps, smear_px: params.smear_px, peak_dn: params.peak_dn }
    }

    /// The window `(x0, y0, x1, y1)` (inclusive) the spot centred at `c` draws into, `None` when
    /// it is not drawable (not finite, or wholly outside the frame).
    fn window(&self, c: &Point2<f64>, width: usize, height: usize) -> Option<(usize, usize, usize, usize)> {
        if !(c.x.is_finite() && c.y.is_finite()) || width == 0 || height == 0 {
            return None;
        }
        let x0 = (c.x - self.reach).floor().max(0.0) as usize;
        let y0 = (c.y - self.reach).floor().max(0.0) as usize;
        let x1 = ((c.x + self.reach).ceil().min(width as f64 - 1.0)).max(-1.0) as isize;
        let y1 = ((c.y + self.reach).ceil().min(height as f64 - 1.0)).max(-1.0) as isize;
        if x1 < x0 as isize || y1 < y0 as isize {
            return None;
        }
        Some((x0, y0, x1 as usize, y1 as usize))
    }

    /// What the spot centred at `c` adds to pixel (x, y), DN.
    fn dn_at(&self, c: &Point2<f64>, x: usize, y: usize) -> f32 {
        let mut v = 0.0;
        for k in 0..self.taps {
            let f = if self.taps == 1 { 0.0 } else { k as f64 / (self.taps - 1) as f64 - 0.5 };
            let dx = x as f64 - (c.x + f * self.smear_px.0);
            let dy = y as f64 - (c.y + f * self.smear_px.1);
            v += (-(dx * dx + dy * dy) / (2.0 * self.sigma * self.sigma)).exp();
        }
        (self.peak_dn * v / self.taps as f64) as f32
    }
}

/// Renders a `width`×`height` frame of the marker seen from `pose`, noise seeded by `seed`.
pub fn render(
    config: &CameraConfig,
    pose: &Pose,
    params: &RenderParams,
    width: usize,
    height: usize,
    seed: u64,
) -> GrayFrame {
    let mut acc = vec![params.background_dn as f32; width * height];
    let mut spots: Vec<Point2<f64>> = led_pixels(config, pose).into_iter().flatten().collect();
    spots.extend(params.distractors_px.iter().copied());
    let shape = SpotShape::of(params);
    let mut touched = vec![false; if params.full_frame_noise { 0 } else { width * height }];
    for c in &spots {
        let Some((x0, y0, x1, y1)) = shape.window(c, width, height) else { continue };
        for y in y0..=y1 {
            for x in x0..=x1 {
                acc[y * width + x] += shape.dn_at(c, x, y);
                if !params.full_frame_noise {
                    touched[y * width + x] = true;
                }
            }
        }
    }
    let mut rng = SplitMix(seed ^ 0x5EED_F15C_A3E4_0001);
    let data = acc
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let noisy = if params.full_frame_noise || touched[i] {
                f64::from(v) + params.read_noise_dn * rng.normal()
            } else {
                f64::from(v)
            };
            noisy.round().clamp(0.0, 255.0) as u8
        })
        .collect();
    GrayFrame { data, width, height }
}

/// A reusable renderer for a camera loop: the same frames as [`render`] (bit for bit, tested) at a
/// fraction of the cost. [`render`] allocates and writes every pixel of the frame; a 120 Hz loop
/// only needs the few spot windows redrawn, so this keeps one frame filled with the background,
/// redraws the windows, and restores them to the background before the next frame. Full-frame
/// noise (`RenderParams::full_frame_noise`) falls back to [`render`].
#[derive(Debug, Clone)]
pub struct Renderer {
    frame: GrayFrame,
    background: u8,
    /// Windows drawn into the current frame: `(x0, y0, x1, y1)`, inclusive.
    dirty: Vec<(usize, usize, usize, usize)>,
    /// Spot centres of the current frame.
    spots: Vec<Point2<f64>>,
    /// Per row of the current window set: merged x-ranges (scratch).
    ranges: Vec<(usize, usize)>,
}

impl Default for Renderer {
    fn default() -> Self {
        Self::new()
    }
}

impl Renderer {
    /// An empty renderer; the first frame sizes it.
    pub fn new() -> Self {
        Renderer {
            frame: GrayFrame { data: Vec::new(), width: 0, height: 0 },
            background: 0,
            dirty: Vec::new(),
            spots: Vec::new(),
            ranges: Vec::new(),
        }
    }

    /// Renders like [`render`] into the renderer's frame and returns it.
    pub fn render(
        &mut self,
        config: &CameraConfig,
        pose: &Pose,
        params: &RenderParams,
        width: usize,
        height: usize,
        seed: u64,
    ) -> &GrayFrame {
        let bg = (params.background_dn as f32) as f64;
        let bg_u8 = bg.round().clamp(0.0, 255.0) as u8;
        if params.full_frame_noise {
            self.frame = render(config, pose, params, width, height, seed);
            self.dirty.clear();
            self.dirty.push((0, 0, width.saturating_sub(1), height.saturating_sub(1)));
            return &self.frame;
        }
        if self.frame.width != width || self.frame.height != height || self.background != bg_u8 {
            self.frame = GrayFrame { data: vec![bg_u8; width * height], width, height };
            self.background = bg_u8;
            self.dirty.clear();
        }
        // Restore the previous frame's windows.
        for &(x0, y0, x1, y1) in &self.dirty {
            for y in y0..=y1 {
                self.frame.data[y * width + x0..=y * width + x1].fill(bg_u8);
            }
        }
        self.dirty.clear();
        self.spots.clear();
        self.spots.extend(led_pixels(config, pose).into_iter().flatten());
        self.spots.extend(params.distractors_px.iter().copied());
        let shape = SpotShape::of(params);
        // The same windows as `render`, one per spot, in spot order (one small allocation per
        // frame, a handful of entries).
        let windows: Vec<_> = self.spots.iter().map(|c| shape.window(c, width, height)).collect();
        let Some(ymin) = windows.iter().flatten().map(|w| w.1).min() else {
            return &self.frame;
        };
        let ymax = windows.iter().flatten().map(|w| w.3).max().unwrap_or(ymin);
        // Noise is drawn for touched pixels in raster order, as `render` does, so the frames agree.
        let mut rng = SplitMix(seed ^ 0x5EED_F15C_A3E4_0001);
        for y in ymin..=ymax {
            self.ranges.clear();
            for w in windows.iter().flatten() {
                if w.1 <= y && y <= w.3 {
                    self.ranges.push((w.0, w.2));
                }
            }
            if self.ranges.is_empty() {
                continue;
            }
            // Merge the row's ranges in place (sorted, overlapping or adjacent ones joined).
            self.ranges.sort_unstable();
            let mut n = 0;
            for i in 0..self.ranges.len() {
                let (a, b) = self.ranges[i];
                if n > 0 && a <= self.ranges[n - 1].1 + 1 {
                    self.ranges[n - 1].1 = self.ranges[n - 1].1.max(b);
                } else {
                    self.ranges[n] = (a, b);
                    n += 1;
                }
            }
            for i in 0..n {
                let (a, b) = self.ranges[i];
                self.dirty.push((a, y, b, y));
                for x in a..=b {
                    let mut acc = params.background_dn as f32;
                    for (c, w) in self.spots.iter().zip(&windows) {
                        let Some(w) = w else { continue };
                        if x < w.0 || x > w.2 || y < w.1 || y > w.3 {
                            continue;
                        }
                        acc += shape.dn_at(c, x, y);
                    }
                    let noisy = f64::from(acc) + params.read_noise_dn * rng.normal();
                    self.frame.data[y * width + x] = noisy.round().clamp(0.0, 255.0) as u8;
                }
            }
        }
        &self.frame
    }
}

/// A point in the camera frame at `depth_m` along the ray through pixel `px` (for placing
/// distractors or testing): the inverse of projection.
pub fn unproject(config: &CameraConfig, px: Point2<f64>, depth_m: f64) -> Point3<f64> {
    let n = config.camera.undistort(px, crate::camera::Undistort::Converge);
    Point3::new(n.x * depth_m, n.y * depth_m, depth_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renderer_gives_the_same_frames_as_render() {
        let cfg = CameraConfig::from_json_str(
            include_str!("../tests/fixtures/innomaker_gs_camera_config.json"),
            "innomaker",
        )
        .unwrap();
        let mut r = Renderer::new();
        // Overlapping spots (close marker), smear, distractors, edge cut, empty view, reuse.
        let cases = [
            (Point3::new(0.05, -0.03, -1.2), 0.03, (0.0, 0.0), vec![]),
            (Point3::new(0.0, 0.0, -0.12), 0.0, (2.5, -1.0), vec![Point2::new(1.0, 3.0)]),
            (
                Point3::new(-0.2, 0.1, -1.6),
                -0.1,
                (0.3, 0.2),
                vec![Point2::new(320.0, 240.0), Point2::new(322.0, 241.0)],
            ),
            (Point3::new(0.6, 0.0, -1.0), 0.0, (0.0, 0.0), vec![]),
            (Point3::new(3.0, 0.0, -1.0), 0.0, (0.0, 0.0), vec![]),
            (Point3::new(0.05, -0.03, -1.2), 0.03, (0.0, 0.0), vec![]),
        ];
        for (k, (c, roll, smear, distractors)) in cases.into_iter().enumerate() {
            let pose = Pose::from_camera(c, roll, 0.02, 0.4);
            let params =
                RenderParams { smear_px: smear, distractors_px: distractors, ..RenderParams::default() };
            let want = render(&cfg, &pose, &params, 640, 480, k as u64);
            let got = r.render(&cfg, &pose, &params, 640, 480, k as u64);
            assert!(want.data == got.data, "case {k}");
        }
    }
}
