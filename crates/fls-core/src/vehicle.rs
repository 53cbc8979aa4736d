//! The vehicle-command trait: what the mission runner needs from a vehicle.
//!
//! The simulator implements it in process (time advances when the runner waits); the MAVLink link
//! implements it over a real connection (waiting sleeps on a monotonic clock). Positions and
//! velocities here are in the vehicle frame (`LOCAL_NED`, DESIGN §2); the runner converts.

/// What a simulated vehicle says (a STATUSTEXT from `fls sim serve`) when its simulation fell behind
/// the wall clock (followed by "the wall clock by … ms"); `fls fly` counts these into its summary
/// (`simulator_fell_behind`). Short enough to arrive whole in the first 50-character STATUSTEXT
/// behind sim serve's "fls sim: WARNING: ".
pub const SIMULATOR_FELL_BEHIND: &str = "simulator fell behind";

use nalgebra::{Point3, Vector3};

/// The EKF origin (latitude, longitude in degrees, altitude in m) that `fls fly` gives a flight
/// controller without GPS, and where `fls sim serve`'s GPS stand-in says it is. Any fixed place works
/// indoors; the reference lab's coordinates are not known, so a point in Los Angeles.
pub const DEFAULT_EKF_ORIGIN: (f64, f64, f64) = (34.0205, -118.2856, 70.0);

pub use crate::ardupilot::copter_mode_name;

/// The flight controller's mode, as far as the mission cares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FlightMode {
    /// Disarmed on the ground.
    Disarmed,
    /// Position + velocity setpoints from the companion computer (ArduCopter GUIDED).
    Guided,
    /// Descending to touchdown, then disarming (ArduCopter LAND).
    Land,
    /// Any other mode the flight controller reports (its name).
    Other(&'static str),
}

impl FlightMode {
    /// The name as logged (`DISARMED`, `GUIDED`, `LAND`, …).
    pub fn name(self) -> &'static str {
        match self {
            Self::Disarmed => "DISARMED",
            Self::Guided => "GUIDED",
            Self::Land => "LAND",
            Self::Other(name) => name,
        }
    }
}

/// The LED command for one moment of the flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LedCommand {
    /// Light on or off.
    pub on: bool,
    /// Colour, 8-bit RGB.
    pub rgb: [u8; 3],
    /// Brightness, 0–1.
    pub brightness: f32,
}

impl LedCommand {
    /// The light off.
    pub const OFF: LedCommand = LedCommand { on: false, rgb: [0, 0, 0], brightness: 0.0 };
    /// The paper's light: on, white, full brightness.
    pub const WHITE: LedCommand = LedCommand { on: true, rgb: [255, 255, 255], brightness: 1.0 };
}

/// What the vehicle reports about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleState {
    /// The vehicle's clock, s (simulation time, or time since the link opened).
    pub time_s: f64,
    /// Armed flag.
    pub armed: bool,
    /// Current mode.
    pub mode: FlightMode,
    /// The flight controller's position estimate, NED, m.
    pub position_ned_m: Point3<f64>,
    /// The flight controller's velocity estimate, NED, m/s.
    pub velocity_ned_mps: Vector3<f64>,
    /// The true position where the vehicle knows it (the simulator), NED, m.
    pub true_position_ned_m: Option<Point3<f64>>,
    /// Battery voltage under load, V.
    pub battery_v: f64,
    /// Number of battery cells (from `OSD_CELL_COUNT`, else 2).
    pub battery_cells: u32,
    /// Seconds since the last valid external position estimate; `None` when none ever arrived.
    pub position_estimate_age_s: Option<f64>,
    /// On the ground (touchdown detected or not yet taken off).
    pub landed: bool,
}

/// A position + velocity (+ acceleration) setpoint in the vehicle frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NedSetpoint {
    /// Position, NED, m.
    pub position_m: Point3<f64>,
    /// Velocity feed-forward, NED, m/s.
    pub velocity_mps: Vector3<f64>,
    /// Acceleration feed-forward, NED, m/s²; `None` sends position + velocity only (the paper's
    /// controller).
    pub acceleration_mps2: Option<Vector3<f64>>,
}

impl NedSetpoint {
    /// A position + velocity setpoint without acceleration.
    pub fn pos_vel(position_m: Point3<f64>, velocity_mps: Vector3<f64>) -> Self {
        Self { position_m, velocity_mps, acceleration_mps2: None }
    }

    /// True when every value is finite.
    pub fn is_finite(&self) -> bool {
        self.position_m
            .coords
            .iter()
            .chain(self.velocity_mps.iter())
            .chain(self.acceleration_mps2.iter().flat_map(|a| a.iter()))
            .all(|v| v.is_finite())
    }
}

/// The commands a mission needs. Each returns when the command was accepted (or failed).
pub trait Vehicle {
    /// The error of this vehicle's transport.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Arms the motors (GUIDED must be set first, as ArduCopter requires).
    fn arm(&mut self) -> Result<(), Self::Error>;
    /// Sets the flight mode.
    fn set_mode(&mut self, mode: FlightMode) -> Result<(), Self::Error>;
    /// Takes off to `altitude_m` above the takeoff point (returns once the command is accepted).
    fn takeoff(&mut self, altitude_m: f64) -> Result<(), Self::Error>;
    /// Sends one position + velocity setpoint.
    fn send_setpoint(&mut self, setpoint: &NedSetpoint) -> Result<(), Self::Error>;
    /// Switches to LAND.
    fn land(&mut self) -> Result<(), Self::Error>;
    /// Sets the LED.
    fn set_led(&mut self, led: LedCommand) -> Result<(), Self::Error>;
    /// The latest state.
    fn state(&mut self) -> Result<VehicleState, Self::Error>;
    /// Waits until the vehicle clock reads `time_s` (the simulator steps its physics; a real link
    /// sleeps on a monotonic clock while it keeps forwarding localization).
    fn wait_until(&mut self, time_s: f64) -> Result<(), Self::Error>;
    /// Stops forwarding positions from a source the mission found lying (one that does not move
    /// as the vehicle is commanded: another vehicle's record, say), so the flight controller falls
    /// back on its own estimate and failsafes. The default does nothing (a vehicle with no
    /// forwarded source).
    fn distrust_position_source(&mut self) {}
}
