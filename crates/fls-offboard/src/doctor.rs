//! `fls doctor`: the preflight check an operator runs on the drone (or against any MAVLink
//! endpoint) before a flight: is the flight controller there, is it set up for ExternalNav flight
//! over this link, is the localizer running, is the battery charged. Every check is one row with
//! what was found and, when it fails, what it wants, naming the parameter or device.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use fls_core::vehicle::Vehicle;

use crate::budget::{LinkNeeds, LinkPlan};
use crate::link::Address;
use crate::mavlink_vehicle::{LinkConfig, MavlinkVehicle};

/// How a check came out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// As a flight needs it.
    Pass,
    /// Flyable, but worth knowing.
    Warn,
    /// A flight would fail or be unsafe.
    Fail,
    /// Does not apply to this setup.
    Skip,
}

impl Verdict {
    /// The word printed in the table.
    pub fn word(self) -> &'static str {
        match self {
            Self::Pass => "pass",
            Self::Warn => "warn",
            Self::Fail => "FAIL",
            Self::Skip => "skip",
        }
    }
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Check {
    /// What was checked (a parameter's name, a device, …).
    pub item: String,
    /// How it came out.
    pub verdict: Verdict,
    /// What was found, and for a failure what is wanted.
    pub detail: String,
}

/// What to check.
#[derive(Debug, Clone)]
pub struct DoctorConfig {
    /// The light, as `fls fly --led` takes it.
    pub led: String,
    /// Whether positions come from the camera (its rate and view are `fls localize`'s to check).
    pub camera: bool,
    /// The flight controller.
    pub address: Address,
    /// The localizer's record, when positions come from one.
    pub record: Option<PathBuf>,
    /// Setpoints a second the flights will send (for the link budget).
    pub setpoint_rate_hz: f64,
    /// Battery per cell below which a flight must not start, V.
    pub min_cell_voltage_v: f64,
    /// How long to wait for the first HEARTBEAT, s.
    pub heartbeat_timeout_s: f64,
}

impl DoctorConfig {
    /// The checks of `fls doctor`'s flags, each checked: `connect` and `position_source` as `fls fly`
    /// takes them, the LED, the setpoint rate (Hz) and the heartbeat timeout (s).
    ///
    /// # Errors
    /// A message naming the flag and its value.
    pub fn from_flags(
        connect: &str,
        position_source: &str,
        led: &str,
        setpoint_rate_hz: f64,
        heartbeat_timeout_s: f64,
    ) -> Result<Self, String> {
        let address = Address::parse(connect).map_err(|e| format!("--connect: {e}"))?;
        if !(setpoint_rate_hz.is_finite() && setpoint_rate_hz > 0.0 && setpoint_rate_hz <= 1000.0) {
            return Err(format!("--setpoint-rate {setpoint_rate_hz}: expected Hz in (0, 1000]"));
        }
        if !(heartbeat_timeout_s.is_finite() && heartbeat_timeout_s > 0.0 && heartbeat_timeout_s <= 600.0) {
            return Err(format!("--timeout {heartbeat_timeout_s}: expected seconds in (0, 600]"));
        }
        crate::sources::LedSpec::parse(led)?;
        let camera = position_source == "camera";
        let record = match position_source {
            "none" | "camera" => None,
            other => match crate::sources::PositionSpec::parse(other, None, false)? {
                crate::sources::PositionSpec::Shm(p) => Some(p),
                _ => None,
            },
        };
        Ok(Self {
            led: led.to_string(),
            camera,
            address,
            record,
            setpoint_rate_hz,
            min_cell_voltage_v: crate::MissionConfig::default().min_cell_voltage_v,
            heartbeat_timeout_s,
        })
    }
}

/// Whether no row failed.
pub fn ready(rows: &[Check]) -> bool {
    rows.iter().all(|r| r.verdict != Verdict::Fail)
}

fn check(item: impl Into<String>, verdict: Verdict, detail: impl Into<String>) -> Check {
    Check { item: item.into(), verdict, detail: detail.into() }
}

/// Runs every check. Never fails: a flight controller that cannot be reached is a failed row (and
/// the rows that need it are skipped).
pub fn run(config: &DoctorConfig) -> Vec<Check> {
    let mut rows = Vec::new();
    if config.camera {
        rows.push(check(
            "camera",
            Verdict::Skip,
            "checked by `fls localize --device /dev/videoN --frames 120 --timing` (rate, marker in view)",
        ));
    }
    let led = crate::sources::LedSpec::parse(&config.led).map_err(crate::OffboardError::Unsupported);
    rows.push(match led.and_then(|spec| spec.open()) {
        Ok(_) => check(format!("LED {}", config.led), Verdict::Pass, "opened"),
        Err(e) => check(format!("LED {}", config.led), Verdict::Fail, e.to_string()),
    });
    rows.extend(record_checks(config.record.as_ref()));
    let link = LinkConfig { connect_timeout_s: config.heartbeat_timeout_s, ..LinkConfig::default() };
    let vehicle = match MavlinkVehicle::connect(
        &config.address,
        link,
        None,
        Box::new(crate::led::LogLed::default()),
        None,
    ) {
        Ok(v) => v,
        Err(e) => {
            rows.push(check("flight controller", Verdict::Fail, format!("{}: {e}", config.address)));
            return rows;
        }
    };
    let deadline = Instant::now() + Duration::from_secs_f64(config.heartbeat_timeout_s);
    while vehicle.frames_received() == 0 || !vehicle.heard_heartbeat() {
        if Instant::now() > deadline {
            rows.push(check(
                "flight controller",
                Verdict::Fail,
                format!("no HEARTBEAT from {} in {:.0} s", config.address, config.heartbeat_timeout_s),
            ));
            return rows;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    rows.push(check("flight controller", Verdict::Pass, format!("HEARTBEAT from {}", config.address)));
    rows.extend(param_checks(&vehicle, config));
    rows.push(battery_check(vehicle, config));
    rows
}

/// The localizer record: a writer holds its lock, and it changes (a live localizer).
fn record_checks(record: Option<&PathBuf>) -> Vec<Check> {
    let Some(path) = record else {
        return vec![check(
            "localizer record",
            Verdict::Skip,
            "no record (--position-source none or camera)",
        )];
    };
    let item = format!("localizer record {}", path.display());
    let writer = match fls_core::shm::current_writer(path) {
        Ok(Some(w)) => check(format!("{item}: writer"), Verdict::Pass, w),
        Ok(None) => check(
            format!("{item}: writer"),
            Verdict::Fail,
            format!(
                "nobody holds {} (start the localizer: fls localize --shm, or the simulator)",
                fls_core::shm::WriterLock::path_for(path).display()
            ),
        ),
        Err(e) => check(format!("{item}: writer"), Verdict::Fail, e.to_string()),
    };
    let first = std::fs::read(path);
    std::thread::sleep(Duration::from_millis(300));
    let second = std::fs::read(path);
    let fresh = match (first, second) {
        (Ok(a), Ok(b)) => match fls_core::shm::decode_record(&b) {
            None => check(format!("{item}: data"), Verdict::Fail, format!("{} bytes, want 40", b.len())),
            Some(_) if a == b => check(
                format!("{item}: data"),
                Verdict::Fail,
                "unchanged for 0.3 s: the localizer is not writing",
            ),
            Some(r) if !r.valid => {
                check(format!("{item}: data"), Verdict::Fail, "invalid: the marker is not in view")
            }
            Some(r) => check(
                format!("{item}: data"),
                Verdict::Pass,
                format!(
                    "fresh and valid (marker at {:.2}, {:.2}, {:.2} m)",
                    r.xyz_m[0], r.xyz_m[1], r.xyz_m[2]
                ),
            ),
        },
        (Err(e), _) | (_, Err(e)) => check(format!("{item}: data"), Verdict::Fail, e.to_string()),
    };
    vec![writer, fresh]
}

/// A parameter read under the firmware's spelling, as the 4.5 name's value.
fn param(vehicle: &MavlinkVehicle, name: &str) -> Option<f64> {
    vehicle.read_param_as(name, 3.0)
}

fn param_checks(vehicle: &MavlinkVehicle, config: &DoctorConfig) -> Vec<Check> {
    let mut rows = Vec::new();
    let mut want = |name: &str, ok: &dyn Fn(f64) -> bool, wanted: &str, fail: Verdict| {
        let value = param(vehicle, name);
        let row = match value {
            None => check(name, Verdict::Fail, "not reported by the flight controller"),
            Some(v) if ok(v) => check(name, Verdict::Pass, format!("{v}")),
            Some(v) => check(name, fail, format!("{v}, want {wanted}")),
        };
        rows.push(row);
        value
    };
    // ExternalNav flight (AP_NavEKF_Source: 6 ExternalNav, 2 rangefinder, 1 baro, 0 none).
    want("AHRS_EKF_TYPE", &|v| v == 3.0, "3 (EKF3)", Verdict::Fail);
    want("EK3_SRC1_POSXY", &|v| v == 6.0, "6 (ExternalNav)", Verdict::Fail);
    want(
        "EK3_SRC1_POSZ",
        &|v| [1.0, 2.0, 6.0].contains(&v),
        "1 (baro), 2 (rangefinder) or 6 (ExternalNav)",
        Verdict::Fail,
    );
    let velxy =
        want("EK3_SRC1_VELXY", &|v| v == 0.0 || v == 6.0, "0 (none) or 6 (ExternalNav)", Verdict::Fail);
    want("VISO_TYPE", &|v| v >= 1.0, "1 (MAVLink) or another vision type that takes MAVLink", Verdict::Fail);
    want("ARMING_CHECK", &|v| v != 0.0, "non-zero: the pre-arm checks on", Verdict::Warn);
    // fls fly sets the fence for each flight (crate::fc_fence) and puts this value back: any value
    // passes, but the flight controller must have the fence (a build without AC_Fence answers none).
    want(
        "FENCE_ENABLE",
        &|_| true,
        "any: fls fly sets FENCE_ENABLE 1 with a circle and ceiling from the flight's box (FENCE_TYPE 3, \
         FENCE_ACTION 2 land, FENCE_MARGIN 0.2) for each flight and puts this value back after landing",
        Verdict::Warn,
    );
    // The companion link: SERIAL1 (the Pi 5's UART on the FLS, DESIGN §5).
    want("SERIAL1_PROTOCOL", &|v| v == 2.0, "2 (MAVLink 2)", Verdict::Fail);
    rows.push(link_check(vehicle, config, velxy == Some(6.0)));
    rows
}

/// `SERIAL1_BAUD` (in ArduPilot's kbaud code) against the link budget, and against the baud of a
/// serial `--connect`.
fn link_check(vehicle: &MavlinkVehicle, config: &DoctorConfig, ekf_uses_external_velocity: bool) -> Check {
    let Some(code) = param(vehicle, "SERIAL1_BAUD") else {
        return check("SERIAL1_BAUD", Verdict::Fail, "not reported by the flight controller");
    };
    let baud = serial_baud_of(code);
    let needs = LinkNeeds {
        forwards_positions: true,
        ekf_uses_external_velocity,
        setpoint_rate_hz: config.setpoint_rate_hz,
    };
    let device = match &config.address {
        Address::Serial { device, .. } => device.clone(),
        _ => "/dev/ttyAMA0".into(),
    };
    match LinkPlan::choose(&Address::Serial { device, baud }, &needs) {
        Err(e) => check("SERIAL1_BAUD", Verdict::Fail, format!("{code} ({baud} baud): {e}")),
        Ok(plan) => match &config.address {
            Address::Serial { baud: asked, .. } if *asked != baud => check(
                "SERIAL1_BAUD",
                Verdict::Fail,
                format!("{code} ({baud} baud), but --connect asks {asked}: set one to the other"),
            ),
            _ => check(
                "SERIAL1_BAUD",
                Verdict::Pass,
                format!(
                    "{code} ({baud} baud): the flight fits, up {:.0} B/s and down {:.0} B/s of {:.0} ({})",
                    plan.up_bps(),
                    plan.down_bps(),
                    plan.capacity_bps.unwrap_or(0.0),
                    plan.summary()
                ),
            ),
        },
    }
}

/// The baud of ArduPilot's `SERIALn_BAUD` code (AP_SerialManager: the rate in thousands, with
/// 57 for 57600, 115 for 115200, 921 for 921600, …; values above 2000 are bauds).
pub fn serial_baud_of(code: f64) -> u32 {
    match code.round() as i64 {
        1 => 1200,
        2 => 2400,
        4 => 4800,
        9 => 9600,
        19 => 19_200,
        38 => 38_400,
        57 => 57_600,
        111 => 111_100,
        115 => 115_200,
        230 => 230_400,
        256 => 256_000,
        460 => 460_800,
        500 => 500_000,
        921 => 921_600,
        1500 => 1_500_000,
        n if n > 2000 => n as u32,
        n => (n.max(0) as u32) * 1000,
    }
}

fn battery_check(mut vehicle: MavlinkVehicle, config: &DoctorConfig) -> Check {
    let cells = match param(&vehicle, "OSD_CELL_COUNT") {
        Some(c) if (1.0..=14.0).contains(&c) => c as u32,
        _ => 2,
    };
    let deadline = Instant::now() + Duration::from_secs(3);
    let mut volts = f64::NAN;
    while Instant::now() < deadline {
        if let Ok(s) = vehicle.state() {
            if s.battery_v.is_finite() {
                volts = s.battery_v;
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = vehicle.close();
    let floor = config.min_cell_voltage_v * f64::from(cells);
    if !volts.is_finite() {
        check("battery", Verdict::Fail, "no battery voltage (SYS_STATUS) in 3 s")
    } else if volts < floor + 0.1 * f64::from(cells) {
        check(
            "battery",
            Verdict::Fail,
            format!(
                "{volts:.2} V on {cells} cells, want at least {:.2} V (the failsafe is {floor:.2} V)",
                floor + 0.1 * f64::from(cells)
            ),
        )
    } else {
        check(
            "battery",
            Verdict::Pass,
            format!("{volts:.2} V on {cells} cells ({:.2} V a cell)", volts / f64::from(cells)),
        )
    }
}

/// The table, one row a check.
pub fn table(rows: &[Check]) -> String {
    let mut t = String::from("| check | result | found |\n|---|---|---|\n");
    for r in rows {
        t += &format!("| {} | {} | {} |\n", r.item, r.verdict.word(), r.detail.replace('|', "/"));
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ardupilot_baud_codes() {
        assert_eq!(serial_baud_of(115.0), 115_200);
        assert_eq!(serial_baud_of(921.0), 921_600);
        assert_eq!(serial_baud_of(57.0), 57_600);
        assert_eq!(serial_baud_of(1500.0), 1_500_000);
        assert_eq!(serial_baud_of(250_000.0), 250_000);
    }

    #[test]
    fn the_table_marks_each_row() {
        let rows = vec![
            check("EK3_SRC1_POSXY", Verdict::Fail, "3, want 6 (ExternalNav)"),
            check("battery", Verdict::Pass, "8.39 V"),
        ];
        let t = table(&rows);
        assert!(t.contains("| EK3_SRC1_POSXY | FAIL | 3, want 6 (ExternalNav) |"), "{t}");
        assert!(t.contains("| battery | pass | 8.39 V |"), "{t}");
    }

    #[test]
    fn a_record_nobody_writes_fails_naming_its_lock() {
        let dir = std::env::temp_dir().join(format!("fls-doctor-{}", std::process::id()));
        std::fs::write(&dir, [0u8; 40]).unwrap_or_default();
        let rows = record_checks(Some(&dir));
        assert_eq!(rows[0].verdict, Verdict::Fail);
        assert!(rows[0].detail.contains(".lock"), "{}", rows[0].detail);
        assert_eq!(rows[1].verdict, Verdict::Fail);
        let _ = std::fs::remove_file(&dir);
    }
}
