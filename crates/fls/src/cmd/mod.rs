//! One module per subcommand: its clap arguments and a `run` function.

pub mod export;
pub mod figures;
pub mod fly;
pub mod illuminate;
pub mod letters;
pub mod localize;
pub mod metric;
pub mod plan;
pub mod sim;
pub mod sim_options;
pub mod study;

/// Reads a trajectory file given as `--trajectory`: the trajectory CSV (`.csv`, as `fls plan
/// --format csv` writes it) or the reference JSON (anything else).
pub fn read_trajectory(path: &std::path::Path) -> anyhow::Result<fls_core::Trajectory> {
    use anyhow::Context;
    if !path.is_file() {
        return Err(crate::exit::bad_input(format!("--trajectory {}: no such file", path.display())));
    }
    let is_csv = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if is_csv {
        let file = std::fs::File::open(path).map_err(|e| {
            crate::exit::bad_input(format!("--trajectory {}: cannot open: {e}", path.display()))
        })?;
        fls_core::Trajectory::read_csv(std::io::BufReader::new(file), &path.display().to_string())
            .with_context(|| format!("reading --trajectory {}", path.display()))
    } else {
        fls_core::Trajectory::read_reference_file(path)
            .with_context(|| format!("reading --trajectory {}", path.display()))
    }
}
