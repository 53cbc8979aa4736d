//! The true position an endpoint may report: SIM_STATE (108), which ArduPilot SITL and `fls sim
//! serve` send when asked (MAV_CMD_SET_MESSAGE_INTERVAL) and a real flight controller does not.
//!
//! SIM_STATE gives the true location as latitude, longitude (1e-7 degrees, `lat_int`/`lon_int`:
//! 11 mm steps north, less east) and altitude, in no frame the flight controller's estimate shares:
//! with ExternalNav the estimate lives in the localizer's frame, not at the EKF origin. So the true
//! path is anchored to the estimate once, at the first read while the vehicle is disarmed on the
//! ground (both still): from then on the true position is that estimate plus the true displacement
//! since (the tangent-plane offset, `fls_core::frames::ned_from_geodetic`). The axes are taken to
//! be the same (north, east, down), as they are on SITL and `fls sim serve`. Δ_Traj is
//! centroid-aligned, so the anchor's offset does not change it; the flight log's true and
//! estimated columns then share one frame and can be compared row by row.

use std::time::{Duration, Instant};

use fls_core::frames::{ned_from_geodetic, Geodetic};
use nalgebra::Point3;

/// A true position older than this is not used (the row falls back to the estimate, counted).
const FRESH: Duration = Duration::from_millis(500);

/// The latest SIM_STATE and when it came.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TruthFix {
    pub(crate) location: Geodetic,
    pub(crate) at: Instant,
}

impl TruthFix {
    /// From SIM_STATE's 1e-7-degree integers `lat_int`/`lon_int`; `None` when the sender leaves
    /// them 0 (older senders): its single-precision degrees step by about a metre, too coarse to
    /// measure a letter by.
    pub(crate) fn from_sim_state(lat_int: i32, lon_int: i32, alt_m: f32, at: Instant) -> Option<Self> {
        if lat_int == 0 && lon_int == 0 {
            return None;
        }
        let location = Geodetic {
            lat_deg: f64::from(lat_int) * 1e-7,
            lon_deg: f64::from(lon_int) * 1e-7,
            alt_m: alt_m.into(),
        };
        Some(Self { location, at })
    }
}

/// How a flight's true positions were had.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TruthStats {
    /// State reads that returned the true position.
    pub reads: u64,
    /// State reads after the anchor whose true position was stale (the row holds the estimate).
    pub stale_reads: u64,
}

/// The anchor of the true path to the estimate, and the counts of [`TruthStats`].
#[derive(Debug, Default)]
pub(crate) struct TrueTrack {
    anchor: Option<(Geodetic, Point3<f64>)>,
    stats: TruthStats,
}

impl TrueTrack {
    /// The true position, NED in the estimate's frame, for a state read at `now`; `None` before
    /// the anchor (or without SIM_STATE) and when the latest fix is stale.
    pub(crate) fn position(
        &mut self,
        fix: Option<&TruthFix>,
        estimate: Point3<f64>,
        armed: bool,
        now: Instant,
    ) -> Option<Point3<f64>> {
        let fresh = fix.filter(|f| now.saturating_duration_since(f.at) <= FRESH);
        let Some((location, at)) = self.anchor else {
            let f = fresh.filter(|_| !armed)?;
            self.anchor = Some((f.location, estimate));
            self.stats.reads += 1;
            return Some(estimate);
        };
        let Some(f) = fresh else {
            self.stats.stale_reads += 1;
            return None;
        };
        self.stats.reads += 1;
        Some(at + ned_from_geodetic(&f.location, &location).coords)
    }

    pub(crate) fn stats(&self) -> TruthStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_true_path_starts_at_the_estimate_on_the_ground_and_follows_the_true_displacement() {
        let t0 = Instant::now();
        let ground = Geodetic { lat_deg: -35.3632621, lon_deg: 149.1652374, alt_m: 584.0 };
        let mut track = TrueTrack::default();
        let estimate = Point3::new(0.2, -0.1, 0.0);
        // No SIM_STATE, or one while armed before any anchor: no truth.
        assert_eq!(track.position(None, estimate, false, t0), None);
        let fix = TruthFix { location: ground, at: t0 };
        assert_eq!(track.position(Some(&fix), estimate, true, t0), None);
        assert_eq!(track.position(Some(&fix), estimate, false, t0), Some(estimate));
        // One metre up and 1e-5 degree north (1.113 m) later.
        let up = Geodetic { lat_deg: ground.lat_deg + 1e-5, alt_m: 585.0, ..ground };
        let later = t0 + Duration::from_secs(5);
        let p = track
            .position(Some(&TruthFix { location: up, at: later }), Point3::origin(), true, later)
            .unwrap();
        assert!((p - Point3::new(0.2 + 1.11319, -0.1, -1.0)).norm() < 1e-4, "{p}");
        // A fix older than half a second is stale: counted, not used.
        let stale = later + Duration::from_secs(1);
        assert_eq!(
            track.position(Some(&TruthFix { location: up, at: later }), Point3::origin(), true, stale),
            None
        );
        assert_eq!(track.stats(), TruthStats { reads: 2, stale_reads: 1 });
    }

    #[test]
    fn a_sender_without_the_integer_fields_gives_no_fix() {
        assert!(TruthFix::from_sim_state(0, 0, 584.0, Instant::now()).is_none());
        let f = TruthFix::from_sim_state(-353_632_621, 1_491_652_374, 584.0, Instant::now()).unwrap();
        assert!(
            (f.location.lat_deg + 35.3632621).abs() < 1e-12
                && (f.location.lon_deg - 149.1652374).abs() < 1e-12
        );
    }
}
