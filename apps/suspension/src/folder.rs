//! A run directory as one object: where its files are, where the run stands, its rheology and
//! frames, and run-or-resume. Every program that starts, continues or reads a run (the CLI,
//! `validate`, the study) goes through [`RunFolder`], so the layout is known in one place.
//!
//! ```text
//! DIR/run.toml            resolved configuration + program version (resume reads it)
//! DIR/rheology.csv        one row per frame (columns: output::RHEOLOGY_COLUMNS)
//! DIR/frames/particles/chunk-NNNNNN.parquet      frames_io schema, one file per chunk
//! DIR/frames/interactions/chunk-NNNNNN.parquet
//! DIR/checkpoint.bin      state at the last chunk boundary, or where the run jammed
//!                         or a guard stopped it (output module docs)
//! DIR/lfdem/              with format = "lfdem": the frames as LF_DEM text
//! ```

use std::path::{Path, PathBuf};

use crate::frames_io::{self, RunChunks, FRAMES_SUBDIR};
use crate::output::{read_rheology, RheologyRow, CHECKPOINT_FILE, RHEOLOGY_FILE, RUN_TOML};
use crate::run::{self, RunOptions, RunStatus, RunSummary, LFDEM_SUBDIR};
use crate::{Config, SimError};

/// A run directory (which need not exist yet: [`RunFolder::run_or_resume`] creates it).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// The run directory `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        RunFolder { dir: dir.into() }
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// `run.toml`: the resolved configuration, written when the run starts.
    pub fn run_toml(&self) -> PathBuf {
        self.dir.join(RUN_TOML)
    }

    /// `rheology.csv`: one row per frame.
    pub fn rheology_csv(&self) -> PathBuf {
        self.dir.join(RHEOLOGY_FILE)
    }

    /// `checkpoint.bin`: the state a resume continues from.
    pub fn checkpoint(&self) -> PathBuf {
        self.dir.join(CHECKPOINT_FILE)
    }

    /// The frames' chunk folder.
    pub fn frames_dir(&self) -> PathBuf {
        self.dir.join(FRAMES_SUBDIR)
    }

    /// The LF_DEM text copy of the frames (`format = "lfdem"`, once finished).
    pub fn lfdem_dir(&self) -> PathBuf {
        self.dir.join(LFDEM_SUBDIR)
    }

    /// Whether a run was started here (it has a `run.toml`).
    pub fn is_started(&self) -> bool {
        self.run_toml().is_file()
    }

    /// Where the run stands (reads `run.toml` and the checkpoint only).
    pub fn status(&self) -> Result<RunStatus, SimError> {
        run::run_status(&self.dir)
    }

    /// Whether the run is over, finished or jammed, so that a resume would only re-read its
    /// summary (false for anything unreadable).
    pub fn is_over(&self) -> bool {
        matches!(
            self.status(),
            Ok(RunStatus::Finished | RunStatus::Jammed { .. })
        )
    }

    /// The configuration the run was started with (from `run.toml`).
    pub fn config(&self) -> Result<Config, SimError> {
        run::read_run_toml(&self.dir).map(|(config, _)| config)
    }

    /// The rheology rows written so far (a last line cut short by a kill is left out).
    pub fn rheology(&self) -> Result<Vec<RheologyRow>, SimError> {
        read_rheology(&self.rheology_csv())
    }

    /// The strain of the last frame written, 0 when none (or unreadable): how far a run
    /// that another process drives has got.
    pub fn latest_strain(&self) -> f64 {
        self.rheology()
            .ok()
            .and_then(|rows| rows.last().map(|r| r.strain))
            .unwrap_or(0.0)
    }

    /// The frames, one chunk at a time, in strain order.
    pub fn frame_chunks(&self) -> Result<RunChunks, SimError> {
        frames_io::read_run_chunks(&self.frames_dir()).map_err(run::frames_err)
    }

    /// Starts `config` here when nothing was started, or else continues what the folder
    /// holds: a killed or stopped run from its checkpoint; a finished or jammed one is left
    /// alone and its summary re-read. The folder's own `run.toml` rules a resume, not
    /// `config`.
    pub fn run_or_resume(
        &self,
        config: &Config,
        opts: &RunOptions,
    ) -> Result<RunSummary, SimError> {
        if self.is_started() {
            run::resume_with(&self.dir, opts)
        } else {
            run::run_with(config, &self.dir, opts)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RunOutcome;

    fn scene() -> Config {
        Config {
            dim: 2,
            particles: 20,
            phi: 0.7,
            stress: Some(1.0),
            strain: 0.04,
            frame_every: 0.01,
            frames_per_chunk: 2,
            transient: 0.0,
            fidelity: crate::Fidelity::Drag,
            ..Config::default()
        }
    }

    #[test]
    fn a_folder_runs_once_then_reads_what_it_holds() {
        let tmp = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(tmp.path().join("run"));
        assert!(!folder.is_started() && !folder.is_over());
        assert_eq!(folder.status().unwrap(), RunStatus::Absent);
        assert!(folder.config().is_err(), "no run.toml yet");

        let first = folder
            .run_or_resume(&scene(), &RunOptions::default())
            .unwrap();
        assert_eq!(first.outcome, RunOutcome::Finished);
        assert_eq!(folder.status().unwrap(), RunStatus::Finished);
        assert!(folder.is_over());
        assert_eq!(folder.config().unwrap().particles, 20);
        let rows = folder.rheology().unwrap();
        assert_eq!(rows.len(), first.frames);
        assert_eq!(folder.latest_strain(), 0.04);
        let frames: usize = folder
            .frame_chunks()
            .unwrap()
            .map(|c| c.unwrap().len())
            .sum();
        assert_eq!(frames, rows.len());

        // Another scene given to a folder that holds a run: the run is re-read, not redone.
        let before = std::fs::read(folder.checkpoint()).unwrap();
        let other = Config {
            particles: 40,
            ..scene()
        };
        let again = folder
            .run_or_resume(&other, &RunOptions::default())
            .unwrap();
        assert_eq!((again.particles, again.steps), (20, first.steps));
        assert_eq!(std::fs::read(folder.checkpoint()).unwrap(), before);
    }
}
