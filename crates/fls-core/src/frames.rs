//! Frames and their conversions (DESIGN §2).
//!
//! - **Letter frame**: x right, y depth, z up; x centred on the letter, z from 0 at its bottom.
//! - **Vehicle frame** (MAVLink `LOCAL_NED`): x north/forward, y east/right, z down. The letter is
//!   flown in the vertical y–z plane in front of the vehicle, its bottom at the takeoff altitude.
//!
//! Each conversion is exactly one function here, tested below; nothing else in fls converts frames
//! by hand.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

/// The takeoff altitude of the reference controller, which is also the letter's bottom (DESIGN §5).
pub const DEFAULT_TAKEOFF_ALTITUDE_M: f64 = 1.0;

/// A letter-frame point as a `LOCAL_NED` point: `ned = (letter.y, letter.x, -(takeoff + letter.z))`.
pub fn ned_from_letter(p_letter: &Point3<f64>, takeoff_altitude_m: f64) -> Point3<f64> {
    Point3::new(p_letter.y, p_letter.x, -(takeoff_altitude_m + p_letter.z))
}

/// The inverse of [`ned_from_letter`].
pub fn letter_from_ned(p_ned: &Point3<f64>, takeoff_altitude_m: f64) -> Point3<f64> {
    Point3::new(p_ned.y, p_ned.x, -p_ned.z - takeoff_altitude_m)
}

/// A letter-frame velocity as a `LOCAL_NED` velocity (the same axes, z sign flipped, no offset).
pub fn ned_velocity_from_letter(v_letter: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v_letter.y, v_letter.x, -v_letter.z)
}

/// The inverse of [`ned_velocity_from_letter`].
pub fn letter_velocity_from_ned(v_ned: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v_ned.y, v_ned.x, -v_ned.z)
}

/// A place on the Earth: latitude and longitude in degrees, altitude in metres (up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Altitude, m.
    pub alt_m: f64,
}

/// The radius of the flat-earth conversions, m (WGS-84's equatorial radius).
const EARTH_RADIUS_M: f64 = 6_378_137.0;

/// `p` as a NED point from `reference`, m, on the plane tangent at the reference (north along the
/// meridian, east scaled by the reference's cos latitude): within 0.1 mm of the ellipsoid over
/// the few metres an FLS flies.
pub fn ned_from_geodetic(p: &Geodetic, reference: &Geodetic) -> Point3<f64> {
    let north = (p.lat_deg - reference.lat_deg).to_radians() * EARTH_RADIUS_M;
    let east =
        (p.lon_deg - reference.lon_deg).to_radians() * EARTH_RADIUS_M * reference.lat_deg.to_radians().cos();
    Point3::new(north, east, reference.alt_m - p.alt_m)
}

/// The inverse of [`ned_from_geodetic`].
pub fn geodetic_from_ned(p_ned: &Point3<f64>, reference: &Geodetic) -> Geodetic {
    Geodetic {
        lat_deg: reference.lat_deg + (p_ned.x / EARTH_RADIUS_M).to_degrees(),
        lon_deg: reference.lon_deg
            + (p_ned.y / (EARTH_RADIUS_M * reference.lat_deg.to_radians().cos())).to_degrees(),
        alt_m: reference.alt_m - p_ned.z,
    }
}

/// What the reference controller sends the flight controller for a localizer record: the
/// localizer's `(x, y, z)` (the marker in the — levelled — camera frame) becomes NED `(y, −x, −z)`.
pub fn ned_from_localizer_record(record_xyz: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(record_xyz.y, -record_xyz.x, -record_xyz.z)
}

/// The inverse of [`ned_from_localizer_record`]: the record `(x, y, z)` a level localizer writes for
/// a NED position, `(−y, x, −z)` (the simulator's virtual localizer uses it).
pub fn localizer_record_from_ned(p_ned: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-p_ned.y, p_ned.x, -p_ned.z)
}

/// Rotation marker → NED: the floor marker is laid with its x east, y south and z down (into the
/// floor), which makes a level camera above it see the marker frame's axes as its own (DESIGN §2).
fn ned_from_marker_rotation() -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, -1.0, 0.0, //
        1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0,
    ))
}

/// A marker-frame point (origin at the marker's centre, z into the floor) in the vehicle's NED
/// frame, given where the marker's centre is in NED.
pub fn ned_from_marker(p_marker: &Point3<f64>, marker_origin_ned_m: &Point3<f64>) -> Point3<f64> {
    marker_origin_ned_m + ned_from_marker_rotation() * p_marker.coords
}

/// The inverse of [`ned_from_marker`].
pub fn marker_from_ned(p_ned: &Point3<f64>, marker_origin_ned_m: &Point3<f64>) -> Point3<f64> {
    Point3::from(ned_from_marker_rotation().inverse() * (p_ned - marker_origin_ned_m))
}

/// A marker-frame direction in NED (the rotation of [`ned_from_marker`]).
pub fn ned_from_marker_direction() -> Rotation3<f64> {
    ned_from_marker_rotation()
}

/// Rotation camera → body (FRD) of the FLS's downward camera: image x is the body's right, image y
/// its tail, the optical axis down — a turn of +90° about z.
pub fn body_from_camera() -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, -1.0, 0.0, //
        1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodetic_offsets_are_metres_on_the_tangent_plane_and_round_trip() {
        let home = Geodetic { lat_deg: 60.0, lon_deg: 10.0, alt_m: 100.0 };
        // 1e-5 degree of latitude is 1.113 m everywhere; of longitude, half that at 60° north.
        let p = ned_from_geodetic(&Geodetic { lat_deg: 60.00001, lon_deg: 10.00001, alt_m: 101.5 }, &home);
        assert!((p.x - 1.11319).abs() < 1e-4, "{p}");
        assert!((p.y - 0.55660).abs() < 1e-4, "{p}");
        assert!((p.z + 1.5).abs() < 1e-12, "up is minus down: {p}");
        let q = Point3::new(-2.5, 1.25, -0.8);
        let back = ned_from_geodetic(&geodetic_from_ned(&q, &home), &home);
        assert!((back - q).norm() < 1e-9, "{back} vs {q}");
    }

    #[test]
    fn the_marker_lies_east_south_down_and_the_camera_turned_90_degrees() {
        let origin = Point3::new(0.5, -0.25, 0.0);
        let east = ned_from_marker(&Point3::new(1.0, 0.0, 0.0), &origin) - origin;
        let south = ned_from_marker(&Point3::new(0.0, 1.0, 0.0), &origin) - origin;
        assert!((east - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        assert!((south - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
        let p = Point3::new(0.3, -0.7, 1.1);
        assert!((marker_from_ned(&ned_from_marker(&p, &origin), &origin) - p).norm() < 1e-12);
        let rz90 = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        assert!((body_from_camera().matrix() - rz90.matrix()).norm() < 1e-12);
    }

    #[test]
    fn letter_to_ned_and_back() {
        let p = Point3::new(0.1, 0.02, 0.25);
        let ned = ned_from_letter(&p, 1.0);
        assert_eq!(ned, Point3::new(0.02, 0.1, -1.25));
        assert_eq!(letter_from_ned(&ned, 1.0), p);
    }

    #[test]
    fn letter_bottom_is_takeoff_altitude() {
        let ned = ned_from_letter(&Point3::origin(), 1.5);
        assert_eq!(ned.z, -1.5);
    }

    #[test]
    fn velocities_flip_z_only() {
        let v = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(ned_velocity_from_letter(&v), Vector3::new(2.0, 1.0, -3.0));
        assert_eq!(letter_velocity_from_ned(&ned_velocity_from_letter(&v)), v);
    }

    #[test]
    fn localizer_record_conversion() {
        assert_eq!(ned_from_localizer_record(&Vector3::new(1.0, 2.0, 3.0)), Vector3::new(2.0, -1.0, -3.0));
        let ned = Vector3::new(0.3, -0.2, -1.1);
        assert_eq!(ned_from_localizer_record(&localizer_record_from_ned(&ned)), ned);
    }
}
