//! The error type of `fls-lab`.

/// What stops an experiment. A flight that a failsafe ended is not an error: it is in the run's
/// table ([`crate::RunOutcome::ending`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LabError {
    /// The request cannot be flown as asked: a setting, a file or a combination of settings (the
    /// text names the flag or field and the value).
    #[error("{0}")]
    BadInput(String),
    /// A step of the experiment failed; `what` says which step, `source` why.
    #[error("{what}")]
    Step {
        /// The step, e.g. `flying N` or `writing runs/…/N/summary.json`.
        what: String,
        /// Why it failed.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// Something the experiment needs did not come out, e.g. a flight that logged no trajectory.
    #[error("{0}")]
    Failed(String),
    /// A file or folder could not be read or written.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// fls-core: a file format or a parameter.
    #[error(transparent)]
    Core(#[from] fls_core::CoreError),
    /// fls-mopl: planning.
    #[error(transparent)]
    Plan(#[from] fls_mopl::PlanError),
    /// fls-metric: measuring.
    #[error(transparent)]
    Metric(#[from] fls_metric::MetricError),
    /// fls-offboard: the mission.
    #[error(transparent)]
    Offboard(#[from] fls_offboard::OffboardError),
    /// fls-sim: the simulator.
    #[error(transparent)]
    Sim(#[from] fls_sim::SimError),
    /// fls-render: pictures.
    #[error(transparent)]
    Render(#[from] fls_render::RenderError),
    /// fls-legibility: reading the long exposure.
    #[error(transparent)]
    Legibility(#[from] fls_legibility::LegibilityError),
    /// JSON encoding.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

impl LabError {
    /// Whether the error is about the request (the CLI exits with 2).
    pub fn is_bad_input(&self) -> bool {
        match self {
            LabError::BadInput(_) => true,
            LabError::Core(e) => e.is_bad_input(),
            LabError::Render(e) => e.is_bad_input(),
            LabError::Legibility(e) => e.is_bad_input(),
            LabError::Step { source, .. } => {
                source.downcast_ref::<LabError>().is_some_and(LabError::is_bad_input)
            }
            _ => false,
        }
    }

    /// A bad-input error with `message`.
    pub fn bad_input(message: impl Into<String>) -> Self {
        LabError::BadInput(message.into())
    }
}

/// `fls-lab`'s result.
pub type Result<T, E = LabError> = std::result::Result<T, E>;

/// Names the step a fallible call belongs to, as [`LabError::Step`].
pub trait StepContext<T> {
    /// On error, wraps it in a step described by `what()`.
    fn step(self, what: impl FnOnce() -> String) -> Result<T>;
}

impl<T, E: Into<LabError>> StepContext<T> for std::result::Result<T, E> {
    fn step(self, what: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| LabError::Step { what: what(), source: Box::new(e.into()) })
    }
}
