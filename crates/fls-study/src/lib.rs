//! The human-subject study of fls (paper §4.2): designs, the web app and its store, the statistics.
//!
//! - [`design`]: Latin squares (the paper's cyclic square, Williams designs) and how participants
//!   are assigned a sequence (round-robin or seeded random, recorded).
//! - [`stats`]: chi-square tests (with Yates' correction), one-way ANOVA, Tukey's HSD and the
//!   studentized range distribution they need, matching `scipy.stats`.
//! - [`analysis`]: acceptance rules for answers and the paper's tables (per letter, per sequence,
//!   subjects by number of correct letters), the tests above, and SVG box plots.
//! - [`config`]: a study's configuration ([`StudyConfig`]; the paper's is the default) and
//!   [`stimulus`]: what the page animates (trajectories, flight logs, videos).
//! - [`store`]: the SQLite store ([`Store`], WAL, every acknowledged answer committed) and
//!   [`server`]: the axum web app (participant pages, JSON API, admin pages).
//!
//! ```
//! use fls_study::analysis::{analyze, Acceptance, ResponseRow};
//! let row = |p: &str, pos: u32, l: &str, a: &str| ResponseRow {
//!     participant_id: p.into(), sequence: "NO".into(), position: pos, letter: l.into(),
//!     answer: a.into(), confidence: 4, duration_ms: 30_000, condition: String::new(),
//! };
//! let rows = vec![row("a", 0, "N", "n"), row("a", 1, "O", "circle")];
//! let report = analyze(&rows, &Acceptance::default());
//! assert_eq!(report.letters["N"].detected, 1);
//! assert_eq!(report.letters["O"].detected, 0);
//! ```
//!
//! Library code here never prints or exits; errors are [`StudyError`]. Among the fls crates it
//! depends on `fls-core` (reading trajectories), and on `fls-render` and `fls-legibility` for the
//! machine's reading of each stimulus on the admin pages ([`legibility`]); the statistics are pure
//! functions.
#![deny(missing_docs)]

pub mod analysis;
pub mod config;
pub mod design;
pub mod error;
pub mod legibility;
mod report_html;
pub mod report_text;
pub mod runs;
pub mod server;
pub mod stats;
pub mod stimulus;
pub mod store;

pub use config::StudyConfig;
pub use error::StudyError;
pub use store::Store;
