//! The light of a trajectory or a flight styled per fragment (an LED plan's colour and brightness):
//! what `fls export long-exposure --led-plan` draws.

use fls_core::flight_log::{row_fragments, FlightRow, Phase};
use fls_core::vehicle::LedCommand;
use fls_core::Trajectory;
use nalgebra::Point3;

use crate::error::RenderError;

/// The trajectory's light: `start_position` in the first fragment's style, then every setpoint in
/// its fragment's. `style` gives a fragment's command (`None`: the fragment is unknown).
pub fn trajectory_light_styled(
    trajectory: &Trajectory,
    style: &dyn Fn(Option<usize>) -> LedCommand,
) -> Vec<(Point3<f64>, LedCommand)> {
    std::iter::once((trajectory.start_position, style(Some(0))))
        .chain(trajectory.setpoints().map(|sp| (sp.position, style(Some(sp.fragment)))))
        .collect()
}

/// A flight's light, each row in the style of the fragment whose setpoint it logs and lit only
/// where its `led` is 1; `pass` 0 takes every pass. The log must be of `trajectory` (≥ 99 % of its
/// trajectory-phase rows log one of its setpoints, to 1 mm: the log prints setpoints to
/// round-trip precision, and a few matches at corners shared by two letters are not enough).
pub fn flight_light_styled(
    rows: &[FlightRow],
    trajectory: &Trajectory,
    style: &dyn Fn(Option<usize>) -> LedCommand,
    pass: u32,
) -> Result<Vec<(Point3<f64>, LedCommand)>, RenderError> {
    let fragments = row_fragments(rows, trajectory, 1e-3);
    let in_trajectory = rows.iter().filter(|r| r.phase == Phase::Trajectory).count();
    let matched = fragments.iter().filter(|f| f.is_some()).count();
    if in_trajectory == 0 || (matched as f64) < 0.99 * in_trajectory as f64 {
        return Err(RenderError::NotThisTrajectory { matched, in_trajectory });
    }
    let light: Vec<_> = rows
        .iter()
        .zip(&fragments)
        .filter(|(r, f)| f.is_some() && (pass == 0 || r.pass == pass))
        .map(|(r, &f)| (r.position(), if r.led != 0 { style(f) } else { LedCommand::OFF }))
        .collect();
    if light.is_empty() {
        return Err(RenderError::EmptyPass { pass });
    }
    Ok(light)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn fixture(name: &str) -> Trajectory {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name);
        Trajectory::read_file(&path).unwrap()
    }

    /// A log that flew `t` exactly: one trajectory-phase row per setpoint, LED as the fragment says.
    fn flown(t: &Trajectory, pass: u32) -> Vec<FlightRow> {
        t.setpoints()
            .map(|sp| FlightRow {
                t_s: sp.t_s,
                x_m: sp.position.x,
                y_m: sp.position.y,
                z_m: sp.position.z,
                est_x_m: sp.position.x,
                est_y_m: sp.position.y,
                est_z_m: sp.position.z,
                sp_x_m: sp.position.x,
                sp_y_m: sp.position.y,
                sp_z_m: sp.position.z,
                led: u8::from(sp.state.is_lit()),
                battery_v: 8.0,
                mode: "GUIDED".into(),
                phase: Phase::Trajectory,
                pass,
            })
            .collect()
    }

    #[test]
    fn each_sample_takes_its_fragments_style_and_a_foreign_log_is_refused() {
        let n = fixture("N_0.4x0.6m_fps30_speed0.25.json");
        let red = LedCommand { on: true, rgb: [255, 0, 0], brightness: 1.0 };
        let style = |f: Option<usize>| if f == Some(1) { red } else { LedCommand::OFF };
        let light = trajectory_light_styled(&n, &style);
        assert_eq!(light.len(), n.setpoint_count() + 1);
        assert!(light.iter().any(|(_, c)| *c == red) && light.iter().any(|(_, c)| *c == LedCommand::OFF));
        let rows = flown(&n, 1);
        let from_log = flight_light_styled(&rows, &n, &style, 1).unwrap();
        assert_eq!(from_log.len(), rows.len());
        assert!(matches!(flight_light_styled(&rows, &n, &style, 2), Err(RenderError::EmptyPass { pass: 2 })));
        let o = fixture("O_0.4x0.6m_fps30_speed0.25.json");
        assert!(matches!(
            flight_light_styled(&flown(&o, 1), &n, &style, 1),
            Err(RenderError::NotThisTrajectory { .. })
        ));
    }
}
