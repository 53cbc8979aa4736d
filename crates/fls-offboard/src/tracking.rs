//! The tracking levers of the fls pipeline (docs/notes/accuracy.md): a dark rehearsal pass before
//! the measured passes, a per-axis lead identified on it, the full last pass, learning across passes,
//! an offboard outer position loop, the FLS's tuning of the flight controller's position controller
//! ([`FLS_POSITION_TUNING`]), and the lever names of `--levers` ([`Levers`]).
//!
//! With position + velocity + acceleration setpoints ArduCopter's cascade follows a smooth path
//! closely but late, and not equally late on every axis: the horizontal loops act through the lean
//! angle (attitude input shaping, `ATC_INPUT_TC`), the vertical one through the throttle (2 Hz
//! throttle filter). Unequal lags turn a circle into a tilted ellipse. Sending each axis's setpoint
//! that much *earlier* — the plan at t + L_axis — puts the vehicle on the plan at t. L is measured on
//! the vehicle, from its own estimated positions (which the real drone has too): during the rehearsal
//! the plan is streamed unchanged, and L per axis is the delay that best maps the plan onto the
//! estimate (least squares over a 2.5 ms grid, refined by a parabola through the best three).

use fls_core::flight_log::FlightRow;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// Longest lead searched, s.
pub const MAX_LEAD_S: f64 = 0.6;
/// Most negative lead searched, s (an axis that runs ahead of the plan is held back).
pub const MIN_LEAD_S: f64 = -0.2;
/// Search step, s.
const LEAD_STEP_S: f64 = 0.0025;

/// How the measured passes are led.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", tag = "mode")]
pub enum Lead {
    /// No lead: the plan as it is (the paper's pipeline).
    #[default]
    None,
    /// A fixed lead, s: horizontal (letter x and y) and vertical (letter z).
    Fixed {
        /// Horizontal lead, s.
        horizontal_s: f64,
        /// Vertical lead, s.
        vertical_s: f64,
    },
    /// Identified from the rehearsal pass (needs `rehearsal`).
    Identify,
}

/// The tracking levers of a mission.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct TrackingConfig {
    /// Fly the trajectory once with the LED off before the measured passes, so the first measured
    /// pass starts at speed and the lead can be identified. Default false.
    pub rehearsal: bool,
    /// The lead of the measured passes. Default none.
    pub lead: Lead,
    /// Fly the last pass's RETURN fragments too (DESIGN §5 skips them). Δ_Traj aligns the flown
    /// samples' centroid with the setpoints'; when the last pass skips its return the flown samples
    /// hold the return twice to the other fragments' three times and the centroids part, by up to
    /// 24 mm (U) — an error that even a perfect tracker shows. Default false (the paper's mission).
    pub full_last_pass: bool,
    /// An outer position loop on the offboard computer over the measured passes (not the rehearsal):
    /// each setpoint is moved by kp·e + ki·∫e, e = plan − estimate (letter frame), limited to
    /// `limit_m`. It raises the low-frequency gain against slow air currents, which the flight
    /// controller's own position loop (`PSC_POSXY_P`) leaves. `None`: off (default).
    pub outer: Option<OuterLoop>,
    /// Learning across passes (iterative learning control, needs `rehearsal`): the rehearsal is
    /// flown twice — the second time with the lead — and after it and after every measured pass each
    /// setpoint is moved by the smoothed error the estimate showed there (plan − estimate at the
    /// setpoint's due time), so a repeating error shrinks pass by pass. Default false.
    pub learn: bool,
}

/// The FLS's tuning of ArduCopter's horizontal position controller (lever `gains`). What is left of
/// the error once the feed-forward and the lead have removed the controller's lag is the indoor air
/// currents' push and the localizer's noise (docs/notes/accuracy.md, attribution); the position and
/// velocity loops reject the push in proportion to their gains. The drone's file flies
/// `PSC_POSXY_P 1.5`, `PSC_VELXY_P 2`, `PSC_VELXY_D 0.5`; these stay inside ArduCopter's documented
/// ranges (0.5–2, 0.1–6, 0–1) and about halve the air currents' share, in the simulator, with the
/// camera loop and on ArduCopter SITL (measured in the notes). They are ArduCopter parameters the
/// flight controller applies at once: `fls fly` sets them with PARAM_SET before arming and puts the
/// old values back after landing. On a new airframe check them with a step response first
/// (docs/simulator.md).
pub const FLS_POSITION_TUNING: [(&str, f64); 3] =
    [("PSC_POSXY_P", 2.0), ("PSC_VELXY_P", 6.0), ("PSC_VELXY_D", 1.0)];

/// The fls pipeline's levers by name (`--levers`): planner-side `ff` (acceleration feed-forward),
/// `smooth` (a tangent return for constant-speed letters) and `even` (constant-speed strokes
/// sampled evenly along their length), the tracking levers `fullpass`, `rehearsal`, `lead`,
/// `learn` and `outer`, and `gains`, the flight controller's position tuning
/// ([`FLS_POSITION_TUNING`]) (docs/notes/accuracy.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Levers {
    /// Acceleration feed-forward in the setpoints.
    pub feed_forward: bool,
    /// A return tangent to the strokes it joins (constant-speed letters).
    pub smooth_return: bool,
    /// Constant-speed strokes sampled evenly along their length (the paper's setpoint count).
    pub even_spacing: bool,
    /// The last pass flies its return too.
    pub full_last_pass: bool,
    /// One dark pass before the measured ones.
    pub rehearsal: bool,
    /// A per-axis lead identified on the rehearsal.
    pub lead: bool,
    /// The offboard outer position loop (kp 1).
    pub outer: bool,
    /// Learning across passes (needs `rehearsal`).
    pub learn: bool,
    /// The FLS's position-controller tuning on the flight controller.
    pub gains: bool,
}

impl Levers {
    /// The fls pipeline's default: every lever but `outer` (which feeds the camera's noise and
    /// latency back and makes camera-loop flights worse, docs/notes/accuracy.md).
    pub const DEFAULT: &'static str = "ff,smooth,even,fullpass,rehearsal,lead,gains";

    const NAMES: [&'static str; 9] =
        ["ff", "smooth", "even", "fullpass", "rehearsal", "lead", "learn", "outer", "gains"];

    /// What each lever of [`Self::NAMES`] does, in the same order, for `--levers` help.
    const WHAT: [&'static str; 9] = [
        "acceleration feed-forward",
        "a return tangent to the strokes, constant-speed letters",
        "constant-speed strokes sampled evenly along their length, same number of setpoints",
        "the last pass flies its return too",
        "one dark pass first",
        "per-axis lead identified on the rehearsal; needs `rehearsal`",
        "learning across passes; needs `rehearsal`",
        "an offboard outer position loop, kp 1",
        "the FLS's stiffer horizontal position-controller gains on the flight controller",
    ];

    /// The levers in words for `--levers` help. `for_flight` (`fls fly`) leaves out the planner's
    /// own (`ff`, `smooth`, `even`), which a flight takes from its trajectory file, and says how the
    /// gains reach the flight controller (PARAM_SET, put back after landing); otherwise (`fls
    /// illuminate`) the gains are set over the simulator's `--params`.
    pub fn help(for_flight: bool) -> String {
        let tuning: Vec<String> = FLS_POSITION_TUNING.iter().map(|(name, v)| format!("{name} {v}")).collect();
        let how = if for_flight {
            "set with PARAM_SET before arming and put back after landing"
        } else {
            "over --params"
        };
        let levers: Vec<String> = Self::NAMES
            .iter()
            .zip(Self::WHAT)
            .skip(if for_flight { 3 } else { 0 })
            .map(|(name, what)| match *name {
                "gains" => format!("`gains` ({what}: {}, {how})", tuning.join(", ")),
                _ => format!("`{name}` ({what})"),
            })
            .collect();
        format!("comma-separated from {}, or `none`", levers.join(", "))
    }

    fn flags(&mut self) -> [&mut bool; 9] {
        [
            &mut self.feed_forward,
            &mut self.smooth_return,
            &mut self.even_spacing,
            &mut self.full_last_pass,
            &mut self.rehearsal,
            &mut self.lead,
            &mut self.learn,
            &mut self.outer,
            &mut self.gains,
        ]
    }

    /// Parses a comma-separated list (`none` for none).
    ///
    /// # Errors
    /// A message naming an unknown lever, or `lead` without `rehearsal`.
    pub fn parse(list: &str) -> Result<Self, String> {
        let mut l = Self::default();
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            if item == "none" {
                continue;
            }
            let Some(i) = Self::NAMES.iter().position(|n| *n == item) else {
                return Err(format!("unknown lever {item:?} (expected {} or none)", Self::NAMES.join(", ")));
            };
            *l.flags()[i] = true;
        }
        if (l.lead || l.learn) && !l.rehearsal {
            return Err("`lead` and `learn` start on the rehearsal: add `rehearsal`".into());
        }
        Ok(l)
    }

    /// Parses the levers a flight takes (`fls fly --levers`): the planner's (`ff`, `smooth`,
    /// `even`) are refused, since they come with the trajectory file.
    ///
    /// # Errors
    /// As [`Levers::parse`], or a message naming the planner levers; each begins with `list`.
    pub fn parse_flight(list: &str) -> Result<Self, String> {
        let levers = Self::parse(list).map_err(|e| format!("{list}: {e}"))?;
        if levers.feed_forward || levers.smooth_return || levers.even_spacing {
            return Err(format!(
                "{list}: `ff`, `smooth` and `even` are planner levers; they come with the trajectory file (fls plan)"
            ));
        }
        Ok(levers)
    }

    /// The names of the levers that are on, in the canonical order.
    pub fn names(&self) -> Vec<String> {
        let on = [
            self.feed_forward,
            self.smooth_return,
            self.even_spacing,
            self.full_last_pass,
            self.rehearsal,
            self.lead,
            self.learn,
            self.outer,
            self.gains,
        ];
        Self::NAMES.iter().zip(on).filter(|(_, on)| *on).map(|(n, _)| n.to_string()).collect()
    }

    /// The flight-controller parameters the levers set: [`FLS_POSITION_TUNING`] with `gains`,
    /// none without.
    pub fn fc_params(&self) -> &'static [(&'static str, f64)] {
        if self.gains {
            &FLS_POSITION_TUNING
        } else {
            &[]
        }
    }

    /// The mission side of the levers.
    pub fn tracking(&self) -> TrackingConfig {
        TrackingConfig {
            rehearsal: self.rehearsal,
            lead: if self.lead { Lead::Identify } else { Lead::None },
            full_last_pass: self.full_last_pass,
            outer: self.outer.then_some(OuterLoop { kp: 1.0, ki: 0.0, limit_m: 0.05 }),
            learn: self.learn,
        }
    }
}

/// Iterative learning across passes: per setpoint a correction, updated after each pass by
/// `LEARN_GAIN` × the error averaged over ±`LEARN_HALF_WINDOW` setpoints (the noise and the gusts
/// do not repeat, the shape errors do), each component limited to `LEARN_LIMIT_M`.
#[derive(Debug, Clone, PartialEq)]
pub struct Learning {
    corrections: Vec<Vector3<f64>>,
}

/// Fraction of the observed error corrected per pass.
pub const LEARN_GAIN: f64 = 0.6;
/// Half width of the error's moving average, setpoints (±5 = ±0.17 s at 30 Hz).
pub const LEARN_HALF_WINDOW: usize = 5;
/// Largest correction per axis, m.
pub const LEARN_LIMIT_M: f64 = 0.05;

impl Learning {
    /// No correction yet for a pass of `n` setpoints.
    pub fn new(n: usize) -> Self {
        Self { corrections: vec![Vector3::zeros(); n] }
    }

    /// The correction of setpoint `j` of a pass (zero past the end).
    pub fn correction(&self, j: usize) -> Vector3<f64> {
        self.corrections.get(j).copied().unwrap_or_else(Vector3::zeros)
    }

    /// The correction of setpoint `j` with its rate of change and acceleration (central
    /// differences over setpoints τ apart), so the flight controller's feed-forward carries it
    /// instead of its slow position loop.
    pub fn kinematics(&self, j: usize, tau_s: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let u = |k: isize| if k < 0 { self.correction(0) } else { self.correction(k as usize) };
        let k = j as isize;
        let (a, b, c) = (u(k - 1), u(k), u(k + 1));
        (b, (c - a) / (2.0 * tau_s), (c - 2.0 * b + a) / (tau_s * tau_s))
    }

    /// Learns from one pass: `errors[j]` = plan − estimate at setpoint j's due time (`None` where
    /// no estimate was logged); a shorter pass (the last one without its return) updates its part.
    pub fn update(&mut self, errors: &[Option<Vector3<f64>>]) {
        let n = errors.len().min(self.corrections.len());
        let smoothed: Vec<Option<Vector3<f64>>> = (0..n)
            .map(|j| {
                let window = &errors[j.saturating_sub(LEARN_HALF_WINDOW)..(j + LEARN_HALF_WINDOW + 1).min(n)];
                let (sum, count) =
                    window.iter().flatten().fold((Vector3::zeros(), 0usize), |(s, c), e| (s + e, c + 1));
                (count > 0).then(|| sum / count as f64)
            })
            .collect();
        for (c, e) in self.corrections.iter_mut().zip(smoothed) {
            if let Some(e) = e {
                *c = (*c + e * LEARN_GAIN).map(|v| v.clamp(-LEARN_LIMIT_M, LEARN_LIMIT_M));
            }
        }
    }
}

/// Gains of the offboard outer position loop ([`TrackingConfig::outer`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OuterLoop {
    /// Proportional gain (m of correction per m of error).
    pub kp: f64,
    /// Integral gain, 1/s.
    pub ki: f64,
    /// Largest correction, m.
    pub limit_m: f64,
}

/// The state of the outer loop.
#[derive(Debug, Clone, Copy, Default)]
pub struct OuterState {
    integral: Vector3<f64>,
}

impl OuterState {
    /// The correction for error `e` (plan − estimate, m) after `dt_s`.
    pub fn correct(&mut self, gains: &OuterLoop, e: Vector3<f64>, dt_s: f64) -> Vector3<f64> {
        let lim = gains.limit_m;
        self.integral += e * (gains.ki * dt_s);
        self.integral = self.integral.map(|v| v.clamp(-lim, lim));
        (e * gains.kp + self.integral).map(|v| v.clamp(-lim, lim))
    }
}

/// The leads a mission flew with, s (reported in the mission report).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxisLead {
    /// Horizontal lead (letter x and y), s.
    pub horizontal_s: f64,
    /// Vertical lead (letter z), s.
    pub vertical_s: f64,
}

impl AxisLead {
    /// No lead.
    pub const ZERO: Self = Self { horizontal_s: 0.0, vertical_s: 0.0 };

    fn of_axis(&self, axis: usize) -> f64 {
        if axis == 2 {
            self.vertical_s
        } else {
            self.horizontal_s
        }
    }
}

/// The intended position at each row: the logged setpoint in effect, made continuous (on each
/// setpoint when it takes effect, straight towards the next).
fn intended(rows: &[FlightRow]) -> Vec<[f64; 3]> {
    fls_metric::ideal_tracker_rows(rows).iter().map(|r| [r.x_m, r.y_m, r.z_m]).collect()
}

/// Linear interpolation of `values` (one per row, rows `dt` apart) at fractional row `x`.
fn at(values: &[f64], x: f64) -> Option<f64> {
    if x < 0.0 {
        return None;
    }
    let i = x.floor() as usize;
    let f = x - i as f64;
    match (values.get(i), values.get(i + 1)) {
        (Some(a), Some(b)) => Some(a + (b - a) * f),
        (Some(a), None) if f == 0.0 => Some(*a),
        _ => None,
    }
}

/// The lag of one axis: the delay L ∈ [MIN_LEAD_S, MAX_LEAD_S] minimising Σ (est(t) − plan(t − L))² over the
/// rows (evenly spaced `dt_s` apart). `None` when the plan does not move on this axis (under 2 cm
/// of travel) or there are too few rows.
fn axis_lag(plan: &[f64], est: &[f64], dt_s: f64) -> Option<f64> {
    let travel = plan.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>();
    if plan.len() < 20 || travel < 0.02 {
        return None;
    }
    let cost = |lag: f64| -> f64 {
        let shift = lag / dt_s;
        let mut sum = 0.0;
        let mut n = 0usize;
        for (i, e) in est.iter().enumerate() {
            if let Some(p) = at(plan, i as f64 - shift) {
                sum += (e - p) * (e - p);
                n += 1;
            }
        }
        if n == 0 {
            f64::INFINITY
        } else {
            sum / n as f64
        }
    };
    let steps = ((MAX_LEAD_S - MIN_LEAD_S) / LEAD_STEP_S).round() as usize;
    let costs: Vec<f64> = (0..=steps).map(|k| cost(MIN_LEAD_S + k as f64 * LEAD_STEP_S)).collect();
    let (best, _) = costs.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1))?;
    let mut lag = MIN_LEAD_S + best as f64 * LEAD_STEP_S;
    if best > 0 && best < steps {
        let (a, b, c) = (costs[best - 1], costs[best], costs[best + 1]);
        let denom = a - 2.0 * b + c;
        if denom > 0.0 {
            lag += 0.5 * (a - c) / denom * LEAD_STEP_S;
        }
    }
    Some(lag.clamp(MIN_LEAD_S, MAX_LEAD_S))
}

/// Identifies the lead from rows logged while the plan was streamed unchanged (evenly spaced, the
/// log rate): the lag of the estimate behind the intended position, horizontal from letter x (the
/// letter plane's horizontal axis), vertical from z. An axis that does not move gets the other's lag.
pub fn identify_lead(rows: &[FlightRow]) -> Option<AxisLead> {
    if rows.len() < 2 {
        return None;
    }
    let dt = (rows[rows.len() - 1].t_s - rows[0].t_s) / (rows.len() - 1) as f64;
    let plan = intended(rows);
    let axis = |k: usize| -> (Vec<f64>, Vec<f64>) {
        let est: Vec<f64> = rows.iter().map(|r| [r.est_x_m, r.est_y_m, r.est_z_m][k]).collect();
        (plan.iter().map(|p| p[k]).collect(), est)
    };
    let (px, ex) = axis(0);
    let (pz, ez) = axis(2);
    let h = axis_lag(&px, &ex, dt);
    let v = axis_lag(&pz, &ez, dt);
    match (h, v) {
        (Some(h), Some(v)) => Some(AxisLead { horizontal_s: h, vertical_s: v }),
        (Some(h), None) => Some(AxisLead { horizontal_s: h, vertical_s: h }),
        (None, Some(v)) => Some(AxisLead { horizontal_s: v, vertical_s: v }),
        (None, None) => None,
    }
}

/// A setpoint's position, velocity and (optional) acceleration, letter frame.
pub type Kinematics = (Point3<f64>, Vector3<f64>, Option<Vector3<f64>>);

/// A setpoint stream sampled per axis at a time offset: `points[k]` is due at `(k + 1)·τ`; between
/// two points the values are interpolated linearly; past the last point the stream holds its last
/// position at rest (velocity and acceleration 0); before the first it is the first.
pub struct Timeline<'a> {
    /// Positions, velocities and (optional) accelerations, one per setpoint.
    pub points: &'a [Kinematics],
    /// τ, s.
    pub tau_s: f64,
}

impl Timeline<'_> {
    /// Point `k` with axis `i` taken `lead(i)·ramp` seconds later. With no lead this is exactly
    /// `points[k]`.
    pub fn led(
        &self,
        k: usize,
        lead: &AxisLead,
        ramp: f64,
    ) -> (Point3<f64>, Vector3<f64>, Option<Vector3<f64>>) {
        let n = self.points.len();
        let mut out = self.points[k.min(n.saturating_sub(1))];
        for axis in 0..3 {
            let shift = lead.of_axis(axis) * ramp / self.tau_s;
            if shift == 0.0 {
                continue;
            }
            let x = k as f64 + shift;
            let (p, v, a) = if x <= 0.0 {
                let q = &self.points[0];
                (q.0[axis], q.1[axis], q.2.map_or(0.0, |a| a[axis]))
            } else if x >= (n - 1) as f64 {
                (self.points[n - 1].0[axis], 0.0, 0.0)
            } else {
                let i = x.floor() as usize;
                let f = x - i as f64;
                let (q0, q1) = (&self.points[i], &self.points[i + 1]);
                let lerp = |u: f64, w: f64| u + (w - u) * f;
                (
                    lerp(q0.0[axis], q1.0[axis]),
                    lerp(q0.1[axis], q1.1[axis]),
                    lerp(q0.2.map_or(0.0, |a| a[axis]), q1.2.map_or(0.0, |a| a[axis])),
                )
            };
            out.0[axis] = p;
            out.1[axis] = v;
            if let Some(acc) = out.2.as_mut() {
                acc[axis] = a;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fls_core::flight_log::Phase;

    /// Rows at 120 Hz of a setpoint stream at 30 Hz (a sine on x, a slower one on z) and an estimate
    /// that follows it `lag_h` / `lag_v` late.
    fn rows(lag_h: f64, lag_v: f64) -> Vec<FlightRow> {
        let plan = |t: f64| [0.2 * (2.0 * t).sin(), 0.0, 0.3 + 0.2 * (1.3 * t).cos()];
        (0..1200)
            .map(|i| {
                let t = i as f64 / 120.0;
                let ts = (t * 30.0).floor() / 30.0; // the setpoint in effect
                let sp = plan(ts);
                let eh = plan(t - lag_h);
                let ev = plan(t - lag_v);
                let mut r = FlightRow::at(t, Point3::new(eh[0], 0.0, ev[2]), Phase::Rehearsal);
                (r.sp_x_m, r.sp_y_m, r.sp_z_m) = (sp[0], sp[1], sp[2]);
                (r.est_x_m, r.est_y_m, r.est_z_m) = (eh[0], 0.0, ev[2]);
                r
            })
            .collect()
    }

    #[test]
    fn levers_parse_print_and_refuse() {
        let l = Levers::parse(Levers::DEFAULT).unwrap();
        assert_eq!(l.names(), ["ff", "smooth", "even", "fullpass", "rehearsal", "lead", "gains"]);
        assert_eq!(l.fc_params(), FLS_POSITION_TUNING);
        assert!(Levers::parse("ff").unwrap().fc_params().is_empty());
        assert!(!l.outer && l.tracking().rehearsal && l.tracking().lead == Lead::Identify);
        assert_eq!(Levers::parse("none").unwrap(), Levers::default());
        assert!(Levers::parse("ff,warp").unwrap_err().contains("warp"));
        assert!(Levers::parse("lead").unwrap_err().contains("rehearsal"));
        assert_eq!(Levers::parse("outer").unwrap().tracking().outer.unwrap().kp, 1.0);
    }

    #[test]
    fn the_help_names_every_lever_once_and_the_tuning_it_sets() {
        let all = Levers::help(false);
        for name in Levers::NAMES {
            assert_eq!(all.matches(&format!("`{name}` (")).count(), 1, "{name}: {all}");
        }
        assert!(all.contains("PSC_POSXY_P 2, PSC_VELXY_P 6, PSC_VELXY_D 1, over --params)"), "{all}");
        let flight = Levers::help(true);
        assert!(flight.contains("PSC_VELXY_D 1, set with PARAM_SET"), "{flight}");
        assert!(
            !flight.contains("`ff`") && flight.starts_with("comma-separated from `fullpass`"),
            "{flight}"
        );
    }

    #[test]
    fn a_flight_takes_the_tracking_levers_only() {
        let l = Levers::parse_flight("fullpass,rehearsal,lead,gains").unwrap();
        assert!(l.rehearsal && l.gains && !l.feed_forward);
        for planner in ["ff", "rehearsal,smooth", "even"] {
            let e = Levers::parse_flight(planner).unwrap_err();
            assert!(e.starts_with(&format!("{planner}: ")) && e.contains("planner levers"), "{e}");
        }
        assert!(Levers::parse_flight("warp").unwrap_err().starts_with("warp: unknown lever"));
    }

    #[test]
    fn learning_takes_a_share_of_the_smoothed_error_and_is_limited() {
        let mut l = Learning::new(30);
        let e = Vector3::new(0.01, 0.0, -0.02);
        l.update(&vec![Some(e); 20]);
        assert!((l.correction(10) - e * LEARN_GAIN).norm() < 1e-12);
        assert_eq!(l.correction(25), Vector3::zeros(), "beyond the shorter pass: untouched");
        assert_eq!(l.correction(99), Vector3::zeros());
        // An isolated spike is averaged over the window.
        let mut l = Learning::new(30);
        let mut errs = vec![Some(Vector3::zeros()); 30];
        errs[15] = Some(Vector3::new(0.11, 0.0, 0.0));
        l.update(&errs);
        assert!((l.correction(15).x - 0.11 / 11.0 * LEARN_GAIN).abs() < 1e-12);
        // Missing estimates are skipped, and the correction saturates.
        let mut l = Learning::new(3);
        for _ in 0..50 {
            l.update(&[None, Some(Vector3::new(1.0, 0.0, 0.0)), None]);
        }
        assert_eq!(l.correction(1).x, LEARN_LIMIT_M);
    }

    #[test]
    fn the_lag_of_each_axis_is_found() {
        let lead = identify_lead(&rows(0.12, 0.21)).unwrap();
        // The ideal tracker reaches each setpoint when the next takes effect: τ/2 of apparent lag
        // on a staircase sampled at 30 Hz is not there, the interpolation removes it.
        assert!((lead.horizontal_s - 0.12).abs() < 0.01, "{lead:?}");
        assert!((lead.vertical_s - 0.21).abs() < 0.01, "{lead:?}");
    }

    #[test]
    fn a_still_plan_gives_no_lead() {
        let mut r = rows(0.1, 0.1);
        for row in &mut r {
            (row.sp_x_m, row.sp_z_m) = (0.0, 0.3);
        }
        assert_eq!(identify_lead(&r), None);
        assert_eq!(identify_lead(&r[..1]), None);
    }

    #[test]
    fn the_timeline_leads_each_axis_and_holds_at_the_end() {
        let pts: Vec<_> = (1..=10)
            .map(|k| {
                let t = k as f64 * 0.1;
                (Point3::new(t, 0.0, -t), Vector3::new(1.0, 0.0, -1.0), Some(Vector3::zeros()))
            })
            .collect();
        let tl = Timeline { points: &pts, tau_s: 0.1 };
        let lead = AxisLead { horizontal_s: 0.05, vertical_s: 0.2 };
        // Point 4 is due at 0.5 s.
        let (p, v, a) = tl.led(4, &lead, 1.0);
        assert!((p.x - 0.55).abs() < 1e-12 && (p.z + 0.7).abs() < 1e-12, "{p}");
        assert_eq!(v, Vector3::new(1.0, 0.0, -1.0));
        assert_eq!(a, Some(Vector3::zeros()));
        // Half the lead at ramp 0.5; none at 0, exactly the point.
        assert!((tl.led(4, &lead, 0.5).0.z + 0.6).abs() < 1e-12);
        assert_eq!(tl.led(4, &lead, 0.0), pts[4]);
        assert_eq!(tl.led(4, &AxisLead::ZERO, 1.0), pts[4]);
        // Past the end: the last point, at rest.
        let (p, v, _) = tl.led(8, &lead, 1.0);
        assert!((p.z + 1.0).abs() < 1e-12 && v.z == 0.0 && (p.x - 0.95).abs() < 1e-12, "{p}");
    }
}
