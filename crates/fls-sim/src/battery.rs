//! The 2S 650 mAh LiPo: open-circuit voltage from the state of charge, an internal resistance that
//! makes the voltage sag under load, and coulomb counting for the drain.
//!
//! Sources (also in `docs/simulator.md`): capacity, cell count and the 8.4 V / 6.6 V limits from
//! DESIGN §5 and `BATT_CAPACITY` / `MOT_BAT_VOLT_MAX` / `MOT_BAT_VOLT_MIN`; the resting-voltage curve
//! is the widely used LiPo state-of-charge table (4.20 V full … 3.27 V empty per cell); the internal
//! resistance is an assumption for a small high-rate pack (10 mΩ per cell including leads).

use serde::{Deserialize, Serialize};

/// Resting (open-circuit) voltage per cell at state of charge 0 %, 5 %, … 100 %.
const OCV_TABLE_V: [f64; 21] = [
    3.27, 3.61, 3.69, 3.71, 3.73, 3.75, 3.77, 3.79, 3.80, 3.82, 3.84, 3.85, 3.87, 3.91, 3.95, 3.98, 4.02,
    4.08, 4.11, 4.15, 4.20,
];

/// Fixed properties of the battery.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BatterySpec {
    /// Series cells. Default 2 (DESIGN §5, "2S").
    pub cells: u32,
    /// Capacity, A·h. Default 0.650 (`BATT_CAPACITY` 650 mAh).
    pub capacity_ah: f64,
    /// Internal resistance of the whole pack including leads and connector, Ω. Default 0.020
    /// (assumption: 10 mΩ per cell, typical of a fresh high-rate 650 mAh pack).
    pub resistance_ohm: f64,
}

impl Default for BatterySpec {
    fn default() -> Self {
        Self { cells: 2, capacity_ah: 0.650, resistance_ohm: 0.020 }
    }
}

/// Open-circuit voltage of one cell at a state of charge in [0, 1], V (piecewise linear table).
pub fn cell_ocv_v(soc: f64) -> f64 {
    let x = soc.clamp(0.0, 1.0) * 20.0;
    let i = (x.floor() as usize).min(19);
    let f = x - i as f64;
    OCV_TABLE_V[i] + f * (OCV_TABLE_V[i + 1] - OCV_TABLE_V[i])
}

/// The state of charge whose open-circuit voltage is `cell_v` (inverse of [`cell_ocv_v`]; clamps to
/// the table's range).
pub fn soc_from_cell_ocv(cell_v: f64) -> f64 {
    if cell_v <= OCV_TABLE_V[0] {
        return 0.0;
    }
    for i in 0..20 {
        let (lo, hi) = (OCV_TABLE_V[i], OCV_TABLE_V[i + 1]);
        if cell_v <= hi {
            return (i as f64 + (cell_v - lo) / (hi - lo)) / 20.0;
        }
    }
    1.0
}

/// The battery's changing state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    /// The pack.
    pub spec: BatterySpec,
    /// State of charge, 0–1.
    pub soc: f64,
    /// Current drawn in the last step, A.
    pub current_a: f64,
    /// Terminal voltage under that load, V.
    pub voltage_v: f64,
    /// Charge drawn since the start, A·h.
    pub drawn_ah: f64,
}

impl Battery {
    /// A battery whose resting voltage is `open_circuit_v` (for the whole pack).
    pub fn from_open_circuit_v(spec: BatterySpec, open_circuit_v: f64) -> Self {
        let soc = soc_from_cell_ocv(open_circuit_v / f64::from(spec.cells));
        let mut b = Self { spec, soc, current_a: 0.0, voltage_v: 0.0, drawn_ah: 0.0 };
        b.voltage_v = b.open_circuit_v();
        b
    }

    /// Resting (open-circuit) voltage of the pack now, V.
    pub fn open_circuit_v(&self) -> f64 {
        cell_ocv_v(self.soc) * f64::from(self.spec.cells)
    }

    /// Draws `power_w` for `dt_s`: the terminal voltage solves V = OCV − I·R with I = P/V (the
    /// higher root), so the sag grows with the load; returns the terminal voltage.
    pub fn draw(&mut self, power_w: f64, dt_s: f64) -> f64 {
        let ocv = self.open_circuit_v();
        let r = self.spec.resistance_ohm;
        let disc = ocv * ocv - 4.0 * power_w.max(0.0) * r;
        // Past the pack's maximum power the voltage collapses to OCV/2 (the matched-load point).
        let v = if disc > 0.0 { 0.5 * (ocv + disc.sqrt()) } else { 0.5 * ocv };
        let i = if r > 0.0 { (ocv - v) / r } else { power_w.max(0.0) / v.max(1e-6) };
        self.current_a = i;
        self.voltage_v = v;
        let dq = i * dt_s / 3600.0;
        self.drawn_ah += dq;
        self.soc = (self.soc - dq / self.spec.capacity_ah).max(0.0);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_round_trips_and_ends() {
        assert!((cell_ocv_v(1.0) - 4.2).abs() < 1e-12);
        assert!((cell_ocv_v(0.0) - 3.27).abs() < 1e-12);
        for v in [3.3, 3.7, 3.775, 3.9, 4.1] {
            assert!((cell_ocv_v(soc_from_cell_ocv(v)) - v).abs() < 1e-9, "{v}");
        }
        let full = Battery::from_open_circuit_v(BatterySpec::default(), 8.4);
        assert!((full.soc - 1.0).abs() < 1e-12);
    }

    #[test]
    fn voltage_sags_with_load_and_falls_with_charge() {
        let mut b = Battery::from_open_circuit_v(BatterySpec::default(), 8.4);
        let v_light = b.draw(5.0, 0.0);
        let v_heavy = b.draw(60.0, 0.0);
        assert!(v_heavy < v_light && v_light < 8.4);
        // 60 W for 60 s draws about 60/8.2 A for a minute ≈ 0.12 A·h.
        for _ in 0..600 {
            b.draw(60.0, 0.1);
        }
        assert!((b.drawn_ah - 0.122).abs() < 0.01, "{}", b.drawn_ah);
        assert!(b.open_circuit_v() < 8.3);
    }
}
