//! Pictures of a flight for `fls illuminate` (issue 3 item 6): the flown path over the intended
//! one in the letter's x–z plane (like the paper's evaluation figure), and the error over time.

use fls_core::flight_log::{FlightRow, Phase};
use fls_core::Trajectory;
use nalgebra::Point3;

use crate::svg::{colors, state_color, tick_label, ticks, Anchor, Bounds, Chart, PlaneMap, Svg};
use crate::RenderError;

/// The colour of each pass of the flown path (pass 1, 2, 3, then repeating): blue, purple, green —
/// distinct from the state colours of the intended path.
pub const PASS_COLORS: [&str; 3] = ["#1F4FE0", "#A020A0", "#109040"];

const WIDTH: f64 = 720.0;
const HEIGHT: f64 = 900.0;
const PLOT: (f64, f64, f64, f64) = (70.0, 130.0, 620.0, 720.0);
const LEGEND_Y: f64 = 86.0;

/// The rows flown while the trajectory was being followed (`phase == trajectory`), grouped by
/// pass, in time order.
pub fn trajectory_passes(rows: &[FlightRow]) -> Vec<(u32, Vec<Point3<f64>>)> {
    let mut passes: Vec<(u32, Vec<Point3<f64>>)> = Vec::new();
    for r in rows.iter().filter(|r| r.phase == Phase::Trajectory) {
        match passes.last_mut() {
            Some((pass, pts)) if *pass == r.pass => pts.push(r.position()),
            _ => passes.push((r.pass, vec![r.position()])),
        }
    }
    passes
}

/// The layout of [`flight_over_plan_svg`]: where the letter frame lands in pixels.
pub fn flight_over_plan_layout(trajectory: &Trajectory, rows: &[FlightRow]) -> PlaneMap {
    let intended = trajectory.all_points();
    let flown: Vec<Point3<f64>> = trajectory_passes(rows).into_iter().flat_map(|(_, p)| p).collect();
    let bounds = Bounds::of(intended.iter().chain(flown.iter())).unwrap_or(Bounds {
        x0: -0.2,
        x1: 0.2,
        z0: 0.0,
        z1: 0.6,
    });
    let margin = 0.06 * (bounds.x1 - bounds.x0).max(bounds.z1 - bounds.z0).max(0.05);
    PlaneMap::fit(bounds.grown(margin), PLOT.0, PLOT.1, PLOT.2, PLOT.3)
}

/// The flown path (rows in phase `trajectory`, one colour per pass) over the intended trajectory
/// (its setpoints joined, coloured by state), x–z plane, as SVG.
pub fn flight_over_plan_svg(
    trajectory: &Trajectory,
    rows: &[FlightRow],
    title: &str,
) -> Result<String, RenderError> {
    let passes = trajectory_passes(rows);
    if passes.is_empty() {
        return Err(RenderError::empty("flight log", "has no rows in phase `trajectory` to draw"));
    }
    let map = flight_over_plan_layout(trajectory, rows);
    let mut svg = Svg::new(WIDTH, HEIGHT, "#FFFFFF");
    svg.text(WIDTH / 2.0, 34.0, 22.0, "#111111", Anchor::Middle, true, title);
    let n_rows: usize = passes.iter().map(|(_, p)| p.len()).sum();
    svg.text(
        WIDTH / 2.0,
        58.0,
        14.0,
        "#444444",
        Anchor::Middle,
        false,
        &format!(
            "flown (true position, {} passes, {n_rows} samples) over intended ({} setpoints)",
            passes.len(),
            trajectory.setpoint_count()
        ),
    );
    svg.rect(
        PLOT.0 - 50.0,
        PLOT.1 - 14.0,
        PLOT.2 + 70.0,
        PLOT.3 + 44.0,
        "#FAFAFA",
        Some(("#BBBBBB", 1.0)),
        "panel",
    );
    draw_axes(&mut svg, &map);

    // Intended: each fragment from the previous fragment's last sample, in its state's colour.
    let mut prev = trajectory.start_position;
    for f in &trajectory.fragments {
        let mut line = vec![map.px(&prev)];
        line.extend(f.positions.iter().map(|p| map.px(p)));
        let dash = if f.state.is_lit() { None } else { Some("8 5") };
        let class = format!("intended intended-{}", f.state.as_str().to_ascii_lowercase());
        svg.polyline(&line, state_color(f.state), if f.state.is_lit() { 7.0 } else { 3.0 }, dash, &class);
        if let Some(last) = f.positions.last() {
            prev = *last;
        }
    }
    for (pass, pts) in &passes {
        let color = PASS_COLORS[(pass.max(&1) - 1) as usize % PASS_COLORS.len()];
        let line: Vec<(f64, f64)> = pts.iter().map(|p| map.px(p)).collect();
        svg.polyline(&line, color, 1.6, None, "flown");
    }
    draw_legend(&mut svg, &passes);
    Ok(svg.finish())
}

/// The plot's grid, tick labels and axis names, in metres of the letter frame.
fn draw_axes(svg: &mut Svg, map: &PlaneMap) {
    let bounds = Bounds {
        x0: (PLOT.0 - map.origin_x) / map.px_per_m,
        x1: (PLOT.0 + PLOT.2 - map.origin_x) / map.px_per_m,
        z0: (map.origin_y - PLOT.1 - PLOT.3) / map.px_per_m,
        z1: (map.origin_y - PLOT.1) / map.px_per_m,
    };
    for x in crate::svg::ticks(bounds.x0, bounds.x1, 6) {
        let (px, _) = map.px(&Point3::new(x, 0.0, 0.0));
        svg.line(px, PLOT.1, px, PLOT.1 + PLOT.3, "#E6E6E6", 1.0, None);
        svg.text(
            px,
            PLOT.1 + PLOT.3 + 18.0,
            12.0,
            "#555555",
            Anchor::Middle,
            false,
            &crate::svg::tick_label(x),
        );
    }
    for z in crate::svg::ticks(bounds.z0, bounds.z1, 8) {
        let (_, py) = map.px(&Point3::new(0.0, 0.0, z));
        svg.line(PLOT.0, py, PLOT.0 + PLOT.2, py, "#E6E6E6", 1.0, None);
        svg.text(PLOT.0 - 6.0, py + 4.0, 12.0, "#555555", Anchor::End, false, &crate::svg::tick_label(z));
    }
    svg.text(PLOT.0 + PLOT.2, PLOT.1 + PLOT.3 + 18.0, 12.0, "#555555", Anchor::End, false, "x (m)");
    svg.text(PLOT.0 - 40.0, PLOT.1 - 4.0, 12.0, "#555555", Anchor::Start, false, "z (m)");
}

/// The legend: the intended path's states on one line, the flown passes (up to five) on the next.
fn draw_legend(svg: &mut Svg, passes: &[(u32, Vec<Point3<f64>>)]) {
    let mut x = 90.0;
    for (color, label, width) in
        [(colors::LIT, "intended: lit", 7.0), (colors::DARK, "dark", 3.0), (colors::RETURN, "return", 3.0)]
    {
        svg.line(
            x,
            LEGEND_Y - 4.0,
            x + 26.0,
            LEGEND_Y - 4.0,
            color,
            width,
            if width < 5.0 { Some("8 5") } else { None },
        );
        svg.text(x + 32.0, LEGEND_Y + 1.0, 13.0, "#222222", Anchor::Start, false, label);
        x += 64.0 + 7.5 * label.len() as f64;
    }
    let mut x = 90.0;
    for (pass, _) in passes.iter().take(5) {
        let color = PASS_COLORS[(pass.max(&1) - 1) as usize % PASS_COLORS.len()];
        svg.line(x, LEGEND_Y + 16.0, x + 26.0, LEGEND_Y + 16.0, color, 2.0, None);
        svg.text(
            x + 32.0,
            LEGEND_Y + 21.0,
            13.0,
            "#222222",
            Anchor::Start,
            false,
            &format!("flown, pass {pass}"),
        );
        x += 140.0;
    }
}

/// [`flight_over_plan_svg`] as PNG bytes.
pub fn flight_over_plan_png(
    trajectory: &Trajectory,
    rows: &[FlightRow],
    title: &str,
) -> Result<Vec<u8>, RenderError> {
    crate::raster::svg_to_png(&flight_over_plan_svg(trajectory, rows, title)?)
}

const ERR_WIDTH: f64 = 900.0;
const ERR_HEIGHT: f64 = 360.0;

/// The chart area of [`error_over_time_svg`] (left, top, width, height in pixels) and its data
/// ranges, for tests and callers that annotate the picture.
pub fn error_over_time_chart(samples: &[(f64, f64)]) -> Chart {
    let finite = samples.iter().filter(|(t, e)| t.is_finite() && e.is_finite());
    let (t0, t1, e1) = finite.fold((f64::INFINITY, f64::NEG_INFINITY, 0.0f64), |(a, b, c), (t, e)| {
        (a.min(*t), b.max(*t), c.max(*e))
    });
    let (t0, t1) = if t0.is_finite() && t1 > t0 { (t0, t1) } else { (0.0, 1.0) };
    Chart {
        left: 80.0,
        top: 70.0,
        width: ERR_WIDTH - 110.0,
        height: ERR_HEIGHT - 130.0,
        x_range: (t0, t1),
        y_range: (0.0, (e1 * 1.1).max(1.0)),
    }
}

/// The error (mm) over time (s) as SVG: the samples joined, their mean and maximum as dashed
/// lines with labels.
pub fn error_over_time_svg(samples: &[(f64, f64)], title: &str) -> Result<String, RenderError> {
    let finite: Vec<(f64, f64)> =
        samples.iter().copied().filter(|(t, e)| t.is_finite() && e.is_finite()).collect();
    if finite.is_empty() {
        return Err(RenderError::empty("error samples", "hold no finite (time, error) pair to draw"));
    }
    let chart = error_over_time_chart(&finite);
    let mut svg = Svg::new(ERR_WIDTH, ERR_HEIGHT, "#FFFFFF");
    svg.text(ERR_WIDTH / 2.0, 32.0, 20.0, "#111111", Anchor::Middle, true, title);
    chart.draw_axes(&mut svg, "time (s)", "error (mm)");
    let line: Vec<(f64, f64)> = finite.iter().map(|(t, e)| chart.px(*t, *e)).collect();
    svg.polyline(&line, "#D03030", 1.8, None, "error");
    let mean = finite.iter().map(|s| s.1).sum::<f64>() / finite.len() as f64;
    let rms = (finite.iter().map(|s| s.1 * s.1).sum::<f64>() / finite.len() as f64).sqrt();
    let max = finite.iter().map(|s| s.1).fold(0.0, f64::max);
    for (value, label, color) in [(mean, "mean", "#444444"), (max, "max", "#888888")] {
        let (x0, y) = chart.px(chart.x_range.0, value);
        let (x1, _) = chart.px(chart.x_range.1, value);
        svg.line(x0, y, x1, y, color, 1.2, Some("6 4"));
        svg.text_halo(
            x1 - 4.0,
            y - 5.0,
            12.0,
            color,
            "#FFFFFF",
            Anchor::End,
            &format!("{label} {value:.1} mm"),
        );
    }
    svg.text(
        ERR_WIDTH / 2.0,
        54.0,
        13.0,
        "#444444",
        Anchor::Middle,
        false,
        &format!("{} samples · mean {mean:.1} mm · RMS {rms:.1} mm · max {max:.1} mm", finite.len()),
    );
    Ok(svg.finish())
}

/// [`error_over_time_svg`] as PNG bytes.
pub fn error_over_time_png(samples: &[(f64, f64)], title: &str) -> Result<Vec<u8>, RenderError> {
    crate::raster::svg_to_png(&error_over_time_svg(samples, title)?)
}

const BAR_COLORS: [&str; 6] = ["#4C78A8", "#F58518", "#E45756", "#72B7B2", "#54A24B", "#B279A2"];

/// A stacked bar per row (a letter): its parts (name, mm) left to right, the same names in the same
/// colours on every bar, with a legend and each bar's total. Parts ≤ 0 take no room.
pub fn stacked_bars_svg(rows: &[(String, Vec<(&str, f64)>)], title: &str) -> Result<String, RenderError> {
    if rows.is_empty() {
        return Err(RenderError::empty("bars", "hold no row to draw"));
    }
    if let Some((label, (part, v))) = rows
        .iter()
        .flat_map(|(l, parts)| parts.iter().map(move |p| (l, p)))
        .find(|(_, (_, v))| !v.is_finite())
    {
        return Err(RenderError::empty("bars", &format!("{label}: {part} is {v}, not a finite number")));
    }
    let names: Vec<&str> = rows.first().map(|(_, p)| p.iter().map(|(n, _)| *n).collect()).unwrap_or_default();
    let total = |parts: &[(&str, f64)]| parts.iter().map(|(_, v)| v.max(0.0)).sum::<f64>();
    let max = rows.iter().map(|(_, p)| total(p)).fold(0.0, f64::max).max(1.0);
    let bar_h = 26.0;
    let width = 900.0;
    let height = 130.0 + rows.len() as f64 * (bar_h + 10.0);
    let chart = Chart {
        left: 70.0,
        top: 80.0,
        width: width - 130.0,
        height: rows.len() as f64 * (bar_h + 10.0),
        x_range: (0.0, max * 1.08),
        y_range: (0.0, 1.0),
    };
    let mut svg = Svg::new(width, height, "#FFFFFF");
    svg.text(width / 2.0, 30.0, 20.0, "#111111", Anchor::Middle, true, title);
    for (i, name) in names.iter().enumerate() {
        let x = 70.0 + i as f64 * 170.0;
        svg.rect(x, 48.0, 14.0, 14.0, BAR_COLORS[i % BAR_COLORS.len()], None, "legend");
        svg.text(x + 20.0, 60.0, 13.0, "#222222", Anchor::Start, false, name);
    }
    for (r, (label, parts)) in rows.iter().enumerate() {
        let y = chart.top + 5.0 + r as f64 * (bar_h + 10.0);
        svg.text(chart.left - 8.0, y + bar_h * 0.7, 14.0, "#111111", Anchor::End, true, label);
        let mut acc = 0.0;
        for (i, (_, v)) in parts.iter().enumerate() {
            let v = v.max(0.0);
            let (x0, _) = chart.px(acc, 0.0);
            let (x1, _) = chart.px(acc + v, 0.0);
            if x1 > x0 {
                svg.rect(x0, y, x1 - x0, bar_h, BAR_COLORS[i % BAR_COLORS.len()], None, "bar");
            }
            acc += v;
        }
        let (xt, _) = chart.px(acc, 0.0);
        svg.text(xt + 6.0, y + bar_h * 0.7, 12.0, "#333333", Anchor::Start, false, &format!("{acc:.1}"));
    }
    let (x0, yb) = chart.px(0.0, 0.0);
    let (x1, _) = chart.px(chart.x_range.1, 0.0);
    svg.line(x0, yb, x1, yb, "#888888", 1.0, None);
    for t in ticks(0.0, chart.x_range.1, 8) {
        let (x, _) = chart.px(t, 0.0);
        svg.line(x, yb, x, yb + 4.0, "#888888", 1.0, None);
        svg.text(x, yb + 18.0, 12.0, "#333333", Anchor::Middle, false, &tick_label(t));
    }
    svg.text(chart.left + chart.width / 2.0, yb + 38.0, 13.0, "#222222", Anchor::Middle, false, "mm");
    Ok(svg.finish())
}

/// Grouped bars: per row (a letter) one bar per series (e.g. 1–4 FLSs) side by side, a shared
/// vertical axis labelled `unit`, and a legend of the series. A value that is not finite (a run
/// that could not be made) leaves its bar out.
pub fn grouped_bars_svg(
    rows: &[(String, Vec<f64>)],
    series: &[&str],
    title: &str,
    unit: &str,
) -> Result<String, RenderError> {
    if rows.is_empty() || series.is_empty() {
        return Err(RenderError::empty("bars", "hold no row or no series to draw"));
    }
    if let Some((label, v)) = rows.iter().find(|(_, v)| v.len() != series.len()) {
        return Err(RenderError::empty(
            "bars",
            &format!("{label}: {} values for {} series", v.len(), series.len()),
        ));
    }
    let max = rows
        .iter()
        .flat_map(|(_, v)| v.iter().copied().filter(|x| x.is_finite()))
        .fold(0.0, f64::max)
        .max(1e-9);
    let group_w = (series.len() as f64 * 7.0 + 8.0).max(24.0);
    let width = 110.0 + rows.len() as f64 * group_w;
    let height = 420.0;
    let chart = Chart {
        left: 70.0,
        top: 80.0,
        width: width - 100.0,
        height: 280.0,
        x_range: (0.0, rows.len() as f64),
        y_range: (0.0, max * 1.1),
    };
    let mut svg = Svg::new(width, height, "#FFFFFF");
    svg.text(width / 2.0, 30.0, 20.0, "#111111", Anchor::Middle, true, title);
    for (i, name) in series.iter().enumerate() {
        let x = 70.0 + i as f64 * 120.0;
        svg.rect(x, 48.0, 14.0, 14.0, BAR_COLORS[i % BAR_COLORS.len()], None, "legend");
        svg.text(x + 20.0, 60.0, 13.0, "#222222", Anchor::Start, false, name);
    }
    let bar_w = (chart.width / rows.len() as f64 - 6.0) / series.len() as f64;
    for (r, (label, values)) in rows.iter().enumerate() {
        let (gx, yb) = chart.px(r as f64, 0.0);
        for (i, v) in values.iter().enumerate().filter(|(_, v)| v.is_finite()) {
            let (_, yt) = chart.px(0.0, v.max(0.0));
            svg.rect(
                gx + 3.0 + i as f64 * bar_w,
                yt,
                bar_w,
                yb - yt,
                BAR_COLORS[i % BAR_COLORS.len()],
                None,
                "bar",
            );
        }
        svg.text(
            gx + chart.width / rows.len() as f64 / 2.0,
            yb + 18.0,
            13.0,
            "#111111",
            Anchor::Middle,
            true,
            label,
        );
    }
    let (x0, yb) = chart.px(0.0, 0.0);
    let (_, yt) = chart.px(0.0, chart.y_range.1);
    svg.line(x0, yb, x0 + chart.width, yb, "#888888", 1.0, None);
    svg.line(x0, yb, x0, yt, "#888888", 1.0, None);
    for t in ticks(0.0, chart.y_range.1, 6) {
        let (_, y) = chart.px(0.0, t);
        svg.line(x0 - 4.0, y, x0, y, "#888888", 1.0, None);
        svg.text(x0 - 8.0, y + 4.0, 12.0, "#333333", Anchor::End, false, &tick_label(t));
    }
    svg.text(x0, yt - 8.0, 13.0, "#222222", Anchor::Start, false, unit);
    Ok(svg.finish())
}

/// [`grouped_bars_svg`] as PNG bytes.
pub fn grouped_bars_png(
    rows: &[(String, Vec<f64>)],
    series: &[&str],
    title: &str,
    unit: &str,
) -> Result<Vec<u8>, RenderError> {
    crate::raster::svg_to_png(&grouped_bars_svg(rows, series, title, unit)?)
}

/// [`stacked_bars_svg`] as PNG bytes.
pub fn stacked_bars_png(rows: &[(String, Vec<(&str, f64)>)], title: &str) -> Result<Vec<u8>, RenderError> {
    crate::raster::svg_to_png(&stacked_bars_svg(rows, title)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grouped_bars_draw_one_bar_per_finite_value_and_refuse_ragged_rows() {
        let rows =
            vec![("E".to_string(), vec![20.7, 11.0, f64::NAN]), ("N".to_string(), vec![14.9, 9.1, 10.9])];
        let svg = grouped_bars_svg(&rows, &["1 FLS", "2 FLSs", "3 FLSs"], "t", "s").unwrap();
        assert_eq!(svg.matches("class=\"bar\"").count(), 5, "{svg}");
        assert!(grouped_bars_svg(&[("E".into(), vec![1.0])], &["a", "b"], "t", "s").is_err());
    }
}
