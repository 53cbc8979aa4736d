//! A small SVG writer: the figures are built as SVG text (so `--svg` and `--png` show the same
//! picture) and rasterised with resvg ([`crate::raster`]).

use std::fmt::Write as _;

/// The colours of the segment states, as the paper's Figures 2–3 draw them.
pub mod colors {
    /// Lit segments: orange.
    pub const LIT: &str = "#FFA500";
    /// Dark segments: grey.
    pub const DARK: &str = "#555555";
    /// The return segment: sky blue.
    pub const RETURN: &str = "#00BFFF";
    /// Control points: red.
    pub const CONTROL: &str = "#E00000";
}

/// The colour of a segment state.
pub fn state_color(state: fls_core::SegmentState) -> &'static str {
    match state {
        fls_core::SegmentState::Lit => colors::LIT,
        fls_core::SegmentState::Dark => colors::DARK,
        fls_core::SegmentState::Return => colors::RETURN,
    }
}

/// The font list every text element uses; resvg resolves it against the system fonts.
pub const FONT_FAMILY: &str = "DejaVu Sans, Liberation Sans, Arial, sans-serif";

/// Escapes text for use inside an SVG element or attribute.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' => {}
            c => out.push(c),
        }
    }
    out
}

/// Text anchor of an SVG `<text>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// Left-aligned at x.
    Start,
    /// Centred on x.
    Middle,
    /// Right-aligned at x.
    End,
}

impl Anchor {
    fn as_str(self) -> &'static str {
        match self {
            Self::Start => "start",
            Self::Middle => "middle",
            Self::End => "end",
        }
    }
}

/// An SVG document being written. Coordinates are pixels, y down.
#[derive(Debug)]
pub struct Svg {
    body: String,
    width: f64,
    height: f64,
}

/// Formats a coordinate with two decimals (enough for pixels, keeps files small).
fn f(v: f64) -> String {
    let r = (v * 100.0).round() / 100.0;
    if r == r.trunc() {
        format!("{}", r as i64)
    } else {
        format!("{r}")
    }
}

impl Svg {
    /// A new document of the given size with a background colour.
    pub fn new(width: f64, height: f64, background: &str) -> Self {
        let mut s = Svg { body: String::new(), width, height };
        s.rect(0.0, 0.0, width, height, background, None, "background");
        s
    }

    /// Appends raw SVG (used for groups).
    pub fn raw(&mut self, text: &str) {
        self.body.push_str(text);
        self.body.push('\n');
    }

    /// A rectangle; `stroke` is (colour, width).
    #[allow(clippy::too_many_arguments)]
    pub fn rect(
        &mut self,
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: &str,
        stroke: Option<(&str, f64)>,
        class: &str,
    ) {
        let stroke =
            stroke.map_or(String::new(), |(c, sw)| format!(r#" stroke="{c}" stroke-width="{}""#, f(sw)));
        let _ = writeln!(
            self.body,
            r#"<rect class="{class}" x="{}" y="{}" width="{}" height="{}" fill="{fill}"{stroke}/>"#,
            f(x),
            f(y),
            f(w),
            f(h)
        );
    }

    /// A circle.
    pub fn circle(&mut self, cx: f64, cy: f64, r: f64, fill: &str, stroke: Option<(&str, f64)>, class: &str) {
        let stroke =
            stroke.map_or(String::new(), |(c, sw)| format!(r#" stroke="{c}" stroke-width="{}""#, f(sw)));
        let _ = writeln!(
            self.body,
            r#"<circle class="{class}" cx="{}" cy="{}" r="{}" fill="{fill}"{stroke}/>"#,
            f(cx),
            f(cy),
            f(r)
        );
    }

    /// A straight line.
    #[allow(clippy::too_many_arguments)]
    pub fn line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, color: &str, width: f64, dash: Option<&str>) {
        let dash = dash.map_or(String::new(), |d| format!(r#" stroke-dasharray="{d}""#));
        let _ = writeln!(
            self.body,
            r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{color}" stroke-width="{}"{dash}/>"#,
            f(x1),
            f(y1),
            f(x2),
            f(y2),
            f(width)
        );
    }

    /// An open polyline through pixel points.
    pub fn polyline(
        &mut self,
        points: &[(f64, f64)],
        color: &str,
        width: f64,
        dash: Option<&str>,
        class: &str,
    ) {
        if points.is_empty() {
            return;
        }
        let pts: Vec<String> = points.iter().map(|(x, y)| format!("{},{}", f(*x), f(*y))).collect();
        let dash = dash.map_or(String::new(), |d| format!(r#" stroke-dasharray="{d}""#));
        let _ = writeln!(
            self.body,
            r#"<polyline class="{class}" points="{}" fill="none" stroke="{color}" stroke-width="{}" stroke-linecap="round" stroke-linejoin="round"{dash}/>"#,
            pts.join(" "),
            f(width)
        );
    }

    /// A closed filled polygon.
    pub fn polygon(&mut self, points: &[(f64, f64)], fill: &str, stroke: Option<(&str, f64)>, class: &str) {
        let pts: Vec<String> = points.iter().map(|(x, y)| format!("{},{}", f(*x), f(*y))).collect();
        let stroke = stroke.map_or(String::new(), |(c, sw)| {
            format!(r#" stroke="{c}" stroke-width="{}" stroke-linejoin="round""#, f(sw))
        });
        let _ = writeln!(
            self.body,
            r#"<polygon class="{class}" points="{}" fill="{fill}"{stroke}/>"#,
            pts.join(" ")
        );
    }

    /// Text at (x, y) (the baseline), in the figure font.
    #[allow(clippy::too_many_arguments)] // Mirrors the SVG attributes one to one.
    pub fn text(&mut self, x: f64, y: f64, size: f64, color: &str, anchor: Anchor, bold: bool, text: &str) {
        let weight = if bold { r#" font-weight="bold""# } else { "" };
        let _ = writeln!(
            self.body,
            r#"<text x="{}" y="{}" font-family="{FONT_FAMILY}" font-size="{}" fill="{color}" text-anchor="{}"{weight}>{}</text>"#,
            f(x),
            f(y),
            f(size),
            anchor.as_str(),
            escape(text)
        );
    }

    /// Text with a halo (a wide stroke of `halo` behind the glyphs), legible over lines.
    #[allow(clippy::too_many_arguments)]
    pub fn text_halo(
        &mut self,
        x: f64,
        y: f64,
        size: f64,
        color: &str,
        halo: &str,
        anchor: Anchor,
        text: &str,
    ) {
        let _ = writeln!(
            self.body,
            r#"<text x="{}" y="{}" font-family="{FONT_FAMILY}" font-size="{}" font-weight="bold" fill="{color}" stroke="{halo}" stroke-width="3" paint-order="stroke" stroke-linejoin="round" text-anchor="{}">{}</text>"#,
            f(x),
            f(y),
            f(size),
            anchor.as_str(),
            escape(text)
        );
    }

    /// The finished document.
    pub fn finish(self) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n{}</svg>\n",
            self.body,
            w = f(self.width),
            h = f(self.height)
        )
    }
}

/// A mapping from letter-frame (x, z) metres to pixels of a panel, equal scale on both axes, z up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneMap {
    /// Pixels per metre.
    pub px_per_m: f64,
    /// Pixel x of x = 0.
    pub origin_x: f64,
    /// Pixel y of z = 0.
    pub origin_y: f64,
}

impl PlaneMap {
    /// Fits the box `[x0, x1] × [z0, z1]` (metres) centred into the pixel box at (`left`, `top`)
    /// of size `w` × `h`. A degenerate box is widened to 1 cm so the scale stays finite.
    pub fn fit(bounds: Bounds, left: f64, top: f64, w: f64, h: f64) -> Self {
        let dx = (bounds.x1 - bounds.x0).max(0.01);
        let dz = (bounds.z1 - bounds.z0).max(0.01);
        let px_per_m = (w / dx).min(h / dz);
        let cx = (bounds.x0 + bounds.x1) / 2.0;
        let cz = (bounds.z0 + bounds.z1) / 2.0;
        PlaneMap {
            px_per_m,
            origin_x: left + w / 2.0 - cx * px_per_m,
            origin_y: top + h / 2.0 + cz * px_per_m,
        }
    }

    /// The pixel of a letter-frame point (its y, the depth, is ignored).
    pub fn px(&self, p: &nalgebra::Point3<f64>) -> (f64, f64) {
        (self.origin_x + p.x * self.px_per_m, self.origin_y - p.z * self.px_per_m)
    }
}

/// An axis-aligned box in the letter's x–z plane, metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bounds {
    /// Smallest x.
    pub x0: f64,
    /// Largest x.
    pub x1: f64,
    /// Smallest z.
    pub z0: f64,
    /// Largest z.
    pub z1: f64,
}

impl Bounds {
    /// The box around points, or `None` when there are none (non-finite points are skipped).
    pub fn of<'a>(points: impl IntoIterator<Item = &'a nalgebra::Point3<f64>>) -> Option<Self> {
        let mut b: Option<Bounds> = None;
        for p in points {
            if !(p.x.is_finite() && p.z.is_finite()) {
                continue;
            }
            b = Some(match b {
                None => Bounds { x0: p.x, x1: p.x, z0: p.z, z1: p.z },
                Some(b) => {
                    Bounds { x0: b.x0.min(p.x), x1: b.x1.max(p.x), z0: b.z0.min(p.z), z1: b.z1.max(p.z) }
                }
            });
        }
        b
    }

    /// The box grown by `margin` on every side.
    pub fn grown(self, margin: f64) -> Self {
        Bounds { x0: self.x0 - margin, x1: self.x1 + margin, z0: self.z0 - margin, z1: self.z1 + margin }
    }

    /// The smallest box holding both.
    pub fn union(self, o: Bounds) -> Self {
        Bounds { x0: self.x0.min(o.x0), x1: self.x1.max(o.x1), z0: self.z0.min(o.z0), z1: self.z1.max(o.z1) }
    }
}

/// "Nice" tick values covering `[lo, hi]`: steps of 1, 2 or 5 × 10ⁿ, about `target` of them.
pub fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// A tick label without float noise (`0.30000000000000004` → `0.3`).
pub fn tick_label(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    let s = format!("{r}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// A time-series chart panel: maps (t, value) to pixels and draws axes with ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chart {
    /// Panel plot area left, pixels.
    pub left: f64,
    /// Plot area top.
    pub top: f64,
    /// Plot area width.
    pub width: f64,
    /// Plot area height.
    pub height: f64,
    /// Data range on x.
    pub x_range: (f64, f64),
    /// Data range on y.
    pub y_range: (f64, f64),
}

impl Chart {
    /// The pixel of a data point.
    pub fn px(&self, x: f64, y: f64) -> (f64, f64) {
        let (x0, x1) = self.x_range;
        let (y0, y1) = self.y_range;
        let sx = if x1 > x0 { (x - x0) / (x1 - x0) } else { 0.0 };
        let sy = if y1 > y0 { (y - y0) / (y1 - y0) } else { 0.0 };
        (self.left + sx * self.width, self.top + self.height - sy * self.height)
    }

    /// Draws the frame, grid, ticks and axis labels.
    pub fn draw_axes(&self, svg: &mut Svg, x_label: &str, y_label: &str) {
        let grid = "#E4E4E4";
        for t in ticks(self.x_range.0, self.x_range.1, 8) {
            let (x, _) = self.px(t, 0.0);
            svg.line(x, self.top, x, self.top + self.height, grid, 1.0, None);
            svg.text(
                x,
                self.top + self.height + 16.0,
                12.0,
                "#333333",
                Anchor::Middle,
                false,
                &tick_label(t),
            );
        }
        for t in ticks(self.y_range.0, self.y_range.1, 4) {
            let (_, y) = self.px(0.0, t);
            svg.line(self.left, y, self.left + self.width, y, grid, 1.0, None);
            svg.text(self.left - 6.0, y + 4.0, 12.0, "#333333", Anchor::End, false, &tick_label(t));
        }
        svg.rect(self.left, self.top, self.width, self.height, "none", Some(("#888888", 1.0)), "frame");
        svg.text(
            self.left + self.width / 2.0,
            self.top + self.height + 34.0,
            13.0,
            "#222222",
            Anchor::Middle,
            false,
            x_label,
        );
        let (lx, ly) = (self.left - 42.0, self.top + self.height / 2.0);
        svg.raw(&format!(
            r##"<text x="{lx}" y="{ly}" font-family="{FONT_FAMILY}" font-size="13" fill="#222222" text-anchor="middle" transform="rotate(-90 {lx} {ly})">{}</text>"##,
            escape(y_label)
        ));
    }
}
