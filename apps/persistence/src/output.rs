//! The diagram JSON, serialised straight into a buffered writer as it is produced: nothing
//! is cloned and no text is held, so peak memory is the computation's. Output files are
//! written beside their target and renamed into place only once complete.

use anyhow::{Context, Result};
use graph_persistence::{
    linear_grid_at, BettiCurve, Cycles, Diagram, Options, Order, Persistence, PersistencePair,
};
use serde::ser::{SerializeMap, SerializeSeq, Serializer};
use serde::Serialize;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::input::Parallel;

/// Everything a `diagram` call writes.
pub struct Report<'a> {
    pub p: &'a Persistence,
    pub options: &'a Options,
    pub vertices: u64,
    pub parallel_edges: usize,
    pub parallel: Parallel,
    pub cycles: Option<&'a Cycles<'a>>,
    /// Data row of each edge index, when rows were left out.
    pub rows: Option<&'a [u32]>,
    pub grid: Option<BettiGrid>,
    /// Total persistence of each diagram (computed once, for the warnings and the output).
    pub total_persistence: &'a [f64],
}

/// The β curves sampled at `k` evenly spaced thresholds from `start` to the filtration's end.
pub struct BettiGrid {
    pub start: f64,
    pub k: usize,
    pub curves: Vec<BettiCurve>,
}

/// A number that may have overflowed: JSON has no infinity, and `null` already means
/// "essential" or "never reached", so an infinite value is written as the string `"infinity"`
/// (`"-infinity"`).
pub struct Number(pub f64);

impl Serialize for Number {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0 {
            x if x.is_finite() => s.serialize_f64(x),
            x if x > 0.0 => s.serialize_str("infinity"),
            x if x < 0.0 => s.serialize_str("-infinity"),
            _ => s.serialize_str("nan"),
        }
    }
}

/// A sequence produced on the fly from an index range.
struct Lazy<F>(usize, F);

impl<T: Serialize, F: Fn(usize) -> T> Serialize for Lazy<F> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq((0..self.0).map(&self.1))
    }
}

impl Serialize for Report<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let (p, o) = (self.p, self.options);
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("order", &p.order)?;
        match p.order {
            // `null`: no limit (−∞, +∞).
            Order::Superlevel => {
                m.serialize_entry("floor", &o.floor.is_finite().then_some(o.floor))?
            }
            Order::Sublevel => {
                m.serialize_entry("ceiling", &o.ceiling.is_finite().then_some(o.ceiling))?
            }
        }
        m.serialize_entry("end", &p.end)?;
        m.serialize_entry("boundary", &p.boundary)?;
        m.serialize_entry("vertices", &self.vertices)?;
        m.serialize_entry("edges", &p.edges)?;
        m.serialize_entry("excluded_edges", &p.excluded_edges)?;
        m.serialize_entry("cut_edges", &p.cut_edges)?;
        m.serialize_entry("parallel_edges", &self.parallel_edges)?;
        m.serialize_entry("parallel", &self.parallel)?;
        if o.triangles {
            m.serialize_entry("triangles", &p.triangles)?;
        }
        let diagrams = Lazy(p.diagrams.len(), |d| DiagramOut {
            diagram: &p.diagrams[d],
            report: self,
        });
        m.serialize_entry("diagrams", &diagrams)?;
        let tau = Lazy(self.total_persistence.len(), |d| {
            Number(self.total_persistence[d])
        });
        m.serialize_entry("total_persistence", &tau)?;
        if let Some(span) = &p.spanning {
            m.serialize_entry("spanning", span)?;
        }
        if let Some(g) = &self.grid {
            m.serialize_entry(
                "betti_curve",
                &GridOut {
                    grid: g,
                    end: p.end,
                },
            )?;
        }
        m.end()
    }
}

struct GridOut<'a> {
    grid: &'a BettiGrid,
    end: f64,
}

impl Serialize for GridOut<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let g = self.grid;
        let at = |i| linear_grid_at(g.start, self.end, g.k, i);
        let mut m = s.serialize_map(Some(1 + g.curves.len()))?;
        m.serialize_entry("thresholds", &Lazy(g.k, at))?;
        for (d, curve) in g.curves.iter().enumerate() {
            m.serialize_entry(&format!("betti{d}"), &Lazy(g.k, |i| curve.at(at(i))))?;
        }
        m.end()
    }
}

struct DiagramOut<'a> {
    diagram: &'a Diagram,
    report: &'a Report<'a>,
}

impl Serialize for DiagramOut<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let d = self.diagram;
        let mut m = s.serialize_map(Some(2))?;
        m.serialize_entry("dimension", &d.dimension)?;
        let cycles = self.report.cycles.filter(|_| d.dimension == 1);
        let pairs = Lazy(d.pairs.len(), |j| PairOut {
            pair: &d.pairs[j],
            cycles: cycles.map(|c| (c, j)),
            rows: self.report.rows,
        });
        m.serialize_entry("pairs", &pairs)?;
        m.end()
    }
}

struct PairOut<'a> {
    pair: &'a PersistencePair,
    cycles: Option<(&'a Cycles<'a>, usize)>,
    rows: Option<&'a [u32]>,
}

/// Edge indices as data rows of the input.
struct Rows<'a, I> {
    edges: I,
    rows: Option<&'a [u32]>,
}

impl<I: Iterator<Item = usize> + Clone> Serialize for Rows<'_, I> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let rows = self.rows;
        s.collect_seq(
            self.edges
                .clone()
                .map(|k| rows.map_or(k, |r| r[k] as usize)),
        )
    }
}

impl Serialize for PairOut<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let p = self.pair;
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("birth", &p.birth)?;
        m.serialize_entry("death", &p.death())?;
        if let Some(w) = p.winding() {
            m.serialize_entry("winding", w)?;
        }
        if let Some((c, j)) = self.cycles {
            let walk = c.cycle_walk(j);
            let cycle = Rows {
                edges: walk.iter().map(|&(k, _)| k),
                rows: self.rows,
            };
            m.serialize_entry("cycle", &cycle)?;
            m.serialize_entry("cycle_directions", &Directions(&walk))?;
            if let Some(dc) = c.death_cycle(j) {
                // Sorted by edge index, and so by row: rows keep the edges' order.
                let death = Rows {
                    edges: dc.iter().copied(),
                    rows: self.rows,
                };
                m.serialize_entry("death_cycle", &death)?;
            }
        }
        m.end()
    }
}

struct Directions<'a>(&'a [(usize, i8)]);

impl Serialize for Directions<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut q = s.serialize_seq(Some(self.0.len()))?;
        for &(_, d) in self.0 {
            q.serialize_element(&d)?;
        }
        q.end()
    }
}

/// Serialises `value` into `out`: compact, or indented with `pretty`.
pub fn write_json<W: Write + ?Sized, T: Serialize>(
    out: &mut W,
    value: &T,
    pretty: bool,
) -> Result<()> {
    if pretty {
        serde_json::to_writer_pretty(&mut *out, value)?;
    } else {
        serde_json::to_writer(&mut *out, value)?;
    }
    out.write_all(b"\n")?;
    Ok(())
}

/// A file written under a temporary name in the target's directory and renamed over the
/// target by [`AtomicFile::commit`]: readers see the old file or the complete new one, never
/// a part. Dropped without a commit (an error), the temporary file is removed.
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    file: File,
    committed: bool,
}

impl AtomicFile {
    pub fn create(target: &Path) -> Result<Self> {
        let name = target
            .file_name()
            .with_context(|| format!("{}: not a file name", target.display()))?;
        let mut temp_name = std::ffi::OsString::from(".");
        temp_name.push(name);
        temp_name.push(format!(".{}.partial", std::process::id()));
        let temp = target.with_file_name(temp_name);
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
            .with_context(|| format!("cannot write {}", target.display()))?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            temp,
            file,
            committed: false,
        })
    }

    /// The temporary file, to write into.
    pub fn file(&mut self) -> &mut File {
        &mut self.file
    }

    /// Syncs the data to disk and renames the file over the target.
    pub fn commit(mut self) -> Result<()> {
        self.file
            .sync_all()
            .with_context(|| format!("cannot write {}", self.temp.display()))?;
        std::fs::rename(&self.temp, &self.target)
            .with_context(|| format!("cannot write {}", self.target.display()))?;
        self.committed = true;
        // The rename itself survives a crash once the directory is synced.
        if let Some(dir) = self.target.parent() {
            let dir = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            };
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}
