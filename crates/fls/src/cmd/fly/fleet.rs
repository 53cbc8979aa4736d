//! `fls fly` with several vehicles (repeat `--connect` and `--trajectory`): the FLSs of one timed
//! plan (`fls illuminate --fls K`'s `fls-<i>/trajectory.json`) flown together over MAVLink by
//! `fls_offboard::sortie`, logged per FLS in `<log>/fls-<i>/` with a fleet summary beside.

use std::path::PathBuf;

use anyhow::Result;
use fls_core::Trajectory;
use fls_mopl::fleet::{check_separation, ClosestApproach};
use fls_offboard::fleet::vehicle_addresses;
use fls_offboard::flight_record::LogFolder;
use fls_offboard::link::Address;
use fls_offboard::mavlink_vehicle::{PositionSource, ShmSource};
use fls_offboard::preflight::{fleet_plan_text, FleetMemberPlan};
use fls_offboard::sortie::Craft;

use super::{check_feasible, fls_limits, fly, led_backend, mission_config, read_checked_trajectory, FlyArgs};
use crate::exit::bad_input;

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
    let addresses = vehicle_addresses(&args.connect, args.trajectory.len()).map_err(bad_input)?;
    let k = addresses.len();
    let shms = fls_offboard::sources::PositionSpec::parse_fleet(
        &args.position_source,
        k,
        args.camera_config.is_some(),
    )
    .map_err(bad_input)?;
    let mission = mission_config(args)?;
    let (limits, volume) = (fls_limits(args)?, args.volume.volume());
    let mut out = Vec::with_capacity(k);
    let mut trajectories: Vec<Trajectory> = Vec::with_capacity(k);
    for (((connect, address), path), shm) in
        args.connect.iter().zip(addresses).zip(&args.trajectory).zip(shms)
    {
        let trajectory = read_checked_trajectory(path)?;
        let what = path.display().to_string();
        args.led_style.resolve(&mission.led, &what, &trajectory)?;
        check_feasible(&what, &trajectory, &limits, &volume)?;
        out.push(Member { address, connect: connect.clone(), path: path.clone(), shm });
        trajectories.push(trajectory);
    }
    let names: Vec<String> = out.iter().map(|m| m.path.display().to_string()).collect();
    fls_offboard::fleet::check_one_clock(&names, &trajectories)
        .map_err(|e| bad_input(format!("--trajectory {e}")))?;
    let closest = check_separation(&trajectories, &args.separation.rules())
        .map_err(|e| bad_input(format!("the trajectories flown together: {e}")))?;
    Ok(Fleet { members: out, trajectories, closest })
}

fn print_plan(fleet: &Fleet, args: &FlyArgs) {
    let members: Vec<FleetMemberPlan> = fleet
        .members
        .iter()
        .zip(&fleet.trajectories)
        .map(|(m, trajectory)| FleetMemberPlan {
            connect: &m.connect,
            trajectory_name: m.path.display().to_string(),
            trajectory,
            source: m.shm.as_ref().map_or("none".to_string(), |p| format!("shm:{}", p.display())),
        })
        .collect();
    let separation = fleet.closest.describe(&args.separation.rules());
    print!("{}", fleet_plan_text(&members, &separation, args.repeat));
}

/// Runs `fls fly` with several vehicles.
pub(super) fn run(args: &FlyArgs) -> Result<()> {
    let fleet = members(args)?;
    let mission = mission_config(args)?;
    if args.dry_run {
        print_plan(&fleet, args);
        return Ok(());
    }
    let mut crafts = Vec::with_capacity(fleet.members.len());
    for (m, trajectory) in fleet.members.into_iter().zip(fleet.trajectories) {
        let link = super::link_plan(args, &m.address, &trajectory, m.shm.is_some())?;
        crafts.push(Craft {
            link,
            connect: m.connect,
            address: m.address,
            trajectory_name: m.path.display().to_string(),
            trajectory,
            source: m.shm.map(|p| Box::new(ShmSource::new(p)) as Box<dyn PositionSource>),
            camera: None,
            led: led_backend(&args.led)?,
        });
    }
    fly(args, &mission, LogFolder::open(args.log.as_deref())?, crafts)
}
