//! Every letter's fleet plan at K = 2, 3, 4 as one table to keep (tab-separated), and the
//! comparison of two such tables: the record that a change to the split search leaves every
//! letter's illumination no worse (issue 29).
//!
//! ```text
//! cargo run --release -p fls-mopl --example 05_fleet_table > new.tsv
//! cargo run --release -p fls-mopl --example 05_fleet_table -- --compare old.tsv new.tsv
//! cargo run --release -p fls-mopl --example 05_fleet_table -- [LETTERS] [K…]
//! ```
//!
//! Two configurations per letter: `illuminate`, what `fls illuminate --fls K` plans (the paper's
//! per-letter speeds — 0.25 m/s constant for S and O, 0.75 m/s and 0.1 m/s² for the rest — the
//! reference profile and even spacing), and `plan`, what `fls plan --fls K` plans (0.75 m/s,
//! 0.1 m/s², the exact profile). Each row: the configuration, the letter, K, the illumination, its
//! lower bound, the closest approach (checked by `check_separation` on the timed plan), the FLSs
//! that draw and the planning time.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::collections::BTreeMap;

use fls_mopl::fleet::{check_separation, plan_fleet, FleetOptions, SeparationRules};
use fls_mopl::{letters, PathOptions, PlannerSettings, Profile};

fn configurations(letter: char) -> [(&'static str, PlannerSettings, PathOptions); 2] {
    let constant = matches!(letter, 'S' | 'O');
    let paper = PlannerSettings {
        speed_mps: if constant { 0.25 } else { 0.75 },
        accel_mps2: if constant { 0.0 } else { 0.1 },
        profile: Profile::Reference,
        ..PlannerSettings::default()
    };
    [
        ("illuminate", paper, PathOptions { even_spacing: true, ..PathOptions::default() }),
        ("plan", PlannerSettings::default(), PathOptions::default()),
    ]
}

/// (configuration, letter, K) → illumination, s.
fn read_table(path: &str) -> BTreeMap<(String, String, usize), f64> {
    let text = std::fs::read_to_string(path).expect("read the table");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            ((f[0].to_string(), f[1].to_string(), f[2].parse().unwrap()), f[3].parse().unwrap())
        })
        .collect()
}

fn compare(old: &str, new: &str) {
    let (old, new) = (read_table(old), read_table(new));
    let (mut equal, mut better, mut worse, mut missing) = (0, 0, 0, 0);
    for (key, was) in &old {
        let Some(now) = new.get(key) else {
            missing += 1;
            println!("missing\t{}\t{}\tK={}", key.0, key.1, key.2);
            continue;
        };
        // Illuminations are whole ticks (1/30 s): half a tick tells equal from different.
        if (now - was).abs() < 1.0 / 60.0 {
            equal += 1;
        } else if now < was {
            better += 1;
            println!("better\t{}\t{}\tK={}\t{was:.3} → {now:.3} s", key.0, key.1, key.2);
        } else {
            worse += 1;
            println!("WORSE\t{}\t{}\tK={}\t{was:.3} → {now:.3} s", key.0, key.1, key.2);
        }
    }
    println!("{} plans: {equal} equal, {better} better, {worse} worse, {missing} missing", old.len());
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--compare") {
        compare(&args[1], &args[2]);
        return;
    }
    let text = args.first().cloned().unwrap_or_else(|| "ABCDEFGHIJKLMNOPQRSTUVWXYZ".into());
    let ks: Vec<usize> = if args.len() > 1 {
        args[1..].iter().map(|a| a.parse().expect("K")).collect()
    } else {
        vec![2, 3, 4]
    };
    println!("# configuration\tletter\tK\tillumination_s\tlower_bound_s\tclosest_m\tdrawing\tplan_s");
    for c in text.chars() {
        let shape = letters::builtin(c).expect("a built-in letter");
        for (name, settings, options) in configurations(c) {
            for &k in &ks {
                let opts = FleetOptions { drones: k, ..FleetOptions::default() };
                let t0 = std::time::Instant::now();
                let p = plan_fleet(&shape, &settings, &options, &opts).expect("a fleet plan");
                let dt = t0.elapsed().as_secs_f64();
                let trajectories: Vec<_> = p.drones.iter().map(|d| d.trajectory.clone()).collect();
                let closest = check_separation(&trajectories, &SeparationRules::from(&opts))
                    .expect("the timed plan keeps the separation");
                let drawing = p.drones.iter().filter(|d| !d.pieces.is_empty()).count();
                println!(
                    "{name}\t{c}\t{k}\t{:.4}\t{:.4}\t{:.4}\t{drawing}\t{dt:.3}",
                    p.illumination_s, p.lower_bound_s, closest.distance_m
                );
            }
        }
    }
}
