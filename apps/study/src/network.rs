//! `study network`: every frame of a run → persistence under both conventions → the files.
//!
//! Files written in the output folder (all with the normalisation in `metadata.json`):
//! - `persistence.csv`: one row per frame and convention (`frame,strain,boundary,edges,tau0,
//!   tau1`, then counts, β at the floor, loop and winding-loop counts, spanning thresholds);
//! - `betti.csv`: β0(F) and β1(F) of every frame on the fixed F grid (one row per frame,
//!   convention and dimension; one column per grid value);
//! - `diagrams.jsonl`: the diagrams, one JSON object per frame and convention;
//! - `averages.json` and `averages.csv`: mean and standard deviation over the frames after the
//!   transient, per convention (τ, τ/N, β, loops, winding fraction, spanning thresholds), with
//!   the run's steady rheology;
//! - `betti_mean.csv`: the mean Betti curves (also per particle) after the transient;
//! - `metadata.json`: source, facts, options, normalisation, column meanings (written last: its
//!   presence means the folder is complete).

use crate::analysis::{boundary_name, AnalysisError, AnalysisOptions, FrameResult, BOUNDARIES};
use crate::rheology::RheologySummary;
use crate::source::{open_run, Run, RunFacts, RunFormat, RunStream, SourceError};
use crate::stats::Stat;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use suspension::output::AtomicFile;

/// File names inside a network output folder.
pub mod files {
    /// Per-frame persistence summary.
    pub const PERSISTENCE: &str = "persistence.csv";
    /// Per-frame Betti curves.
    pub const BETTI: &str = "betti.csv";
    /// Per-frame diagrams.
    pub const DIAGRAMS: &str = "diagrams.jsonl";
    /// Averages after the transient.
    pub const AVERAGES_JSON: &str = "averages.json";
    /// The same, flat.
    pub const AVERAGES_CSV: &str = "averages.csv";
    /// Mean Betti curves.
    pub const BETTI_MEAN: &str = "betti_mean.csv";
    /// Metadata; written last.
    pub const METADATA: &str = "metadata.json";
}

/// Options of `study network`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NetworkOptions {
    /// What to compute per frame.
    pub analysis: AnalysisOptions,
    /// Frames with strain below this are left out of the averages.
    pub transient: f64,
    /// Show a progress bar (only drawn when stderr is a terminal).
    pub progress: bool,
}

impl Default for NetworkOptions {
    fn default() -> Self {
        NetworkOptions {
            analysis: AnalysisOptions::default(),
            transient: 1.0,
            progress: true,
        }
    }
}

/// Why `network` failed.
#[derive(Debug, thiserror::Error)]
pub enum NetworkError {
    /// Reading the run.
    #[error(transparent)]
    Source(#[from] SourceError),
    /// Analysing a frame.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// Writing an output.
    #[error("cannot write {path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Reading an output of an earlier `network`.
    #[error("cannot read {}", path.display())]
    Read {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// An output of an earlier `network` is not what it writes.
    #[error("{}: not a `network` output", path.display())]
    Parse {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: serde_json::Error,
    },
    /// No frame lies at or past the transient, so every average would be empty.
    #[error("{dir}: {message}")]
    NothingToAverage {
        /// The run folder.
        dir: PathBuf,
        /// Where its frames end against the transient.
        message: String,
    },
}

/// A statistic averaged over the frames of one convention (its JSON name in snake case).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// Total persistence of β0.
    Tau0,
    /// Total persistence of β1.
    Tau1,
    /// τ0/N.
    Tau0PerN,
    /// τ1/N.
    Tau1PerN,
    /// Frictional contacts in the convention's network.
    Edges,
    /// Edges per particle.
    EdgesPerN,
    /// β0 at the floor.
    Beta0End,
    /// β1 at the floor.
    Beta1End,
    /// Loops born over the filtration.
    Loops,
    /// Anisotropy of the frictional contacts' fabric tensor.
    FabricAnisotropy,
    /// Principal angle of the fabric tensor (degrees).
    FabricAngle,
    /// Frictional contacts over all contacts.
    FrictionalFraction,
    /// Loops that wind around the torus.
    WindingLoops,
    /// Winding loops per component at the floor.
    WindingLoopsPerComponent,
    /// Rank of the winding lattice at the floor.
    WindingRank,
    /// Threshold at which one component's windings first reach rank 1, 2, 3.
    SpanRank1,
    /// Rank 2.
    SpanRank2,
    /// Rank 3.
    SpanRank3,
    /// Threshold at which the network first spans along x, y, z.
    SpanX,
    /// Along y.
    SpanY,
    /// Along z.
    SpanZ,
}

impl Measure {
    /// The spanning measures by rank (1, 2, 3) and by axis (x, y, z).
    pub const SPAN_RANK: [Measure; 3] =
        [Measure::SpanRank1, Measure::SpanRank2, Measure::SpanRank3];
    /// By axis.
    pub const SPAN_AXIS: [Measure; 3] = [Measure::SpanX, Measure::SpanY, Measure::SpanZ];

    /// The name in files (as serde writes it).
    pub fn as_str(self) -> &'static str {
        match self {
            Measure::Tau0 => "tau0",
            Measure::Tau1 => "tau1",
            Measure::Tau0PerN => "tau0_per_n",
            Measure::Tau1PerN => "tau1_per_n",
            Measure::Edges => "edges",
            Measure::EdgesPerN => "edges_per_n",
            Measure::Beta0End => "beta0_end",
            Measure::Beta1End => "beta1_end",
            Measure::Loops => "loops",
            Measure::FabricAnisotropy => "fabric_anisotropy",
            Measure::FabricAngle => "fabric_angle",
            Measure::FrictionalFraction => "frictional_fraction",
            Measure::WindingLoops => "winding_loops",
            Measure::WindingLoopsPerComponent => "winding_loops_per_component",
            Measure::WindingRank => "winding_rank",
            Measure::SpanRank1 => "span_rank1",
            Measure::SpanRank2 => "span_rank2",
            Measure::SpanRank3 => "span_rank3",
            Measure::SpanX => "span_x",
            Measure::SpanY => "span_y",
            Measure::SpanZ => "span_z",
        }
    }
}

impl std::fmt::Display for Measure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Averages of one convention over the frames after the transient.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct ConventionAverages {
    /// The convention.
    pub boundary: graph_persistence::Boundary,
    /// Frames averaged.
    pub frames: usize,
    /// The statistics (the spanning ones only where they exist: periodic, up to the dimension).
    pub stats: BTreeMap<Measure, Stat>,
    /// Fraction of the averaged frames in which each spanning event happened above the floor.
    pub spanning_fraction: BTreeMap<Measure, f64>,
}

/// `averages.json`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Averages {
    /// The normalisation of F.
    pub normalisation: String,
    /// Strain below which frames were dropped.
    pub transient: f64,
    /// Facts of the run.
    pub facts: Option<RunFacts>,
    /// Open, then periodic.
    pub conventions: Vec<ConventionAverages>,
    /// The run's steady rheology, when it has a rheology series.
    pub rheology: Option<RheologySummary>,
}

impl Averages {
    /// The averages of a convention.
    pub fn convention(&self, boundary: graph_persistence::Boundary) -> Option<&ConventionAverages> {
        self.conventions.iter().find(|c| c.boundary == boundary)
    }

    /// A statistic of a convention (empty, with NaN mean, where the run has none: a
    /// spanning measure under `open`, say).
    pub fn get(&self, boundary: graph_persistence::Boundary, m: Measure) -> Stat {
        self.convention(boundary)
            .and_then(|c| c.stats.get(&m).copied())
            .unwrap_or_default()
    }
}

/// `metadata.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NetworkMetadata {
    /// What made the folder.
    pub producer: String,
    /// The normalisation of F.
    pub normalisation: String,
    /// Run folder read.
    pub source: PathBuf,
    /// Its format.
    pub format: RunFormat,
    /// Its facts.
    pub facts: RunFacts,
    /// Options used.
    pub options: NetworkOptions,
    /// Filtration: superlevel on F, floor 0 (essential classes closed at F = 0).
    pub filtration: String,
    /// What the columns of each file mean.
    pub columns: BTreeMap<String, String>,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> NetworkError + '_ {
    move |source| NetworkError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), NetworkError> {
    write_atomic(path, text.as_bytes()).map_err(io_err(path))
}

/// Every output file of the study is written through the simulator's atomic writer (temporary
/// sibling, fsync, rename).
pub use suspension::output::write_file_atomically as write_atomic;

/// [`write_atomic`] of a text, its error naming the file (for `tradeoff` and `paired`).
pub fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    use anyhow::Context as _;
    write_atomic(path, text.as_bytes()).with_context(|| format!("cannot write {}", path.display()))
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// Run `network` on a run folder: frames read one chunk at a time, each chunk analysed in
/// parallel (rayon) and written out before the next is read, so memory holds one chunk of
/// frames and the diagram-free results, however long the run.
pub fn run_network(
    run_dir: &Path,
    out: &Path,
    opts: &NetworkOptions,
) -> Result<Averages, NetworkError> {
    analyse_stream(open_run(run_dir)?, out, opts)
}

/// [`run_network`] on a run already in memory.
pub fn analyse_and_write(
    run: &Run,
    out: &Path,
    opts: &NetworkOptions,
) -> Result<Averages, NetworkError> {
    let stream = RunStream {
        dir: run.dir.clone(),
        format: run.format,
        rheology: run.rheology.clone(),
        batches: Box::new(std::iter::once(Ok(run.frames.clone()))),
    };
    analyse_stream(stream, out, opts)
}

/// The per-frame files, written frame by frame and published together once every frame is in.
struct FrameFiles {
    dir: PathBuf,
    persistence: AtomicFile,
    betti: AtomicFile,
    diagrams: AtomicFile,
}

/// Appends `text` to the output `name` of `dir`, its error naming that file.
fn append(dir: &Path, name: &str, file: &mut AtomicFile, text: &str) -> Result<(), NetworkError> {
    file.write_all(text.as_bytes())
        .map_err(io_err(&dir.join(name)))
}

impl FrameFiles {
    fn create(out: &Path, opts: &NetworkOptions) -> Result<FrameFiles, NetworkError> {
        let open = |name: &str| {
            let path = out.join(name);
            AtomicFile::create(&path).map_err(io_err(&path))
        };
        let mut f = FrameFiles {
            dir: out.to_path_buf(),
            persistence: open(files::PERSISTENCE)?,
            betti: open(files::BETTI)?,
            diagrams: open(files::DIAGRAMS)?,
        };
        let mut betti_header = String::from("frame,strain,boundary,betti");
        for t in &opts.analysis.grid.values() {
            let _ = write!(betti_header, ",F={t:.4}");
        }
        betti_header.push('\n');
        append(
            out,
            files::PERSISTENCE,
            &mut f.persistence,
            "frame,strain,boundary,edges,tau0,tau1,particles,contacts,frictional,crossing,\
             excluded_edges,beta0_end,beta1_end,loops,winding_loops,winding_rank,span_rank1,\
             span_rank2,span_rank3,span_x,span_y,span_z\n",
        )?;
        append(out, files::BETTI, &mut f.betti, &betti_header)?;
        Ok(f)
    }

    /// One frame's rows of the three files; its diagrams are then dropped.
    fn write(&mut self, r: &mut FrameResult) -> Result<(), NetworkError> {
        let (mut rows, mut betti, mut diagrams) = (String::new(), String::new(), String::new());
        for b in &mut r.results {
            let span = |v: Option<&Vec<Option<f64>>>, k: usize| {
                opt(v.and_then(|v| v.get(k).copied().flatten()))
            };
            let ranks = b.spanning.as_ref().map(|s| &s.rank_thresholds);
            let axes = b.spanning.as_ref().map(|s| &s.axis_thresholds);
            let _ = writeln!(
                rows,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                r.frame,
                r.strain,
                b.boundary,
                b.edges,
                b.tau0,
                b.tau1,
                r.counts.particles,
                r.counts.contacts,
                r.counts.frictional,
                r.counts.crossing,
                b.excluded_edges,
                b.beta0_end,
                b.beta1_end,
                b.loops,
                b.winding_loops,
                b.winding_rank,
                span(ranks, 0),
                span(ranks, 1),
                span(ranks, 2),
                span(axes, 0),
                span(axes, 1),
                span(axes, 2),
            );
            for (dim, curve) in [(0, &b.beta0), (1, &b.beta1)] {
                let _ = write!(betti, "{},{},{},{}", r.frame, r.strain, b.boundary, dim);
                for v in curve.iter() {
                    let _ = write!(betti, ",{v}");
                }
                betti.push('\n');
            }
            let rec = DiagramRecord {
                frame: r.frame,
                strain: r.strain,
                boundary: b.boundary.clone(),
                end: b.end,
                diagrams: std::mem::take(&mut b.diagrams),
            };
            diagrams.push_str(&serde_json::to_string(&rec).unwrap_or_default());
            diagrams.push('\n');
        }
        let dir = &self.dir;
        append(dir, files::PERSISTENCE, &mut self.persistence, &rows)?;
        append(dir, files::BETTI, &mut self.betti, &betti)?;
        append(dir, files::DIAGRAMS, &mut self.diagrams, &diagrams)
    }

    fn commit(self) -> Result<(), NetworkError> {
        for (name, file) in [
            (files::PERSISTENCE, self.persistence),
            (files::BETTI, self.betti),
            (files::DIAGRAMS, self.diagrams),
        ] {
            let path = self.dir.join(name);
            file.commit().map_err(io_err(&path))?;
        }
        Ok(())
    }
}

/// What the frames say about the run, gathered as they stream past.
struct FactsSoFar {
    first: Option<RunFacts>,
    frames: usize,
    last_strain: f64,
}

impl FactsSoFar {
    fn see(&mut self, batch: &[suspension::frame::Frame]) {
        if let (None, Some(f)) = (&self.first, batch.first()) {
            self.first = Some(RunFacts {
                dim: f.dim,
                particles: f.radii.len(),
                phi: crate::convert::packing_fraction(f),
                stress: f.stress,
                frames: 0,
                strain_range: (f.strain, f.strain),
            });
        }
        if let Some(f) = batch.last() {
            self.last_strain = f.strain;
        }
        self.frames += batch.len();
    }

    fn facts(&self) -> Option<RunFacts> {
        self.first.clone().map(|f| RunFacts {
            frames: self.frames,
            strain_range: (f.strain_range.0, self.last_strain),
            ..f
        })
    }
}

/// Analyse a run batch by batch and write the files. A run with no frame at or past the
/// transient is refused and leaves nothing behind: its averages would be empty (NaN), not a
/// measurement.
pub fn analyse_stream(
    stream: RunStream,
    out: &Path,
    opts: &NetworkOptions,
) -> Result<Averages, NetworkError> {
    let RunStream {
        dir,
        format,
        rheology,
        batches,
    } = stream;
    let bar = if opts.progress {
        let b = ProgressBar::with_draw_target(
            batches.size_hint().1.map(|n| n as u64),
            ProgressDrawTarget::stderr(),
        );
        b.set_style(
            ProgressStyle::with_template(
                "persistence {bar:30} {pos}/{len} frame chunks [{elapsed_precise}]",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let created = !out.exists();
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let mut seen = FactsSoFar {
        first: None,
        frames: 0,
        last_strain: f64::NAN,
    };
    let mut results = Vec::new();
    let streamed = (|| -> Result<FrameFiles, NetworkError> {
        let mut frame_files = FrameFiles::create(out, opts)?;
        for batch in batches {
            let batch = batch?;
            let offset = seen.frames;
            seen.see(&batch);
            let analysed: Result<Vec<FrameResult>, AnalysisError> = batch
                .par_iter()
                .enumerate()
                .map(|(k, f)| crate::analysis::analyse_frame(offset + k, f, &opts.analysis))
                .collect();
            for mut r in analysed? {
                frame_files.write(&mut r)?;
                results.push(r);
            }
            bar.inc(1);
        }
        Ok(frame_files)
    })();
    bar.finish_and_clear();
    // Refused with nothing left behind: the temporary files go with `frame_files`, and a
    // folder made here goes too.
    let checked = streamed.and_then(|frame_files| {
        if seen.frames == 0 {
            return Err(NetworkError::Source(SourceError::Empty(dir.clone())));
        }
        if !results.iter().any(|r| r.strain >= opts.transient) {
            return Err(NetworkError::NothingToAverage {
                dir: dir.clone(),
                message: format!(
                    "no frame at or past the transient (strain {}; the last frame is at \
                     strain {}): nothing to average; lower --transient",
                    opts.transient, seen.last_strain
                ),
            });
        }
        Ok(frame_files)
    });
    let frame_files = match checked {
        Ok(f) => f,
        Err(e) => {
            if created {
                let _ = std::fs::remove_dir(out);
            }
            return Err(e);
        }
    };
    frame_files.commit()?;
    let facts = seen.facts().expect("frames were seen");
    let avg = averages(&results, &facts, opts, rheology.as_ref());
    write_file(
        &out.join(files::AVERAGES_JSON),
        &serde_json::to_string_pretty(&avg).unwrap_or_default(),
    )?;
    write_averages_csv(&out.join(files::AVERAGES_CSV), &avg)?;
    write_betti_mean(&out.join(files::BETTI_MEAN), &results, &facts, opts)?;
    let meta = NetworkMetadata {
        producer: format!("study {} network", env!("CARGO_PKG_VERSION")),
        normalisation: opts.analysis.force_scale.describe(),
        source: dir,
        format,
        facts,
        options: opts.clone(),
        filtration:
            "superlevel on F (an edge is present at threshold t when F >= t), floor F = 0: \
                     essential classes closed at 0 in total persistence tau = sum |death - birth|"
                .into(),
        columns: columns(),
    };
    write_file(
        &out.join(files::METADATA),
        &serde_json::to_string_pretty(&meta).unwrap_or_default(),
    )?;
    Ok(avg)
}

fn columns() -> BTreeMap<String, String> {
    let mut c = BTreeMap::new();
    let mut put = |k: &str, v: &str| {
        c.insert(k.to_string(), v.to_string());
    };
    put("frame", "0-based frame index in file order");
    put("strain", "accumulated strain of the frame");
    put(
        "boundary",
        "open (edges across the periodic boundary left out) or periodic (quotient on the torus)",
    );
    put("edges", "frictional contacts in this convention's network");
    put(
        "tau0",
        "total persistence of dimension 0 (components), floor 0",
    );
    put("tau1", "total persistence of dimension 1 (loops), floor 0");
    put("particles", "N");
    put(
        "contacts",
        "frictionless + frictional contacts in the frame",
    );
    put(
        "frictional",
        "all frictional contacts (before the convention drops any)",
    );
    put(
        "crossing",
        "frictional contacts across the periodic boundary",
    );
    put(
        "excluded_edges",
        "edges left out by the convention (open: the crossing ones)",
    );
    put(
        "beta0_end",
        "beta0 at the floor F = 0 (components of the whole frictional network)",
    );
    put(
        "beta1_end",
        "beta1 at the floor (independent loops of the whole network)",
    );
    put("loops", "points in the dimension-1 diagram");
    put(
        "winding_loops",
        "loops that wind: births that enlarged their component's winding lattice (periodic only)",
    );
    put(
        "winding_rank",
        "the largest winding rank of one component at the floor (periodic only)",
    );
    put("span_rank1..3", "threshold F at which the network's windings first reach rank k (periodic only; empty: never)");
    put(
        "span_x..z",
        "threshold F at which some component first wraps along that axis (periodic only)",
    );
    put("betti.csv", "one row per frame, convention and dimension (betti = 0 or 1), one column per threshold F of the grid: beta at that threshold");
    c
}

/// One line of `diagrams.jsonl`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DiagramRecord {
    /// Frame index.
    pub frame: usize,
    /// Strain.
    pub strain: f64,
    /// Convention.
    pub boundary: String,
    /// Where essential classes are closed (the floor).
    pub end: f64,
    /// Diagrams by dimension.
    pub diagrams: Vec<graph_persistence::Diagram>,
}

/// Read `diagrams.jsonl`.
pub fn read_diagrams(path: &Path) -> anyhow::Result<Vec<DiagramRecord>> {
    use anyhow::Context;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| {
            serde_json::from_str(l).with_context(|| format!("{}, line {}", path.display(), k + 1))
        })
        .collect()
}

/// The averages over frames with strain ≥ the options' transient, labelled with their force scale.
pub fn averages(
    results: &[FrameResult],
    facts: &RunFacts,
    opts: &NetworkOptions,
    rheology: Option<&crate::rheology::RheologySeries>,
) -> Averages {
    let transient = opts.transient;
    let kept: Vec<&FrameResult> = results.iter().filter(|r| r.strain >= transient).collect();
    let n = facts.particles.max(1) as f64;
    let mut conventions = Vec::new();
    for (bi, b) in BOUNDARIES.iter().enumerate() {
        let rows: Vec<_> = kept.iter().filter_map(|r| r.results.get(bi)).collect();
        let mut stats = BTreeMap::new();
        let mut put = |m: Measure, v: Vec<f64>| {
            stats.insert(m, Stat::of(v));
        };
        put(Measure::Tau0, rows.iter().map(|r| r.tau0).collect());
        put(Measure::Tau1, rows.iter().map(|r| r.tau1).collect());
        put(Measure::Tau0PerN, rows.iter().map(|r| r.tau0 / n).collect());
        put(Measure::Tau1PerN, rows.iter().map(|r| r.tau1 / n).collect());
        put(
            Measure::Edges,
            rows.iter().map(|r| r.edges as f64).collect(),
        );
        put(
            Measure::EdgesPerN,
            rows.iter().map(|r| r.edges as f64 / n).collect(),
        );
        put(
            Measure::Beta0End,
            rows.iter().map(|r| r.beta0_end as f64).collect(),
        );
        put(
            Measure::Beta1End,
            rows.iter().map(|r| r.beta1_end as f64).collect(),
        );
        put(
            Measure::Loops,
            rows.iter().map(|r| r.loops as f64).collect(),
        );
        put(
            Measure::FabricAnisotropy,
            kept.iter()
                .filter_map(|r| r.fabric.map(|f| f.anisotropy))
                .collect(),
        );
        // Principal angles sit near the compression axis (135°), far from the wrap at 0/180.
        put(
            Measure::FabricAngle,
            kept.iter()
                .filter_map(|r| r.fabric.map(|f| f.angle_deg))
                .collect(),
        );
        put(
            Measure::FrictionalFraction,
            kept.iter()
                .filter(|r| r.counts.contacts > 0)
                .map(|r| r.counts.frictional as f64 / r.counts.contacts as f64)
                .collect(),
        );
        put(
            Measure::WindingLoops,
            rows.iter().map(|r| r.winding_loops as f64).collect(),
        );
        // Invariants of the network (unlike the fraction of loops whose fundamental cycle
        // winds, which measured the spanning forest).
        put(
            Measure::WindingLoopsPerComponent,
            rows.iter()
                .filter(|r| r.beta0_end > 0)
                .map(|r| r.winding_loops as f64 / r.beta0_end as f64)
                .collect(),
        );
        put(
            Measure::WindingRank,
            rows.iter().map(|r| r.winding_rank as f64).collect(),
        );
        let mut spanning_fraction = BTreeMap::new();
        for (names, pick) in [(Measure::SPAN_RANK, 0usize), (Measure::SPAN_AXIS, 1usize)] {
            for (k, name) in names.iter().enumerate() {
                let vals: Vec<Option<f64>> = rows
                    .iter()
                    .map(|r| {
                        r.spanning.as_ref().and_then(|s| {
                            let v = if pick == 0 {
                                &s.rank_thresholds
                            } else {
                                &s.axis_thresholds
                            };
                            v.get(k).copied().flatten()
                        })
                    })
                    .collect();
                if k >= facts.dim || *b == graph_persistence::Boundary::Open {
                    continue;
                }
                let hit: Vec<f64> = vals.iter().filter_map(|v| *v).collect();
                if !rows.is_empty() {
                    spanning_fraction.insert(*name, hit.len() as f64 / rows.len() as f64);
                }
                stats.insert(*name, Stat::of(hit));
            }
        }
        conventions.push(ConventionAverages {
            boundary: *b,
            frames: rows.len(),
            stats,
            spanning_fraction,
        });
    }
    Averages {
        normalisation: opts.analysis.force_scale.describe(),
        transient,
        facts: Some(facts.clone()),
        conventions,
        rheology: rheology.map(|r| r.summary(Some(facts.stress), transient)),
    }
}

fn write_averages_csv(path: &Path, avg: &Averages) -> Result<(), NetworkError> {
    let mut s = String::from("boundary,quantity,mean,std,n,sem\n");
    let mut row = |group: &str, name: &str, st: &Stat| {
        let _ = writeln!(
            s,
            "{group},{name},{},{},{},{}",
            opt(st.mean),
            opt(st.std),
            st.n,
            opt(st.sem)
        );
    };
    for c in &avg.conventions {
        for (k, st) in &c.stats {
            row(boundary_name(c.boundary), k.as_str(), st);
        }
    }
    if let Some(r) = &avg.rheology {
        row("rheology", "shear_rate", &r.shear_rate);
        row("rheology", "viscosity_rows", &r.viscosity_rows);
    }
    for c in &avg.conventions {
        for (k, f) in &c.spanning_fraction {
            let b = boundary_name(c.boundary);
            let _ = writeln!(s, "{b},{k}_fraction,{f},,{},", c.frames);
        }
    }
    if let Some(r) = &avg.rheology {
        let _ = writeln!(
            s,
            "rheology,eta_r,{},,{},{}",
            opt(r.eta_r),
            r.shear_rate.n,
            opt(r.eta_r_err)
        );
    }
    write_file(path, &s)
}

fn write_betti_mean(
    path: &Path,
    results: &[FrameResult],
    facts: &RunFacts,
    opts: &NetworkOptions,
) -> Result<(), NetworkError> {
    let grid = opts.analysis.grid.values();
    let kept: Vec<&FrameResult> = results
        .iter()
        .filter(|r| r.strain >= opts.transient)
        .collect();
    let n = facts.particles.max(1) as f64;
    let mut s = String::from(
        "boundary,F,beta0_mean,beta0_std,beta1_mean,beta1_std,beta0_per_n,beta1_per_n,frames\n",
    );
    for (bi, b) in BOUNDARIES.iter().enumerate() {
        for (k, t) in grid.iter().enumerate() {
            let b0 = Stat::of(
                kept.iter()
                    .filter_map(|r| r.results.get(bi))
                    .map(|r| r.beta0[k] as f64),
            );
            let b1 = Stat::of(
                kept.iter()
                    .filter_map(|r| r.results.get(bi))
                    .map(|r| r.beta1[k] as f64),
            );
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{}",
                boundary_name(*b),
                t,
                opt(b0.mean),
                opt(b0.std),
                opt(b1.mean),
                opt(b1.std),
                opt(b0.mean.map(|m| m / n)),
                opt(b1.mean.map(|m| m / n)),
                b0.n
            );
        }
    }
    write_file(path, &s)
}

/// One row of `betti_mean.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct BettiMeanRow {
    /// Convention.
    pub boundary: String,
    /// Threshold.
    pub f: f64,
    /// ⟨β0⟩/N.
    pub beta0_per_n: f64,
    /// ⟨β1⟩/N.
    pub beta1_per_n: f64,
}

/// Read `betti_mean.csv` (for the report): the columns by name, an empty mean (no frame)
/// as NaN.
pub fn read_betti_mean(path: &Path) -> anyhow::Result<Vec<BettiMeanRow>> {
    use anyhow::Context;
    #[derive(serde::Deserialize)]
    struct Row {
        boundary: String,
        #[serde(rename = "F")]
        f: f64,
        beta0_per_n: Option<f64>,
        beta1_per_n: Option<f64>,
    }
    let mut reader =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    reader
        .deserialize()
        .enumerate()
        .map(|(k, row)| {
            let r: Row = row.with_context(|| format!("{}, row {}", path.display(), k + 1))?;
            Ok(BettiMeanRow {
                boundary: r.boundary,
                f: r.f,
                beta0_per_n: r.beta0_per_n.unwrap_or(f64::NAN),
                beta1_per_n: r.beta1_per_n.unwrap_or(f64::NAN),
            })
        })
        .collect()
}

/// Read `averages.json`.
pub fn read_averages(path: &Path) -> Result<Averages, NetworkError> {
    let text = std::fs::read_to_string(path).map_err(|source| NetworkError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| NetworkError::Parse {
        path: path.to_path_buf(),
        source,
    })
}
