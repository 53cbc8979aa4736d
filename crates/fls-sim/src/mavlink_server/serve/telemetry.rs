//! What `fls sim serve` streams: the 1 Hz HEARTBEAT (ArduCopter's base mode), the messages a
//! ground station asked for at their intervals, and the low-battery warning.

use fls_core::frames::{geodetic_from_ned, Geodetic};
use fls_core::vehicle::{FlightMode, Vehicle, VehicleState};
use fls_mavlink::ardupilot::*;
use nalgebra::Point3;

use super::status::{self, BatteryReading, Flight, SensorInputs};
use super::{Serve, MODE_GUIDED, MODE_LAND};

impl Serve {
    pub(super) fn telemetry(&mut self, now: f64) {
        if now >= self.next_heartbeat_s {
            self.next_heartbeat_s += 1.0;
            let armed = self.vehicle.state().is_ok_and(|s| s.armed);
            let custom_mode = self.custom_mode();
            // ArduCopter's GCS_MAVLINK_Copter::base_mode (ArduCopter/GCS_MAVLink_Copter.cpp):
            // STABILIZE, MANUAL_INPUT and CUSTOM_MODE always; GUIDED while the horizontal position
            // controller runs (SITL sets it in GUIDED even disarmed on the ground: base_mode 0x59;
            // in LAND while flying); SAFETY_ARMED when armed.
            let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED;
            if custom_mode == MODE_GUIDED || (armed && custom_mode == MODE_LAND) {
                base |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
            }
            if armed {
                base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
            }
            self.send(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode,
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
                base_mode: base,
                system_status: if armed { MavState::MAV_STATE_ACTIVE } else { MavState::MAV_STATE_STANDBY },
                mavlink_version: 3,
            }));
        }
        let due: Vec<u32> = self
            .streams
            .iter_mut()
            .filter_map(|s| {
                let interval = s.interval_s?;
                if now < s.next_s {
                    return None;
                }
                // Keep the rhythm, but never queue a burst after a stall.
                s.next_s = (s.next_s + interval).max(now);
                Some(s.id)
            })
            .collect();
        for id in due {
            self.send_message(id);
        }
        let Ok(st) = self.vehicle.state() else { return };
        // The energy drawn, as the battery monitor integrates voltage times current.
        let b = self.vehicle.battery();
        self.consumed_wh += b.voltage_v * b.current_a * (now - self.last_energy_s).max(0.0) / 3600.0;
        self.last_energy_s = now;
        let cells = f64::from(st.battery_cells.max(1));
        if !self.battery_warned && st.battery_v < 3.7 * cells {
            self.battery_warned = true;
            self.event("failsafe", serde_json::json!({ "kind": "battery", "battery_v": st.battery_v }));
            self.statustext(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("Battery 1 is low {:.2}V", st.battery_v),
            );
        }
    }

    pub(super) fn send_message(&mut self, id: u32) {
        let Ok(st) = self.vehicle.state() else { return };
        let boot_ms = (self.now_s() * 1000.0) as u32;
        let msg = match id {
            32 => MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: boot_ms,
                x: st.position_ned_m.x as f32,
                y: st.position_ned_m.y as f32,
                z: st.position_ned_m.z as f32,
                vx: st.velocity_ned_mps.x as f32,
                vy: st.velocity_ned_mps.y as f32,
                vz: st.velocity_ned_mps.z as f32,
            }),
            30 => {
                let t = self.vehicle.truth();
                let (roll, pitch, yaw) = t.attitude.euler_angles();
                MavMessage::ATTITUDE(ATTITUDE_DATA {
                    time_boot_ms: boot_ms,
                    roll: roll as f32,
                    pitch: pitch as f32,
                    yaw: yaw as f32,
                    ..Default::default()
                })
            }
            1 => MavMessage::SYS_STATUS(status::sys_status(
                &self.config.sim.params,
                &self.sensor_inputs(&st),
                &self.battery_reading(&st),
            )),
            147 => MavMessage::BATTERY_STATUS(status::battery_status(
                &self.config.sim.params,
                &self.battery_reading(&st),
                self.consumed_wh,
            )),
            245 => MavMessage::EXTENDED_SYS_STATE(status::extended_sys_state(Flight {
                landed: st.landed,
                landing: st.mode == fls_core::vehicle::FlightMode::Land,
                taking_off: self.vehicle.taking_off(),
            })),
            // No report before the EKF's cores exist (as SITL).
            193 if !self.ekf.started(self.now_s()) => return,
            193 => MavMessage::EKF_STATUS_REPORT(EKF_STATUS_REPORT_DATA {
                flags: EkfStatusFlags::from_bits_truncate(self.ekf.flags(self.now_s(), self.fusing())),
                velocity_variance: 0.01,
                pos_horiz_variance: 0.01,
                pos_vert_variance: 0.01,
                ..Default::default()
            }),
            33 => self.global_position_int(&st, boot_ms),
            49 => {
                let Some((lat, lon, alt)) = self.ekf.origin() else { return };
                // time_usec: time since boot, as ArduPilot stamps it (AP_HAL::micros64).
                MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
                    latitude: lat,
                    longitude: lon,
                    altitude: alt,
                    time_usec: (self.now_s() * 1e6) as u64,
                })
            }
            242 => {
                let Some((lat, lon, alt)) = self.ekf.home() else { return };
                MavMessage::HOME_POSITION(HOME_POSITION_DATA {
                    latitude: lat,
                    longitude: lon,
                    altitude: alt,
                    q: [1.0, 0.0, 0.0, 0.0],
                    ..Default::default()
                })
            }
            108 => self.sim_state(),
            148 => autopilot_version(),
            _ => return,
        };
        self.send(&msg);
    }

    /// GLOBAL_POSITION_INT: ArduPilot streams it from boot; without a location (no origin, or an
    /// EKF that fuses no position yet) its latitude and longitude are 0.
    fn global_position_int(&self, st: &VehicleState, boot_ms: u32) -> MavMessage {
        let Some((lat, lon, alt)) = self.ekf.origin().filter(|_| self.ekf.has_location(self.now_s())) else {
            return MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                time_boot_ms: boot_ms,
                hdg: u16::MAX,
                ..Default::default()
            });
        };
        // The local position as an offset from the origin (metres → 1e-7 degrees).
        let p = st.position_ned_m;
        let origin = Geodetic { lat_deg: f64::from(lat) * 1e-7, lon_deg: f64::from(lon) * 1e-7, alt_m: 0.0 };
        let at = geodetic_from_ned(&Point3::new(p.x, p.y, 0.0), &origin);
        let dlat = (at.lat_deg - origin.lat_deg) * 1e7;
        let dlon = (at.lon_deg - origin.lon_deg) * 1e7;
        MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            time_boot_ms: boot_ms,
            lat: lat + dlat as i32,
            lon: lon + dlon as i32,
            alt: alt - (p.z * 1000.0) as i32,
            relative_alt: -(p.z * 1000.0) as i32,
            vx: (st.velocity_ned_mps.x * 100.0) as i16,
            vy: (st.velocity_ned_mps.y * 100.0) as i16,
            vz: (st.velocity_ned_mps.z * 100.0) as i16,
            hdg: u16::MAX,
        })
    }
}

impl Serve {
    /// What SYS_STATUS's masks are made of now.
    fn sensor_inputs(&self, st: &VehicleState) -> SensorInputs {
        let now = self.now_s();
        let (fresh, external) = self.fixes();
        let flying = !st.landed && matches!(st.mode, FlightMode::Guided | FlightMode::Land);
        SensorInputs {
            armed: st.armed,
            ahrs_initialised: self.ekf.initialised(now),
            ahrs_healthy: self.ekf.aligned(now),
            vision_healthy: external && fresh,
            position_control_active: st.armed && (flying || self.vehicle.taking_off()),
            // What the arming request checks (apart from the mode): a home, or one the GPS
            // stand-in gives at once, and fresh fixes.
            prearm_ok: fresh
                && (self.ekf.home().is_some() || self.ekf.gps_stand_in_ready(now, fresh, external)),
            battery_failsafe: self.battery_warned,
            fence_breached: self.fence_breached(),
        }
    }

    /// The battery monitor's reading of the simulated pack.
    fn battery_reading(&self, st: &VehicleState) -> BatteryReading {
        let b = self.vehicle.battery();
        BatteryReading { voltage_v: st.battery_v, current_a: b.current_a, consumed_mah: b.drawn_ah * 1000.0 }
    }

    /// SIM_STATE, as SITL sends it: the true attitude, velocity and location. The simulated world
    /// lies at [`SIM_LOCATION`] (its NED origin, on the ground), whatever EKF origin a client sets.
    fn sim_state(&self) -> MavMessage {
        let t = self.vehicle.truth();
        let (roll, pitch, yaw) = t.attitude.euler_angles();
        let q = t.attitude.quaternion();
        let at = geodetic_from_ned(&t.position_ned_m, &SIM_LOCATION);
        MavMessage::SIM_STATE(SIM_STATE_DATA {
            q1: q.w as f32,
            q2: q.i as f32,
            q3: q.j as f32,
            q4: q.k as f32,
            roll: roll as f32,
            pitch: pitch as f32,
            yaw: yaw as f32,
            lat: at.lat_deg as f32,
            lon: at.lon_deg as f32,
            alt: at.alt_m as f32,
            vn: t.velocity_ned_mps.x as f32,
            ve: t.velocity_ned_mps.y as f32,
            vd: t.velocity_ned_mps.z as f32,
            lat_int: (at.lat_deg * 1e7).round() as i32,
            lon_int: (at.lon_deg * 1e7).round() as i32,
            ..Default::default()
        })
    }
}

/// Where the simulated world lies (SIM_STATE's locations): the default EKF origin's place.
const SIM_LOCATION: Geodetic = Geodetic {
    lat_deg: fls_core::vehicle::DEFAULT_EKF_ORIGIN.0,
    lon_deg: fls_core::vehicle::DEFAULT_EKF_ORIGIN.1,
    alt_m: fls_core::vehicle::DEFAULT_EKF_ORIGIN.2,
};

/// What a ground station asks first; fls sim serve announces itself as ArduCopter 4.5.7 (the
/// drone's firmware) with the capabilities the offboard controller relies on.
fn autopilot_version() -> MavMessage {
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities: MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST,
        flight_sw_version: (4 << 24) | (5 << 16) | (7 << 8) | 255,
        ..Default::default()
    })
}
