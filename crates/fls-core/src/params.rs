//! ArduPilot parameter files (QGroundControl format): the simulator's flight controller reads its
//! gains from them, and `fls fly` its motion limits ([`MotionLimits`]).
//!
//! A file has one parameter per line, `vehicle component NAME value type`, separated by tabs or
//! spaces; lines starting with `#` and blank lines are ignored (DESIGN §3). The drone's own file
//! (ArduCopter 4.5.7) is embedded as [`Params::fls_default`].
//!
//! ArduPilot renamed several parameters after 4.5 (`reference/ardupilot/NOTES.md`); [`Params::get`]
//! accepts both spellings and converts the rescaled ones to the 4.5 units, so a file from either
//! generation gives the same vehicle.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::CoreError;

/// The FLS v5.3 parameter file (ArduCopter 4.5.7), embedded (see `data/README.md`).
pub const FLS_V5_3_PARAMS: &str = include_str!("../data/fls_v5.3.params");

/// Old (4.5) name, new name, and the factor that converts a value under the new name to the old
/// name's units (`PSC_D_ACC_P` is `PSC_ACCZ_P` × 0.1, NOTES.md).
const RENAMES: &[(&str, &str, f64)] = &[
    ("ARMING_CHECK", "ARMING_SKIPCHK", 1.0),
    ("GPS_TYPE", "GPS1_TYPE", 1.0),
    ("PSC_POSXY_P", "PSC_NE_POS_P", 1.0),
    ("PSC_VELXY_P", "PSC_NE_VEL_P", 1.0),
    ("PSC_VELXY_I", "PSC_NE_VEL_I", 1.0),
    ("PSC_VELXY_D", "PSC_NE_VEL_D", 1.0),
    ("PSC_VELXY_IMAX", "PSC_NE_VEL_IMAX", 1.0),
    ("PSC_VELXY_FF", "PSC_NE_VEL_FF", 1.0),
    ("PSC_VELXY_FLTE", "PSC_NE_VEL_FLTE", 1.0),
    ("PSC_VELXY_FLTD", "PSC_NE_VEL_FLTD", 1.0),
    ("PSC_POSZ_P", "PSC_D_POS_P", 1.0),
    ("PSC_VELZ_P", "PSC_D_VEL_P", 1.0),
    ("PSC_VELZ_I", "PSC_D_VEL_I", 1.0),
    ("PSC_VELZ_D", "PSC_D_VEL_D", 1.0),
    ("PSC_VELZ_IMAX", "PSC_D_VEL_IMAX", 1.0),
    ("PSC_ACCZ_P", "PSC_D_ACC_P", 10.0),
    ("PSC_ACCZ_I", "PSC_D_ACC_I", 10.0),
    ("PSC_ACCZ_D", "PSC_D_ACC_D", 10.0),
    ("PSC_ACCZ_IMAX", "PSC_D_ACC_IMAX", 1.0),
    ("PSC_ACCZ_FLTE", "PSC_D_ACC_FLTE", 1.0),
    ("PSC_JERK_XY", "PSC_JERK_NE", 1.0),
];

/// A parsed parameter set: name → value (ArduPilot stores every parameter as a float on the wire).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Params {
    values: BTreeMap<String, f64>,
    /// The file's type column: each parameter's MAV_PARAM_TYPE as the firmware that wrote the file
    /// reported it (2 INT8, 4 INT16, 6 INT32, 9 REAL32).
    #[serde(skip)]
    types: BTreeMap<String, u8>,
}

impl Params {
    /// Parses a QGroundControl parameter file.
    ///
    /// # Errors
    /// [`CoreError::ParamSyntax`] naming the line when a line has fewer than four fields or a value
    /// that is not a number.
    pub fn parse(text: &str) -> Result<Self, CoreError> {
        let mut values = BTreeMap::new();
        let mut types = BTreeMap::new();
        for (index, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split_whitespace().collect();
            if fields.len() < 4 {
                return Err(CoreError::ParamSyntax {
                    line: index + 1,
                    problem: format!("expected `vehicle component NAME value type`, got {line:?}"),
                });
            }
            let name = fields[2];
            let value: f64 = fields[3].parse().map_err(|_| CoreError::ParamSyntax {
                line: index + 1,
                problem: format!("value {:?} of {name} is not a number", fields[3]),
            })?;
            if !value.is_finite() {
                return Err(CoreError::ParamSyntax {
                    line: index + 1,
                    problem: format!("value {:?} of {name} is not finite", fields[3]),
                });
            }
            values.insert(name.to_string(), value);
            if let Some(t) = fields.get(4).and_then(|t| t.parse::<u8>().ok()) {
                types.insert(name.to_string(), t);
            }
        }
        Ok(Self { values, types })
    }

    /// The FLS v5.3 drone's parameters (the embedded copy of `fls_v5.3.params`).
    pub fn fls_default() -> Self {
        // The embedded file is checked by a unit test to parse; an empty set would make every
        // later `get` report the missing parameter, so this never hides a problem.
        Self::parse(FLS_V5_3_PARAMS).unwrap_or_default()
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True when there are no parameters.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Sets (or adds) a parameter under exactly this name.
    pub fn set(&mut self, name: &str, value: f64) {
        self.values.insert(name.to_string(), value);
    }

    /// The value of a parameter, by its 4.5 name or its newer name (converted to 4.5 units).
    /// The 4.5 name wins when both are present.
    pub fn get(&self, name: &str) -> Option<f64> {
        if let Some(v) = self.values.get(name) {
            return Some(*v);
        }
        for (old, new, scale) in RENAMES {
            if *old == name {
                return self.values.get(*new).map(|v| v * scale);
            }
            if *new == name {
                return self.values.get(*old).map(|v| v / scale);
            }
        }
        None
    }

    /// Like [`Params::get`], but a missing parameter is an error naming it and its aliases.
    ///
    /// # Errors
    /// [`CoreError::ParamMissing`].
    pub fn require(&self, name: &str) -> Result<f64, CoreError> {
        self.get(name).ok_or_else(|| CoreError::ParamMissing {
            name: name.to_string(),
            aliases: RENAMES
                .iter()
                .filter_map(|(old, new, _)| {
                    if *old == name {
                        Some((*new).to_string())
                    } else if *new == name {
                        Some((*old).to_string())
                    } else {
                        None
                    }
                })
                .collect(),
        })
    }

    /// A parameter's MAV_PARAM_TYPE from the file's type column (what ArduPilot sends in
    /// PARAM_VALUE for it), `None` when the file gave none or the parameter was [`Params::set`].
    pub fn mavlink_type(&self, name: &str) -> Option<u8> {
        self.types.get(name).copied()
    }

    /// Iterates over (name, value) in name order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, f64)> {
        self.values.iter().map(|(k, v)| (k.as_str(), *v))
    }
}

/// What a vehicle's parameters let a trajectory ask of it (ArduCopter's GUIDED position
/// controller): the numbers `fls fly` checks a trajectory against before flying, and the
/// simulator's flight controller flies with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MotionLimits {
    /// Largest horizontal speed, m/s (`WPNAV_SPEED`; the simulator also lowers it to the drag
    /// limit at `ANGLE_MAX`).
    pub max_horizontal_speed_mps: f64,
    /// Largest climb rate, m/s (`WPNAV_SPEED_UP`).
    pub max_climb_mps: f64,
    /// Largest descent rate, m/s (`WPNAV_SPEED_DN`).
    pub max_descent_mps: f64,
    /// Largest horizontal acceleration of the shaped target, m/s² (`WPNAV_ACCEL`, at most
    /// g·tan(`ANGLE_MAX`)).
    pub max_horizontal_accel_mps2: f64,
    /// Largest vertical acceleration of the shaped target, m/s² (`WPNAV_ACCEL_Z`).
    pub max_vertical_accel_mps2: f64,
    /// Lean-angle limit, rad (`PSC_ANGLE_MAX` in degrees when set, else `ANGLE_MAX` in
    /// centidegrees).
    pub max_lean_rad: f64,
    /// GUIDED velocity timeout, s (`GUID_TIMEOUT`): setpoints must come faster than this.
    pub guided_timeout_s: f64,
}

/// `value` of the parameter `name` when it is finite and > 0.
///
/// # Errors
/// [`CoreError::ParamRange`] naming the parameter and the value.
pub fn positive(name: &str, value: f64) -> Result<f64, CoreError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CoreError::ParamRange { name: name.into(), value, bound: "must be > 0".into() })
    }
}

impl MotionLimits {
    /// The limits in `p` (ArduCopter's defaults for parameters the file does not have).
    ///
    /// # Errors
    /// [`CoreError::ParamRange`] for a non-positive speed, acceleration or timeout, or a lean limit
    /// outside 10–80°.
    pub fn from_params(p: &Params) -> Result<Self, CoreError> {
        let opt = |n: &str, d: f64| p.get(n).unwrap_or(d);
        let angle_cd = match p.get("PSC_ANGLE_MAX") {
            Some(deg) if deg > 0.0 => deg * 100.0,
            _ => opt("ANGLE_MAX", 3000.0),
        };
        if !(1000.0..=8000.0).contains(&angle_cd) {
            return Err(CoreError::ParamRange {
                name: "ANGLE_MAX".into(),
                value: angle_cd,
                bound: "must be in [1000, 8000] centidegrees".into(),
            });
        }
        let lean = (angle_cd / 100.0).to_radians();
        const GRAVITY_MPS2: f64 = 9.80665;
        Ok(Self {
            max_horizontal_speed_mps: positive("WPNAV_SPEED", opt("WPNAV_SPEED", 1000.0) / 100.0)?,
            max_climb_mps: positive("WPNAV_SPEED_UP", opt("WPNAV_SPEED_UP", 250.0) / 100.0)?,
            max_descent_mps: positive("WPNAV_SPEED_DN", opt("WPNAV_SPEED_DN", 150.0) / 100.0)?,
            max_horizontal_accel_mps2: positive("WPNAV_ACCEL", opt("WPNAV_ACCEL", 250.0) / 100.0)?
                .min(GRAVITY_MPS2 * lean.tan()),
            max_vertical_accel_mps2: positive("WPNAV_ACCEL_Z", opt("WPNAV_ACCEL_Z", 100.0) / 100.0)?,
            max_lean_rad: lean,
            guided_timeout_s: positive("GUID_TIMEOUT", opt("GUID_TIMEOUT", 3.0))?,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn embedded_file_parses_with_the_controller_gains() {
        let p = Params::parse(FLS_V5_3_PARAMS).unwrap();
        assert!(p.len() > 1200, "{}", p.len());
        assert_eq!(p.get("PSC_POSXY_P"), Some(1.5));
        assert_eq!(p.get("ANGLE_MAX"), Some(3000.0));
        assert_eq!(p.get("VISO_DELAY_MS"), Some(10.0));
        assert!((p.get("MOT_THST_HOVER").unwrap() - 0.1996).abs() < 1e-4);
    }

    #[test]
    fn the_flss_motion_limits_come_from_its_parameters() {
        let m = MotionLimits::from_params(&Params::fls_default()).unwrap();
        assert!((m.max_lean_rad - 30f64.to_radians()).abs() < 1e-12, "{m:?}");
        assert!(m.max_horizontal_accel_mps2 <= 9.80665 * m.max_lean_rad.tan() + 1e-12);
        assert!(m.guided_timeout_s > 0.0 && m.max_climb_mps > 0.0);
        let mut bad = Params::fls_default();
        bad.set("WPNAV_SPEED", 0.0);
        assert!(MotionLimits::from_params(&bad).unwrap_err().to_string().contains("WPNAV_SPEED"));
    }

    #[test]
    fn new_names_are_accepted_and_rescaled() {
        let p = Params::parse("1 1 PSC_NE_POS_P 1.5 9\n1 1 PSC_D_ACC_P 0.025 9\n").unwrap();
        assert_eq!(p.get("PSC_POSXY_P"), Some(1.5));
        assert!((p.get("PSC_ACCZ_P").unwrap() - 0.25).abs() < 1e-12);
        let old = Params::parse("1\t1\tPSC_POSXY_P\t2.0\t9").unwrap();
        assert_eq!(old.get("PSC_NE_POS_P"), Some(2.0));
    }

    #[test]
    fn comments_blank_lines_and_errors() {
        let p = Params::parse("# header\n\n  # indented comment\n1 1 A 1 2\n").unwrap();
        assert_eq!(p.len(), 1);
        let e = Params::parse("1 1 A\n").unwrap_err();
        assert!(matches!(e, CoreError::ParamSyntax { line: 1, .. }), "{e}");
        let e = Params::parse("# x\n1 1 A abc 9\n").unwrap_err();
        assert!(e.to_string().contains("line 2") && e.to_string().contains("abc"), "{e}");
        let e = Params::default().require("PSC_POSXY_P").unwrap_err();
        assert!(e.to_string().contains("PSC_NE_POS_P"), "{e}");
    }
}
