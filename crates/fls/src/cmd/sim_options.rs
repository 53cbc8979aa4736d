//! Options shared by several subcommands: the simulator's (`fls illuminate`, `fls sim serve`), the
//! pre-flight feasibility check and the LED's colour and brightness per fragment (`fls illuminate`,
//! `fls fly`).

use std::path::{Path, PathBuf};

use anyhow::Result;
use fls_core::params::{MotionLimits, Params};
use fls_core::Trajectory;
use fls_offboard::led::{FragmentStyle, LedPlan, ResolvedLedPlan};
use serde_json::Value;

use crate::exit::bad_input;

/// Parses `--localization-blackout START_S:DURATION_S` (simulation seconds).
pub fn parse_blackout(text: &str) -> Result<(f64, f64)> {
    let bad =
        || bad_input(format!("--localization-blackout {text:?}: expected START_S:DURATION_S, e.g. 25:2"));
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let start: f64 = a.trim().parse().map_err(|_| bad())?;
    let duration: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(start.is_finite() && start >= 0.0) {
        return Err(bad_input(format!("--localization-blackout: START_S must be ≥ 0, got {start}")));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(bad_input(format!("--localization-blackout: DURATION_S must be > 0, got {duration}")));
    }
    Ok((start, duration))
}

/// The autopilot parameters of `--params FILE`, or the built-in FLS v5.3 file.
pub fn load_params(path: Option<&Path>) -> Result<Params> {
    match path {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| bad_input(format!("--params {}: cannot read the file: {e}", path.display())))?;
            Params::parse(&text).map_err(|e| bad_input(format!("--params {}: {e}", path.display())))
        }
        None => Ok(Params::fls_default()),
    }
}

/// Where a trajectory may fly: the letter's bottom at the takeoff altitude, and the lab's limits.
#[derive(Debug, Clone, Copy)]
pub struct FlightVolume {
    /// Takeoff altitude, m; also the letter's bottom.
    pub takeoff_altitude_m: f64,
    /// Highest allowed altitude of any setpoint, m.
    pub max_altitude_m: f64,
    /// Largest allowed sideways distance of any setpoint from the takeoff point, m.
    pub max_lateral_m: f64,
}

/// The window over which the acceleration a trajectory asks for is judged, s. ArduCopter's
/// position controller shapes each target with its jerk and acceleration limits, so a corner of a
/// constant-speed letter (a velocity step between two setpoints) is flown as a short curve; what it
/// cannot follow is a velocity change larger than its acceleration limit allows over a few tenths of
/// a second.
const ACCEL_WINDOW_S: f64 = 0.5;

/// Refuses, before any flight or connection, a trajectory the vehicle cannot fly or that leaves the volume.
pub fn check_feasible(
    name: &str,
    t: &Trajectory,
    limits: &MotionLimits,
    volume: &FlightVolume,
) -> Result<()> {
    let tau = t.tau_s();
    if tau >= limits.guided_timeout_s {
        return Err(bad_input(format!(
            "{name}: fps {} puts setpoints {tau:.2} s apart, beyond GUID_TIMEOUT {} s",
            t.fps, limits.guided_timeout_s
        )));
    }
    let pts = t.all_points();
    for p in &pts {
        let alt = volume.takeoff_altitude_m + p.z;
        if alt > volume.max_altitude_m {
            return Err(bad_input(format!("{name}: a setpoint reaches {alt:.2} m altitude, above the flight volume's --max-altitude {} m", volume.max_altitude_m)));
        }
        if alt < 0.3 {
            return Err(bad_input(format!("{name}: a setpoint comes within {alt:.2} m of the floor (at least 0.3 m); raise --takeoff-altitude")));
        }
        let lateral = p.x.abs().max(p.y.abs());
        if lateral > volume.max_lateral_m {
            return Err(bad_input(format!("{name}: a setpoint is {lateral:.2} m sideways, beyond the flight volume's --max-lateral {} m", volume.max_lateral_m)));
        }
    }
    for w in pts.windows(2) {
        let d = w[1] - w[0];
        let horizontal = (d.x * d.x + d.y * d.y).sqrt() / tau;
        let vertical = d.z / tau;
        if horizontal > limits.max_horizontal_speed_mps {
            return Err(bad_input(format!("{name}: a setpoint moves sideways at {horizontal:.2} m/s, faster than the vehicle flies ({:.2} m/s, WPNAV_SPEED and drag at ANGLE_MAX); lower --speed", limits.max_horizontal_speed_mps)));
        }
        if vertical > limits.max_climb_mps || -vertical > limits.max_descent_mps {
            return Err(bad_input(format!("{name}: a setpoint moves vertically at {:.2} m/s, beyond climb {:.2} / descent {:.2} m/s (WPNAV_SPEED_UP/DN); lower --speed", vertical.abs(), limits.max_climb_mps, limits.max_descent_mps)));
        }
    }
    let n = ((ACCEL_WINDOW_S / tau).round() as usize).max(1);
    let max_accel = limits.max_horizontal_accel_mps2.max(limits.max_vertical_accel_mps2);
    for (i, w) in pts.windows(n + 2).enumerate() {
        let v0 = (w[1] - w[0]) / tau;
        let v1 = (w[n + 1] - w[n]) / tau;
        let a = (v1 - v0).norm() / (n as f64 * tau);
        if a > max_accel {
            return Err(bad_input(format!("{name}: around setpoint {i} the velocity changes at {a:.2} m/s² over {ACCEL_WINDOW_S} s, beyond the vehicle's {max_accel:.2} m/s² (WPNAV_ACCEL, ANGLE_MAX)")));
        }
    }
    Ok(())
}

/// The light's colour and brightness, per fragment: `--led-color` and `--led-brightness` give the
/// default style of every lit fragment, `--led-plan FILE` a default and per-fragment overrides.
#[derive(clap::Args, Debug, Clone)]
pub struct LedOptions {
    /// LED colour during lit fragments, R,G,B (0–255 each) or #RRGGBB: the default style of every
    /// lit fragment [default: 255,255,255, white as in the paper].
    #[arg(long, alias = "color", value_name = "R,G,B|#RRGGBB")]
    led_color: Option<String>,
    /// LED brightness during lit fragments, 0–1 (the strip shows the colour scaled by it)
    /// [default: 1].
    #[arg(long, value_name = "B", allow_negative_numbers = true)]
    led_brightness: Option<f32>,
    /// Colour and brightness per lit fragment, a JSON file, e.g.
    /// {"default": {"rgb": [255,255,255], "brightness": 1.0}, "fragments": [{"lit": 0, "rgb":
    /// [255,0,0]}, {"lit": 2, "brightness": 0.4}]}. Each entry of `fragments` names one fragment,
    /// either `lit`: k (the k-th lit fragment, from 0, counting lit fragments only) or `fragment`:
    /// i (the index in the trajectory's segments, from 0; it must be LIT), and sets `rgb`,
    /// `brightness` or both; the rest comes from `default`, whose fields default to --led-color
    /// and --led-brightness (give each in one place only). DARK and RETURN fragments stay dark.
    /// Details: docs/notes/mission.md.
    #[arg(long, value_name = "FILE")]
    led_plan: Option<PathBuf>,
}

impl LedOptions {
    /// Only a plan file (`fls export long-exposure --led-plan`), no default flags.
    pub fn from_plan_file(path: PathBuf) -> Self {
        LedOptions { led_color: None, led_brightness: None, led_plan: Some(path) }
    }

    /// The plan these options describe, checked as far as it can be without a trajectory.
    pub fn plan(&self) -> Result<LedPlan> {
        let mut plan = match &self.led_plan {
            Some(path) => {
                let name = format!("--led-plan {}", path.display());
                let text = std::fs::read_to_string(path)
                    .map_err(|e| bad_input(format!("{name}: cannot read the file: {e}")))?;
                let (plan, given) = parse_led_plan(&text).map_err(|e| bad_input(format!("{name}: {e}")))?;
                if given.rgb && self.led_color.is_some() {
                    return Err(bad_input(format!(
                        "{name}: default.rgb and --led-color both set the default colour; give it in one place"
                    )));
                }
                if given.brightness && self.led_brightness.is_some() {
                    return Err(bad_input(format!("{name}: default.brightness and --led-brightness both set the default brightness; give it in one place")));
                }
                plan
            }
            None => LedPlan::default(),
        };
        if let Some(text) = &self.led_color {
            plan.default.rgb = parse_rgb(text)?;
        }
        if let Some(b) = self.led_brightness {
            if !(b.is_finite() && (0.0..=1.0).contains(&b)) {
                return Err(bad_input(format!("--led-brightness {b}: must be between 0 and 1")));
            }
            plan.default.brightness = b;
        }
        plan.validate().map_err(|e| bad_input(format!("{}: {e}", self.plan_name())))?;
        Ok(plan)
    }

    /// `plan` applied to the trajectory called `name` (a letter or a file), before any flight: an
    /// override naming a fragment the trajectory does not have, or one that is not lit, is bad input.
    pub fn resolve(&self, plan: &LedPlan, name: &str, trajectory: &Trajectory) -> Result<ResolvedLedPlan> {
        plan.resolve(trajectory).map_err(|e| bad_input(format!("{}: {name}: {e}", self.plan_name())))
    }

    fn plan_name(&self) -> String {
        match &self.led_plan {
            Some(path) => format!("--led-plan {}", path.display()),
            None => "--led-color/--led-brightness".to_string(),
        }
    }
}

/// Parses `--led-color R,G,B`.
fn parse_rgb(text: &str) -> Result<[u8; 3]> {
    crate::cmd::parse_colour(text).map_err(|e| bad_input(format!("--led-color: {e}")))
}

/// Which fields of the plan's `default` the file gave.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct DefaultGiven {
    rgb: bool,
    brightness: bool,
}

/// The `format` an LED plan file may declare.
const LED_PLAN_FORMAT: &str = "fls-led-plan";

/// Reads an LED plan file's JSON. Unknown fields are refused; every error names the JSON path and
/// the value (`fragments[1].rgb = [300,0,0]: …`), or the line and column of malformed JSON. Ranges
/// (brightness in 0–1) are [`LedPlan::validate`]'s; fragments exist or not per trajectory.
fn parse_led_plan(text: &str) -> Result<(LedPlan, DefaultGiven), String> {
    let root: Value = serde_json::from_str(text).map_err(|e| format!("not valid JSON: {e}"))?; // serde_json's message ends "at line L column C"
    let bad = |path: &str, v: &Value, what: &str| format!("{path} = {}: {what}", short(v));
    let top = root
        .as_object()
        .ok_or_else(|| bad("(top level)", &root, "expected an object with `default` and/or `fragments`"))?;
    let mut plan = LedPlan::default();
    let mut given = DefaultGiven::default();
    for (key, v) in top {
        match key.as_str() {
            "format" if v.as_str() == Some(LED_PLAN_FORMAT) => {}
            "format" => {
                return Err(bad("format", v, &format!("expected \"{LED_PLAN_FORMAT}\" (or leave it out)")))
            }
            "version" if v.as_u64() == Some(1) => {}
            "version" => return Err(bad("version", v, "this build reads version 1")),
            "default" => {
                let obj = v
                    .as_object()
                    .ok_or_else(|| bad("default", v, "expected an object with `rgb` and/or `brightness`"))?;
                for (k, fv) in obj {
                    let path = format!("default.{k}");
                    match k.as_str() {
                        "rgb" => {
                            plan.default.rgb = rgb_of(&path, fv)?;
                            given.rgb = true;
                        }
                        "brightness" => {
                            plan.default.brightness = number_of(&path, fv)?;
                            given.brightness = true;
                        }
                        _ => return Err(format!("{path}: unknown field (expected rgb or brightness)")),
                    }
                }
            }
            "fragments" => {
                let list =
                    v.as_array().ok_or_else(|| bad("fragments", v, "expected a list of fragment styles"))?;
                for (i, item) in list.iter().enumerate() {
                    plan.fragments.push(fragment_of(&format!("fragments[{i}]"), item)?);
                }
            }
            _ => {
                return Err(format!("{key}: unknown field (expected default, fragments, format or version)"))
            }
        }
    }
    Ok((plan, given))
}

fn fragment_of(path: &str, v: &Value) -> Result<FragmentStyle, String> {
    let obj = v.as_object().ok_or_else(|| {
        format!("{path} = {}: expected an object such as {{\"lit\": 0, \"rgb\": [255, 0, 0]}}", short(v))
    })?;
    let mut out = FragmentStyle::default();
    for (k, fv) in obj {
        let p = format!("{path}.{k}");
        match k.as_str() {
            "lit" => out.lit = Some(index_of(&p, fv)?),
            "fragment" => out.fragment = Some(index_of(&p, fv)?),
            "rgb" => out.rgb = Some(rgb_of(&p, fv)?),
            "brightness" => out.brightness = Some(number_of(&p, fv)?),
            _ => return Err(format!("{p}: unknown field (expected lit, fragment, rgb or brightness)")),
        }
    }
    Ok(out)
}

fn rgb_of(path: &str, v: &Value) -> Result<[u8; 3], String> {
    let channels: Option<Vec<u8>> =
        v.as_array().and_then(|a| a.iter().map(|c| c.as_u64().and_then(|c| u8::try_from(c).ok())).collect());
    channels
        .and_then(|c| <[u8; 3]>::try_from(c).ok())
        .ok_or_else(|| format!("{path} = {}: expected [R, G, B] with each an integer 0–255", short(v)))
}

fn number_of(path: &str, v: &Value) -> Result<f32, String> {
    v.as_f64()
        .map(|b| b as f32)
        .ok_or_else(|| format!("{path} = {}: expected a number between 0 and 1", short(v)))
}

fn index_of(path: &str, v: &Value) -> Result<usize, String> {
    v.as_u64()
        .and_then(|i| usize::try_from(i).ok())
        .ok_or_else(|| format!("{path} = {}: expected a fragment number (an integer ≥ 0)", short(v)))
}

/// A JSON value as text, cut to a readable length.
fn short(v: &Value) -> String {
    let text = v.to_string();
    match text.char_indices().nth(60) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fls_offboard::led::LedStyle;

    #[test]
    fn blackout_forms() {
        assert_eq!(parse_blackout("25:2").unwrap(), (25.0, 2.0));
        for bad in ["25", "a:2", "-1:2", "3:0", "3:inf"] {
            assert_eq!(crate::exit::code_for(&parse_blackout(bad).unwrap_err()), 2, "{bad}");
        }
    }

    #[test]
    fn led_plan_files_parse_and_errors_name_path_and_value() {
        let (plan, given) = parse_led_plan(
            r#"{"default": {"rgb": [255,255,255], "brightness": 1.0}, "fragments": [{"lit": 0, "rgb": [255,0,0]}, {"fragment": 2, "brightness": 0.4}]}"#,
        )
        .unwrap();
        assert_eq!(given, DefaultGiven { rgb: true, brightness: true });
        assert_eq!(plan.fragments.len(), 2);
        assert_eq!(plan.fragments[0].lit, Some(0));
        assert_eq!(plan.fragments[0].rgb, Some([255, 0, 0]));
        assert_eq!(plan.fragments[1].fragment, Some(2));
        assert_eq!(plan.fragments[1].brightness, Some(0.4));
        let (_, given) =
            parse_led_plan(r#"{"format": "fls-led-plan", "version": 1, "fragments": []}"#).unwrap();
        assert_eq!(given, DefaultGiven::default());
        for (text, want) in [
            (r#"{"fragments": [{"lit": 0, "rgb": [300, 0, 0]}]}"#, "fragments[0].rgb = [300,0,0]"),
            (r#"{"fragments": [{"lit": 0, "rgb": [1, 2]}]}"#, "fragments[0].rgb = [1,2]"),
            (r#"{"fragments": [{"lit": 0}, {"lit": -1, "rgb": [1, 2, 3]}]}"#, "fragments[1].lit = -1"),
            (r#"{"fragments": [{"lit": 1.5, "rgb": [1, 2, 3]}]}"#, "fragments[0].lit = 1.5"),
            (r#"{"fragments": [{"lit": 0, "colour": [1, 2, 3]}]}"#, "fragments[0].colour: unknown field"),
            (r#"{"fragments": [{"lit": 0, "brightness": "full"}]}"#, "fragments[0].brightness = \"full\""),
            (r#"{"default": {"rgb": [1, 2, 3], "shine": 1}}"#, "default.shine: unknown field"),
            (r#"{"default": [1, 2, 3]}"#, "default = [1,2,3]"),
            (r#"{"fragment": []}"#, "fragment: unknown field"),
            (r#"{"fragments": {"lit": 0}}"#, "fragments = {\"lit\":0}"),
            (r#"{"fragments": [7]}"#, "fragments[0] = 7"),
            (r#"{"version": 2}"#, "version = 2"),
            (r#"[1]"#, "(top level) = [1]"),
            ("{\n  \"fragments\": [\n", "not valid JSON: EOF while parsing a list at line 3"),
        ] {
            let e = parse_led_plan(text).unwrap_err();
            assert!(e.starts_with(want), "{text}: {e}");
        }
    }

    #[test]
    fn led_options_combine_flags_and_file_and_refuse_ranges() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let file = dir.join("plan.json");
        let opts = |color: Option<&str>, b: Option<f32>, plan: Option<&str>| {
            if let Some(text) = plan {
                std::fs::write(&file, text).unwrap();
            }
            LedOptions {
                led_color: color.map(String::from),
                led_brightness: b,
                led_plan: plan.map(|_| file.clone()),
            }
        };
        let p = opts(None, None, None).plan().unwrap();
        assert_eq!(p, LedPlan::default());
        let p = opts(Some("255,160,40"), Some(0.5), None).plan().unwrap();
        assert_eq!(p.default, LedStyle { rgb: [255, 160, 40], brightness: 0.5 });
        let p = opts(
            Some("0,0,255"),
            None,
            Some(r#"{"default": {"brightness": 0.3}, "fragments": [{"lit": 1, "rgb": [255, 0, 0]}]}"#),
        )
        .plan()
        .unwrap();
        assert_eq!(p.default, LedStyle { rgb: [0, 0, 255], brightness: 0.3 });
        let code = |o: LedOptions| {
            let e = o.plan().unwrap_err();
            (crate::exit::code_for(&e), format!("{e:#}"))
        };
        let (c, e) = code(opts(Some("0,0,255"), None, Some(r#"{"default": {"rgb": [1, 2, 3]}}"#)));
        assert!(c == 2 && e.contains("--led-color") && e.contains("default.rgb"), "{e}");
        let (c, e) = code(opts(None, Some(0.5), Some(r#"{"default": {"brightness": 1}}"#)));
        assert!(c == 2 && e.contains("--led-brightness") && e.contains("default.brightness"), "{e}");
        let (c, e) = code(opts(None, None, Some(r#"{"fragments": [{"lit": 0, "brightness": 1.5}]}"#)));
        assert!(c == 2 && e.contains("fragments[0].brightness = 1.5") && e.contains("--led-plan"), "{e}");
        let (c, e) = code(opts(None, Some(-0.5), None));
        assert!(c == 2 && e.contains("--led-brightness -0.5"), "{e}");
        let (c, e) = code(opts(Some("255,0"), None, None));
        assert!(c == 2 && e.contains("--led-color"), "{e}");
        let (c, e) = code(LedOptions {
            led_color: None,
            led_brightness: None,
            led_plan: Some(dir.join("missing.json")),
        });
        assert!(c == 2 && e.contains("cannot read"), "{e}");
    }
}
