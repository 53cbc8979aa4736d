//! Starting a simulated FLS for a flight of an experiment.

use fls_sim::{CameraLocalization, CameraLoopConfig, CameraLoopStats, SimConfig, SimVehicle};

use crate::error::{Result, StepContext};

/// The camera loop's counters, shared with its thread.
pub(crate) type CameraStats = std::sync::Arc<std::sync::Mutex<CameraLoopStats>>;

/// A fresh simulated FLS: localized by the camera loop of `camera` (with a handle on its counters)
/// or by the simulator's own localization model.
pub(crate) fn start_vehicle(
    sim: SimConfig,
    camera: Option<&CameraLoopConfig>,
) -> Result<(SimVehicle, Option<CameraStats>)> {
    let starting = || "starting the simulator".to_string();
    match camera {
        None => Ok((SimVehicle::new(sim).step(starting)?, None)),
        Some(config) => {
            let mut camera = CameraLocalization::new(config.clone(), sim.seed)
                .step(|| "starting the camera loop".into())?;
            let stats = camera.stats_handle();
            Ok((SimVehicle::with_source(sim, Box::new(camera)).step(starting)?, Some(stats)))
        }
    }
}
