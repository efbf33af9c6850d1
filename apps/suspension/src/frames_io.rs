//! Frame files: the interaction network of a run, stored as Parquet so that a Python user reads
//! it with `pandas.read_parquet` or `pyarrow.parquet` and nothing of ours.
//!
//! # Layout
//! A run's frames live in one directory (by convention `RUN/frames`, [`FRAMES_SUBDIR`]) with two
//! tables, each split into chunks of consecutive frames:
//! ```text
//! frames/particles/chunk-000000.parquet      one row per particle per frame
//! frames/interactions/chunk-000000.parquet   one row per interacting pair per frame
//! frames/particles/chunk-000001.parquet ...
//! ```
//! `pandas.read_parquet("RUN/frames/particles")` reads a whole table of a run at once (files
//! whose names start with `.` are skipped by pyarrow, and our temporary files do).
//!
//! # Crash safety
//! A Parquet file is unreadable until its footer is written, so a chunk is written to
//! `.chunk-NNNNNN.parquet.tmp` in each table directory, flushed to disk (`fsync`), and renamed:
//! the interactions file first, the particles file last. **A chunk exists exactly when its
//! particles file exists**; an interactions file without its particles file is the leftover of
//! a killed writer and is ignored by [`read_run`] (and removed by [`remove_chunks_from`] and
//! overwritten by the next [`write_chunk`] of that index).
//!
//! # Schema (format version 1)
//! Per-frame metadata is repeated on every row (dictionary-encoded, so nearly free):
//!
//! `particles`: `frame` (i64, 0-based index of the frame in the run), `dim` (i32, 2 or 3),
//! `strain` (f64, γ), `shear_offset` (f64, Lees–Edwards Δx ∈ [0, L_x)), `lx`, `ly`, `lz` (f64,
//! box; `lz = 0` in 2D), `shear_rate` (f64, γ̇/γ̇0), `stress` (f64, the stress that normalises
//! network forces, F = f_n/stress), `i` (i32, particle index), `radius`, `x`, `y`, `z` (f64,
//! position in the primary cell `[0, L)`, `z = 0` in 2D).
//!
//! `interactions`: `frame` (i64), `strain` (f64), `stress` (f64), `i`, `j` (i32), `kind`
//! (string: `lubrication`, `frictionless` or `frictional`), `sliding` (bool), `fn_total` (f64,
//! normal contact force spring + dashpot, F0 units, positive repulsive), `fn_spring` (f64),
//! `ft` (f64, |tangential contact force|), `sx`, `sy`, `sz` (i32, lattice shift of j's image
//! seen from i, the convention of apps/DESIGN.md).
//!
//! Every file carries key–value metadata: `suspension.format` (`1`), `suspension.first_frame`,
//! `suspension.frames`, `suspension.table`, and the units and force normalisation in words.
//!
//! # Damaged files
//! Before the Parquet decoder reads a file, its layout is checked page header by page header
//! (sizes, encodings, the dictionary before the pages that use it, rows the file can hold), so
//! that a damaged or foreign file is an error naming the column and the byte, not a panic or
//! a large allocation inside the decoder.

use std::collections::BTreeSet;
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType};
use parquet::column::reader::ColumnReader;
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int32Type, Int64Type};
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::{ColumnPath, Type};
use thiserror::Error;

use crate::frame::{Frame, Interaction, InteractionKind};

/// The conventional name of the frames directory inside a run directory (`RUN/frames`).
pub const FRAMES_SUBDIR: &str = "frames";
/// The table of particles (one row per particle per frame).
pub const PARTICLES_TABLE: &str = "particles";
/// The table of interactions (one row per interacting pair per frame).
pub const INTERACTIONS_TABLE: &str = "interactions";
/// Marker file in a frames directory: the chunks before the first one present were lost on
/// purpose (a run continued from a checkpoint archived without its frames). With it, reading
/// starts at the first chunk present; without it, a chunk missing at the start is an error.
pub const LOST_PREFIX_MARKER: &str = "LOST-PREFIX";
/// The format version written into every file's metadata (`suspension.format`).
pub const FORMAT_VERSION: u32 = 1;

const UNITS: &str = "lengths in units of the small radius a; forces in units of the critical \
                     load F0; stress in units of F0/(6 pi a^2); shear_rate in units of \
                     F0/(6 pi eta0 a^2)";
const NORMALISATION: &str = "F = fn_total / stress (the imposed stress under stress control, the \
                             frame's measured shear stress under rate control)";

/// Why frames could not be written or read. Every variant names the file or directory.
#[derive(Debug, Error)]
pub enum FramesError {
    /// A file-system operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The Parquet library could not write or decode the file (truncated, corrupt, not Parquet).
    #[error("{}: not a readable Parquet frame file: {source}", path.display())]
    Parquet {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: ParquetError,
    },
    /// The file is valid Parquet but not a frame table of ours (missing or mistyped column,
    /// inconsistent rows, unknown interaction kind, ...).
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file concerned.
        path: PathBuf,
        /// What is wrong, and where.
        message: String,
    },
    /// A frame handed to the writer is inconsistent (array lengths, indices, dimension).
    #[error("frame {frame} of chunk {chunk}: {message}")]
    BadFrame {
        /// The chunk being written.
        chunk: usize,
        /// Position of the frame in the slice passed to the writer.
        frame: usize,
        /// What is wrong.
        message: String,
    },
    /// A chunk that must exist does not (a gap in the chunk sequence, or the previous chunk
    /// when numbering a new one).
    #[error("{}: chunk {chunk} is missing ({reason})", dir.display())]
    MissingChunk {
        /// The frames directory.
        dir: PathBuf,
        /// The missing chunk index.
        chunk: usize,
        /// Why it was needed.
        reason: String,
    },
    /// `write_chunk` was given no frames.
    #[error("{}: refusing to write chunk {chunk} with no frames", dir.display())]
    Empty {
        /// The frames directory.
        dir: PathBuf,
        /// The chunk index.
        chunk: usize,
    },
}

type Result<T> = std::result::Result<T, FramesError>;

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> FramesError + '_ {
    move |source| FramesError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn pq_err(path: &Path) -> impl FnOnce(ParquetError) -> FramesError + '_ {
    move |source| FramesError::Parquet {
        path: path.to_path_buf(),
        source,
    }
}

fn invalid(path: &Path, message: impl Into<String>) -> FramesError {
    FramesError::Invalid {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// The file name of chunk `index` in either table: `chunk-NNNNNN.parquet`.
pub fn chunk_file_name(index: usize) -> String {
    format!("chunk-{index:06}.parquet")
}

/// Path of chunk `index` of `table` ([`PARTICLES_TABLE`] or [`INTERACTIONS_TABLE`]).
pub fn chunk_path(dir: &Path, table: &str, index: usize) -> PathBuf {
    dir.join(table).join(chunk_file_name(index))
}

fn temp_path(dir: &Path, table: &str, index: usize) -> PathBuf {
    dir.join(table)
        .join(format!(".{}.tmp", chunk_file_name(index)))
}

/// Parses `chunk-NNNNNN.parquet` (at least 6 digits); `None` for any other name, temporary
/// files included.
fn parse_chunk_name(name: &str) -> Option<usize> {
    let digits = name.strip_prefix("chunk-")?.strip_suffix(".parquet")?;
    if digits.len() < 6 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

fn is_temp_name(name: &str) -> bool {
    name.starts_with(".chunk-") && name.ends_with(".parquet.tmp")
}

/// Indices of the complete chunks of a frames directory (those whose particles file exists),
/// in increasing order. A missing directory has no chunks.
pub fn list_chunks(dir: &Path) -> Result<Vec<usize>> {
    let table = dir.join(PARTICLES_TABLE);
    Ok(table_chunks(&table)?.into_iter().collect())
}

fn table_chunks(table: &Path) -> Result<BTreeSet<usize>> {
    let mut out = BTreeSet::new();
    let entries = match fs::read_dir(table) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(io_err(table)(e)),
    };
    for entry in entries {
        let entry = entry.map_err(io_err(table))?;
        if let Some(index) = entry.file_name().to_str().and_then(parse_chunk_name) {
            out.insert(index);
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Columns

enum Col {
    F64(Vec<f64>),
    I64(Vec<i64>),
    I32(Vec<i32>),
    Bool(Vec<bool>),
    Str(Vec<ByteArray>),
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum ColType {
    F64,
    I64,
    I32,
    Bool,
    Str,
}

impl ColType {
    fn physical(self) -> PhysicalType {
        match self {
            ColType::F64 => PhysicalType::DOUBLE,
            ColType::I64 => PhysicalType::INT64,
            ColType::I32 => PhysicalType::INT32,
            ColType::Bool => PhysicalType::BOOLEAN,
            ColType::Str => PhysicalType::BYTE_ARRAY,
        }
    }
    fn name(self) -> &'static str {
        match self {
            ColType::F64 => "double",
            ColType::I64 => "int64",
            ColType::I32 => "int32",
            ColType::Bool => "boolean",
            ColType::Str => "string",
        }
    }
}

/// Columns of the particles table, in file order. The `bool` says whether the column is
/// per-frame metadata (dictionary-encoded).
const PARTICLE_COLUMNS: &[(&str, ColType, bool)] = &[
    ("frame", ColType::I64, true),
    ("dim", ColType::I32, true),
    ("strain", ColType::F64, true),
    ("shear_offset", ColType::F64, true),
    ("lx", ColType::F64, true),
    ("ly", ColType::F64, true),
    ("lz", ColType::F64, true),
    ("shear_rate", ColType::F64, true),
    ("stress", ColType::F64, true),
    ("i", ColType::I32, false),
    ("radius", ColType::F64, true),
    ("x", ColType::F64, false),
    ("y", ColType::F64, false),
    ("z", ColType::F64, false),
];

/// Columns of the interactions table, in file order.
const INTERACTION_COLUMNS: &[(&str, ColType, bool)] = &[
    ("frame", ColType::I64, true),
    ("strain", ColType::F64, true),
    ("stress", ColType::F64, true),
    ("i", ColType::I32, false),
    ("j", ColType::I32, false),
    ("kind", ColType::Str, true),
    ("sliding", ColType::Bool, false),
    ("fn_total", ColType::F64, false),
    ("fn_spring", ColType::F64, false),
    ("ft", ColType::F64, false),
    ("sx", ColType::I32, true),
    ("sy", ColType::I32, true),
    ("sz", ColType::I32, true),
];

fn schema(
    table: &str,
    columns: &[(&str, ColType, bool)],
) -> std::result::Result<Type, ParquetError> {
    let mut fields = Vec::with_capacity(columns.len());
    for &(name, ty, _) in columns {
        let mut b =
            Type::primitive_type_builder(name, ty.physical()).with_repetition(Repetition::REQUIRED);
        if ty == ColType::Str {
            b = b.with_logical_type(Some(LogicalType::String));
        }
        fields.push(Arc::new(b.build()?));
    }
    Type::group_type_builder(table).with_fields(fields).build()
}

// ---------------------------------------------------------------------------------------------
// Writing

fn to_i32(value: usize, what: &str, chunk: usize, frame: usize) -> Result<i32> {
    i32::try_from(value).map_err(|_| FramesError::BadFrame {
        chunk,
        frame,
        message: format!("{what} {value} does not fit the file's 32-bit column"),
    })
}

fn check_frame(chunk: usize, k: usize, f: &Frame) -> Result<()> {
    let bad = |message: String| FramesError::BadFrame {
        chunk,
        frame: k,
        message,
    };
    if f.dim != 2 && f.dim != 3 {
        return Err(bad(format!("dimension must be 2 or 3, got {}", f.dim)));
    }
    if f.radii.is_empty() {
        return Err(bad("frame has no particles".into()));
    }
    if f.radii.len() != f.positions.len() {
        return Err(bad(format!(
            "{} radii but {} positions",
            f.radii.len(),
            f.positions.len()
        )));
    }
    let n = f.radii.len();
    for (m, it) in f.interactions.iter().enumerate() {
        if it.i >= n || it.j >= n {
            return Err(bad(format!(
                "interaction {m} ({}, {}) names a particle beyond the {n} of the frame",
                it.i, it.j
            )));
        }
    }
    Ok(())
}

fn particle_columns(chunk: usize, first_frame: usize, frames: &[Frame]) -> Result<Vec<Col>> {
    let rows: usize = frames.iter().map(|f| f.radii.len()).sum();
    let mut frame = Vec::with_capacity(rows);
    let mut dim = Vec::with_capacity(rows);
    let mut meta: [Vec<f64>; 7] = std::array::from_fn(|_| Vec::with_capacity(rows));
    let mut idx = Vec::with_capacity(rows);
    let mut radius = Vec::with_capacity(rows);
    let mut xyz: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(rows));
    for (k, f) in frames.iter().enumerate() {
        let fi = (first_frame + k) as i64;
        let d = f.dim as i32;
        let m = [
            f.strain,
            f.shear_offset,
            f.box_lengths[0],
            f.box_lengths[1],
            f.box_lengths[2],
            f.shear_rate,
            f.stress,
        ];
        for (p, (&r, x)) in f.radii.iter().zip(&f.positions).enumerate() {
            frame.push(fi);
            dim.push(d);
            for (col, &v) in meta.iter_mut().zip(&m) {
                col.push(v);
            }
            idx.push(to_i32(p, "particle index", chunk, k)?);
            radius.push(r);
            for (col, &v) in xyz.iter_mut().zip(x) {
                col.push(v);
            }
        }
    }
    let [strain, offset, lx, ly, lz, rate, stress] = meta;
    let [x, y, z] = xyz;
    Ok(vec![
        Col::I64(frame),
        Col::I32(dim),
        Col::F64(strain),
        Col::F64(offset),
        Col::F64(lx),
        Col::F64(ly),
        Col::F64(lz),
        Col::F64(rate),
        Col::F64(stress),
        Col::I32(idx),
        Col::F64(radius),
        Col::F64(x),
        Col::F64(y),
        Col::F64(z),
    ])
}

fn interaction_columns(chunk: usize, first_frame: usize, frames: &[Frame]) -> Result<Vec<Col>> {
    let rows: usize = frames.iter().map(|f| f.interactions.len()).sum();
    let mut frame = Vec::with_capacity(rows);
    let mut strain = Vec::with_capacity(rows);
    let mut stress = Vec::with_capacity(rows);
    let mut ii = Vec::with_capacity(rows);
    let mut jj = Vec::with_capacity(rows);
    let mut kind = Vec::with_capacity(rows);
    let mut sliding = Vec::with_capacity(rows);
    let mut forces: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(rows));
    let mut shifts: [Vec<i32>; 3] = std::array::from_fn(|_| Vec::with_capacity(rows));
    for (k, f) in frames.iter().enumerate() {
        let fi = (first_frame + k) as i64;
        for it in &f.interactions {
            frame.push(fi);
            strain.push(f.strain);
            stress.push(f.stress);
            ii.push(to_i32(it.i, "particle index", chunk, k)?);
            jj.push(to_i32(it.j, "particle index", chunk, k)?);
            kind.push(ByteArray::from(it.kind.as_str()));
            sliding.push(it.sliding);
            for (col, v) in forces.iter_mut().zip([it.fn_total, it.fn_spring, it.ft]) {
                col.push(v);
            }
            for (col, &s) in shifts.iter_mut().zip(&it.shift) {
                col.push(s);
            }
        }
    }
    let [fn_total, fn_spring, ft] = forces;
    let [sx, sy, sz] = shifts;
    Ok(vec![
        Col::I64(frame),
        Col::F64(strain),
        Col::F64(stress),
        Col::I32(ii),
        Col::I32(jj),
        Col::Str(kind),
        Col::Bool(sliding),
        Col::F64(fn_total),
        Col::F64(fn_spring),
        Col::F64(ft),
        Col::I32(sx),
        Col::I32(sy),
        Col::I32(sz),
    ])
}

fn properties(
    table: &str,
    columns: &[(&str, ColType, bool)],
    first_frame: usize,
    count: usize,
) -> WriterProperties {
    let mut b = WriterProperties::builder()
        .set_created_by(format!("suspension {}", env!("CARGO_PKG_VERSION")))
        .set_compression(Compression::SNAPPY)
        .set_key_value_metadata(Some(vec![
            KeyValue::new("suspension.format".into(), FORMAT_VERSION.to_string()),
            KeyValue::new("suspension.table".into(), table.to_string()),
            KeyValue::new("suspension.first_frame".into(), first_frame.to_string()),
            KeyValue::new("suspension.frames".into(), count.to_string()),
            KeyValue::new("suspension.units".into(), UNITS.to_string()),
            KeyValue::new(
                "suspension.force_normalisation".into(),
                NORMALISATION.to_string(),
            ),
        ]));
    for &(name, _, dictionary) in columns {
        b = b.set_column_dictionary_enabled(ColumnPath::from(name), dictionary);
    }
    b.build()
}

/// Writes one table file to `tmp`, flushed to disk. The caller renames it.
fn write_table(
    tmp: &Path,
    table: &str,
    columns: &[(&str, ColType, bool)],
    data: Vec<Col>,
    first_frame: usize,
    count: usize,
) -> Result<()> {
    let file = File::create(tmp).map_err(io_err(tmp))?;
    let schema = Arc::new(schema(table, columns).map_err(pq_err(tmp))?);
    let props = Arc::new(properties(table, columns, first_frame, count));
    let mut writer = SerializedFileWriter::new(file, schema, props).map_err(pq_err(tmp))?;
    {
        let mut rg = writer.next_row_group().map_err(pq_err(tmp))?;
        let mut data = data.into_iter();
        while let Some(mut col) = rg.next_column().map_err(pq_err(tmp))? {
            let values = data
                .next()
                .ok_or_else(|| invalid(tmp, "internal error: fewer data columns than schema"))?;
            let written = match values {
                Col::F64(v) => col.typed::<DoubleType>().write_batch(&v, None, None),
                Col::I64(v) => col.typed::<Int64Type>().write_batch(&v, None, None),
                Col::I32(v) => col.typed::<Int32Type>().write_batch(&v, None, None),
                Col::Bool(v) => col.typed::<BoolType>().write_batch(&v, None, None),
                Col::Str(v) => col.typed::<ByteArrayType>().write_batch(&v, None, None),
            };
            written.map_err(pq_err(tmp))?;
            col.close().map_err(pq_err(tmp))?;
        }
        rg.close().map_err(pq_err(tmp))?;
    }
    let file = writer.into_inner().map_err(pq_err(tmp))?;
    file.sync_all().map_err(io_err(tmp))?;
    Ok(())
}

fn sync_dir(dir: &Path) -> Result<()> {
    // Makes the rename durable. Opening a directory for fsync works on Unix; elsewhere it is
    // best effort.
    match File::open(dir) {
        Ok(d) => d.sync_all().or_else(|e| {
            if cfg!(unix) {
                Err(io_err(dir)(e))
            } else {
                Ok(())
            }
        }),
        Err(e) if cfg!(unix) => Err(io_err(dir)(e)),
        Err(_) => Ok(()),
    }
}

/// Frame index of the first frame of chunk `chunk_index`, taken from the previous chunk's
/// metadata (chunks are numbered consecutively from 0).
fn next_first_frame(dir: &Path, chunk_index: usize) -> Result<usize> {
    if chunk_index == 0 {
        return Ok(0);
    }
    let prev = chunk_path(dir, PARTICLES_TABLE, chunk_index - 1);
    if !prev.exists() {
        return Err(FramesError::MissingChunk {
            dir: dir.to_path_buf(),
            chunk: chunk_index - 1,
            reason: format!(
                "chunk {chunk_index} continues its frame numbering; write chunks in order from 0, \
                 or use write_chunk_at with an explicit first frame"
            ),
        });
    }
    let info = chunk_info(&prev)?;
    Ok(info.first_frame + info.frames)
}

/// Writes `frames` as chunk `chunk_index` of the frames directory `dir` (created if needed)
/// and returns the path of its particles file, whose presence marks the chunk complete.
///
/// Frame indices continue from chunk `chunk_index − 1` (which must exist unless this is chunk
/// 0). An existing chunk of the same index is replaced. Both files are written under temporary
/// names, flushed and renamed, so a killed writer never leaves a chunk that looks complete.
pub fn write_chunk(dir: &Path, chunk_index: usize, frames: &[Frame]) -> Result<PathBuf> {
    let first = next_first_frame(dir, chunk_index)?;
    write_chunk_at(dir, chunk_index, first, frames)
}

/// Like [`write_chunk`], with the index of the chunk's first frame given explicitly (for
/// writers that do not keep earlier chunks on disk).
pub fn write_chunk_at(
    dir: &Path,
    chunk_index: usize,
    first_frame: usize,
    frames: &[Frame],
) -> Result<PathBuf> {
    if frames.is_empty() {
        return Err(FramesError::Empty {
            dir: dir.to_path_buf(),
            chunk: chunk_index,
        });
    }
    for (k, f) in frames.iter().enumerate() {
        check_frame(chunk_index, k, f)?;
    }
    let particles = particle_columns(chunk_index, first_frame, frames)?;
    let interactions = interaction_columns(chunk_index, first_frame, frames)?;
    let count = frames.len();
    let mut finals = Vec::new();
    for (table, columns, data) in [
        (INTERACTIONS_TABLE, INTERACTION_COLUMNS, interactions),
        (PARTICLES_TABLE, PARTICLE_COLUMNS, particles),
    ] {
        let tdir = dir.join(table);
        if !tdir.is_dir() {
            fs::create_dir_all(&tdir).map_err(io_err(&tdir))?;
            sync_dir(dir)?;
        }
        let tmp = temp_path(dir, table, chunk_index);
        write_table(&tmp, table, columns, data, first_frame, count)?;
        finals.push((tmp, chunk_path(dir, table, chunk_index), tdir));
    }
    // Replacing an existing chunk: retract its marker first so that no reader sees the new
    // interactions beside the old particles.
    let marker = chunk_path(dir, PARTICLES_TABLE, chunk_index);
    if marker.exists() {
        fs::remove_file(&marker).map_err(io_err(&marker))?;
        sync_dir(&dir.join(PARTICLES_TABLE))?;
    }
    // Interactions first, particles (the marker) last.
    for (tmp, fin, tdir) in &finals {
        fs::rename(tmp, fin).map_err(io_err(fin))?;
        sync_dir(tdir)?;
    }
    Ok(marker)
}

/// Removes every chunk with index ≥ `first_removed` (both tables), and every temporary file
/// left by a killed writer. Used by `resume` to drop frames written after the last checkpoint;
/// `remove_chunks_from(dir, 0)` empties the run. Returns the number of files removed.
pub fn remove_chunks_from(dir: &Path, first_removed: usize) -> Result<usize> {
    let mut removed = 0;
    // Particles (the markers) first, so that a crash half-way leaves only orphans.
    for table in [PARTICLES_TABLE, INTERACTIONS_TABLE] {
        let tdir = dir.join(table);
        let entries = match fs::read_dir(&tdir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(io_err(&tdir)(e)),
        };
        let mut doomed = Vec::new();
        for entry in entries {
            let entry = entry.map_err(io_err(&tdir))?;
            let name = entry.file_name();
            let Some(name) = name.to_str() else { continue };
            let drop = match parse_chunk_name(name) {
                Some(index) => index >= first_removed,
                None => is_temp_name(name),
            };
            if drop {
                doomed.push(entry.path());
            }
        }
        doomed.sort();
        for path in doomed {
            fs::remove_file(&path).map_err(io_err(&path))?;
            removed += 1;
        }
        sync_dir(&tdir)?;
    }
    Ok(removed)
}

/// Removes every chunk with index > `chunk_index` (see [`remove_chunks_from`]): what `resume`
/// calls after restoring the checkpoint written with chunk `chunk_index`.
pub fn remove_chunks_after(dir: &Path, chunk_index: usize) -> Result<usize> {
    remove_chunks_from(dir, chunk_index + 1)
}

// ---------------------------------------------------------------------------------------------
// Reading

/// What a chunk file's metadata says about it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChunkInfo {
    /// Run-wide index of the chunk's first frame.
    pub first_frame: usize,
    /// Number of frames in the chunk.
    pub frames: usize,
    /// Number of rows of this table in the file.
    pub rows: usize,
}

fn kv<'a>(kvs: &'a [KeyValue], key: &str) -> Option<&'a str> {
    kvs.iter()
        .find(|k| k.key == key)
        .and_then(|k| k.value.as_deref())
}

fn open(path: &Path) -> Result<SerializedFileReader<File>> {
    let file = File::open(path).map_err(io_err(path))?;
    let mut pages = file.try_clone().map_err(io_err(path))?;
    let reader = SerializedFileReader::new(file).map_err(pq_err(path))?;
    layout::check(path, &mut pages, reader.metadata()).map_err(|message| invalid(path, message))?;
    Ok(reader)
}

/// Checks of a file's layout before the Parquet decoder reads its pages.
///
/// The decoder believes the sizes and counts that the footer and the page headers state: it
/// reserves the uncompressed size a page header claims (up to 2 GiB), as many values as a
/// page and its row group claim, and panics on a column chunk with a negative offset or on a
/// dictionary-encoded page without a dictionary. So every column chunk is first walked page
/// by page, reading each page header (Thrift compact protocol) here, and refused unless its
/// pages tile the chunk inside the file, each page's uncompressed size is one its codec can
/// produce from its compressed size, a dictionary page comes before any page that needs one,
/// and the rows the footer counts could fit in the file. Values must be encoded as frame
/// files are (PLAIN, RLE or a dictionary): the decoders of the other encodings are not needed,
/// and not all of them check their input.
mod layout {
    use parquet::basic::{Compression, Type as PhysicalType};
    use parquet::file::metadata::ParquetMetaData;
    use std::fs::File;
    use std::io::{Read, Seek, SeekFrom};
    use std::path::Path;

    /// A Snappy block expands at most 64/3 times (a 3-byte copy of 64 bytes); with room.
    const SNAPPY_RATIO: i64 = 24;

    /// The fields of a page header the checks need.
    #[derive(Default)]
    struct PageHead {
        kind: Option<i32>,
        uncompressed: Option<i32>,
        compressed: Option<i32>,
        /// Values of a data or dictionary page.
        values: Option<i32>,
        /// Encoding of a data page's values.
        encoding: Option<i32>,
    }

    const DICTIONARY_PAGE: i32 = 2;
    const DATA_PAGE: i32 = 0;
    const INDEX_PAGE: i32 = 1;
    const DATA_PAGE_V2: i32 = 3;
    const PLAIN: i32 = 0;
    const PLAIN_DICTIONARY: i32 = 2;
    const RLE: i32 = 3;
    const RLE_DICTIONARY: i32 = 8;

    /// The Thrift compact protocol, enough to read a page header and skip the rest of it.
    struct Thrift<'a> {
        bytes: &'a [u8],
        at: usize,
    }

    /// Why a header could not be read: cut short by the window, or malformed.
    enum Bad {
        Short,
        Malformed(String),
    }

    type Parse<T> = std::result::Result<T, Bad>;

    fn malformed<T>(m: impl Into<String>) -> Parse<T> {
        Err(Bad::Malformed(m.into()))
    }

    impl Thrift<'_> {
        fn byte(&mut self) -> Parse<u8> {
            let b = *self.bytes.get(self.at).ok_or(Bad::Short)?;
            self.at += 1;
            Ok(b)
        }

        fn take(&mut self, n: u64) -> Parse<()> {
            let end = usize::try_from(n)
                .ok()
                .and_then(|n| self.at.checked_add(n))
                .ok_or(Bad::Short)?;
            if end > self.bytes.len() {
                return Err(Bad::Short);
            }
            self.at = end;
            Ok(())
        }

        fn varint(&mut self) -> Parse<u64> {
            let mut x = 0u64;
            for shift in (0..64).step_by(7) {
                let b = self.byte()?;
                x |= u64::from(b & 0x7f) << shift;
                if b & 0x80 == 0 {
                    return Ok(x);
                }
            }
            malformed("a varint longer than 10 bytes")
        }

        fn int(&mut self) -> Parse<i64> {
            let n = self.varint()?;
            Ok((n >> 1) as i64 ^ -((n & 1) as i64))
        }

        fn i32(&mut self) -> Parse<i32> {
            let v = self.int()?;
            i32::try_from(v).or_else(|_| malformed(format!("{v} where a 32-bit integer belongs")))
        }

        /// The next field's id and type, or `None` at the end of the struct.
        fn field(&mut self, last: &mut i16) -> Parse<Option<(i16, u8)>> {
            let b = self.byte()?;
            if b == 0 {
                return Ok(None);
            }
            let delta = i16::from(b >> 4);
            let id = if delta == 0 {
                let v = self.int()?;
                i16::try_from(v).or_else(|_| malformed(format!("field id {v}")))?
            } else {
                last.checked_add(delta)
                    .map_or_else(|| malformed("field id past 32767"), Ok)?
            };
            *last = id;
            Ok(Some((id, b & 0x0f)))
        }

        /// Skips a value of compact type `ty` (a list element when `element`: booleans then
        /// take a byte). Every value takes at least one byte, so no count can loop for long.
        fn skip(&mut self, ty: u8, element: bool, depth: u32) -> Parse<()> {
            if depth > 32 {
                return malformed("nested more than 32 deep");
            }
            match ty {
                1 | 2 if element => self.byte().map(drop),
                1 | 2 => Ok(()),
                3 => self.byte().map(drop),
                4..=6 => self.varint().map(drop),
                7 => self.take(8),
                8 => {
                    let n = self.varint()?;
                    self.take(n)
                }
                9 | 10 => {
                    let h = self.byte()?;
                    let mut n = u64::from(h >> 4);
                    if n == 15 {
                        n = self.varint()?;
                    }
                    for _ in 0..n {
                        self.skip(h & 0x0f, true, depth + 1)?;
                    }
                    Ok(())
                }
                11 => {
                    let n = self.varint()?;
                    if n > 0 {
                        let kv = self.byte()?;
                        for _ in 0..n {
                            self.skip(kv >> 4, true, depth + 1)?;
                            self.skip(kv & 0x0f, true, depth + 1)?;
                        }
                    }
                    Ok(())
                }
                12 => {
                    let mut last = 0;
                    while let Some((_, t)) = self.field(&mut last)? {
                        self.skip(t, false, depth + 1)?;
                    }
                    Ok(())
                }
                _ => malformed(format!("unknown Thrift type {ty}")),
            }
        }

        /// A data (or dictionary) page header inside the page header: its value count (field
        /// 1) and, at field `encoding`, its values' encoding.
        fn sub_header(&mut self, encoding: i16, h: &mut PageHead) -> Parse<()> {
            let mut last = 0;
            while let Some((id, ty)) = self.field(&mut last)? {
                match (id, ty) {
                    (1, 5) => h.values = Some(self.i32()?),
                    (f, 5) if f == encoding => h.encoding = Some(self.i32()?),
                    _ => self.skip(ty, false, 2)?,
                }
            }
            Ok(())
        }

        fn page_head(&mut self) -> Parse<PageHead> {
            let mut h = PageHead::default();
            let mut last = 0;
            while let Some((id, ty)) = self.field(&mut last)? {
                match (id, ty) {
                    (1, 5) => h.kind = Some(self.i32()?),
                    (2, 5) => h.uncompressed = Some(self.i32()?),
                    (3, 5) => h.compressed = Some(self.i32()?),
                    (5, 12) => self.sub_header(2, &mut h)?,
                    (7, 12) => self.sub_header(0, &mut h)?,
                    (8, 12) => self.sub_header(4, &mut h)?,
                    _ => self.skip(ty, false, 1)?,
                }
            }
            Ok(h)
        }
    }

    /// The header of the page at `pos` (before `end`) and its length, read through a window
    /// that grows while the header does not fit it.
    fn read_head(file: &mut File, pos: u64, end: u64) -> Result<(PageHead, u64), String> {
        // Headers are tens of bytes (more with statistics): start small.
        let mut window = 256u64;
        loop {
            let n = window.min(end - pos);
            let mut buf = Vec::new();
            file.seek(SeekFrom::Start(pos))
                .and_then(|_| file.by_ref().take(n).read_to_end(&mut buf))
                .map_err(|e| format!("cannot read the page at byte {pos}: {e}"))?;
            let mut t = Thrift { bytes: &buf, at: 0 };
            match t.page_head() {
                Ok(h) => return Ok((h, t.at as u64)),
                Err(Bad::Short) if n < end - pos => window *= 4,
                Err(Bad::Short) => {
                    return Err(format!(
                        "the page header at byte {pos} runs past its column chunk"
                    ))
                }
                Err(Bad::Malformed(m)) => {
                    return Err(format!("the page header at byte {pos} is malformed: {m}"))
                }
            }
        }
    }

    /// Bytes of the smallest value of a physical type (a boolean is a bit: 0).
    fn value_bytes(t: PhysicalType, type_length: i32) -> i64 {
        match t {
            PhysicalType::BOOLEAN => 0,
            PhysicalType::INT32 | PhysicalType::FLOAT | PhysicalType::BYTE_ARRAY => 4,
            PhysicalType::INT64 | PhysicalType::DOUBLE => 8,
            PhysicalType::INT96 => 12,
            PhysicalType::FIXED_LEN_BYTE_ARRAY => i64::from(type_length.max(1)),
        }
    }

    /// Checks the layout of the file read as `meta` (see the module documentation).
    pub(super) fn check(
        path: &Path,
        file: &mut File,
        meta: &ParquetMetaData,
    ) -> Result<(), String> {
        let len = file
            .metadata()
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?
            .len();
        let mut rows: i64 = 0;
        for g in 0..meta.num_row_groups() {
            let rg = meta.row_group(g);
            if rg.num_rows() < 0 {
                return Err(format!("row group {g} has {} rows", rg.num_rows()));
            }
            rows = rows
                .checked_add(rg.num_rows())
                .ok_or_else(|| "the row groups' rows overflow a 64-bit count".to_string())?;
            for c in 0..rg.num_columns() {
                let col = rg.column(c);
                let name = col.column_path().string();
                let at = |what: String| format!("column `{name}` of row group {g}: {what}");
                let start = col
                    .dictionary_page_offset()
                    .unwrap_or_else(|| col.data_page_offset());
                let size = col.compressed_size();
                let end = start.checked_add(size).filter(|_| start >= 0 && size >= 0);
                let Some(end) = end.filter(|&e| e as u64 <= len) else {
                    return Err(at(format!(
                        "its {size} bytes from byte {start} are not inside the file's {len}"
                    )));
                };
                let min_value = value_bytes(col.column_type(), col.column_descr().type_length());
                let (mut pos, end) = (start as u64, end as u64);
                let mut dictionary = false;
                while pos < end {
                    let (h, head_len) = read_head(file, pos, end).map_err(&at)?;
                    let (Some(kind), Some(raw), Some(packed)) =
                        (h.kind, h.uncompressed, h.compressed)
                    else {
                        return Err(at(format!(
                            "the page header at byte {pos} lacks its type or sizes"
                        )));
                    };
                    let (raw, packed) = (i64::from(raw), i64::from(packed));
                    if raw < 0 || packed < 0 || (pos + head_len) as i64 + packed > end as i64 {
                        return Err(at(format!(
                            "the page at byte {pos} ({packed} bytes, {raw} uncompressed) does \
                             not fit its column chunk (bytes {start}..{end})"
                        )));
                    }
                    let most = match col.compression() {
                        Compression::SNAPPY => SNAPPY_RATIO * packed + 64,
                        Compression::UNCOMPRESSED => packed,
                        // Not decoded by this build: the decoder refuses them itself.
                        _ => i64::MAX,
                    };
                    if raw > most {
                        return Err(at(format!(
                            "the page at byte {pos} claims {raw} bytes uncompressed from \
                             {packed}, more than {:?} can expand to",
                            col.compression()
                        )));
                    }
                    let values = i64::from(h.values.unwrap_or(0));
                    match kind {
                        DICTIONARY_PAGE => {
                            if dictionary {
                                return Err(at(format!("a second dictionary page at byte {pos}")));
                            }
                            dictionary = true;
                            // Plain values: the page must hold them.
                            if values < 0
                                || values.saturating_mul(min_value) > raw
                                || values > raw.saturating_mul(8)
                            {
                                return Err(at(format!(
                                    "the dictionary page at byte {pos} claims {values} values \
                                     in {raw} bytes"
                                )));
                            }
                        }
                        DATA_PAGE | DATA_PAGE_V2 => {
                            if values < 0 {
                                return Err(at(format!(
                                    "the page at byte {pos} claims {values} values"
                                )));
                            }
                            // The encodings frame files are written in; the decoders of the
                            // others are not needed, and not all of them check their input.
                            let encoding = h.encoding.unwrap_or(-1);
                            if ![PLAIN, PLAIN_DICTIONARY, RLE, RLE_DICTIONARY].contains(&encoding) {
                                return Err(at(format!(
                                    "the page at byte {pos} has value encoding {encoding}; frame \
                                     files use PLAIN (0), RLE (3) or a dictionary (2, 8)"
                                )));
                            }
                            let needs = matches!(encoding, PLAIN_DICTIONARY | RLE_DICTIONARY);
                            if needs && !dictionary {
                                return Err(at(format!(
                                    "the page at byte {pos} is dictionary-encoded but no \
                                     dictionary page comes before it"
                                )));
                            }
                        }
                        INDEX_PAGE => {}
                        other => return Err(at(format!("page type {other} at byte {pos}"))),
                    }
                    pos += head_len + packed as u64;
                }
            }
        }
        let stated = meta.file_metadata().num_rows();
        if rows != stated {
            return Err(format!(
                "the row groups hold {rows} rows but the footer says {stated}"
            ));
        }
        // Every row of a frame table holds at least 28 bytes of plain numbers, which no codec
        // here packs below a byte.
        if rows as u64 > len {
            return Err(format!(
                "the footer counts {rows} rows, more than a frame file of {len} bytes can hold"
            ));
        }
        Ok(())
    }

    #[cfg(test)]
    mod tests {
        use super::check;
        use crate::frame::Frame;
        use crate::frames_io::{chunk_path, write_chunk_at, PARTICLES_TABLE};
        use parquet::file::metadata::ParquetMetaData;
        use parquet::file::reader::{FileReader, SerializedFileReader};
        use std::fs::File;
        use std::path::PathBuf;

        /// A real particles file and its metadata.
        fn sample(dir: &std::path::Path) -> (PathBuf, ParquetMetaData) {
            let frame = Frame {
                dim: 2,
                strain: 0.5,
                shear_offset: 0.25,
                box_lengths: [10.0, 10.0, 0.0],
                shear_rate: 1.0,
                stress: 2.0,
                radii: vec![1.0, 1.4, 1.0],
                positions: vec![[1.0, 2.0, 0.0], [4.0, 5.0, 0.0], [7.0, 8.0, 0.0]],
                interactions: Vec::new(),
            };
            write_chunk_at(dir, 0, 0, &[frame]).unwrap();
            let path = chunk_path(dir, PARTICLES_TABLE, 0);
            let reader = SerializedFileReader::new(File::open(&path).unwrap()).unwrap();
            let meta = reader.metadata().clone();
            check(&path, &mut File::open(&path).unwrap(), &meta).expect("a file of ours passes");
            (path, meta)
        }

        /// `meta` with column `name` of row group 0 changed by `edit`.
        fn edited(
            meta: &ParquetMetaData,
            name: &str,
            edit: impl Fn(
                parquet::file::metadata::ColumnChunkMetaDataBuilder,
                &parquet::file::metadata::ColumnChunkMetaData,
            ) -> parquet::file::metadata::ColumnChunkMetaDataBuilder,
        ) -> ParquetMetaData {
            let mut b = meta.clone().into_builder();
            let groups = b.take_row_groups();
            let groups = groups
                .into_iter()
                .map(|rg| {
                    let columns = rg
                        .columns()
                        .iter()
                        .map(|c| {
                            if c.column_path().string() == name {
                                edit(c.clone().into_builder(), c).build().unwrap()
                            } else {
                                c.clone()
                            }
                        })
                        .collect();
                    rg.into_builder()
                        .set_column_metadata(columns)
                        .build()
                        .unwrap()
                })
                .collect();
            b.set_row_groups(groups).build()
        }

        /// A page header longer than the first window (large statistics) is read whole.
        #[test]
        fn a_long_page_header_is_read_through_a_growing_window() {
            let mut head = vec![
                0x15, 0x00, 0x15, 0x08, 0x15, 0x08, 0x2c, 0x15, 0x02, 0x15, 0x00,
            ];
            head.extend([0x15, 0x00, 0x15, 0x00, 0x1c, 0x18, 0xe8, 0x07]); // stats: 1000 bytes
            head.extend([b'x'; 1000]);
            head.extend([0x00, 0x00, 0x00]);
            let mut bytes = head.clone();
            bytes.extend([1, 2, 3, 4]);
            let tmp = tempfile::tempdir().unwrap();
            let path = tmp.path().join("page");
            std::fs::write(&path, &bytes).unwrap();
            let mut file = File::open(&path).unwrap();
            let (h, len) = super::read_head(&mut file, 0, bytes.len() as u64)
                .ok()
                .unwrap();
            assert_eq!(len as usize, head.len());
            assert_eq!(
                (h.kind, h.uncompressed, h.compressed),
                (Some(0), Some(4), Some(4))
            );
            assert_eq!((h.values, h.encoding), (Some(1), Some(0)));
            // Cut inside the statistics: the header runs past the chunk.
            let e = super::read_head(&mut file, 0, 500).err().unwrap();
            assert!(e.contains("runs past its column chunk"), "{e}");
        }

        /// Found by fuzzing (apps/fuzz): a negative column size made the decoder panic
        /// ("column start and length should not be negative").
        #[test]
        fn a_column_chunk_outside_the_file_is_refused() {
            let tmp = tempfile::tempdir().unwrap();
            let (path, meta) = sample(tmp.path());
            let bad = edited(&meta, "ly", |b, _| b.set_total_compressed_size(-24));
            let e = check(&path, &mut File::open(&path).unwrap(), &bad).unwrap_err();
            assert!(
                e.starts_with("column `ly` of row group 0: its -24 bytes from byte"),
                "{e}"
            );
            assert!(e.contains("are not inside the file's"), "{e}");
        }

        /// Found by fuzzing (apps/fuzz): a BYTE_STREAM_SPLIT page whose data did not match
        /// its value count made the decoder index out of bounds.
        #[test]
        fn an_encoding_frame_files_do_not_use_is_refused() {
            let tmp = tempfile::tempdir().unwrap();
            let (path, meta) = sample(tmp.path());
            let x = meta.row_group(0).columns().iter();
            let x = x.clone().find(|c| c.column_path().string() == "x").unwrap();
            let at = x.data_page_offset() as usize;
            let mut bytes = std::fs::read(&path).unwrap();
            // Field 5 (the data page header): field 1, 3 values; field 2, encoding PLAIN.
            let k = bytes[at..]
                .windows(5)
                .position(|w| w == [0x2c, 0x15, 0x06, 0x15, 0x00])
                .expect("the data page header of `x`")
                + at
                + 4;
            bytes[k] = 0x12; // zigzag 9: BYTE_STREAM_SPLIT
            std::fs::write(&path, &bytes).unwrap();
            let e = check(&path, &mut File::open(&path).unwrap(), &meta).unwrap_err();
            assert!(
                e.starts_with("column `x` of row group 0: the page at byte")
                    && e.contains("has value encoding 9; frame files use PLAIN"),
                "{e}"
            );
        }

        /// Found by fuzzing (apps/fuzz): a dictionary-encoded page without its dictionary
        /// made the decoder panic ("Decoder for dict should have been set").
        #[test]
        fn a_dictionary_page_missing_before_its_data_is_refused() {
            let tmp = tempfile::tempdir().unwrap();
            let (path, meta) = sample(tmp.path());
            let bad = edited(&meta, "radius", |b, c| {
                let dict = c
                    .dictionary_page_offset()
                    .expect("radius is dictionary-encoded");
                let skipped = c.data_page_offset() - dict;
                b.set_dictionary_page_offset(None)
                    .set_total_compressed_size(c.compressed_size() - skipped)
            });
            let e = check(&path, &mut File::open(&path).unwrap(), &bad).unwrap_err();
            assert!(
                e.starts_with("column `radius` of row group 0: the page at byte")
                    && e.ends_with("is dictionary-encoded but no dictionary page comes before it"),
                "{e}"
            );
        }
    }
}

fn info_of(path: &Path, reader: &SerializedFileReader<File>) -> Result<ChunkInfo> {
    let meta = reader.metadata().file_metadata();
    let kvs = meta
        .key_value_metadata()
        .map(|v| v.as_slice())
        .unwrap_or(&[]);
    let version = kv(kvs, "suspension.format").ok_or_else(|| {
        invalid(
            path,
            "no `suspension.format` metadata: not a frame file of ours",
        )
    })?;
    if version != FORMAT_VERSION.to_string() {
        return Err(invalid(
            path,
            format!("frame format version {version}; this build reads version {FORMAT_VERSION}"),
        ));
    }
    let number = |key: &str| -> Result<usize> {
        kv(kvs, key)
            .ok_or_else(|| invalid(path, format!("no `{key}` metadata")))?
            .parse()
            .map_err(|_| {
                invalid(
                    path,
                    format!("`{key}` metadata is not a non-negative integer"),
                )
            })
    };
    let rows = usize::try_from(meta.num_rows())
        .map_err(|_| invalid(path, format!("negative row count {}", meta.num_rows())))?;
    let (first_frame, frames) = (
        number("suspension.first_frame")?,
        number("suspension.frames")?,
    );
    // Frame indices are i64 in the rows.
    if first_frame
        .checked_add(frames)
        .is_none_or(|end| end > i64::MAX as usize)
    {
        return Err(invalid(
            path,
            format!(
                "`suspension.first_frame` = {first_frame} and `suspension.frames` = {frames} \
                 go past the largest frame index, 2^63 - 1"
            ),
        ));
    }
    Ok(ChunkInfo {
        first_frame,
        frames,
        rows,
    })
}

/// Reads the metadata of one table file of a chunk (cheap: the footer only).
pub fn chunk_info(path: &Path) -> Result<ChunkInfo> {
    let reader = open(path)?;
    info_of(path, &reader)
}

/// Reads all the columns of a table file, checking names and types against `columns`.
fn read_table(
    path: &Path,
    table: &str,
    columns: &[(&str, ColType, bool)],
) -> Result<(ChunkInfo, Vec<Col>)> {
    let reader = open(path)?;
    let info = info_of(path, &reader)?;
    let descr = reader.metadata().file_metadata().schema_descr_ptr();
    let mut index = Vec::with_capacity(columns.len());
    for &(name, ty, _) in columns {
        let found = (0..descr.num_columns()).find(|&c| descr.column(c).name() == name);
        let Some(c) = found else {
            return Err(invalid(
                path,
                format!("the {table} table has no column `{name}`"),
            ));
        };
        let col = descr.column(c);
        if col.physical_type() != ty.physical() {
            return Err(invalid(
                path,
                format!(
                    "column `{name}` is {:?}, expected {}",
                    col.physical_type(),
                    ty.name()
                ),
            ));
        }
        if col.max_def_level() != 0 || col.max_rep_level() != 0 {
            return Err(invalid(
                path,
                format!("column `{name}` must be required (no nulls, not repeated)"),
            ));
        }
        index.push(c);
    }
    let mut out: Vec<Col> = columns
        .iter()
        .map(|&(_, ty, _)| match ty {
            ColType::F64 => Col::F64(Vec::with_capacity(info.rows)),
            ColType::I64 => Col::I64(Vec::with_capacity(info.rows)),
            ColType::I32 => Col::I32(Vec::with_capacity(info.rows)),
            ColType::Bool => Col::Bool(Vec::with_capacity(info.rows)),
            ColType::Str => Col::Str(Vec::with_capacity(info.rows)),
        })
        .collect();
    for g in 0..reader.num_row_groups() {
        let rg = reader.get_row_group(g).map_err(pq_err(path))?;
        let n = usize::try_from(rg.metadata().num_rows()).unwrap_or(0);
        for (&c, dest) in index.iter().zip(out.iter_mut()) {
            let cr = rg.get_column_reader(c).map_err(pq_err(path))?;
            let got = match (cr, dest) {
                (ColumnReader::DoubleColumnReader(mut r), Col::F64(v)) => read_all(&mut r, n, v),
                (ColumnReader::Int64ColumnReader(mut r), Col::I64(v)) => read_all(&mut r, n, v),
                (ColumnReader::Int32ColumnReader(mut r), Col::I32(v)) => read_all(&mut r, n, v),
                (ColumnReader::BoolColumnReader(mut r), Col::Bool(v)) => read_all(&mut r, n, v),
                (ColumnReader::ByteArrayColumnReader(mut r), Col::Str(v)) => read_all(&mut r, n, v),
                _ => return Err(invalid(path, "column reader of an unexpected type")),
            };
            let got = got.map_err(pq_err(path))?;
            if got != n {
                return Err(invalid(
                    path,
                    format!(
                        "column `{}` of row group {g} holds {got} values, expected {n}",
                        descr.column(c).name()
                    ),
                ));
            }
        }
    }
    Ok((info, out))
}

fn read_all<T: parquet::data_type::DataType>(
    r: &mut parquet::column::reader::ColumnReaderImpl<T>,
    n: usize,
    values: &mut Vec<T::T>,
) -> std::result::Result<usize, ParquetError> {
    let mut total = 0;
    while total < n {
        let (records, _, _) = r.read_records(n - total, None, None, values)?;
        if records == 0 {
            break;
        }
        total += records;
    }
    Ok(total)
}

fn take_f64(c: &mut Col) -> Vec<f64> {
    match c {
        Col::F64(v) => std::mem::take(v),
        _ => Vec::new(),
    }
}
fn take_i64(c: &mut Col) -> Vec<i64> {
    match c {
        Col::I64(v) => std::mem::take(v),
        _ => Vec::new(),
    }
}
fn take_i32(c: &mut Col) -> Vec<i32> {
    match c {
        Col::I32(v) => std::mem::take(v),
        _ => Vec::new(),
    }
}
fn take_bool(c: &mut Col) -> Vec<bool> {
    match c {
        Col::Bool(v) => std::mem::take(v),
        _ => Vec::new(),
    }
}
fn take_str(c: &mut Col) -> Vec<ByteArray> {
    match c {
        Col::Str(v) => std::mem::take(v),
        _ => Vec::new(),
    }
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

fn frames_from_particles(path: &Path, info: &ChunkInfo, mut cols: Vec<Col>) -> Result<Vec<Frame>> {
    let frame = take_i64(&mut cols[0]);
    let dim = take_i32(&mut cols[1]);
    let strain = take_f64(&mut cols[2]);
    let offset = take_f64(&mut cols[3]);
    let lx = take_f64(&mut cols[4]);
    let ly = take_f64(&mut cols[5]);
    let lz = take_f64(&mut cols[6]);
    let rate = take_f64(&mut cols[7]);
    let stress = take_f64(&mut cols[8]);
    let idx = take_i32(&mut cols[9]);
    let radius = take_f64(&mut cols[10]);
    let x = take_f64(&mut cols[11]);
    let y = take_f64(&mut cols[12]);
    let z = take_f64(&mut cols[13]);
    // Every frame has a particle row: no more frames than rows to reserve for.
    let mut frames: Vec<Frame> = Vec::with_capacity(info.frames.min(frame.len()));
    for r in 0..frame.len() {
        let fi = frame[r];
        let current = (info.first_frame + frames.len()) as i64 - 1;
        if frames.is_empty() || fi != current {
            let expected = current + 1;
            if fi != expected {
                return Err(invalid(
                    path,
                    format!(
                        "row {r}: frame {fi} where frame {expected} was expected (frames must \
                         be consecutive from suspension.first_frame = {})",
                        info.first_frame
                    ),
                ));
            }
            let d = dim[r];
            if d != 2 && d != 3 {
                return Err(invalid(path, format!("row {r}: dim {d} is not 2 or 3")));
            }
            frames.push(Frame {
                dim: d as usize,
                strain: strain[r],
                shear_offset: offset[r],
                box_lengths: [lx[r], ly[r], lz[r]],
                shear_rate: rate[r],
                stress: stress[r],
                radii: Vec::new(),
                positions: Vec::new(),
                interactions: Vec::new(),
            });
        }
        let f = frames.last_mut().expect("a frame was just pushed");
        let consistent = dim[r] as usize == f.dim
            && same(strain[r], f.strain)
            && same(offset[r], f.shear_offset)
            && same(lx[r], f.box_lengths[0])
            && same(ly[r], f.box_lengths[1])
            && same(lz[r], f.box_lengths[2])
            && same(rate[r], f.shear_rate)
            && same(stress[r], f.stress);
        if !consistent {
            return Err(invalid(
                path,
                format!("row {r}: per-frame metadata differs from the first row of frame {fi}"),
            ));
        }
        if idx[r] as i64 != f.radii.len() as i64 {
            return Err(invalid(
                path,
                format!(
                    "row {r}: particle {} of frame {fi} where particle {} was expected",
                    idx[r],
                    f.radii.len()
                ),
            ));
        }
        f.radii.push(radius[r]);
        f.positions.push([x[r], y[r], z[r]]);
    }
    if frames.len() != info.frames {
        return Err(invalid(
            path,
            format!(
                "{} frames in the rows but suspension.frames = {}",
                frames.len(),
                info.frames
            ),
        ));
    }
    Ok(frames)
}

fn parse_kind(s: &[u8]) -> Option<InteractionKind> {
    match s {
        b"lubrication" => Some(InteractionKind::Lubrication),
        b"frictionless" => Some(InteractionKind::Frictionless),
        b"frictional" => Some(InteractionKind::Frictional),
        _ => None,
    }
}

fn attach_interactions(
    path: &Path,
    info: &ChunkInfo,
    frames: &mut [Frame],
    mut cols: Vec<Col>,
) -> Result<()> {
    let frame = take_i64(&mut cols[0]);
    let ii = take_i32(&mut cols[3]);
    let jj = take_i32(&mut cols[4]);
    let kind = take_str(&mut cols[5]);
    let sliding = take_bool(&mut cols[6]);
    let fn_total = take_f64(&mut cols[7]);
    let fn_spring = take_f64(&mut cols[8]);
    let ft = take_f64(&mut cols[9]);
    let sx = take_i32(&mut cols[10]);
    let sy = take_i32(&mut cols[11]);
    let sz = take_i32(&mut cols[12]);
    let first = info.first_frame as i64;
    let mut last = first;
    for r in 0..frame.len() {
        let fi = frame[r];
        if fi < last || fi >= first + frames.len() as i64 {
            return Err(invalid(
                path,
                format!(
                    "row {r}: frame {fi} is out of order or outside the chunk's frames {}..{}",
                    first,
                    first + frames.len() as i64
                ),
            ));
        }
        last = fi;
        let f = &mut frames[(fi - first) as usize];
        let n = f.radii.len() as i64;
        let (i, j) = (ii[r] as i64, jj[r] as i64);
        if i < 0 || j < 0 || i >= n || j >= n {
            return Err(invalid(
                path,
                format!("row {r}: pair ({i}, {j}) outside the {n} particles of frame {fi}"),
            ));
        }
        let k = parse_kind(kind[r].data()).ok_or_else(|| {
            invalid(
                path,
                format!(
                    "row {r}: unknown kind {:?} (expected lubrication, frictionless or frictional)",
                    String::from_utf8_lossy(kind[r].data())
                ),
            )
        })?;
        f.interactions.push(Interaction {
            i: i as usize,
            j: j as usize,
            kind: k,
            sliding: sliding[r],
            fn_total: fn_total[r],
            fn_spring: fn_spring[r],
            ft: ft[r],
            shift: [sx[r], sy[r], sz[r]],
        });
    }
    Ok(())
}

/// Reads chunk `chunk_index` of the frames directory `dir` (both tables).
pub fn read_chunk(dir: &Path, chunk_index: usize) -> Result<Vec<Frame>> {
    read_chunk_with_info(dir, chunk_index).map(|(_, frames)| frames)
}

fn read_chunk_with_info(dir: &Path, chunk_index: usize) -> Result<(ChunkInfo, Vec<Frame>)> {
    let ppath = chunk_path(dir, PARTICLES_TABLE, chunk_index);
    let ipath = chunk_path(dir, INTERACTIONS_TABLE, chunk_index);
    if !ppath.exists() {
        return Err(FramesError::MissingChunk {
            dir: dir.to_path_buf(),
            chunk: chunk_index,
            reason: format!("no file {}", ppath.display()),
        });
    }
    let (pinfo, pcols) = read_table(&ppath, PARTICLES_TABLE, PARTICLE_COLUMNS)?;
    let mut frames = frames_from_particles(&ppath, &pinfo, pcols)?;
    if !ipath.exists() {
        return Err(invalid(
            &ipath,
            "missing: the chunk's particles file exists but its interactions file does not",
        ));
    }
    let (iinfo, icols) = read_table(&ipath, INTERACTIONS_TABLE, INTERACTION_COLUMNS)?;
    if iinfo.first_frame != pinfo.first_frame || iinfo.frames != pinfo.frames {
        return Err(invalid(
            &ipath,
            format!(
                "holds frames {}..{} but its particles file holds {}..{}",
                iinfo.first_frame,
                iinfo.first_frame + iinfo.frames,
                pinfo.first_frame,
                pinfo.first_frame + pinfo.frames
            ),
        ));
    }
    attach_interactions(&ipath, &iinfo, &mut frames, icols)?;
    Ok((pinfo, frames))
}

/// Reads every complete chunk of the frames directory `dir`, in order, into one list of
/// frames: [`read_run_chunks`] collected.
pub fn read_run(dir: &Path) -> Result<Vec<Frame>> {
    let mut out = Vec::new();
    for chunk in read_run_chunks(dir)? {
        out.extend(chunk?);
    }
    Ok(out)
}

/// The frames of the frames directory `dir` one chunk at a time, in order, so that memory
/// holds one chunk whatever the run's length. Temporary files and orphan interactions files
/// are ignored; a gap in the chunk numbering or in the frame numbering is an error (after
/// which the iterator ends), except before the first chunk present when the directory holds
/// [`LOST_PREFIX_MARKER`]. A directory without a `particles/` table is an error (with a
/// hint when `dir/frames` is one); an empty table gives no chunks.
pub fn read_run_chunks(dir: &Path) -> Result<RunChunks> {
    let table = dir.join(PARTICLES_TABLE);
    if !table.is_dir() {
        let hint = if dir.join(FRAMES_SUBDIR).join(PARTICLES_TABLE).is_dir() {
            format!(
                "not a frames directory (no {PARTICLES_TABLE}/ in it); did you mean {}?",
                dir.join(FRAMES_SUBDIR).display()
            )
        } else {
            format!("not a frames directory: no {PARTICLES_TABLE}/ table in it")
        };
        return Err(FramesError::Io {
            path: dir.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, hint),
        });
    }
    Ok(RunChunks {
        dir: dir.to_path_buf(),
        chunks: list_chunks(dir)?.into_iter(),
        next_chunk: 0,
        next_frame: 0,
        lost_prefix: dir.join(LOST_PREFIX_MARKER).is_file(),
    })
}

/// The iterator of [`read_run_chunks`]: each item is one chunk's frames.
#[derive(Debug)]
pub struct RunChunks {
    dir: PathBuf,
    chunks: std::vec::IntoIter<usize>,
    next_chunk: usize,
    next_frame: usize,
    /// The chunks before the first present were lost on purpose ([`LOST_PREFIX_MARKER`]):
    /// the first chunk read sets where the numbering starts.
    lost_prefix: bool,
}

impl RunChunks {
    fn check_next(&mut self, c: usize) -> Result<Vec<Frame>> {
        if std::mem::take(&mut self.lost_prefix) {
            let (info, frames) = read_chunk_with_info(&self.dir, c)?;
            self.next_chunk = c + 1;
            self.next_frame = info.first_frame + frames.len();
            return Ok(frames);
        }
        if c != self.next_chunk {
            return Err(FramesError::MissingChunk {
                dir: self.dir.clone(),
                chunk: self.next_chunk,
                reason: format!("chunk {c} exists, so chunks 0..{c} should too"),
            });
        }
        let (info, frames) = read_chunk_with_info(&self.dir, c)?;
        if info.first_frame != self.next_frame {
            return Err(invalid(
                &chunk_path(&self.dir, PARTICLES_TABLE, c),
                format!(
                    "starts at frame {} but the chunks before it end at frame {}",
                    info.first_frame, self.next_frame
                ),
            ));
        }
        self.next_chunk += 1;
        self.next_frame += frames.len();
        Ok(frames)
    }
}

impl Iterator for RunChunks {
    type Item = Result<Vec<Frame>>;

    fn next(&mut self) -> Option<Self::Item> {
        let c = self.chunks.next()?;
        let chunk = self.check_next(c);
        if chunk.is_err() {
            self.chunks = Vec::new().into_iter();
        }
        Some(chunk)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        self.chunks.size_hint()
    }
}
