//! Reading a picture as a row of characters (`fls legibility --word`): a text flown as one
//! drawing (`fls illuminate --text`) read back glyph by glyph, left to right.
//!
//! 1. **Cut the row into glyphs.** The picture is reduced to at most [`WORD_WORK_SIDE_PX`] on its
//!    long side and blurred lightly; its light is found as for one glyph ([`crate::glyph`]), but a
//!    pixel is ink only above 45 % of the way from background to light ([`CORE_LEVELS`]) — the
//!    strokes' cores, not the glows around them, which join neighbouring glyphs. 8-connected
//!    pieces of ink smaller than 3 % of the largest are specks; the rest are grouped into glyphs by
//!    their columns: pieces whose x ranges overlap are one glyph (the dot of an `i` or `j` and its
//!    stem, the bars of `=`), glyphs are separated by columns without ink. When a glyph is wider
//!    than [`WIDE_GLYPH`] times the tallest, glyphs have run together, and the whole row is cut
//!    again at higher levels (60, 75, 90 %) while that cuts more glyphs.
//! 2. **Read each glyph alone** with the one-glyph reader ([`Recognizer::read_gray`]): a square
//!    picture of its own light (its pieces and a pixel around them: the cores, not the glow; other
//!    glyphs' light left out) on the picture's background, the glyph in its middle two thirds.
//! 3. **Fit the row's lines.** Each character has a box in capital heights ([`extent_of`],
//!    [`width_of`]: capitals and digits from the baseline 0 to 1, x-height letters to ⅔,
//!    descenders to −⅓, the dots of `i` and `j` to 22/21; the paper's O ⅔ wide, futural's o 13/21).
//!    A hypothesis of the row's baseline and capital height is made from each glyph read as each
//!    character of its three likeliest classes; each is scored by how well every glyph fits its
//!    likeliest character under it: the shape's probability times a Gaussian of the misfit of its
//!    top and bottom (its ink's box less half a stroke width; σ = [`EXTENT_SIGMA_CAPS`] capital
//!    heights) and, loosely, of its width (σ = [`WIDTH_SIGMA_CAPS`]). The best hypothesis is the
//!    row's. This is what tells `c` from `C`, `o` from `O` (one class each:
//!    [`crate::templates::SAME_SHAPE`]) and `g` from `9`: in "Go", `o` reaches two thirds of `G`'s
//!    height. Where the heights cannot tell (a row of c o s v w x z alone, or one such glyph), the
//!    widths do: futural's lower case is wider for its height than the paper's capitals.
//! 4. **Spaces.** A gap between two glyphs' strokes wider than [`SPACE_CAPS`] capital heights is
//!    a space in `text` (spaces are not glyphs: they have no light and no box).
//! 5. **Words.** Within a word (glyphs between spaces), a letter among digits only, or a digit
//!    among letters only, has its weight multiplied by [`CONTEXT_WEIGHT`]. futural's 0 has the
//!    paper's O's shape and is read as the class `O`, which stands for 0 too at half weight
//!    ([`crate::templates::chars_of`]): a loop alone or among letters reads as O, among digits
//!    ("2026") as 0.
//!
//! A glyph whose likeliest class is `none` (a scribble, a blob) is left out of the reading.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::glyph::{self, Gray};
use crate::{templates, Candidate, Recognizer, NONE};

/// Long side a picture is reduced to before its row is cut into glyphs, pixels.
pub const WORD_WORK_SIDE_PX: usize = 1280;
/// Shares of the way from background to light above which a pixel is a stroke's core when the row
/// is cut into glyphs, tried in order: the first is above the glow of `fls-render`'s long
/// exposures (half the core's brightness), so glyphs whose glows touch stay apart; the higher ones
/// cut glyphs drawn so close that the glows of both add up above it (ten glyphs across a 480-pixel
/// picture).
pub const CORE_LEVELS: [f32; 4] = [0.45, 0.6, 0.75, 0.9];
/// A glyph wider than this many times the row's tallest glyph is taken for two or more glyphs run
/// together, and the row is cut again at a higher level (futural's widest letter, `m`, is 22 font
/// units wide and 14 high; the paper's capitals are at most ⅔ as wide as high).
pub const WIDE_GLYPH: f64 = 0.8;
/// Pieces of ink smaller than this share of the largest piece's area are specks.
const SPECK_SHARE: f64 = 0.03;
/// σ of a glyph's top and bottom about where the row's lines put them, capital heights (the flown
/// path's errors of ≤ 15 mm at 0.6 m are 0.025; the line width's estimate adds some).
pub const EXTENT_SIGMA_CAPS: f64 = 0.06;
/// σ of a glyph's width about its character's, capital heights: loose, so that the heights decide
/// wherever they can and the widths only where they cannot (a row of c o s v w x z alone: `zoo`'s
/// glyphs are wider for their height than `ZOO`'s), and capitals drawn at another `--width` still
/// read.
pub const WIDTH_SIGMA_CAPS: f64 = 0.12;
/// The least log-likelihood one glyph's extent adds to a hypothesis: a glyph like no character's
/// extent (punctuation) does not outweigh the rest of the row.
const EXTENT_FLOOR: f64 = -8.0;
/// A gap between two glyphs' strokes wider than this many capital heights is a space. In futural,
/// glyphs' strokes stand at most 15 font units apart ('1' then '1'; the paper's capitals 6), a
/// space puts at least 18 between them (its advance of 16 and bearings of at least 1): 0.8 capital
/// heights is 16.8 units.
pub const SPACE_CAPS: f64 = 0.8;
/// The weight of a letter in a word of digits (or of a digit in a word of letters).
pub const CONTEXT_WEIGHT: f64 = 0.1;
/// A glyph is cut out as its own ink (its strokes' cores) and this many pixels around it, not
/// its glow: around a small glyph a glow as wide as the glyph's holes fills them in (a `c` of
/// 30 pixels in a 22-pixel glow reads as a blob).
const CUT_MARGIN_PX: usize = 1;
/// How many of a glyph's likeliest classes make row hypotheses.
const SEED_CLASSES: usize = 3;

/// One glyph of a row as read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WordGlyph {
    /// The character read (case decided by the row's lines).
    pub char: String,
    /// Its probability among the characters, 0…1, floored to 4 decimals.
    pub score: f64,
    /// The glyph's light in the picture: `[x0, y0, x1, y1]`, pixels (x right, y down; x1 and y1 one
    /// past the last lit pixel).
    #[serde(rename = "box")]
    pub box_px: [u32; 4],
    /// The likeliest characters, best first (at most [`Recognizer::top`]).
    #[serde(skip)]
    pub candidates: Vec<Candidate>,
}

/// The row's lines as fitted, in the picture's pixels (y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowLines {
    /// The baseline's y, pixels.
    pub baseline_px: f64,
    /// The capital height, pixels.
    pub cap_height_px: f64,
}

/// What the word reader reads in one picture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WordReading {
    /// The characters left to right, with a space for each wide gap; empty when no glyph is seen.
    pub text: String,
    /// Each glyph read, left to right (spaces are not glyphs).
    pub glyphs: Vec<WordGlyph>,
    /// The row's lines; `None` when no glyph is seen.
    #[serde(skip)]
    pub lines: Option<RowLines>,
}

/// A character's vertical extent as laid out in a text: (bottom, top) in capital heights above the
/// baseline (`C` 0…1, `c` 0…⅔, `g` −⅓…⅔); `None` for a character no template has.
pub fn extent_of(c: char) -> Option<(f64, f64)> {
    box_of(c).map(|b| (b.0, b.1))
}

/// A character's strokes' width as laid out in a text (the paper's capitals at their default
/// width, 0.4 m for a 0.6 m capital height), capital heights; `None` for a character no template
/// has.
pub fn width_of(c: char) -> Option<f64> {
    box_of(c).map(|b| b.2)
}

/// (bottom, top, width) of a character's strokes, capital heights.
fn box_of(c: char) -> Option<(f64, f64, f64)> {
    static BOXES: OnceLock<BTreeMap<char, (f64, f64, f64)>> = OnceLock::new();
    BOXES
        .get_or_init(|| {
            let mut out = BTreeMap::new();
            for c in ('A'..='Z').chain('a'..='z').chain('0'..='9') {
                let Some(t) = templates::laid_out(c) else { continue };
                let span = |vertical: bool| {
                    let v = t.shape.strokes.iter().flatten().map(|p| if vertical { p.z } else { p.x });
                    let (lo, hi) =
                        v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), z| (l.min(z), h.max(z)));
                    (lo / templates::TEMPLATE_HEIGHT_M, hi / templates::TEMPLATE_HEIGHT_M)
                };
                let ((bottom, top), (left, right)) = (span(true), span(false));
                if bottom < top {
                    out.insert(c, (bottom, top, right - left));
                }
            }
            out
        })
        .get(&c)
        .copied()
}

/// One glyph cut from the row, in working pixels.
#[derive(Debug, Clone)]
struct Cut {
    /// Its ink's box, inclusive: x0, y0, x1, y1.
    bbox: [usize; 4],
    /// Its strokes' top and bottom (the box less half a stroke width), y down.
    top_px: f64,
    bottom_px: f64,
    /// Its strokes' width (the box less a stroke width).
    width_px: f64,
    /// Class (as a character) and probability, likeliest first; `none` left out.
    classes: Vec<(char, f64)>,
}

impl Cut {
    /// Log-likelihood of the glyph as character `c` of weight `p` (its class's probability times
    /// its weight in the class) under lines (`base`, `cap`) (working pixels, y down).
    fn fit(&self, c: char, p: f64, base: f64, cap: f64) -> f64 {
        let (bottom, top, width) = box_of(c).unwrap_or((0.0, 1.0, 0.6));
        let (sigma, sigma_w) = (EXTENT_SIGMA_CAPS * cap, WIDTH_SIGMA_CAPS * cap);
        let (dt, db) = (self.top_px - (base - top * cap), self.bottom_px - (base - bottom * cap));
        let dw = self.width_px - width * cap;
        let misfit = 0.5 * (dt * dt + db * db) / (sigma * sigma) + 0.5 * dw * dw / (sigma_w * sigma_w);
        p.max(1e-12).ln() + (-misfit).max(EXTENT_FLOOR)
    }

    /// Every character of every class with its weight in its class × the class's probability.
    fn weighted(&self) -> impl Iterator<Item = (char, f64)> + '_ {
        self.classes
            .iter()
            .flat_map(|&(k, p)| templates::chars_of(k).into_iter().map(move |(c, w)| (c, w * p)))
    }

    /// Every character with its weight (shape × fit) under lines (`base`, `cap`), summed over the
    /// classes that stand for it (0: the class `0` and the class `O`), best first (among equals, in
    /// the order the classes name them: the capital first).
    fn characters(&self, base: f64, cap: f64) -> Vec<(char, f64)> {
        let mut v: Vec<(char, f64)> = Vec::new();
        for (c, p) in self.weighted() {
            let q = self.fit(c, p, base, cap).exp();
            match v.iter_mut().find(|(k, _)| *k == c) {
                Some(entry) => entry.1 += q,
                None => v.push((c, q)),
            }
        }
        sort_best_first(&mut v);
        v
    }

    /// The best log-likelihood over every character of every class.
    fn best(&self, base: f64, cap: f64) -> f64 {
        self.weighted().map(|(c, p)| self.fit(c, p, base, cap)).fold(f64::NEG_INFINITY, f64::max)
    }
}

impl Recognizer {
    /// Reads a picture file (PNG or JPEG) as a row of characters.
    pub fn read_word_file(&self, path: &std::path::Path) -> Result<WordReading, crate::LegibilityError> {
        let what = path.display().to_string();
        let img = crate::decode_file(path)?;
        self.read_word(&img, &what)
    }

    /// Reads a decoded picture as a row of characters; `what` names it in errors.
    pub fn read_word(
        &self,
        img: &image::DynamicImage,
        what: &str,
    ) -> Result<WordReading, crate::LegibilityError> {
        crate::check_size(img, what)?;
        Ok(self.read_word_gray(&Gray::from_image(img)))
    }

    /// Reads a grey picture as a row of characters.
    pub fn read_word_gray(&self, gray: &Gray) -> WordReading {
        let empty = WordReading { text: String::new(), glyphs: Vec::new(), lines: None };
        let factor = gray.width.max(gray.height).div_ceil(WORD_WORK_SIDE_PX).max(1);
        let small = gray.downscaled(factor);
        let mut work = small.clone();
        work.box_blur(1, 2);
        let lv = glyph::levels(&work.data);
        if !lv.has_light() {
            return empty;
        }
        let (w, h) = (work.width, work.height);
        let (label, areas, groups) = segment(&work, &lv);
        if groups.is_empty() {
            return empty;
        }
        // Each piece's glyph (0: a speck or no ink), for cutting each glyph's own light out.
        let mut glyph_of = vec![0usize; areas.len()];
        for (g, (pieces, _)) in groups.iter().enumerate() {
            for &p in pieces {
                glyph_of[p] = g + 1;
            }
        }
        let owner: Vec<usize> = label.iter().map(|&l| glyph_of[l as usize]).collect();
        let line_px = stroke_width_px(&owner, w, h);
        let mut cuts = Vec::new();
        for (g, (_, bbox)) in groups.iter().enumerate() {
            let crop = cut_out(&small, &owner, g + 1, *bbox, lv.background);
            let reading = self.read_gray(&crop);
            let mut classes: Vec<(char, f64)> = reading
                .probabilities
                .iter()
                .filter(|(k, _)| k != NONE)
                .filter_map(|(k, p)| Some((k.chars().next()?, *p)))
                .collect();
            classes.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            let p_none = reading.score_of(NONE);
            if classes.first().is_none_or(|c| c.1 < p_none) {
                continue;
            }
            cuts.push(Cut {
                bbox: *bbox,
                top_px: bbox[1] as f64 + 0.5 * line_px,
                bottom_px: (bbox[3] + 1) as f64 - 0.5 * line_px,
                width_px: (bbox[2] + 1 - bbox[0]) as f64 - line_px,
                classes,
            });
        }
        let Some((base, cap)) = fit_lines(&cuts) else { return empty };
        // Spaces: gaps between strokes (box gap plus a stroke width) wider than SPACE_CAPS.
        let space_after: Vec<bool> = cuts
            .windows(2)
            .map(|p| (p[1].bbox[0] as f64 - (p[0].bbox[2] + 1) as f64 + line_px) > SPACE_CAPS * cap)
            .collect();
        // Each glyph's characters under the row's lines.
        let mut weights: Vec<Vec<(char, f64)>> = cuts.iter().map(|cut| cut.characters(base, cap)).collect();
        apply_word_context(&mut weights, &space_after);
        let mut text = String::new();
        let mut glyphs = Vec::new();
        for (i, (cut, v)) in cuts.iter().zip(&weights).enumerate() {
            let total: f64 = v.iter().map(|(_, p)| p).sum::<f64>().max(1e-300);
            let candidates: Vec<Candidate> = v
                .iter()
                .take(self.top.max(1))
                .map(|(c, p)| Candidate { char: c.to_string(), score: crate::floor_score(p / total) })
                .collect();
            let Some(best) = candidates.first().cloned() else { continue };
            text.push_str(&best.char);
            if space_after.get(i).copied().unwrap_or(false) {
                text.push(' ');
            }
            let px = |v: usize, limit: usize| (v * factor).min(limit) as u32;
            let [x0, y0, x1, y1] = cut.bbox;
            glyphs.push(WordGlyph {
                char: best.char,
                score: best.score,
                box_px: [
                    px(x0, gray.width),
                    px(y0, gray.height),
                    px(x1 + 1, gray.width),
                    px(y1 + 1, gray.height),
                ],
                candidates,
            });
        }
        let f = factor as f64;
        WordReading { text, glyphs, lines: Some(RowLines { baseline_px: base * f, cap_height_px: cap * f }) }
    }
}

/// Sorts best first; a stable sort, so equals keep their order.
fn sort_best_first(v: &mut [(char, f64)]) {
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
}

/// The row cut into glyphs at the lowest of [`CORE_LEVELS`] at which no glyph is wider than
/// [`WIDE_GLYPH`] times the tallest (or the last that cut more glyphs): each pixel's piece, the
/// pieces' areas and the glyphs (their pieces and boxes).
fn segment(work: &Gray, lv: &glyph::Levels) -> (Vec<u32>, Vec<usize>, Vec<Group>) {
    let (w, h) = (work.width, work.height);
    let at = |share: f32| {
        let level = lv.level(share);
        let mask: Vec<bool> = work.data.iter().map(|&v| v > level).collect();
        let (label, areas) = glyph::components(&mask, w, h);
        let largest = areas.iter().copied().max().unwrap_or(0);
        let min_area = ((largest as f64 * SPECK_SHARE).ceil() as usize).max(4);
        let groups = group_by_columns(&label, &areas, min_area, w, h);
        (label, areas, groups)
    };
    let too_wide = |groups: &[Group]| {
        let tallest = groups.iter().map(|(_, b)| b[3] - b[1] + 1).max().unwrap_or(0) as f64;
        groups.iter().any(|(_, b)| (b[2] - b[0] + 1) as f64 > WIDE_GLYPH * tallest)
    };
    let mut best = at(CORE_LEVELS[0]);
    for &share in &CORE_LEVELS[1..] {
        if !too_wide(&best.2) {
            break;
        }
        let next = at(share);
        if next.2.len() > best.2.len() {
            best = next;
        }
    }
    best
}

/// A glyph as cut: its pieces (labels) and its box (inclusive x0, y0, x1, y1).
type Group = (Vec<usize>, [usize; 4]);

/// Pieces of ink of at least `min_area` grouped into glyphs by their columns, left to right: each
/// glyph's pieces (labels) and its box (inclusive x0, y0, x1, y1).
fn group_by_columns(label: &[u32], areas: &[usize], min_area: usize, w: usize, h: usize) -> Vec<Group> {
    let mut boxes = vec![[usize::MAX, usize::MAX, 0, 0]; areas.len()];
    for y in 0..h {
        for x in 0..w {
            let l = label[y * w + x] as usize;
            if l != 0 {
                let b = &mut boxes[l];
                b[0] = b[0].min(x);
                b[1] = b[1].min(y);
                b[2] = b[2].max(x);
                b[3] = b[3].max(y);
            }
        }
    }
    let mut pieces: Vec<usize> = (1..areas.len()).filter(|&l| areas[l] >= min_area).collect();
    pieces.sort_by_key(|&l| (boxes[l][0], l));
    let mut groups: Vec<Group> = Vec::new();
    for l in pieces {
        let b = boxes[l];
        match groups.last_mut() {
            Some((members, gb)) if b[0] <= gb[2] => {
                members.push(l);
                *gb = [gb[0].min(b[0]), gb[1].min(b[1]), gb[2].max(b[2]), gb[3].max(b[3])];
            }
            _ => groups.push((vec![l], b)),
        }
    }
    groups
}

/// The strokes' width: the median length of the runs of glyph ink along rows and columns, pixels.
fn stroke_width_px(owner: &[usize], w: usize, h: usize) -> f64 {
    let mut runs = Vec::new();
    let mut scan = |len: usize, at: &dyn Fn(usize) -> bool| {
        let mut run = 0;
        for i in 0..len {
            if at(i) {
                run += 1;
            } else if run > 0 {
                runs.push(run);
                run = 0;
            }
        }
        if run > 0 {
            runs.push(run);
        }
    };
    for y in 0..h {
        scan(w, &|x| owner[y * w + x] != 0);
    }
    for x in 0..w {
        scan(h, &|y| owner[y * w + x] != 0);
    }
    if runs.is_empty() {
        return 1.0;
    }
    runs.sort_unstable();
    runs[runs.len() / 2] as f64
}

/// A square picture of glyph `g`'s own light: the pixels of `small` within [`CUT_MARGIN_PX`] of its
/// pieces, on `background`, the glyph's box in the middle two thirds.
fn cut_out(small: &Gray, owner: &[usize], g: usize, bbox: [usize; 4], background: f32) -> Gray {
    let (w, h) = (small.width, small.height);
    let r = CUT_MARGIN_PX;
    let [x0, y0, x1, y1] = bbox;
    let (bw, bh) = (x1 - x0 + 1, y1 - y0 + 1);
    let side = (1.5 * bw.max(bh) as f64).ceil() as usize + 2 * r + 8;
    let mut crop = Gray { width: side, height: side, data: vec![background; side * side] };
    // The region around the box, and in it the glyph's own ink dilated by r (a max filter).
    let (rx0, ry0) = (x0.saturating_sub(r), y0.saturating_sub(r));
    let (rx1, ry1) = ((x1 + r).min(w - 1), (y1 + r).min(h - 1));
    let (rw, rh) = (rx1 - rx0 + 1, ry1 - ry0 + 1);
    let own: Vec<bool> = (0..rw * rh).map(|i| owner[(ry0 + i / rw) * w + rx0 + i % rw] == g).collect();
    let near = dilate(&dilate_rows(&own, rw, rh, r), rw, rh, r);
    let (ox, oy) =
        ((side as isize - bw as isize) / 2 - x0 as isize, (side as isize - bh as isize) / 2 - y0 as isize);
    for y in ry0..=ry1 {
        for x in rx0..=rx1 {
            if !near[(y - ry0) * rw + (x - rx0)] {
                continue;
            }
            let (cx, cy) = (x as isize + ox, y as isize + oy);
            if cx >= 0 && cy >= 0 && (cx as usize) < side && (cy as usize) < side {
                crop.data[cy as usize * side + cx as usize] = small.at(x, y);
            }
        }
    }
    crop
}

/// `mask` (`w` × `h`) dilated along rows by `r`.
fn dilate_rows(mask: &[bool], w: usize, h: usize, r: usize) -> Vec<bool> {
    let mut out = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            if mask[y * w + x] {
                for o in &mut out[y * w + x.saturating_sub(r)..=y * w + (x + r).min(w - 1)] {
                    *o = true;
                }
            }
        }
    }
    out
}

/// `mask` (`w` × `h`) dilated along columns by `r`.
fn dilate(mask: &[bool], w: usize, h: usize, r: usize) -> Vec<bool> {
    let mut out = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            if mask[y * w + x] {
                for yy in y.saturating_sub(r)..=(y + r).min(h - 1) {
                    out[yy * w + x] = true;
                }
            }
        }
    }
    out
}

/// The row's baseline and capital height (working pixels, y down) that the glyphs fit best; each
/// glyph read as each character of its likeliest classes proposes one.
fn fit_lines(cuts: &[Cut]) -> Option<(f64, f64)> {
    let mut best: Option<(f64, (f64, f64))> = None;
    for cut in cuts {
        for &(k, _) in cut.classes.iter().take(SEED_CLASSES) {
            for (c, _) in templates::chars_of(k) {
                let Some((bottom, top)) = extent_of(c) else { continue };
                let height = cut.bottom_px - cut.top_px;
                if top - bottom < 0.2 || height <= 0.0 {
                    continue;
                }
                let cap = height / (top - bottom);
                let base = cut.bottom_px + bottom * cap;
                let total: f64 = cuts.iter().map(|other| other.best(base, cap)).sum();
                if best.is_none_or(|(t, _)| total > t) {
                    best = Some((total, (base, cap)));
                }
            }
        }
    }
    best.map(|(_, lines)| lines)
}

/// Within each word (glyphs between spaces), a letter among digits only, or a digit among letters
/// only, weighs [`CONTEXT_WEIGHT`] times as much; each glyph's characters are re-sorted.
fn apply_word_context(weights: &mut [Vec<(char, f64)>], space_after: &[bool]) {
    let tops: Vec<Option<char>> = weights.iter().map(|v| v.first().map(|c| c.0)).collect();
    let mut start = 0;
    for end in 0..weights.len() {
        if end + 1 < weights.len() && !space_after.get(end).copied().unwrap_or(false) {
            continue;
        }
        for (i, glyph) in weights.iter_mut().enumerate().take(end + 1).skip(start) {
            let others: Vec<char> = (start..=end).filter(|&j| j != i).filter_map(|j| tops[j]).collect();
            if others.is_empty() {
                continue;
            }
            let digits = others.iter().all(char::is_ascii_digit);
            let letters = others.iter().all(char::is_ascii_alphabetic);
            for (c, p) in glyph.iter_mut() {
                if (digits && c.is_ascii_alphabetic()) || (letters && c.is_ascii_digit()) {
                    *p *= CONTEXT_WEIGHT;
                }
            }
            sort_best_first(glyph);
        }
        start = end + 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A glyph of strokes from `top_px` to `bottom_px` (y down), `width_px` wide, at `x0`.
    fn cut(x0: usize, top_px: f64, bottom_px: f64, width_px: f64, classes: &[(char, f64)]) -> Cut {
        let bbox = [x0, top_px as usize, x0 + width_px as usize, bottom_px as usize];
        Cut { bbox, top_px, bottom_px, width_px, classes: classes.to_vec() }
    }

    #[test]
    fn futural_lower_case_sits_on_the_baseline_below_the_capitals() {
        let close = |a: f64, b: f64| (a - b).abs() < 0.02;
        let (b, t) = extent_of('x').unwrap();
        assert!(close(b, 0.0) && close(t, 14.0 / 21.0), "x {b}…{t}");
        let (b, t) = extent_of('g').unwrap();
        assert!(close(b, -7.0 / 21.0) && close(t, 14.0 / 21.0), "g {b}…{t}");
        let (b, t) = extent_of('O').unwrap();
        assert!(close(b, 0.0) && close(t, 1.0), "O {b}…{t}");
        assert!(extent_of('i').unwrap().1 > 1.0, "the dot of i stands above the capital line");
        assert!(close(width_of('O').unwrap(), 0.4 / 0.6));
        assert_eq!(extent_of('?'), None);
    }

    #[test]
    fn a_same_shape_letter_takes_its_case_from_the_row() {
        // "Go" with a capital height of 90 px on a baseline at y = 300: G from 210 to 300, and a
        // glyph of O's shape 60 px high (⅔) — the lower-case o; 90 px high it is the capital.
        let g = cut(10, 210.0, 300.0, 60.0, &[('G', 0.9), ('C', 0.1)]);
        for (top, want) in [(240.0, 'o'), (210.0, 'O')] {
            let width = if want == 'o' { 56.0 } else { 60.0 };
            let o = cut(90, top, 300.0, width, &[('O', 0.95), ('0', 0.05)]);
            let (base, cap) = fit_lines(&[g.clone(), o.clone()]).unwrap();
            assert!((base - 300.0).abs() < 1.0 && (cap - 90.0).abs() < 1.0, "lines {base} {cap}");
            assert_eq!(o.characters(base, cap)[0].0, want, "top {top}");
        }
        // A descender decides as well: a glyph of g's or 9's shape reaching 30 px below the
        // baseline is a g.
        let low = cut(90, 240.0, 330.0, 56.0, &[('9', 0.6), ('g', 0.4)]);
        let (base, cap) = fit_lines(&[g.clone(), low.clone()]).unwrap();
        assert_eq!(low.characters(base, cap)[0].0, 'g');
    }

    #[test]
    fn one_glyph_of_a_same_shape_class_reads_as_drawn_by_its_width() {
        // Alone, nothing fixes the capital height; the paper's O is ⅔ as wide as high, futural's o
        // 13/14.
        for (width, want) in [(60.0, 'O'), (84.0, 'o')] {
            let o = cut(10, 210.0, 300.0, width, &[('O', 0.9), ('Q', 0.1)]);
            let (base, cap) = fit_lines(std::slice::from_ref(&o)).unwrap();
            assert_eq!(o.characters(base, cap)[0].0, want, "width {width}");
        }
    }

    #[test]
    fn a_letter_among_digits_reads_as_the_digit_it_could_be() {
        let row = || vec![vec![('2', 1.0)], vec![('O', 0.6), ('0', 0.4)], vec![('6', 0.9), ('G', 0.1)]];
        let mut w = row();
        apply_word_context(&mut w, &[false, false]);
        assert_eq!(w[1][0].0, '0');
        assert_eq!(w[2][0].0, '6');
        // Across a space the glyphs are words of their own: "O 2" keeps its O, "O2" does not.
        for (space, want) in [(true, 'O'), (false, '0')] {
            let mut w = vec![vec![('O', 0.6), ('0', 0.4)], vec![('2', 1.0)]];
            apply_word_context(&mut w, &[space]);
            assert_eq!(w[0][0].0, want, "space {space}");
        }
        // A clear letter stays a letter among digits ("B52").
        let mut w = vec![vec![('B', 0.95), ('8', 0.05)], vec![('5', 1.0)], vec![('2', 1.0)]];
        apply_word_context(&mut w, &[false, false]);
        assert_eq!(w[0][0].0, 'B');
    }

    #[test]
    fn a_dark_picture_reads_as_no_text() {
        let r = Recognizer::builtin().unwrap();
        let reading = r.read_word_gray(&Gray::new(200, 100));
        assert_eq!(reading.text, "");
        assert!(reading.glyphs.is_empty() && reading.lines.is_none());
    }
}
