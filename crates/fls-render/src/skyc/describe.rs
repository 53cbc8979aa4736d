//! What a written show holds, in words (`fls export skyc` prints it).

use super::{ShowStats, CRAZYFLIE_TRAJECTORY_MEMORY_BYTES, MAX_BLOCK_BYTES};

impl ShowStats {
    /// Two lines: the show's figures against the limits, and its size on the drone (`crazyflie`:
    /// whether the Crazyflie's memory was checked).
    pub fn describe(&self, output: &str, drones: usize, crazyflie: bool) -> String {
        format!(
            "wrote {output} ({drones} drone{}): {:.1} s; max speed {:.2} m/s horizontal, {:.2} m/s vertical; max acceleration {:.2} m/s²; altitude ≤ {:.2} m, ≥ {:.2} m while lit\n  on the drone: up to {} keyframes, {} bytes of trajectory in Skybrush's binary format (≤ {MAX_BLOCK_BYTES}), {} in a Crazyflie's memory (≤ {CRAZYFLIE_TRAJECTORY_MEMORY_BYTES}{})\n",
            if drones == 1 { "" } else { "s" },
            self.duration_s,
            self.max_speed_xy_mps,
            self.max_speed_z_mps,
            self.max_accel_mps2,
            self.max_altitude_m,
            self.min_lit_altitude_m,
            self.max_keyframes,
            self.max_trajectory_block_bytes,
            self.max_crazyflie_trajectory_bytes,
            if crazyflie { "" } else { "; --crazyflie checks it" }
        )
    }
}
