//! Long-exposure pictures: what a viewer of the illumination sees. (Animations of the light moving
//! are the `animation` module's; it draws its frames with the strokes here.)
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

pub(crate) fn background(opts: &LongExposureOptions) -> Result<Pixmap, RenderError> {
    let mut pixmap = Pixmap::new(opts.width_px, opts.height_px)
        .ok_or_else(|| RenderError::invalid("width_px", opts.width_px, "cannot allocate the image"))?;
    let [r, g, b] = opts.background;
    pixmap.fill(Color::from_rgba8(r, g, b, 255));
    Ok(pixmap)
}

/// The lit runs as pixel polylines: each maximal sequence of lit steps, starting at the sample
/// before its first lit sample. A lit sample with no predecessor is a run of one point (a dot).
pub(crate) fn lit_runs(points: &[(Point3<f64>, bool)], map: &PlaneMap) -> Vec<Vec<(f32, f32)>> {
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
pub(crate) fn draw_trail(
    pixmap: &mut Pixmap,
    runs: &[Vec<(f32, f32)>],
    opts: &LongExposureOptions,
    intensity: f64,
) {
    draw_trail_capped(pixmap, runs, opts, intensity, LineCap::Round);
}

/// [`draw_trail`] with a chosen line cap: butt caps where pieces of one trail meet end to end (the
/// animation's age levels), so their ends do not add up into bright dots.
pub(crate) fn draw_trail_capped(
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
