//! Reading a `.skyc` show back: `show.json` with its `$ref`s resolved, checked against the
//! structure of the specification.

use std::io::{Read, Seek};

use base64::Engine as _;
use serde_json::Value;

use super::{decode_light_program, Show, ShowCamera, ShowDrone, ShowLimits};
use crate::RenderError;

/// Reads a `.skyc` show: `show.json` with `$ref`s to other members resolved, checked against the
/// structure of the specification (version 1, at least one drone, each with a version-1
/// trajectory whose points are `[t, [x, y, z], [...]]`, an optional version-1 light program).
pub fn read_skyc<R: Read + Seek>(reader: R, what: &str) -> Result<Show, RenderError> {
    let ferr = |problem: String| RenderError::Format { what: what.into(), problem };
    let mut zip = zip::ZipArchive::new(reader).map_err(|e| ferr(format!("not a ZIP archive: {e}")))?;
    // What the members unpack to, counted over every read: a `$ref` is resolved by reading its
    // member again, so a member that refers to itself many times, nested, would otherwise be read
    // (and held) exponentially often from a few bytes of archive.
    let limit = fls_core::files::MAX_INPUT_BYTES;
    let (mut unpacked, mut reads) = (0u64, 0usize);
    let mut member = |name: &str| -> Result<Value, RenderError> {
        let name = name.trim_start_matches("./");
        reads += 1;
        if reads > MAX_MEMBER_READS {
            return Err(ferr(format!(
                "{name}: more than {MAX_MEMBER_READS} members and $refs to read (refs that multiply?)"
            )));
        }
        let mut file = zip.by_name(name).map_err(|_| ferr(format!("has no member {name:?}")))?;
        // A member may not unpack past the input limit (a ZIP bomb), nor all of them together.
        let left = limit.saturating_sub(unpacked);
        if file.size() > left {
            return Err(ferr(format!(
                "{name}: unpacks to {} bytes, past the {limit}-byte input limit of all members together",
                file.size()
            )));
        }
        let mut text = String::new();
        file.by_ref().take(left + 1).read_to_string(&mut text).map_err(|e| ferr(format!("{name}: {e}")))?;
        unpacked += text.len() as u64;
        if unpacked > limit {
            return Err(ferr(format!("{name}: members unpack past the {limit}-byte input limit")));
        }
        serde_json::from_str(&text).map_err(|e| ferr(format!("{name}: {e}")))
    };
    let mut root = member("show.json")?;
    resolve_refs(&mut root, &mut member, 0)?;
    let field = |path: &str| field_error(what, path);
    if root.get("version").and_then(Value::as_u64) != Some(1) {
        return Err(field(&format!(
            "version must be 1, got {}",
            root.get("version").unwrap_or(&Value::Null)
        )));
    }
    let drones_json = root
        .pointer("/swarm/drones")
        .and_then(Value::as_array)
        .ok_or_else(|| field("swarm.drones is missing"))?;
    if drones_json.is_empty() {
        return Err(field("swarm.drones is empty: a show needs a drone"));
    }
    let drones =
        drones_json.iter().enumerate().map(|(i, d)| read_drone(i, d, what)).collect::<Result<Vec<_>, _>>()?;
    let environment =
        root.pointer("/environment/type").and_then(Value::as_str).unwrap_or("outdoor").to_string();
    if environment != "indoor" && environment != "outdoor" {
        return Err(field(&format!("environment.type must be indoor or outdoor, got {environment:?}")));
    }
    let cues = root
        .pointer("/settings/cues/items")
        .and_then(Value::as_array)
        .map(|items| {
            items
                .iter()
                .filter_map(|c| Some((c.get("time")?.as_f64()?, c.get("name")?.as_str()?.to_string())))
                .collect()
        })
        .unwrap_or_default();
    let validation = root.pointer("/settings/validation").map(read_validation);
    let cameras = read_cameras(&root, what)?;
    let sources = root
        .pointer("/meta/sources")
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(|s| s.as_str().map(String::from)).collect())
        .unwrap_or_default();
    let title = root.pointer("/meta/title").and_then(Value::as_str).map(String::from);
    Ok(Show { title, environment, cues, validation, sources, drones, cameras })
}

/// The most members a show's reading opens, `show.json` and each `$ref` counted: a show has one
/// trajectory and one light program a drone, so this allows some 8 000 drones whose trajectories
/// and light programs are members of their own.
pub const MAX_MEMBER_READS: usize = 16_384;

/// A malformed field of `show.json` in the archive `what`.
fn field_error(what: &str, path: &str) -> RenderError {
    RenderError::Format { what: what.into(), problem: format!("show.json: {path}") }
}

/// `[x, y, z]` of finite numbers at `path`.
fn num3(v: &Value, path: &str, what: &str) -> Result<[f64; 3], RenderError> {
    let a = v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| field_error(what, &format!("{path} must be [x, y, z]")))?;
    let mut out = [0.0; 3];
    for (k, x) in a.iter().enumerate() {
        out[k] = x
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| field_error(what, &format!("{path}[{k}] must be a finite number")))?;
    }
    Ok(out)
}

/// `swarm.drones[i]`: its trajectory (straight segments only), light program, home and landing spot.
fn read_drone(i: usize, d: &Value, what: &str) -> Result<ShowDrone, RenderError> {
    let field = |path: &str| field_error(what, path);
    let s = d.get("settings").ok_or_else(|| field(&format!("swarm.drones[{i}].settings is missing")))?;
    let tr = s
        .get("trajectory")
        .ok_or_else(|| field(&format!("swarm.drones[{i}].settings.trajectory is missing")))?;
    let points = read_points(tr, &format!("swarm.drones[{i}].settings.trajectory"), what)?;
    let lights = match s.get("lights") {
        None => Vec::new(),
        Some(l) => {
            let lpath = format!("swarm.drones[{i}].settings.lights");
            if l.get("version").and_then(Value::as_u64) != Some(1) {
                return Err(field(&format!("{lpath}.version must be 1")));
            }
            let data = l
                .get("data")
                .and_then(Value::as_str)
                .ok_or_else(|| field(&format!("{lpath}.data must be a base64 string")))?;
            let bytes = super::BASE64.decode(data).map_err(|e| field(&format!("{lpath}.data: {e}")))?;
            decode_light_program(&bytes, what)?
        }
    };
    let home = match s.get("home") {
        Some(h) => num3(h, &format!("swarm.drones[{i}].settings.home"), what)?,
        None => points[0].1,
    };
    let land_at = match s.get("landAt") {
        Some(h) => num3(h, &format!("swarm.drones[{i}].settings.landAt"), what)?,
        None => points[points.len() - 1].1,
    };
    let name = s.get("name").and_then(Value::as_str).unwrap_or("").to_string();
    Ok(ShowDrone { name, home, land_at, points, lights })
}

/// A trajectory's points `[t, [x, y, z], []]` (non-empty; no Bézier control points).
fn read_points(tr: &Value, tpath: &str, what: &str) -> Result<Vec<(f64, [f64; 3])>, RenderError> {
    let field = |path: &str| field_error(what, path);
    if tr.get("version").and_then(Value::as_u64) != Some(1) {
        return Err(field(&format!("{tpath}.version must be 1")));
    }
    let pts = tr
        .get("points")
        .and_then(Value::as_array)
        .filter(|p| !p.is_empty())
        .ok_or_else(|| field(&format!("{tpath}.points must be a non-empty list")))?;
    let mut points = Vec::with_capacity(pts.len());
    for (k, p) in pts.iter().enumerate() {
        let a = p
            .as_array()
            .filter(|a| a.len() >= 2)
            .ok_or_else(|| field(&format!("{tpath}.points[{k}] must be [t, [x, y, z], [...]]")))?;
        let t = a[0]
            .as_f64()
            .filter(|t| t.is_finite())
            .ok_or_else(|| field(&format!("{tpath}.points[{k}][0] must be a time")))?;
        let pos = num3(&a[1], &format!("{tpath}.points[{k}][1]"), what)?;
        if let Some(controls) = a.get(2) {
            let c = controls
                .as_array()
                .ok_or_else(|| field(&format!("{tpath}.points[{k}][2] must be a list")))?;
            if k == 0 && !c.is_empty() {
                return Err(field(&format!("{tpath}.points[0] (the start) must have no control points")));
            }
            if !c.is_empty() {
                return Err(field(&format!(
                    "{tpath}.points[{k}] has Bézier control points; this reader takes straight segments only"
                )));
            }
        }
        points.push((t, pos));
    }
    Ok(points)
}

/// `settings.validation`: the show's limits (missing ones take ours).
fn read_validation(v: &Value) -> ShowLimits {
    let d = ShowLimits::default();
    let get = |k: &str, default: f64| v.get(k).and_then(Value::as_f64).unwrap_or(default);
    ShowLimits {
        max_altitude_m: get("maxAltitude", d.max_altitude_m),
        max_speed_xy_mps: get("maxVelocityXY", d.max_speed_xy_mps),
        max_speed_z_mps: get("maxVelocityZ", d.max_speed_z_mps),
        max_accel_mps2: get("maxAccelerationXY", d.max_accel_mps2)
            .min(get("maxAccelerationZ", f64::INFINITY)),
        min_flight_altitude_m: get("minNavAltitude", d.min_flight_altitude_m),
        ..d
    }
}

/// `environment.cameras`: name, position, orientation (w, x, y, z) and whether it is the default.
fn read_cameras(root: &Value, what: &str) -> Result<Vec<ShowCamera>, RenderError> {
    let field = |path: &str| field_error(what, path);
    let mut cameras = Vec::new();
    let Some(list) = root.pointer("/environment/cameras") else { return Ok(cameras) };
    let list = list.as_array().ok_or_else(|| field("environment.cameras must be a list"))?;
    for (i, c) in list.iter().enumerate() {
        let path = format!("environment.cameras[{i}]");
        let numbers = |key: &str, n: usize, default: &[f64]| -> Result<Vec<f64>, RenderError> {
            let Some(v) = c.get(key) else { return Ok(default.to_vec()) };
            let a = v
                .as_array()
                .filter(|a| a.len() == n)
                .ok_or_else(|| field(&format!("{path}.{key} must be {n} numbers")))?;
            a.iter()
                .map(|x| {
                    x.as_f64()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| field(&format!("{path}.{key} must be {n} finite numbers")))
                })
                .collect()
        };
        let p = numbers("position", 3, &[0.0, 0.0, 0.0])?;
        let q = numbers("orientation", 4, &[1.0, 0.0, 0.0, 0.0])?;
        cameras.push(ShowCamera {
            name: c.get("name").and_then(Value::as_str).unwrap_or("").to_string(),
            position: [p[0], p[1], p[2]],
            orientation: [q[0], q[1], q[2], q[3]],
            default: c.get("default").and_then(Value::as_bool).unwrap_or(false),
        });
    }
    Ok(cameras)
}

/// Replaces `{"$ref": "./member.json#"}` objects by the member's JSON (as Skybrush's loader does
/// inside the archive), up to a small depth.
fn resolve_refs(
    value: &mut Value,
    member: &mut dyn FnMut(&str) -> Result<Value, RenderError>,
    depth: usize,
) -> Result<(), RenderError> {
    if depth > 8 {
        return Ok(());
    }
    if let Some(target) = value.get("$ref").and_then(Value::as_str).map(String::from) {
        let name = target.split('#').next().unwrap_or("").to_string();
        let mut resolved = member(&name)?;
        resolve_refs(&mut resolved, member, depth + 1)?;
        *value = resolved;
        return Ok(());
    }
    match value {
        Value::Object(map) => {
            for v in map.values_mut() {
                resolve_refs(v, member, depth)?;
            }
        }
        Value::Array(items) => {
            for v in items {
                resolve_refs(v, member, depth)?;
            }
        }
        _ => {}
    }
    Ok(())
}
