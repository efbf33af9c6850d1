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
//! use suspension::{folder::RunFolder, Config, RunOptions, RunOutcome};
//! let config = Config {
//!     dim: 2,
//!     particles: 500,
//!     phi: 0.78,
//!     stress: Some(10.0),
//!     strain: 2.0,
//!     ..Config::default()
//! };
//! let folder = RunFolder::new("/tmp/run1");
//! // Starts the run, continues a killed or stopped one, or re-reads a finished one.
//! let summary = folder.run_or_resume(&config, &RunOptions::default())?;
//! match summary.outcome {
//!     RunOutcome::Finished => println!("eta_r = {}", summary.viscosity),
//!     RunOutcome::Jammed => println!("jammed at strain {}", summary.strain),
//!     RunOutcome::Stopped => println!("stopped by a guard at strain {}", summary.strain),
//! }
//! for chunk in folder.frame_chunks()? {
//!     println!("{} frames", chunk?.len());
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The run directory's layout is in [`folder`].
//!
//! # Modules, in data-flow order
//! [`config`] → [`init`] → step loop in [`sim`] {[`geometry`] → [`contact`] / [`lubrication`]
//! → [`hydro`] / [`sparse_hydro`] + [`sparse_solve`] →
//! stress and shear rate → advance} → [`output`] / [`frames_io`]; [`run()`] drives it all.
pub mod config;
pub mod contact;
pub mod error;
pub mod extremes;
pub mod folder;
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

pub use config::{
    Config, Control, Fidelity, FrameFormat, FrictionBound, Integrator, KnRule,
    DEFAULT_CG_TOLERANCE, DEFAULT_PREDICTOR_CG_TOLERANCE,
};
pub use error::SimError;
pub use frame::{Frame, Interaction, InteractionKind};
pub use run::{
    is_finished, is_over, resume, resume_with, run, run_status, run_with, JamWatch, RunOptions,
    RunOutcome, RunStatus, RunSummary, LFDEM_SUBDIR,
};
pub use sim::{Event, Guards, Simulation, Stop};
pub use space::{Dim2, Dim3, Space};
