//! The guards of a flight in the air, beside the battery and localization failsafes of `super`:
//! the flight's own geofence ([`FlightBox`]) and the check that the position estimate follows the
//! vehicle (the failsafe `position_source`: positions that are not this vehicle's).

use fls_core::flight_log::Phase;
use fls_core::frames::letter_from_ned;
use fls_core::vehicle::{Vehicle, VehicleState};
use fls_core::Trajectory;
use nalgebra::{Point3, Vector3};

use super::{Failsafe, Flight, Stop};

/// The box a flight stays in (letter frame): every setpoint, the hover point and the column down
/// to the takeoff spot, grown by a margin on every side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightBox {
    /// The lower corner, m.
    pub min: Point3<f64>,
    /// The upper corner, m.
    pub max: Point3<f64>,
}

impl FlightBox {
    /// The box of `trajectory` flown from `hover` (letter frame) at `takeoff_altitude_m`, grown by
    /// `margin_m`.
    pub fn of(trajectory: &Trajectory, hover: Point3<f64>, takeoff_altitude_m: f64, margin_m: f64) -> Self {
        let ground = Point3::new(hover.x, hover.y, -takeoff_altitude_m);
        let points = trajectory.fragments.iter().flat_map(|f| f.positions.iter().copied());
        let (mut min, mut max) = (hover.inf(&ground), hover.sup(&ground));
        for p in points.chain(std::iter::once(trajectory.start_position)) {
            min = min.inf(&p);
            max = max.sup(&p);
        }
        let m = Vector3::repeat(margin_m);
        Self { min: min - m, max: max + m }
    }

    /// How `p` is outside the box, in words; `None` inside.
    pub fn outside(&self, p: &Point3<f64>) -> Option<String> {
        let axes = ["x", "y", "z"];
        (0..3).find_map(|i| {
            let (lo, hi) = (self.min[i], self.max[i]);
            (p[i] < lo || p[i] > hi).then(|| {
                format!(
                    "the position estimate left the flight's box: {} = {:.2} m, the box {:.2} to {:.2} m (the trajectory, the hover point and the takeoff column, with its margin)",
                    axes[i], p[i], lo, hi
                )
            })
        })
    }
}

/// The least horizontal move of the setpoint, m, over which the estimate must be seen to follow.
pub const SOURCE_MOVE_MIN_M: f64 = 0.06;
/// How long a vehicle may trail its setpoints, s: the setpoint's move is judged up to this long
/// before the estimate's (the paper's pipeline trails by ≈ 0.4 s).
pub const SOURCE_LAG_S: f64 = 0.6;
/// The least share of the setpoint's move, over the same window, that the estimate must make.
pub const SOURCE_MOVE_SHARE: f64 = 0.3;
/// An estimate unchanged this long, s, is stale: the position-source checks wait for news.
const STALE_ESTIMATE_S: f64 = 0.25;

impl<V: Vehicle> Flight<'_, '_, V> {
    /// After the takeoff: an estimate that does not move as the setpoints do, or stays far from
    /// them, means the positions forwarded are not this vehicle's (failsafe `position_source`).
    ///
    /// Horizontally, over the last `source_follow_s`·2 s: when the setpoint got at least
    /// [`SOURCE_MOVE_MIN_M`] from where it was (until [`SOURCE_LAG_S`] ago) and the estimate less
    /// than [`SOURCE_MOVE_SHARE`] of that, the estimate is not following — a flight controller chasing a setpoint it never sees itself
    /// reach flies away; the distance alone would not show it (the stuck estimate can sit within
    /// centimetres of a slow setpoint).
    pub(super) fn check_source_follows(&mut self, state: &VehicleState) -> Result<(), Stop> {
        if !matches!(self.phase, Phase::Approach | Phase::Hold | Phase::Trajectory | Phase::Return) {
            self.source_off_since = None;
            self.source_track.clear();
            return Ok(());
        }
        let est = letter_from_ned(&state.position_ned_m, self.alt());
        // An estimate that stopped changing altogether is stale telemetry (a flight controller gone
        // silent: the heartbeat check's to judge), not a source that lies.
        if self.source_track.back().is_some_and(|b| b.1 == est) {
            let since = *self.source_stale_since.get_or_insert(state.time_s);
            if state.time_s - since > STALE_ESTIMATE_S {
                self.source_track.clear();
                self.source_off_since = None;
            }
            return Ok(());
        }
        self.source_stale_since = None;
        let window_s = 2.0 * self.cfg.source_follow_s;
        self.source_track.push_back((state.time_s, est, self.sp_letter));
        while self.source_track.front().is_some_and(|f| state.time_s - f.0 > window_s) {
            self.source_track.pop_front();
        }
        if let Some(&(t0, est0, sp0)) = self.source_track.front() {
            let horizontal = |a: Point3<f64>, b: Point3<f64>| (a.x - b.x).hypot(a.y - b.y);
            // How far each got from where it was at the window's start: the setpoint until
            // SOURCE_LAG_S ago (a vehicle may trail its setpoints by that much), the estimate until
            // now. The farthest, not the net move, so a stroke that turns back still counts.
            let lag_end = state.time_s - SOURCE_LAG_S;
            let sp_moved = self
                .source_track
                .iter()
                .take_while(|s| s.0 <= lag_end)
                .map(|s| horizontal(s.2, sp0))
                .fold(0.0, f64::max);
            let est_moved = self.source_track.iter().map(|s| horizontal(s.1, est0)).fold(0.0, f64::max);
            if state.time_s - t0 >= window_s - 1e-6
                && sp_moved >= SOURCE_MOVE_MIN_M
                && est_moved < SOURCE_MOVE_SHARE * sp_moved
            {
                self.source_fault = Some(format!(
                    "the setpoint moved {sp_moved:.2} m across and the position estimate {est_moved:.3} m in {window_s:.1} s \
                     (at least {:.0} % of it expected within {SOURCE_LAG_S:.1} s): the position source does not follow this vehicle",
                    SOURCE_MOVE_SHARE * 100.0
                ));
                return Err(Stop::Failsafe(Failsafe::PositionSource));
            }
        }
        let off = (est - self.sp_letter).norm();
        if off <= self.cfg.source_follow_m {
            self.source_off_since = None;
            return Ok(());
        }
        let since = *self.source_off_since.get_or_insert(state.time_s);
        if state.time_s - since >= self.cfg.source_follow_s {
            self.source_fault = Some(format!(
                "the position estimate stayed {off:.2} m from the setpoint for {:.1} s (at most {:.2} m): \
                 the position source does not follow this vehicle",
                state.time_s - since,
                self.cfg.source_follow_m
            ));
            return Err(Stop::Failsafe(Failsafe::PositionSource));
        }
        Ok(())
    }
}
