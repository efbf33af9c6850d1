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

    /// Wall seconds per unit strain lately: the median interval between the last few
    /// consecutive chunks of frames (their files' modification times; an interval across a
    /// pause or a resume is outvoted), over the strain a chunk holds. `None` with fewer than
    /// three chunks, or without chunked frames (LF_DEM text).
    pub fn recent_pace(&self) -> Option<f64> {
        let config = self.config().ok()?;
        let per_chunk = config.frames_per_chunk as f64 * config.frame_every;
        let dir = self.frames_dir();
        let chunks = frames_io::list_chunks(&dir).ok()?;
        let last: Vec<usize> = chunks.iter().rev().take(5).rev().copied().collect();
        let time = |k: usize| {
            std::fs::metadata(frames_io::chunk_path(&dir, frames_io::PARTICLES_TABLE, k))
                .and_then(|m| m.modified())
                .ok()
        };
        let mut intervals: Vec<f64> = last
            .windows(2)
            .filter(|w| w[1] == w[0] + 1)
            .filter_map(|w| time(w[1])?.duration_since(time(w[0])?).ok())
            .map(|d| d.as_secs_f64())
            .collect();
        if intervals.len() < 2 || per_chunk <= 0.0 {
            return None;
        }
        intervals.sort_by(f64::total_cmp);
        Some(intervals[intervals.len() / 2] / per_chunk)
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

    #[test]
    fn the_pace_is_the_median_chunk_interval_per_strain() {
        let tmp = tempfile::tempdir().unwrap();
        let folder = RunFolder::new(tmp.path().join("run"));
        assert_eq!(folder.recent_pace(), None, "nothing written yet");
        let long = Config {
            strain: 0.08,
            ..scene()
        };
        folder.run_or_resume(&long, &RunOptions::default()).unwrap();
        // Frames 0 … 0.08, two a chunk: five chunks of 0.02 strain. One interval is a pause.
        let base = std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1 << 30);
        let chunks = frames_io::list_chunks(&folder.frames_dir()).unwrap();
        assert_eq!(chunks, vec![0, 1, 2, 3, 4]);
        for (k, at) in chunks.iter().zip([0, 30, 60, 2000, 2030]) {
            let path = frames_io::chunk_path(&folder.frames_dir(), frames_io::PARTICLES_TABLE, *k);
            std::fs::File::options()
                .write(true)
                .open(path)
                .unwrap()
                .set_modified(base + std::time::Duration::from_secs(at))
                .unwrap();
        }
        let pace = folder.recent_pace().unwrap();
        assert!((pace - 30.0 / 0.02).abs() < 1e-6, "{pace}");
    }
}
