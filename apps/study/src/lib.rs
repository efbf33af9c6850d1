//! The study: suspension frames → frictional-contact networks → persistence (open and periodic
//! conventions) → averages, sweeps, figures and the boundary study.

pub mod analysis;
pub mod archive;
pub mod convert;
pub mod fabric;
pub mod lock;
pub mod network;
pub mod paired;
pub mod plot;
pub mod points;
pub mod presets;
pub mod report;
pub mod rheology;
pub mod simulator;
pub mod slurm;
pub mod source;
pub mod stats;
pub mod sweep;
pub mod synthetic;
pub mod tradeoff;

/// An error and its causes on one line (as the binary prints them), for the messages that
/// are stored as text (a point's `failed` file, the report's notes).
pub use suspension::error::one_line as with_causes;

pub use report::boundary;
