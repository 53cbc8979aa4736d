//! Long-exposure pictures and animations: what a viewer of the illumination sees.
//!
//! The light's positions come as samples `(point, led_on)` in flight order. The light is on during
//! the step that *ends* at a sample whose flag is on: a trajectory's LED is on while it moves
//! towards a setpoint of a lit fragment (so each stroke starts at its first point, which the previous
//! fragment reached), and a flight log's `led` column says what the LED did up to that row.
//!
//! Each picture fits the letter's x–z plane into the image with equal scale on both axes (or a box
//! given in the options, so two pictures share a frame). The trail is stroked with tiny-skia in
//! layers: wide faint strokes added on top of each other (additive blending, like light on a
//! sensor) for the glow, then the LED's colour as the core and a whiter centre line.
//!
//! Samples either carry an on/off flag (drawn in the options' `color`: [`long_exposure`]) or the
//! [`LedCommand`] in effect ([`long_exposure_led`]): each step is then drawn in its command's
//! colour with its brightness scaling the light (exposure is linear in intensity), so a letter
//! whose fragments had different colours shows them.

use std::io::Write;

use fls_core::flight_log::{FlightRow, Phase};
use fls_core::vehicle::LedCommand;
use fls_core::Trajectory;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use tiny_skia::{BlendMode, Color, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::svg::{Bounds, PlaneMap};
use crate::RenderError;

/// How a long exposure (and each animation frame) is drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LongExposureOptions {
    /// Image width, pixels (default 480; 16…8192).
    pub width_px: u32,
    /// Image height, pixels (default 640; 16…8192).
    pub height_px: u32,
    /// Free border around the letter, pixels (default 40).
    pub margin_px: f64,
    /// The LED's colour, RGB (default warm orange `#FFA500`, the lit colour of the figures).
    pub color: [u8; 3],
    /// The background, RGB (default black).
    pub background: [u8; 3],
    /// Width of the trail's bright core, pixels (default 4).
    pub core_width_px: f64,
    /// Full width of the glow around the core, pixels (default 22; ≥ the core width).
    pub glow_width_px: f64,
    /// Brightness of the glow, 0…1 (default 0.5; 0 draws no glow).
    pub glow_strength: f64,
    /// The letter-frame box to show (metres); `None` fits the samples.
    pub bounds: Option<Bounds>,
}

impl Default for LongExposureOptions {
    fn default() -> Self {
        LongExposureOptions {
            width_px: 480,
            height_px: 640,
            margin_px: 40.0,
            color: [0xFF, 0xA5, 0x00],
            background: [0, 0, 0],
            core_width_px: 4.0,
            glow_width_px: 22.0,
            glow_strength: 0.5,
            bounds: None,
        }
    }
}

impl LongExposureOptions {
    /// A picture of `width_px` × `height_px` with a trail of core width `core_width_px` in a glow
    /// `glow_width_px` wide and `glow_strength` bright, the other fields at their defaults. The
    /// margin is 40 px around a picture of the default size, an eighth of the short side around a
    /// smaller one; a glow no wider than the core is no glow.
    pub fn picture(
        width_px: u32,
        height_px: u32,
        core_width_px: f64,
        glow_width_px: f64,
        glow_strength: f64,
    ) -> Self {
        LongExposureOptions {
            width_px,
            height_px,
            margin_px: (width_px.min(height_px) as f64 / 8.0).min(40.0),
            core_width_px,
            glow_width_px: glow_width_px.max(core_width_px),
            glow_strength: if glow_width_px <= core_width_px { 0.0 } else { glow_strength },
            ..LongExposureOptions::default()
        }
    }

    /// Checks every field; the error names the field, its value and the allowed range.
    pub fn validate(&self) -> Result<(), RenderError> {
        for (field, v) in [("width_px", self.width_px), ("height_px", self.height_px)] {
            if !(16..=8192).contains(&v) {
                return Err(RenderError::invalid(field, v, "must be between 16 and 8192 pixels"));
            }
        }
        let min_side = self.width_px.min(self.height_px) as f64;
        if !(self.margin_px.is_finite() && self.margin_px >= 0.0 && 2.0 * self.margin_px < min_side) {
            return Err(RenderError::invalid(
                "margin_px",
                self.margin_px,
                "must be ≥ 0 and leave room for the picture",
            ));
        }
        if !(self.core_width_px.is_finite() && self.core_width_px > 0.0 && self.core_width_px <= 200.0) {
            return Err(RenderError::invalid(
                "core_width_px",
                self.core_width_px,
                "must be in (0, 200] pixels",
            ));
        }
        if !(self.glow_width_px.is_finite()
            && self.glow_width_px >= self.core_width_px
            && self.glow_width_px <= 400.0)
        {
            return Err(RenderError::invalid(
                "glow_width_px",
                self.glow_width_px,
                "must be at least core_width_px and at most 400 pixels",
            ));
        }
        if !(self.glow_strength.is_finite() && (0.0..=1.0).contains(&self.glow_strength)) {
            return Err(RenderError::invalid("glow_strength", self.glow_strength, "must be in [0, 1]"));
        }
        if let Some(b) = self.bounds {
            if ![b.x0, b.x1, b.z0, b.z1].iter().all(|v| v.is_finite()) || b.x1 < b.x0 || b.z1 < b.z0 {
                return Err(RenderError::invalid(
                    "bounds",
                    format!("{b:?}"),
                    "must be finite with x0 ≤ x1 and z0 ≤ z1",
                ));
            }
        }
        Ok(())
    }

    /// The pixel mapping these options give for `points`.
    pub fn layout(&self, points: &[Point3<f64>]) -> PlaneMap {
        let bounds = self.bounds.or_else(|| Bounds::of(points.iter())).unwrap_or(Bounds {
            x0: -0.2,
            x1: 0.2,
            z0: 0.0,
            z1: 0.6,
        });
        let m = self.margin_px;
        PlaneMap::fit(bounds, m, m, self.width_px as f64 - 2.0 * m, self.height_px as f64 - 2.0 * m)
    }
}

/// Timed light samples: `(t_s, position, led_on)` in time order (letter frame, m).
pub type TimedLight = Vec<(f64, Point3<f64>, bool)>;

/// The light samples of a trajectory: `start_position`, then every setpoint, each flagged with its
/// fragment's state (lit = on). The start takes the first fragment's state.
pub fn trajectory_light(trajectory: &Trajectory) -> Vec<(Point3<f64>, bool)> {
    let first_lit = trajectory.fragments.first().is_some_and(|f| f.state.is_lit());
    std::iter::once((trajectory.start_position, first_lit))
        .chain(trajectory.setpoints().map(|sp| (sp.position, sp.state.is_lit())))
        .collect()
}

/// As [`trajectory_light`] with the due time of each sample (s): the start at 0, setpoint k at k·τ.
pub fn trajectory_light_timed(trajectory: &Trajectory) -> TimedLight {
    let first_lit = trajectory.fragments.first().is_some_and(|f| f.state.is_lit());
    std::iter::once((0.0, trajectory.start_position, first_lit))
        .chain(trajectory.setpoints().map(|sp| (sp.t_s, sp.position, sp.state.is_lit())))
        .collect()
}

/// The light samples of a flight log: the true position and `led` of the rows in phase
/// `trajectory`, of one pass (`Some(n)`, 1-based) or of all passes (`None`), with their times (s).
pub fn flight_light_timed(rows: &[FlightRow], pass: Option<u32>) -> TimedLight {
    rows.iter()
        .filter(|r| r.phase == Phase::Trajectory && (pass.is_none() || pass == Some(r.pass)))
        .map(|r| (r.t_s, r.position(), r.led != 0))
        .collect()
}

/// [`flight_light_timed`] without the times.
pub fn flight_light(rows: &[FlightRow], pass: Option<u32>) -> Vec<(Point3<f64>, bool)> {
    flight_light_timed(rows, pass).into_iter().map(|(_, p, on)| (p, on)).collect()
}

/// As [`flight_light`] with the LED command in effect at each row (`leds[i]` for `rows[i]`, e.g.
/// the mission report's per-row commands): a row with `led` 1 shows its command's colour and
/// brightness, a row with `led` 0 is off whatever the command says.
///
/// # Errors
/// [`RenderError::InvalidOption`] when `leds` and `rows` differ in length.
pub fn flight_light_led(
    rows: &[FlightRow],
    leds: &[LedCommand],
    pass: Option<u32>,
) -> Result<Vec<(Point3<f64>, LedCommand)>, RenderError> {
    if leds.len() != rows.len() {
        return Err(RenderError::invalid(
            "leds",
            leds.len(),
            &format!("must hold one LED command per flight-log row ({} rows)", rows.len()),
        ));
    }
    Ok(rows
        .iter()
        .zip(leds)
        .filter(|(r, _)| r.phase == Phase::Trajectory && (pass.is_none() || pass == Some(r.pass)))
        .map(|(r, cmd)| {
            (r.position(), if r.led != 0 { LedCommand { on: true, ..*cmd } } else { LedCommand::OFF })
        })
        .collect())
}

/// A drawn long exposure and where it put the letter.
#[derive(Debug, Clone)]
pub struct LongExposure {
    /// The picture.
    pub pixmap: Pixmap,
    /// Letter frame (x, z) → pixels.
    pub map: PlaneMap,
}

/// Draws the long exposure of `points` in the options' colour (see the module docs for which steps
/// are lit).
pub fn long_exposure(
    points: &[(Point3<f64>, bool)],
    opts: &LongExposureOptions,
) -> Result<LongExposure, RenderError> {
    let on = LedCommand { on: true, rgb: opts.color, brightness: 1.0 };
    let styled: Vec<(Point3<f64>, LedCommand)> =
        points.iter().map(|&(p, lit)| (p, if lit { on } else { LedCommand::OFF })).collect();
    long_exposure_led(&styled, opts)
}

/// Draws the long exposure of `points`, each lit step in the colour and brightness of the command
/// at the sample that ends it (the options' `color` is not used). A brightness of 0 draws nothing.
pub fn long_exposure_led(
    points: &[(Point3<f64>, LedCommand)],
    opts: &LongExposureOptions,
) -> Result<LongExposure, RenderError> {
    opts.validate()?;
    if let Some((i, _)) = points.iter().enumerate().find(|(_, (p, _))| !(p.x.is_finite() && p.z.is_finite()))
    {
        return Err(RenderError::invalid(
            &format!("points[{i}]"),
            "non-finite",
            "every sample must be finite",
        ));
    }
    if !points.iter().any(|(_, c)| c.on) {
        return Err(RenderError::empty("light samples", "have no sample with the LED on: nothing to expose"));
    }
    if let Some((i, (_, c))) = points
        .iter()
        .enumerate()
        .find(|(_, (_, c))| !(c.brightness.is_finite() && (0.0..=1.0).contains(&c.brightness)))
    {
        return Err(RenderError::invalid(
            &format!("points[{i}].brightness"),
            c.brightness,
            "must be in [0, 1]",
        ));
    }
    let all: Vec<Point3<f64>> = points.iter().map(|(p, _)| *p).collect();
    let map = opts.layout(&all);
    let mut pixmap = background(opts)?;
    // One drawing per style, in order of first appearance.
    let mut styles: Vec<([u8; 3], f32)> = Vec::new();
    let runs = styled_runs(points, &map);
    for (cmd, _) in &runs {
        if !styles.contains(&(cmd.rgb, cmd.brightness)) {
            styles.push((cmd.rgb, cmd.brightness));
        }
    }
    for (rgb, brightness) in styles {
        let same: Vec<Vec<(f32, f32)>> = runs
            .iter()
            .filter(|(c, _)| (c.rgb, c.brightness) == (rgb, brightness))
            .map(|(_, run)| run.clone())
            .collect();
        let style = LongExposureOptions { color: rgb, ..opts.clone() };
        draw_trail(&mut pixmap, &same, &style, f64::from(brightness));
    }
    Ok(LongExposure { pixmap, map })
}

/// [`long_exposure_led`] as PNG bytes.
pub fn long_exposure_led_png(
    points: &[(Point3<f64>, LedCommand)],
    opts: &LongExposureOptions,
) -> Result<Vec<u8>, RenderError> {
    crate::raster::encode_png(&long_exposure_led(points, opts)?.pixmap)
}

/// [`long_exposure`] as PNG bytes.
pub fn long_exposure_png(
    points: &[(Point3<f64>, bool)],
    opts: &LongExposureOptions,
) -> Result<Vec<u8>, RenderError> {
    crate::raster::encode_png(&long_exposure(points, opts)?.pixmap)
}

fn background(opts: &LongExposureOptions) -> Result<Pixmap, RenderError> {
    let mut pixmap = Pixmap::new(opts.width_px, opts.height_px)
        .ok_or_else(|| RenderError::invalid("width_px", opts.width_px, "cannot allocate the image"))?;
    let [r, g, b] = opts.background;
    pixmap.fill(Color::from_rgba8(r, g, b, 255));
    Ok(pixmap)
}

/// The lit runs as pixel polylines: each maximal sequence of lit steps, starting at the sample
/// before its first lit sample. A lit sample with no predecessor is a run of one point (a dot).
fn lit_runs(points: &[(Point3<f64>, bool)], map: &PlaneMap) -> Vec<Vec<(f32, f32)>> {
    let mut runs: Vec<Vec<(f32, f32)>> = Vec::new();
    let mut current: Vec<(f32, f32)> = Vec::new();
    let px = |p: &Point3<f64>| {
        let (x, y) = map.px(p);
        (x as f32, y as f32)
    };
    for (i, (p, on)) in points.iter().enumerate() {
        if *on {
            if current.is_empty() {
                let start = if i > 0 { &points[i - 1].0 } else { p };
                current.push(px(start));
            }
            current.push(px(p));
        } else if !current.is_empty() {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    runs
}

/// As [`lit_runs`], with a run also ending where the command changes (the next run starts where it
/// ended): each run with the command its steps were lit by.
fn styled_runs(points: &[(Point3<f64>, LedCommand)], map: &PlaneMap) -> Vec<(LedCommand, Vec<(f32, f32)>)> {
    let mut runs: Vec<(LedCommand, Vec<(f32, f32)>)> = Vec::new();
    let mut current: Option<(LedCommand, Vec<(f32, f32)>)> = None;
    let px = |p: &Point3<f64>| {
        let (x, y) = map.px(p);
        (x as f32, y as f32)
    };
    for (i, (p, cmd)) in points.iter().enumerate() {
        let same = current.as_ref().is_some_and(|(c, _)| cmd.on && c == cmd);
        if !same {
            runs.extend(current.take());
            if cmd.on {
                let start = if i > 0 { &points[i - 1].0 } else { p };
                current = Some((*cmd, vec![px(start)]));
            }
        }
        if let Some((_, run)) = current.as_mut() {
            run.push(px(p));
        }
    }
    runs.extend(current);
    runs
}

fn path_of(run: &[(f32, f32)]) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    let (x0, y0) = *run.first()?;
    pb.move_to(x0, y0);
    if run.len() == 1 {
        // A dot: a zero-length line with round caps.
        pb.line_to(x0 + 0.01, y0);
    }
    for &(x, y) in &run[1..] {
        pb.line_to(x, y);
    }
    pb.finish()
}

/// Strokes the runs: glow layers (additive), then the core and a whiter centre; `intensity` (0…1)
/// dims the whole trail (the animation's fading).
fn draw_trail(pixmap: &mut Pixmap, runs: &[Vec<(f32, f32)>], opts: &LongExposureOptions, intensity: f64) {
    draw_trail_capped(pixmap, runs, opts, intensity, LineCap::Round);
}

/// [`draw_trail`] with a chosen line cap: butt caps where pieces of one trail meet end to end (the
/// animation's age levels), so their ends do not add up into bright dots.
fn draw_trail_capped(
    pixmap: &mut Pixmap,
    runs: &[Vec<(f32, f32)>],
    opts: &LongExposureOptions,
    intensity: f64,
    cap: LineCap,
) {
    let [r, g, b] = opts.color;
    let scaled = |k: f64| {
        let k = k.clamp(0.0, 1.0);
        Color::from_rgba8((r as f64 * k) as u8, (g as f64 * k) as u8, (b as f64 * k) as u8, 255)
    };
    let paths: Vec<tiny_skia::Path> = runs.iter().filter_map(|r| path_of(r)).collect();
    let stroke_with = |pixmap: &mut Pixmap, width: f64, color: Color, blend: BlendMode| {
        let mut paint = Paint::default();
        paint.set_color(color);
        paint.blend_mode = blend;
        paint.anti_alias = true;
        let stroke =
            Stroke { width: width as f32, line_cap: cap, line_join: LineJoin::Round, ..Stroke::default() };
        for path in &paths {
            pixmap.stroke_path(path, &paint, &stroke, Transform::identity(), None);
        }
    };
    // Glow: LAYERS strokes from the full glow width down to the core width; where they stack,
    // the light adds up to `glow_strength` at the core's edge and falls off outwards.
    const LAYERS: usize = 6;
    if opts.glow_strength > 0.0 && opts.glow_width_px > opts.core_width_px {
        for i in 0..LAYERS {
            let f = i as f64 / LAYERS as f64;
            let width = opts.glow_width_px - f * (opts.glow_width_px - opts.core_width_px);
            stroke_with(
                pixmap,
                width,
                scaled(opts.glow_strength * intensity / LAYERS as f64),
                BlendMode::Plus,
            );
        }
    }
    stroke_with(pixmap, opts.core_width_px, scaled(intensity), BlendMode::Plus);
    // The centre of a bright light saturates towards white on a sensor.
    let white = |k: f64| {
        let mix = |c: u8| ((c as f64 + (255.0 - c as f64) * 0.4) * k.clamp(0.0, 1.0)) as u8;
        Color::from_rgba8(mix(r), mix(g), mix(b), 255)
    };
    stroke_with(pixmap, opts.core_width_px * 0.4, white(intensity), BlendMode::Lighten);
}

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
