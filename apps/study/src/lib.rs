//! The study: suspension frames → frictional-contact networks → persistence (open and periodic
//! conventions) → averages, sweeps, figures and the boundary study.

pub mod adapters;
pub mod analysis;
pub mod convert;
pub mod fabric;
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

/// An error and its causes on one line, joined by ": " (as the binary prints them), for the
/// messages that are stored as text (a point's `failed` file, the report's notes).
pub fn with_causes(e: &(dyn std::error::Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cause = c.source();
    }
    s
}

pub use report::boundary;
