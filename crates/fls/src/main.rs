//! `fls`: the command-line front end. Only argument definitions and glue live here; every stage is
//! a library crate (see ARCHITECTURE.md).

mod cmd;
mod exit;

use std::io::Write;

use anyhow::Context;
use clap::{CommandFactory, Parser, Subcommand};

/// Plan, simulate, fly, measure and evaluate letters drawn by Flying Light Specks (FLS). Units are SI
/// (m, s, m/s, m/s²). Exit codes: 0 success, 2 bad input, 3 a failsafe landed the flight (files written), 1 other.
#[derive(Parser)]
#[command(name = "fls", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
#[command(defer = true)] // only the command run is built (−1.6 ms a start); its `Args` take `//` docs: ux_cli.rs
enum Command {
    /// Print, for each built-in letter, its lit, dark, return and total segment counts.
    Letters(cmd::letters::LettersArgs),
    /// Plan the writing path and trajectory of one or more letters and write them to files.
    Plan(cmd::plan::PlanArgs),
    /// Plan, fly in the built-in simulator, log and measure letters (the paper's experiment).
    Illuminate(cmd::illuminate::IlluminateArgs),
    /// Localize the camera from frames of the 4-LED floor marker (PNG/PGM files or folders).
    Localize(cmd::localize::LocalizeArgs),
    /// Export a trajectory or flight log for other tools: a Blender script, a long-exposure PNG, an
    /// animated GIF, a Skybrush show (.skyc), per-frame animation data (and back to a trajectory).
    Export(cmd::export::ExportArgs),
    /// Read long-exposure pictures (or flights' light) as a viewer would: the characters A–Z, 0–9
    /// it most likely shows, with scores, or `none`.
    Legibility(cmd::legibility::LegibilityArgs),
    /// Measure Δ_Traj of a flight log (flight.csv or vicon.json) against its trajectory (DESIGN §6).
    Metric(cmd::metric::MetricArgs),
    /// Fly a trajectory on the FLS (or a MAVLink autopilot such as `fls sim serve` or ArduPilot
    /// SITL): the reference flight procedure over MAVLink 2, with localization forwarding and failsafes.
    Fly(cmd::fly::FlyArgs),
    /// The simulated FLS as a MAVLink autopilot (`fls sim serve`), in real time.
    Sim(cmd::sim::SimArgs),
    /// Check before a flight, on the drone or against any MAVLink endpoint: flight controller,
    /// ExternalNav parameters, the link budget, the localizer, the LED, the battery (a pass/fail
    /// table; exit 0 only when nothing fails).
    Doctor(cmd::doctor::DoctorArgs),
    /// Run the human-subject study (web app, SQLite store) and analyse its responses.
    Study(cmd::study::StudyArgs),
    /// Print a shell completion script: `fls completions bash > /etc/bash_completion.d/fls`, or
    /// `source <(fls completions bash)`.
    Completions(CompletionsArgs),
    /// Print the manual page (roff): `fls manpage > fls.1 && man ./fls.1`.
    Manpage,
}

// Arguments of `fls completions`.
#[derive(clap::Args)]
struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

/// The exit status when the reader of our standard output goes away (`fls letters | head -1`):
/// 128 + SIGPIPE, what a shell reports for a tool stopped by that signal.
const EXIT_BROKEN_PIPE: i32 = 141;

/// `println!` panics when standard output is a closed pipe (Rust ignores SIGPIPE, so the write
/// fails with EPIPE). That is the reader's choice, not a bug: stop quietly with
/// [`EXIT_BROKEN_PIPE`]; every other panic keeps the default report.
fn stop_quietly_on_broken_pipe() {
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(EXIT_BROKEN_PIPE);
        }
        default_hook(info);
    }));
}

/// The error and its causes, each once: a cause whose text the message already holds (an error
/// that prints its source, and also reports it as its source) is not repeated.
fn error_text(err: &anyhow::Error) -> String {
    let mut text = err.to_string();
    for cause in err.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

fn main() {
    stop_quietly_on_broken_pipe();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // clap's own errors (unknown flag, bad value) are bad input: exit 2, as DESIGN §4 says;
            // --help and --version print and exit 0.
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            std::process::exit(code);
        }
    };
    let result = match cli.command {
        Command::Letters(args) => cmd::letters::run(args),
        Command::Plan(args) => cmd::plan::run(args),
        Command::Illuminate(args) => cmd::illuminate::run(args),
        Command::Localize(args) => cmd::localize::run(args),
        Command::Export(args) => cmd::export::run(args),
        Command::Metric(args) => cmd::metric::run(args),
        Command::Legibility(args) => cmd::legibility::run(args),
        Command::Study(args) => cmd::study::run(args),
        Command::Fly(args) => cmd::fly::run(args),
        Command::Sim(args) => cmd::sim::run(args),
        Command::Doctor(args) => cmd::doctor::run(args),
        Command::Manpage => {
            let mut roff = Vec::new();
            clap_mangen::Man::new(Cli::command())
                .render(&mut roff)
                .map_err(anyhow::Error::from)
                .and_then(|()| std::io::stdout().write_all(&roff).context("writing the manual page"))
        }
        Command::Completions(args) => {
            // Into memory first: `generate` panics when its writer fails (a closed pipe).
            let mut script = Vec::new();
            clap_complete::generate(args.shell, &mut Cli::command(), "fls", &mut script);
            std::io::stdout().write_all(&script).context("writing the completions")
        }
    };
    if let Err(err) = result {
        // A write to a closed pipe that came back as an error (not a `println!` panic): the reader
        // went away, stop as quietly as the panic hook does.
        let broken_pipe = err.chain().any(|c| {
            c.downcast_ref::<std::io::Error>().is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
        });
        if broken_pipe {
            std::process::exit(EXIT_BROKEN_PIPE);
        }
        eprintln!("error: {}", error_text(&err));
        std::process::exit(exit::code_for(&err));
    }
}
