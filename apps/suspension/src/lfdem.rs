//! LF_DEM interoperability: read the reference simulator's text frames (`par_*`, `int_*`, and
//! `data_*` when a frame header lacks a value) into [`Frame`]s, and write frames back in the
//! same format, so that existing LF_DEM data feeds the study and our runs feed LF_DEM's tools.
//!
//! # Conventions and their mapping
//! - Axes. LF_DEM's flow is x and its **gradient is z**; ours are x and y. 2D runs live in
//!   LF_DEM's x–z plane (`# Ly 0`): `(x, z)_LF → (x, y)`. In 3D the vorticity axis is LF_DEM's
//!   y; the right-handed map (a rotation by +90° about x) is
//!   `(x, y, z) = (x_LF, z_LF, −y_LF)`, so the box is `[L_x, L_z, L_y]_LF`. Under it the flow
//!   `γ̇ z_LF x̂` becomes our `γ̇ y x̂`, and LF_DEM's vorticity `+γ̇/2 ŷ_LF` our `−γ̇/2 ẑ`.
//! - Origin. LF_DEM positions are centred (`[−L/2, L/2)`), ours lie in `[0, L)`: we add `L/2`
//!   and wrap into the primary cell with [`PeriodicBox::wrap`].
//! - Lees–Edwards. `# shear disp` is the x displacement of the image one box up the gradient
//!   axis: the image of j across the top sits at `x_j + shear disp`, which is our `Δx`
//!   (checked on the sample: with this sign every contact's minimum-image distance equals
//!   `a_i + a_j` plus the file's gap, and the opposite sign fails). It is reduced into
//!   `[0, L_x)`.
//! - Shifts. LF_DEM does not write which periodic image a pair uses; each interaction's shift is
//!   recovered by [`PeriodicBox::minimum_image`] from the positions, the box and the offset.
//! - Contact states: 0 → lubrication, 1 → frictionless, 2 → frictional (sticking), 3 →
//!   frictional with `sliding = true`.
//! - Forces (critical-load units, F0). `fn_total` is column 12, "norm of the normal part of the
//!   contact force", spring plus dashpot, positive for compression (repulsive; 0 for pairs not
//!   in contact). LF_DEM does not write the spring part separately, so **`fn_spring` is set to
//!   the same value** when reading. `ft` is the norm of the tangential contact force vector
//!   (columns 13–15).
//! - Normalising stress: `# target stress` (the imposed σ̃); when a frame has none (e.g. a
//!   rate-controlled run) the measured shear stress `η_r γ̇` of the `data_*` row at the frame's
//!   strain. The shear rate is `# shear rate`, or the `data_*` row's when absent.
//!
//! # Writing
//! [`write_frames`] (all frames at once) and [`LfdemWriter`] (frame by frame, for a running
//! simulation) invert the mapping. Our frames do not hold velocities, angular velocities,
//! non-affine displacements, angles, lubrication forces, the direction of the tangential force,
//! repulsive forces or per-contact viscosities: those columns are written as 0, except the
//! tangential contact force, written as `ft` times a unit vector perpendicular to the normal
//! (so its norm is right and its direction arbitrary). The normal and the gap are computed from
//! the positions and the stored shift. Numbers are written with the shortest representation
//! that parses back to the same `f64`.

use std::fs::{self, File};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use graph_persistence::PeriodicBox;
use thiserror::Error;

use crate::frame::{Frame, Interaction, InteractionKind};

/// Why LF_DEM files could not be read or written. Every variant names the file (and line).
#[derive(Debug, Error)]
pub enum LfdemError {
    /// A file-system operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A line could not be understood.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// The files of a run disagree with each other or with themselves (frame counts, strains,
    /// boxes, particle counts).
    #[error("{}: {message}", path.display())]
    Mismatch {
        /// The file found inconsistent.
        path: PathBuf,
        /// What disagrees.
        message: String,
    },
    /// No `par_*.dat` with a matching `int_*.dat` in the directory.
    #[error("{}: no LF_DEM run here (expected par_NAME.dat and int_NAME.dat)", dir.display())]
    NoRun {
        /// The directory searched.
        dir: PathBuf,
    },
    /// A `par_*` file without its `int_*` partner (or the reverse).
    #[error("{}: its partner {} is missing", found.display(), missing.display())]
    Unpaired {
        /// The file that exists.
        found: PathBuf,
        /// The partner that does not.
        missing: PathBuf,
    },
    /// Several runs in one directory where one was expected.
    #[error("{}: {} LF_DEM runs ({}); read one with `read_run`", dir.display(), names.len(), names.join(", "))]
    SeveralRuns {
        /// The directory searched.
        dir: PathBuf,
        /// The run names (`NAME` of `par_NAME.dat`).
        names: Vec<String>,
    },
    /// A frame handed to the writer cannot be written.
    #[error("frame {frame}: {message}")]
    BadFrame {
        /// Position of the frame in the slice.
        frame: usize,
        /// Why.
        message: String,
    },
}

type Result<T> = std::result::Result<T, LfdemError>;

/// The largest ratio of two box sides the reader accepts.
pub const MAX_ASPECT: f64 = 1000.0;

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> LfdemError + '_ {
    move |source| LfdemError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn parse_err(path: &Path, line: usize, message: impl Into<String>) -> LfdemError {
    LfdemError::Parse {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

fn mismatch(path: &Path, message: impl Into<String>) -> LfdemError {
    LfdemError::Mismatch {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

// ---------------------------------------------------------------------------------------------
// Finding runs

/// The files of one LF_DEM run: `par_NAME.dat`, `int_NAME.dat` and, if present,
/// `data_NAME.dat`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LfdemRun {
    /// `NAME`, the part of the file names after `par_` and before `.dat`.
    pub name: String,
    /// Particle frames.
    pub par: PathBuf,
    /// Interaction frames.
    pub int: PathBuf,
    /// Time series (shear rate, viscosity), used when a frame header lacks a value.
    pub data: Option<PathBuf>,
}

impl LfdemRun {
    /// The run `NAME` in `dir`, whether or not its files exist.
    pub fn in_dir(dir: &Path, name: &str) -> LfdemRun {
        let data = dir.join(format!("data_{name}.dat"));
        LfdemRun {
            name: name.to_string(),
            par: dir.join(format!("par_{name}.dat")),
            int: dir.join(format!("int_{name}.dat")),
            data: data.exists().then_some(data),
        }
    }
}

/// Every LF_DEM run in `dir` (sorted by name). A `par_` file without its `int_` partner, or
/// the reverse, is an error.
pub fn find_runs(dir: &Path) -> Result<Vec<LfdemRun>> {
    let mut par = Vec::new();
    let mut int = Vec::new();
    for entry in fs::read_dir(dir).map_err(io_err(dir))? {
        let entry = entry.map_err(io_err(dir))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(stem) = name.strip_suffix(".dat") else {
            continue;
        };
        if let Some(run) = stem.strip_prefix("par_") {
            par.push(run.to_string());
        } else if let Some(run) = stem.strip_prefix("int_") {
            int.push(run.to_string());
        }
    }
    par.sort();
    int.sort();
    for name in &int {
        if !par.contains(name) {
            return Err(LfdemError::Unpaired {
                found: dir.join(format!("int_{name}.dat")),
                missing: dir.join(format!("par_{name}.dat")),
            });
        }
    }
    let mut runs = Vec::new();
    for name in par {
        let run = LfdemRun::in_dir(dir, &name);
        if !int.contains(&name) {
            return Err(LfdemError::Unpaired {
                found: run.par,
                missing: run.int,
            });
        }
        runs.push(run);
    }
    Ok(runs)
}

/// Whether `dir` looks like a folder of LF_DEM output (it holds a `par_*.dat` file); lets a
/// caller choose between this reader and our own frame files.
pub fn is_lfdem_dir(dir: &Path) -> bool {
    fs::read_dir(dir)
        .map(|entries| {
            entries.flatten().any(|e| {
                e.file_name()
                    .to_str()
                    .is_some_and(|n| n.starts_with("par_") && n.ends_with(".dat"))
            })
        })
        .unwrap_or(false)
}

/// Reads the single LF_DEM run in `dir` (error if there is none or several).
pub fn read_folder(dir: &Path) -> Result<Vec<Frame>> {
    let mut runs = find_runs(dir)?;
    match runs.len() {
        0 => Err(LfdemError::NoRun {
            dir: dir.to_path_buf(),
        }),
        1 => read_run(&runs.remove(0)),
        _ => Err(LfdemError::SeveralRuns {
            dir: dir.to_path_buf(),
            names: runs.into_iter().map(|r| r.name).collect(),
        }),
    }
}

/// Reads every frame of one run.
pub fn read_run(run: &LfdemRun) -> Result<Vec<Frame>> {
    frames(run)?.collect()
}

/// Streams the frames of one run, one at a time (for runs too large to hold in memory).
pub fn frames(run: &LfdemRun) -> Result<FrameReader> {
    let par = TextFrames::open(&run.par)?;
    let int = TextFrames::open(&run.int)?;
    let geometry = Geometry::from_headers(&par, &int)?;
    Ok(FrameReader {
        par,
        int,
        geometry,
        data_path: run.data.clone(),
        data: None,
        index: 0,
        failed: false,
    })
}

// ---------------------------------------------------------------------------------------------
// Text files

#[derive(Default)]
struct FileHeader {
    np: Option<(usize, usize)>,
    lengths: [Option<(f64, usize)>; 3],
    flow_type: Option<(String, usize)>,
}

struct Row {
    line: usize,
    values: Vec<f64>,
}

struct RawFrame {
    line: usize,
    strain: Option<f64>,
    shear_disp: Option<f64>,
    shear_rate: Option<f64>,
    target_stress: Option<f64>,
    rows: Vec<Row>,
}

/// A frame-header line is `# key : value` with a key that is not a column number.
fn frame_header(line: &str) -> Option<(&str, &str)> {
    let rest = line.strip_prefix('#')?;
    let (key, value) = rest.split_once(':')?;
    let key = key.trim();
    if key.is_empty() || key.starts_with(|c: char| c.is_ascii_digit()) {
        return None;
    }
    Some((key, value.trim()))
}

fn number(path: &Path, line: usize, token: &str, what: &str) -> Result<f64> {
    let v: f64 = token
        .parse()
        .map_err(|_| parse_err(path, line, format!("{what}: `{token}` is not a number")))?;
    if !v.is_finite() {
        return Err(parse_err(
            path,
            line,
            format!("{what}: `{token}` is not finite"),
        ));
    }
    Ok(v)
}

/// Frames of one LF_DEM text file, read lazily.
struct TextFrames {
    path: PathBuf,
    reader: BufReader<File>,
    line_no: usize,
    pending: Option<(usize, String)>,
    header: FileHeader,
}

impl TextFrames {
    fn open(path: &Path) -> Result<TextFrames> {
        let file = File::open(path).map_err(io_err(path))?;
        let mut t = TextFrames {
            path: path.to_path_buf(),
            reader: BufReader::new(file),
            line_no: 0,
            pending: None,
            header: FileHeader::default(),
        };
        t.read_file_header()?;
        Ok(t)
    }

    fn read_line(&mut self) -> Result<Option<(usize, String)>> {
        if let Some(p) = self.pending.take() {
            return Ok(Some(p));
        }
        let mut buf = String::new();
        let n = self
            .reader
            .read_line(&mut buf)
            .map_err(io_err(&self.path))?;
        if n == 0 {
            return Ok(None);
        }
        self.line_no += 1;
        Ok(Some((self.line_no, buf)))
    }

    fn read_file_header(&mut self) -> Result<()> {
        while let Some((no, line)) = self.read_line()? {
            let t = line.trim();
            if t.is_empty() {
                continue;
            }
            if frame_header(t).is_some() {
                self.pending = Some((no, line));
                return Ok(());
            }
            let Some(rest) = t.strip_prefix('#') else {
                return Err(parse_err(
                    &self.path,
                    no,
                    "data line before the first frame header (`# cumulated strain : ...`)",
                ));
            };
            let mut words = rest.split_whitespace();
            let key = words.next().unwrap_or("");
            let value = words.next();
            let axis = match key {
                "Lx" => Some(0),
                "Ly" => Some(1),
                "Lz" => Some(2),
                _ => None,
            };
            if let Some(axis) = axis {
                let v = value.ok_or_else(|| parse_err(&self.path, no, "box length missing"))?;
                let v = number(&self.path, no, v, key)?;
                self.header.lengths[axis] = Some((v, no));
            } else if key == "np" {
                let v = value.ok_or_else(|| parse_err(&self.path, no, "np value missing"))?;
                let n = v.parse().map_err(|_| {
                    parse_err(&self.path, no, format!("np: `{v}` is not a particle count"))
                })?;
                self.header.np = Some((n, no));
            } else if key == "flow_type" {
                self.header.flow_type = value.map(|v| (v.to_string(), no));
            }
        }
        Ok(())
    }

    /// The next frame, or `None` at the end of the file.
    fn next_frame(&mut self) -> Result<Option<RawFrame>> {
        let mut frame: Option<RawFrame> = None;
        while let Some((no, line)) = self.read_line()? {
            let t = line.trim();
            if t.is_empty() {
                continue;
            }
            if let Some((key, value)) = frame_header(t) {
                let f = match &mut frame {
                    Some(f) if !f.rows.is_empty() => {
                        // The next frame starts here.
                        self.pending = Some((no, line));
                        break;
                    }
                    Some(f) => f,
                    None => frame.insert(RawFrame {
                        line: no,
                        strain: None,
                        shear_disp: None,
                        shear_rate: None,
                        target_stress: None,
                        rows: Vec::new(),
                    }),
                };
                let slot = match key {
                    "cumulated strain" => &mut f.strain,
                    "shear disp" => &mut f.shear_disp,
                    "shear rate" => &mut f.shear_rate,
                    "target stress" => &mut f.target_stress,
                    _ => continue,
                };
                let v = value.split_whitespace().next().unwrap_or("");
                *slot = Some(number(&self.path, no, v, key)?);
                continue;
            }
            if t.starts_with('#') {
                continue; // any other comment
            }
            let Some(f) = &mut frame else {
                return Err(parse_err(&self.path, no, "data line outside a frame"));
            };
            let values = t
                .split_whitespace()
                .enumerate()
                .map(|(k, tok)| number(&self.path, no, tok, &format!("column {}", k + 1)))
                .collect::<Result<Vec<f64>>>()?;
            f.rows.push(Row { line: no, values });
        }
        if let Some(f) = &frame {
            if f.strain.is_none() {
                return Err(parse_err(
                    &self.path,
                    f.line,
                    "frame header has no `# cumulated strain`",
                ));
            }
            if f.shear_disp.is_none() {
                return Err(parse_err(
                    &self.path,
                    f.line,
                    "frame header has no `# shear disp`",
                ));
            }
        }
        Ok(frame)
    }
}

// ---------------------------------------------------------------------------------------------
// Geometry and mapping

#[derive(Clone, Copy, Debug)]
struct Geometry {
    dim: usize,
    /// LF_DEM's `[Lx, Ly, Lz]`.
    lf: [f64; 3],
    /// Ours `[L_x, L_y, L_z]`.
    ours: [f64; 3],
    np: Option<usize>,
}

impl Geometry {
    fn from_headers(par: &TextFrames, int: &TextFrames) -> Result<Geometry> {
        let mut lf = [0.0; 3];
        for (k, axis) in ["Lx", "Ly", "Lz"].iter().enumerate() {
            let Some((v, _)) = par.header.lengths[k] else {
                return Err(parse_err(
                    &par.path,
                    1,
                    format!("file header has no `# {axis}` line"),
                ));
            };
            if let Some((w, line)) = int.header.lengths[k] {
                if w != v {
                    return Err(parse_err(
                        &int.path,
                        line,
                        format!("{axis} = {w}, but the par_ file says {v}"),
                    ));
                }
            }
            lf[k] = v;
        }
        for t in [par, int] {
            if let Some((flow, line)) = &t.header.flow_type {
                if flow != "shear" {
                    return Err(parse_err(
                        &t.path,
                        *line,
                        format!("flow_type `{flow}`: only simple shear is supported"),
                    ));
                }
            }
        }
        let dim = if lf[1] == 0.0 { 2 } else { 3 };
        let ours = if dim == 2 {
            [lf[0], lf[2], 0.0]
        } else {
            [lf[0], lf[2], lf[1]]
        };
        // The minimum image searches rows of images in proportion to the box's aspect ratio:
        // sides this far apart are no simulation box, and would make that search endless.
        let axes: &[usize] = if dim == 2 { &[0, 2] } else { &[0, 1, 2] };
        let (long, short) = (
            axes.iter()
                .copied()
                .fold(axes[0], |a, k| if lf[k] > lf[a] { k } else { a }),
            axes.iter()
                .copied()
                .fold(axes[0], |a, k| if lf[k] < lf[a] { k } else { a }),
        );
        if lf[long] > MAX_ASPECT * lf[short] {
            let name = ["Lx", "Ly", "Lz"];
            return Err(parse_err(
                &par.path,
                par.header.lengths[short].map_or(1, |(_, line)| line),
                format!(
                    "box {} = {:?} and {} = {:?}: sides more than {MAX_ASPECT} times apart are not \
                     a simulation box",
                    name[long], lf[long], name[short], lf[short]
                ),
            ));
        }
        let geometry = Geometry {
            dim,
            lf,
            ours,
            np: par.header.np.map(|(n, _)| n),
        };
        geometry
            .periodic_box(0.0)
            .map_err(|e| parse_err(&par.path, 1, format!("box: {e}")))?;
        Ok(geometry)
    }

    fn periodic_box(&self, offset: f64) -> std::result::Result<PeriodicBox, String> {
        let b = if self.dim == 2 {
            PeriodicBox::new_2d(self.ours[0], self.ours[1])
        } else {
            PeriodicBox::new_3d(self.ours[0], self.ours[1], self.ours[2])
        };
        b.and_then(|b| b.with_shear_offset(offset))
            .map_err(|e| e.to_string())
    }

    /// LF_DEM vector → ours (no origin shift).
    fn vector_from_lf(&self, v: [f64; 3]) -> [f64; 3] {
        if self.dim == 2 {
            [v[0], v[2], 0.0]
        } else {
            [v[0], v[2], -v[1]]
        }
    }

    /// Our vector → LF_DEM's (no origin shift).
    fn vector_to_lf(&self, v: [f64; 3]) -> [f64; 3] {
        if self.dim == 2 {
            [v[0], 0.0, v[1]]
        } else {
            [v[0], -v[2], v[1]]
        }
    }

    /// LF_DEM centred position → ours, before wrapping.
    fn position_from_lf(&self, p: [f64; 3]) -> [f64; 3] {
        let v = self.vector_from_lf(p);
        let mut out = [0.0; 3];
        for k in 0..self.dim {
            out[k] = v[k] + 0.5 * self.ours[k];
        }
        out
    }

    /// Our position in `[0, L)` → LF_DEM's centred one.
    fn position_to_lf(&self, p: [f64; 3]) -> [f64; 3] {
        let mut centred = [0.0; 3];
        for k in 0..self.dim {
            centred[k] = p[k] - 0.5 * self.ours[k];
        }
        self.vector_to_lf(centred)
    }
}

// ---------------------------------------------------------------------------------------------
// data_ fallback

struct DataRow {
    strain: f64,
    shear_rate: f64,
    viscosity: f64,
}

fn read_data(path: &Path) -> Result<Vec<DataRow>> {
    let file = File::open(path).map_err(io_err(path))?;
    let mut rows = Vec::new();
    for (k, line) in BufReader::new(file).lines().enumerate() {
        let line = line.map_err(io_err(path))?;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let tok: Vec<&str> = t.split_whitespace().collect();
        if tok.len() < 4 {
            return Err(parse_err(
                path,
                k + 1,
                format!("{} columns; a data_ row needs at least 4", tok.len()),
            ));
        }
        rows.push(DataRow {
            strain: number(path, k + 1, tok[1], "strain (column 2)")?,
            shear_rate: number(path, k + 1, tok[2], "shear rate (column 3)")?,
            viscosity: number(path, k + 1, tok[3], "viscosity (column 4)")?,
        });
    }
    Ok(rows)
}

/// The data_ row at `strain` (nearest, within printing round-off).
fn data_row(rows: &[DataRow], strain: f64) -> Option<&DataRow> {
    let best = rows.iter().min_by(|a, b| {
        (a.strain - strain)
            .abs()
            .total_cmp(&(b.strain - strain).abs())
    })?;
    ((best.strain - strain).abs() <= 1e-5 * strain.abs().max(1.0)).then_some(best)
}

// ---------------------------------------------------------------------------------------------
// Frames

/// Iterator over the frames of one LF_DEM run (see [`frames`]). Stops after the first error.
pub struct FrameReader {
    par: TextFrames,
    int: TextFrames,
    geometry: Geometry,
    data_path: Option<PathBuf>,
    data: Option<Vec<DataRow>>,
    index: usize,
    failed: bool,
}

impl FrameReader {
    /// Dimension of the run (2 when LF_DEM's `Ly` is 0).
    pub fn dim(&self) -> usize {
        self.geometry.dim
    }

    /// Our box `[L_x, L_y, L_z]` (LF_DEM's `[Lx, Lz, Ly]` in 3D, `[Lx, Lz, 0]` in 2D).
    pub fn box_lengths(&self) -> [f64; 3] {
        self.geometry.ours
    }

    fn fallback(&mut self, frame: &RawFrame, what: &str) -> Result<&DataRow> {
        let strain = frame.strain.unwrap_or(0.0);
        let Some(path) = self.data_path.clone() else {
            return Err(parse_err(
                &self.par.path,
                frame.line,
                format!("frame header has no `# {what}` and the run has no data_ file"),
            ));
        };
        if self.data.is_none() {
            self.data = Some(read_data(&path)?);
        }
        let rows = self.data.as_deref().unwrap_or(&[]);
        data_row(rows, strain).ok_or_else(|| {
            parse_err(
                &self.par.path,
                frame.line,
                format!(
                    "frame header has no `# {what}` and {} has no row at strain {strain}",
                    path.display()
                ),
            )
        })
    }

    fn next_frame(&mut self) -> Result<Option<Frame>> {
        let par = self.par.next_frame()?;
        let int = self.int.next_frame()?;
        let (par, int) = match (par, int) {
            (None, None) => return Ok(None),
            (Some(p), Some(i)) => (p, i),
            (Some(p), None) => {
                return Err(mismatch(
                    &self.int.path,
                    format!(
                        "ends after {} frames, but {} line {} starts another",
                        self.index,
                        self.par.path.display(),
                        p.line
                    ),
                ))
            }
            (None, Some(i)) => {
                return Err(mismatch(
                    &self.par.path,
                    format!(
                        "ends after {} frames, but {} line {} starts another",
                        self.index,
                        self.int.path.display(),
                        i.line
                    ),
                ))
            }
        };
        if par.strain != int.strain || par.shear_disp != int.shear_disp {
            return Err(parse_err(
                &self.int.path,
                int.line,
                format!(
                    "frame {} is at strain {:?} with shear disp {:?}, but the par_ frame (line {}) \
                     at {:?} with {:?}",
                    self.index, int.strain, int.shear_disp, par.line, par.strain, par.shear_disp
                ),
            ));
        }
        let strain = par.strain.unwrap_or_default();
        let shear_rate = match par.shear_rate.or(int.shear_rate) {
            Some(r) => r,
            None => self.fallback(&par, "shear rate")?.shear_rate,
        };
        let stress = match par.target_stress.or(int.target_stress) {
            Some(s) => s,
            None => {
                let row = self.fallback(&par, "target stress")?;
                row.viscosity * row.shear_rate
            }
        };
        let g = self.geometry;
        let pbox = g
            .periodic_box(par.shear_disp.unwrap_or_default())
            .map_err(|e| parse_err(&self.par.path, par.line, format!("shear disp: {e}")))?;

        // Particles.
        let n = par.rows.len();
        if let Some(np) = g.np {
            if np != n {
                return Err(parse_err(
                    &self.par.path,
                    par.line,
                    format!(
                        "frame {} has {n} particle lines, the header says np {np}",
                        self.index
                    ),
                ));
            }
        }
        let mut radii = Vec::with_capacity(n);
        let mut positions = Vec::with_capacity(n);
        for (k, row) in par.rows.iter().enumerate() {
            let v = &row.values;
            if v.len() < 5 {
                return Err(parse_err(
                    &self.par.path,
                    row.line,
                    format!("{} columns; a particle line needs at least 5", v.len()),
                ));
            }
            if v[0] != k as f64 {
                return Err(parse_err(
                    &self.par.path,
                    row.line,
                    format!("particle index {} where {k} was expected", v[0]),
                ));
            }
            if v[1] <= 0.0 {
                return Err(parse_err(
                    &self.par.path,
                    row.line,
                    format!("radius {} is not positive", v[1]),
                ));
            }
            // LF_DEM's positions are centred, within half a box of 0; beyond a whole box the
            // file is corrupt (and a position of 1e308 cannot be wrapped into the cell).
            for (a, name) in [(0, "x"), (1, "y"), (2, "z")] {
                let x = v[2 + a];
                if g.lf[a] > 0.0 && x.abs() > g.lf[a] {
                    return Err(parse_err(
                        &self.par.path,
                        row.line,
                        format!(
                            "particle {k}: position {name} = {x:?} lies more than a box length \
                             from the centre (LF_DEM's positions are centred, within ±L{name}/2; \
                             L{name} = {:?})",
                            g.lf[a]
                        ),
                    ));
                }
            }
            radii.push(v[1]);
            let (p, _) = pbox.wrap(g.position_from_lf([v[2], v[3], v[4]]));
            positions.push(p);
        }

        // Interactions.
        let mut interactions = Vec::with_capacity(int.rows.len());
        for row in &int.rows {
            let v = &row.values;
            let here = |m: String| parse_err(&self.int.path, row.line, m);
            if v.len() < 15 {
                return Err(here(format!(
                    "{} columns; an interaction line needs at least 15",
                    v.len()
                )));
            }
            let index = |x: f64, what: &str| -> Result<usize> {
                if x.fract() == 0.0 && x >= 0.0 && x < n as f64 {
                    Ok(x as usize)
                } else {
                    Err(here(format!(
                        "{what} {x} is not a particle of the frame's {n}"
                    )))
                }
            };
            let i = index(v[0], "particle 1")?;
            let j = index(v[1], "particle 2")?;
            let state = if v[2].fract() == 0.0 { v[2] as i64 } else { -1 };
            let (kind, sliding) = match state {
                0 => (InteractionKind::Lubrication, false),
                1 => (InteractionKind::Frictionless, false),
                2 => (InteractionKind::Frictional, false),
                3 => (InteractionKind::Frictional, true),
                _ => {
                    return Err(here(format!(
                        "contact state {} (expected 0, 1, 2 or 3)",
                        v[2]
                    )))
                }
            };
            let fn_total = v[11];
            let ft = (v[12] * v[12] + v[13] * v[13] + v[14] * v[14]).sqrt();
            let (_, shift) = pbox.minimum_image(positions[i], positions[j]);
            interactions.push(Interaction {
                i,
                j,
                kind,
                sliding,
                fn_total,
                fn_spring: fn_total,
                ft,
                shift,
            });
        }
        self.index += 1;
        Ok(Some(Frame {
            dim: g.dim,
            strain,
            shear_offset: pbox.shear_offset(),
            box_lengths: g.ours,
            shear_rate,
            stress,
            radii,
            positions,
            interactions,
        }))
    }
}

impl Iterator for FrameReader {
    type Item = Result<Frame>;

    fn next(&mut self) -> Option<Result<Frame>> {
        if self.failed {
            return None;
        }
        let out = self.next_frame().transpose();
        if matches!(out, Some(Err(_))) {
            self.failed = true;
        }
        out
    }
}

// ---------------------------------------------------------------------------------------------
// Writing

/// Shortest text that parses back to the same `f64`, in exponent form for very small or large
/// magnitudes (so that no line grows to hundreds of digits).
fn num(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn geometry_of(first: &Frame) -> Result<Geometry> {
    if first.dim != 2 && first.dim != 3 {
        return Err(LfdemError::BadFrame {
            frame: 0,
            message: format!("dimension {} is not 2 or 3", first.dim),
        });
    }
    let l = first.box_lengths;
    let geometry = Geometry {
        dim: first.dim,
        lf: if first.dim == 2 {
            [l[0], 0.0, l[1]]
        } else {
            [l[0], l[2], l[1]]
        },
        ours: l,
        np: Some(first.radii.len()),
    };
    geometry
        .periodic_box(0.0)
        .map_err(|e| LfdemError::BadFrame {
            frame: 0,
            message: format!("box: {e}"),
        })?;
    Ok(geometry)
}

/// Checks that frame `k` can go into a file whose header was made from `g`.
fn check_frame(g: &Geometry, k: usize, f: &Frame) -> Result<PeriodicBox> {
    let bad = |message: String| LfdemError::BadFrame { frame: k, message };
    if f.dim != g.dim || f.box_lengths != g.ours {
        return Err(bad(
            "an LF_DEM file holds one box: every frame must share the first frame's dimension \
             and box"
                .into(),
        ));
    }
    let n = g.np.unwrap_or(0);
    if f.radii.len() != n || f.positions.len() != n {
        return Err(bad(format!(
            "{} radii and {} positions; every frame must have the first frame's {n} particles",
            f.radii.len(),
            f.positions.len()
        )));
    }
    for (m, it) in f.interactions.iter().enumerate() {
        if it.i >= n || it.j >= n {
            return Err(bad(format!(
                "interaction {m} ({}, {}) beyond the {n} particles",
                it.i, it.j
            )));
        }
    }
    g.periodic_box(f.shear_offset)
        .map_err(|e| bad(format!("box: {e}")))
}

fn file_header(out: &mut impl Write, g: &Geometry, frame: &Frame) -> std::io::Result<()> {
    let volume: f64 = g.ours[..g.dim].iter().product();
    let filled: f64 = frame
        .radii
        .iter()
        .map(|a| {
            if g.dim == 2 {
                std::f64::consts::PI * a * a
            } else {
                4.0 / 3.0 * std::f64::consts::PI * a * a * a
            }
        })
        .sum();
    writeln!(
        out,
        "# LF_DEM version suspension-{}",
        env!("CARGO_PKG_VERSION")
    )?;
    writeln!(out, "# np {}", frame.radii.len())?;
    writeln!(out, "# VF {}", num(filled / volume))?;
    writeln!(out, "# Lx {}", num(g.lf[0]))?;
    writeln!(out, "# Ly {}", num(g.lf[1]))?;
    writeln!(out, "# Lz {}", num(g.lf[2]))?;
    writeln!(out, "# flow_type shear")?;
    writeln!(out, "# data in critical_load units.")
}

fn frame_header_lines(out: &mut impl Write, f: &Frame) -> std::io::Result<()> {
    writeln!(out, "# cumulated strain : {}", num(f.strain))?;
    writeln!(out, "# shear disp : {}", num(f.shear_offset))?;
    writeln!(out, "# shear rate : {}", num(f.shear_rate))?;
    writeln!(out, "# target stress : {}", num(f.stress))
}

const PAR_COLUMNS: &[&str] = &[
    "#1: particle index",
    "#2: radius",
    "#3-5: position (x, y, z)",
    "#6-8: velocity (x, y, z)",
    "#9-11: angular velocity (x, y, z)",
    "#12-14: non affine displacement (x, y, z)",
];

const INT_COLUMNS: &[&str] = &[
    "#1: particle 1 label",
    "#2: particle 2 label",
    "#3: contact state (0 = no contact, 1 = frictionless contact, 2 = non-sliding frictional, 3 \
     = sliding frictional)",
    "#4-6: normal vector, oriented from particle 1 to particle 2",
    "#7: dimensionless gap = s-2, s = 2r/(a1+a2)",
    "#8: normal part of the lubrication force (positive for compression)",
    "#9-11: tangential part of the lubrication force",
    "#12: norm of the normal part of the contact force",
    "#13-15: tangential part of the contact force",
    "#16: norm of the normal repulsive force",
    "#17: Viscosity contribution of contact xF",
];

fn write_par_frame(out: &mut impl Write, g: &Geometry, f: &Frame) -> std::io::Result<()> {
    frame_header_lines(out, f)?;
    let zeros = if g.dim == 2 { 10 } else { 9 };
    for (k, (a, x)) in f.radii.iter().zip(&f.positions).enumerate() {
        let p = g.position_to_lf(*x);
        write!(
            out,
            "{k} {} {} {} {}",
            num(*a),
            num(p[0]),
            num(p[1]),
            num(p[2])
        )?;
        for _ in 0..zeros {
            write!(out, " 0")?;
        }
        writeln!(out)?;
    }
    Ok(())
}

/// A unit vector perpendicular to the unit vector `n` (ours), in the flow–gradient plane when
/// possible.
fn tangent(n: [f64; 3]) -> [f64; 3] {
    // t = ẑ × n, or x̂ × n when n is along z.
    let t = [-n[1], n[0], 0.0];
    let norm = (t[0] * t[0] + t[1] * t[1]).sqrt();
    if norm > 1e-6 {
        return [t[0] / norm, t[1] / norm, 0.0];
    }
    let t = [0.0, -n[2], n[1]];
    let norm = (t[1] * t[1] + t[2] * t[2]).sqrt();
    [0.0, t[1] / norm, t[2] / norm]
}

fn write_int_frame(
    out: &mut impl Write,
    g: &Geometry,
    pbox: &PeriodicBox,
    f: &Frame,
) -> std::io::Result<()> {
    frame_header_lines(out, f)?;
    for it in &f.interactions {
        let (xi, xj) = (f.positions[it.i], f.positions[it.j]);
        let t = pbox.translation(it.shift);
        let r = [
            xj[0] + t[0] - xi[0],
            xj[1] + t[1] - xi[1],
            xj[2] + t[2] - xi[2],
        ];
        let dist = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        let n = if dist > 0.0 {
            [r[0] / dist, r[1] / dist, r[2] / dist]
        } else {
            [1.0, 0.0, 0.0]
        };
        let gap = 2.0 * dist / (f.radii[it.i] + f.radii[it.j]) - 2.0;
        let tv = tangent(n).map(|c| c * it.ft);
        let state = match (it.kind, it.sliding) {
            (InteractionKind::Lubrication, _) => 0,
            (InteractionKind::Frictionless, _) => 1,
            (InteractionKind::Frictional, false) => 2,
            (InteractionKind::Frictional, true) => 3,
        };
        let nl = g.vector_to_lf(n);
        let tl = g.vector_to_lf(tv);
        writeln!(
            out,
            "{} {} {state} {} {} {} {} 0 0 0 0 {} {} {} {} 0 0",
            it.i,
            it.j,
            num(nl[0]),
            num(nl[1]),
            num(nl[2]),
            num(gap),
            num(it.fn_total),
            num(tl[0]),
            num(tl[1]),
            num(tl[2]),
        )?;
    }
    Ok(())
}

/// Writes frames one at a time into `par_NAME.dat` and `int_NAME.dat` (for a simulator that
/// produces frames as it runs). The file headers are made from the first frame; every later
/// frame must share its dimension, box and particle count. Each frame is flushed to the files
/// as it is written, so a killed writer leaves whole frames plus at most one partial one (which
/// the reader reports as an error naming its line).
pub struct LfdemWriter {
    run: LfdemRun,
    par: BufWriter<File>,
    int: BufWriter<File>,
    geometry: Option<Geometry>,
    frames: usize,
}

impl LfdemWriter {
    /// Creates (or truncates) `dir/par_NAME.dat` and `dir/int_NAME.dat`; `dir` is created if
    /// needed.
    pub fn create(dir: &Path, name: &str) -> Result<LfdemWriter> {
        if name.is_empty() || name.contains(['/', '\\']) {
            return Err(LfdemError::BadFrame {
                frame: 0,
                message: format!("run name `{name}` must be a plain, non-empty file-name part"),
            });
        }
        fs::create_dir_all(dir).map_err(io_err(dir))?;
        let run = LfdemRun {
            name: name.to_string(),
            par: dir.join(format!("par_{name}.dat")),
            int: dir.join(format!("int_{name}.dat")),
            data: None,
        };
        // Written under hidden names and renamed by `finish`, so that an export cut short
        // never looks like a complete run.
        let par_tmp = partial_name(&run.par);
        let int_tmp = partial_name(&run.int);
        let par = BufWriter::new(File::create(&par_tmp).map_err(io_err(&par_tmp))?);
        let int = BufWriter::new(File::create(&int_tmp).map_err(io_err(&int_tmp))?);
        Ok(LfdemWriter {
            run,
            par,
            int,
            geometry: None,
            frames: 0,
        })
    }

    /// Appends one frame to both files.
    pub fn write(&mut self, frame: &Frame) -> Result<()> {
        let k = self.frames;
        let g = match self.geometry {
            Some(g) => g,
            None => {
                let g = geometry_of(frame)?;
                // Validate before the header goes out, so a refused first frame writes nothing.
                check_frame(&g, k, frame)?;
                let par_path = self.run.par.clone();
                let int_path = self.run.int.clone();
                file_header(&mut self.par, &g, frame)
                    .and_then(|_| {
                        PAR_COLUMNS
                            .iter()
                            .try_for_each(|l| writeln!(self.par, "{l}"))
                    })
                    .and_then(|_| {
                        if g.dim == 2 {
                            writeln!(self.par, "#15: angle")
                        } else {
                            Ok(())
                        }
                    })
                    .and_then(|_| writeln!(self.par))
                    .map_err(io_err(&par_path))?;
                file_header(&mut self.int, &g, frame)
                    .and_then(|_| {
                        INT_COLUMNS
                            .iter()
                            .try_for_each(|l| writeln!(self.int, "{l}"))
                    })
                    .and_then(|_| writeln!(self.int))
                    .map_err(io_err(&int_path))?;
                self.geometry = Some(g);
                g
            }
        };
        let pbox = check_frame(&g, k, frame)?;
        write_par_frame(&mut self.par, &g, frame)
            .and_then(|_| self.par.flush())
            .map_err(io_err(&self.run.par))?;
        write_int_frame(&mut self.int, &g, &pbox, frame)
            .and_then(|_| self.int.flush())
            .map_err(io_err(&self.run.int))?;
        self.frames += 1;
        Ok(())
    }

    /// Number of frames written so far.
    pub fn frames_written(&self) -> usize {
        self.frames
    }

    /// Flushes both files to disk and returns the run's paths.
    pub fn finish(self) -> Result<LfdemRun> {
        let LfdemWriter { run, par, int, .. } = self;
        for (w, path) in [(par, &run.par), (int, &run.int)] {
            let tmp = partial_name(path);
            let file = w.into_inner().map_err(|e| io_err(&tmp)(e.into_error()))?;
            file.sync_all().map_err(io_err(&tmp))?;
            fs::rename(&tmp, path).map_err(io_err(path))?;
        }
        Ok(run)
    }
}

/// The hidden name a file is written under until it is complete.
fn partial_name(path: &Path) -> PathBuf {
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(".partial");
    path.with_file_name(name)
}

/// Writes `frames` as LF_DEM text files `par_NAME.dat` and `int_NAME.dat` in `dir` (created if
/// needed; existing files replaced) and returns the run. All frames must share one dimension,
/// box and particle count (an LF_DEM file has one header); they are all checked before anything
/// is written. What our frames do not hold is written as 0 (see the module documentation).
pub fn write_frames(dir: &Path, name: &str, frames: &[Frame]) -> Result<LfdemRun> {
    let Some(first) = frames.first() else {
        return Err(LfdemError::BadFrame {
            frame: 0,
            message: "no frames to write".into(),
        });
    };
    let g = geometry_of(first)?;
    for (k, f) in frames.iter().enumerate() {
        check_frame(&g, k, f)?;
    }
    let mut w = LfdemWriter::create(dir, name)?;
    for f in frames {
        w.write(f)?;
    }
    w.finish()
}
