//! `study archive`: a campaign's results without its raw data, small enough to commit.
//!
//! A campaign folder holds hours of CPU, most of its bytes in frames and checkpoints that
//! only two figures read again. The archive copies, for every point that has ended (finished
//! or jammed), its markers and the network's averages and per-frame totals, and every sweep's
//! manifest. The copy is itself a campaign folder: `study report` reads it (figures 2–3 and 5,
//! which need frames and per-frame diagrams, are then listed as missing) and `study full --out
//! COPY` continues the campaign from it, never redoing an archived point. So a campaign whose
//! working folder is lost restarts from its last commit, not from nothing.

use crate::network::files;
use crate::report::find_sweeps;
use crate::sweep::{PointStatus, Sweep, DONE, JAMMED, MANIFEST, SIM_DONE};
use anyhow::{bail, Context, Result};
use std::path::Path;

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
    /// Files written (unchanged files are not rewritten).
    pub written: usize,
    /// Bytes of the archived files.
    pub bytes: u64,
}

/// Copy the ended points of every sweep under `from` into `to` (same layout), each file
/// atomically. Points that have not ended are left out; files already equal are left alone.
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
            if !matches!(sweep.status(p), PointStatus::Done | PointStatus::Jammed(_)) {
                continue;
            }
            summary.points += 1;
            let src = sweep.point_dir(p);
            let dst = dest.join("points").join(p.dir_name());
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
