//! The error type of `fls-metric`.

/// Everything that can go wrong computing Δ_Traj.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MetricError {
    /// No flown samples were selected (e.g. no row with `phase == trajectory`, or an empty window).
    #[error("no flown samples selected ({selection})")]
    NoFlownSamples {
        /// Which samples were asked for, e.g. `phase == trajectory, t_s in [10, 20]`.
        selection: String,
    },
    /// The trajectory side holds no points (e.g. a trajectory without lit fragments, for the lit form).
    #[error("the trajectory holds no points to compare with ({selection})")]
    NoTrajectoryPoints {
        /// Which points were asked for, e.g. `lit fragments`.
        selection: String,
    },
    /// A coordinate is NaN or infinite.
    #[error("{what}[{index}] holds a non-finite coordinate {value}")]
    NonFinite {
        /// `flown` or `trajectory`.
        what: &'static str,
        /// Index of the offending point.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A time window whose bounds are not finite or not in order.
    #[error("window {t0_s}:{t1_s}: {problem}")]
    InvalidWindow {
        /// Start of the window, s.
        t0_s: f64,
        /// End of the window, s.
        t1_s: f64,
        /// What is wrong.
        problem: String,
    },
    /// A time window written as text (`T0:T1`) that does not read as two numbers of seconds; the
    /// problem quotes the text.
    #[error("{problem}")]
    WindowText {
        /// What is wrong, quoting the text.
        problem: String,
    },
    /// A flight log could not be read or recognised.
    #[error("{what}: {message}")]
    BadLog {
        /// The file (or description) that was read.
        what: String,
        /// What is wrong, naming the field and value where known.
        message: String,
    },
}
