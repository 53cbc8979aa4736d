//! What a mission did ([`MissionReport`]) and why it ended early ([`Failsafe`]).

use fls_core::flight_log::FlightRow;
use fls_core::vehicle::LedCommand;
use serde::Serialize;

use crate::led::LitFragmentStyle;
use crate::tracking::AxisLead;

/// Why a mission ended early (or could not finish cleanly).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Failsafe {
    /// Battery below `min_cell_voltage_v` per cell (DESIGN §5).
    Battery,
    /// No valid position estimate for `localization_timeout_s` (DESIGN §5), or none before takeoff.
    Localization,
    /// The operator interrupted the mission (DESIGN §5).
    Interrupt,
    /// The vehicle did not arm within `arm_attempts`; it never left the ground.
    ArmFailed,
    /// The takeoff altitude was not reached within `takeoff_timeout_s`.
    TakeoffTimeout,
    /// Touchdown and disarm did not happen within `land_timeout_s` (only when nothing else failed).
    LandTimeout,
    /// A vehicle command or state read failed (the message is in [`MissionReport::error`]).
    Link,
    /// The vehicle was not holding at the trajectory's start by `start_at_s` (several FLSs start
    /// together; one that is late would break the timed plan).
    LateStart,
    /// The position estimate does not move as the vehicle is commanded: it did not rise during
    /// the takeoff, or it stayed far from the setpoints. Its source may belong to another vehicle;
    /// forwarding stops and the vehicle lands.
    PositionSource,
    /// The estimate left the flight's box (the trajectory, the hover point and the column down to
    /// the takeoff spot) grown by `fence_margin_m`.
    Fence,
    /// The flight controller left GUIDED for LAND (or another mode) on its own in the air: its
    /// geofence or another of its failsafes took the flight (ArduCopter/fence.cpp `fence_check`).
    FlightController,
}

impl Failsafe {
    /// The reason as written in `summary.json`: `battery`, `localization`, `interrupt`,
    /// `arm_failed`, `takeoff_timeout`, `land_timeout`, `link`, `late_start`, `position_source`, `fence`,
    /// `flight_controller`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Battery => "battery",
            Self::Localization => "localization",
            Self::Interrupt => "interrupt",
            Self::ArmFailed => "arm_failed",
            Self::TakeoffTimeout => "takeoff_timeout",
            Self::LandTimeout => "land_timeout",
            Self::Link => "link",
            Self::LateStart => "late_start",
            Self::PositionSource => "position_source",
            Self::Fence => "fence",
            Self::FlightController => "flight_controller",
        }
    }
}

impl std::fmt::Display for Failsafe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for Failsafe {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// What a mission did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionReport {
    /// The flight log, one row per tick (letter frame); write it with
    /// `fls_core::flight_log::write_flight_csv`.
    #[serde(skip)]
    pub rows: Vec<FlightRow>,
    /// Whether the vehicle armed (a mission stopped before arming has not flown).
    pub armed: bool,
    /// Armed, flew, and was confirmed on the ground and disarmed at the end.
    pub landed: bool,
    /// Why the mission ended early, or `None` when it flew all passes and landed.
    pub failsafe: Option<Failsafe>,
    /// The vehicle's message when a command or state read failed.
    pub error: Option<String>,
    /// Passes asked for (`MissionConfig::repeat`).
    pub repeats: u32,
    /// Passes flown to their end.
    pub passes_completed: u32,
    /// Time from the first arming attempt to the disarm (or the end of the log), s.
    pub flight_s: f64,
    /// One pass without its RETURN fragments, as timed by the setpoint stream, s.
    pub illumination_s: f64,
    /// Total time the LED was on over all passes, measured on the log ticks, s.
    pub led_on_s: f64,
    /// Arming attempts made.
    pub arm_attempts: u32,
    /// Setpoints sent.
    pub setpoints_sent: u64,
    /// The largest distance between two consecutive setpoints sent, m (the stream never jumps).
    pub max_setpoint_step_m: f64,
    /// What each LIT fragment showed (the plan applied to the trajectory), in order.
    pub led_fragments: Vec<LitFragmentStyle>,
    /// Every LED command sent, in order.
    #[serde(skip)]
    pub led_commands: Vec<LedEvent>,
    /// The lead the measured passes flew with (zero without the tracking levers).
    pub lead: AxisLead,
}

/// One LED command the runner sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LedEvent {
    /// The first row of [`MissionReport::rows`] logged after the command (the first that shows it).
    pub row: usize,
    /// When it was sent, s on the log's clock (`t_s` of the rows).
    pub t_s: f64,
    /// The pass it was sent in (1-based), 0 outside the passes.
    pub pass: u32,
    /// The fragment whose first setpoint it came with; `None` when the LED went off outside a
    /// fragment (after the last pass, at a failsafe, at the landing).
    pub fragment: Option<usize>,
    /// The command.
    pub command: LedCommand,
}

impl MissionReport {
    /// The LED command in effect at each row of [`MissionReport::rows`] ([`LedCommand::OFF`]
    /// before the first command); its `on` equals the row's `led`.
    pub fn led_per_row(&self) -> Vec<LedCommand> {
        let mut out = Vec::with_capacity(self.rows.len());
        let mut events = self.led_commands.iter().peekable();
        let mut current = LedCommand::OFF;
        for i in 0..self.rows.len() {
            while let Some(e) = events.next_if(|e| e.row <= i) {
                current = e.command;
            }
            out.push(current);
        }
        out
    }
}
