//! `fls fly` with several vehicles (repeat `--connect` and `--trajectory`): the FLSs of one timed
//! plan (`fls illuminate --fls K`'s `fls-<i>/trajectory.json`) flown together over MAVLink by
//! `fls_offboard::fly_together`, logged per FLS in `<log>/fls-<i>/` with a fleet summary beside.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{Context, Result};
use fls_core::flight_log::FlightRow;
use fls_core::Trajectory;
use fls_mopl::fleet::{check_separation, ClosestApproach};
use fls_offboard::flight_record::{
    write_fleet_summary, write_flight_log, Ending, FleetMember, FlyRecord, LogFolder,
};
use fls_offboard::fly_together;
use fls_offboard::link::{Address, Tlog};
use fls_offboard::mavlink_vehicle::{LinkConfig, MavlinkVehicle, PositionSource, ShmSource};

use super::{
    apply_fc_tuning, check_feasible, exit_with, flight_volume, fls_limits, fly_levers, interrupt_on_signals,
    led_backend, mission_config, print_delta, read_checked_trajectory, restore_fc_tuning, unix_now_s,
    FlyArgs,
};
use crate::exit::bad_input;

/// Most vehicles one `fls fly` drives.
const MAX_VEHICLES: usize = 8;

/// One vehicle of the fleet: where it is, what it flies, where its positions come from.
struct Member {
    address: Address,
    connect: String,
    path: PathBuf,
    shm: Option<PathBuf>,
}

/// The vehicles, their trajectories (in the same order) and the timed plan's closest approach.
struct Fleet {
    members: Vec<Member>,
    trajectories: Vec<Trajectory>,
    closest: ClosestApproach,
}

/// Reads and checks every vehicle's trajectory, and the separation of the timed plan.
fn members(args: &FlyArgs) -> Result<Fleet> {
    let k = args.connect.len();
    if args.trajectory.len() != k {
        return Err(bad_input(format!(
            "--connect given {k} times but --trajectory {} times: one trajectory per vehicle, in the same order",
            args.trajectory.len()
        )));
    }
    if k > MAX_VEHICLES {
        return Err(bad_input(format!("--connect given {k} times: at most {MAX_VEHICLES} vehicles")));
    }
    let shms = fls_offboard::sources::PositionSpec::parse_fleet(
        &args.position_source,
        k,
        args.camera_config.is_some(),
    )
    .map_err(bad_input)?;
    let mission = mission_config(args)?;
    let (limits, volume) = (fls_limits(args)?, flight_volume(args));
    let mut out = Vec::with_capacity(k);
    let mut trajectories: Vec<Trajectory> = Vec::with_capacity(k);
    for ((connect, path), shm) in args.connect.iter().zip(&args.trajectory).zip(shms) {
        let address = Address::parse(connect).map_err(|e| bad_input(format!("--connect {connect}: {e}")))?;
        if out.iter().any(|m: &Member| &m.connect == connect) {
            return Err(bad_input(format!("--connect {connect} is given twice: one address per vehicle")));
        }
        let trajectory = read_checked_trajectory(path)?;
        let what = path.display().to_string();
        args.led_style.resolve(&mission.led, &what, &trajectory)?;
        check_feasible(&what, &trajectory, &limits, &volume)?;
        if let (Some(first), Some(first_t)) = (out.first(), trajectories.first()) {
            let (first, first_t): (&Member, &Trajectory) = (first, first_t);
            if (trajectory.fps - first_t.fps).abs() > 1e-9 {
                return Err(bad_input(format!(
                    "--trajectory {what}: {} Hz, but {} is {} Hz: the FLSs of one plan share one clock",
                    trajectory.fps,
                    first.path.display(),
                    first_t.fps
                )));
            }
        }
        out.push(Member { address, connect: connect.clone(), path: path.clone(), shm });
        trajectories.push(trajectory);
    }
    let closest = check_separation(&trajectories, &args.separation.rules())
        .map_err(|e| bad_input(format!("the trajectories flown together: {e}")))?;
    Ok(Fleet { members: out, trajectories, closest })
}

fn print_plan(fleet: &Fleet, args: &FlyArgs) {
    println!("plan for {} FLSs flown together (not connecting: --dry-run)", fleet.members.len());
    for (i, (m, t)) in fleet.members.iter().zip(&fleet.trajectories).enumerate() {
        let s = t.start_position;
        println!(
            "  FLS {}  {}  {}  {:.1} s a pass, lit {:.1} s; stands at north {:.2}, east {:.2} m (below its start); positions {}",
            i + 1,
            m.connect,
            m.path.display(),
            t.duration_s(),
            t.lit_duration_s(),
            s.y,
            s.x,
            m.shm.as_ref().map_or("none".to_string(), |p| format!("shm:{}", p.display()))
        );
    }
    let c = &fleet.closest;
    println!(
        "  separation         closest {:.3} m (FLS {} and {} at {:.2} s of a pass); rules: {} m, downwash {} × {} m",
        c.distance_m,
        c.drones.0,
        c.drones.1,
        c.t_s,
        args.separation.min_separation,
        args.separation.downwash_radius,
        args.separation.downwash_depth
    );
    println!("  passes             {}, each flying its return (they stay in step)", args.repeat);
    println!("  checks             speed, acceleration, flight volume and separation: ok");
}

/// Runs `fls fly` with several vehicles.
pub(super) fn run(args: &FlyArgs) -> Result<()> {
    let fleet = members(args)?;
    let members = &fleet.members;
    let k = members.len();
    let mission = fls_offboard::MissionConfig { last_pass_return: true, ..mission_config(args)? };
    if args.dry_run {
        print_plan(&fleet, args);
        return Ok(());
    }
    let interrupt = interrupt_on_signals()?;
    let log = LogFolder::open(args.log.as_deref())?;
    let epoch = Instant::now();
    let mut vehicles = Vec::with_capacity(k);
    for (i, m) in members.iter().enumerate() {
        let dir = log.dir.join(format!("fls-{}", i + 1));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let tlog = Some(Tlog::create(&dir.join("mavlink.tlog"))?);
        let source = m.shm.clone().map(|p| Box::new(ShmSource::new(p)) as Box<dyn PositionSource>);
        let config = LinkConfig { epoch: Some(epoch), ..LinkConfig::default() };
        match MavlinkVehicle::connect(&m.address, config, source, led_backend(&args.led)?, tlog) {
            Ok(v) => vehicles.push(v),
            Err(e) => {
                drop(vehicles);
                log.discard();
                return Err(e).with_context(|| format!("FLS {}: connecting to {}", i + 1, m.address));
            }
        }
    }
    for (i, v) in vehicles.iter_mut().enumerate() {
        eprintln!(
            "fls fly: FLS {}: connected to {}; waiting for heartbeat, origin, EKF",
            i + 1,
            members[i].address
        );
        v.prepare_interruptible(&interrupt)
            .with_context(|| format!("FLS {}: preparing the flight controller", i + 1))?;
    }
    let levers = fly_levers(&args.levers)?;
    let mut tunings = Vec::with_capacity(k);
    for (i, v) in vehicles.iter().enumerate() {
        match apply_fc_tuning(v, &levers, &format!("fls fly: FLS {}", i + 1)) {
            Ok(t) => tunings.push(t),
            Err(e) => {
                for (j, t) in tunings.iter().enumerate() {
                    restore_fc_tuning(&vehicles[j], t, &format!("fls fly: FLS {}", j + 1));
                }
                return Err(e.context(format!("FLS {}", i + 1)));
            }
        }
    }
    eprintln!("fls fly: {k} flight controllers ready; flying {} pass(es) together", args.repeat);
    let log_zero_s = epoch.elapsed().as_secs_f64();
    let start_unix_s = unix_now_s();
    let phases = Mutex::new(vec![None; k]);
    let observer = |i: usize, row: &FlightRow| {
        let mut phases = phases.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if phases[i] != Some(row.phase) {
            phases[i] = Some(row.phase);
            eprintln!(
                "fls fly: FLS {} {:7.2} s  {:<10} {}  {:.2} V",
                i + 1,
                row.t_s,
                row.phase.as_str(),
                row.mode,
                row.battery_v
            );
        }
    };
    let report =
        fly_together(&mut vehicles, &fleet.trajectories, &mission, log_zero_s, &interrupt, &observer);
    for (i, (v, t)) in vehicles.iter().zip(&tunings).enumerate() {
        restore_fc_tuning(v, t, &format!("fls fly: FLS {}", i + 1));
    }
    let report = report.context("flying")?;
    let mut closing = Vec::with_capacity(k);
    for (i, v) in vehicles.into_iter().enumerate() {
        let texts = v.statustexts();
        closing.push((texts, v.close().with_context(|| format!("FLS {}: closing the link", i + 1))));
    }
    let names = levers.names();
    for (i, ((r, t), tuning)) in report.reports.iter().zip(&fleet.trajectories).zip(tunings).enumerate() {
        let dir = log.dir.join(format!("fls-{}", i + 1));
        let record = FlyRecord { levers: names.clone(), tuning, start_unix_s };
        let summary = write_flight_log(&dir, r, t, &closing[i].0, &record)?;
        print_delta(&format!("fls fly: FLS {}", i + 1), &summary, &dir);
    }
    let named: Vec<FleetMember> = members
        .iter()
        .map(|m| FleetMember { connect: m.connect.clone(), trajectory: m.path.display().to_string() })
        .collect();
    write_fleet_summary(&log.dir, &report, &named, start_unix_s)?;
    for (_, closed) in closing {
        closed?;
    }
    exit_with(Ending::of_fleet(&report))
}
