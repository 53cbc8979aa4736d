//! The recogniser's accuracy with stated thresholds (issue 15), on pictures it was not trained on:
//! `fls-render`'s clean long exposures of the 26 planned letters (≥ 25 of 26 read right), and
//! freshly spoilt synthetic pictures from a seed the training never used (≥ 90 % right).
#![allow(clippy::expect_used, clippy::unwrap_used)]

use fls_legibility::synth::{self, Spoil};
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
fn spoilt_pictures_from_an_unseen_seed_read_right_nine_times_in_ten() {
    let r = Recognizer::builtin().unwrap();
    let all = templates::all();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(987_654);
    let (mut right, mut n) = (0, 0);
    for t in &all {
        for k in 0..4 {
            let g = synth::render(&t.strokes, Spoil { amount: 0.5 + 0.15 * k as f64 }, &mut rng);
            n += 1;
            if r.read_gray(&g).top() == t.label.to_string() {
                right += 1;
            }
        }
    }
    assert!(right as f64 >= 0.9 * n as f64, "{right}/{n} right");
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
