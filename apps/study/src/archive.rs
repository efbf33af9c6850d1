//! `study archive`: a campaign's results without its raw data, small enough to commit.
//!
//! A campaign folder holds hours of CPU, most of its bytes in frames and checkpoints that
//! only two figures read again. The archive copies, for every point that has ended (finished
//! or jammed), its markers and the network's averages and per-frame totals, and every sweep's
//! manifest. The copy is itself a campaign folder: `study report` reads it (figures 2–3 and 5,
//! which need frames and per-frame diagrams, are then listed as missing) and `study full --out
//! COPY` continues the campaign from it, never redoing an archived point. So a campaign whose
//! working folder is lost restarts from its last commit, not from nothing.
//!
//! A point still running (or killed) is parked: its run's configuration, last checkpoint and
//! rheology rows, without its frames, and a [`LOST_PREFIX_MARKER`] in its frames folder. A
//! campaign continued from the archive resumes it from that checkpoint: its η_r comes from
//! every row, its network averages from the frames written after the checkpoint (fewer
//! frames, which its `frames` count shows). Once the point has ended, the next archive
//! replaces the parked run by the ended point's files.

use crate::network::files;
use crate::report::find_sweeps;
use crate::sweep::{Sweep, DONE, JAMMED, MANIFEST, RUN_SUBDIR, SIM_DONE};
use anyhow::{bail, Context, Result};
use std::path::Path;
use suspension::frames_io::{FRAMES_SUBDIR, LOST_PREFIX_MARKER};

/// Files of a point folder that are archived (those present).
pub const POINT_FILES: [&str; 4] = ["point.json", DONE, SIM_DONE, JAMMED];
/// Files of a point's `network` folder that are archived (those present): everything the
/// report and `points.csv` read except the per-frame diagrams and Betti curves.
pub const NETWORK_FILES: [&str; 5] = [
    files::AVERAGES_JSON,
    files::AVERAGES_CSV,
    files::METADATA,
    files::BETTI_MEAN,
    files::PERSISTENCE,
];

/// What [`archive`] copied.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ArchiveSummary {
    /// Sweeps found.
    pub sweeps: usize,
    /// Ended points archived.
    pub points: usize,
    /// Unended points parked (their checkpoint, without frames).
    pub parked: usize,
    /// Files written (unchanged files are not rewritten).
    pub written: usize,
    /// Bytes of the archived files.
    pub bytes: u64,
}

/// Copy the ended points of every sweep under `from` into `to` (same layout), each file
/// atomically, and park the points that have a checkpoint but have not ended (module doc).
/// Files already equal are left alone.
pub fn archive(from: &Path, to: &Path) -> Result<ArchiveSummary> {
    let sweeps = find_sweeps(from);
    if sweeps.is_empty() {
        bail!(
            "no sweep (a folder with {MANIFEST}) in {} or its sub-folders",
            from.display()
        );
    }
    let (a, b) = (absolute(from)?, absolute(to)?);
    if b.starts_with(&a) || a.starts_with(&b) {
        bail!(
            "the archive {} and the campaign {} must not contain one another",
            to.display(),
            from.display()
        );
    }
    let mut summary = ArchiveSummary {
        sweeps: sweeps.len(),
        ..Default::default()
    };
    for sd in sweeps {
        let sweep = Sweep::open(&sd).with_context(|| format!("reading sweep {}", sd.display()))?;
        let rel = sd.strip_prefix(from).unwrap_or(Path::new(""));
        let dest = to.join(rel);
        copy(&sd.join(MANIFEST), &dest.join(MANIFEST), &mut summary)?;
        for p in &sweep.manifest.points {
            let src = sweep.point_dir(p);
            let dst = dest.join("points").join(p.dir_name());
            if !sweep.status(p).is_complete() {
                if park(&sweep.run_folder(p), &src, &dst, &mut summary)? {
                    summary.parked += 1;
                }
                continue;
            }
            summary.points += 1;
            let parked = dst.join(RUN_SUBDIR);
            if parked.is_dir() {
                std::fs::remove_dir_all(&parked)
                    .with_context(|| format!("removing {}", parked.display()))?;
            }
            for name in POINT_FILES {
                copy_if_present(&src.join(name), &dst.join(name), &mut summary)?;
            }
            for name in NETWORK_FILES {
                let (s, d) = (src.join("network"), dst.join("network"));
                copy_if_present(&s.join(name), &d.join(name), &mut summary)?;
            }
        }
    }
    Ok(summary)
}

/// Parks an unended point that has a checkpoint: `point.json` (if written), then the run's
/// `run.toml`, checkpoint and rheology rows, in that order (rows copied after the checkpoint
/// are at least as many as it needs; resume drops the rest), and the lost-prefix marker.
/// `false` when there is no checkpoint to park.
fn park(
    run: &suspension::folder::RunFolder,
    src: &Path,
    dst: &Path,
    summary: &mut ArchiveSummary,
) -> Result<bool> {
    if !run.checkpoint().is_file() {
        return Ok(false);
    }
    let to = dst.join(RUN_SUBDIR);
    copy_if_present(&src.join("point.json"), &dst.join("point.json"), summary)?;
    for from in [run.run_toml(), run.checkpoint(), run.rheology_csv()] {
        let name = from.file_name().expect("a file name");
        copy(&from, &to.join(name), summary)?;
    }
    let marker = to.join(FRAMES_SUBDIR).join(LOST_PREFIX_MARKER);
    if !marker.is_file() {
        std::fs::create_dir_all(to.join(FRAMES_SUBDIR))
            .with_context(|| format!("creating {}", to.join(FRAMES_SUBDIR).display()))?;
        crate::network::write_atomic(
            &marker,
            b"This run was archived without its frames: the frames before its checkpoint are lost.\n",
        )
        .with_context(|| format!("writing {}", marker.display()))?;
        summary.written += 1;
    }
    Ok(true)
}

fn absolute(p: &Path) -> Result<std::path::PathBuf> {
    std::path::absolute(p).with_context(|| format!("resolving {}", p.display()))
}

fn copy_if_present(src: &Path, dst: &Path, summary: &mut ArchiveSummary) -> Result<()> {
    if src.is_file() {
        copy(src, dst, summary)?;
    }
    Ok(())
}

fn copy(src: &Path, dst: &Path, summary: &mut ArchiveSummary) -> Result<()> {
    let bytes = std::fs::read(src).with_context(|| format!("reading {}", src.display()))?;
    summary.bytes += bytes.len() as u64;
    if std::fs::read(dst).is_ok_and(|old| old == bytes) {
        return Ok(());
    }
    if let Some(parent) = dst.parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    crate::network::write_atomic(dst, &bytes)
        .with_context(|| format!("writing {}", dst.display()))?;
    summary.written += 1;
    Ok(())
}
