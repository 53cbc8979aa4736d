//! The multi-FLS report (issue 14): for each letter and K = 1…4 FLSs, illumination, Δ_Traj, the
//! closest approach, the legibility score and how many FLSs drew, from four `fls illuminate --fls K`
//! runs. Prints a Markdown table and writes two grouped-bar pictures.
//!
//! ```text
//! for k in 1 2 3 4; do fls illuminate ABCDEFGHIJKLMNOPQRSTUVWXYZ --fls $k --localization truth --out runs/fleet$k; done
//! cargo run --release -p fls --example fleet_report -- runs/fleet1 runs/fleet2 runs/fleet3 runs/fleet4 docs/images
//! ```
#![allow(clippy::expect_used, clippy::unwrap_used, missing_docs)]

use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    assert!(args.len() >= 2, "usage: fleet_report RUN_K1 [RUN_K2 …] OUT_DIR");
    let (runs, out) = args.split_at(args.len() - 1);
    let letters: Vec<char> = ('A'..='Z').collect();
    let read = |run: &str, l: char| -> Option<serde_json::Value> {
        let text = std::fs::read_to_string(Path::new(run).join(l.to_string()).join("summary.json")).ok()?;
        serde_json::from_str(&text).ok()
    };
    let series: Vec<String> =
        (1..=runs.len()).map(|k| if k == 1 { "1 FLS".into() } else { format!("{k} FLSs") }).collect();
    let mut illum = Vec::new();
    let mut delta = Vec::new();
    let mut head = String::from("| letter |");
    for s in &series {
        head += &format!(" {s}: illumination (s) / Δ_Traj lit (mm) / closest (m) / legibility / drawing |");
    }
    println!("{head}\n|---|{}", "---|".repeat(series.len()));
    for &l in &letters {
        let mut row = format!("| {l} |");
        let (mut i_row, mut d_row) = (Vec::new(), Vec::new());
        for run in runs {
            match read(run, l) {
                Some(s) => {
                    let il = s["illumination_s"].as_f64().unwrap_or(f64::NAN);
                    let d = s["delta_traj_lit_mm"].as_f64().unwrap_or(f64::NAN);
                    let closest =
                        s["min_separation_m"].as_f64().map_or("–".to_string(), |v| format!("{v:.2}"));
                    let leg = s["legibility"]["intended_score"]
                        .as_f64()
                        .map_or("–".to_string(), |v| format!("{v:.2}"));
                    // FLSs that drew (the others stayed parked: fewer were faster).
                    let drawing = s["drawing"].as_u64().unwrap_or(1);
                    row += &format!(" {il:.1} / {d:.1} / {closest} / {leg} / {drawing} |");
                    i_row.push(il);
                    d_row.push(d);
                }
                None => {
                    row += " – |";
                    i_row.push(f64::NAN);
                    d_row.push(f64::NAN);
                }
            }
        }
        println!("{row}");
        illum.push((l.to_string(), i_row));
        delta.push((l.to_string(), d_row));
    }
    let names: Vec<&str> = series.iter().map(String::as_str).collect();
    let out = Path::new(&out[0]);
    let png =
        fls_render::grouped_bars_png(&illum, &names, "Illumination of one pass with 1–4 FLSs", "s").unwrap();
    std::fs::write(out.join("fleet_illumination.png"), png).unwrap();
    let png = fls_render::grouped_bars_png(
        &delta,
        &names,
        "Δ_Traj (lit form) of the whole letter with 1–4 FLSs",
        "mm",
    )
    .unwrap();
    std::fs::write(out.join("fleet_delta_traj.png"), png).unwrap();
}
