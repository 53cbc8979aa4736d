//! ArduPilot parameter files (QGroundControl format): the simulator's flight controller reads its
//! gains from them, and `fls fly` its motion limits ([`MotionLimits`]).
//!
//! A file has one parameter per line, `vehicle component NAME value type`, separated by tabs or
//! spaces; lines starting with `#` and blank lines are ignored (DESIGN §3). The drone's own file
//! (ArduCopter 4.5.7) is embedded as [`Params::fls_default`].
//!
//! ArduPilot renamed many parameters after 4.5, some with new units ([`RENAMES`], one table for
//! files and for the live flight controller alike, docs/notes/sitl.md): [`Params::get`] accepts
//! either spelling and converts a value under a new name to the 4.5 units, so a file from either
//! generation gives the same vehicle; [`Rename::name_for`] and [`convert`] spell a parameter and its
//! value the way a given firmware does; [`translate_defaults`] rewrites a SITL defaults file for the
//! names a firmware reports, and refuses a name it has under neither spelling.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::CoreError;

/// The FLS v5.3 parameter file (ArduCopter 4.5.7), embedded (see `data/README.md`).
pub const FLS_V5_3_PARAMS: &str = include_str!("../data/fls_v5.3.params");

/// An ArduCopter firmware version, `MAJOR.MINOR.PATCH`: which spelling of a renamed parameter it
/// uses ([`Rename::since`]). A `-dev` or `-beta` suffix is read as the release it leads to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct FirmwareVersion {
    /// Major version (4).
    pub major: u16,
    /// Minor version (5 for the drone's 4.5.7).
    pub minor: u16,
    /// Patch version.
    pub patch: u16,
}

impl FirmwareVersion {
    /// The firmware of the FLS v5.3 drone (its parameter file's header): ArduCopter 4.5.7.
    pub const FLS_DRONE: Self = Self::new(4, 5, 7);

    /// `major.minor.patch`.
    pub const fn new(major: u16, minor: u16, patch: u16) -> Self {
        Self { major, minor, patch }
    }
}

impl Default for FirmwareVersion {
    fn default() -> Self {
        Self::FLS_DRONE
    }
}

impl fmt::Display for FirmwareVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}.{}", self.major, self.minor, self.patch)
    }
}

impl FromStr for FirmwareVersion {
    type Err = CoreError;

    /// `4.5.7`, `4.8.0`, `4.8.0-dev` (the suffix is dropped), `V4.5.7`.
    fn from_str(text: &str) -> Result<Self, CoreError> {
        let bad = || CoreError::FirmwareVersion { text: text.to_string() };
        let core = text.trim().trim_start_matches(['V', 'v']);
        let core = core.split_once('-').map_or(core, |(c, _)| c);
        let parts: Vec<&str> = core.split('.').collect();
        if parts.len() != 3 {
            return Err(bad());
        }
        let n = |i: usize| parts[i].parse::<u16>().map_err(|_| bad());
        Ok(Self::new(n(0)?, n(1)?, n(2)?))
    }
}

/// How a value under a parameter's new name relates to its value under the old one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Conversion {
    /// new = old × factor: 1 for a pure rename, 0.01 for centimetres (or centidegrees) become
    /// metres (degrees).
    Scale(f64),
    /// The parameter's meaning changed; no value carries over (the reason, in words).
    Redefined(&'static str),
}

/// One renamed ArduCopter parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rename {
    /// The name up to [`Rename::since`] (the FLS drone's 4.5.7 name).
    pub old: &'static str,
    /// The name from [`Rename::since`] on.
    pub new: &'static str,
    /// The first release that uses [`Rename::new`].
    pub since: FirmwareVersion,
    /// The value under `new` from the value under `old`.
    pub conversion: Conversion,
}

impl Rename {
    /// The name firmware `firmware` uses.
    pub fn name_for(&self, firmware: FirmwareVersion) -> &'static str {
        if firmware >= self.since {
            self.new
        } else {
            self.old
        }
    }

    /// The value under [`Rename::new`] of `old_value` under [`Rename::old`].
    ///
    /// # Errors
    /// [`CoreError::ParamNotConvertible`] for a [`Conversion::Redefined`] parameter.
    pub fn new_from_old(&self, old_value: f64) -> Result<f64, CoreError> {
        match self.conversion {
            Conversion::Scale(k) => Ok(scale(old_value, k)),
            Conversion::Redefined(why) => Err(self.not_convertible(self.old, self.new, why)),
        }
    }

    /// The value under [`Rename::old`] of `new_value` under [`Rename::new`].
    ///
    /// # Errors
    /// [`CoreError::ParamNotConvertible`] for a [`Conversion::Redefined`] parameter.
    pub fn old_from_new(&self, new_value: f64) -> Result<f64, CoreError> {
        match self.conversion {
            Conversion::Scale(k) => Ok(scale(new_value, 1.0 / k)),
            Conversion::Redefined(why) => Err(self.not_convertible(self.new, self.old, why)),
        }
    }

    /// The other spelling of `name` (which must be one of the two).
    pub fn other(&self, name: &str) -> &'static str {
        if name == self.old {
            self.new
        } else {
            self.old
        }
    }

    fn not_convertible(&self, from: &str, to: &str, why: &str) -> CoreError {
        CoreError::ParamNotConvertible { from: from.into(), to: to.into(), why: why.into() }
    }
}

/// `value × k`, computed as a division by 1/k when k < 1 so that decimal values stay exact in
/// print (250 × 0.01 is 2.5, not 2.5000000000000004): 1/0.01, 1/0.1 and 1/0.001 are whole in f64.
fn scale(value: f64, k: f64) -> f64 {
    if k < 1.0 {
        value / (1.0 / k)
    } else {
        value * k
    }
}

const V4_6: FirmwareVersion = FirmwareVersion::new(4, 6, 0);
const V4_7: FirmwareVersion = FirmwareVersion::new(4, 7, 0);

const fn same(old: &'static str, new: &'static str) -> Rename {
    Rename { old, new, since: V4_7, conversion: Conversion::Scale(1.0) }
}

const fn scaled(old: &'static str, new: &'static str, k: f64) -> Rename {
    Rename { old, new, since: V4_7, conversion: Conversion::Scale(k) }
}

/// Centimetres (or centidegrees) in 4.5, metres (degrees) from 4.7: new = old × 0.01.
const fn si(old: &'static str, new: &'static str) -> Rename {
    scaled(old, new, 0.01)
}

/// Every ArduCopter parameter renamed since 4.5 that fls reads, sets or gives to SITL, and its
/// family (docs/notes/sitl.md, "Parameter names", lists the sources line by line):
///
/// - `PSC_*`: ArduPilot `libraries/AC_AttitudeControl/AC_PosControl.cpp`, `var_info` ("Previously
///   _POSXY_P", "6 was _VELXY_ which has become _NE_VEL_", `_JERK_NE`/`_JERK_D` at the old
///   `_JERK_XY`/`_JERK_Z` indices) and `convert_parameters()` ("PARAMETER_CONVERSION - Added:
///   Nov-2024 for 4.7": moved as they are, `PSC_ACCZ_P/I/D` scaled by 0.1, `PSC_VELXY_IMAX` and
///   `PSC_VELZ_IMAX` by 0.01 (cm/s² → m/s²), `PSC_ACCZ_IMAX` by 0.001).
/// - `WPNAV_*` → `WP_*` (the group's new prefix, cm → m), `ANGLE_MAX` → `ATC_ANGLE_MAX` (cd → deg),
///   `ATC_ACCEL_*_MAX` → `ATC_ACC_*_MAX` and `ATC_SLEW_YAW` → `ATC_RATE_WPY_MAX` (cdeg → deg),
///   `LOIT_*`, `LAND_*`, `PILOT_*`, `RTL_*`: the 4.7 rename lists of QGroundControl
///   (`ArduCopterFirmwarePlugin.cc`, `remapV4_7`) and Mission Planner (`paramchanges47.cs`, with
///   the units), `WP_SPD` in m/s at `AC_WPNav.cpp` of Copter-4.7.2. `WPNAV_JERK` → `WP_JERK` follows
///   from the prefix alone (no list names it; m/s³ before and after).
/// - `ARMING_CHECK` → `ARMING_SKIPCHK` (4.7, PR 31568): a bitmask of checks to *skip*, so no value
///   carries over. `GPS_TYPE` → `GPS1_TYPE` (4.6, shared/reference/ardupilot/NOTES.md).
pub const RENAMES: &[Rename] = &[
    Rename {
        old: "ARMING_CHECK",
        new: "ARMING_SKIPCHK",
        since: V4_7,
        conversion: Conversion::Redefined(
            "ARMING_SKIPCHK is a bitmask of checks to skip, ARMING_CHECK one of checks to run; set it by hand",
        ),
    },
    Rename { old: "GPS_TYPE", new: "GPS1_TYPE", since: V4_6, conversion: Conversion::Scale(1.0) },
    si("ANGLE_MAX", "ATC_ANGLE_MAX"),
    si("ATC_ACCEL_R_MAX", "ATC_ACC_R_MAX"),
    si("ATC_ACCEL_P_MAX", "ATC_ACC_P_MAX"),
    si("ATC_ACCEL_Y_MAX", "ATC_ACC_Y_MAX"),
    si("ATC_SLEW_YAW", "ATC_RATE_WPY_MAX"),
    same("PSC_POSXY_P", "PSC_NE_POS_P"),
    same("PSC_VELXY_P", "PSC_NE_VEL_P"),
    same("PSC_VELXY_I", "PSC_NE_VEL_I"),
    same("PSC_VELXY_D", "PSC_NE_VEL_D"),
    si("PSC_VELXY_IMAX", "PSC_NE_VEL_IMAX"),
    same("PSC_VELXY_FF", "PSC_NE_VEL_FF"),
    same("PSC_VELXY_FLTE", "PSC_NE_VEL_FLTE"),
    same("PSC_VELXY_FLTD", "PSC_NE_VEL_FLTD"),
    same("PSC_POSZ_P", "PSC_D_POS_P"),
    same("PSC_VELZ_P", "PSC_D_VEL_P"),
    same("PSC_VELZ_I", "PSC_D_VEL_I"),
    same("PSC_VELZ_D", "PSC_D_VEL_D"),
    si("PSC_VELZ_IMAX", "PSC_D_VEL_IMAX"),
    same("PSC_VELZ_FF", "PSC_D_VEL_FF"),
    same("PSC_VELZ_FLTE", "PSC_D_VEL_FLTE"),
    same("PSC_VELZ_FLTD", "PSC_D_VEL_FLTD"),
    scaled("PSC_ACCZ_P", "PSC_D_ACC_P", 0.1),
    scaled("PSC_ACCZ_I", "PSC_D_ACC_I", 0.1),
    scaled("PSC_ACCZ_D", "PSC_D_ACC_D", 0.1),
    scaled("PSC_ACCZ_IMAX", "PSC_D_ACC_IMAX", 0.001),
    same("PSC_ACCZ_FF", "PSC_D_ACC_FF"),
    same("PSC_ACCZ_FLTT", "PSC_D_ACC_FLTT"),
    same("PSC_ACCZ_FLTE", "PSC_D_ACC_FLTE"),
    same("PSC_ACCZ_FLTD", "PSC_D_ACC_FLTD"),
    same("PSC_ACCZ_SMAX", "PSC_D_ACC_SMAX"),
    same("PSC_ACCZ_PDMX", "PSC_D_ACC_PDMX"),
    same("PSC_ACCZ_D_FF", "PSC_D_ACC_D_FF"),
    same("PSC_ACCZ_NTF", "PSC_D_ACC_NTF"),
    same("PSC_ACCZ_NEF", "PSC_D_ACC_NEF"),
    same("PSC_JERK_XY", "PSC_JERK_NE"),
    same("PSC_JERK_Z", "PSC_JERK_D"),
    si("WPNAV_SPEED", "WP_SPD"),
    si("WPNAV_SPEED_UP", "WP_SPD_UP"),
    si("WPNAV_SPEED_DN", "WP_SPD_DN"),
    si("WPNAV_ACCEL", "WP_ACC"),
    si("WPNAV_ACCEL_Z", "WP_ACC_Z"),
    si("WPNAV_ACCEL_C", "WP_ACC_CNR"),
    si("WPNAV_RADIUS", "WP_RADIUS_M"),
    same("WPNAV_JERK", "WP_JERK"),
    si("LOIT_SPEED", "LOIT_SPEED_MS"),
    si("LOIT_ACC_MAX", "LOIT_ACC_MAX_M"),
    si("LOIT_BRK_ACCEL", "LOIT_BRK_ACC_M"),
    si("LOIT_BRK_JERK", "LOIT_BRK_JRK_M"),
    si("LAND_SPEED", "LAND_SPD_MS"),
    si("LAND_SPEED_HIGH", "LAND_SPD_HIGH_MS"),
    si("LAND_ALT_LOW", "LAND_ALT_LOW_M"),
    si("PILOT_SPEED_UP", "PILOT_SPD_UP"),
    si("PILOT_SPEED_DN", "PILOT_SPD_DN"),
    si("PILOT_ACCEL_Z", "PILOT_ACC_Z"),
    si("PILOT_TKOFF_ALT", "PILOT_TKO_ALT_M"),
    si("RTL_ALT", "RTL_ALT_M"),
    si("RTL_SPEED", "RTL_SPEED_MS"),
    si("RTL_ALT_FINAL", "RTL_ALT_FINAL_M"),
    si("RTL_CLIMB_MIN", "RTL_CLIMB_MIN_M"),
    si("CIRCLE_RADIUS", "CIRCLE_RADIUS_M"),
    si("PHLD_BRAKE_ANGLE", "PHLD_BRK_ANGLE"),
    same("PHLD_BRAKE_RATE", "PHLD_BRK_RATE"),
    same("EK3_MAX_FLOW", "EK3_FLOW_MAX"),
];

/// The rename `name` is either spelling of, if any.
pub fn rename_of(name: &str) -> Option<&'static Rename> {
    RENAMES.iter().find(|r| r.old == name || r.new == name)
}

/// The name firmware `firmware` gives the parameter `name` (either spelling; an unrenamed name is
/// its own).
pub fn name_for(name: &str, firmware: FirmwareVersion) -> &str {
    rename_of(name).map_or(name, |r| r.name_for(firmware))
}

/// `value`, given under the name `from`, in the units of `to` (the same name, or its other
/// spelling).
///
/// # Errors
/// [`CoreError::ParamNotConvertible`] when `to` is not a spelling of `from`, or the parameter was
/// redefined ([`Conversion::Redefined`]).
pub fn convert(from: &str, to: &str, value: f64) -> Result<f64, CoreError> {
    if from == to {
        return Ok(value);
    }
    match rename_of(from) {
        Some(r) if r.old == from && r.new == to => r.new_from_old(value),
        Some(r) if r.new == from && r.old == to => r.old_from_new(value),
        _ => Err(CoreError::ParamNotConvertible {
            from: from.into(),
            to: to.into(),
            why: "they are not two names of one parameter".into(),
        }),
    }
}

/// Rewrites a defaults file as ArduPilot SITL's `--defaults` and MAVProxy read it (`NAME VALUE` or
/// `NAME,VALUE` per line, `#` comments) for a firmware that reports exactly the names for which
/// `knows` is true: a name it knows stays, a name it knows under the other spelling of
/// [`RENAMES`] is respelled and its value converted, comments and blank lines stay as they are.
/// `what` names the file in errors.
///
/// # Errors
/// [`CoreError::ParamUnknownToFirmware`] for a name the firmware has under neither spelling (SITL
/// would ignore it without a word), [`CoreError::ParamNotConvertible`] for a redefined one,
/// [`CoreError::ParamSyntax`] for a line that is not `NAME VALUE` with a finite number.
pub fn translate_defaults(text: &str, what: &str, knows: &dyn Fn(&str) -> bool) -> Result<String, CoreError> {
    let mut out = String::with_capacity(text.len());
    for (index, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            out.push_str(raw);
            out.push('\n');
            continue;
        }
        let fields: Vec<&str> =
            line.split(|c: char| c == ',' || c.is_whitespace()).filter(|f| !f.is_empty()).collect();
        let syntax = |problem: String| CoreError::ParamSyntax {
            line: index + 1,
            problem: format!("{what}: {problem}"),
        };
        let [name, value] = fields[..] else {
            return Err(syntax(format!("expected `NAME VALUE`, got {line:?}")));
        };
        let value: f64 = value
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| syntax(format!("value {value:?} of {name} is not a finite number")))?;
        let (name, value) = if knows(name) {
            (name, value)
        } else {
            let other = rename_of(name).map(|r| r.other(name));
            match other.filter(|o| knows(o)) {
                Some(o) => (o, convert(name, o, value)?),
                None => {
                    return Err(CoreError::ParamUnknownToFirmware {
                        what: what.to_string(),
                        line: index + 1,
                        name: name.to_string(),
                        other: other.map(str::to_string),
                    })
                }
            }
        };
        out.push_str(&format!("{name} {value}\n"));
    }
    Ok(out)
}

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

    /// The value of a parameter, by its 4.5 name or its newer name, in the units of the name asked
    /// for ([`RENAMES`]). The name asked for wins when both are present; a redefined parameter
    /// ([`Conversion::Redefined`]) is found only under the name asked for.
    pub fn get(&self, name: &str) -> Option<f64> {
        if let Some(v) = self.values.get(name) {
            return Some(*v);
        }
        let other = rename_of(name)?.other(name);
        let value = self.values.get(other)?;
        convert(other, name, *value).ok()
    }

    /// Like [`Params::get`], but a missing parameter is an error naming it and its other name.
    ///
    /// # Errors
    /// [`CoreError::ParamMissing`].
    pub fn require(&self, name: &str) -> Result<f64, CoreError> {
        self.get(name).ok_or_else(|| CoreError::ParamMissing {
            name: name.to_string(),
            aliases: rename_of(name).map(|r| r.other(name).to_string()).into_iter().collect(),
        })
    }

    /// The parameter's name in this set: `name` itself, or its other spelling when only that is
    /// present.
    pub fn name_in_set<'a>(&self, name: &'a str) -> Option<&'a str> {
        if self.values.contains_key(name) {
            return Some(name);
        }
        let other = rename_of(name)?.other(name);
        self.values.contains_key(other).then_some(other)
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
    fn the_table_converts_units_both_ways_and_names_each_parameter_once() {
        // Units: PSC_VELXY_IMAX 1000 cm/s² is PSC_NE_VEL_IMAX 10 m/s², PSC_ACCZ_IMAX 800 is 0.8,
        // WPNAV_SPEED 1000 cm/s is WP_SPD 10 m/s, ANGLE_MAX 3000 cd is ATC_ANGLE_MAX 30°.
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * b.abs().max(1.0);
        for (old, new, v_old, v_new) in [
            ("PSC_VELXY_IMAX", "PSC_NE_VEL_IMAX", 1000.0, 10.0),
            ("PSC_ACCZ_IMAX", "PSC_D_ACC_IMAX", 800.0, 0.8),
            ("PSC_ACCZ_P", "PSC_D_ACC_P", 0.5, 0.05),
            ("WPNAV_SPEED", "WP_SPD", 1000.0, 10.0),
            ("ANGLE_MAX", "ATC_ANGLE_MAX", 3000.0, 30.0),
            ("PSC_POSXY_P", "PSC_NE_POS_P", 1.5, 1.5),
        ] {
            assert!(close(convert(old, new, v_old).unwrap(), v_new), "{old} → {new}");
            assert!(close(convert(new, old, v_new).unwrap(), v_old), "{new} → {old}");
        }
        let mut seen = std::collections::BTreeSet::new();
        for r in RENAMES {
            assert!(seen.insert(r.old) && seen.insert(r.new), "{} / {} twice", r.old, r.new);
            assert_ne!(r.old, r.new);
        }
        // Not two names of one parameter, and a redefined one: errors that say so.
        let e = convert("PSC_POSXY_P", "WP_SPD", 1.0).unwrap_err();
        assert!(e.to_string().contains("not two names"), "{e}");
        let e = convert("ARMING_CHECK", "ARMING_SKIPCHK", 1.0).unwrap_err();
        assert!(e.to_string().contains("skip"), "{e}");
        assert_eq!(Params::parse("1 1 ARMING_SKIPCHK 0 6").unwrap().get("ARMING_CHECK"), None);
    }

    #[test]
    fn every_old_name_is_the_drones_and_no_new_name_is() {
        // The 4.5 side of the table checked against the drone's own ArduCopter 4.5.7 file.
        let p = Params::fls_default();
        for r in RENAMES {
            assert!(p.iter().any(|(n, _)| n == r.old), "{} is not in fls_v5.3.params", r.old);
            assert!(!p.iter().any(|(n, _)| n == r.new), "{} is in fls_v5.3.params", r.new);
        }
    }

    #[test]
    fn each_firmware_gets_its_own_spelling() {
        let v = |t: &str| t.parse::<FirmwareVersion>().unwrap();
        assert_eq!(v("4.5.7"), FirmwareVersion::FLS_DRONE);
        assert_eq!(v("4.8.0-dev"), FirmwareVersion::new(4, 8, 0));
        assert_eq!(v("V4.6.2").to_string(), "4.6.2");
        for bad in ["4.8", "four.5.7", "", "4.5.7.1"] {
            let e = bad.parse::<FirmwareVersion>().unwrap_err();
            assert!(matches!(e, CoreError::FirmwareVersion { .. }) && e.is_bad_input(), "{bad}: {e}");
        }
        assert_eq!(name_for("PSC_POSXY_P", v("4.5.7")), "PSC_POSXY_P");
        assert_eq!(name_for("PSC_POSXY_P", v("4.8.0")), "PSC_NE_POS_P");
        assert_eq!(name_for("PSC_NE_POS_P", v("4.5.7")), "PSC_POSXY_P");
        // GPS1_TYPE came a release before the position controller's rename.
        assert_eq!(name_for("GPS_TYPE", v("4.6.0")), "GPS1_TYPE");
        assert_eq!(name_for("PSC_POSXY_P", v("4.6.3")), "PSC_POSXY_P");
        assert_eq!(name_for("VISO_TYPE", v("4.8.0")), "VISO_TYPE");
    }

    #[test]
    fn a_defaults_file_is_respelled_for_the_names_the_firmware_reports() {
        let text = "# comment\nPSC_POSXY_P 1.5\nPSC_VELXY_IMAX,1000\n\nVISO_TYPE 1\n";
        let new_names = ["PSC_NE_POS_P", "PSC_NE_VEL_IMAX", "VISO_TYPE"];
        let out = translate_defaults(text, "t.parm", &|n| new_names.contains(&n)).unwrap();
        assert_eq!(out, "# comment\nPSC_NE_POS_P 1.5\nPSC_NE_VEL_IMAX 10\n\nVISO_TYPE 1\n");
        // Written for the old names and given to the old firmware: the same lines.
        let old_names = ["PSC_POSXY_P", "PSC_VELXY_IMAX", "VISO_TYPE"];
        let same = translate_defaults(text, "t.parm", &|n| old_names.contains(&n)).unwrap();
        assert_eq!(same, "# comment\nPSC_POSXY_P 1.5\nPSC_VELXY_IMAX 1000\n\nVISO_TYPE 1\n");
        // A name the firmware has under neither spelling: an error naming both, not a dropped line.
        let e = translate_defaults(text, "t.parm", &|n| n == "VISO_TYPE").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("t.parm line 2") && msg.contains("PSC_POSXY_P") && msg.contains("PSC_NE_POS_P"),
            "{msg}"
        );
        let e = translate_defaults("NOT_A_PARAM 1\n", "t.parm", &|_| false).unwrap_err();
        assert!(e.to_string().contains("no parameter NOT_A_PARAM"), "{e}");
        for bad in ["PSC_POSXY_P\n", "PSC_POSXY_P x\n", "PSC_POSXY_P inf\n", "A 1 2\n"] {
            let e = translate_defaults(bad, "t.parm", &|_| true).unwrap_err();
            assert!(matches!(e, CoreError::ParamSyntax { line: 1, .. }), "{bad:?}: {e}");
        }
        let e = translate_defaults("ARMING_CHECK 0\n", "t.parm", &|n| n == "ARMING_SKIPCHK").unwrap_err();
        assert!(matches!(e, CoreError::ParamNotConvertible { .. }), "{e}");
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
        let p = Params::parse("1 1 PSC_NE_VEL_IMAX 10 9\n").unwrap();
        assert_eq!(p.name_in_set("PSC_VELXY_IMAX"), Some("PSC_NE_VEL_IMAX"));
        assert!((p.get("PSC_VELXY_IMAX").unwrap() - 1000.0).abs() < 1e-9);
        assert_eq!(p.name_in_set("PSC_POSXY_P"), None);
    }
}
