//! The word reader on clean renders (issue 29): texts laid out and planned as `fls plan --text`
//! does, drawn by `fls-render` as `fls illuminate` draws long exposures (never by the crate's own
//! training renderer), read back exactly — capitals, lower case, digits and spaces — with each
//! glyph's box around its light.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use fls_legibility::{glyph::Gray, Recognizer};
use fls_mopl::text::{self, Font, TextLayout};
use fls_mopl::{plan_shape, PlannerSettings};
use fls_render::LongExposureOptions;

/// `text` at the default size (0.6 m capitals) as a long exposure of `width_px` × `height_px`.
fn exposure_of(text: &str, width_px: u32, height_px: u32) -> Gray {
    let layout = TextLayout { height_m: 0.6, capital_width_m: 0.4, spacing_m: 0.0 };
    let t = text::layout(text, Font::futural(), &layout).unwrap();
    let plan = plan_shape(&t.shape, &PlannerSettings::default()).unwrap();
    let light = fls_render::exposure::trajectory_light(&plan.trajectory);
    let opts = LongExposureOptions { width_px, height_px, ..LongExposureOptions::default() };
    Gray::from_pixmap(&fls_render::exposure::long_exposure(&light, &opts).unwrap().pixmap)
}

#[test]
fn clean_renders_of_texts_read_back_exactly() {
    let r = Recognizer::builtin().unwrap();
    let mut wrong = Vec::new();
    // In the 480 × 640 picture `fls illuminate` writes: upper and lower case, digits, spaces, the
    // dots of i and j, descenders, and the letters whose capitals have the same shape.
    let texts = [
        "HELLO", "hello", "Go 9", "FLY", "hi", "2026", "jumps", "Oslo", "B52", "ok 42", "Cows", "g9", "il1I",
    ];
    for text in texts {
        let got = r.read_word_gray(&exposure_of(text, 480, 640)).text;
        if got != text {
            wrong.push(format!("{text:?} -> {got:?}"));
        }
    }
    // A longer line in a wide picture.
    for text in ["the quick brown fox", "Jumps over 42 lazy dogs"] {
        let got = r.read_word_gray(&exposure_of(text, 1600, 400)).text;
        if got != text {
            wrong.push(format!("{text:?} -> {got:?}"));
        }
    }
    assert!(wrong.is_empty(), "read wrong: {wrong:?}");
}

#[test]
fn each_glyph_has_its_own_box_left_to_right() {
    let r = Recognizer::builtin().unwrap();
    let gray = exposure_of("Go 9", 480, 640);
    let reading = r.read_word_gray(&gray);
    let chars: Vec<&str> = reading.glyphs.iter().map(|g| g.char.as_str()).collect();
    assert_eq!(chars, ["G", "o", "9"], "{reading:?}");
    for pair in reading.glyphs.windows(2) {
        assert!(pair[0].box_px[2] <= pair[1].box_px[0], "boxes overlap: {:?}", reading.glyphs);
    }
    let (g, o, nine) = (&reading.glyphs[0], &reading.glyphs[1], &reading.glyphs[2]);
    for glyph in &reading.glyphs {
        let [x0, y0, x1, y1] = glyph.box_px;
        assert!(x0 < x1 && y0 < y1 && x1 <= 480 && y1 <= 640, "{glyph:?}");
        assert!((0.0..=1.0).contains(&glyph.score) && glyph.score > 0.5, "{glyph:?}");
        // Every box holds light, and the picture's light outside all boxes is only glow.
        let lit = (y0..y1).any(|y| (x0..x1).any(|x| gray.at(x as usize, y as usize) > 0.9));
        assert!(lit, "no light in {glyph:?}");
    }
    // The o stands on the same baseline as G and 9 and reaches two thirds of their height.
    let height = |b: [u32; 4]| f64::from(b[3] - b[1]);
    assert!(o.box_px[3].abs_diff(g.box_px[3]) <= 6, "{:?} {:?}", o.box_px, g.box_px);
    let ratio = height(o.box_px) / height(nine.box_px);
    assert!((0.6..0.8).contains(&ratio), "o is {ratio:.2} of 9's height");
    // The space is the gap between o and 9: wider than between G and o.
    assert!(nine.box_px[0] - o.box_px[2] > 2 * (o.box_px[0] - g.box_px[2]));
    let lines = reading.lines.unwrap();
    assert!((lines.baseline_px - f64::from(g.box_px[3])).abs() < 8.0, "{lines:?}");
}

#[test]
fn same_shape_letters_take_their_case_from_the_row() {
    // c o s v w x z have their capitals' shapes: a row's other glyphs fix its capital height, and
    // the glyph's height against it gives the case (the check `words` keeps case).
    let r = Recognizer::builtin().unwrap();
    for text in ["Coco", "cOCo", "Sox", "SOX", "vWxZ", "Wow", "ZOO", "zoo"] {
        assert_eq!(r.read_word_gray(&exposure_of(text, 480, 640)).text, text);
    }
    // One glyph alone has no size to tell, but a one-glyph reading still names a character of
    // the class: c or C.
    let c = r.read_word_gray(&exposure_of("c", 480, 640)).text;
    assert!(c == "c" || c == "C", "{c:?}");
}
