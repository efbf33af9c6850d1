//! The targets: one per parser (or family of parsers reading one format), with seeds made by
//! the workspace's own writers.
//!
//! Seeds come from [`samples`], made once per process: two short simulator runs (2D and 3D,
//! `drag`, a few frames, stopped by a guard and resumed to their end, with LF_DEM text output),
//! the study's `network` analysis of each, a sweep manifest, the `persistence` command's JSON of
//! graphs read back from edge CSVs of the runs' networks, and a few files committed in the
//! repository (the LF_DEM sample of apps/suspension/tests/data, validation records, paired
//! windows tables, the CLI's example CSV).
//!
//! Formats made of several files (LF_DEM's `par_`, `int_` and `data_`; a Parquet chunk's two
//! tables) are fuzzed as one input, the files joined by [`MARK`]: a mutation may land in any
//! of them, and a missing part is a missing file.

use graph_persistence::{
    bottleneck, persistence, persistence_with_cycles, wasserstein, Boundary, Diagram, EdgeReader,
    EssentialPolicy, Options, Order, WeightedGraph,
};
use persistence_cli::diagram_file::{close_at, read_diagram_from};
use persistence_cli::input::{self, Parallel};
use persistence_cli::output::{write_json, BettiGrid, Report};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use suspension::frames_io::{self, INTERACTIONS_TABLE, PARTICLES_TABLE};
use suspension::output::{self as sim_output, Checkpoint};
use suspension::space::{Dim2, Dim3};
use suspension::{Config, Fidelity, Frame, FrameFormat, RunOptions};

use crate::{Outcome, Target};

/// Separates the files of a multi-file input.
pub const MARK: &[u8] = b"\n==fuzz-parsers:next-file==\n";

/// Joins files into one input.
pub fn bundle(parts: &[&[u8]]) -> Vec<u8> {
    parts.join(MARK)
}

/// Splits an input into its files.
pub fn unbundle(bytes: &[u8]) -> Vec<&[u8]> {
    let mut out = Vec::new();
    let mut rest = bytes;
    while let Some(k) = rest.windows(MARK.len()).position(|w| w == MARK) {
        out.push(&rest[..k]);
        rest = &rest[k + MARK.len()..];
    }
    out.push(rest);
    out
}

fn text(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// `Ok` when every call was; else the first error (every call is made either way).
fn every(results: impl IntoIterator<Item = Outcome>) -> Outcome {
    let mut first = Ok(());
    for r in results {
        if first.is_ok() {
            first = r;
        }
    }
    first
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    if let Some(parent) = path.parent() {
        let _ = std::fs::create_dir_all(parent);
    }
    std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("harness: cannot write {name}: {e}"));
    path
}

fn remove(dir: &Path, name: &str) {
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    let _ = std::fs::remove_dir_all(&path);
}

// ---------------------------------------------------------------------------------------------
// Samples

/// One simulator run: its files (path relative to the run directory, bytes) at the end, and
/// the checkpoints it had when stopped by the guard and when finished.
pub struct RunSample {
    /// 2 or 3.
    pub dim: usize,
    /// Every file of the finished run.
    pub files: Vec<(PathBuf, Vec<u8>)>,
    /// `checkpoint.bin` of the run stopped by its guard (state `stopped`), then finished.
    pub checkpoints: Vec<Vec<u8>>,
    /// Its frames.
    pub frames: Vec<Frame>,
    /// The study's `network` outputs: diagrams.jsonl, averages.json, betti_mean.csv.
    pub network: [Vec<u8>; 3],
    /// `frames.jsonl` of its frames (the study's writer).
    pub frames_jsonl: Vec<u8>,
}

impl RunSample {
    /// The file at `rel` (empty when absent).
    pub fn file(&self, rel: &str) -> &[u8] {
        self.files
            .iter()
            .find(|(p, _)| p == Path::new(rel))
            .map_or(&[][..], |(_, b)| b.as_slice())
    }
}

/// Everything the seeds are drawn from.
pub struct Samples {
    /// The 2D and the 3D run.
    pub runs: Vec<RunSample>,
    /// A sweep's `manifest.json`.
    pub manifest: Vec<u8>,
    /// Edge CSVs.
    pub edge_csv: Vec<Vec<u8>>,
    /// The `persistence diagram` JSON of some of them.
    pub diagram_json: Vec<Vec<u8>>,
    /// A Parquet chunk of the LF_DEM sample's frame (every interaction kind), both tables.
    pub lfdem_chunk: Vec<u8>,
}

const SAMPLE_NAME: &str = "D2N100VF0.78Bidi1.4_0.5Square_1__clm_mu1_stress10cl_shear";
/// The LF_DEM sample's par_, int_ and data_ files.
pub const LFDEM_SAMPLE: [&[u8]; 3] = [
    include_bytes!(
        "../../suspension/tests/data/2d-N100-phi0.78-sigma10/par_D2N100VF0.78Bidi1.4_0.5Square_1__clm_mu1_stress10cl_shear.dat"
    ),
    include_bytes!(
        "../../suspension/tests/data/2d-N100-phi0.78-sigma10/int_D2N100VF0.78Bidi1.4_0.5Square_1__clm_mu1_stress10cl_shear.dat"
    ),
    include_bytes!(
        "../../suspension/tests/data/2d-N100-phi0.78-sigma10/data_D2N100VF0.78Bidi1.4_0.5Square_1__clm_mu1_stress10cl_shear.dat"
    ),
];

/// Made once per process (a few seconds), in a temporary directory removed afterwards.
pub fn samples() -> &'static Samples {
    static SAMPLES: OnceLock<Samples> = OnceLock::new();
    SAMPLES.get_or_init(|| {
        let root =
            std::env::temp_dir().join(format!("fuzz-parsers-samples-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).expect("harness: temporary directory");
        let s = make_samples(&root);
        let _ = std::fs::remove_dir_all(&root);
        s
    })
}

fn files_under(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d)
            .expect("harness: sample run")
            .flatten()
        {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).expect("under the run").to_path_buf();
                out.push((rel, std::fs::read(&p).expect("harness: sample file")));
            }
        }
    }
    out.sort();
    out
}

fn make_samples(root: &Path) -> Samples {
    let mut runs = Vec::new();
    for (dim, particles, phi) in [(2, 16, 0.7), (3, 24, 0.45)] {
        let config = Config {
            dim,
            particles,
            phi,
            stress: Some(2.0),
            strain: 0.03,
            frame_every: 0.01,
            frames_per_chunk: 2,
            fidelity: Fidelity::Drag,
            format: FrameFormat::Lfdem,
            transient: 0.0,
            seed: 3,
            ..Config::default()
        };
        let dir = root.join(format!("run-{dim}d"));
        let guard = RunOptions {
            max_steps: Some(40),
            ..RunOptions::default()
        };
        suspension::run_with(&config, &dir, &guard).expect("harness: sample run");
        let stopped = std::fs::read(dir.join(sim_output::CHECKPOINT_FILE)).expect("checkpoint");
        suspension::resume(&dir, false).expect("harness: sample run resumed");
        let files = files_under(&dir);
        let frames = frames_io::read_run(&dir.join(frames_io::FRAMES_SUBDIR)).expect("frames");
        let finished = std::fs::read(dir.join(sim_output::CHECKPOINT_FILE)).expect("checkpoint");
        let run = study::source::load_run(&dir).expect("harness: the study reads the run");
        let out = root.join(format!("network-{dim}d"));
        let opts = study::network::NetworkOptions {
            transient: 0.0,
            progress: false,
            ..Default::default()
        };
        study::network::analyse_and_write(&run, &out, &opts).expect("harness: network");
        let read = |name: &str| std::fs::read(out.join(name)).expect("network output");
        use study::network::files;
        let network = [
            read(files::DIAGRAMS),
            read(files::AVERAGES_JSON),
            read(files::BETTI_MEAN),
        ];
        let jsonl = root.join(format!("frames-{dim}d.jsonl"));
        study::source::write_jsonl(&jsonl, &frames).expect("frames.jsonl");
        runs.push(RunSample {
            dim,
            files,
            checkpoints: vec![stopped, finished],
            frames,
            network,
            frames_jsonl: std::fs::read(&jsonl).expect("frames.jsonl"),
        });
    }

    let sweep_dir = root.join("sweep");
    let states = study::sweep::grid(&[2, 3], &[0.7, 0.78], &[1.0, 10.0], &[100, 500]);
    study::sweep::Sweep::create_or_extend(
        &sweep_dir,
        "fuzz seed",
        study::sweep::SweepSettings::default(),
        &states,
    )
    .expect("harness: sweep");
    let manifest = std::fs::read(sweep_dir.join(study::sweep::MANIFEST)).expect("manifest");

    // The LF_DEM sample as frames, and as a Parquet chunk.
    let lf = write(
        root,
        &format!("lfdem/par_{SAMPLE_NAME}.dat"),
        LFDEM_SAMPLE[0],
    );
    write(
        root,
        &format!("lfdem/int_{SAMPLE_NAME}.dat"),
        LFDEM_SAMPLE[1],
    );
    let sample_frames =
        suspension::lfdem::read_folder(lf.parent().expect("dir")).expect("the LF_DEM sample");
    let chunk_dir = root.join("lfdem-chunk");
    frames_io::write_chunk_at(&chunk_dir, 0, 0, &sample_frames).expect("chunk");
    let chunk = |table: &str| std::fs::read(frames_io::chunk_path(&chunk_dir, table, 0)).unwrap();
    let lfdem_chunk = bundle(&[&chunk(PARTICLES_TABLE), &chunk(INTERACTIONS_TABLE)]);

    // Edge CSVs: the frames' networks (periodic, with shifts), random graphs, the example.
    let mut edge_csv = vec![include_bytes!("../../persistence/examples/torus-ring.csv").to_vec()];
    for f in runs
        .iter()
        .flat_map(|r| r.frames.last())
        .chain(sample_frames.first())
    {
        let (g, _) = study::convert::frame_graph(f).expect("frame graph");
        edge_csv.push(edge_list(&g, ""));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for style in ["plain", "sparse", "quoted", "crlf"] {
        edge_csv.push(random_edge_list(&mut rng, style));
    }

    let mut diagram_json = Vec::new();
    for (k, csv) in edge_csv.iter().enumerate() {
        let Ok(read) = input::read(&csv[..], "seed", None, Parallel::Keep, Order::Superlevel)
        else {
            continue;
        };
        let g = &read.graph;
        let options = Options {
            boundary: if g.shift_dim() > 0 {
                Boundary::Periodic
            } else {
                Boundary::Open
            },
            triangles: k % 2 == 1,
            ..Options::default()
        };
        let (p, cycles) = persistence_with_cycles(g, &options).expect("seed persistence");
        let start = g.edges().iter().map(|e| e.weight).fold(p.end, f64::max);
        let total_persistence: Vec<f64> = (0..p.diagrams.len())
            .map(|d| p.total_persistence(d))
            .collect();
        let report = Report {
            p: &p,
            total_persistence: &total_persistence,
            options: &options,
            vertices: g.vertex_count() as u64,
            parallel_edges: read.parallel_edges,
            parallel: Parallel::Keep,
            cycles: (k % 3 == 0).then_some(&cycles),
            rows: read.rows.as_deref(),
            grid: Some(BettiGrid {
                start,
                k: 4,
                curves: (0..p.diagrams.len()).map(|d| p.betti_curve(d)).collect(),
            }),
        };
        let mut out = Vec::new();
        write_json(&mut out, &report, k % 2 == 0).expect("seed JSON");
        diagram_json.push(out);
    }
    Samples {
        runs,
        manifest,
        edge_csv,
        diagram_json,
        lfdem_chunk,
    }
}

/// The CSV of a graph's edges, with a shift column per periodic axis; `ids` prefixes digits
/// to every id (sparse ids).
fn edge_list(g: &WeightedGraph, ids: &str) -> Vec<u8> {
    let d = g.shift_dim();
    let mut s = String::from("source,target,weight");
    for name in ["shift_x", "shift_y", "shift_z"].iter().take(d) {
        let _ = write!(s, ",{name}");
    }
    s.push('\n');
    for e in g.edges() {
        let _ = write!(s, "{ids}{},{ids}{},{}", e.u, e.v, e.weight);
        for k in 0..d {
            let _ = write!(s, ",{}", e.shift[k]);
        }
        s.push('\n');
    }
    s.into_bytes()
}

/// A random multigraph on a dozen vertices in one of the CSV's styles.
fn random_edge_list(rng: &mut ChaCha8Rng, style: &str) -> Vec<u8> {
    let n = 12;
    let mut s = String::new();
    let shifts = rng.gen_range(0..=3);
    if style == "quoted" {
        s.push_str("\u{feff}\"source\", target ,weight");
    } else {
        s.push_str("source,target,weight");
    }
    for name in ["shift_x", "shift_y", "shift_z"].iter().take(shifts) {
        let _ = write!(s, ",{name}");
    }
    if style == "quoted" {
        s.push_str(",note");
    }
    let nl = if style == "crlf" { "\r\n" } else { "\n" };
    s.push_str(nl);
    for _ in 0..30 {
        let u = rng.gen_range(0..n);
        let v = (u + rng.gen_range(1..n)) % n;
        let id = |x: u64| match style {
            "sparse" => 1_000_000_007 * x + 13,
            _ => x,
        };
        let w: f64 = rng.gen_range(0.0..10.0);
        match style {
            "quoted" => {
                let _ = write!(s, "\"{}\", {} ,\"{w}\"", id(u), id(v));
            }
            _ => {
                let _ = write!(s, "{},{},{w}", id(u), id(v));
            }
        }
        for _ in 0..shifts {
            let _ = write!(s, ",{}", rng.gen_range(-1..=1));
        }
        if style == "quoted" {
            s.push_str(",\"a, \"\"quoted\"\"\nnote\"");
        }
        s.push_str(nl);
        if style == "crlf" && rng.gen_ratio(1, 5) {
            s.push_str(nl);
        }
    }
    s.into_bytes()
}

// ---------------------------------------------------------------------------------------------
// Targets

const CSV_WORDS: &[&[u8]] = &[
    b"source",
    b"target",
    b"weight",
    b"shift_x",
    b"shift_y",
    b"shift_z",
    b",",
    b"\"",
    b"\r\n",
    b"\n\n",
    b"\xef\xbb\xbf",
    b" ",
    b"\t",
    b"-",
    b"e",
    b".",
];

const JSON_WORDS: &[&[u8]] = &[
    b"{",
    b"}",
    b"[",
    b"]",
    b",",
    b":",
    b"null",
    b"true",
    b"\"",
    b"\\u0000",
    b"\\ud800",
    b"\"death\":",
    b"\"birth\":",
    b"\"dimension\":",
    b"\"pairs\":",
    b"\"diagrams\":",
    b"\"end\":",
    b"\"order\":\"sublevel\"",
    b"\"boundary\":\"periodic\"",
    b"\"winding\":[1,0]",
    b"\"cycle\":[0,1]",
    b"\"cycle_directions\":[1,-1]",
    b"1e400",
    b"-0",
    b"[[[[[[[[",
];

const TOML_WORDS: &[&[u8]] = &[
    b"dim = ",
    b"particles = ",
    b"phi = ",
    b"stress = ",
    b"rate = ",
    b"strain = ",
    b"frame_every = ",
    b"frames_per_chunk = ",
    b"fidelity = \"normal\"",
    b"solver = \"pcg\"",
    b"format = \"lfdem\"",
    b"kn = ",
    b"max_steps = ",
    b"max_wall = ",
    b"version = ",
    b"[a]",
    b"[[a]]",
    b"\"\"\"",
    b"'''",
    b"= [",
    b"{ a = 1 }",
    b"1979-05-27T07:32:00Z",
    b"=",
    b"\n",
    b"#",
    b"inf",
    b"nan",
    b"true",
    b"0x7f",
    b"1_0",
];

const LFDEM_WORDS: &[&[u8]] = &[
    b"# cumulated strain : ",
    b"# shear disp : ",
    b"# shear rate : ",
    b"# target stress : ",
    b"# np ",
    b"# Lx ",
    b"# Ly ",
    b"# Lz ",
    b"# flow_type ",
    b"#1: ",
    b"#2: cumulated shear strain",
    b"#3: shear rate",
    b"#4: viscosity",
    b"# ",
    b"\n",
    b" ",
    b" 0",
    b" 3",
    b"-",
    MARK,
];

const BINARY_WORDS: &[&[u8]] = &[b"SUSPCKPT", b"\0\0\0\0", b"\xff\xff\xff\xff", b"PAR1", MARK];

const TABLE_WORDS: &[&[u8]] = &[
    b",",
    b"\n",
    b"\r\n",
    b"inf",
    b"NaN",
    b"-",
    b"#",
    b"finished",
    b"jammed",
    b"open",
    b"periodic",
    b" ",
    b"\"",
];

/// Every target, in the order `all` runs them.
pub fn all() -> Vec<Target> {
    vec![
        Target {
            name: "edge-csv",
            about: "graph_persistence::EdgeReader and WeightedGraph::from_csv",
            // Ids are vertex indices here: the CSVs with sparse ids are the CLI's.
            seeds: || {
                let mut s = samples().edge_csv.clone();
                s.retain(|c| WeightedGraph::from_csv(&c[..], "seed", None).is_ok());
                s
            },
            dictionary: CSV_WORDS,
            fixup: None,
            run: edge_csv,
        },
        Target {
            name: "cli-edge-csv",
            about: "persistence_cli::input::read (each --parallel mode) and persistence() on it",
            seeds: || samples().edge_csv.clone(),
            dictionary: CSV_WORDS,
            fixup: None,
            run: cli_edge_csv,
        },
        Target {
            name: "diagram-json",
            about: "persistence_cli::diagram_file::read_diagram_from, then distance's use of it",
            seeds: || samples().diagram_json.clone(),
            dictionary: JSON_WORDS,
            fixup: None,
            run: diagram_json,
        },
        Target {
            name: "lfdem",
            about: "suspension::lfdem::read_run and study::source::load_run on par_, int_, data_",
            seeds: lfdem_seeds,
            dictionary: LFDEM_WORDS,
            fixup: None,
            run: lfdem,
        },
        Target {
            name: "run-toml",
            about: "Config::from_toml_str, Config::from_run_toml, Config::validate",
            seeds: run_toml_seeds,
            dictionary: TOML_WORDS,
            fixup: None,
            run: run_toml,
        },
        Target {
            name: "checkpoint",
            about: "Checkpoint::<Dim2/Dim3>::from_bytes and checkpoint_dim",
            seeds: checkpoint_seeds,
            dictionary: BINARY_WORDS,
            fixup: Some(fix_checksum),
            run: checkpoint,
        },
        Target {
            name: "resume",
            about: "suspension::resume_with (one step) from a fuzzed checkpoint.bin",
            seeds: checkpoint_seeds,
            dictionary: BINARY_WORDS,
            fixup: Some(fix_checksum),
            run: resume,
        },
        Target {
            name: "rheology-csv",
            about: "suspension::output::read_rheology and truncate_rheology",
            seeds: || files_of_runs("rheology.csv"),
            dictionary: TABLE_WORDS,
            fixup: None,
            run: rheology_csv,
        },
        Target {
            name: "parquet-chunk",
            about: "frames_io::read_chunk, read_run and chunk_info on a chunk's two tables",
            seeds: parquet_seeds,
            dictionary: BINARY_WORDS,
            fixup: None,
            run: parquet_chunk,
        },
        Target {
            name: "validate-record",
            about: "suspension::validate::read_record (quick and full plans)",
            seeds: || {
                vec![
                    include_bytes!("../../suspension/docs/validate-quick/validate.csv").to_vec(),
                    include_bytes!("../../suspension/docs/validate-full/validate.csv").to_vec(),
                ]
            },
            dictionary: TABLE_WORDS,
            fixup: None,
            run: validate_record,
        },
        Target {
            name: "study-rheology-csv",
            about: "study::rheology::read_rheology_csv",
            seeds: || files_of_runs("rheology.csv"),
            dictionary: TABLE_WORDS,
            fixup: None,
            run: study_rheology_csv,
        },
        Target {
            name: "study-lfdem-data",
            about: "study::rheology::read_lfdem_data",
            seeds: || vec![LFDEM_SAMPLE[2].to_vec()],
            dictionary: LFDEM_WORDS,
            fixup: None,
            run: study_lfdem_data,
        },
        Target {
            name: "frames-jsonl",
            about: "study::source::read_jsonl",
            seeds: || {
                samples()
                    .runs
                    .iter()
                    .map(|r| r.frames_jsonl.clone())
                    .collect()
            },
            dictionary: JSON_WORDS,
            fixup: None,
            run: frames_jsonl,
        },
        Target {
            name: "sweep-manifest",
            about: "study::sweep::Sweep::open",
            seeds: || vec![samples().manifest.clone()],
            dictionary: JSON_WORDS,
            fixup: None,
            run: sweep_manifest,
        },
        Target {
            name: "diagrams-jsonl",
            about: "study::network::read_diagrams",
            seeds: || network_files(0),
            dictionary: JSON_WORDS,
            fixup: None,
            run: diagrams_jsonl,
        },
        Target {
            name: "averages-json",
            about: "study::network::read_averages",
            seeds: || network_files(1),
            dictionary: JSON_WORDS,
            fixup: None,
            run: averages_json,
        },
        Target {
            name: "betti-mean-csv",
            about: "study::network::read_betti_mean",
            seeds: || network_files(2),
            dictionary: TABLE_WORDS,
            fixup: None,
            run: betti_mean_csv,
        },
        Target {
            name: "paired-windows-csv",
            about: "study::paired::read_rows",
            seeds: || {
                vec![
                    include_bytes!("../../study/docs/tradeoff-paired-2d/paired-windows.csv")
                        .to_vec(),
                    include_bytes!("../../study/docs/tradeoff-paired-3d/paired-windows.csv")
                        .to_vec(),
                ]
            },
            dictionary: TABLE_WORDS,
            fixup: None,
            run: paired_windows_csv,
        },
    ]
}

fn files_of_runs(rel: &str) -> Vec<Vec<u8>> {
    samples()
        .runs
        .iter()
        .map(|r| r.file(rel).to_vec())
        .collect()
}

fn network_files(k: usize) -> Vec<Vec<u8>> {
    samples()
        .runs
        .iter()
        .map(|r| r.network[k].clone())
        .collect()
}

fn edge_csv(bytes: &[u8], _: &Path) -> Outcome {
    let rows = (|| {
        let mut r = EdgeReader::new(bytes, "fuzz.csv")?;
        while r.next_row()?.is_some() {}
        Ok::<_, graph_persistence::GraphError>(())
    })()
    .map_err(text);
    every([
        rows,
        WeightedGraph::from_csv(bytes, "fuzz.csv", None)
            .map(drop)
            .map_err(text),
        WeightedGraph::from_csv(bytes, "fuzz.csv", Some(64))
            .map(drop)
            .map_err(text),
    ])
}

fn cli_edge_csv(bytes: &[u8], _: &Path) -> Outcome {
    let modes = [
        (Parallel::Keep, Order::Superlevel, None),
        (Parallel::First, Order::Sublevel, Some(1u64 << 40)),
        (Parallel::Error, Order::Superlevel, Some(64)),
    ];
    let mut results: Vec<Outcome> = modes
        .iter()
        .enumerate()
        .map(|(k, &(parallel, order, vertices))| {
            let read = input::read(bytes, "fuzz.csv", vertices, parallel, order).map_err(text)?;
            let g = &read.graph;
            let options = Options {
                order,
                floor: 0.0,
                boundary: if g.shift_dim() > 0 {
                    Boundary::Periodic
                } else {
                    Boundary::Open
                },
                triangles: k == 1,
                ..Options::default()
            };
            // What `persistence diagram` runs next, on graphs of the size fuzzing makes.
            if k == 2 {
                persistence_with_cycles(g, &options).map(drop).map_err(text)
            } else {
                persistence(g, &options).map(drop).map_err(text)
            }
        })
        .collect();
    // `--parallel error` and `--vertices 64` refuse some inputs that `keep` reads: the outcome
    // is keep's, the other modes run for their panics and allocations.
    results.swap_remove(0)
}

fn diagram_json(bytes: &[u8], _: &Path) -> Outcome {
    // Dimension 2 is written only with triangles: read for coverage, its absence is no error.
    let _ = read_diagram_from(bytes, "fuzz.json", 2);
    every((0..2).map(|dim| {
        let read = read_diagram_from(bytes, "fuzz.json", dim).map_err(text)?;
        // The distances, as `persistence distance` runs them (bounded sizes only: the
        // matching's cost grows faster than the input).
        if read.diagram.pairs.len() > 300 {
            return Ok(());
        }
        let closed = close_at(read.diagram.clone(), read.end);
        let empty = Diagram {
            dimension: dim,
            pairs: Vec::new(),
        };
        for (a, b, policy) in [
            (&closed, &closed, EssentialPolicy::Floor),
            (&closed, &empty, EssentialPolicy::Floor),
            (&read.diagram, &read.diagram, EssentialPolicy::Match),
        ] {
            bottleneck(a, b, read.end, policy).map_err(text)?;
            wasserstein(a, b, 1.0, read.end, policy).map_err(text)?;
            wasserstein(a, b, 2.5, read.end, policy).map_err(text)?;
        }
        Ok(())
    }))
}

fn lfdem_seeds() -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    for r in &samples().runs {
        out.push(bundle(&[
            r.file("lfdem/par_run.dat"),
            r.file("lfdem/int_run.dat"),
        ]));
    }
    out.push(bundle(&LFDEM_SAMPLE));
    // Without the header values that the data_ file then supplies.
    let strip = |t: &[u8]| -> Vec<u8> {
        String::from_utf8_lossy(t)
            .lines()
            .filter(|l| !l.starts_with("# shear rate") && !l.starts_with("# target stress"))
            .flat_map(|l| format!("{l}\n").into_bytes())
            .collect()
    };
    out.push(bundle(&[
        &strip(LFDEM_SAMPLE[0]),
        &strip(LFDEM_SAMPLE[1]),
        LFDEM_SAMPLE[2],
    ]));
    out
}

fn lfdem(bytes: &[u8], dir: &Path) -> Outcome {
    let parts = unbundle(bytes);
    let names = ["par_f.dat", "int_f.dat", "data_f.dat"];
    for (k, name) in names.iter().enumerate() {
        match parts.get(k) {
            Some(p) => drop(write(dir, name, p)),
            None => remove(dir, name),
        }
    }
    let run = suspension::lfdem::LfdemRun::in_dir(dir, "f");
    every([
        suspension::lfdem::read_run(&run).map(drop).map_err(text),
        study::source::load_run(dir).map(drop).map_err(text),
    ])
}

fn run_toml_seeds() -> Vec<Vec<u8>> {
    let mut out = files_of_runs("run.toml");
    let scene = Config {
        dim: 3,
        phi: 0.55,
        rate: Some(0.5),
        fidelity: Fidelity::Normal,
        kn: Some(300.0),
        max_steps: Some(10),
        ..Config::default()
    };
    out.push(scene.to_run_toml().expect("run.toml").into_bytes());
    out.push(b"dim = 2\nparticles = 100\nphi = 0.78\nstress = 10.0\nstrain = 5\n".to_vec());
    out
}

fn run_toml(bytes: &[u8], _: &Path) -> Outcome {
    let text = std::str::from_utf8(bytes).map_err(text)?;
    every([
        Config::from_toml_str(text)
            .and_then(|c| c.validate())
            .map_err(self::text),
        Config::from_run_toml(text)
            .and_then(|c| c.validate())
            .map_err(self::text),
    ])
}

fn checkpoint_seeds() -> Vec<Vec<u8>> {
    samples()
        .runs
        .iter()
        .flat_map(|r| r.checkpoints.iter().cloned())
        .collect()
}

/// Makes the trailing FNV-1a checksum match the bytes before it.
pub fn fix_checksum(bytes: &mut [u8]) {
    if bytes.len() >= 16 {
        let n = bytes.len() - 8;
        let sum = sim_output::fnv1a(&bytes[..n]);
        bytes[n..].copy_from_slice(&sum.to_le_bytes());
    }
}

fn checkpoint(bytes: &[u8], _: &Path) -> Outcome {
    let two = Checkpoint::<Dim2>::from_bytes(bytes).map(drop);
    let three = Checkpoint::<Dim3>::from_bytes(bytes).map(drop);
    match (two, three) {
        (Err(a), Err(_)) => Err(a),
        _ => Ok(()),
    }
}

fn resume(bytes: &[u8], dir: &Path) -> Outcome {
    let runs = &samples().runs;
    let dim = if Checkpoint::<Dim3>::from_bytes(bytes).is_ok() {
        3
    } else {
        2
    };
    let sample = runs.iter().find(|r| r.dim == dim).unwrap_or(&runs[0]);
    let run = dir.join("run");
    let _ = std::fs::remove_dir_all(&run);
    for (rel, b) in &sample.files {
        if rel != Path::new(sim_output::CHECKPOINT_FILE) {
            write(&run, &rel.to_string_lossy(), b);
        }
    }
    write(&run, sim_output::CHECKPOINT_FILE, bytes);
    let opts = RunOptions {
        max_steps: Some(1),
        ..RunOptions::default()
    };
    suspension::resume_with(&run, &opts).map(drop).map_err(text)
}

fn rheology_csv(bytes: &[u8], dir: &Path) -> Outcome {
    let path = write(dir, "rheology.csv", bytes);
    let read = sim_output::read_rheology(&path).map(drop).map_err(text);
    every([read, sim_output::truncate_rheology(&path, 1).map_err(text)])
}

fn parquet_seeds() -> Vec<Vec<u8>> {
    let s = samples();
    let mut out: Vec<Vec<u8>> = s
        .runs
        .iter()
        .map(|r| {
            bundle(&[
                r.file("frames/particles/chunk-000000.parquet"),
                r.file("frames/interactions/chunk-000000.parquet"),
            ])
        })
        .collect();
    out.push(s.lfdem_chunk.clone());
    out
}

fn parquet_chunk(bytes: &[u8], dir: &Path) -> Outcome {
    let parts = unbundle(bytes);
    let frames = dir.join("frames");
    let _ = std::fs::remove_dir_all(&frames);
    let mut paths = Vec::new();
    for (k, table) in [PARTICLES_TABLE, INTERACTIONS_TABLE].iter().enumerate() {
        let path = frames_io::chunk_path(&frames, table, 0);
        if let Some(p) = parts.get(k) {
            write(
                dir,
                &path.strip_prefix(dir).unwrap_or(&path).to_string_lossy(),
                p,
            );
        }
        paths.push(path);
    }
    let mut results = vec![
        frames_io::read_chunk(&frames, 0).map(drop).map_err(text),
        frames_io::read_run(&frames).map(drop).map_err(text),
    ];
    for p in &paths {
        results.push(frames_io::chunk_info(p).map(drop).map_err(text));
    }
    every(results)
}

fn validate_record(bytes: &[u8], dir: &Path) -> Outcome {
    use suspension::validate::{read_record, Plan};
    let path = write(dir, "validate.csv", bytes);
    let quick = read_record(&Plan::quick(), &path).map(drop).map_err(text);
    let full = read_record(&Plan::full(), &path).map(drop).map_err(text);
    // A record is of one plan: fine when either reads it.
    match (quick, full) {
        (Err(a), Err(_)) => Err(a),
        _ => Ok(()),
    }
}

fn study_rheology_csv(bytes: &[u8], dir: &Path) -> Outcome {
    let path = write(dir, "rheology.csv", bytes);
    study::rheology::read_rheology_csv(&path)
        .map(drop)
        .map_err(text)
}

fn study_lfdem_data(bytes: &[u8], dir: &Path) -> Outcome {
    let path = write(dir, "data_f.dat", bytes);
    study::rheology::read_lfdem_data(&path)
        .map(drop)
        .map_err(text)
}

fn frames_jsonl(bytes: &[u8], dir: &Path) -> Outcome {
    let path = write(dir, "frames.jsonl", bytes);
    study::source::read_jsonl(&path).map(drop).map_err(text)
}

fn sweep_manifest(bytes: &[u8], dir: &Path) -> Outcome {
    write(dir, study::sweep::MANIFEST, bytes);
    study::sweep::Sweep::open(dir).map(drop).map_err(text)
}

fn diagrams_jsonl(bytes: &[u8], dir: &Path) -> Outcome {
    let path = write(dir, "diagrams.jsonl", bytes);
    study::network::read_diagrams(&path)
        .map(drop)
        .map_err(|e| format!("{e:#}"))
}

fn averages_json(bytes: &[u8], dir: &Path) -> Outcome {
    let path = write(dir, "averages.json", bytes);
    study::network::read_averages(&path).map(drop).map_err(text)
}

fn betti_mean_csv(bytes: &[u8], dir: &Path) -> Outcome {
    let path = write(dir, "betti_mean.csv", bytes);
    study::network::read_betti_mean(&path)
        .map(drop)
        .map_err(|e| format!("{e:#}"))
}

fn paired_windows_csv(bytes: &[u8], dir: &Path) -> Outcome {
    let path = write(dir, "paired-windows.csv", bytes);
    study::paired::read_rows(&path)
        .map(drop)
        .map_err(|e| format!("{e:#}"))
}

// ---------------------------------------------------------------------------------------------
// Self-tests: fake targets that misbehave on purpose, to show the harness catches them.

/// Targets that fail on purpose (not in [`all`]): `selftest-panic` panics on inputs of odd
/// length, `selftest-alloc` holds 100 MiB (over the 64 MiB bound) on inputs of even length,
/// `selftest-refused` asks for 3 GiB with `try_reserve` and carries on, `selftest-hard-cap`
/// asks for 3 GiB with `Vec::with_capacity` (the process aborts).
pub fn self_tests() -> Vec<Target> {
    vec![
        Target {
            name: "selftest-panic",
            about: "panics on odd lengths",
            seeds: || vec![b"ok".to_vec()],
            dictionary: &[],
            fixup: None,
            run: |b, _| {
                if b.len() % 2 == 1 {
                    panic!("odd length {}", b.len());
                }
                Ok(())
            },
        },
        Target {
            name: "selftest-alloc",
            about: "holds 100 MiB on even lengths",
            seeds: || vec![b"odd".to_vec()],
            dictionary: &[],
            fixup: None,
            run: |b, _| {
                if b.len() % 2 == 0 {
                    let v: Vec<u8> = Vec::with_capacity(100 << 20);
                    drop(std::hint::black_box(v));
                }
                Ok(())
            },
        },
        Target {
            name: "selftest-refused",
            about: "try_reserve of 3 GiB, error ignored",
            seeds: || vec![b"x".to_vec()],
            dictionary: &[],
            fixup: None,
            run: |_, _| {
                let mut v: Vec<u8> = Vec::new();
                let _ = std::hint::black_box(v.try_reserve(3 << 30));
                Ok(())
            },
        },
        Target {
            name: "selftest-hard-cap",
            about: "Vec::with_capacity(3 GiB)",
            seeds: || vec![b"x".to_vec()],
            dictionary: &[],
            fixup: None,
            run: |_, _| {
                let v: Vec<u8> = Vec::with_capacity(std::hint::black_box(3 << 30));
                drop(std::hint::black_box(v));
                Ok(())
            },
        },
    ]
}
