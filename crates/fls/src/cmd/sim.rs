//! `fls sim serve`: the simulated FLS behind a MAVLink endpoint, in real time (the virtual autopilot).

use std::path::PathBuf;

use anyhow::{Context, Result};
use fls_sim::mavlink_server::{parse_listen, MavlinkServer, ServerConfig};

use fls_sim::SimConfig;

use crate::cmd::sim_options::parse_blackout;
use crate::exit::bad_input;

// Arguments of `fls sim`.
#[derive(clap::Args)]
pub struct SimArgs {
    #[command(subcommand)]
    command: SimCommand,
}

#[derive(clap::Subcommand)]
enum SimCommand {
    /// Serve the simulated FLS as an ArduCopter-like MAVLink 2 autopilot on a loopback TCP port, in
    /// real time, until interrupted.
    Serve(ServeArgs),
}

/// Arguments of `fls sim serve`.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  fls sim serve                                   # tcp:127.0.0.1:5760, like ArduPilot SITL\n  fls sim serve --initial-battery-v 7.55          # battery failsafe\n  fls sim serve --shm none                        # the autopilot's own position source\n  fls sim serve --listen serial:/dev/ttyUSB0:115200   # the drone's UART, 8N1\n  fls sim serve --firmware 4.8.0                  # parameters as ArduCopter 4.8 names them (PSC_NE_POS_P, ...)"
)]
struct ServeArgs {
    /// Where to listen: tcp:127.0.0.1:PORT or 127.0.0.1:PORT (loopback only), or serial:DEVICE:BAUD
    /// (the flight controller's end of a UART, 8N1: a USB serial adapter, or one side of a
    /// pseudo-terminal pair or relay for `fls fly --connect serial:` on the other).
    #[arg(long, default_value = "tcp:127.0.0.1:5760", value_name = "ADDRESS")]
    listen: String,
    /// Seed of every random process.
    #[arg(long, default_value_t = 1, value_name = "N")]
    seed: u64,
    /// ArduPilot parameter file (QGroundControl format) [default: the FLS v5.3 file, built in].
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Which ArduCopter release to answer as for parameters: their names and units in PARAM_VALUE
    /// and PARAM_SET, whatever spelling --params uses (4.7 renamed PSC_POSXY_P to PSC_NE_POS_P,
    /// WPNAV_SPEED in cm/s to WP_SPD in m/s, …; the table is fls_core::params::RENAMES). A name the
    /// release does not use is unknown, as on ArduCopter. E.g. 4.5.7 (the drone's) or 4.8.0.
    #[arg(long, default_value = "4.5.7", value_name = "MAJOR.MINOR.PATCH")]
    firmware: String,
    /// Open-circuit battery voltage at the start, V [default: 8.4, a full 2S pack].
    #[arg(long, value_name = "V", allow_negative_numbers = true)]
    initial_battery_v: Option<f64>,
    /// Where the virtual localizer writes the reference's shared-memory record, or `none` for the
    /// autopilot's internal position source.
    #[arg(long, default_value = fls_core::shm::DEFAULT_SHM_PATH, value_name = "PATH|none")]
    shm: String,
    /// The virtual localizer writes invalid records from START_S for DURATION_S seconds after the
    /// server starts (the localization failsafe), e.g. 25:2.
    #[arg(long, value_name = "START_S:DURATION_S")]
    localization_blackout: Option<String>,
    /// Turn off gusts and turbulence.
    #[arg(long)]
    no_disturbances: bool,
    /// Where the simulated FLS stands at the start: NORTH,EAST in m from the origin (several
    /// servers for several FLSs on one floor, each on the spot its trajectory starts above; `fls
    /// fly --dry-run` prints them), e.g. 0.6,-0.45.
    #[arg(long, value_name = "NORTH,EAST", allow_hyphen_values = true)]
    takeoff_spot: Option<String>,
    /// Seconds from start until the simulated EKF exists and takes an origin; it initialises 0.5 s
    /// and aligns 1.0 s later. ArduCopter SITL's EKF starts 3.4 s after boot (`--ekf-start-s 3.4`
    /// gives its timing); the default lets a ground station that connects at once arm within 2 s.
    #[arg(long, default_value_t = fls_sim::mavlink_server::EKF_START_S, value_name = "S", allow_negative_numbers = true)]
    ekf_start_s: f64,
    /// Folder for vicon.json (the true trajectory, letter frame, Unix-time t_s, rewritten every
    /// second) and events.jsonl (one JSON object a line: client connections, commands with their
    /// results, mode changes, arming, origin and home, failsafes, every STATUSTEXT sent, and
    /// warnings of what would fault real ArduCopter).
    #[arg(short = 'o', long = "output", alias = "out", value_name = "DIR")]
    out: Option<PathBuf>,
}

/// Runs `fls sim`.
pub fn run(args: SimArgs) -> Result<()> {
    match args.command {
        SimCommand::Serve(a) => serve(a),
    }
}

fn serve(args: ServeArgs) -> Result<()> {
    let addr = parse_listen(&args.listen).map_err(|e| bad_input(format!("--listen {e}")))?;
    let firmware: fls_core::params::FirmwareVersion =
        args.firmware.parse().map_err(|e| bad_input(format!("--firmware: {e}")))?;
    let params = fls_lab::files::read_params(args.params.as_deref())?;
    let mut sim =
        SimConfig { seed: args.seed, params, disturbances: !args.no_disturbances, ..SimConfig::default() };
    if let Some(v) = args.initial_battery_v {
        sim.initial_battery_v = v;
    }
    if let Some(text) = &args.takeoff_spot {
        sim.takeoff_spot_ne_m =
            fls_sim::parse_takeoff_spot(text).map_err(|e| bad_input(format!("--takeoff-spot {e}")))?;
    }
    sim.validate().map_err(|e| bad_input(format!("simulator settings: {e}")))?;
    let blackout = args.localization_blackout.as_deref().map(parse_blackout).transpose()?;
    if !(0.0..=60.0).contains(&args.ekf_start_s) {
        return Err(bad_input(format!("--ekf-start-s {}: expected seconds from 0 to 60", args.ekf_start_s)));
    }
    let shm_path = (args.shm != "none").then(|| PathBuf::from(&args.shm));
    let (vicon_path, events_path) = match &args.out {
        Some(dir) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating --output {}", dir.display()))?;
            (Some(dir.join("vicon.json")), Some(dir.join("events.jsonl")))
        }
        None => (None, None),
    };
    let config = ServerConfig {
        sim,
        shm_path: shm_path.clone(),
        localization_blackout: blackout,
        vicon_path,
        events_path,
        ekf_start_s: args.ekf_start_s,
        firmware,
    };
    let server = MavlinkServer::open(&addr, config).map_err(|e| bad_input(e.to_string()))?;
    let stop = super::stop_on_signals()?;
    eprintln!(
        "fls sim serve: MAVLink 2 on {}, seed {}, ArduCopter {firmware}'s parameter names, localizer record {}",
        server.endpoint_name(),
        args.seed,
        shm_path.as_ref().map_or("none (internal position source)".to_string(), |p| p.display().to_string())
    );
    server.run(&stop).context("serving")?;
    eprintln!("fls sim serve: stopped");
    Ok(())
}
