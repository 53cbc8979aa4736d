//! The recogniser's accuracy with stated thresholds (issues 15 and 29), on pictures it was not
//! trained on: `fls-render`'s clean long exposures of the 26 planned letters (≥ 25 of 26 read
//! right) and of futural's a–z and 0–9 planned alone as `fls plan --text` does (≥ 35 of 36 read as
//! their class), and freshly spoilt synthetic pictures from a seed the training never used (≥ 90 %
//! right over all, and per kind at least what the network read before it learnt lower case).
#![allow(clippy::expect_used, clippy::unwrap_used)]

use fls_legibility::synth::{self, Spoil};
use fls_legibility::templates::Source;
use fls_legibility::{glyph::Gray, templates, Recognizer, NONE};
use fls_mopl::{letters, plan_shape, PlannerSettings};
use rand::SeedableRng;

#[test]
fn clean_renders_of_the_26_planned_letters_read_right() {
    let r = Recognizer::builtin().unwrap();
    let mut right = Vec::new();
    let mut wrong = Vec::new();
    for c in letters::builtin_letters() {
        let plan = plan_shape(&letters::builtin(c).unwrap(), &PlannerSettings::default()).unwrap();
        let light = fls_render::exposure::trajectory_light(&plan.trajectory);
        let exposure =
            fls_render::exposure::long_exposure(&light, &fls_render::LongExposureOptions::default()).unwrap();
        let reading = r.read_gray(&Gray::from_pixmap(&exposure.pixmap));
        let total: f64 = reading.candidates.iter().map(|c| c.score).sum();
        assert!(total <= 1.0 + 1e-9, "{c}: scores sum to {total}");
        if reading.top() == c.to_string() {
            right.push(c);
        } else {
            wrong.push(format!("{c}->{}", reading.top()));
        }
    }
    assert!(right.len() >= 25, "{}/26 right; misses {wrong:?}", right.len());
}

#[test]
fn futurals_lower_case_and_digits_planned_alone_read_as_their_class() {
    // A glyph alone has no size: c counts when read as its class C, futural's 0 (the paper's O's
    // shape) when read as O (docs/notes/legibility.md).
    let r = Recognizer::builtin().unwrap();
    let layout = fls_mopl::text::TextLayout { height_m: 0.6, capital_width_m: 0.4, spacing_m: 0.0 };
    let mut wrong = Vec::new();
    for c in ('a'..='z').chain('0'..='9') {
        let t = fls_mopl::text::layout(&c.to_string(), fls_mopl::text::Font::futural(), &layout).unwrap();
        let plan = plan_shape(&t.shape, &PlannerSettings::default()).unwrap();
        let light = fls_render::exposure::trajectory_light(&plan.trajectory);
        let exposure =
            fls_render::exposure::long_exposure(&light, &fls_render::LongExposureOptions::default()).unwrap();
        let top = r.read_gray(&Gray::from_pixmap(&exposure.pixmap)).top().to_string();
        let class = if c == '0' { 'O' } else { templates::class_of(c).unwrap() };
        if top != class.to_string() {
            wrong.push(format!("{c}->{top}"));
        }
    }
    assert!(wrong.len() <= 1, "misses {wrong:?}");
}

#[test]
fn spoilt_pictures_from_an_unseen_seed_read_right_nine_times_in_ten() {
    let r = Recognizer::builtin().unwrap();
    let all = templates::all();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(987_654);
    // Per kind: right, pictures.
    let mut kinds = std::collections::BTreeMap::<&str, (usize, usize)>::new();
    for t in &all {
        let kind = match (t.source, t.label.is_ascii_digit()) {
            (Source::Paper, _) => "A–Z",
            (Source::Hand, _) => "0–9 written here",
            (Source::Font, true) => "0–9 futural",
            (Source::Font, false) => "a–z futural",
        };
        for k in 0..4 {
            let g = synth::render(&t.strokes, Spoil { amount: 0.5 + 0.15 * k as f64 }, &mut rng);
            let entry = kinds.entry(kind).or_default();
            entry.1 += 1;
            if r.read_gray(&g).top() == t.class().unwrap().to_string() {
                entry.0 += 1;
            }
        }
    }
    let (right, n) = kinds.values().fold((0, 0), |(a, b), (r, n)| (a + r, b + n));
    assert!(right as f64 >= 0.9 * n as f64, "{right}/{n} right");
    // The network that read A–Z and 0–9 only (before issue 29: the model file of commit 02eadc1,
    // loaded in this test's place) read these very pictures' capitals 206/208 and written digits
    // 80/80 right: learning lower case must not read fewer.
    let least =
        [("A–Z", 206.0 / 208.0), ("0–9 written here", 1.0), ("0–9 futural", 0.95), ("a–z futural", 0.95)];
    for (kind, least) in least {
        let (right, n) = kinds[kind];
        assert!(right as f64 >= least * n as f64, "{kind}: {right}/{n} right");
    }
}

#[test]
fn pictures_without_a_character_read_as_none() {
    let r = Recognizer::builtin().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    // Dark noise alone.
    let mut g = Gray::new(640, 480);
    let noise = rand_distr::Normal::new(0.04f32, 0.025).unwrap();
    for v in &mut g.data {
        *v = rand_distr::Distribution::sample(&noise, &mut rng).clamp(0.0, 1.0);
    }
    let reading = r.read_gray(&g);
    assert_eq!(reading.top(), NONE, "{:?}", reading.candidates);
    assert_eq!(reading.candidates.len(), 1);
    // A uniformly bright picture has no light standing out either.
    let flat = Gray { width: 100, height: 100, data: vec![0.8; 10_000] };
    assert_eq!(r.read_gray(&flat).top(), NONE);
}

#[test]
fn a_jpeg_and_a_png_of_the_same_letter_read_alike() {
    let r = Recognizer::builtin().unwrap();
    let plan = plan_shape(&letters::builtin('N').unwrap(), &PlannerSettings::default()).unwrap();
    let light = fls_render::exposure::trajectory_light(&plan.trajectory);
    let png = fls_render::long_exposure_png(&light, &fls_render::LongExposureOptions::default()).unwrap();
    let img = image::load_from_memory(&png).unwrap();
    let mut jpeg = Vec::new();
    img.to_rgb8().write_to(&mut std::io::Cursor::new(&mut jpeg), image::ImageFormat::Jpeg).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (p, j) = (dir.path().join("n.png"), dir.path().join("n.jpg"));
    std::fs::write(&p, &png).unwrap();
    std::fs::write(&j, &jpeg).unwrap();
    assert_eq!(r.read_file(&p).unwrap().top(), "N");
    assert_eq!(r.read_file(&j).unwrap().top(), "N");
    let err = r.read_file(&dir.path().join("missing.png")).unwrap_err();
    assert!(err.is_bad_input() && err.to_string().contains("missing.png"), "{err}");
    std::fs::write(dir.path().join("junk.png"), b"not a picture").unwrap();
    let err = r.read_file(&dir.path().join("junk.png")).unwrap_err();
    assert!(err.is_bad_input() && err.to_string().contains("junk.png"), "{err}");
}

#[test]
fn ranks_and_scores_agree() {
    let r = Recognizer::builtin().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let s = templates::letter_templates().into_iter().find(|t| t.label == 'S').unwrap();
    let reading = r.read_gray(&synth::render(&s.strokes, Spoil { amount: 1.0 }, &mut rng));
    let top = reading.top().to_string();
    assert_eq!(reading.rank_of(&top), Some(1));
    let total: f64 = reading.probabilities.iter().map(|(_, p)| p).sum();
    assert!((total - 1.0).abs() < 1e-4, "{total}");
    for pair in reading.candidates.windows(2) {
        assert!(pair[0].score >= pair[1].score, "{:?}", reading.candidates);
    }
    assert_eq!(reading.rank_of("?"), None);
    assert_eq!(reading.rank_of("s"), reading.rank_of("S"));
}

#[test]
fn training_is_deterministic_and_learns_its_own_pictures() {
    use fls_legibility::model::{argmax, Model, TrainOptions};
    let set = synth::training_set(3, 99, 0.3..1.0, Some(3));
    assert_eq!(set, synth::training_set(3, 99, 0.3..1.0, Some(3)), "same seed, same pictures");
    assert!(set.len() >= 100, "{} samples", set.len());
    let opts = TrainOptions { hidden: 16, epochs: 30, ..TrainOptions::default() };
    let train = |seed| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        Model::train(&set, templates::class_names(), &opts, &mut rng, |_, _, _| {}).unwrap()
    };
    let (a, b) = (train(1), train(1));
    assert_eq!(a.to_json(), b.to_json(), "same seed, same model file");
    let right = set.iter().filter(|(f, c)| argmax(&a.probabilities(f)) == *c).count();
    assert!(right as f64 >= 0.95 * set.len() as f64, "{right}/{}", set.len());
}
