//! Shares letters among 1–4 FLSs and prints each plan's illumination against the single FLS's,
//! its lower bound (so its optimality gap) and the closest approach.
//!
//! ```text
//! cargo run --release -p fls-mopl --example 04_fleet -- [LETTERS] [K…]
//! ```
#![allow(clippy::expect_used)]

use fls_mopl::fleet::{plan_fleet, FleetOptions};
use fls_mopl::{letters, PathOptions, PlannerSettings, Profile};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let text = args.first().cloned().unwrap_or_else(|| "NOSE".into());
    let ks: Vec<usize> = if args.len() > 1 {
        args[1..].iter().map(|a| a.parse().expect("K")).collect()
    } else {
        vec![1, 2, 3, 4]
    };
    // The fls pipeline's planner settings: the paper's timing (reference profile), even spacing.
    let settings = PlannerSettings { profile: Profile::Reference, ..PlannerSettings::default() };
    let options = PathOptions { even_spacing: true, ..PathOptions::default() };
    println!("| letter | K | pieces | illumination (s) | ÷ K = 1 | lower bound (s) | gap | closest (m) | assignments | plan time |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for c in text.chars() {
        let shape = letters::builtin(c).expect("a built-in letter");
        let mut single = None;
        for &k in &ks {
            let t0 = std::time::Instant::now();
            let candidates = std::env::var("CANDIDATES").ok().and_then(|v| v.parse().ok()).unwrap_or(40);
            let depth = std::env::var("DEPTH").ok().and_then(|v| v.parse().ok()).unwrap_or(0.5);
            let opts =
                FleetOptions { drones: k, candidates, downwash_depth_m: depth, ..FleetOptions::default() };
            match plan_fleet(&shape, &settings, &options, &opts) {
                Ok(p) => {
                    if std::env::var("DETAIL").is_ok() {
                        for d in &p.drones {
                            let pieces: Vec<String> = d
                                .pieces
                                .iter()
                                .map(|&i| {
                                    let q = &p.pieces[i];
                                    format!("s{}.{}/{}", q.stroke, q.part, q.parts)
                                })
                                .collect();
                            eprintln!(
                                "  FLS {} spot {:.2},{:.2} delay {:.2} s pieces {:?}",
                                d.index, d.spot.x, d.spot.y, d.start_delay_s, pieces
                            );
                        }
                    }
                    let one = *single.get_or_insert(p.illumination_s);
                    println!(
                        "| {c} | {k} | {} | {:.2} | {:.2} | {:.2} | {:.0} % | {:.3} | {} | {:.2} s |",
                        p.pieces.len(),
                        p.illumination_s,
                        p.illumination_s / one,
                        p.lower_bound_s,
                        100.0 * (p.illumination_s / p.lower_bound_s - 1.0),
                        p.closest.distance_m,
                        p.assignments,
                        t0.elapsed().as_secs_f64()
                    );
                }
                Err(e) => println!("| {c} | {k} | – | {e} |"),
            }
        }
    }
}
