//! A marker field: several LED markers on the floor, each with its own layout, in one map frame
//! (issue 30; DESIGN §2, "Marker map"). The map frame is the marker frame generalised: origin and
//! axes of the map, z into the floor, every LED at z = 0, the camera above at z < 0.
//!
//! - [`MarkerMap`]: the `fls-marker-map` file (`{"format": "fls-marker-map", "version": 1,
//!   "markers": [{"id", "points_m"}, …]}`), parsed and checked: the markers must be told apart by
//!   their geometry alone ([`MarkerMap::check_distinct`]).
//! - [`locate`]: which blobs are which marker's LEDs in a frame, and one pose from all of them.
//!
//! Markers are told apart by shape, not by position: seen from above by a level camera the floor's
//! image is a similarity of the floor (a turn, a scale set by the height, a shift), so a group of
//! blobs is marker `m` when a similarity maps `m`'s LEDs onto it with a small residual. Two markers
//! whose layouts differ only by a similarity (or a marker equal to a relabelling of itself) cannot
//! be told apart at any height, and the map is refused.

pub mod locate;

use crate::error::{Result, VisionError};
use crate::identify::{marker_size, signed_area};
use nalgebra::{Point3, Vector2};
use serde_json::Value;
use std::path::Path;

/// The file's `format` value.
pub const FORMAT: &str = "fls-marker-map";
/// At most this many markers in a map (the localizer keeps the markers it used as a 64-bit set).
pub const MAX_MARKERS: usize = 64;
/// LEDs per marker: at least 4 (a pose and a check), at most 8 (the identification tries every
/// group of that many blobs near each other).
pub const MIN_LEDS: usize = 4;
/// See [`MIN_LEDS`].
pub const MAX_LEDS: usize = 8;

/// One marker: its name and its LED positions in the map frame, metres (z = 0).
#[derive(Debug, Clone, PartialEq)]
pub struct MapMarker {
    /// The marker's name (`"markers": [...]` in `fls localize`'s lines).
    pub id: String,
    /// LED positions in the map frame, metres, in ascending `atan2` order about their centroid
    /// (as the file lists them, or sorted so when it does not).
    pub points_m: Vec<Point3<f64>>,
}

impl MapMarker {
    /// The LEDs' centroid in the map frame.
    pub fn centre_m(&self) -> Point3<f64> {
        let n = self.points_m.len().max(1) as f64;
        Point3::from(self.points_m.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / n)
    }
}

/// A marker map: the markers of one floor in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerMap {
    markers: Vec<MapMarker>,
    origin: String,
}

fn map_err(origin: &str, field: impl Into<String>, reason: impl Into<String>) -> VisionError {
    VisionError::MarkerMap { path: origin.to_string(), field: field.into(), reason: reason.into() }
}

/// Indices of (at most [`MAX_LEDS`]) 2-D points in ascending `atan2` order about their centroid;
/// the first `pts.len()` entries are meaningful.
pub(crate) fn angle_order_n(pts: &[Vector2<f64>]) -> [usize; MAX_LEDS] {
    order_by(pts, |d| d.y.atan2(d.x))
}

/// The same cyclic order as [`angle_order_n`] up to where it starts (ascending angle from +x
/// instead of from −π, which matching tries every start of anyway), without a trigonometric call:
/// the "diamond angle" `p ∈ [0, 4)` grows with the angle as `atan2` does. The identification sorts
/// thousands of groups a frame.
pub(crate) fn cyclic_order_n(pts: &[Vector2<f64>]) -> [usize; MAX_LEDS] {
    order_by(pts, |d| {
        let s = d.x.abs() + d.y.abs();
        if !(s > 0.0) {
            0.0
        } else if d.y >= 0.0 {
            1.0 - d.x / s
        } else {
            3.0 + d.x / s
        }
    })
}

fn order_by(pts: &[Vector2<f64>], key: impl Fn(Vector2<f64>) -> f64) -> [usize; MAX_LEDS] {
    let n = pts.len().min(MAX_LEDS);
    let c = pts[..n].iter().sum::<Vector2<f64>>() / n.max(1) as f64;
    let mut keys = [0.0; MAX_LEDS];
    for (k, p) in keys.iter_mut().zip(&pts[..n]) {
        *k = key(p - c);
    }
    let mut all: [usize; MAX_LEDS] = std::array::from_fn(|i| i);
    all[..n].sort_unstable_by(|&a, &b| keys[a].total_cmp(&keys[b]));
    all
}

/// The best direct similarity (turn, scale, shift; no mirror) taking `model` onto `image`, point
/// for point: its scale and the RMS residual per point, in `image`'s units. Closed form with the
/// points as complex numbers: `a = Σ q̃ p̃* / Σ |p̃|²`, residual² = `Σ|q̃|² − |a|² Σ|p̃|²`.
pub(crate) fn similarity_fit(model: &[Vector2<f64>], image: &[Vector2<f64>]) -> Option<(f64, f64)> {
    let n = model.len();
    if n < 2 || image.len() != n {
        return None;
    }
    let pc = model.iter().sum::<Vector2<f64>>() / n as f64;
    let qc = image.iter().sum::<Vector2<f64>>() / n as f64;
    let (mut re, mut im, mut pp, mut qq) = (0.0, 0.0, 0.0, 0.0);
    for (p, q) in model.iter().zip(image) {
        let (p, q) = (p - pc, q - qc);
        re += q.x * p.x + q.y * p.y;
        im += q.y * p.x - q.x * p.y;
        pp += p.norm_squared();
        qq += q.norm_squared();
    }
    if !(pp > 0.0) {
        return None;
    }
    let a2 = (re * re + im * im) / (pp * pp);
    let sse = (qq - a2 * pp).max(0.0);
    Some((a2.sqrt(), (sse / n as f64).sqrt()))
}

impl MarkerMap {
    /// Reads a map file (regular file, bounded size: [`fls_core::files::read_input_string`]).
    pub fn load(path: &Path) -> Result<Self> {
        let text = fls_core::files::read_input_string(path).map_err(|e| match e {
            fls_core::CoreError::Io { path, source } => VisionError::Io { path, source },
            other => map_err(&path.display().to_string(), "<file>", other.to_string()),
        })?;
        Self::from_json_str(&text, &path.display().to_string())
    }

    /// The one-marker map of a camera config's `marker_points` (id `"0"`).
    pub fn single(points_m: &[Point3<f64>]) -> Result<Self> {
        Self::from_markers(vec![MapMarker { id: "0".into(), points_m: points_m.to_vec() }], "<camera config>")
    }

    /// Parses a map; `origin` names the source in error messages. Every field is checked: the
    /// format and version, unique non-empty ids, 4–8 finite LED positions per marker at z = 0, no
    /// coincident or collinear layout. (Whether the markers can be told apart depends on the
    /// camera: [`MarkerMap::check_distinct`].)
    pub fn from_json_str(text: &str, origin: &str) -> Result<Self> {
        let v: Value = serde_json::from_str(text)
            .map_err(|e| map_err(origin, "<document>", format!("not JSON: {e}")))?;
        Self::from_value(&v, origin)
    }

    /// [`MarkerMap::from_json_str`] of a parsed document (a camera config's `marker_map`).
    pub fn from_value(v: &Value, origin: &str) -> Result<Self> {
        let obj = v.as_object().ok_or_else(|| map_err(origin, "<document>", "expected a JSON object"))?;
        for key in obj.keys() {
            if !matches!(key.as_str(), "format" | "version" | "markers" | "description") {
                return Err(map_err(
                    origin,
                    key,
                    "unknown field (expected format, version, markers, description)",
                ));
            }
        }
        match obj.get("format") {
            Some(Value::String(s)) if s == FORMAT => {}
            other => {
                return Err(map_err(origin, "format", format!("must be \"{FORMAT}\", got {}", shown(other))))
            }
        }
        match obj.get("version").and_then(Value::as_u64) {
            Some(1) => {}
            _ => {
                return Err(map_err(
                    origin,
                    "version",
                    format!("must be 1, got {}", shown(obj.get("version"))),
                ))
            }
        }
        let list = obj.get("markers").and_then(Value::as_array).ok_or_else(|| {
            map_err(origin, "markers", format!("expected an array, got {}", shown(obj.get("markers"))))
        })?;
        let mut markers = Vec::with_capacity(list.len());
        for (i, m) in list.iter().enumerate() {
            let field = |f: &str| format!("markers[{i}].{f}");
            let mo = m
                .as_object()
                .ok_or_else(|| map_err(origin, format!("markers[{i}]"), "expected an object"))?;
            if let Some(k) = mo.keys().find(|k| !matches!(k.as_str(), "id" | "points_m")) {
                return Err(map_err(origin, field(k), "unknown field (expected id, points_m)"));
            }
            let id = match mo.get("id") {
                Some(Value::String(s)) if !s.trim().is_empty() && s.len() <= 64 => s.clone(),
                other => {
                    return Err(map_err(
                        origin,
                        field("id"),
                        format!("must be a name of 1–64 characters, got {}", shown(other)),
                    ))
                }
            };
            let pts = mo.get("points_m").and_then(Value::as_array).ok_or_else(|| {
                map_err(
                    origin,
                    field("points_m"),
                    format!("expected an array of [x, y, z], got {}", shown(mo.get("points_m"))),
                )
            })?;
            let mut points_m = Vec::with_capacity(pts.len());
            for (j, p) in pts.iter().enumerate() {
                let pf = format!("markers[{i}].points_m[{j}]");
                let c = p
                    .as_array()
                    .filter(|a| a.len() == 3)
                    .ok_or_else(|| map_err(origin, &pf, format!("expected [x, y, z] in metres, got {p}")))?;
                let mut xyz = [0.0; 3];
                for (k, x) in c.iter().enumerate() {
                    xyz[k] = match x.as_f64() {
                        Some(x) if x.is_finite() && x.abs() <= fls_core::MAX_COORDINATE => x,
                        _ => {
                            return Err(map_err(
                                origin,
                                format!("{pf}[{k}]"),
                                format!(
                                    "expected a finite number within ±{} m, got {x}",
                                    fls_core::MAX_COORDINATE
                                ),
                            ))
                        }
                    };
                }
                if xyz[2] != 0.0 {
                    return Err(map_err(
                        origin,
                        format!("{pf}[2]"),
                        format!("LEDs lie on the floor, z = 0, got {}", xyz[2]),
                    ));
                }
                points_m.push(Point3::new(xyz[0], xyz[1], 0.0));
            }
            markers.push(MapMarker { id, points_m });
        }
        Self::from_markers(markers, origin)
    }

    fn from_markers(mut markers: Vec<MapMarker>, origin: &str) -> Result<Self> {
        if markers.is_empty() || markers.len() > MAX_MARKERS {
            return Err(map_err(
                origin,
                "markers",
                format!("expected 1–{MAX_MARKERS} markers, got {}", markers.len()),
            ));
        }
        for (i, m) in markers.iter_mut().enumerate() {
            let n = m.points_m.len();
            if !(MIN_LEDS..=MAX_LEDS).contains(&n) {
                return Err(map_err(
                    origin,
                    format!("markers[{i}].points_m"),
                    format!("marker {:?} has {n} LEDs; a marker has {MIN_LEDS}–{MAX_LEDS}", m.id),
                ));
            }
            let size = marker_size(&m.points_m);
            if !(size > 0.0) || !(signed_area(&m.points_m).abs() > 1e-3 * size * size) {
                return Err(map_err(
                    origin,
                    format!("markers[{i}].points_m"),
                    format!("marker {:?}: LEDs coincident or on one line", m.id),
                ));
            }
            // Listed in ascending atan2 order (the convention of `marker_points`); a file that lists
            // them otherwise is sorted so, since only the cyclic order is matched against the image.
            let xy: Vec<Vector2<f64>> = m.points_m.iter().map(|p| p.coords.xy()).collect();
            let order = angle_order_n(&xy);
            m.points_m = order[..n].iter().map(|&k| m.points_m[k]).collect();
        }
        for (i, a) in markers.iter().enumerate() {
            if let Some(j) = markers[..i].iter().position(|b| b.id == a.id) {
                return Err(map_err(
                    origin,
                    format!("markers[{i}].id"),
                    format!("{:?} is also markers[{j}]'s id", a.id),
                ));
            }
        }
        Ok(MarkerMap { markers, origin: origin.to_string() })
    }

    /// The markers, in the file's order.
    pub fn markers(&self) -> &[MapMarker] {
        &self.markers
    }

    /// All LEDs, metres.
    pub fn points(&self) -> impl Iterator<Item = &Point3<f64>> {
        self.markers.iter().flat_map(|m| m.points_m.iter())
    }

    /// How far apart the two closest layouts are: for every pair of markers with as many LEDs (and
    /// every marker against its own relabellings), the RMS residual per LED of the best similarity
    /// taking one onto the other over every cyclic relabelling, metres (the smaller of both
    /// directions). Returns the smallest with the pair's ids (`a == b` for a marker that matches
    /// itself turned); `None` when no two markers can be confused at all.
    pub fn closest_pair(&self) -> Option<(f64, &str, &str)> {
        let xy = |m: &MapMarker| m.points_m.iter().map(|p| p.coords.xy()).collect::<Vec<_>>();
        let mut best: Option<(f64, &str, &str)> = None;
        for (i, a) in self.markers.iter().enumerate() {
            for b in &self.markers[i..] {
                let same = std::ptr::eq(a, b);
                if a.points_m.len() != b.points_m.len() {
                    continue;
                }
                let (pa, pb) = (xy(a), xy(b));
                let n = pa.len();
                for k in usize::from(same)..n {
                    let shifted: Vec<_> = (0..n).map(|i| pb[(i + k) % n]).collect();
                    let d1 = similarity_fit(&shifted, &pa).map_or(0.0, |f| f.1);
                    let d2 = similarity_fit(&pa, &shifted).map_or(0.0, |f| f.1);
                    let d = d1.min(d2);
                    if best.is_none_or(|b| d < b.0) {
                        best = Some((d, &a.id, &b.id));
                    }
                }
            }
        }
        best
    }

    /// Refuses a map whose markers a camera of focal length `focal_px` (pixels) could confuse at
    /// `max_height_m`: the closest pair ([`MarkerMap::closest_pair`]) must differ by at least
    /// `min_px` pixels RMS per LED there (the localizer's identification gate with a margin).
    pub fn check_distinct(&self, focal_px: f64, max_height_m: f64, min_px: f64) -> Result<()> {
        let Some((d, a, b)) = self.closest_pair() else { return Ok(()) };
        let px = d * focal_px / max_height_m;
        if px >= min_px {
            return Ok(());
        }
        let what = if a == b {
            format!("marker {a:?} looks the same turned (its layout is symmetric)")
        } else {
            format!("markers {a:?} and {b:?} have the same layout up to a turn and a scale")
        };
        Err(map_err(
            &self.origin,
            "markers",
            format!(
                "{what}: they differ by {:.1} mm RMS per LED, {px:.2} px at {max_height_m} m with this camera; \
                 they must differ by ≥ {min_px} px to be told apart under the pixel noise",
                d * 1000.0
            ),
        ))
    }
}

fn shown(v: Option<&Value>) -> String {
    v.map_or_else(|| "nothing".to_string(), Value::to_string)
}

#[cfg(test)]
mod tests;
