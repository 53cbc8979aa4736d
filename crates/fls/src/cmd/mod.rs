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

/// Reads a trajectory file given as `--trajectory` (the trajectory CSV by extension, else the
/// reference JSON: `Trajectory::read_file`).
pub fn read_trajectory(path: &std::path::Path) -> anyhow::Result<fls_core::Trajectory> {
    use anyhow::Context;
    if !path.is_file() {
        return Err(crate::exit::bad_input(format!("--trajectory {}: no such file", path.display())));
    }
    fls_core::Trajectory::read_file(path).with_context(|| format!("reading --trajectory {}", path.display()))
}
