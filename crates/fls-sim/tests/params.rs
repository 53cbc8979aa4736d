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
    // Rewrite the 4.5 names to the new ones (and rescale PSC_ACCZ_* by 0.1, NOTES.md).
    let mut renamed = String::new();
    for line in FIXTURE.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() >= 5 && !line.starts_with('#') {
            let (name, value): (String, f64) = match f[2] {
                "PSC_POSXY_P" => ("PSC_NE_POS_P".into(), f[3].parse().unwrap()),
                "PSC_VELXY_P" => ("PSC_NE_VEL_P".into(), f[3].parse().unwrap()),
                "PSC_POSZ_P" => ("PSC_D_POS_P".into(), f[3].parse().unwrap()),
                "PSC_VELZ_P" => ("PSC_D_VEL_P".into(), f[3].parse().unwrap()),
                "PSC_ACCZ_P" => ("PSC_D_ACC_P".into(), f[3].parse::<f64>().unwrap() * 0.1),
                "PSC_ACCZ_I" => ("PSC_D_ACC_I".into(), f[3].parse::<f64>().unwrap() * 0.1),
                "ARMING_CHECK" => ("ARMING_SKIPCHK".into(), f[3].parse().unwrap()),
                other => (other.into(), f[3].parse().unwrap()),
            };
            renamed.push_str(&format!("{} {} {} {} {}\n", f[0], f[1], name, value, f[4]));
        } else {
            renamed.push_str(line);
            renamed.push('\n');
        }
    }
    let new = Params::parse(&renamed).unwrap();
    assert!(new.get("PSC_NE_POS_P").is_some() && !new.iter().any(|(n, _)| n == "PSC_POSXY_P"));
    let a = fls_sim::flight_controller::FcParams::from_params(&Params::fls_default()).unwrap();
    let b = fls_sim::flight_controller::FcParams::from_params(&new).unwrap();
    assert_eq!(a.pos_xy_p, b.pos_xy_p);
    assert!((a.accel_z.kp - b.accel_z.kp).abs() < 1e-12);
    assert!((a.accel_z.ki - b.accel_z.ki).abs() < 1e-12);
}
