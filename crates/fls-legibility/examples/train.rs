//! Trains the legibility network and writes `model/legibility.json`.
//!
//! ```text
//! cargo run --release -p fls-legibility --example train -- [--per-class 400] [--epochs 20] [--hidden 64] [--seed 7] [--spoil-max 1.0] [--out PATH]
//! ```
//!
//! Samples: for each class (A–Z, 0–9 and the 19 lower-case letters with shapes of their own;
//! `fls_legibility::templates`), `per-class` synthetic long exposures of its templates
//! (`fls_legibility::synth`, spoilt at random by 0.3…`spoil-max`: wobble, passes, rotation,
//! stretch, width, glow, blur, noise), a tenth of them clean; as many `none` pictures. A held-out
//! set drawn with another seed is scored at the end. Deterministic: the same command writes the
//! same file byte for byte. Takes about three minutes on one core.
#![allow(clippy::expect_used)]

use fls_legibility::model::{argmax, Model, TrainOptions};
use fls_legibility::synth;
use fls_legibility::templates;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn samples(per_class: usize, seed: u64, spoil_max: f64) -> Vec<(Vec<f32>, usize)> {
    synth::training_set(per_class, seed, 0.3..spoil_max, Some(10))
}

/// Prints how many `set` pictures the model reads right and the commonest confusions.
fn report(model: &Model, names: &[String], what: &str, set: &[(Vec<f32>, usize)]) {
    let mut confusions = std::collections::BTreeMap::<(String, String), usize>::new();
    let mut right = 0;
    for (f, c) in set {
        let got = argmax(&model.probabilities(f));
        if got == *c {
            right += 1;
        } else {
            *confusions.entry((names[*c].clone(), names[got].clone())).or_default() += 1;
        }
    }
    eprintln!("{what}: {right}/{} right ({:.1} %)", set.len(), 100.0 * right as f64 / set.len() as f64);
    let mut worst: Vec<_> = confusions.into_iter().collect();
    worst.sort_by_key(|w| std::cmp::Reverse(w.1));
    for ((want, got), n) in worst.iter().take(15) {
        eprintln!("  {want} read as {got}: {n}");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |name: &str, default: &str| -> String {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
            .unwrap_or_else(|| default.into())
    };
    let per_class: usize = get("--per-class", "400").parse().expect("--per-class is a count");
    let epochs: usize = get("--epochs", "20").parse().expect("--epochs is a count");
    let hidden: usize = get("--hidden", "64").parse().expect("--hidden is a count");
    let seed: u64 = get("--seed", "7").parse().expect("--seed is an integer");
    let spoil_max: f64 = get("--spoil-max", "1.0").parse().expect("--spoil-max is a number");
    let out = get("--out", concat!(env!("CARGO_MANIFEST_DIR"), "/model/legibility.json"));
    let t0 = std::time::Instant::now();
    let train = samples(per_class, seed, spoil_max);
    eprintln!("{} training samples in {:.1} s", train.len(), t0.elapsed().as_secs_f64());
    let opts = TrainOptions { epochs, hidden, ..TrainOptions::default() };
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
    let mut model = Model::train(&train, templates::class_names(), &opts, &mut rng, |e, loss, acc| {
        eprintln!("epoch {e:>3}: loss {loss:.3}, training accuracy {:.1} %", 100.0 * acc);
    })
    .expect("training");
    // Temperature: fitted on pictures spoilt beyond the training range (up to 1.8×), where
    // characters really become doubtful, so that scores below 1 mean something.
    let doubtful = synth::training_set(per_class / 4, seed + 2000, 1.0..1.8, None);
    let nll = model.calibrate(&doubtful);
    eprintln!(
        "temperature {:.2} (mean -log p {nll:.3} on {} doubtful pictures)",
        model.temperature,
        doubtful.len()
    );
    let names = templates::class_names();
    report(&model, &names, "held-out (training range)", &samples(per_class / 4, seed + 1000, spoil_max));
    report(&model, &names, "doubtful (spoilt 1.0-1.8x)", &doubtful);
    std::fs::write(&out, model.to_json()).expect("writing the model");
    eprintln!("wrote {out} in {:.0} s", t0.elapsed().as_secs_f64());
}
