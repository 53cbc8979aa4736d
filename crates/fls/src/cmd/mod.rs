//! One module per subcommand: its clap arguments and a `run` function.

pub mod letters;
pub mod plan;
