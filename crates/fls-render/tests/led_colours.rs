//! Long exposures in the LED's colour and brightness per fragment: a letter lit in two colours shows
//! both, each on its own strokes, and a dimmed stroke is dimmer.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use fls_core::vehicle::LedCommand;
use fls_core::Trajectory;
use fls_render::exposure::{
    flight_light, flight_light_led, long_exposure, long_exposure_led, trajectory_light,
};
use fls_render::LongExposureOptions;
use nalgebra::Point3;

const RED: LedCommand = LedCommand { on: true, rgb: [255, 0, 0], brightness: 1.0 };
const BLUE: LedCommand = LedCommand { on: true, rgb: [0, 0, 255], brightness: 1.0 };
const DIM_RED: LedCommand = LedCommand { on: true, rgb: [255, 0, 0], brightness: 0.4 };

/// The trajectory's light samples (start, then every setpoint) with `style[i]` for fragment i.
fn styled(t: &Trajectory, style: &[LedCommand]) -> Vec<(Point3<f64>, LedCommand)> {
    let mut out = vec![(t.start_position, style[0])];
    for (f, frag) in t.fragments.iter().enumerate() {
        out.extend(frag.positions.iter().map(|p| (*p, style[f])));
    }
    out
}

/// The pixels at the middle fifth of fragment `f`'s setpoints (away from the joints with others).
fn middle_pixels(t: &Trajectory, f: usize, e: &fls_render::exposure::LongExposure) -> Vec<[u8; 3]> {
    let ps = &t.fragments[f].positions;
    let n = ps.len();
    ps[2 * n / 5..3 * n / 5]
        .iter()
        .map(|p| {
            let (x, y) = e.map.px(p);
            let c = e.pixmap.pixel(x.round() as u32, y.round() as u32).unwrap();
            [c.red(), c.green(), c.blue()]
        })
        .collect()
}

#[test]
fn a_two_colour_letter_shows_both_colours_on_their_own_strokes() {
    // E: LIT, LIT, LIT, DARK, LIT, RETURN. Red, blue, dim red, off, blue, off.
    let t = common::trajectory("E_0.4x0.6m_fps30_speed0.75_accel0.1");
    let states: Vec<bool> = t.fragments.iter().map(|f| f.state.is_lit()).collect();
    assert_eq!(states, [true, true, true, false, true, false]);
    let style = [RED, BLUE, DIM_RED, LedCommand::OFF, BLUE, LedCommand::OFF];
    let opts = LongExposureOptions::default();
    let e = long_exposure_led(&styled(&t, &style), &opts).unwrap();

    // A colour dominates when its channel is bright and more than twice either other channel.
    let dominant = |c: &[u8; 3], k: usize| {
        let others = (0..3).filter(|&j| j != k).map(|j| u16::from(c[j])).max().unwrap_or(0);
        c[k] >= 90 && u16::from(c[k]) > 2 * others
    };
    let red_ish = |c: &[u8; 3]| dominant(c, 0);
    let blue_ish = |c: &[u8; 3]| dominant(c, 2);
    for (f, want) in [(0, "red"), (1, "blue"), (2, "red"), (4, "blue")] {
        let px = middle_pixels(&t, f, &e);
        let ok = px.iter().filter(|c| if want == "red" { red_ish(c) } else { blue_ish(c) }).count();
        assert!(ok * 10 >= px.len() * 9, "fragment {f}: only {ok}/{} pixels {want}: {px:?}", px.len());
    }
    // The dim stroke (brightness 0.4) is dimmer than the full one. At the core the light adds up to
    // the core (255) plus the glow at its edge (glow_strength 0.5 × 255), 383 — clipped to 255 at
    // full brightness, 0.4 × 383 ≈ 153 at 0.4: exposure is linear in brightness until it saturates.
    let peak = |f: usize| {
        let px = middle_pixels(&t, f, &e);
        px.iter().map(|c| f64::from(c[0])).sum::<f64>() / px.len() as f64
    };
    let (full, dim) = (peak(0), peak(2));
    assert!(full >= 230.0 && (135.0..=170.0).contains(&dim), "full {full}, dim {dim}");
    // Both colours over the whole picture, in quantity, and nothing on the dark diagonal.
    let pixels: Vec<[u8; 3]> = e.pixmap.pixels().iter().map(|c| [c.red(), c.green(), c.blue()]).collect();
    let (reds, blues) =
        (pixels.iter().filter(|c| red_ish(c)).count(), pixels.iter().filter(|c| blue_ish(c)).count());
    assert!(reds > 1000 && blues > 1000, "{reds} red, {blues} blue pixels");
    for c in middle_pixels(&t, 3, &e) {
        assert!(c.iter().all(|&v| v < 10), "light on the dark fragment: {c:?}");
    }
}

#[test]
fn the_on_off_form_is_the_styled_form_in_the_options_colour() {
    // Regression guard: `long_exposure` draws exactly what `long_exposure_led` draws with every lit
    // sample in `opts.color` at full brightness.
    let t = common::trajectory("N_0.4x0.6m_fps30_speed0.75_accel0.1");
    let opts = LongExposureOptions::default();
    let plain = long_exposure(&trajectory_light(&t), &opts).unwrap();
    let on = LedCommand { on: true, rgb: opts.color, brightness: 1.0 };
    let styled = styled(&t, &[on, on, on, LedCommand::OFF]);
    assert_eq!(long_exposure_led(&styled, &opts).unwrap().pixmap.data(), plain.pixmap.data());
    let bad = vec![(Point3::origin(), LedCommand { brightness: 1.5, ..RED }); 2];
    assert!(long_exposure_led(&bad, &opts).unwrap_err().to_string().contains("points[0].brightness"));
}

#[test]
fn flight_light_takes_the_rows_commands_where_the_led_was_on() {
    let t = common::trajectory("N_0.4x0.6m_fps30_speed0.75_accel0.1");
    let rows = common::synthetic_flight(&t, 2, 0.0);
    // A command that changes halfway through pass 1; rows with `led` 0 stay off whatever it says.
    let half = rows.iter().position(|r| r.pass == 1).unwrap() + 500;
    let leds: Vec<LedCommand> = (0..rows.len()).map(|i| if i < half { RED } else { BLUE }).collect();
    let light = flight_light_led(&rows, &leds, Some(1)).unwrap();
    let plain = flight_light(&rows, Some(1));
    assert_eq!(light.len(), plain.len());
    let first = rows.iter().position(|r| r.pass == 1).unwrap();
    for (k, ((p, cmd), (q, on))) in light.iter().zip(&plain).enumerate() {
        assert_eq!(p, q);
        let want = match (*on, first + k < half) {
            (false, _) => LedCommand::OFF,
            (true, true) => RED,
            (true, false) => BLUE,
        };
        assert_eq!(*cmd, want, "sample {k}");
    }
    assert!(light.iter().any(|(_, c)| *c == RED) && light.iter().any(|(_, c)| *c == BLUE));
    let e = flight_light_led(&rows, &leds[1..], None).unwrap_err().to_string();
    assert!(e.contains("leds"), "{e}");
}
