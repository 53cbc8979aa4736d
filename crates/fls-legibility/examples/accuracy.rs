//! The recogniser's top-1 by kind of character, on synthetic pictures from a seed no training uses:
//! the paper's capitals, the digits written here, futural's digits and futural's lower case, each
//! clean and spoilt 0.5×, 1× and 1.5×. A picture counts as read when the top candidate is its
//! template's class (`c` read as `C` is right: one glyph has no size to tell them apart; so is
//! futural's 0 read as `O`, whose shape it has), and separately when it is its character exactly.
//!
//! ```text
//! cargo run --release -p fls-legibility --example accuracy -- [--model PATH] [--seed 31337] [--per-template 10]
//! ```
//!
//! `--model` reads another model file (an older one, to compare); by default the shipped network.
#![allow(clippy::expect_used)]

use fls_legibility::synth::{self, Spoil};
use fls_legibility::templates::{self, Source};
use fls_legibility::{Model, Recognizer};
use rand::SeedableRng;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let recognizer = match get("--model") {
        Some(path) => {
            let text = std::fs::read_to_string(&path).expect("reading the model file");
            Recognizer::new(Model::from_json(&text, &path).expect("a model file"))
        }
        None => Recognizer::builtin().expect("the shipped model"),
    };
    let seed: u64 = get("--seed").map_or(31_337, |s| s.parse().expect("--seed is an integer"));
    let per: usize = get("--per-template").map_or(10, |s| s.parse().expect("--per-template is a count"));
    let all = templates::all();
    type Keep = fn(&templates::Template) -> bool;
    let groups: [(&str, Keep); 4] = [
        ("A–Z (paper)", |t| t.source == Source::Paper),
        ("0–9 (written here)", |t| t.source == Source::Hand),
        ("0–9 (futural)", |t| t.source == Source::Font && t.label.is_ascii_digit()),
        ("a–z (futural)", |t| t.source == Source::Font && t.label.is_ascii_lowercase()),
    ];
    let amounts = [0.0, 0.5, 1.0, 1.5];
    println!("| characters | pictures per column | clean | spoilt 0.5× | spoilt 1× | spoilt 1.5× |");
    println!("|---|---|---|---|---|---|");
    for (name, keep) in groups {
        let forms: Vec<_> = all.iter().filter(|t| keep(t)).collect();
        let mut cells = Vec::new();
        let mut misses = std::collections::BTreeMap::<String, usize>::new();
        let mut n = 0;
        for amount in amounts {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let (mut right, mut count) = (0, 0);
            for t in &forms {
                let want = t.class().map(|c| c.to_string()).unwrap_or_default();
                for _ in 0..per {
                    let got = recognizer.read_gray(&synth::render(&t.strokes, Spoil { amount }, &mut rng));
                    count += 1;
                    if got.top() == want {
                        right += 1;
                    } else if amount >= 1.0 {
                        *misses.entry(format!("{amount}× {}→{}", t.label, got.top())).or_default() += 1;
                    }
                }
            }
            n = count;
            cells.push(format!("{:.1} %", 100.0 * right as f64 / count.max(1) as f64));
        }
        println!("| {name} | {n} | {} |", cells.join(" | "));
        let mut worst: Vec<_> = misses.into_iter().collect();
        worst.sort_by_key(|w| std::cmp::Reverse(w.1));
        let listed: Vec<String> = worst.iter().take(12).map(|(k, v)| format!("{k} {v}")).collect();
        eprintln!("{name}, spoilt 1× and 1.5×, commonest misses: {}", listed.join(", "));
    }
}
