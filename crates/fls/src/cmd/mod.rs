//! One module per subcommand: its clap arguments and a `run` function.

pub mod doctor;
pub mod export;
pub mod fleet;
pub mod fly;
pub mod illuminate;
pub mod legibility;
pub mod letters;
pub mod localize;
pub mod metric;
pub mod plan;
pub mod sim;
pub mod sim_options;
pub mod study;

pub use fls_render::raster::parse_colour;

/// A flag that SIGINT (Ctrl-C) and SIGTERM set: long work checks it between steps and stops with
/// its outputs complete and flushed.
pub fn stop_on_signals() -> anyhow::Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    use anyhow::Context;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, stop.clone()).context("installing the signal handler")?;
    }
    Ok(stop)
}
