//! Scoring one 640×480 long exposure (issue 15: ≤ 50 ms on one core), and reading a word (issue 29).
#![allow(missing_docs, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, Criterion};
use fls_legibility::synth::{self, Spoil};
use fls_legibility::{templates, Recognizer};
use rand::SeedableRng;

fn bench(c: &mut Criterion) {
    let recognizer = Recognizer::builtin().expect("builtin model");
    let s = templates::letter_templates().into_iter().find(|t| t.label == 'S').expect("S");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    // A 640×480 picture: the synthetic renderer's size is random, so scale one up by nearest pixel.
    let small = synth::render(&s.strokes, Spoil { amount: 0.7 }, &mut rng);
    let mut img = image::GrayImage::new(640, 480);
    for (x, y, p) in img.enumerate_pixels_mut() {
        let (sx, sy) = (x as usize * small.width / 640, y as usize * small.height / 480);
        p.0 = [(small.at(sx, sy) * 255.0) as u8];
    }
    let img = image::DynamicImage::ImageLuma8(img);
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).expect("png");
    c.bench_function("legibility: decode + read a 640x480 PNG", |b| {
        b.iter(|| recognizer.read_bytes(&png, "bench").expect("reads"))
    });
    c.bench_function("legibility: read a decoded 640x480 picture", |b| {
        b.iter(|| recognizer.read(&img, "bench").expect("reads"))
    });
    // A word: HELLO planned as `fls plan --text` does and drawn as `fls illuminate` draws its long
    // exposure (480 × 640), read as a row of five glyphs.
    let layout = fls_mopl::text::TextLayout { height_m: 0.6, capital_width_m: 0.4, spacing_m: 0.0 };
    let text = fls_mopl::text::layout("HELLO", fls_mopl::text::Font::futural(), &layout).expect("lays out");
    let plan = fls_mopl::plan_shape(&text.shape, &fls_mopl::PlannerSettings::default()).expect("plans");
    let light = fls_render::exposure::trajectory_light(&plan.trajectory);
    let exposure = fls_render::exposure::long_exposure(&light, &fls_render::LongExposureOptions::default())
        .expect("draws");
    let word = fls_legibility::glyph::Gray::from_pixmap(&exposure.pixmap);
    assert_eq!(recognizer.read_word_gray(&word).text, "HELLO");
    c.bench_function("legibility: read a 480x640 long exposure of HELLO as a word", |b| {
        b.iter(|| recognizer.read_word_gray(&word))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
