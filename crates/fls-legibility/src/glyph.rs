//! From a picture to a glyph: the light found, cropped and scaled into a small square.
//!
//! A long exposure is light on dark, of any size, colour, line width and glow, with noise. The steps
//! (each chosen so that none depends on how the picture was drawn):
//!
//! 1. brightness per pixel = the brightest colour channel (an orange LED is as bright as its red);
//! 2. large pictures are box-averaged down to at most [`WORK_SIDE_PX`] on the long side (speed; a
//!    letter needs no more), then blurred a little (two 3 × 3 box passes) against pixel noise;
//! 3. the background is the median brightness, the noise its median absolute deviation, the light's
//!    level a high percentile; a picture whose light does not stand clear of the noise holds no
//!    character;
//! 4. pixels above a quarter of the way from background to light are *ink*; 8-connected pieces of
//!    ink much smaller than the largest are dropped (specks of noise);
//! 5. the ink's bounding box is scaled, keeping its aspect, into a [`GLYPH_PX`]² square: each glyph
//!    pixel holds the share of ink under it, normalised so the strokes reach 1 whatever their width.

use image::DynamicImage;

/// Side of the square glyph, pixels.
pub const GLYPH_PX: usize = 32;
/// Free border inside the glyph, pixels.
const GLYPH_PAD_PX: usize = 3;
/// Long side pictures are reduced to before the search for light, pixels.
pub const WORK_SIDE_PX: usize = 320;

/// A grey picture, brightness 0…1, row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Gray {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// `width × height` values, row-major, top row first.
    pub data: Vec<f32>,
}

impl Gray {
    /// A black picture.
    pub fn new(width: usize, height: usize) -> Gray {
        Gray { width, height, data: vec![0.0; width * height] }
    }

    /// Brightness of a decoded picture: per pixel the brightest of its colour channels.
    pub fn from_image(img: &DynamicImage) -> Gray {
        let rgb = img.to_rgb32f();
        let (w, h) = rgb.dimensions();
        let data = rgb.pixels().map(|p| p.0[0].max(p.0[1]).max(p.0[2])).collect();
        Gray { width: w as usize, height: h as usize, data }
    }

    /// Brightness of a tiny-skia picture (as `fls-render` draws long exposures): per pixel the
    /// brightest colour channel, un-premultiplied onto black.
    pub fn from_pixmap(pixmap: &tiny_skia::Pixmap) -> Gray {
        let data =
            pixmap.pixels().iter().map(|p| f32::from(p.red().max(p.green()).max(p.blue())) / 255.0).collect();
        Gray { width: pixmap.width() as usize, height: pixmap.height() as usize, data }
    }

    /// The value at (x, y).
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }

    /// Box-averaged by an integer factor (the last partial cells average what they hold).
    pub fn downscaled(&self, factor: usize) -> Gray {
        if factor <= 1 {
            return self.clone();
        }
        let (w, h) = (self.width.div_ceil(factor), self.height.div_ceil(factor));
        let mut sum = vec![0.0f32; w * h];
        let mut count = vec![0u32; w * h];
        for y in 0..self.height {
            let row = (y / factor) * w;
            for x in 0..self.width {
                sum[row + x / factor] += self.at(x, y);
                count[row + x / factor] += 1;
            }
        }
        let data = sum.iter().zip(&count).map(|(s, &c)| s / c.max(1) as f32).collect();
        Gray { width: w, height: h, data }
    }

    /// Blurred in place by `passes` separable box filters of radius `radius` (edges clamp).
    pub fn box_blur(&mut self, radius: usize, passes: usize) {
        if radius == 0 {
            return;
        }
        let (w, h) = (self.width, self.height);
        let mut tmp = vec![0.0f32; w * h];
        for _ in 0..passes {
            box_1d(&self.data, &mut tmp, w, h, radius, true);
            box_1d(&tmp, &mut self.data, w, h, radius, false);
        }
    }
}

/// One box-filter pass along rows (`along_x`) or columns, with a running sum; edges clamp.
fn box_1d(src: &[f32], dst: &mut [f32], w: usize, h: usize, r: usize, along_x: bool) {
    let (n, lines) = if along_x { (w, h) } else { (h, w) };
    let idx = |line: usize, i: usize| if along_x { line * w + i } else { i * w + line };
    let norm = 1.0 / (2 * r + 1) as f32;
    for line in 0..lines {
        let get = |i: isize| src[idx(line, i.clamp(0, n as isize - 1) as usize)];
        let mut acc: f32 = (-(r as isize)..=r as isize).map(get).sum();
        for i in 0..n {
            dst[idx(line, i)] = acc * norm;
            acc += get(i as isize + r as isize + 1) - get(i as isize - r as isize);
        }
    }
}

/// A character-sized piece of light, ready for [`crate::features`].
#[derive(Debug, Clone, PartialEq)]
pub struct Glyph {
    /// `GLYPH_PX × GLYPH_PX` ink values 0…1, row-major, top row first.
    pub pixels: Vec<f32>,
    /// Width ÷ height of the ink's bounding box in the picture.
    pub aspect: f32,
}

/// Why a picture holds no character.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoInk {
    /// The light does not stand clear of the background noise.
    NoLight,
    /// What light there is covers a dot, not a character.
    TooSmall,
}

/// Brightness statistics of a (blurred) picture.
pub(crate) struct Levels {
    /// The median brightness.
    pub background: f32,
    /// The median absolute deviation from it, scaled to a Gaussian σ.
    pub noise: f32,
    /// The 99.9th percentile.
    pub light: f32,
}

impl Levels {
    /// Whether the light stands clear of the background and its noise (else: no character).
    pub fn has_light(&self) -> bool {
        let contrast = self.light - self.background;
        contrast >= 0.08 && contrast >= 10.0 * self.noise
    }

    /// The brightness `share` of the way from the background to the light.
    pub fn level(&self, share: f32) -> f32 {
        self.background + share * (self.light - self.background)
    }
}

/// A picture reduced to at most `long_side_px` on its long side and blurred
/// lightly (two 3 × 3 box passes), with the reduction factor.
pub(crate) fn working_copy(gray: &Gray, long_side_px: usize) -> (Gray, usize) {
    let factor = gray.width.max(gray.height).div_ceil(long_side_px).max(1);
    let mut work = gray.downscaled(factor);
    work.box_blur(1, 2);
    (work, factor)
}

pub(crate) fn levels(data: &[f32]) -> Levels {
    const BINS: usize = 1024;
    let mut hist = [0u32; BINS];
    for &v in data {
        hist[((v.clamp(0.0, 1.0) * (BINS - 1) as f32).round()) as usize] += 1;
    }
    let quantile = |hist: &[u32], q: f64| -> f32 {
        let target = (q * data.len() as f64).ceil().max(1.0) as u64;
        let mut seen = 0u64;
        for (i, &c) in hist.iter().enumerate() {
            seen += u64::from(c);
            if seen >= target {
                return i as f32 / (BINS - 1) as f32;
            }
        }
        1.0
    };
    let background = quantile(&hist, 0.5);
    let mut dev = [0u32; BINS];
    for &v in data {
        let d = (v.clamp(0.0, 1.0) - background).abs();
        dev[((d * (BINS - 1) as f32).round()) as usize] += 1;
    }
    let noise = 1.4826 * quantile(&dev, 0.5);
    let light = quantile(&hist, 0.999);
    Levels { background, noise, light }
}

/// Finds the light in `gray` and turns it into a glyph, or says why there is none.
pub fn extract(gray: &Gray) -> Result<Glyph, NoInk> {
    let (work, _) = working_copy(gray, WORK_SIDE_PX);
    let lv = levels(&work.data);
    if !lv.has_light() {
        return Err(NoInk::NoLight);
    }
    let threshold = lv.level(0.25);
    let mask: Vec<bool> = work.data.iter().map(|&v| v > threshold).collect();
    let keep = significant_ink(&mask, work.width, work.height);
    let (w, h) = (work.width, work.height);
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if keep[y * w + x] {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0 == usize::MAX {
        return Err(NoInk::NoLight);
    }
    let (bw, bh) = ((x1 - x0 + 1) as f32, (y1 - y0 + 1) as f32);
    if bw.max(bh) < 8.0 {
        return Err(NoInk::TooSmall);
    }
    let inner = (GLYPH_PX - 2 * GLYPH_PAD_PX) as f32;
    let scale = inner / bw.max(bh);
    let (ox, oy) = ((GLYPH_PX as f32 - bw * scale) / 2.0, (GLYPH_PX as f32 - bh * scale) / 2.0);
    let mut sum = vec![0.0f32; GLYPH_PX * GLYPH_PX];
    for y in y0..=y1 {
        let gy = ((oy + (y - y0) as f32 * scale) as usize).min(GLYPH_PX - 1);
        for x in x0..=x1 {
            if keep[y * w + x] {
                let gx = ((ox + (x - x0) as f32 * scale) as usize).min(GLYPH_PX - 1);
                sum[gy * GLYPH_PX + gx] += 1.0;
            }
        }
    }
    // Normalise by a high value of the occupied pixels so thin and thick strokes both reach 1.
    let mut occupied: Vec<f32> = sum.iter().copied().filter(|&v| v > 0.0).collect();
    occupied.sort_by(f32::total_cmp);
    let top = occupied[((occupied.len() - 1) as f32 * 0.9) as usize].max(1e-6);
    let mut glyph =
        Gray { width: GLYPH_PX, height: GLYPH_PX, data: sum.iter().map(|v| (v / top).min(1.0)).collect() };
    glyph.box_blur(1, 1);
    Ok(Glyph { pixels: glyph.data, aspect: bw / bh })
}

/// The ink pixels that belong to 8-connected pieces of at least 3 % of the largest piece's area.
fn significant_ink(mask: &[bool], w: usize, h: usize) -> Vec<bool> {
    let (label, areas) = components(mask, w, h);
    let largest = areas.iter().copied().max().unwrap_or(0);
    let min_area = ((largest as f64 * 0.03).ceil() as usize).max(4);
    label.iter().map(|&l| l != 0 && areas[l as usize] >= min_area).collect()
}

/// The 8-connected pieces of `mask` (`w` × `h`, row-major): each pixel's piece (0: not ink;
/// pieces numbered from 1 in reading order) and each piece's area in pixels (index 0 unused).
pub(crate) fn components(mask: &[bool], w: usize, h: usize) -> (Vec<u32>, Vec<usize>) {
    let mut label = vec![0u32; w * h];
    let mut areas: Vec<usize> = vec![0];
    let mut stack = Vec::new();
    for start in 0..w * h {
        if !mask[start] || label[start] != 0 {
            continue;
        }
        let id = areas.len() as u32;
        let mut area = 0;
        label[start] = id;
        stack.push(start);
        while let Some(i) = stack.pop() {
            area += 1;
            let (x, y) = ((i % w) as isize, (i / w) as isize);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as isize || ny >= h as isize {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if mask[j] && label[j] == 0 {
                        label[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        areas.push(area);
    }
    (label, areas)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_alone_holds_no_character() {
        let mut g = Gray::new(200, 150);
        let mut s = 12345u32;
        for v in &mut g.data {
            s = s.wrapping_mul(1664525).wrapping_add(1013904223);
            *v = 0.04 + 0.05 * ((s >> 8) as f32 / (1u32 << 24) as f32);
        }
        assert_eq!(extract(&g), Err(NoInk::NoLight));
    }

    #[test]
    fn a_bar_fills_the_glyph_height_and_keeps_its_aspect() {
        let mut g = Gray::new(300, 300);
        for y in 50..250 {
            for x in 140..160 {
                g.data[y * 300 + x] = 1.0;
            }
        }
        let glyph = extract(&g).expect("a bar is ink");
        assert!((glyph.aspect - 22.0 / 202.0).abs() < 0.05, "aspect {}", glyph.aspect);
        let row = |y: usize| (0..GLYPH_PX).map(|x| glyph.pixels[y * GLYPH_PX + x]).sum::<f32>();
        assert!(row(GLYPH_PX / 2) > 0.5 && row(0) < 1e-3, "middle {} top {}", row(GLYPH_PX / 2), row(0));
    }

    #[test]
    fn a_dot_is_too_small() {
        let mut g = Gray::new(300, 300);
        for y in 148..152 {
            for x in 148..152 {
                g.data[y * 300 + x] = 1.0;
            }
        }
        // Blurred, a 4-pixel dot is either below the light percentile or too small: never a glyph.
        assert!(extract(&g).is_err());
    }

    #[test]
    fn box_blur_keeps_the_mean() {
        let mut g = Gray::new(20, 10);
        g.data[55] = 1.0;
        g.box_blur(2, 2);
        let total: f32 = g.data.iter().sum();
        assert!((total - 1.0).abs() < 1e-4, "{total}");
    }
}
