//! `fls letters`: every character that can be planned, where its strokes come from, and its
//! segment counts.

use anyhow::Result;

// Arguments of `fls letters`.
#[derive(clap::Args)]
pub struct LettersArgs {
    /// Print a JSON list of {letter, source, lit, dark, return, total, control_points} instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs `fls letters`.
pub fn run(args: LettersArgs) -> Result<()> {
    let rows = fls_lab::planning::glyph_rows()?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    println!("letter  source   lit  dark  return  total  control points");
    for r in rows {
        let n = r.counts;
        println!(
            "{:>6}  {:<7}  {:>3}  {:>4}  {:>6}  {:>5}  {:>14}",
            r.letter, r.source, n.lit, n.dark, n.return_, n.total, r.control_points
        );
    }
    Ok(())
}
