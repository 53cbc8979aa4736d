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
