//! What to plan and with which settings: the letters or a strokes file's shape, the planner's
//! settings, and the paper's per-letter choice of speed and acceleration (its Table 1).

use std::path::PathBuf;

use fls_mopl::letters::{self, Shape};
use fls_mopl::text;
use fls_mopl::{plan_shape_with, PathOptions, Plan, PlannerSettings, Profile};

use crate::error::{LabError, Result};

/// The paper's Table 1 (§5): per letter, the illumination duration (s) and Δ_Traj (mm) it measured.
pub const PAPER_TABLE_1: [(&str, f64, f64); 4] =
    [("S", 7.0, 51.0), ("E", 25.0, 42.0), ("O", 8.0, 56.0), ("N", 18.0, 46.0)];

/// The paper's per-letter speed and acceleration: S and O at 0.25 m/s and constant speed, every
/// other letter 0.75 m/s with 0.1 m/s² (its §5; the speeds we use without `--speed`/`--accel`).
pub fn paper_speed_accel(name: &str) -> (f64, f64) {
    if matches!(name, "S" | "O") {
        (0.25, 0.0)
    } else {
        DEFAULT_SPEED_ACCEL
    }
}

/// Speed (m/s) and acceleration (m/s²) when nothing else is asked: the planner's defaults.
pub const DEFAULT_SPEED_ACCEL: (f64, f64) = (0.75, 0.1);

/// A planning request: the settings of `fls plan` and `fls illuminate` (their flags, without the
/// command line).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanRequest {
    /// Setpoints per second (τ = 1/fps), Hz.
    pub fps: f64,
    /// Maximum speed along the path, m/s [default: see `speed_for`].
    pub speed_mps: Option<f64>,
    /// Acceleration and deceleration, m/s², 0 = constant speed [default: see `speed_for`].
    pub accel_mps2: Option<f64>,
    /// Letter width, m.
    pub width_m: f64,
    /// Letter height, m.
    pub height_m: f64,
    /// Sampling profile [default: exact].
    pub profile: Option<Profile>,
    /// A strokes file to plan instead of the built-in letters (its shape is named by the text).
    pub strokes: Option<PathBuf>,
    /// A text to plan as one drawing (`--text`): the paper's capitals and the font's glyphs on one
    /// baseline, `height_m` the capital height.
    pub text: Option<String>,
    /// A Hershey font file (JHF) for the text's non-capitals [default: futural, built in].
    pub font: Option<PathBuf>,
    /// Extra space after each glyph of a text, m.
    pub spacing_m: f64,
    /// An SVG drawing to plan instead of letters, scaled into width × height (its shape is named by
    /// the file's stem; the text is not used). `fls_mopl::drawing` says how it is drawn.
    pub drawing: Option<PathBuf>,
    /// For constant-speed letters: a return tangent to the strokes.
    pub smooth_return: bool,
    /// Write each setpoint's acceleration for the reference profile too.
    pub feed_forward: bool,
    /// Constant-speed strokes of the reference profile sampled evenly along their length.
    pub even_spacing: bool,
}

impl Default for PlanRequest {
    fn default() -> Self {
        PlanRequest {
            fps: 30.0,
            speed_mps: None,
            accel_mps2: None,
            width_m: 0.4,
            height_m: 0.6,
            profile: None,
            strokes: None,
            text: None,
            font: None,
            spacing_m: 0.0,
            drawing: None,
            smooth_return: false,
            feed_forward: false,
            even_spacing: false,
        }
    }
}

impl PlanRequest {
    /// The settings for one letter: the request's speed and acceleration when given, else the
    /// defaults (0.75 m/s, 0.1 m/s²), or with `paper_defaults` the paper's per-letter choice
    /// ([`paper_speed_accel`]).
    pub fn settings_for(&self, name: &str, paper_defaults: bool) -> PlannerSettings {
        let (speed, accel) = if paper_defaults { paper_speed_accel(name) } else { DEFAULT_SPEED_ACCEL };
        PlannerSettings {
            fps: self.fps,
            speed_mps: self.speed_mps.unwrap_or(speed),
            accel_mps2: self.accel_mps2.unwrap_or(accel),
            width_m: self.width_m,
            height_m: self.height_m,
            profile: self.profile.unwrap_or(Profile::Exact),
        }
    }

    /// Whether neither speed nor acceleration is given (so `fls illuminate` uses the paper's).
    pub fn paper_defaults(&self) -> bool {
        self.speed_mps.is_none() && self.accel_mps2.is_none()
    }

    /// The shapes named by `text`: built-in letters, or the strokes file's shape called `text`; or
    /// the drawing's shape.
    pub fn shapes(&self, text: &str) -> Result<Vec<Shape>> {
        if let Some(t) = &self.text {
            return Ok(vec![self.text_shape(t, text)?]);
        }
        if let Some(path) = &self.drawing {
            return self.drawing_shape(path).map(|shape| vec![shape]);
        }
        if text.is_empty() && self.strokes.is_none() {
            return Err(LabError::bad_input(
                "nothing to plan: the letters are empty (give them as LETTERS, or --text TEXT, or --drawing FILE.svg)",
            ));
        }
        match &self.strokes {
            Some(path) => {
                if text.is_empty() {
                    return Err(LabError::bad_input("TEXT is empty: name the shape of the strokes file (e.g. `fls plan LOGO --strokes logo.json`)"));
                }
                let body = fls_core::files::read_input_string(path)
                    .map_err(|e| crate::files::cannot_read("--strokes", path, e))?;
                let shape = letters::parse_strokes(&body, text, &format!("--strokes {}", path.display()))
                    .map_err(|e| LabError::bad_input(e.to_string()))?;
                Ok(vec![shape])
            }
            None => letters::shapes_for_text(text).map_err(|e| LabError::bad_input(e.to_string())),
        }
    }

    /// `--text`'s one drawing: a single capital is the paper's letter itself (planned exactly as
    /// `fls plan L`); any other text is laid out with the font.
    fn text_shape(&self, t: &str, letters: &str) -> Result<Shape> {
        let bad = |m: String| LabError::bad_input(m);
        if !letters.is_empty() {
            return Err(bad(format!("--text {t:?} and the letters {letters:?}: give one of them")));
        }
        if self.strokes.is_some() || self.drawing.is_some() {
            return Err(bad("--text with --strokes or --drawing: give one of them".into()));
        }
        let mut chars = t.chars();
        if let (Some(c), None) = (chars.next(), chars.next()) {
            if c.is_ascii_uppercase() {
                return letters::builtin(c).map_err(|e| bad(e.to_string()));
            }
        }
        let owned;
        let font = match &self.font {
            None => text::Font::futural(),
            Some(path) => {
                let body = fls_core::files::read_input_string(path)
                    .map_err(|e| crate::files::cannot_read("--font", path, e))?;
                let name = path.file_stem().map_or("font".into(), |s| s.to_string_lossy().into_owned());
                owned = text::Font::parse_jhf(&body, &name)
                    .map_err(|e| bad(format!("--font {}: {e}", path.display())))?;
                &owned
            }
        };
        let layout = text::TextLayout {
            height_m: self.height_m,
            capital_width_m: self.width_m,
            spacing_m: self.spacing_m,
        };
        Ok(text::layout(t, font, &layout).map_err(|e| bad(e.to_string()))?.shape)
    }

    /// The shape of the SVG drawing at `path`, named by its file stem.
    fn drawing_shape(&self, path: &std::path::Path) -> Result<Shape> {
        let what = format!("--drawing {}", path.display());
        if self.strokes.is_some() {
            return Err(LabError::bad_input(format!("{what} with --strokes: plan one of them")));
        }
        let body =
            fls_core::files::read_input(path).map_err(|e| crate::files::cannot_read("--drawing", path, e))?;
        let name = path.file_stem().map_or_else(|| "drawing".into(), |s| s.to_string_lossy().into_owned());
        fls_mopl::drawing::shape_from_svg(&body, &name, &what, self.width_m, self.height_m)
            .map_err(|e| LabError::bad_input(e.to_string()))
    }

    /// Warnings about the shapes as given (a strokes file whose shape is flat in the design frame).
    pub fn warnings(&self, shapes: &[Shape]) -> Vec<String> {
        let Some(path) = &self.strokes else { return Vec::new() };
        shapes
            .iter()
            .filter_map(letters::flatness_warning)
            .map(|w| format!("--strokes {}: {w}", path.display()))
            .collect()
    }

    /// Plans every shape, failing before anything is written if any input is bad (the first bad
    /// shape in order names the problem). The shapes are planned side by side on the machine's
    /// cores ([`map_in_parallel`]): each plan depends on its shape and the settings alone.
    pub fn plan(&self, shapes: &[Shape], paper_defaults: bool) -> Result<Vec<Plan>> {
        map_in_parallel(
            shapes,
            || (),
            |(), shape| {
                let settings = self.settings_for(&shape.name, paper_defaults);
                let options = PathOptions {
                    smooth_return: self.smooth_return && settings.accel_mps2 == 0.0,
                    even_spacing: self.even_spacing,
                };
                let mut plan = plan_shape_with(shape, &settings, &options)
                    .map_err(|e| LabError::bad_input(e.to_string()))?;
                if self.feed_forward {
                    plan.trajectory.derive_accelerations();
                }
                Ok(plan)
            },
        )
        .into_iter()
        .collect()
    }
}

/// `f` applied to every item, the results in the items' order, on up to as many threads as the
/// machine has cores (the calling thread one of them; one item, or one core, runs it in place).
/// Each thread takes the next item not yet taken, so letters of different lengths share the
/// threads evenly, and keeps one `state` from `init` for all of its items (a buffer to reuse).
/// The results are what running `f` on the items one after the other would give whenever `f`
/// depends on its item alone, as planning and writing a letter do; a panic in `f` is passed on.
pub fn map_in_parallel<T: Sync, S, R: Send>(
    items: &[T],
    init: impl Fn() -> S + Sync,
    f: impl Fn(&mut S, &T) -> R + Sync,
) -> Vec<R> {
    let threads = if items.len() < 2 {
        1
    } else {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get).min(items.len())
    };
    if threads == 1 {
        let mut state = init();
        return items.iter().map(|item| f(&mut state, item)).collect();
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let work = || {
        let mut state = init();
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let Some(item) = items.get(i) else { return done };
            done.push((i, f(&mut state, item)));
        }
    };
    let mut done: Vec<(usize, R)> = std::thread::scope(|scope| {
        let helpers: Vec<_> = (1..threads).map(|_| scope.spawn(work)).collect();
        let mut done = work();
        for helper in helpers {
            match helper.join() {
                Ok(theirs) => done.extend(theirs),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        done
    });
    done.sort_unstable_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, r)| r).collect()
}

/// `fls plan --fls K` (K ≥ 2): `plan`'s drawing shared among K FLSs on one clock (the planner's
/// split search, checked for separation over the whole timed plan), the same settings and path
/// options as the one-FLS plan.
pub fn plan_fleet(
    request: &PlanRequest,
    shape: &Shape,
    plan: &Plan,
    k: usize,
    rules: &fls_mopl::fleet::SeparationRules,
) -> Result<fls_mopl::fleet::FleetPlan> {
    let options = PathOptions { smooth_return: false, even_spacing: request.even_spacing };
    let opts = fls_mopl::fleet::FleetOptions::with_rules(k, rules);
    let mut fleet = fls_mopl::fleet::plan_fleet(shape, &plan.settings, &options, &opts)
        .map_err(|e| LabError::bad_input(e.to_string()))?;
    if request.feed_forward {
        for d in &mut fleet.drones {
            d.trajectory.derive_accelerations();
        }
    }
    Ok(fleet)
}

/// `fls plan --fls K`: every plan's fleet, written under `out` when given (`out/fls-<i>/…` for one
/// plan, `out/<name>/fls-<i>/…` for several); one table row each ([`fleet_row`]).
pub fn fleets(
    request: &PlanRequest,
    shapes: &[Shape],
    plans: &[Plan],
    k: crate::FlsCount,
    rules: &fls_mopl::fleet::SeparationRules,
    out: Option<&std::path::Path>,
    format: PlanFormat,
) -> Result<Vec<String>> {
    let k = k.0.ok_or_else(|| {
        LabError::bad_input("--fls auto is for fls illuminate (it counts the flight's passes); give K")
    })?;
    let mut rows = Vec::new();
    for (plan, shape) in plans.iter().zip(shapes) {
        let fleet = plan_fleet(request, shape, plan, k, rules)?;
        let dir = out.map(|o| {
            if plans.len() > 1 {
                o.join(crate::files::folder_name(&plan.name))
            } else {
                o.to_path_buf()
            }
        });
        let written = dir.map(|d| write_fleet(&fleet, format, &d)).transpose()?.unwrap_or_default();
        rows.push(fleet_row(&fleet, &written));
    }
    Ok(rows)
}

/// Writes each FLS's trajectory of `fleet` as `dir/fls-<i>/trajectory.<ext>` (the layout of `fls
/// illuminate --fls K`), atomically; returns the files.
pub fn write_fleet(
    fleet: &fls_mopl::fleet::FleetPlan,
    format: PlanFormat,
    dir: &std::path::Path,
) -> Result<Vec<std::path::PathBuf>> {
    use crate::error::StepContext;
    let mut written = Vec::new();
    for d in &fleet.drones {
        let sub = dir.join(format!("fls-{}", d.index));
        std::fs::create_dir_all(&sub).step(|| format!("creating the folder {}", sub.display()))?;
        let path = sub.join(format!("trajectory.{}", format.extension()));
        let mut buf = Vec::with_capacity(64 * 1024);
        match format {
            PlanFormat::Csv => d.trajectory.write_csv(&mut buf)?,
            PlanFormat::Reference => d.trajectory.write_reference_json(&mut buf)?,
            other => {
                return Err(LabError::bad_input(format!(
                    "--fls with --format {other:?}: each FLS's trajectory is written as reference JSON or CSV"
                )))
            }
        }
        crate::files::write_atomic(&path, &buf)?;
        written.push(path);
    }
    Ok(written)
}

/// The row of `fls plan --fls K`'s table for a fleet: its FLSs, illumination against its lower
/// bound, and the closest approach.
pub fn fleet_row(fleet: &fls_mopl::fleet::FleetPlan, written: &[std::path::PathBuf]) -> String {
    let drawing = fleet.drones.iter().filter(|d| !d.pieces.is_empty()).count();
    format!(
        "{}: {} FLSs ({drawing} drawing), illumination {:.2} s (lower bound {:.2} s), closest {:.3} m; {} assignments searched, {} timed{}",
        fleet.letter,
        fleet.drones.len(),
        fleet.illumination_s,
        fleet.lower_bound_s,
        fleet.closest.distance_m,
        fleet.assignments,
        fleet.timed,
        if written.is_empty() {
            String::new()
        } else {
            format!("\n  {}", written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join("\n  "))
        }
    )
}

/// One row of `fls letters`: a character that can be planned, where its strokes come from and its
/// writing path's segment counts at the default size.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GlyphRow {
    /// The character.
    pub letter: String,
    /// `paper` (the paper's strokes, A–Z) or the font's name.
    pub source: String,
    /// The writing path's segments by state.
    #[serde(flatten)]
    pub counts: fls_mopl::SegmentCounts,
    /// Control points over all strokes.
    pub control_points: usize,
}

/// Every character `fls plan` and `--text` can draw (the space aside): the paper's 26 capitals,
/// then the default font's other printable ASCII glyphs.
pub fn glyph_rows() -> Result<Vec<GlyphRow>> {
    let bad = |e: fls_mopl::PlanError| LabError::Failed(e.to_string());
    let s = PlannerSettings::default();
    let mut rows = Vec::new();
    for c in letters::builtin_letters() {
        let strokes = letters::builtin(c).map_err(bad)?.scaled_strokes(s.width_m, s.height_m);
        rows.push(glyph_row(c, "paper", &strokes).map_err(bad)?);
    }
    let font = text::Font::futural();
    let layout = text::TextLayout { height_m: s.height_m, capital_width_m: s.width_m, spacing_m: 0.0 };
    for c in font.chars().filter(|c| c.is_ascii_graphic() && !c.is_ascii_uppercase()) {
        let glyph = text::layout(&c.to_string(), font, &layout).map_err(bad)?;
        rows.push(glyph_row(c, &font.name, &glyph.shape.strokes).map_err(bad)?);
    }
    Ok(rows)
}

fn glyph_row(
    c: char,
    source: &str,
    strokes: &[Vec<nalgebra::Point3<f64>>],
) -> std::result::Result<GlyphRow, fls_mopl::PlanError> {
    Ok(GlyphRow {
        letter: c.to_string(),
        source: source.to_string(),
        counts: fls_mopl::WritingPath::from_strokes(strokes)?.counts(),
        control_points: strokes.iter().map(Vec::len).sum(),
    })
}

/// A plan's file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanFormat {
    /// The reference trajectory JSON the original offboard controller flies.
    Reference,
    /// The reference animation JSON (each segment's whole smoothed path).
    Animation,
    /// One CSV row per setpoint.
    Csv,
    /// The figure of the writing path and trajectory (as the paper's Figures 2–3), SVG.
    Svg,
    /// The same figure, PNG.
    Png,
}

impl PlanFormat {
    /// The file extension of the format.
    pub fn extension(self) -> &'static str {
        match self {
            PlanFormat::Reference | PlanFormat::Animation => "json",
            PlanFormat::Csv => "csv",
            PlanFormat::Svg => "svg",
            PlanFormat::Png => "png",
        }
    }
}

/// Writes one plan in `format`, atomically (a temporary file renamed into place).
pub fn write_plan(plan: &Plan, format: PlanFormat, path: &std::path::Path) -> Result<()> {
    let mut buf = Vec::new();
    render_plan(plan, format, &mut buf)?;
    Ok(crate::files::write_atomic(path, &buf)?)
}

/// A plan's file in `format`, appended to `buf`.
fn render_plan(plan: &Plan, format: PlanFormat, buf: &mut Vec<u8>) -> Result<()> {
    match format {
        PlanFormat::Reference => plan.trajectory.append_reference_json(buf)?,
        PlanFormat::Animation => plan.animation().write_json(&mut *buf)?,
        PlanFormat::Csv => plan.trajectory.write_csv(&mut *buf)?,
        PlanFormat::Svg => buf.extend_from_slice(with_figure(plan, fls_render::plan::plan_svg).as_bytes()),
        PlanFormat::Png => buf.extend_from_slice(&with_figure(plan, fls_render::plan::plan_png)?),
    }
    Ok(())
}

/// `fls plan`'s files: every plan written to each of `outputs` (a file for one plan, a folder —
/// created — for several, [`plan_path`]), atomically, and each plan's row of the table
/// ([`table_row`], naming its files), in the plans' order. The plans are written side by side on
/// the machine's cores, each thread reusing one buffer for all its files; the bytes are
/// [`write_plan`]'s. The first failure in the plans' order is returned (files of other plans may
/// have been written by then).
pub fn write_plans(plans: &[Plan], outputs: &[(&std::path::Path, PlanFormat)]) -> Result<Vec<String>> {
    let many = plans.len() > 1;
    // Every file's path first, each output's folder created once (not once a plan).
    let mut files: Vec<Vec<(PlanFormat, std::path::PathBuf)>> = vec![Vec::new(); plans.len()];
    for &(out, format) in outputs {
        for (i, plan) in plans.iter().enumerate() {
            let path = if i == 0 || !many {
                plan_path(out, many, &plan.name, format.extension())?
            } else {
                out.join(format!("{}.{}", plan.name, format.extension()))
            };
            files[i].push((format, path));
        }
    }
    let jobs: Vec<(&Plan, &[(PlanFormat, std::path::PathBuf)])> =
        plans.iter().zip(&files).map(|(p, f)| (p, f.as_slice())).collect();
    map_in_parallel(&jobs, Vec::new, |buf, (plan, files)| {
        let mut written = Vec::with_capacity(files.len());
        for (format, path) in files.iter() {
            buf.clear();
            render_plan(plan, *format, buf)?;
            crate::files::write_atomic(path, buf)?;
            written.push(path.display().to_string());
        }
        Ok(table_row(plan, &written))
    })
    .into_iter()
    .collect()
}

/// The figure's title: the plan's name, size, motion and profile.
fn figure_title(plan: &Plan) -> String {
    let s = &plan.settings;
    let motion = if s.accel_mps2 > 0.0 {
        format!("≤ {} m/s, {} m/s²", s.speed_mps, s.accel_mps2)
    } else {
        format!("{} m/s constant", s.speed_mps)
    };
    format!("{} — {} × {} m, {motion}, {} profile", plan.name, s.width_m, s.height_m, s.profile.as_str())
}

/// `draw` applied to the plan's figure (its control points and segments centred as the
/// trajectory is).
fn with_figure<T>(plan: &Plan, draw: impl FnOnce(&fls_render::plan::PlanFigure) -> T) -> T {
    let title = figure_title(plan);
    let control_points = plan.centred_control_points();
    let segments = plan.centred_segments();
    draw(&fls_render::plan::PlanFigure {
        title: &title,
        control_points: &control_points,
        segments: &segments,
        trajectory: &plan.trajectory,
    })
}

/// Where one of several plans goes: `out` itself for a single plan (its folder created), or
/// `out/<name>.<ext>` when there are several or `out` is a folder.
pub fn plan_path(out: &std::path::Path, many: bool, name: &str, ext: &str) -> Result<std::path::PathBuf> {
    use crate::error::StepContext;
    if many || out.is_dir() {
        std::fs::create_dir_all(out).step(|| format!("creating the folder {}", out.display()))?;
        Ok(out.join(format!("{name}.{ext}")))
    } else {
        if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).step(|| format!("creating the folder {}", parent.display()))?;
        }
        Ok(out.to_path_buf())
    }
}

/// The header of the table `fls plan` prints, one [`table_row`] a plan below it.
pub const TABLE_HEADER: &str = "letter  lit  dark  return  setpoints  duration_s  lit_s   file";

/// A plan's row of the `fls plan` table: its segment counts, setpoints, durations and the files
/// written for it (`-` for none).
pub fn table_row(plan: &Plan, written: &[String]) -> String {
    let n = plan.path.counts();
    let t = &plan.trajectory;
    format!(
        "{:>6}  {:>3}  {:>4}  {:>6}  {:>9}  {:>10.2}  {:>5.2}   {}",
        plan.name,
        n.lit,
        n.dark,
        n.return_,
        t.setpoint_count(),
        t.duration_s(),
        t.lit_duration_s(),
        if written.is_empty() { "-".to_string() } else { written.join(", ") }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_row_lines_up_under_the_header() {
        let request = PlanRequest::default();
        #[allow(clippy::unwrap_used)]
        let plans = request.plan(&request.shapes("N").unwrap(), false).unwrap();
        let row = table_row(&plans[0], &[]);
        let n = plans[0].path.counts();
        assert!(row.starts_with(&format!("     N  {:>3}  {:>4}  {:>6}", n.lit, n.dark, n.return_)), "{row}");
        assert!(row.ends_with("   -"), "{row}");
        let header_file = TABLE_HEADER.find("file").unwrap_or(0);
        let written = table_row(&plans[0], &["N.json".into(), "N.svg".into()]);
        assert_eq!(written.find("N.json"), Some(header_file), "{written}");
        assert!(written.ends_with("N.json, N.svg"));
    }

    #[test]
    fn paper_settings_are_slow_and_constant_for_s_and_o_only() {
        let request = PlanRequest::default();
        for (name, speed, accel) in [("S", 0.25, 0.0), ("O", 0.25, 0.0), ("N", 0.75, 0.1), ("E", 0.75, 0.1)] {
            let s = request.settings_for(name, true);
            assert_eq!((s.speed_mps, s.accel_mps2), (speed, accel), "{name}");
        }
        // Without the paper's choice every letter gets the defaults; a given speed wins over both.
        assert_eq!(request.settings_for("S", false).speed_mps, 0.75);
        let fast = PlanRequest { speed_mps: Some(0.5), ..PlanRequest::default() };
        assert_eq!(fast.settings_for("S", true).speed_mps, 0.5);
        assert_eq!(fast.settings_for("S", true).accel_mps2, 0.0);
        assert!(!fast.paper_defaults());
    }

    #[test]
    fn one_plan_goes_to_the_path_and_several_into_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        let one = dir.path().join("sub/N.json");
        assert_eq!(plan_path(&one, false, "N", "json").unwrap(), one);
        assert!(dir.path().join("sub").is_dir());
        let many = dir.path().join("plans");
        assert_eq!(plan_path(&many, true, "O", "csv").unwrap(), many.join("O.csv"));
        let plans = PlanRequest::default().plan(&PlanRequest::default().shapes("N").unwrap(), false).unwrap();
        write_plan(&plans[0], PlanFormat::Csv, &many.join("N.csv")).unwrap();
        let text = std::fs::read_to_string(many.join("N.csv")).unwrap();
        assert!(text.starts_with("t_s,x_m,y_m,z_m"), "{}", &text[..40]);
        assert_eq!(PlanFormat::Animation.extension(), "json");
        write_plan(&plans[0], PlanFormat::Svg, &many.join("N.svg")).unwrap();
        let svg = std::fs::read_to_string(many.join("N.svg")).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("N — 0.4 × 0.6 m, ≤ 0.75 m/s, 0.1 m/s²"),
            "{}",
            &svg[..200]
        );
    }

    #[test]
    fn plans_written_side_by_side_are_the_bytes_written_one_by_one_in_order() {
        let request = PlanRequest::default();
        let plans = request.plan(&request.shapes("NOSEW").unwrap(), false).unwrap();
        let names: Vec<&str> = plans.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["N", "O", "S", "E", "W"]);
        let dir = tempfile::tempdir().unwrap();
        let (json, csv) = (dir.path().join("json"), dir.path().join("csv"));
        let rows = write_plans(&plans, &[(&json, PlanFormat::Reference), (&csv, PlanFormat::Csv)]).unwrap();
        for (plan, row) in plans.iter().zip(&rows) {
            let files = [json.join(format!("{}.json", plan.name)), csv.join(format!("{}.csv", plan.name))];
            let written: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
            assert_eq!(row, &table_row(plan, &written));
            let one = dir.path().join("one.json");
            write_plan(plan, PlanFormat::Reference, &one).unwrap();
            assert_eq!(std::fs::read(&one).unwrap(), std::fs::read(&files[0]).unwrap(), "{}", plan.name);
        }
        // One plan goes to the path itself.
        let single = dir.path().join("single/N.json");
        write_plans(&plans[..1], &[(&single, PlanFormat::Reference)]).unwrap();
        assert!(single.is_file());
    }

    #[test]
    fn parallel_results_keep_the_items_order_and_panics_pass_on() {
        let items: Vec<usize> = (0..100).collect();
        let out = map_in_parallel(
            &items,
            || 0usize,
            |seen, i| {
                *seen += 1;
                i * 2
            },
        );
        assert_eq!(out, items.iter().map(|i| i * 2).collect::<Vec<_>>());
        let caught = std::panic::catch_unwind(|| {
            map_in_parallel(&items, || (), |(), &i| assert!(i != 57, "item 57"));
        });
        assert!(caught.is_err());
    }

    #[test]
    fn unknown_letters_and_empty_names_are_bad_input() {
        let request = PlanRequest::default();
        assert!(request.shapes("N?").unwrap_err().is_bad_input());
        let strokes =
            PlanRequest { strokes: Some("/nonexistent/strokes.json".into()), ..PlanRequest::default() };
        let err = strokes.shapes("LOGO").unwrap_err();
        assert!(err.is_bad_input() && err.to_string().contains("/nonexistent/strokes.json"), "{err}");
        assert!(strokes.shapes("").unwrap_err().to_string().contains("TEXT is empty"));
        let nothing = PlanRequest::default().shapes("").unwrap_err();
        assert!(nothing.is_bad_input() && nothing.to_string().contains("--drawing"), "{nothing}");
    }

    #[test]
    fn a_drawing_is_one_shape_named_by_its_file_and_a_bad_one_is_bad_input() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("ring.svg");
        std::fs::write(
            &file,
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><circle cx="5" cy="5" r="4" stroke="black" fill="none"/></svg>"#,
        )
        .unwrap();
        let request = PlanRequest { drawing: Some(file.clone()), ..PlanRequest::default() };
        let shapes = request.shapes("").unwrap();
        assert_eq!((shapes.len(), shapes[0].name.as_str()), (1, "ring"));
        assert_eq!(shapes[0].frame, fls_mopl::letters::StrokeFrame::Metres);
        let plans = request.plan(&shapes, false).unwrap();
        assert_eq!(plans[0].path.counts().lit, 1);
        std::fs::write(&file, "not <xml").unwrap();
        let err = request.shapes("").unwrap_err();
        assert!(err.is_bad_input() && err.to_string().contains("ring.svg: not an SVG file"), "{err}");
        let both = PlanRequest { strokes: Some(file.clone()), ..request };
        assert!(both.shapes("").unwrap_err().to_string().contains("with --strokes"));
    }
}
