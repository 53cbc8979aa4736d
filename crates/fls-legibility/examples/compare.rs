//! Compares the shipped network with a nearest-template recogniser over the same features (each
//! picture takes the class of the clean template render nearest to it in feature space), on
//! synthetic pictures from an unseen seed at three strengths of spoiling and, optionally, on
//! folders of pictures named after the character they show (`N.png`, `O.jpg`, …).
//!
//! ```text
//! cargo run --release -p fls-legibility --example compare -- [DIR…]
//! ```
#![allow(clippy::expect_used)]

use fls_legibility::synth::{self, Spoil};
use fls_legibility::{features, glyph, templates, Recognizer};
use rand::SeedableRng;

struct NearestTemplate {
    prototypes: Vec<(Vec<f32>, char)>,
}

impl NearestTemplate {
    fn new() -> Self {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let prototypes = templates::all()
            .iter()
            .filter_map(|t| {
                let g = synth::render(&t.strokes, Spoil { amount: 0.0 }, &mut rng);
                Some((features::features(&glyph::extract(&g).ok()?), t.label))
            })
            .collect();
        NearestTemplate { prototypes }
    }

    fn read(&self, gray: &glyph::Gray) -> String {
        let Ok(g) = glyph::extract(gray) else { return "none".into() };
        let f = features::features(&g);
        let dist = |p: &[f32]| p.iter().zip(&f).map(|(a, b)| (a - b).powi(2)).sum::<f32>();
        self.prototypes
            .iter()
            .min_by(|a, b| dist(&a.0).total_cmp(&dist(&b.0)))
            .map_or("none".into(), |p| p.1.to_string())
    }
}

fn main() {
    let network = Recognizer::builtin().expect("builtin model");
    let nearest = NearestTemplate::new();
    let all = templates::all();
    println!("| pictures | n | network top-1 | nearest template top-1 |\n|---|---|---|---|");
    for amount in [0.5, 1.0, 1.5] {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(424_242);
        let (mut a, mut b, mut n) = (0, 0, 0);
        for t in &all {
            for _ in 0..10 {
                let g = synth::render(&t.strokes, Spoil { amount }, &mut rng);
                let want = t.label.to_string();
                a += usize::from(network.read_gray(&g).top() == want);
                b += usize::from(nearest.read(&g) == want);
                n += 1;
            }
        }
        println!(
            "| synthetic, spoilt {amount}× | {n} | {:.1} % | {:.1} % |",
            100.0 * a as f64 / n as f64,
            100.0 * b as f64 / n as f64
        );
    }
    for dir in std::env::args().skip(1) {
        let (mut a, mut b, mut n) = (0, 0, 0);
        let mut misses = Vec::new();
        let mut paths: Vec<_> =
            std::fs::read_dir(&dir).expect("a folder").filter_map(|e| e.ok().map(|e| e.path())).collect();
        paths.sort();
        for path in paths {
            let stem = path.file_stem().map(|s| s.to_string_lossy().to_uppercase()).unwrap_or_default();
            if stem.chars().count() != 1 {
                continue;
            }
            let Ok(img) = image::open(&path) else { continue };
            let gray = glyph::Gray::from_image(&img);
            let (x, y) = (network.read_gray(&gray).top().to_string(), nearest.read(&gray));
            a += usize::from(x == stem);
            b += usize::from(y == stem);
            if x != stem || y != stem {
                misses.push(format!("{stem}: network {x}, nearest {y}"));
            }
            n += 1;
        }
        println!("| {dir} | {n} | {a}/{n} | {b}/{n} |");
        for m in misses {
            eprintln!("  {m}");
        }
    }
}
