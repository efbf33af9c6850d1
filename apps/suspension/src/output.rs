//! Run-directory files other than the frames: the rheology series (`rheology.csv`) and the
//! checkpoint (`checkpoint.bin`), both replaced atomically where it matters.
//!
//! Checkpoint format (little endian, version 3): magic `SUSPCKPT`, `u32` version, `u32` dim,
//! `u64` N, `u64` hash of `run.toml`, `u8` state (0 running, 1 finished, 2 jammed, 3 stopped
//! by a guard; versions 1 and 2 write only 0 and 1), `u64` step, `f64` time, `f64` strain,
//! `u64` frames written, `u64` chunks written, `3 f64` box lengths, `N f64` radii, `N·3 f64`
//! positions, `N·4 f64` orientations, `u64` M, then M × (`u32` i, `u32` j, `3 f64` stretch),
//! then the previous step's velocity solutions (the solver's initial guesses) `q0` and `q1`
//! as `N × (3 + 3) f64` each, `f64` implicit-spring step, `f64` wall seconds of the step loop
//! so far, the jamming watch's block start (`u64` step, `u64::MAX` for none, `f64` time,
//! `f64` strain), and a trailing `u64` FNV-1a checksum of everything before it (version 2
//! lacks the block start: its first block after a resume is not judged; version 1 also lacks
//! the two `f64`s before it and reads as an explicit run with no wall time recorded).
//! Floats are stored as their bits, so a resumed run continues bit for bit. A decoded
//! checkpoint must also be a state a run can be in (finite values, positive box sides and
//! radii, particles in the box): one that is not is refused with the field named.

use crate::contact::ContactMemory;
use crate::error::SimError;
use crate::space::{Gen, Space};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// File name of the rheology series.
pub const RHEOLOGY_FILE: &str = "rheology.csv";
/// File name of the checkpoint.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";
/// File name of the resolved configuration.
pub const RUN_TOML: &str = "run.toml";

/// Columns of `rheology.csv`, in order.
pub const RHEOLOGY_COLUMNS: [&str; 13] = [
    "strain",
    "shear_rate",
    "stress",
    "viscosity",
    "n1",
    "n2",
    "pressure",
    "contacts",
    "frictional_contacts",
    "max_overlap",
    "dt",
    "mean_overlap",
    "time",
];

/// One row of `rheology.csv` (its columns are [`RHEOLOGY_COLUMNS`], by these names).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RheologyRow {
    /// Strain γ.
    pub strain: f64,
    /// Shear rate γ̇.
    pub shear_rate: f64,
    /// Measured shear stress σ_xy (σ0 units).
    pub stress: f64,
    /// η_r = σ_xy / γ̇.
    pub viscosity: f64,
    /// N1 = σ_xx − σ_yy.
    pub n1: f64,
    /// N2 = σ_yy − σ_zz.
    pub n2: f64,
    /// Particle pressure −tr(σ_particles)/dim.
    pub pressure: f64,
    /// Number of contacts.
    pub contacts: usize,
    /// Number of frictional contacts.
    pub frictional_contacts: usize,
    /// Largest overlap (a units).
    pub max_overlap: f64,
    /// Time step taken from this state.
    pub dt: f64,
    /// Mean overlap over contacts.
    pub mean_overlap: f64,
    /// Time.
    pub time: f64,
}

impl RheologyRow {
    /// The CSV header line (with newline).
    pub fn header() -> String {
        format!("{}\n", RHEOLOGY_COLUMNS.join(","))
    }

    /// The CSV line (with newline); floats in Rust's shortest round-trip form.
    pub fn to_line(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            self.strain,
            self.shear_rate,
            self.stress,
            self.viscosity,
            self.n1,
            self.n2,
            self.pressure,
            self.contacts,
            self.frictional_contacts,
            self.max_overlap,
            self.dt,
            self.mean_overlap,
            self.time
        )
    }

    /// Parses one data line (no header) written by [`RheologyRow::to_line`].
    pub fn parse(line: &str) -> Option<RheologyRow> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(line.trim().as_bytes());
        let mut record = csv::StringRecord::new();
        if !reader.read_record(&mut record).ok()? {
            return None;
        }
        let header = csv::StringRecord::from(RHEOLOGY_COLUMNS.to_vec());
        record.deserialize(Some(&header)).ok()
    }
}

/// The time-averaged relative viscosity `σ̃ Δt/Δγ` of stress-controlled frames equally
/// spaced in strain: `σ̃ ⟨1/γ̇⟩` over their shear rates. (`σ̃/⟨γ̇⟩` would weight each
/// stretch of strain equally, over-weight the fast ones and bias η_r low wherever γ̇
/// fluctuates: by 0.4–1.1 % on 3D runs at φ = 0.50.) Infinite when a frame has stopped
/// (γ̇ ≤ 0 or NaN: shear-jammed), NaN without frames. The simulator's run summary and the
/// study both use it.
pub fn stress_controlled_viscosity(stress: f64, rates: impl IntoIterator<Item = f64>) -> f64 {
    let (mut slowness, mut frames) = (0.0, 0usize);
    for rate in rates {
        if rate.is_nan() || rate <= 0.0 {
            return f64::INFINITY;
        }
        slowness += 1.0 / rate;
        frames += 1;
    }
    if frames == 0 {
        f64::NAN
    } else {
        stress * slowness / frames as f64
    }
}

/// Reads every complete row of a rheology file: the one reader of `rheology.csv` (the
/// simulator's resume, the study, `status`). Columns are found by name. A torn last line (a
/// killed writer) is not a row; any other bad line is an error naming it.
pub fn read_rheology(path: &Path) -> Result<Vec<RheologyRow>, SimError> {
    let bytes = fs::read(path).map_err(|e| SimError::io(path, e))?;
    let bad = |line: u64, message: String| SimError::RunDir {
        path: path.display().to_string(),
        message: format!("line {line}: {message}"),
    };
    let complete = bytes.is_empty() || bytes.ends_with(b"\n");
    let mut reader = csv::ReaderBuilder::new().from_reader(&bytes[..]);
    let header = reader
        .headers()
        .map_err(|e| bad(1, format!("not a rheology header: {e}")))?
        .clone();
    if let Some(missing) = RHEOLOGY_COLUMNS
        .iter()
        .find(|c| !header.iter().any(|h| h == **c))
    {
        return Err(bad(1, format!("no column `{missing}` in the header")));
    }
    let mut rows = Vec::new();
    let mut records = reader.records().peekable();
    while let Some(record) = records.next() {
        let last = records.peek().is_none();
        let parsed = record.map_err(|e| e.to_string()).and_then(|r| {
            let line = r.position().map_or(0, |p| p.line());
            r.deserialize::<RheologyRow>(Some(&header))
                .map_err(|e| format!("line {line}: {e}"))
        });
        match parsed {
            Ok(row) => rows.push(row),
            Err(_) if last && !complete => break,
            Err(e) => {
                return Err(SimError::RunDir {
                    path: path.display().to_string(),
                    message: format!("not a rheology row: {e}"),
                })
            }
        }
    }
    Ok(rows)
}

/// Writes `bytes` to `path` so that a reader, or a run killed at any moment, never finds a
/// partial file under that name: into a hidden sibling `.NAME.tmp`, synced to disk, then
/// renamed over `path` (and the folder synced, so that the rename survives a crash). The one
/// atomic writer of the simulator and the study.
pub fn write_file_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

/// A file written as it is produced and published whole, for outputs too large to hold in
/// memory: bytes go through a buffer to a hidden `.NAME.tmp` beside `path`, and
/// [`AtomicFile::commit`] syncs it, renames it over `path` and syncs the folder. Dropped
/// without a commit (an error on the way), it removes the temporary file, so no partial file
/// is ever left under the final name.
#[derive(Debug)]
pub struct AtomicFile {
    tmp: PathBuf,
    path: PathBuf,
    out: Option<std::io::BufWriter<fs::File>>,
}

impl AtomicFile {
    /// Starts the temporary file of `path`.
    pub fn create(path: &Path) -> std::io::Result<AtomicFile> {
        let name = path.file_name().ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name")
        })?;
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(".tmp");
        let tmp = path.with_file_name(tmp_name);
        let file = fs::File::create(&tmp)?;
        Ok(AtomicFile {
            tmp,
            path: path.to_path_buf(),
            out: Some(std::io::BufWriter::new(file)),
        })
    }

    /// Publishes the file under its name.
    pub fn commit(mut self) -> std::io::Result<()> {
        let Some(out) = self.out.take() else {
            return Ok(());
        };
        let done = out
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all())
            .and_then(|()| fs::rename(&self.tmp, &self.path));
        if let Err(e) = done {
            let _ = fs::remove_file(&self.tmp);
            return Err(e);
        }
        let dir = match self.path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        // Best effort: not every file system lets a folder be opened and synced.
        if let Ok(d) = fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    }

    fn writer(&mut self) -> std::io::Result<&mut std::io::BufWriter<fs::File>> {
        self.out
            .as_mut()
            .ok_or_else(|| std::io::Error::other("file already committed"))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer()?.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.writer()?.flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// [`write_file_atomically`], its error naming the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    write_file_atomically(path, bytes).map_err(|e| SimError::io(path, e))
}

/// Keeps the header and the first `rows` rows of a rheology file (used by resume).
pub fn truncate_rheology(path: &Path, rows: usize) -> Result<(), SimError> {
    let text = fs::read_to_string(path).map_err(|e| SimError::io(path, e))?;
    let mut out = RheologyRow::header();
    let mut kept = 0;
    for line in text.lines().skip(1) {
        if kept == rows {
            break;
        }
        if RheologyRow::parse(line).is_none() {
            break;
        }
        out.push_str(line);
        out.push('\n');
        kept += 1;
    }
    if kept < rows {
        return Err(SimError::RunDir {
            path: path.display().to_string(),
            message: format!(
                "the checkpoint counts {rows} rheology rows but the file holds only {kept}"
            ),
        });
    }
    write_atomic(path, out.as_bytes())
}

/// 64-bit FNV-1a hash (checkpoint checksums and the run.toml fingerprint).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

const MAGIC: &[u8; 8] = b"SUSPCKPT";
const VERSION: u32 = 3;

/// Where the run stood when a checkpoint was written (its `state` byte).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Going on: written at a chunk boundary (or the run was killed after it).
    Running,
    /// The end strain was reached and every output is complete.
    Finished,
    /// Ended as shear-jammed before its end strain; over, not to be continued.
    Jammed,
    /// Ended by a guard (`max_steps`, `max_wall`); `resume` continues it.
    Stopped,
}

impl Progress {
    fn to_byte(self) -> u8 {
        match self {
            Progress::Running => 0,
            Progress::Finished => 1,
            Progress::Jammed => 2,
            Progress::Stopped => 3,
        }
    }

    fn from_byte(b: u8) -> Option<Progress> {
        Some(match b {
            0 => Progress::Running,
            1 => Progress::Finished,
            2 => Progress::Jammed,
            3 => Progress::Stopped,
            _ => return None,
        })
    }

    /// Whether the run is over (finished or jammed): `resume` only re-reads its summary.
    pub fn is_over(self) -> bool {
        matches!(self, Progress::Finished | Progress::Jammed)
    }
}

/// The start of the jamming watch's current block of steps: step, time and strain there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockStart {
    /// Step count at the start of the block.
    pub step: u64,
    /// Time there.
    pub time: f64,
    /// Strain there.
    pub strain: f64,
}

impl BlockStart {
    /// Where a fresh run's first block starts: step 0, time 0, strain 0.
    pub const ORIGIN: BlockStart = BlockStart {
        step: 0,
        time: 0.0,
        strain: 0.0,
    };
}

/// Everything needed to continue a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint<S: Space> {
    /// Hash of the `run.toml` text the run was started with.
    pub config_hash: u64,
    /// Where the run stood.
    pub progress: Progress,
    /// Steps taken.
    pub step: u64,
    /// Time.
    pub time: f64,
    /// Strain.
    pub strain: f64,
    /// Frames (and rheology rows) written, all in complete chunks.
    pub frames: u64,
    /// Chunk files written.
    pub chunks: u64,
    /// Unsheared box lengths.
    pub box_lengths: [f64; 3],
    /// Radii.
    pub radii: Vec<f64>,
    /// Positions.
    pub positions: Vec<S::Vector>,
    /// Orientations.
    pub orientations: Vec<S::Orientation>,
    /// Frictional contacts' stretches.
    pub memory: Vec<ContactMemory<S>>,
    /// Last rate-independent velocity solution (initial guess of the next solve).
    pub q0: Vec<Gen<S>>,
    /// Last rate-proportional velocity solution.
    pub q1: Vec<Gen<S>>,
    /// The step the next evaluation makes the springs implicit over (0: explicit).
    pub spring_dt: f64,
    /// Wall time of the step loop up to this checkpoint, over all sessions (seconds).
    pub wall_seconds: f64,
    /// Start of the jamming watch's current block (`None`: no block under way).
    pub block_start: Option<BlockStart>,
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.bytes.get(self.at..self.at + n)?;
        self.at += n;
        Some(s)
    }
    fn u8(&mut self) -> Option<u8> {
        Some(self.take(1)?[0])
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn f64(&mut self) -> Option<f64> {
        Some(f64::from_bits(self.u64()?))
    }
}

impl<S: Space> Checkpoint<S> {
    /// Serialises to the binary format above.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::new();
        let n = self.radii.len();
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&VERSION.to_le_bytes());
        b.extend_from_slice(&(S::DIM as u32).to_le_bytes());
        b.extend_from_slice(&(n as u64).to_le_bytes());
        b.extend_from_slice(&self.config_hash.to_le_bytes());
        b.push(self.progress.to_byte());
        b.extend_from_slice(&self.step.to_le_bytes());
        let f = |b: &mut Vec<u8>, x: f64| b.extend_from_slice(&x.to_bits().to_le_bytes());
        f(&mut b, self.time);
        f(&mut b, self.strain);
        b.extend_from_slice(&self.frames.to_le_bytes());
        b.extend_from_slice(&self.chunks.to_le_bytes());
        for &x in &self.box_lengths {
            f(&mut b, x);
        }
        for &r in &self.radii {
            f(&mut b, r);
        }
        for &p in &self.positions {
            for x in S::to3(p) {
                f(&mut b, x);
            }
        }
        for &o in &self.orientations {
            for x in S::orientation_to4(o) {
                f(&mut b, x);
            }
        }
        b.extend_from_slice(&(self.memory.len() as u64).to_le_bytes());
        for m in &self.memory {
            b.extend_from_slice(&m.i.to_le_bytes());
            b.extend_from_slice(&m.j.to_le_bytes());
            for x in S::to3(m.stretch) {
                f(&mut b, x);
            }
        }
        for q in [&self.q0, &self.q1] {
            for g in q.iter() {
                for x in S::to3(g.v).into_iter().chain(S::ang_to3(g.w)) {
                    f(&mut b, x);
                }
            }
        }
        f(&mut b, self.spring_dt);
        f(&mut b, self.wall_seconds);
        match self.block_start {
            Some(s) => {
                b.extend_from_slice(&s.step.to_le_bytes());
                f(&mut b, s.time);
                f(&mut b, s.strain);
            }
            None => {
                b.extend_from_slice(&u64::MAX.to_le_bytes());
                f(&mut b, 0.0);
                f(&mut b, 0.0);
            }
        }
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    /// Parses the binary format; every defect is a message saying what is wrong.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        if bytes.len() < 16 || &bytes[..8] != MAGIC {
            return Err("not a suspension checkpoint (bad magic)".into());
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        let stored = u64::from_le_bytes(tail.try_into().unwrap());
        if fnv1a(body) != stored {
            return Err("checksum mismatch: the file is truncated or corrupt".into());
        }
        let mut r = Reader { bytes: body, at: 8 };
        let short = || "truncated".to_string();
        let version = r.u32().ok_or_else(short)?;
        if !(1..=VERSION).contains(&version) {
            return Err(format!(
                "format version {version}, this program reads 1 to {VERSION}"
            ));
        }
        let dim = r.u32().ok_or_else(short)? as usize;
        if dim != S::DIM {
            return Err(format!("written by a {dim}D run, read as {}D", S::DIM));
        }
        let n = r.u64().ok_or_else(short)? as usize;
        if n > body.len() {
            return Err(format!("implausible particle count {n}"));
        }
        let config_hash = r.u64().ok_or_else(short)?;
        let state = r.u8().ok_or_else(short)?;
        let progress = Progress::from_byte(state)
            .filter(|p| version >= 3 || matches!(p, Progress::Running | Progress::Finished))
            .ok_or_else(|| format!("unknown run state {state} (format version {version})"))?;
        let step = r.u64().ok_or_else(short)?;
        let time = r.f64().ok_or_else(short)?;
        let strain = r.f64().ok_or_else(short)?;
        let frames = r.u64().ok_or_else(short)?;
        let chunks = r.u64().ok_or_else(short)?;
        let mut box_lengths = [0.0; 3];
        for x in box_lengths.iter_mut() {
            *x = r.f64().ok_or_else(short)?;
        }
        let mut radii = Vec::with_capacity(n);
        for _ in 0..n {
            radii.push(r.f64().ok_or_else(short)?);
        }
        let mut positions = Vec::with_capacity(n);
        for _ in 0..n {
            let mut p = [0.0; 3];
            for x in p.iter_mut() {
                *x = r.f64().ok_or_else(short)?;
            }
            positions.push(S::from3(p));
        }
        let mut orientations = Vec::with_capacity(n);
        for _ in 0..n {
            let mut o = [0.0; 4];
            for x in o.iter_mut() {
                *x = r.f64().ok_or_else(short)?;
            }
            orientations.push(S::orientation_from4(o));
        }
        let m = r.u64().ok_or_else(short)? as usize;
        if m > body.len() {
            return Err(format!("implausible contact count {m}"));
        }
        let mut memory = Vec::with_capacity(m);
        for _ in 0..m {
            let i = r.u32().ok_or_else(short)?;
            let j = r.u32().ok_or_else(short)?;
            let mut s = [0.0; 3];
            for x in s.iter_mut() {
                *x = r.f64().ok_or_else(short)?;
            }
            if i as usize >= n || j as usize >= n {
                return Err(format!("contact ({i}, {j}) out of range"));
            }
            memory.push(ContactMemory {
                i,
                j,
                stretch: S::from3(s),
            });
        }
        let mut qs = [Vec::with_capacity(n), Vec::with_capacity(n)];
        for q in qs.iter_mut() {
            for _ in 0..n {
                let mut x = [0.0; 6];
                for y in x.iter_mut() {
                    *y = r.f64().ok_or_else(short)?;
                }
                q.push(Gen::<S> {
                    v: S::from3([x[0], x[1], x[2]]),
                    w: S::ang_from3([x[3], x[4], x[5]]),
                });
            }
        }
        let [q0, q1] = qs;
        let (spring_dt, wall_seconds) = if version == 1 {
            (0.0, 0.0)
        } else {
            (r.f64().ok_or_else(short)?, r.f64().ok_or_else(short)?)
        };
        let block_start = if version < 3 {
            None
        } else {
            let step = r.u64().ok_or_else(short)?;
            let time = r.f64().ok_or_else(short)?;
            let strain = r.f64().ok_or_else(short)?;
            (step != u64::MAX).then_some(BlockStart { step, time, strain })
        };
        if r.at != body.len() {
            return Err(format!("{} unexpected trailing bytes", body.len() - r.at));
        }
        let c = Checkpoint {
            config_hash,
            progress,
            step,
            time,
            strain,
            frames,
            chunks,
            box_lengths,
            radii,
            positions,
            orientations,
            memory,
            q0,
            q1,
            spring_dt,
            wall_seconds,
            block_start,
        };
        c.check_state()?;
        Ok(c)
    }

    /// The values a run can be in: finite times and strains, a box of positive sides, positive
    /// radii, particles in the primary cell, finite orientations, stretches and velocities. A
    /// checkpoint is only ever written from such a state; the checksum guards against damage,
    /// this against a file that was rewritten (or damaged where the checksum cannot tell).
    fn check_state(&self) -> Result<(), String> {
        let finite = |what: &str, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(format!("{what} is {x}: not a state a run can be in"))
            }
        };
        // Counters: one step per frame at most (the first frame at step 0), one frame per chunk
        // at least, and the jamming watch's block began at or before this step.
        if self.step >= 1 << 62 {
            return Err(format!("step count {} is beyond any run", self.step));
        }
        if self.frames > self.step + 1 {
            return Err(format!(
                "{} frames after {} steps: a run writes at most a frame per step",
                self.frames, self.step
            ));
        }
        if self.chunks > self.frames {
            return Err(format!(
                "{} chunks for {} frames: a chunk holds at least one frame",
                self.chunks, self.frames
            ));
        }
        if let Some(b) = &self.block_start {
            if b.step > self.step {
                return Err(format!(
                    "the jamming watch's block starts at step {}, after the current step {}",
                    b.step, self.step
                ));
            }
        }
        finite("time", self.time)?;
        finite("strain", self.strain)?;
        finite("the implicit-spring step", self.spring_dt)?;
        finite("the wall time", self.wall_seconds)?;
        if let Some(b) = &self.block_start {
            finite("the jamming watch's start time", b.time)?;
            finite("the jamming watch's start strain", b.strain)?;
        }
        let l = self.box_lengths;
        for (k, &x) in l[..S::DIM].iter().enumerate() {
            if !(x.is_finite() && x > 0.0) {
                return Err(format!("box length {k} is {x}: not a box"));
            }
        }
        for (k, &a) in self.radii.iter().enumerate() {
            if !(a.is_finite() && a > 0.0) {
                return Err(format!("particle {k} has radius {a}"));
            }
        }
        for (k, &p) in self.positions.iter().enumerate() {
            let x = S::to3(p);
            if (0..S::DIM).any(|d| !(x[d] >= 0.0 && x[d] <= l[d])) {
                return Err(format!(
                    "particle {k} at {x:?} is outside the box {:?}",
                    &l[..S::DIM]
                ));
            }
        }
        for (k, &o) in self.orientations.iter().enumerate() {
            if S::orientation_to4(o).iter().any(|x| !x.is_finite()) {
                return Err(format!("particle {k} has a non-finite orientation"));
            }
        }
        for (k, m) in self.memory.iter().enumerate() {
            if S::to3(m.stretch).iter().any(|x| !x.is_finite()) {
                return Err(format!(
                    "contact {k} ({}, {}) has a non-finite stretch",
                    m.i, m.j
                ));
            }
        }
        for (name, q) in [("q0", &self.q0), ("q1", &self.q1)] {
            for (k, g) in q.iter().enumerate() {
                if S::to3(g.v)
                    .into_iter()
                    .chain(S::ang_to3(g.w))
                    .any(|x| !x.is_finite())
                {
                    return Err(format!("particle {k} has a non-finite velocity in {name}"));
                }
            }
        }
        Ok(())
    }

    /// Writes atomically to `DIR/checkpoint.bin`.
    pub fn save(&self, dir: &Path) -> Result<(), SimError> {
        write_atomic(&dir.join(CHECKPOINT_FILE), &self.to_bytes())
    }

    /// Reads `DIR/checkpoint.bin`; `Ok(None)` when there is none.
    pub fn load(dir: &Path) -> Result<Option<Self>, SimError> {
        let path: PathBuf = dir.join(CHECKPOINT_FILE);
        let bytes = match fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(SimError::io(&path, e)),
        };
        Self::from_bytes(&bytes)
            .map(Some)
            .map_err(|message| SimError::Checkpoint {
                path: path.display().to_string(),
                message,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stress_controlled_viscosity_is_the_time_average() {
        // Equal strain steps at γ̇ = 1, 0.5, 0.25 take 1, 2, 4 time units: σ̃ Δt/Δγ = 10 · 7/3.
        let eta = stress_controlled_viscosity(10.0, [1.0, 0.5, 0.25]);
        assert!((eta - 70.0 / 3.0).abs() < 1e-12, "{eta}");
        assert_eq!(stress_controlled_viscosity(10.0, [1.0, 0.0]), f64::INFINITY);
        assert_eq!(
            stress_controlled_viscosity(10.0, [1.0, f64::NAN]),
            f64::INFINITY
        );
        assert!(stress_controlled_viscosity(10.0, []).is_nan());
    }
    use crate::space::Dim3;
    use nalgebra::Vector3;

    fn sample() -> Checkpoint<Dim3> {
        Checkpoint {
            config_hash: 42,
            progress: Progress::Running,
            step: 1017,
            time: 0.125,
            strain: 0.1 + 0.2,
            frames: 3,
            chunks: 1,
            box_lengths: [10.0, 10.0, 10.0],
            radii: vec![1.0, 1.4],
            positions: vec![
                Vector3::new(0.1, 0.2, 0.3),
                Vector3::new(1.0 / 3.0, 5.0, 6.0),
            ],
            orientations: vec![Dim3::identity(); 2],
            memory: vec![ContactMemory {
                i: 0,
                j: 1,
                stretch: Vector3::new(1e-3, -2e-4, std::f64::consts::PI),
            }],
            q0: vec![Gen::zero(); 2],
            spring_dt: 2.5e-4,
            wall_seconds: 12.5,
            block_start: Some(BlockStart {
                step: 1000,
                time: 1.0 / 3.0,
                strain: 0.25,
            }),
            q1: vec![
                Gen {
                    v: Vector3::new(0.1, 0.2, 0.3),
                    w: Vector3::new(-1.0, 2.0, 1e-300),
                };
                2
            ],
        }
    }

    #[test]
    fn checkpoint_round_trips_bit_for_bit() {
        for progress in [
            Progress::Running,
            Progress::Finished,
            Progress::Jammed,
            Progress::Stopped,
        ] {
            for block_start in [None, sample().block_start] {
                let c = Checkpoint {
                    progress,
                    block_start,
                    ..sample()
                };
                let back = Checkpoint::<Dim3>::from_bytes(&c.to_bytes()).unwrap();
                assert_eq!(c, back);
            }
        }
    }

    /// The current bytes of `c` cut by `cut` bytes before the checksum, relabelled as
    /// `version` (with the state byte set to `state`) and checksummed again.
    fn older(c: &Checkpoint<Dim3>, cut: usize, version: u32, state: u8) -> Vec<u8> {
        let now = c.to_bytes();
        let mut b = now[..now.len() - 8 - cut].to_vec();
        b[8..12].copy_from_slice(&version.to_le_bytes());
        b[32] = state;
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    #[test]
    fn older_checkpoints_read_and_newer_or_unknown_ones_are_refused() {
        let c = sample();
        // Version 2 is version 3 without the block start: no block is under way.
        let back = Checkpoint::<Dim3>::from_bytes(&older(&c, 24, 2, 1)).unwrap();
        assert_eq!(back.block_start, None);
        assert_eq!(back.progress, Progress::Finished);
        assert_eq!((back.spring_dt, back.wall_seconds), (2.5e-4, 12.5));
        // Version 2 knew only running and finished.
        let e = Checkpoint::<Dim3>::from_bytes(&older(&c, 24, 2, 2)).unwrap_err();
        assert!(e.contains("unknown run state 2"), "{e}");
        // Version 1 also lacks the two floats before it.
        let back = Checkpoint::<Dim3>::from_bytes(&older(&c, 24 + 16, 1, 0)).unwrap();
        assert_eq!((back.spring_dt, back.wall_seconds), (0.0, 0.0));
        assert_eq!(back.positions, c.positions);
        assert_eq!(back.q1, c.q1);
        assert_eq!(back.progress, Progress::Running);
        let e = Checkpoint::<Dim3>::from_bytes(&older(&c, 0, 4, 0)).unwrap_err();
        assert!(e.contains("version 4"), "{e}");
        let e = Checkpoint::<Dim3>::from_bytes(&older(&c, 0, 3, 7)).unwrap_err();
        assert!(e.contains("unknown run state 7"), "{e}");
    }

    #[test]
    fn corrupt_or_truncated_checkpoints_are_refused() {
        let mut bytes = sample().to_bytes();
        let n = bytes.len();
        assert!(Checkpoint::<Dim3>::from_bytes(&bytes[..n - 9]).is_err());
        bytes[40] ^= 1;
        let e = Checkpoint::<Dim3>::from_bytes(&bytes).unwrap_err();
        assert!(e.contains("checksum"), "{e}");
        assert!(Checkpoint::<Dim3>::from_bytes(b"hello world, not a checkpoint").is_err());
        let two = Checkpoint::<crate::space::Dim2>::from_bytes(&sample().to_bytes());
        assert!(two.unwrap_err().contains("3D"));
    }

    /// Found by fuzzing (apps/fuzz): a checkpoint with a valid checksum but a NaN strain made
    /// `resume` panic on its first step ("finite strain on a valid box").
    #[test]
    fn checkpoints_of_states_no_run_can_be_in_are_refused() {
        let refused = |edit: &dyn Fn(&mut Checkpoint<Dim3>)| {
            let mut c = sample();
            edit(&mut c);
            Checkpoint::<Dim3>::from_bytes(&c.to_bytes()).unwrap_err()
        };
        let e = refused(&|c| c.strain = f64::NAN);
        assert_eq!(e, "strain is NaN: not a state a run can be in");
        let e = refused(&|c| c.time = f64::INFINITY);
        assert!(e.starts_with("time is inf"), "{e}");
        let e = refused(&|c| c.box_lengths[1] = 0.0);
        assert_eq!(e, "box length 1 is 0: not a box");
        let e = refused(&|c| c.radii[1] = -1.4);
        assert_eq!(e, "particle 1 has radius -1.4");
        let e = refused(&|c| c.positions[0] = Vector3::new(0.1, 1e300, 0.3));
        assert!(
            e.starts_with("particle 0 at [0.1, 1e300, 0.3] is outside the box"),
            "{e}"
        );
        let e = refused(&|c| c.q1[1].w = Vector3::new(f64::NAN, 0.0, 0.0));
        assert_eq!(e, "particle 1 has a non-finite velocity in q1");
        let e = refused(&|c| c.memory[0].stretch = Vector3::new(0.0, f64::INFINITY, 0.0));
        assert_eq!(e, "contact 0 (0, 1) has a non-finite stretch");
        // Found by fuzzing too: a step count of u64::MAX overflowed on the first step.
        let e = refused(&|c| c.step = u64::MAX);
        assert_eq!(e, "step count 18446744073709551615 is beyond any run");
        let e = refused(&|c| c.frames = 2000);
        assert_eq!(
            e,
            "2000 frames after 1017 steps: a run writes at most a frame per step"
        );
        let e = refused(&|c| c.chunks = 4);
        assert_eq!(e, "4 chunks for 3 frames: a chunk holds at least one frame");
        let e = refused(&|c| c.step = 999);
        assert_eq!(
            e,
            "the jamming watch's block starts at step 1000, after the current step 999"
        );
    }

    #[test]
    fn rheology_rows_round_trip() {
        let r = RheologyRow {
            strain: 0.01,
            shear_rate: 0.1 + 0.2,
            stress: 10.0,
            viscosity: 33.3,
            n1: -1.0,
            n2: 2.0,
            pressure: 3.0,
            contacts: 5,
            frictional_contacts: 2,
            max_overlap: 0.01,
            dt: 1e-4,
            mean_overlap: 1e-3,
            time: 7.0,
        };
        assert_eq!(RheologyRow::parse(&r.to_line()), Some(r));
        let stopped = RheologyRow {
            shear_rate: 0.0,
            viscosity: f64::INFINITY,
            ..r
        };
        assert_eq!(RheologyRow::parse(&stopped.to_line()), Some(stopped));

        // The file reader: a torn last line is no row; a bad line elsewhere is an error that
        // names it; a missing column is named.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(RHEOLOGY_FILE);
        let good = format!(
            "{}{}{}",
            RheologyRow::header(),
            r.to_line(),
            stopped.to_line()
        );
        fs::write(&path, &good).unwrap();
        assert_eq!(read_rheology(&path).unwrap(), vec![r, stopped]);
        fs::write(&path, format!("{good}0.03,1.2,10")).unwrap();
        assert_eq!(read_rheology(&path).unwrap().len(), 2, "torn last line");
        let broken = format!(
            "{}{}0.03,x\n{}",
            RheologyRow::header(),
            r.to_line(),
            r.to_line()
        );
        fs::write(&path, broken).unwrap();
        let e = read_rheology(&path).unwrap_err().to_string();
        assert!(e.contains("line 3") || e.contains("record 2"), "{e}");
        fs::write(&path, "strain,shear_rate\n0.1,1\n").unwrap();
        let e = read_rheology(&path).unwrap_err().to_string();
        assert!(e.contains("no column `stress`"), "{e}");
    }
}
