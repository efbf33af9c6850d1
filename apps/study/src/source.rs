//! Reading a run: our simulator's folder, an LF_DEM output folder, or a JSON-lines file of
//! frames (`frames.jsonl`, one serialised `Frame` per line: the study's own exchange format,
//! handy for hand-made frames). The format is detected from the folder's contents.

use crate::convert::packing_fraction;
use crate::rheology::{read_lfdem_data, read_rheology_csv, RheologyError, RheologySeries};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use suspension::frame::Frame;

/// Name of the JSON-lines frame file.
pub const FRAMES_JSONL: &str = "frames.jsonl";

/// Where a run's frames come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunFormat {
    /// Our simulator's folder (`run.toml`, frame chunks, `rheology.csv`).
    Suspension,
    /// LF_DEM text output (`par_*`, `int_*`, `data_*`).
    Lfdem,
    /// `frames.jsonl`.
    Jsonl,
}

/// Why a run could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The folder is not a run of any known format.
    #[error("{0}: not a run folder (expected our simulator's output with run.toml, LF_DEM par_*/int_* files, or frames.jsonl)")]
    Unknown(PathBuf),
    /// I/O failure.
    #[error("cannot read {path}: {source}")]
    Io {
        /// Path.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The simulator's reader refused a run's frames.
    #[error("cannot read the frames of {path}")]
    Frames {
        /// The run folder.
        path: PathBuf,
        /// What was wrong.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A line of `frames.jsonl` is not a frame.
    #[error("{path}, line {line}: not a frame")]
    FramesJson {
        /// The file.
        path: PathBuf,
        /// Its line (from 1).
        line: usize,
        /// What was wrong.
        #[source]
        source: serde_json::Error,
    },
    /// The run has no frames.
    #[error("{0}: the run has no frames")]
    Empty(PathBuf),
    /// Rheology file problem.
    #[error(transparent)]
    Rheology(#[from] RheologyError),
}

/// A run's frames with what is known about it.
#[derive(Clone, Debug)]
pub struct Run {
    /// Folder it was read from.
    pub dir: PathBuf,
    /// Detected format.
    pub format: RunFormat,
    /// The frames in file order.
    pub frames: Vec<Frame>,
    /// The rheology series, when the run has one.
    pub rheology: Option<RheologySeries>,
}

/// Facts about a run drawn from its first frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunFacts {
    /// 2 or 3.
    pub dim: usize,
    /// Particle count N.
    pub particles: usize,
    /// Packing (area or volume) fraction from the radii and box.
    pub phi: f64,
    /// The stress normalising F (first frame's).
    pub stress: f64,
    /// Frames in the run.
    pub frames: usize,
    /// First and last strain.
    pub strain_range: (f64, f64),
}

impl Run {
    /// Facts from the frames (the run is non-empty by construction).
    pub fn facts(&self) -> RunFacts {
        let f = &self.frames[0];
        RunFacts {
            dim: f.dim,
            particles: f.radii.len(),
            phi: packing_fraction(f),
            stress: f.stress,
            frames: self.frames.len(),
            strain_range: (f.strain, self.frames[self.frames.len() - 1].strain),
        }
    }
}

fn list(dir: &Path) -> Result<Vec<PathBuf>, SourceError> {
    let rd = std::fs::read_dir(dir).map_err(|source| SourceError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut v: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    v.sort();
    Ok(v)
}

fn starts(p: &Path, prefix: &str) -> bool {
    p.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with(prefix))
}

/// Detect the format of a run folder.
pub fn detect(dir: &Path) -> Result<RunFormat, SourceError> {
    let files = list(dir)?;
    if files.iter().any(|p| starts(p, "par_")) && files.iter().any(|p| starts(p, "int_")) {
        return Ok(RunFormat::Lfdem);
    }
    if dir.join(FRAMES_JSONL).is_file() {
        return Ok(RunFormat::Jsonl);
    }
    let frames = frames_dir(dir);
    if suspension::folder::RunFolder::new(dir).is_started()
        || frames.join(suspension::frames_io::PARTICLES_TABLE).is_dir()
    {
        return Ok(RunFormat::Suspension);
    }
    Err(SourceError::Unknown(dir.to_path_buf()))
}

/// A run opened for reading frame batch by batch: our simulator's runs one chunk at a time
/// (memory holds one chunk however long the run), LF_DEM text and `frames.jsonl` as one batch.
pub struct RunStream {
    /// Folder it was read from.
    pub dir: PathBuf,
    /// Detected format.
    pub format: RunFormat,
    /// The rheology series, when the run has one.
    pub rheology: Option<RheologySeries>,
    /// The frames in file order, in batches.
    pub batches: Box<dyn Iterator<Item = Result<Vec<Frame>, SourceError>> + Send>,
}

/// Open a run folder of any known format for streaming.
pub fn open_run(dir: &Path) -> Result<RunStream, SourceError> {
    let format = detect(dir)?;
    let frames_error = |e: Box<dyn std::error::Error + Send + Sync>| SourceError::Frames {
        path: dir.to_path_buf(),
        source: e,
    };
    let rheology_csv = || -> Result<Option<RheologySeries>, SourceError> {
        let r = suspension::folder::RunFolder::new(dir).rheology_csv();
        Ok(if r.is_file() {
            Some(read_rheology_csv(&r)?)
        } else {
            None
        })
    };
    let (batches, rheology): (Box<dyn Iterator<Item = _> + Send>, _) = match format {
        RunFormat::Jsonl => {
            let frames = read_jsonl(&dir.join(FRAMES_JSONL))?;
            (Box::new(std::iter::once(Ok(frames))), rheology_csv()?)
        }
        RunFormat::Lfdem => {
            let frames = suspension::lfdem::read_folder(dir).map_err(|e| frames_error(e.into()))?;
            let data = list(dir)?.into_iter().find(|p| starts(p, "data_"));
            let rheo = match data {
                Some(p) => Some(read_lfdem_data(&p)?),
                None => None,
            };
            (Box::new(std::iter::once(Ok(frames))), rheo)
        }
        RunFormat::Suspension => {
            let chunks = suspension::frames_io::read_run_chunks(&frames_dir(dir))
                .map_err(|e| frames_error(e.into()))?;
            let path = dir.to_path_buf();
            let batches = chunks.map(move |c| {
                c.map_err(|e| SourceError::Frames {
                    path: path.clone(),
                    source: e.into(),
                })
            });
            (Box::new(batches), rheology_csv()?)
        }
    };
    Ok(RunStream {
        dir: dir.to_path_buf(),
        format,
        rheology,
        batches,
    })
}

/// Read a run folder of any known format whole.
pub fn load_run(dir: &Path) -> Result<Run, SourceError> {
    let stream = open_run(dir)?;
    let mut frames = Vec::new();
    for batch in stream.batches {
        frames.extend(batch?);
    }
    if frames.is_empty() {
        return Err(SourceError::Empty(dir.to_path_buf()));
    }
    Ok(Run {
        dir: stream.dir,
        format: stream.format,
        frames,
        rheology: stream.rheology,
    })
}

/// The last frame of a run: of our simulator's runs only the last chunk is read.
pub fn last_frame(dir: &Path) -> Result<Frame, SourceError> {
    let frames = if detect(dir)? == RunFormat::Suspension {
        let frames_dir = frames_dir(dir);
        let chunks = suspension::frames_io::list_chunks(&frames_dir);
        chunks
            .and_then(|c| match c.last() {
                Some(&last) => suspension::frames_io::read_chunk(&frames_dir, last),
                None => Ok(Vec::new()),
            })
            .map_err(|e| SourceError::Frames {
                path: dir.to_path_buf(),
                source: e.into(),
            })?
    } else {
        load_run(dir)?.frames
    };
    frames
        .into_iter()
        .last()
        .ok_or_else(|| SourceError::Empty(dir.to_path_buf()))
}

/// Read `frames.jsonl`.
pub fn read_jsonl(path: &Path) -> Result<Vec<Frame>, SourceError> {
    let text = std::fs::read_to_string(path).map_err(|source| SourceError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| {
            serde_json::from_str(l).map_err(|source| SourceError::FramesJson {
                path: path.to_path_buf(),
                line: k + 1,
                source,
            })
        })
        .collect()
}

/// Write `frames.jsonl` (used by tests and by the stand-in simulator).
pub fn write_jsonl(path: &Path, frames: &[Frame]) -> std::io::Result<()> {
    use std::io::Write;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    for f in frames {
        serde_json::to_writer(&mut w, f)?;
        writeln!(w)?;
    }
    w.flush()
}

/// The frames folder of a run folder: `RUN/frames` when it exists, else `RUN` itself.
pub fn frames_dir(dir: &Path) -> std::path::PathBuf {
    let sub = dir.join(suspension::frames_io::FRAMES_SUBDIR);
    if sub.is_dir() {
        sub
    } else {
        dir.to_path_buf()
    }
}
