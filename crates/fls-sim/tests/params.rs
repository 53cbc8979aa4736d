//! The parameter file: the embedded copy equals the fixture, and both name generations read alike.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use fls_sim::params::{Params, FLS_V5_3_PARAMS};

const FIXTURE: &str = include_str!("fixtures/fls_v5.3.params");

#[test]
fn embedded_copy_is_the_fixture() {
    assert_eq!(FLS_V5_3_PARAMS, FIXTURE);
    assert_eq!(Params::fls_default(), Params::parse(FIXTURE).unwrap());
}

#[test]
fn renamed_parameters_give_the_same_controller() {
    // The drone's 4.5.7 file respelled and rescaled as ArduCopter 4.8 names its parameters, by the
    // one table (fls_core::params::RENAMES): PSC_POSXY_P → PSC_NE_POS_P, PSC_ACCZ_P × 0.1,
    // PSC_VELXY_IMAX × 0.01, WPNAV_SPEED in m/s, ANGLE_MAX in degrees, …. A redefined parameter
    // (ARMING_CHECK) keeps its line.
    let v4_8 = fls_core::params::FirmwareVersion::new(4, 8, 0);
    let mut renamed = String::new();
    let mut respelled = 0;
    for line in FIXTURE.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() >= 5 && !line.starts_with('#') {
            let value: f64 = f[3].parse().unwrap();
            let new = fls_core::params::name_for(f[2], v4_8);
            let (name, value) = match fls_core::params::convert(f[2], new, value) {
                Ok(v) => (new, v),
                Err(_) => (f[2], value),
            };
            respelled += usize::from(name != f[2]);
            renamed.push_str(&format!("{} {} {} {} {}\n", f[0], f[1], name, value, f[4]));
        } else {
            renamed.push_str(line);
            renamed.push('\n');
        }
    }
    assert!(respelled > 40, "{respelled} parameters respelled");
    let new = Params::parse(&renamed).unwrap();
    assert!(new.get("PSC_NE_POS_P").is_some() && !new.iter().any(|(n, _)| n == "PSC_POSXY_P"));
    for gone in
        ["WPNAV_SPEED", "WPNAV_SPEED_UP", "WPNAV_SPEED_DN", "WPNAV_ACCEL", "WPNAV_ACCEL_Z", "ANGLE_MAX"]
    {
        assert!(!new.iter().any(|(n, _)| n == gone), "{gone} is renamed on 4.8");
    }
    let a = fls_sim::flight_controller::FcParams::from_params(&Params::fls_default()).unwrap();
    let b = fls_sim::flight_controller::FcParams::from_params(&new).unwrap();
    // The same controller, to rounding of the rescaled values.
    let (da, db) = (format!("{a:?}"), format!("{b:?}"));
    assert_eq!(a.pos_xy_p, b.pos_xy_p);
    assert!((a.accel_z.kp - b.accel_z.kp).abs() < 1e-12);
    assert!((a.accel_z.ki - b.accel_z.ki).abs() < 1e-12);
    assert!((a.accel_z.imax - b.accel_z.imax).abs() < 1e-12, "{da}\n{db}");
    assert!((a.vel_xy.imax - b.vel_xy.imax).abs() < 1e-12, "{da}\n{db}");
    for (what, x, y) in [
        ("speed_xy_mps", a.speed_xy_mps, b.speed_xy_mps),
        ("accel_xy_mps2", a.accel_xy_mps2, b.accel_xy_mps2),
        ("accel_z_mps2", a.accel_z_mps2, b.accel_z_mps2),
        ("angle_max_rad", a.angle_max_rad, b.angle_max_rad),
        ("yaw_slew_radps", a.yaw_slew_radps, b.yaw_slew_radps),
        ("land_speed_mps", a.land_speed_mps, b.land_speed_mps),
        ("jerk_xy_mps3", a.jerk_xy_mps3, b.jerk_xy_mps3),
        ("jerk_z_mps3", a.jerk_z_mps3, b.jerk_z_mps3),
    ] {
        assert!((x - y).abs() < 1e-9 * x.abs().max(1.0), "{what}: {x} vs {y}");
    }
}
