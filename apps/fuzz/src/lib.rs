//! Fuzzing on stable Rust: every parser of the workspace gets arbitrary bytes and near-valid
//! mutations of real files, and must neither panic nor allocate beyond a bound.
//!
//! # Parsers covered (one target each, see [`targets::all`])
//! | target | parser | input |
//! |---|---|---|
//! | `edge-csv` | `graph_persistence::EdgeReader`, `WeightedGraph::from_csv` | edge CSV |
//! | `cli-edge-csv` | `persistence_cli::input::read` in each `--parallel` mode, then the `persistence()` the CLI runs | edge CSV |
//! | `diagram-json` | `persistence_cli::diagram_file::read_diagram_from`, then `distance`'s use of it | diagram JSON |
//! | `lfdem` | `suspension::lfdem::read_run`, `study::source::load_run` | LF_DEM `par_`, `int_`, `data_` |
//! | `run-toml` | `Config::from_toml_str`, `Config::from_run_toml`, `Config::validate` | scene TOML, run.toml |
//! | `checkpoint` | `output::Checkpoint::from_bytes` (2D and 3D), `output::checkpoint_dim` | checkpoint.bin |
//! | `resume` | `suspension::resume_with` (one step) on a run with the fuzzed checkpoint | checkpoint.bin |
//! | `rheology-csv` | `suspension::output::read_rheology`, `truncate_rheology` | rheology.csv |
//! | `parquet-chunk` | `frames_io::read_chunk`, `read_run`, `chunk_info` | a chunk's two Parquet tables |
//! | `validate-record` | `suspension::validate::read_record` (quick and full plans) | validate.csv |
//! | `study-rheology-csv` | `study::rheology::read_rheology_csv` | rheology.csv |
//! | `study-lfdem-data` | `study::rheology::read_lfdem_data` | LF_DEM `data_` |
//! | `frames-jsonl` | `study::source::read_jsonl` | frames.jsonl |
//! | `sweep-manifest` | `study::sweep::Sweep::open` | manifest.json |
//! | `diagrams-jsonl` | `study::network::read_diagrams` | diagrams.jsonl |
//! | `averages-json` | `study::network::read_averages` | averages.json |
//! | `betti-mean-csv` | `study::network::read_betti_mean` | betti_mean.csv |
//! | `paired-windows-csv` | `study::paired::read_rows` | paired-windows.csv |
//!
//! Not covered: the Python package's inputs (numpy arrays, typed by the bindings, not bytes),
//! command-line arguments (clap), the study's Slurm markers and `squeue` output (read by
//! whitespace splits that cannot fail), and serde's `Deserialize` of the library's types,
//! which no file format of the workspace uses.
//!
//! # How an input is judged
//! Each input is saved to `FINDINGS/inflight-TARGET.bin` (so that an abort leaves it behind),
//! then parsed under [`std::panic::catch_unwind`] with the [`alloc::CountingAlloc`] measuring.
//! `Ok` and `Err` are both fine (an `Err` is the parser refusing bad input); a **finding** is
//! a panic, a parse whose peak allocation passes [`bound`]`(input length)`, or a request the
//! allocator refused at its hard cap ([`alloc::HARD_CAP`]; the process then usually aborts
//! with the target named, and the saved input is the finding). A parse running longer than
//! the timeout aborts the process the same way.
//!
//! Findings are saved as `FINDINGS/TARGET-KIND-ITERATION.bin` (the first three of each kind
//! and place), with a shrunk copy `….min.bin` of the first.

pub mod alloc;
pub mod mutate;
pub mod targets;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, Once};
use std::time::{Duration, Instant};

/// What a parse returned: `Err` is the parser refusing the input (its message), which is fine.
pub type Outcome = Result<(), String>;

/// One parser under test.
pub struct Target {
    /// Name on the command line.
    pub name: &'static str,
    /// What is called, in a few words.
    pub about: &'static str,
    /// Valid inputs (each must parse `Ok`), made by the format's own writer where it has one.
    pub seeds: fn() -> Vec<Vec<u8>>,
    /// Tokens worth inserting.
    pub dictionary: &'static [&'static [u8]],
    /// Repairs a mutated input's integrity check (a checksum) so that the mutation reaches
    /// the parser's later stages; applied to three mutated inputs in four.
    pub fixup: Option<fn(&mut [u8])>,
    /// Runs the parser(s) on the bytes. `dir` is an empty scratch directory of this target's
    /// (for parsers that read files); whatever the call leaves there is overwritten next time.
    pub run: fn(&[u8], &Path) -> Outcome,
}

/// The allocation bound of one parse of an input of `len` bytes: 1000 bytes per input byte,
/// and never less than 64 MiB. Generous for any honest parser (the workspace's readers hold
/// a few dozen bytes per input byte), and tight enough that a length field believed without
/// a check (`Vec::with_capacity(n)` with `n` read from the file) is caught at once.
pub fn bound(len: usize) -> usize {
    (64usize << 20).max(len.saturating_mul(1000))
}

/// How long to fuzz each target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Budget {
    /// This many inputs (the seeds included).
    Iterations(u64),
    /// This many seconds (at least the seeds are run).
    Seconds(f64),
}

/// How to fuzz.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Master seed: input `i` of target `t` depends only on `(seed, t, i)`.
    pub seed: u64,
    /// Per target.
    pub budget: Budget,
    /// Where findings and in-flight inputs go (created).
    pub findings: PathBuf,
    /// A single parse taking longer aborts the process (as a finding).
    pub timeout: Duration,
    /// Shrink the first input of each finding.
    pub minimize: bool,
    /// Print findings as they come.
    pub verbose: bool,
}

/// What went wrong with one input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Problem {
    /// The parser panicked.
    Panic {
        /// `file:line:column` of the panic.
        location: String,
        /// Its message.
        message: String,
    },
    /// The parse's peak allocation passed the bound.
    Allocation {
        /// Peak bytes.
        peak: usize,
        /// The bound for this input.
        bound: usize,
    },
    /// The allocator refused a request at its hard cap, and the parser carried on.
    Refused {
        /// The refused request's size.
        size: usize,
    },
}

impl Problem {
    /// A short name: `panic`, `alloc` or `refused`.
    pub fn kind(&self) -> &'static str {
        match self {
            Problem::Panic { .. } => "panic",
            Problem::Allocation { .. } => "alloc",
            Problem::Refused { .. } => "refused",
        }
    }

    /// Findings with the same signature are one bug: the panic's location, or the kind.
    pub fn signature(&self) -> String {
        match self {
            Problem::Panic { location, .. } => format!("panic at {location}"),
            other => other.kind().to_string(),
        }
    }
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Problem::Panic { location, message } => write!(f, "panic at {location}: {message}"),
            Problem::Allocation { peak, bound } => {
                write!(f, "peak allocation {peak} bytes, over the bound of {bound}")
            }
            Problem::Refused { size } => write!(
                f,
                "a request of {size} bytes was refused at the hard cap and the parse went on"
            ),
        }
    }
}

/// One input's result.
#[derive(Clone, Debug)]
pub struct Execution {
    /// `Ok(Ok)`, `Ok(Err)`, or the problem.
    pub result: Result<Outcome, Problem>,
    /// Peak bytes of the parse.
    pub peak: usize,
}

/// A bug found: its first input and how many inputs showed it.
#[derive(Clone, Debug)]
pub struct Finding {
    /// What went wrong (for the first input).
    pub problem: Problem,
    /// Iteration of the first input.
    pub iteration: u64,
    /// Inputs with this signature.
    pub count: u64,
    /// Saved inputs (the first three), and the shrunk first one.
    pub files: Vec<PathBuf>,
}

/// What fuzzing one target did.
#[derive(Clone, Debug, Default)]
pub struct TargetReport {
    /// The target.
    pub name: String,
    /// Inputs run.
    pub inputs: u64,
    /// Parsed.
    pub ok: u64,
    /// Refused with an error.
    pub err: u64,
    /// Inputs that were findings.
    pub finding_inputs: u64,
    /// Distinct findings, by signature.
    pub findings: Vec<Finding>,
    /// Largest peak allocation of one parse.
    pub max_peak: usize,
    /// Longest input.
    pub max_len: usize,
    /// Wall time.
    pub seconds: f64,
}

thread_local! {
    /// Set while a target runs on this thread: the panic hook then records instead of printing.
    static CAPTURE: RefCell<Option<Option<(String, String)>>> = const { RefCell::new(None) };
}

/// Installs (once) a panic hook that records panics of targets (location, message) and leaves
/// every other panic to the previous hook.
fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let captured = CAPTURE.with(|c| {
                let mut c = c.borrow_mut();
                match c.as_mut() {
                    Some(slot) => {
                        let location = info.location().map_or("?".to_string(), |l| format!("{l}"));
                        let payload = info.payload();
                        let message = payload
                            .downcast_ref::<&str>()
                            .map(|s| s.to_string())
                            .or_else(|| payload.downcast_ref::<String>().cloned())
                            .unwrap_or_else(|| "(non-string panic payload)".into());
                        *slot = Some((location, message));
                        true
                    }
                    None => false,
                }
            });
            if !captured {
                previous(info);
            }
        }));
    });
}

/// The parse under way, for the watchdog: when it started and what it is.
static UNDER_WAY: Mutex<Option<(Instant, Duration, &'static String)>> = Mutex::new(None);

/// Starts (once) a thread that aborts the process when one parse runs past its timeout.
fn start_watchdog() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        std::thread::spawn(|| loop {
            std::thread::sleep(Duration::from_millis(500));
            let guard = UNDER_WAY.lock().unwrap_or_else(|e| e.into_inner());
            if let Some((start, timeout, context)) = *guard {
                if start.elapsed() > timeout {
                    eprintln!(
                        "fuzz-parsers: FINDING (timeout): one parse has run for more than {:.0} s; \
                         {context}",
                        timeout.as_secs_f64()
                    );
                    std::process::abort();
                }
            }
        });
    });
}

/// The input of iteration `i` of a target (seeds first, unmutated).
pub fn input_for(target: &Target, seeds: &[Vec<u8>], seed: u64, i: u64) -> Vec<u8> {
    if let Some(s) = seeds.get(i as usize) {
        return s.clone();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(mix(seed, target.name, i));
    let mutator = mutate::Mutator {
        seeds,
        dictionary: target.dictionary,
    };
    let mut input = mutator.input(&mut rng);
    if let Some(fix) = target.fixup {
        if rand::Rng::gen_ratio(&mut rng, 3, 4) {
            fix(&mut input);
        }
    }
    input
}

/// A 64-bit seed from the master seed, the target's name and the iteration (SplitMix64 steps).
fn mix(seed: u64, name: &str, i: u64) -> u64 {
    let step = |mut z: u64| {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let mut h = step(seed);
    for b in name.bytes() {
        h = step(h ^ b as u64);
    }
    step(h ^ i)
}

/// Runs one target over its budget.
pub struct Runner<'a> {
    target: &'a Target,
    settings: &'a Settings,
    scratch: PathBuf,
    inflight: File,
    inflight_path: PathBuf,
    context: &'static String,
}

impl<'a> Runner<'a> {
    /// Prepares the findings directory, the scratch directory and the in-flight file.
    pub fn new(target: &'a Target, settings: &'a Settings) -> std::io::Result<Runner<'a>> {
        install_panic_hook();
        start_watchdog();
        std::fs::create_dir_all(&settings.findings)?;
        // Parsers of files read them from here: in memory when /dev/shm is there (the
        // writers' fsyncs then cost nothing), else beside the findings.
        let shm = Path::new("/dev/shm");
        let base = if shm.is_dir() {
            shm
        } else {
            &settings.findings
        };
        let scratch = base.join(format!(
            "fuzz-parsers-{}-scratch-{}",
            std::process::id(),
            target.name
        ));
        std::fs::create_dir_all(&scratch)?;
        let inflight_path = settings
            .findings
            .join(format!("inflight-{}.bin", target.name));
        let inflight = File::create(&inflight_path)?;
        // Leaked once per target: the allocator and the watchdog print it from anywhere.
        let context: &'static String = Box::leak(Box::new(format!(
            "target `{}`; the input is saved as {} (replay: fuzz-parsers --target {} --replay {})",
            target.name,
            inflight_path.display(),
            target.name,
            inflight_path.display()
        )));
        Ok(Runner {
            target,
            settings,
            scratch,
            inflight,
            inflight_path,
            context,
        })
    }

    /// Runs the target on one input: saved first, then parsed under measurement.
    pub fn execute(&self, input: &[u8]) -> Execution {
        // Saved where an abort leaves it (page cache: a write, no sync).
        let mut file = &self.inflight;
        let _ = file
            .set_len(0)
            .and_then(|_| file.seek(SeekFrom::Start(0)))
            .and_then(|_| file.write_all(input));
        execute_in(
            self.target,
            input,
            &self.scratch,
            self.settings.timeout,
            self.context,
        )
    }

    /// Fuzzes until the budget is spent.
    pub fn run(&self) -> TargetReport {
        let t0 = Instant::now();
        let seeds = (self.target.seeds)();
        let mut report = TargetReport {
            name: self.target.name.to_string(),
            ..TargetReport::default()
        };
        let mut by_signature: BTreeMap<String, usize> = BTreeMap::new();
        let mut i = 0u64;
        loop {
            let more = match self.settings.budget {
                Budget::Iterations(n) => i < n,
                Budget::Seconds(s) => (i as usize) < seeds.len() || t0.elapsed().as_secs_f64() < s,
            };
            if !more {
                break;
            }
            let input = input_for(self.target, &seeds, self.settings.seed, i);
            let e = self.execute(&input);
            report.inputs += 1;
            report.max_peak = report.max_peak.max(e.peak);
            report.max_len = report.max_len.max(input.len());
            match e.result {
                Ok(Ok(())) => report.ok += 1,
                Ok(Err(_)) => report.err += 1,
                Err(problem) => {
                    report.finding_inputs += 1;
                    let sig = problem.signature();
                    let k = *by_signature.entry(sig).or_insert_with(|| {
                        report.findings.push(Finding {
                            problem: problem.clone(),
                            iteration: i,
                            count: 0,
                            files: Vec::new(),
                        });
                        report.findings.len() - 1
                    });
                    let f = &mut report.findings[k];
                    f.count += 1;
                    if f.count <= 3 {
                        let path = self.settings.findings.join(format!(
                            "{}-{}-{i}.bin",
                            self.target.name,
                            problem.kind()
                        ));
                        if std::fs::write(&path, &input).is_ok() {
                            f.files.push(path.clone());
                        }
                        if self.settings.verbose {
                            eprintln!(
                                "fuzz-parsers: FINDING {} iteration {i} (seed {}): {problem}; \
                                 input saved as {}",
                                self.target.name,
                                self.settings.seed,
                                path.display()
                            );
                        }
                        if f.count == 1 && self.settings.minimize {
                            let small = self.minimize(&input, &problem.signature());
                            let min_path = path.with_extension("min.bin");
                            if std::fs::write(&min_path, &small).is_ok() {
                                f.files.push(min_path);
                            }
                        }
                    }
                }
            }
            i += 1;
        }
        // Nothing in flight any more: an abort did not happen.
        let _ = std::fs::remove_file(&self.inflight_path);
        let _ = std::fs::remove_dir_all(&self.scratch);
        report.seconds = t0.elapsed().as_secs_f64();
        report
    }

    /// A shorter input with the same finding signature: chunks removed greedily, halving the
    /// chunk size down to one byte (at most 4000 parses).
    pub fn minimize(&self, input: &[u8], signature: &str) -> Vec<u8> {
        let mut best = input.to_vec();
        let mut tries = 0;
        let mut chunk = best.len().div_ceil(2).max(1);
        loop {
            let mut at = 0;
            while at < best.len() && tries < 4000 {
                let mut candidate = best.clone();
                candidate.drain(at..(at + chunk).min(best.len()));
                tries += 1;
                let same = matches!(
                    self.execute(&candidate).result,
                    Err(ref p) if p.signature() == signature
                );
                if same {
                    best = candidate;
                } else {
                    at += chunk;
                }
            }
            if chunk == 1 || tries >= 4000 {
                return best;
            }
            chunk = chunk.div_ceil(2);
        }
    }
}

/// Runs `target` on `input` with `dir` as its scratch directory, under measurement.
pub fn execute_in(
    target: &Target,
    input: &[u8],
    dir: &Path,
    timeout: Duration,
    context: &'static String,
) -> Execution {
    install_panic_hook();
    CAPTURE.with(|c| *c.borrow_mut() = Some(None));
    *UNDER_WAY.lock().unwrap_or_else(|e| e.into_inner()) = Some((Instant::now(), timeout, context));
    let measure = alloc::Measure::start(context);
    let result = catch_unwind(AssertUnwindSafe(|| (target.run)(input, dir)));
    let usage = measure.finish();
    *UNDER_WAY.lock().unwrap_or_else(|e| e.into_inner()) = None;
    let panic = CAPTURE.with(|c| c.borrow_mut().take()).flatten();
    let limit = bound(input.len());
    let result = match result {
        Err(_) => {
            let (location, message) =
                panic.unwrap_or_else(|| ("?".into(), "(panic not recorded)".into()));
            Err(Problem::Panic { location, message })
        }
        Ok(_) if usage.refused > 0 => Err(Problem::Refused {
            size: usage.refused,
        }),
        Ok(_) if usage.peak > limit => Err(Problem::Allocation {
            peak: usage.peak,
            bound: limit,
        }),
        Ok(outcome) => Ok(outcome),
    };
    Execution {
        result,
        peak: usage.peak,
    }
}

/// Runs each of `targets` with `settings`, printing a line per target when `print` is set.
pub fn fuzz(targets: &[&Target], settings: &Settings, print: bool) -> Vec<TargetReport> {
    if print {
        println!(
            "{:<22} {:>9} {:>9} {:>9} {:>8} {:>10} {:>9} {:>8}",
            "target", "inputs", "ok", "err", "findings", "peak MiB", "max len", "seconds"
        );
    }
    let mut out = Vec::new();
    for t in targets {
        let report = match Runner::new(t, settings) {
            Ok(r) => r.run(),
            Err(e) => {
                eprintln!("fuzz-parsers: {}: cannot prepare: {e}", t.name);
                std::process::exit(2);
            }
        };
        if print {
            println!(
                "{:<22} {:>9} {:>9} {:>9} {:>8} {:>10.1} {:>9} {:>8.1}",
                report.name,
                report.inputs,
                report.ok,
                report.err,
                report.finding_inputs,
                report.max_peak as f64 / (1 << 20) as f64,
                report.max_len,
                report.seconds
            );
            for f in &report.findings {
                println!(
                    "    {} × {} (first at iteration {}): {}",
                    f.count,
                    f.problem.kind(),
                    f.iteration,
                    f.problem
                );
                for p in &f.files {
                    println!("        {}", p.display());
                }
            }
        }
        out.push(report);
    }
    out
}
