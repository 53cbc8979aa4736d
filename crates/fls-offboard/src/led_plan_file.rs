//! The LED plan file (`"format": "fls-led-plan"`, version 1; docs/notes/mission.md): a
//! [`LedPlan`] as JSON, read with every error naming its JSON path and value. Unknown fields are
//! refused. Ranges (brightness in 0–1) are [`LedPlan::validate`]'s; whether a fragment exists is
//! decided per trajectory ([`LedPlan::resolve`]).

use serde_json::Value;

use crate::led::{FragmentStyle, LedPlan};

/// Which fields of the plan's `default` the file gave (so a caller can refuse the same setting
/// given twice, in the file and on the command line).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct DefaultGiven {
    /// `default.rgb` was in the file.
    pub rgb: bool,
    /// `default.brightness` was in the file.
    pub brightness: bool,
}

/// An LED plan file that cannot be read: the message names the JSON path and the value
/// (`fragments[1].rgb = [300,0,0]: …`), or the line and column of malformed JSON.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct LedPlanFileError(pub String);

/// The `format` an LED plan file may declare.
pub const LED_PLAN_FORMAT: &str = "fls-led-plan";

/// Reads an LED plan file's JSON. Unknown fields are refused; every error names the JSON path and
/// the value (`fragments[1].rgb = [300,0,0]: …`), or the line and column of malformed JSON. Ranges
/// (brightness in 0–1) are [`LedPlan::validate`]'s; fragments exist or not per trajectory.
///
/// # Errors
/// [`LedPlanFileError`].
pub fn parse_led_plan(text: &str) -> Result<(LedPlan, DefaultGiven), LedPlanFileError> {
    parse(text).map_err(LedPlanFileError)
}

/// The LED plan a flight flies: the plan file's text (when one is given) and the default style's
/// flags (`--led-color`, `--led-brightness`) together. `source` names where the plan came from in
/// messages (`--led-plan FILE`, or `--led-color/--led-brightness`). A default given in both places
/// is refused (say it once), as is a brightness outside 0–1 and anything [`LedPlan::validate`]
/// refuses.
///
/// # Errors
/// [`LedPlanFileError`], naming the file or flag, the field and the value.
pub fn combine(
    file: Option<&str>,
    source: &str,
    rgb: Option<[u8; 3]>,
    brightness: Option<f32>,
) -> Result<LedPlan, LedPlanFileError> {
    let fail = |m: String| LedPlanFileError(m);
    let mut plan = match file {
        Some(text) => {
            let (plan, given) = parse_led_plan(text).map_err(|e| fail(format!("{source}: {e}")))?;
            if given.rgb && rgb.is_some() {
                return Err(fail(format!(
                    "{source}: default.rgb and --led-color both set the default colour; give it in one place"
                )));
            }
            if given.brightness && brightness.is_some() {
                return Err(fail(format!(
                    "{source}: default.brightness and --led-brightness both set the default brightness; give it in one place"
                )));
            }
            plan
        }
        None => LedPlan::default(),
    };
    if let Some(rgb) = rgb {
        plan.default.rgb = rgb;
    }
    if let Some(b) = brightness {
        if !(b.is_finite() && (0.0..=1.0).contains(&b)) {
            return Err(fail(format!("--led-brightness {b}: must be between 0 and 1")));
        }
        plan.default.brightness = b;
    }
    plan.validate().map_err(|e| fail(format!("{source}: {e}")))?;
    Ok(plan)
}

fn parse(text: &str) -> Result<(LedPlan, DefaultGiven), String> {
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
            let e = parse_led_plan(text).unwrap_err().to_string();
            assert!(e.starts_with(want), "{text}: {e}");
        }
    }

    #[test]
    fn flags_and_a_file_combine_and_a_default_given_twice_or_out_of_range_is_refused() {
        use crate::led::LedStyle;
        let flags = "--led-color/--led-brightness";
        assert_eq!(combine(None, flags, None, None).unwrap(), LedPlan::default());
        let p = combine(None, flags, Some([255, 160, 40]), Some(0.5)).unwrap();
        assert_eq!(p.default, LedStyle { rgb: [255, 160, 40], brightness: 0.5 });
        let file = r#"{"default": {"brightness": 0.3}, "fragments": [{"lit": 1, "rgb": [255, 0, 0]}]}"#;
        let p = combine(Some(file), "--led-plan p.json", Some([0, 0, 255]), None).unwrap();
        assert_eq!(p.default, LedStyle { rgb: [0, 0, 255], brightness: 0.3 });
        let e =
            combine(Some(r#"{"default": {"rgb": [1, 2, 3]}}"#), "--led-plan p.json", Some([0, 0, 255]), None)
                .unwrap_err()
                .0;
        assert!(e.contains("--led-color") && e.contains("default.rgb"), "{e}");
        let e = combine(Some(r#"{"default": {"brightness": 1}}"#), "--led-plan p.json", None, Some(0.5))
            .unwrap_err()
            .0;
        assert!(e.contains("--led-brightness") && e.contains("default.brightness"), "{e}");
        let e = combine(
            Some(r#"{"fragments": [{"lit": 0, "brightness": 1.5}]}"#),
            "--led-plan p.json",
            None,
            None,
        )
        .unwrap_err()
        .0;
        assert!(e.contains("fragments[0].brightness = 1.5") && e.starts_with("--led-plan p.json"), "{e}");
        let e = combine(None, flags, None, Some(-0.5)).unwrap_err().0;
        assert!(e.contains("--led-brightness -0.5"), "{e}");
    }
}
