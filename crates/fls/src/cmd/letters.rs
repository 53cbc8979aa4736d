//! `fls letters`: the built-in letters and their segment counts.

use anyhow::Result;
use fls_mopl::{letters, PlannerSettings, WritingPath};

/// Arguments of `fls letters`.
#[derive(clap::Args)]
pub struct LettersArgs {
    /// Print a JSON list of {letter, lit, dark, return, total} instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs `fls letters`.
pub fn run(args: LettersArgs) -> Result<()> {
    let mut rows = Vec::new();
    for c in letters::builtin_letters() {
        let shape = letters::builtin(c)?;
        // Segment counts need only the writing path, not a sampled trajectory.
        let s = PlannerSettings::default();
        let path = WritingPath::from_strokes(&shape.scaled_strokes(s.width_m, s.height_m))?;
        rows.push((c, path.counts(), shape.strokes.iter().map(Vec::len).sum::<usize>()));
    }
    if args.json {
        let list: Vec<serde_json::Value> = rows
            .iter()
            .map(|(c, n, _)| {
                serde_json::json!({"letter": c.to_string(), "lit": n.lit, "dark": n.dark, "return": n.return_, "total": n.total})
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&list)?);
    } else {
        println!("letter  lit  dark  return  total  control points");
        for (c, n, points) in rows {
            println!("{c:>6}  {:>3}  {:>4}  {:>6}  {:>5}  {points:>14}", n.lit, n.dark, n.return_, n.total);
        }
    }
    Ok(())
}
