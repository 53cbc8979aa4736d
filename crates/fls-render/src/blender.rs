//! Blender export (issue 7 item 1): a self-contained Python script that builds the scene in Blender
//! 3.4 or later — an emissive sphere named `FLS` keyframed at every sample (frame k + 1 = sample
//! k), its light on exactly during lit samples, a faint trail of the lit path, an orthographic
//! camera framing the letter and a black world — ready to render with Eevee or Workbench. Several
//! FLSs drawing one letter (issue 14) are one sphere each, `FLS 1` … `FLS K`, on one clock.
//!
//! Blender's axes are the letter frame (x right, y depth, z up), in metres. The data is embedded in
//! the script as JSON, so the script is the only file to carry around.

use fls_core::flight_log::FlightRow;
use fls_core::Trajectory;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::RenderError;

/// One FLS of a Blender scene: one position and LED state per frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlenderDrone {
    /// The object's name (`FLS`, or `FLS 1` … `FLS K` for several).
    pub name: String,
    /// Position at frame k + 1 (letter frame, m).
    pub positions: Vec<[f64; 3]>,
    /// LED on at frame k + 1.
    pub led: Vec<bool>,
    /// The lit path as polylines (for the trail and to frame the camera), letter frame, m.
    pub lit_paths: Vec<Vec<[f64; 3]>>,
    /// Its light's colour, RGB; `None` takes [`BlenderOptions::led_color`].
    pub color: Option<[u8; 3]>,
}

impl BlenderDrone {
    fn from_light(name: &str, light: &[(Point3<f64>, bool)]) -> Self {
        BlenderDrone {
            name: name.into(),
            positions: light.iter().map(|(p, _)| (*p).into()).collect(),
            led: light.iter().map(|(_, on)| *on).collect(),
            lit_paths: lit_paths(light),
            color: None,
        }
    }
}

/// What the Blender scene animates: its FLSs, all on one frame clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlenderScene {
    /// Shown in the script's header comment and as the scene's name.
    pub title: String,
    /// Frames per second (the trajectory's fps, or the rate a flight was resampled at).
    pub fps: f64,
    /// The FLSs (one for a letter drawn by one).
    pub drones: Vec<BlenderDrone>,
}

impl BlenderScene {
    /// A trajectory: frame 1 is `start_position`, frame k + 1 setpoint k; the LED is on at the
    /// setpoints of lit fragments (the start takes the first fragment's state).
    pub fn from_trajectory(trajectory: &Trajectory, title: &str) -> Self {
        let light = crate::exposure::trajectory_light(trajectory);
        BlenderScene {
            title: title.into(),
            fps: trajectory.fps,
            drones: vec![BlenderDrone::from_light("FLS", &light)],
        }
    }

    /// Several FLSs flying one timed plan (`fls illuminate --fls K`'s `fls-<i>/trajectory.json`,
    /// which share one clock and start together): one drone `FLS <i>` each; one that ends early
    /// holds its last position, dark. The trajectories must share one fps.
    pub fn from_fleet(trajectories: &[Trajectory], title: &str) -> Result<Self, RenderError> {
        let fps = crate::fleet_fps(trajectories, "scene")?;
        let drones = trajectories
            .iter()
            .enumerate()
            .map(|(i, t)| {
                BlenderDrone::from_light(&format!("FLS {}", i + 1), &crate::exposure::trajectory_light(t))
            })
            .collect();
        Ok(pad_to_one_length(BlenderScene { title: title.into(), fps, drones }))
    }

    /// Several FLSs' flight logs (`fls-<i>/flight.csv`, one clock `t_s`) resampled on one grid
    /// at `fps` from the earliest row to the latest: one drone `FLS <i>` each.
    pub fn from_fleet_flights(logs: &[Vec<FlightRow>], fps: f64, title: &str) -> Result<Self, RenderError> {
        let (Some(t0), Some(t1)) = (
            logs.iter().filter_map(|r| r.first()).map(|r| r.t_s).reduce(f64::min),
            logs.iter().filter_map(|r| r.last()).map(|r| r.t_s).reduce(f64::max),
        ) else {
            return Err(RenderError::empty("fleet", "has no flight log"));
        };
        let drones = logs
            .iter()
            .enumerate()
            .map(|(i, rows)| {
                resample(rows, fps, Some((t0, t1)))
                    .map(|light| BlenderDrone::from_light(&format!("FLS {}", i + 1), &light))
            })
            .collect::<Result<_, _>>()?;
        Ok(BlenderScene { title: title.into(), fps, drones })
    }

    /// One trajectory ([`Self::from_trajectory`]) or several of one timed plan
    /// ([`Self::from_fleet`]); none is an error.
    pub fn from_trajectories(trajectories: &[Trajectory], title: &str) -> Result<Self, RenderError> {
        match trajectories {
            [] => Err(RenderError::empty("scene", "has no trajectory")),
            [one] => Ok(Self::from_trajectory(one, title)),
            several => Self::from_fleet(several, title),
        }
    }

    /// One flight log ([`Self::from_flight`]) or several on one clock
    /// ([`Self::from_fleet_flights`]), resampled at `fps`.
    pub fn from_flights(logs: &[Vec<FlightRow>], fps: f64, title: &str) -> Result<Self, RenderError> {
        match logs {
            [one] => Self::from_flight(one, fps, title),
            several => Self::from_fleet_flights(several, fps, title),
        }
    }

    /// Gives each FLS its own colour of [`crate::FLS_PALETTE`] (orange, cyan, magenta, lime, …),
    /// instead of the scene's LED colour.
    pub fn colour_each_fls(&mut self) {
        for (i, d) in self.drones.iter_mut().enumerate() {
            d.color = Some(crate::FLS_PALETTE[i % crate::FLS_PALETTE.len()]);
        }
    }

    /// Frames in the scene (the longest drone's).
    pub fn frames(&self) -> usize {
        self.drones.iter().map(|d| d.positions.len()).max().unwrap_or(0)
    }

    /// A flight log resampled at `fps`: frame k + 1 shows the true position at t₀ + k / fps
    /// (linear between rows) and the LED of the latest row at or before then.
    pub fn from_flight(rows: &[FlightRow], fps: f64, title: &str) -> Result<Self, RenderError> {
        let light = resample(rows, fps, None)?;
        Ok(BlenderScene { title: title.into(), fps, drones: vec![BlenderDrone::from_light("FLS", &light)] })
    }

    /// Checks the scene: frames present, as many LED flags as positions, everything finite, and
    /// one name per drone.
    pub fn validate(&self) -> Result<(), RenderError> {
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(RenderError::invalid("fps", self.fps, "must be in (0, 1000]"));
        }
        if self.drones.is_empty() {
            return Err(RenderError::empty("scene", "has no FLS"));
        }
        for (i, d) in self.drones.iter().enumerate() {
            let field =
                |f: &str| if self.drones.len() == 1 { f.to_string() } else { format!("drones[{i}].{f}") };
            if d.positions.is_empty() {
                return Err(RenderError::empty("scene", "has no frames"));
            }
            if d.positions.len() != d.led.len() {
                return Err(RenderError::invalid(
                    &field("led"),
                    d.led.len(),
                    &format!("must have one flag per frame ({})", d.positions.len()),
                ));
            }
            let all = d.positions.iter().chain(d.lit_paths.iter().flatten());
            if let Some(p) = all.into_iter().find(|p| p.iter().any(|v| !v.is_finite())) {
                return Err(RenderError::invalid(&field("positions"), format!("{p:?}"), "must be finite"));
            }
            if self.drones[..i].iter().any(|o| o.name == d.name) {
                return Err(RenderError::invalid(
                    &field("name"),
                    &d.name,
                    "must differ from every other FLS's",
                ));
            }
        }
        Ok(())
    }
}

/// Every drone as long as the longest: one that ends early holds its last position, dark.
fn pad_to_one_length(mut scene: BlenderScene) -> BlenderScene {
    let n = scene.frames();
    for d in &mut scene.drones {
        if let Some(&last) = d.positions.last() {
            d.positions.resize(n, last);
            d.led.resize(n, false);
        }
    }
    scene
}

/// A flight log resampled every 1 / `fps` s over its own time span, or over `span` (earlier and
/// later than the log: its first or last position, dark): the true position (linear between rows)
/// and the LED of the latest row at or before then.
fn resample(
    rows: &[FlightRow],
    fps: f64,
    span: Option<(f64, f64)>,
) -> Result<Vec<(Point3<f64>, bool)>, RenderError> {
    if !(fps.is_finite() && (1.0..=1000.0).contains(&fps)) {
        return Err(RenderError::invalid("fps", fps, "must be between 1 and 1000 frames per second"));
    }
    if rows.len() < 2 {
        return Err(RenderError::empty("flight log", "needs at least two rows to animate"));
    }
    for (i, w) in rows.windows(2).enumerate() {
        if w[1].t_s < w[0].t_s || !w[1].t_s.is_finite() {
            return Err(RenderError::invalid(
                &format!("rows[{}].t_s", i + 1),
                w[1].t_s,
                &format!("times must be finite and not decrease (previous {})", w[0].t_s),
            ));
        }
    }
    let (t0, t1) = span.unwrap_or((rows[0].t_s, rows[rows.len() - 1].t_s));
    if !t0.is_finite() {
        return Err(RenderError::invalid("rows[0].t_s", t0, "must be finite"));
    }
    if t1 <= t0 {
        return Err(RenderError::empty("flight log", "spans no time"));
    }
    let n = ((t1 - t0) * fps).floor() as usize + 1;
    if n > 1_000_000 {
        return Err(RenderError::invalid("fps", fps, &format!("gives {n} frames (more than 1000000)")));
    }
    let mut light = Vec::with_capacity(n);
    let mut j = 0usize;
    let last = &rows[rows.len() - 1];
    for k in 0..n {
        let t = t0 + k as f64 / fps;
        if t < rows[0].t_s {
            light.push((rows[0].position(), false));
            continue;
        }
        if t > last.t_s {
            light.push((last.position(), false));
            continue;
        }
        while j + 1 < rows.len() && rows[j + 1].t_s <= t {
            j += 1;
        }
        let a = &rows[j];
        let p = match rows.get(j + 1) {
            Some(b) if b.t_s > a.t_s => {
                let f = (t - a.t_s) / (b.t_s - a.t_s);
                a.position() + (b.position() - a.position()) * f
            }
            _ => a.position(),
        };
        light.push((p, a.led != 0));
    }
    Ok(light)
}

/// The lit runs of light samples as polylines (each from the sample before its first lit one).
fn lit_paths(light: &[(Point3<f64>, bool)]) -> Vec<Vec<[f64; 3]>> {
    let mut out: Vec<Vec<[f64; 3]>> = Vec::new();
    let mut current: Vec<[f64; 3]> = Vec::new();
    for (i, (p, on)) in light.iter().enumerate() {
        if *on {
            if current.is_empty() && i > 0 {
                current.push(light[i - 1].0.into());
            }
            current.push((*p).into());
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out.retain(|p| p.len() >= 2);
    out
}

/// How the Blender scene looks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BlenderOptions {
    /// The LED's colour, RGB (default `#FFA500`).
    pub led_color: [u8; 3],
    /// Emission strength while the LED is on (default 20; Blender's unit, W/m² for Emission).
    pub emission_strength: f64,
    /// Radius of the FLS sphere, m (default 0.012: the light's glow is larger than the 60 mm drone
    /// would look from afar, but a point must stay visible in a 1 m picture).
    pub sphere_radius_m: f64,
    /// Add a faint curve along the lit path (default true).
    pub trail: bool,
    /// Emission strength of the trail (default 0.4: visible, fainter than the light).
    pub trail_strength: f64,
    /// Render size, pixels (default 720 × 960).
    pub resolution_px: [u32; 2],
}

impl Default for BlenderOptions {
    fn default() -> Self {
        BlenderOptions {
            led_color: [0xFF, 0xA5, 0x00],
            emission_strength: 20.0,
            sphere_radius_m: 0.012,
            trail: true,
            trail_strength: 0.4,
            resolution_px: [720, 960],
        }
    }
}

impl BlenderOptions {
    /// Checks every field; the error names the field, its value and the allowed range.
    pub fn validate(&self) -> Result<(), RenderError> {
        if !(self.emission_strength.is_finite() && self.emission_strength > 0.0) {
            return Err(RenderError::invalid("emission_strength", self.emission_strength, "must be > 0"));
        }
        if !(self.sphere_radius_m.is_finite() && self.sphere_radius_m > 0.0 && self.sphere_radius_m < 10.0) {
            return Err(RenderError::invalid(
                "sphere_radius_m",
                self.sphere_radius_m,
                "must be in (0, 10) m",
            ));
        }
        if !(self.trail_strength.is_finite() && self.trail_strength >= 0.0) {
            return Err(RenderError::invalid("trail_strength", self.trail_strength, "must be ≥ 0"));
        }
        for (i, v) in self.resolution_px.iter().enumerate() {
            if !(16..=16384).contains(v) {
                return Err(RenderError::invalid(
                    &format!("resolution_px[{i}]"),
                    v,
                    "must be between 16 and 16384",
                ));
            }
        }
        Ok(())
    }
}

/// The `format` of the JSON embedded in the script.
pub const BLENDER_DATA_FORMAT: &str = "fls-blender-scene";

#[derive(Serialize)]
struct ScriptData<'a> {
    format: &'static str,
    version: u32,
    #[serde(flatten)]
    scene: &'a BlenderScene,
    options: &'a BlenderOptions,
}

/// The Blender script for a scene. Run it as `blender -b --python SCRIPT.py` (add
/// `-- --render OUT.png [--frame N]` to render one frame, or `-- --save OUT.blend` to keep the
/// scene).
pub fn blender_script(scene: &BlenderScene, opts: &BlenderOptions) -> Result<String, RenderError> {
    scene.validate()?;
    opts.validate()?;
    let data = ScriptData { format: BLENDER_DATA_FORMAT, version: 2, scene, options: opts };
    let json = serde_json::to_string(&data)
        .map_err(|e| RenderError::Format { what: "scene".into(), problem: e.to_string() })?;
    // A JSON string literal is also a valid Python string literal (same escapes), so the data goes
    // in verbatim and Python's json module reads it back.
    let literal = serde_json::to_string(&json)
        .map_err(|e| RenderError::Format { what: "scene".into(), problem: e.to_string() })?;
    let title_comment: String = scene.title.chars().filter(|c| !c.is_control()).collect();
    Ok(SCRIPT_TEMPLATE.replace("@TITLE@", &title_comment).replace("@DATA@", &literal))
}

const SCRIPT_TEMPLATE: &str = r####"# Blender scene of an FLS illumination: @TITLE@
# Written by `fls export blender` (fls-render). Self-contained: the animation data is embedded below.
#
#   blender -b --python THIS.py                                 # build the scene (background)
#   blender -b --python THIS.py -- --render OUT.png [--frame N] # ... and render one frame
#   blender -b --python THIS.py -- --save OUT.blend             # ... and save it
#   blender --python THIS.py                                    # open it in the UI
#
# Works with Blender 3.4 and later. Axes: Blender's x, y, z = the letter frame (x right, y depth,
# z up), metres. Frame k + 1 shows sample k; the object "FLS" (several FLSs: "FLS 1" ... "FLS K")
# carries the light: its material's Emission strength is > 0 exactly while the LED is on (constant
# interpolation), else 0.
import json
import math
import sys

import bmesh
import bpy

DATA = json.loads(@DATA@)
assert DATA["format"] == "fls-blender-scene" and DATA["version"] == 2, "unknown data format"
OPT = DATA["options"]
DRONES = DATA["drones"]
N = max(len(d["positions"]) for d in DRONES)


def clear_scene():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)


def new_action(id_block, name):
    id_block.animation_data_create()
    action = bpy.data.actions.new(name)
    id_block.animation_data.action = action
    return action


def keyframes(action, data_path, index, frames, values, interpolation):
    """One F-curve with a key at each (frame, value), all with the same interpolation, looping."""
    fc = action.fcurves.new(data_path, index=index)
    fc.keyframe_points.add(len(frames))
    co = [0.0] * (2 * len(frames))
    co[0::2] = frames
    co[1::2] = values
    fc.keyframe_points.foreach_set("co", co)
    for kp in fc.keyframe_points:
        kp.interpolation = interpolation
        kp.handle_left_type = kp.handle_right_type = "VECTOR"
    # Loop over the whole animation when played past its end.
    fc.modifiers.new("CYCLES")
    fc.update()
    return fc


def changes(values):
    """Frames (1-based) where a per-frame value changes, with the new value; always frame 1 and N."""
    keys = [(1, values[0])]
    for k in range(1, len(values)):
        if values[k] != values[k - 1]:
            keys.append((k + 1, values[k]))
    if keys[-1][0] != len(values):
        keys.append((len(values), values[-1]))
    return keys


def emission_material(name, rgb, strength):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    nodes.clear()
    em = nodes.new("ShaderNodeEmission")
    em.name = "Emission"
    em.inputs["Color"].default_value = (*rgb, 1.0)
    em.inputs["Strength"].default_value = strength
    out = nodes.new("ShaderNodeOutputMaterial")
    mat.node_tree.links.new(em.outputs["Emission"], out.inputs["Surface"])
    mat.diffuse_color = (*rgb, 1.0)  # what Workbench shows
    return mat


def add_drone(scene, drone):
    """One FLS: a small sphere with its own emissive material, keyed at every frame, and a faint
    trail along its lit path."""
    name = drone["name"]
    rgb = tuple(c / 255.0 for c in (drone["color"] or OPT["led_color"]))
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=24, v_segments=12, radius=OPT["sphere_radius_m"])
    bm.to_mesh(mesh)
    bm.free()
    obj = bpy.data.objects.new(name, mesh)
    scene.collection.objects.link(obj)
    mat = emission_material(name + "_LED", rgb, OPT["emission_strength"])
    obj.data.materials.append(mat)
    obj.active_material = mat

    # Location: a key at every frame, linear in between.
    pos = drone["positions"]
    frames = list(range(1, len(pos) + 1))
    action = new_action(obj, name + "_path")
    for i in range(3):
        keyframes(action, "location", i, frames, [p[i] for p in pos], "LINEAR")

    # The LED: emission strength (Eevee/Cycles) and the viewport colour (Workbench), constant keys.
    on = OPT["emission_strength"]
    keys = changes(drone["led"])
    led_action = new_action(mat.node_tree, name + "_led")
    keyframes(led_action, 'nodes["Emission"].inputs[1].default_value', 0,
              [k for k, _ in keys], [on if v else 0.0 for _, v in keys], "CONSTANT")
    dim = (0.12, 0.12, 0.12)
    colour_action = new_action(mat, name + "_led_colour")
    for i in range(3):
        keyframes(colour_action, "diffuse_color", i, [k for k, _ in keys],
                  [rgb[i] if v else dim[i] for _, v in keys], "CONSTANT")

    if OPT["trail"] and drone["lit_paths"]:
        curve = bpy.data.curves.new(name + "_trail", "CURVE")
        curve.dimensions = "3D"
        curve.bevel_depth = max(OPT["sphere_radius_m"] * 0.3, 0.002)
        for path in drone["lit_paths"]:
            spline = curve.splines.new("POLY")
            spline.points.add(len(path) - 1)
            co = []
            for p in path:
                co.extend((p[0], p[1], p[2], 1.0))
            spline.points.foreach_set("co", co)
        trail = bpy.data.objects.new(name + "_trail", curve)
        scene.collection.objects.link(trail)
        faint = tuple(0.55 * c for c in rgb)
        trail.data.materials.append(emission_material(name + "_trail", faint, OPT["trail_strength"]))


def build():
    clear_scene()
    scene = bpy.context.scene
    scene.name = "FLS"
    fps = DATA["fps"]
    scene.render.fps = max(1, int(round(fps)))
    scene.render.fps_base = scene.render.fps / fps
    scene.frame_start = 1
    scene.frame_end = N
    scene.frame_current = 1

    for drone in DRONES:
        add_drone(scene, drone)

    # A black world.
    world = bpy.data.worlds.new("FLS_world")
    world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    if bg is not None:
        bg.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        bg.inputs["Strength"].default_value = 0.0
    world.color = (0.0, 0.0, 0.0)
    scene.world = world

    # An orthographic camera looking along +y at the letter, fitted at every render (see fit_camera).
    cam_data = bpy.data.cameras.new("FLS_camera")
    cam_data.type = "ORTHO"
    cam = bpy.data.objects.new("FLS_camera", cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam.rotation_euler = (math.pi / 2.0, 0.0, 0.0)

    scene.render.resolution_x, scene.render.resolution_y = OPT["resolution_px"]
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    # Show the LED's colour as given, not Filmic's desaturated version.
    scene.view_settings.view_transform = "Standard"
    # Eevee with bloom where the version has it (3.x); Workbench settings for quick checks.
    scene.render.engine = "BLENDER_EEVEE" if "BLENDER_EEVEE" in [e.identifier for e in bpy.types.RenderSettings.bl_rna.properties["engine"].enum_items] else "BLENDER_EEVEE_NEXT"
    if hasattr(scene, "eevee") and hasattr(scene.eevee, "use_bloom"):
        scene.eevee.use_bloom = True
    shading = scene.display.shading
    shading.light = "FLAT"
    shading.color_type = "MATERIAL"
    shading.background_type = "WORLD"
    fit_camera(scene)
    if fit_camera not in bpy.app.handlers.render_pre:
        bpy.app.handlers.render_pre.append(fit_camera)


def letter_box():
    pts = [p for d in DRONES for path in d["lit_paths"] for p in path] or [p for d in DRONES for p in d["positions"]]
    xs = [p[0] for p in pts]
    ys = [p[1] for p in pts]
    zs = [p[2] for p in pts]
    return min(xs), max(xs), min(ys), max(ys), min(zs), max(zs)


def fit_camera(scene, *_args):
    """Centres the camera on the lit letter and sizes it to the current render's aspect, with a
    15 % margin (Blender's ortho_scale spans the render's larger side)."""
    cam = scene.camera
    if cam is None or cam.name != "FLS_camera":
        return
    x0, x1, y0, y1, z0, z1 = letter_box()
    w, h = max(x1 - x0, 0.05), max(z1 - z0, 0.05)
    rx, ry = scene.render.resolution_x, scene.render.resolution_y
    aspect = rx / ry
    need_w, need_h = w * 1.3, h * 1.3
    # The visible width is ortho_scale when rx >= ry, else ortho_scale * aspect.
    if aspect >= 1.0:
        scale = max(need_w, need_h * aspect)
    else:
        scale = max(need_w / aspect, need_h)
    cam.data.ortho_scale = scale
    cam.location = ((x0 + x1) / 2.0, y0 - 3.0, (z0 + z1) / 2.0)
    cam.data.clip_end = 100.0


def main():
    build()
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    scene = bpy.context.scene
    if "--frame" in argv:
        scene.frame_set(int(argv[argv.index("--frame") + 1]))
    if "--render" in argv:
        scene.render.filepath = argv[argv.index("--render") + 1]
        bpy.ops.render.render(write_still=True)
    if "--save" in argv:
        bpy.ops.wm.save_as_mainfile(filepath=argv[argv.index("--save") + 1])


main()
"####;

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn drone(name: &str, positions: Vec<[f64; 3]>, led: Vec<bool>) -> BlenderDrone {
        BlenderDrone { name: name.into(), positions, led, lit_paths: Vec::new(), color: None }
    }

    #[test]
    fn script_embeds_the_data_as_a_python_string() {
        let scene = BlenderScene {
            title: "quote \" backslash \\ newline \n".into(),
            fps: 10.0,
            drones: vec![drone("FLS", vec![[0.0, 0.0, 0.0], [0.1, 0.0, 0.2]], vec![false, true])],
        };
        let script = blender_script(&scene, &BlenderOptions::default()).unwrap();
        let line = script.lines().find(|l| l.starts_with("DATA = json.loads(")).unwrap();
        let literal = line.trim_start_matches("DATA = json.loads(").trim_end_matches(')');
        let json: String = serde_json::from_str(literal).unwrap();
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(value["format"], BLENDER_DATA_FORMAT);
        assert_eq!(value["drones"][0]["led"], serde_json::json!([false, true]));
        assert!(!script.lines().next().unwrap().contains('\n'));
    }

    #[test]
    fn bad_scenes_and_options_are_named() {
        let scene = BlenderScene { title: "x".into(), fps: 30.0, drones: vec![drone("FLS", vec![], vec![])] };
        assert!(matches!(blender_script(&scene, &BlenderOptions::default()), Err(RenderError::Empty { .. })));
        let scene = BlenderScene { drones: vec![drone("FLS", vec![[0.0; 3]], vec![])], ..scene };
        assert!(blender_script(&scene, &BlenderOptions::default()).unwrap_err().to_string().contains("led"));
        let two = BlenderScene {
            drones: vec![
                drone("FLS 1", vec![[0.0; 3]], vec![true]),
                drone("FLS 1", vec![[0.0; 3]], vec![true]),
            ],
            ..scene.clone()
        };
        assert!(blender_script(&two, &BlenderOptions::default())
            .unwrap_err()
            .to_string()
            .contains("drones[1].name"));
        let scene = BlenderScene { drones: vec![drone("FLS", vec![[0.0; 3]], vec![true])], ..scene };
        let bad = BlenderOptions { sphere_radius_m: -1.0, ..BlenderOptions::default() };
        assert!(blender_script(&scene, &bad).unwrap_err().to_string().contains("sphere_radius_m"));
    }

    #[test]
    fn flight_resampling_interpolates_and_holds_the_led() {
        use fls_core::flight_log::Phase;
        let row = |t: f64, x: f64, led: u8| FlightRow {
            led,
            battery_v: 8.0,
            mode: "GUIDED".into(),
            pass: 1,
            ..FlightRow::at(t, Point3::new(x, 0.0, 0.0), Phase::Trajectory)
        };
        let rows = vec![row(0.0, 0.0, 0), row(1.0, 1.0, 1), row(2.0, 1.0, 0)];
        let scene = BlenderScene::from_flight(&rows, 2.0, "f").unwrap();
        let d = &scene.drones[0];
        assert_eq!(d.positions.len(), 5);
        assert!((d.positions[1][0] - 0.5).abs() < 1e-12);
        assert_eq!(d.led, vec![false, false, true, true, false]);
        // Two logs on one clock, the second starting later: one grid, dark before its first row.
        let later = vec![row(1.0, 2.0, 1), row(2.0, 2.0, 1)];
        let fleet = BlenderScene::from_fleet_flights(&[rows.clone(), later], 2.0, "f").unwrap();
        assert_eq!(fleet.drones[1].positions.len(), 5);
        assert_eq!(fleet.drones[1].led, vec![false, false, true, true, true]);
        assert_eq!((fleet.drones[0].name.as_str(), fleet.drones[1].name.as_str()), ("FLS 1", "FLS 2"));
        let back = vec![row(1.0, 0.0, 0), row(0.5, 0.0, 0)];
        assert!(BlenderScene::from_flight(&back, 2.0, "f").unwrap_err().to_string().contains("rows[1].t_s"));
    }

    #[test]
    fn one_trajectory_is_one_fls_and_several_are_numbered_in_their_own_colours() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/N_0.4x0.6m_fps30_speed0.75_accel0.1.json");
        let n = Trajectory::read_file(&path).unwrap();
        let one = BlenderScene::from_trajectories(std::slice::from_ref(&n), "N").unwrap();
        assert_eq!(one.drones.iter().map(|d| d.name.as_str()).collect::<Vec<_>>(), ["FLS"]);
        let mut two = BlenderScene::from_trajectories(&[n.clone(), n], "NN").unwrap();
        assert_eq!(two.drones.iter().map(|d| d.name.as_str()).collect::<Vec<_>>(), ["FLS 1", "FLS 2"]);
        assert!(two.drones.iter().all(|d| d.color.is_none()));
        two.colour_each_fls();
        assert_eq!(two.drones[1].color, Some(crate::FLS_PALETTE[1]));
        assert!(BlenderScene::from_trajectories(&[], "none").is_err());
        assert!(BlenderScene::from_flights(&[], 30.0, "none").is_err());
    }
}
