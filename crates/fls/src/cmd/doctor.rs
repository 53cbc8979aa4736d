//! `fls doctor`: the preflight check, one pass/fail row per item (fls_offboard::doctor).

use anyhow::Result;
use fls_offboard::doctor::{DoctorConfig, Verdict};

use crate::exit::bad_input;

// Arguments of `fls doctor`.
#[derive(clap::Args)]
#[command(
    after_help = "Checks, each a row with what was found and what is wanted:\n  the localizer record's writer (the lock beside it) and its data (fresh, valid: the marker in view)\n  the flight controller's HEARTBEAT\n  AHRS_EKF_TYPE, EK3_SRC1_POSXY/POSZ/VELXY, VISO_TYPE (ExternalNav flight), ARMING_CHECK, FENCE_ENABLE\n  SERIAL1_PROTOCOL and SERIAL1_BAUD against the link budget (and against --connect's baud)\n  the LED backend, the battery\nExit status: 0 when nothing fails (warnings allowed), 1 when something does.\n\nExamples:\n  fls doctor --connect serial:/dev/ttyAMA0:115200          # on the FLS\n  fls doctor --connect tcp:127.0.0.1:5760 --position-source shm:/dev/shm/fls1"
)]
pub struct DoctorArgs {
    /// The flight controller: serial:DEVICE:BAUD, udpin:HOST:PORT, udpout:HOST:PORT or tcp:HOST:PORT.
    #[arg(long, value_name = "ADDRESS")]
    connect: String,
    /// Where positions come from: shm (the localizer's record at /dev/shm/pos_shared_mem), shm:PATH,
    /// camera or none.
    #[arg(long, default_value = "shm", value_name = "shm[:PATH]|camera|none")]
    position_source: String,
    /// The light, as `fls fly --led` takes it: log or spi:DEVICE:N.
    #[arg(long, default_value = "log", value_name = "log|spi:DEVICE:N")]
    led: String,
    /// Setpoints a second the flights send (the trajectory's fps), for the link budget.
    #[arg(long, default_value_t = 30.0, value_name = "HZ")]
    setpoint_rate: f64,
    /// Seconds to wait for the flight controller's first HEARTBEAT.
    #[arg(long, default_value_t = 10.0, value_name = "S")]
    timeout: f64,
    /// Print the rows as JSON instead of the table.
    #[arg(long)]
    json: bool,
}

/// Runs `fls doctor`.
pub fn run(args: DoctorArgs) -> Result<()> {
    let config = DoctorConfig::from_flags(
        &args.connect,
        &args.position_source,
        &args.led,
        args.setpoint_rate,
        args.timeout,
    )
    .map_err(bad_input)?;
    let rows = fls_offboard::doctor::run(&config);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print!("{}", fls_offboard::doctor::table(&rows));
    }
    let failed: Vec<&str> =
        rows.iter().filter(|r| r.verdict == Verdict::Fail).map(|r| r.item.as_str()).collect();
    anyhow::ensure!(
        fls_offboard::doctor::ready(&rows),
        "fls doctor: not ready to fly: {} failed: {}",
        failed.len(),
        failed.join(", ")
    );
    println!("fls doctor: ready to fly ({} checks)", rows.len());
    Ok(())
}
