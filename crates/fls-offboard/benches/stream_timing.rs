//! Stream timing on loopback: `MavlinkVehicle` streams SET_POSITION_TARGET_LOCAL_NED at 30 Hz (the
//! mission runner's pattern: 120 Hz state ticks, setpoints due k·τ) and ODOMETRY at 120 Hz to a
//! TCP peer that timestamps each arrival. Prints rate error, inter-message jitter (|Δt − period|)
//! p50/p99/max and the drift of the last message against its due time.
//!
//! `cargo bench -p fls-offboard --bench stream_timing` (20 s; `FLS_BENCH_SECONDS` to change).
//!
//! A probe thread keeps its own 120 Hz schedule (sleep, then spin the last 0.5 ms) and records
//! every tick it serves more than 2 ms late: the process was not running then. The jitter is also
//! given over the gaps that overlap no such stall, which separates the link's own timing from the
//! machine's pauses (`scripts/bench-scheduler-pauses.py` shows those pause both vCPUs at once).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::net::TcpListener;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fls_core::vehicle::{NedSetpoint, Vehicle};
use fls_mavlink::ardupilot::MavMessage;
use fls_offboard::led::LogLed;
use fls_offboard::link::{FrameReader, Transport};
use fls_offboard::mavlink_vehicle::{LinkConfig, MavlinkVehicle, PositionSample, PositionSource};
use nalgebra::Point3;

struct Fresh;
impl PositionSource for Fresh {
    fn poll(&mut self) -> Option<PositionSample> {
        Some(PositionSample {
            position_ned_m: Point3::new(0.0, 0.0, -1.0),
            timestamp_s: None,
            velocity_ned_mps: None,
        })
    }
}

/// A stall the probe saw: it should have run at `due` and ran `late` later.
#[derive(Clone, Copy)]
struct Stall {
    due: Instant,
    late: Duration,
}

/// Keeps a 120 Hz schedule until `stop` and returns the ticks served more than 2 ms late.
fn probe(stop: Arc<AtomicBool>) -> Vec<Stall> {
    let (period, spin) = (Duration::from_secs_f64(1.0 / 120.0), Duration::from_micros(500));
    let start = Instant::now();
    let mut stalls = Vec::new();
    for k in 1u32.. {
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            break;
        }
        let due = start + period * k;
        if let Some(d) = due.checked_duration_since(Instant::now() + spin) {
            std::thread::sleep(d);
        }
        while Instant::now() < due {
            std::hint::spin_loop();
        }
        let late = Instant::now() - due;
        if late > Duration::from_millis(2) {
            stalls.push(Stall { due, late });
        }
    }
    stalls
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn report(name: &str, times: &[Instant], nominal_hz: f64, stalls: &[Stall]) {
    let period = 1.0 / nominal_hz;
    let span = (times[times.len() - 1] - times[0]).as_secs_f64();
    let rate = (times.len() - 1) as f64 / span;
    let gap_jitter = |w: &[Instant]| ((w[1] - w[0]).as_secs_f64() - period).abs() * 1000.0;
    let mut jitter: Vec<f64> = times.windows(2).map(gap_jitter).collect();
    jitter.sort_by(f64::total_cmp);
    // A gap overlaps a stall when the probe was stopped somewhere between one period before the
    // first message (the sender's wake-up) and the second message.
    let stalled = |w: &[Instant]| {
        let from = w[0].checked_sub(Duration::from_secs_f64(period)).unwrap_or(w[0]);
        stalls.iter().any(|s| s.due <= w[1] && s.due + s.late >= from)
    };
    let mut clean: Vec<f64> = times.windows(2).filter(|w| !stalled(w)).map(gap_jitter).collect();
    clean.sort_by(f64::total_cmp);
    let drift_ms = (span - (times.len() - 1) as f64 * period) * 1000.0;
    println!(
        "{name:<32} n {:>5}  rate {rate:8.3} Hz (nominal {nominal_hz}, error {:+.3} %)  jitter p50 {:.3} ms  p99 {:.3} ms  max {:.3} ms  drift over {span:.1} s {drift_ms:+.2} ms",
        times.len(),
        (rate / nominal_hz - 1.0) * 100.0,
        percentile(&jitter, 0.5),
        percentile(&jitter, 0.99),
        jitter[jitter.len() - 1],
    );
    if !clean.is_empty() {
        println!(
            "{:<32} {} of {} gaps overlap no probe stall: jitter p50 {:.3} ms  p99 {:.3} ms  max {:.3} ms",
            "",
            clean.len(),
            jitter.len(),
            percentile(&clean, 0.5),
            percentile(&clean, 0.99),
            clean[clean.len() - 1],
        );
    }
}

fn main() {
    let seconds: f64 = std::env::var("FLS_BENCH_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(20.0);
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let arrivals: Arc<Mutex<(Vec<Instant>, Vec<Instant>)>> = Arc::default();
    let a = arrivals.clone();
    std::thread::spawn(move || {
        let (s, _) = listener.accept().unwrap();
        let mut w = s.try_clone().unwrap();
        std::thread::spawn(move || {
            use std::io::Write;
            let hb = MavMessage::HEARTBEAT(fls_mavlink::ardupilot::HEARTBEAT_DATA {
                autopilot: fls_mavlink::ardupilot::MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
                ..Default::default()
            });
            let bytes = fls_offboard::link::encode(
                fls_mavlink::MavHeader { system_id: 1, component_id: 1, sequence: 0 },
                &hb,
            );
            while w.write_all(&bytes).is_ok() {
                std::thread::sleep(Duration::from_millis(500));
            }
        });
        let mut r = FrameReader::new(s);
        while let Ok((_, m)) = r.next_frame() {
            let now = Instant::now();
            let mut g = a.lock().unwrap();
            match m {
                MavMessage::SET_POSITION_TARGET_LOCAL_NED(_) => g.0.push(now),
                MavMessage::ODOMETRY(_) => g.1.push(now),
                _ => {}
            }
        }
    });
    let probe_stop = Arc::new(AtomicBool::new(false));
    let probe_thread = {
        let stop = probe_stop.clone();
        std::thread::spawn(move || probe(stop))
    };
    let stream = std::net::TcpStream::connect(addr).unwrap();
    stream.set_nodelay(true).unwrap();
    let transport = Transport { reader: Box::new(stream.try_clone().unwrap()), writer: Box::new(stream) };
    let stop = Arc::new(AtomicBool::new(false));
    let mut v = MavlinkVehicle::with_transport(
        transport,
        LinkConfig::default(),
        Some(Box::new(Fresh)),
        Box::new(LogLed::default()),
        None,
        stop.clone(),
    );
    let (tau, tick) = (1.0 / 30.0, 1.0 / 120.0);
    let (mut k_sp, mut k_tick) = (1u32, 1u32);
    let t0 = 0.5;
    let sp = NedSetpoint {
        position_m: Point3::new(0.0, 0.0, -1.0),
        velocity_mps: Default::default(),
        acceleration_mps2: None,
    };
    while f64::from(k_sp) * tau < seconds {
        let (due_sp, due_tick) = (t0 + f64::from(k_sp) * tau, t0 + f64::from(k_tick) * tick);
        if due_sp <= due_tick {
            v.wait_until(due_sp).unwrap();
            v.send_setpoint(&sp).unwrap();
            k_sp += 1;
        } else {
            v.wait_until(due_tick).unwrap();
            let _ = v.state();
            k_tick += 1;
        }
    }
    std::thread::sleep(Duration::from_millis(100));
    probe_stop.store(true, std::sync::atomic::Ordering::SeqCst);
    let stalls = probe_thread.join().unwrap();
    let g = arrivals.lock().unwrap();
    let worst = stalls.iter().map(|s| s.late).max().unwrap_or_default();
    println!(
        "stream timing on loopback TCP, {seconds} s; the probe was stalled > 2 ms {} times (worst {:.1} ms)",
        stalls.len(),
        worst.as_secs_f64() * 1000.0
    );
    report("SET_POSITION_TARGET_LOCAL_NED", &g.0, 30.0, &stalls);
    report("ODOMETRY", &g.1[1..], 120.0, &stalls);
    drop(g);
    stop.store(true, std::sync::atomic::Ordering::SeqCst);
    std::process::exit(0);
}
