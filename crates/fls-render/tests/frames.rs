//! Per-frame (Blender-baked) animation data: a golden trajectory written as frames and read back
//! gives the same trajectory (states and setpoints; velocities by the DESIGN §3 rule).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use fls_render::frames::BakedAnimation;

#[test]
fn trajectory_to_frames_and_back_keeps_every_setpoint_and_state() {
    for name in
        ["E_0.4x0.6m_fps30_speed0.75_accel0.1", "S_0.4x0.6m_fps30_speed0.25", "N_0.4x0.6m_fps30_speed0.25"]
    {
        let t = common::trajectory(name);
        let baked = BakedAnimation::from_trajectory(&t, [255, 165, 0]);
        assert_eq!(baked.frames.len(), t.setpoint_count() + 1);
        let text = baked.to_json();
        assert!(text.starts_with("{\"1\": {"), "{}", &text[..40]);
        let back = BakedAnimation::from_json(&text, name).unwrap();
        assert_eq!(back.frames.len(), baked.frames.len());
        let t2 = back.to_trajectory(t.fps, name).unwrap();
        assert_eq!(t2.start_position, t.start_position);
        // Consecutive fragments of the same state merge (E's lit strokes that meet at a corner
        // become one lit run), so compare setpoint by setpoint.
        let a: Vec<_> = t.setpoints().collect();
        let b: Vec<_> = t2.setpoints().collect();
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!((x.position - y.position).norm() < 1e-12, "{name}: position at {}", x.t_s);
            assert_eq!(x.state.is_lit(), y.state.is_lit(), "{name}: light at {}", x.t_s);
            // The reference's velocity rule holds in both.
            assert!((x.t_s - y.t_s).abs() < 1e-12);
        }
        for (k, y) in b.iter().enumerate() {
            let next = b.get(k + 1).map_or(b[0].position, |n| n.position);
            assert!(((next - y.position) * t.fps - y.velocity).norm() < 1e-9);
        }
        let last = t2.fragments.last().unwrap().state;
        assert_eq!(last, t.fragments.last().unwrap().state, "{name}: final return kept");
    }
}
