//! Stream timing on loopback: `MavlinkVehicle` streams SET_POSITION_TARGET_LOCAL_NED at 30 Hz (the
//! mission runner's pattern: 120 Hz state ticks, setpoints due k·τ) and ODOMETRY at 120 Hz to a
//! TCP peer that timestamps each arrival. Prints rate error, inter-message jitter (|Δt − period|)
//! p50/p99/max and the drift of the last message against its due time.
//!
//! `cargo bench -p fls-offboard --bench stream_timing` (20 s; `FLS_BENCH_SECONDS` to change).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::net::TcpListener;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fls_core::vehicle::{NedSetpoint, Vehicle};
use fls_offboard::led::LogLed;
use fls_offboard::link::{FrameReader, Transport};
use fls_offboard::mavlink_vehicle::{LinkConfig, MavlinkVehicle, PositionSample, PositionSource};
use mavlink::ardupilotmega::MavMessage;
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

fn report(name: &str, times: &[Instant], nominal_hz: f64) {
    let period = 1.0 / nominal_hz;
    let span = (times[times.len() - 1] - times[0]).as_secs_f64();
    let rate = (times.len() - 1) as f64 / span;
    let mut jitter: Vec<f64> =
        times.windows(2).map(|w| ((w[1] - w[0]).as_secs_f64() - period).abs() * 1000.0).collect();
    jitter.sort_by(f64::total_cmp);
    let q = |p: f64| jitter[((jitter.len() - 1) as f64 * p).round() as usize];
    let drift_ms = (span - (times.len() - 1) as f64 * period) * 1000.0;
    println!(
        "{name:<32} n {:>5}  rate {rate:8.3} Hz (nominal {nominal_hz}, error {:+.3} %)  jitter p50 {:.3} ms  p99 {:.3} ms  max {:.3} ms  drift over {span:.1} s {drift_ms:+.2} ms",
        times.len(),
        (rate / nominal_hz - 1.0) * 100.0,
        q(0.5),
        q(0.99),
        jitter[jitter.len() - 1],
    );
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
            let hb = MavMessage::HEARTBEAT(mavlink::ardupilotmega::HEARTBEAT_DATA {
                autopilot: mavlink::ardupilotmega::MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
                ..Default::default()
            });
            let bytes = fls_offboard::link::encode(
                mavlink::MavHeader { system_id: 1, component_id: 1, sequence: 0 },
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
    let sp = NedSetpoint { position_m: Point3::new(0.0, 0.0, -1.0), velocity_mps: Default::default() };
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
    let g = arrivals.lock().unwrap();
    println!("stream timing on loopback TCP, {seconds} s");
    report("SET_POSITION_TARGET_LOCAL_NED", &g.0, 30.0);
    report("ODOMETRY", &g.1[1..], 120.0);
    drop(g);
    stop.store(true, std::sync::atomic::Ordering::SeqCst);
    std::process::exit(0);
}
