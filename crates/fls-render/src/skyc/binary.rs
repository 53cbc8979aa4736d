//! What a show costs on the drone: the size of each drone's part in Skybrush's binary show format
//! (`.skyb`, which the server builds per drone at upload) and in a Crazyflie's trajectory memory,
//! so that `.skyc` export can refuse a show that would fail at upload; and fewer, longer segments
//! when a show must be small.
//!
//! The sizes follow the encoding as skybrush-server (`flockwave/server/show/formats.py`,
//! `trajectory.py`) and libskybrush (`include/skybrush/trajectory.h`) define it; we checked them
//! byte for byte against the server's own encoder on our shows (tests/fixtures/skybrush/README.md):
//!
//! - coordinates are stored as i16 in units of `scale` mm, truncated toward zero, where `scale`
//!   = ⌈(⌈1000·max |coordinate|⌉ + 1) / 32768⌉ (1 up to 32.767 m);
//! - a trajectory block's body is 1 byte (scale) + 8 (the start: x, y, z, yaw) + its segments;
//!   a straight segment is 1 flag byte + a u16 duration in ms + 2 bytes for each axis whose stored
//!   value changes (3–9 bytes); a segment over 65 s is split into ⌊d / 65⌋ + 1 equal pieces;
//! - a light block's body is the light program's bytecode;
//! - a `.skyb` is 10 bytes of header plus each block with its 3-byte header; a block's body may
//!   be at most 65,535 bytes;
//! - a Crazyflie stores 4 bytes of CRC, 8 of start point, the segments and a 3-byte end marker in
//!   its trajectory memory of 4 KiB, and takes scale 1 only.

use serde::Serialize;

use super::{encode_light_program, ShowDrone};

/// The largest body of one block of a `.skyb` (its length is a u16).
pub const MAX_BLOCK_BYTES: usize = 65_535;

/// A Crazyflie's trajectory memory (`TRAJECTORY_MEMORY_SIZE` of its firmware).
pub const CRAZYFLIE_TRAJECTORY_MEMORY_BYTES: usize = 4096;

/// The longest straight segment the encoder stores unsplit, s.
const MAX_SEGMENT_S: f64 = 65.0;

/// One drone's show as the drone receives it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct EncodedSizes {
    /// mm per stored unit (1 for shows within ±32.767 m).
    pub scale: u32,
    /// Segments of the trajectory as stored.
    pub segments: usize,
    /// The trajectory block's body, bytes (≤ [`MAX_BLOCK_BYTES`]).
    pub trajectory_block_bytes: usize,
    /// The light block's body, bytes (≤ [`MAX_BLOCK_BYTES`]).
    pub light_block_bytes: usize,
    /// The whole `.skyb`, bytes.
    pub skyb_bytes: usize,
    /// What a Crazyflie keeps in its trajectory memory, bytes (≤
    /// [`CRAZYFLIE_TRAJECTORY_MEMORY_BYTES`] to fly there).
    pub crazyflie_trajectory_bytes: usize,
}

/// The sizes of `drone`'s trajectory and light program in the binary show format.
pub fn encoded_sizes(drone: &ShowDrone) -> EncodedSizes {
    let max_abs = drone.points.iter().flat_map(|(_, p)| p.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
    let scale = (((max_abs * 1000.0).ceil() + 1.0) / 32768.0).ceil().max(1.0);
    let stored = |v: f64| (v * 1000.0 / scale).trunc() as i64;
    let mut segments = 0usize;
    let mut segment_bytes = 0usize;
    for w in drone.points.windows(2) {
        let ((t0, a), (t1, b)) = (w[0], w[1]);
        let dt = t1 - t0;
        let pieces = if dt > MAX_SEGMENT_S { (dt / MAX_SEGMENT_S).floor() as usize + 1 } else { 1 };
        for k in 0..pieces {
            let at = |s: f64, axis: usize| a[axis] + (b[axis] - a[axis]) * s;
            let (s0, s1) = (k as f64 / pieces as f64, (k + 1) as f64 / pieces as f64);
            let moving = (0..3).filter(|&axis| stored(at(s0, axis)) != stored(at(s1, axis))).count();
            segments += 1;
            segment_bytes += 3 + 2 * moving;
        }
    }
    let trajectory_block_bytes = 1 + 8 + segment_bytes;
    let light_block_bytes = encode_light_program(&drone.lights).len();
    EncodedSizes {
        scale: scale as u32,
        segments,
        trajectory_block_bytes,
        light_block_bytes,
        skyb_bytes: 10 + 3 + trajectory_block_bytes + 3 + light_block_bytes,
        crazyflie_trajectory_bytes: 4 + 8 + segment_bytes + 3,
    }
}

/// Fewer, longer straight segments: drops keyframes while every dropped one stays within
/// `tolerance_m` of where the straight segment over it puts the drone *at its time* (a drone
/// follows the path in time, so a point on the line but at another moment would not do). Keeps the
/// first and last keyframe and every time unchanged (whole milliseconds), and no segment longer
/// than 60 s. Greedy: from each kept keyframe, the segment reaches as far as the tolerance allows.
pub fn simplify_keyframes(points: &[(f64, [f64; 3])], tolerance_m: f64) -> Vec<(f64, [f64; 3])> {
    if points.len() <= 2 || tolerance_m <= 0.0 {
        return points.to_vec();
    }
    let fits = |i: usize, j: usize| {
        let ((ti, pi), (tj, pj)) = (points[i], points[j]);
        tj - ti <= 60.0
            && points[i + 1..j].iter().all(|(t, p)| {
                let s = (t - ti) / (tj - ti);
                let d2: f64 = (0..3).map(|k| (pi[k] + (pj[k] - pi[k]) * s - p[k]).powi(2)).sum();
                d2 <= tolerance_m * tolerance_m
            })
    };
    let mut kept = vec![points[0]];
    let mut i = 0;
    while i + 1 < points.len() {
        let mut j = i + 1;
        while j + 1 < points.len() && fits(i, j + 1) {
            j += 1;
        }
        kept.push(points[j]);
        i = j;
    }
    kept
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_constant_speed_line_becomes_one_segment_and_a_corner_stays() {
        let line: Vec<(f64, [f64; 3])> =
            (0..=30).map(|k| (k as f64 / 30.0, [k as f64 * 0.01, 0.0, 1.0])).collect();
        assert_eq!(simplify_keyframes(&line, 0.001), vec![line[0], line[30]]);
        let mut corner = line.clone();
        corner.extend((1..=30).map(|k| (1.0 + k as f64 / 30.0, [0.3, k as f64 * 0.01, 1.0])));
        let s = simplify_keyframes(&corner, 0.001);
        assert_eq!(s, vec![corner[0], corner[30], corner[60]]);
        // A slow-down on the same line is motion in time: it stays.
        let mut slow = line.clone();
        slow[15].1[0] = 0.10;
        assert!(simplify_keyframes(&slow, 0.001).len() > 2);
    }

    #[test]
    fn sizes_count_only_the_axes_that_move() {
        let drone = ShowDrone {
            name: "d".into(),
            home: [0.0; 3],
            land_at: [0.0; 3],
            // Up (z moves), hover (nothing moves), sideways (x and y move).
            points: vec![
                (0.0, [0.0, 0.0, 0.0]),
                (1.0, [0.0, 0.0, 1.0]),
                (2.0, [0.0, 0.0, 1.0]),
                (3.0, [0.5, 0.5, 1.0]),
            ],
            lights: Vec::new(),
        };
        let s = encoded_sizes(&drone);
        assert_eq!((s.scale, s.segments), (1, 3));
        assert_eq!(s.trajectory_block_bytes, 1 + 8 + 5 + 3 + 7);
        assert_eq!(s.light_block_bytes, 1, "an empty program is its end byte");
        assert_eq!(s.crazyflie_trajectory_bytes, 4 + 8 + 15 + 3);
        // 100 s of hover is two pieces; 40 m away needs scale 2.
        let far = ShowDrone { points: vec![(0.0, [40.0, 0.0, 1.0]), (100.0, [40.0, 0.0, 1.0])], ..drone };
        let s = encoded_sizes(&far);
        assert_eq!((s.scale, s.segments), (2, 2));
    }
}
