//! Animations of the light moving along its path with a fading trail, at true timing: frames drawn
//! as long exposures of the recent past ([`crate::exposure`]), written as a GIF or an APNG.

use std::io::Write;

use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use tiny_skia::{LineCap, Pixmap};

use crate::exposure::{background, draw_trail, draw_trail_capped, lit_runs, LongExposureOptions};
use crate::svg::PlaneMap;
use crate::RenderError;

/// How an animation of the light is drawn and timed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AnimationOptions {
    /// Size, colours and glow of each frame (as a long exposure).
    pub exposure: LongExposureOptions,
    /// Frames per second of the animation (default 20, so each frame lasts exactly 5 GIF
    /// centiseconds: true timing). 1…50.
    pub fps: f64,
    /// Time constant of the trail's fading, s (default 1.5 s: a sample's trail is at 1/e after
    /// 1.5 s); `0` shows only the light itself.
    pub trail_s: f64,
    /// Draw the FLS as a dim grey dot while its LED is off (default true).
    pub show_dark_head: bool,
}

impl Default for AnimationOptions {
    fn default() -> Self {
        AnimationOptions {
            exposure: LongExposureOptions::default(),
            fps: 20.0,
            trail_s: 1.5,
            show_dark_head: true,
        }
    }
}

impl AnimationOptions {
    /// Checks every field; the error names the field, its value and the allowed range.
    pub fn validate(&self) -> Result<(), RenderError> {
        self.exposure.validate()?;
        if !(self.fps.is_finite() && (1.0..=50.0).contains(&self.fps)) {
            return Err(RenderError::invalid("fps", self.fps, "must be between 1 and 50 frames per second"));
        }
        if !(self.trail_s.is_finite() && self.trail_s >= 0.0 && self.trail_s <= 600.0) {
            return Err(RenderError::invalid("trail_s", self.trail_s, "must be in [0, 600] s"));
        }
        Ok(())
    }
}

/// An animation being rendered: the samples, the options and the pixel mapping shared by all
/// frames. Frame k shows time t₀ + k / fps, with the trail of every lit step up to then faded by
/// exp(−age / trail_s) and the light at its interpolated position; the last frame is at (or just
/// after) the last sample.
#[derive(Debug, Clone)]
pub struct Animation<'a> {
    samples: &'a [(f64, Point3<f64>, bool)],
    opts: &'a AnimationOptions,
    map: PlaneMap,
    n_frames: usize,
}

/// The most frames an animation may have (about 17 minutes at 20 fps).
pub const MAX_FRAMES: usize = 20_000;

impl<'a> Animation<'a> {
    /// Checks the samples (at least two, finite, times not decreasing and spanning some time) and
    /// the options.
    pub fn new(
        samples: &'a [(f64, Point3<f64>, bool)],
        opts: &'a AnimationOptions,
    ) -> Result<Self, RenderError> {
        opts.validate()?;
        check_timed(samples)?;
        let all: Vec<Point3<f64>> = samples.iter().map(|s| s.1).collect();
        let map = opts.exposure.layout(&all);
        let span = samples[samples.len() - 1].0 - samples[0].0;
        let n_frames = (span * opts.fps).ceil() as usize + 1;
        if n_frames > MAX_FRAMES {
            return Err(RenderError::invalid(
                "fps",
                opts.fps,
                &format!("gives {n_frames} frames for {span:.1} s (more than {MAX_FRAMES})"),
            ));
        }
        Ok(Animation { samples, opts, map, n_frames })
    }

    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.n_frames
    }

    /// Letter frame (x, z) → pixels, the same for every frame.
    pub fn map(&self) -> PlaneMap {
        self.map
    }

    /// The time frame `k` shows, s (on the samples' clock).
    pub fn frame_time_s(&self, k: usize) -> f64 {
        self.samples[0].0 + k as f64 / self.opts.fps
    }

    /// Draws frame `k` (0-based; past the end it shows the end).
    pub fn frame(&self, k: usize) -> Result<Pixmap, RenderError> {
        // Intensity levels: steps of similar age are drawn together as one path (no bright seams
        // where the round caps of separately drawn steps would overlap).
        const LEVELS: usize = 24;
        let (samples, opts) = (self.samples, self.opts);
        let t = self.frame_time_s(k.min(self.n_frames - 1));
        let mut pixmap = background(&opts.exposure)?;
        let due = samples.partition_point(|s| s.0 <= t);
        if opts.trail_s > 0.0 {
            let mut by_level: Vec<Vec<(Point3<f64>, bool)>> = vec![Vec::new(); LEVELS];
            for i in 1..due {
                if !samples[i].2 {
                    continue;
                }
                let intensity = (-(t - samples[i].0) / opts.trail_s).exp();
                if intensity < 0.03 {
                    continue;
                }
                let level = ((intensity * LEVELS as f64).ceil() as usize).clamp(1, LEVELS) - 1;
                let list = &mut by_level[level];
                // Continue the level's polyline when this step follows its last one, else start
                // anew from an "off" sample at the step's start.
                if list.last().map(|(p, _)| *p) != Some(samples[i - 1].1) {
                    list.push((samples[i - 1].1, false));
                }
                list.push((samples[i].1, true));
            }
            for (level, list) in by_level.iter().enumerate() {
                if !list.is_empty() {
                    let runs = lit_runs(list, &self.map);
                    let intensity = (level + 1) as f64 / LEVELS as f64;
                    draw_trail_capped(&mut pixmap, &runs, &opts.exposure, intensity, LineCap::Butt);
                }
            }
        }
        // The light itself.
        let (head, on) = position_at(samples, t);
        let (x, y) = self.map.px(&head);
        let run = vec![vec![(x as f32, y as f32)]];
        let core = opts.exposure.core_width_px;
        if on {
            let dot = LongExposureOptions {
                core_width_px: core * 2.5,
                glow_width_px: opts.exposure.glow_width_px.max(core * 2.5) * 1.5,
                ..opts.exposure.clone()
            };
            draw_trail(&mut pixmap, &run, &dot, 1.0);
        } else if opts.show_dark_head {
            let grey = LongExposureOptions {
                color: [90, 90, 90],
                core_width_px: core * 2.0,
                glow_width_px: core * 2.0,
                glow_strength: 0.0,
                ..opts.exposure.clone()
            };
            draw_trail(&mut pixmap, &run, &grey, 1.0);
        }
        Ok(pixmap)
    }
}

fn check_timed(samples: &[(f64, Point3<f64>, bool)]) -> Result<(), RenderError> {
    if samples.len() < 2 {
        return Err(RenderError::empty("light samples", "need at least two timed samples to animate"));
    }
    for (i, (t, p, _)) in samples.iter().enumerate() {
        if !(t.is_finite() && p.x.is_finite() && p.z.is_finite()) {
            return Err(RenderError::invalid(
                &format!("samples[{i}]"),
                "non-finite",
                "every sample must be finite",
            ));
        }
        if i > 0 && *t < samples[i - 1].0 {
            return Err(RenderError::invalid(
                &format!("samples[{i}].t_s"),
                t,
                &format!("times must not decrease (previous {})", samples[i - 1].0),
            ));
        }
    }
    if samples[samples.len() - 1].0 <= samples[0].0 {
        return Err(RenderError::empty(
            "light samples",
            "span no time: the last sample is not after the first",
        ));
    }
    Ok(())
}

/// The light's position at time `t` (linear between samples) and whether it is on then (the flag
/// of the step being flown, i.e. of the next sample).
fn position_at(samples: &[(f64, Point3<f64>, bool)], t: f64) -> (Point3<f64>, bool) {
    let i = samples.partition_point(|s| s.0 <= t);
    if i == 0 {
        return (samples[0].1, samples[0].2);
    }
    if i >= samples.len() {
        let last = samples[samples.len() - 1];
        return (last.1, last.2);
    }
    let (a, b) = (samples[i - 1], samples[i]);
    let f = if b.0 > a.0 { (t - a.0) / (b.0 - a.0) } else { 1.0 };
    (a.1 + (b.1 - a.1) * f, b.2)
}

/// Writes the animation as a looping GIF at true timing: each frame shows for 1/fps s (rounded to
/// GIF's centiseconds; 20 fps and 25 fps are exact). Frames are rendered and written one at a time.
/// One global 256-colour palette (NeuQuant over a few frames that hold the whole trail) serves all
/// frames, so colours do not flicker between frames.
pub fn write_gif(
    samples: &[(f64, Point3<f64>, bool)],
    opts: &AnimationOptions,
    writer: impl Write,
) -> Result<(), RenderError> {
    let animation = Animation::new(samples, opts)?;
    if opts.exposure.width_px > u16::MAX as u32 || opts.exposure.height_px > u16::MAX as u32 {
        return Err(RenderError::invalid("width_px", opts.exposure.width_px, "too large for a GIF"));
    }
    let (w, h) = (opts.exposure.width_px as u16, opts.exposure.height_px as u16);
    let n = animation.frame_count();

    // The palette: learnt from frames spread over the animation (the trail at several ages and the
    // head on and off), subsampled, plus the exact background.
    let mut training: Vec<u8> = Vec::new();
    for k in [n / 4, n / 2, 3 * n / 4, n - 1] {
        let frame = animation.frame(k)?;
        training.extend(frame.data().chunks_exact(4).step_by(3).flat_map(|px| px.iter().copied()));
    }
    let [br, bg, bb] = opts.exposure.background;
    for _ in 0..64 {
        training.extend_from_slice(&[br, bg, bb, 255]);
    }
    let quant = color_quant::NeuQuant::new(10, 256, &training);
    let palette = quant.color_map_rgb();
    let mut cache: Vec<u16> = vec![u16::MAX; 1 << 15];
    let mut index_of = |r: u8, g: u8, b: u8| -> u8 {
        let key = ((r as usize >> 3) << 10) | ((g as usize >> 3) << 5) | (b as usize >> 3);
        if cache[key] == u16::MAX {
            cache[key] = quant.index_of(&[r, g, b, 255]) as u16;
        }
        cache[key] as u8
    };

    let image_err = |e: gif::EncodingError| RenderError::Image(e.to_string());
    let mut encoder = gif::Encoder::new(writer, w, h, &palette).map_err(image_err)?;
    encoder.set_repeat(gif::Repeat::Infinite).map_err(image_err)?;
    let delay_cs = (100.0 / opts.fps).round().max(1.0) as u16;
    for k in 0..n {
        let frame = animation.frame(k)?;
        // The pixmap is opaque (the background is), so premultiplied RGBA equals RGBA.
        let indices: Vec<u8> = frame.data().chunks_exact(4).map(|px| index_of(px[0], px[1], px[2])).collect();
        let mut gif_frame = gif::Frame::from_indexed_pixels(w, h, indices, None);
        gif_frame.delay = delay_cs;
        encoder.write_frame(&gif_frame).map_err(image_err)?;
    }
    Ok(())
}

/// Writes the animation as a looping APNG (animated PNG): lossless colours and exact timing, each
/// frame shown for 1/fps s (delay fps⁻¹ as a fraction; a non-integer fps is rounded to 1 ms).
/// Browsers and most image viewers play it; others show the first frame.
pub fn write_apng(
    samples: &[(f64, Point3<f64>, bool)],
    opts: &AnimationOptions,
    writer: impl Write,
) -> Result<(), RenderError> {
    let animation = Animation::new(samples, opts)?;
    let n = u32::try_from(animation.frame_count())
        .map_err(|_| RenderError::invalid("fps", opts.fps, "gives too many frames"))?;
    let image_err = |e: png::EncodingError| RenderError::Image(e.to_string());
    let mut encoder = png::Encoder::new(writer, opts.exposure.width_px, opts.exposure.height_px);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_animated(n, 0).map_err(image_err)?;
    let (num, den) = if (opts.fps - opts.fps.round()).abs() < 1e-9 {
        (1u16, opts.fps.round() as u16)
    } else {
        ((1000.0 / opts.fps).round() as u16, 1000u16)
    };
    encoder.set_frame_delay(num, den).map_err(image_err)?;
    let mut png_writer = encoder.write_header().map_err(image_err)?;
    for k in 0..animation.frame_count() {
        let frame = animation.frame(k)?;
        // Opaque pixmap: premultiplied RGBA equals RGBA; drop alpha.
        let rgb: Vec<u8> = frame.data().chunks_exact(4).flat_map(|px| [px[0], px[1], px[2]]).collect();
        png_writer.write_image_data(&rgb).map_err(image_err)?;
    }
    png_writer.finish().map_err(image_err)
}
