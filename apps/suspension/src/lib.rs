//! The suspension simulator: bidisperse frictional spheres (2D monolayer or 3D) under
//! stress- or rate-controlled Lees–Edwards shear, inertialess, with Cundall–Strack contacts,
//! Coulomb friction with the Critical Load Model and contact dashpots. The model is
//! `apps/suspension/docs/model.md`; this crate implements its three fidelity levels behind
//! [`hydro::ResistanceSolver`]: `drag` (one-body Stokes drag, [`hydro::DragSolver`]), `normal`
//! (+ squeeze lubrication) and `full` (+ shear and rotation lubrication; the default), the
//! last two through the sparse Cholesky solve of [`sparse_hydro`].
//!
//! # Running from Rust (what the study calls)
//! ```no_run
//! use suspension::{Config, RunOutcome, RunStatus};
//! use std::path::Path;
//! let config = Config {
//!     dim: 2,
//!     particles: 500,
//!     phi: 0.78,
//!     stress: Some(10.0),
//!     strain: 2.0,
//!     ..Config::default()
//! };
//! let dir = Path::new("/tmp/run1");
//! let summary = if suspension::is_over(dir) {
//!     // A finished or jammed run is left alone; this re-reads its summary.
//!     suspension::resume(dir, false)?
//! } else if dir.join("run.toml").exists() {
//!     suspension::resume(dir, false)? // continue a killed or stopped run
//! } else {
//!     suspension::run(&config, dir, false)?
//! };
//! match summary.outcome {
//!     RunOutcome::Finished => println!("eta_r = {}", summary.viscosity),
//!     RunOutcome::Jammed => println!("jammed at strain {}", summary.strain),
//!     RunOutcome::Stopped => println!("stopped by a guard at strain {}", summary.strain),
//! }
//! assert!(matches!(
//!     suspension::run_status(dir)?,
//!     RunStatus::Finished | RunStatus::Jammed { .. }
//! ));
//! // Frames: suspension::frames_io::read_run(&dir.join("frames"))
//! # Ok::<(), suspension::SimError>(())
//! ```
//!
//! # Run directory
//! ```text
//! DIR/run.toml            resolved configuration + program version (resume reads it)
//! DIR/rheology.csv        one row per frame (columns: output::RHEOLOGY_COLUMNS)
//! DIR/frames/particles/chunk-NNNNNN.parquet      frames_io schema, one file per chunk
//! DIR/frames/interactions/chunk-NNNNNN.parquet
//! DIR/checkpoint.bin      state at the last chunk boundary, or where the run jammed
//!                         or a guard stopped it (output module docs)
//! ```
//!
//! # Modules, in data-flow order
//! [`config`] → [`init`] → step loop in [`sim`] {[`geometry`] → [`contact`] / [`lubrication`]
//! → [`hydro`] / [`sparse_hydro`] + [`sparse_solve`] →
//! stress and shear rate → advance} → [`output`] / [`frames_io`]; [`run()`] drives it all.
pub mod config;
pub mod contact;
pub mod error;
pub mod extremes;
pub mod frame;
pub mod frames_io;
pub mod geometry;
pub mod hydro;
pub mod init;
pub mod lfdem;
pub mod lubrication;
pub mod output;
pub mod plot;
pub mod pool;
pub mod run;
pub mod sim;
pub mod space;
pub mod sparse_hydro;
pub mod sparse_solve;
pub mod validate;

pub use config::{Config, Control, Fidelity, FrameFormat, FrictionBound, Integrator, KnRule};
pub use error::SimError;
pub use frame::{Frame, Interaction, InteractionKind};
pub use run::{
    is_finished, is_over, resume, resume_with, run, run_status, run_with, JamWatch, RunOptions,
    RunOutcome, RunStatus, RunSummary, LFDEM_SUBDIR,
};
pub use sim::{Event, Guards, Simulation, Stop};
pub use space::{Dim2, Dim3, Space};
