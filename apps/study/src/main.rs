//! `study`: suspension frames → frictional-network persistence (open and periodic) → sweeps,
//! the paper's figures, and the periodic-versus-open boundary study.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::time::Instant;
use study::analysis::AnalysisOptions;
use study::network::{run_network, Measure, NetworkOptions};
use study::report::make_report;
use study::sweep::{grid, PointStatus, Sweep, SweepSettings};

#[derive(Parser)]
#[command(
    name = "study",
    version,
    about = "Force-network topology vs rheology of dense suspensions: \
    persistence of the frictional contact network under open and periodic conventions"
)]
struct Cli {
    /// On an error, print each of its causes on a line of its own.
    #[arg(long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Persistence of every frame of one run (our run folder, an LF_DEM folder, or frames.jsonl).
    #[command(
        after_help = "Example: study network runs/2d-s10 --transient 1 --out runs/2d-s10/network"
    )]
    Network {
        /// The run folder.
        run_dir: PathBuf,
        /// Output folder (default RUN_DIR/network).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Fill 3-cycles with triangles (the "trivial loops" convention).
        #[arg(long)]
        triangles: bool,
        /// Strain dropped from the averages.
        #[arg(long, default_value_t = 1.0)]
        transient: f64,
        /// What a 2D stress is divided by: `area` (the simulator's σ̃) or `monolayer-depth`
        /// (F 2.8× larger in 2D: the published 2D figures' scale). Recorded in every output.
        #[arg(long, value_enum, default_value = "area")]
        force_scale: study::convert::ForceScale,
    },
    /// Simulate a grid of state points (resumable), then `network` on each.
    #[command(
        after_help = "Example: study sweep --dim 2 --phi 0.78 --stress 1,10 --particles 500 --strain 5 --tolerance 0.003 --out sweeps/2d"
    )]
    Sweep(SweepArgs),
    /// Run (or resume, or finish) point K of a sweep's manifest: one job-array task.
    #[command(after_help = "Example: study run-point sweeps/2d 3")]
    RunPoint {
        /// The sweep folder (holds manifest.json).
        dir: PathBuf,
        /// Point index in the manifest.
        k: usize,
    },
    /// Each point's state (pending, running, done, failed with its log), read from the folders.
    #[command(after_help = "Example: study status study-full")]
    Status {
        /// The sweep folder, or a folder whose sub-folders are sweeps (`study full`'s output).
        dir: PathBuf,
    },
    /// Figures 1–10 (PNG + SVG) and report.md from a sweep folder (or a folder of sweeps).
    #[command(after_help = "Example: study report study-full")]
    Report {
        /// Sweep folder, or a folder whose sub-folders are sweeps.
        dir: PathBuf,
    },
    /// Copy a campaign's ended points without their frames into a folder small enough to
    /// commit, and park the unended ones (their checkpoint, without frames); the copy is a
    /// campaign folder that `report` reads and `full --out` continues.
    #[command(after_help = "Example: study archive study-full apps/study/docs/campaign/data")]
    Archive {
        /// The campaign (or sweep) folder.
        from: PathBuf,
        /// The archive folder (created or updated).
        to: PathBuf,
    },
    /// The boundary study: open vs periodic τ/N against σ̃ and N.
    #[command(
        after_help = "Example: study boundary --dim 3 --phi 0.56 --particles 250,500 --stress 1,10 --strain 3 --out boundary-3d"
    )]
    Boundary(BoundaryArgs),
    /// The README's main job: a small 2D sweep plus the report, ≈ 10 minutes on 2 cores.
    #[command(after_help = "Example: study quick --out quick-study")]
    Quick {
        /// Output folder.
        #[arg(long, default_value = "study-quick")]
        out: PathBuf,
        /// Parallel runs (at least 1).
        #[arg(long, default_value_t = 2, value_parser = suspension::pool::parse_jobs)]
        jobs: usize,
    },
    /// The paper's campaign (days of CPU at N = 2000 / 500, 10 strain units): resumable, rerun to continue.
    #[command(after_help = "Example: study full --jobs 1 --out study-full")]
    Full {
        /// Output folder.
        #[arg(long, default_value = "study-full")]
        out: PathBuf,
        /// Only these sweeps, in this order, comma-separated (default: all, in the order
        /// sweep-3d, size-3d, sweep-2d, size-2d).
        #[arg(long, value_delimiter = ',')]
        sweeps: Vec<String>,
        /// Parallel runs (at least 1).
        #[arg(long, default_value_t = 2, value_parser = suspension::pool::parse_jobs)]
        jobs: usize,
        /// Where the points run: local (this machine, --jobs at a time) or slurm (one job array
        /// per sweep; the output folder must be on storage every node sees).
        #[arg(long, value_enum, default_value = "local")]
        engine: study::slurm::Engine,
        #[command(flatten)]
        slurm: study::slurm::SlurmOptions,
    },
    /// What each simulator setting costs and buys: fidelity levels, step size and contact
    /// stiffness against `full` at disp_max 1e-3 (one run at a time; resumable).
    #[command(after_help = "Example: study tradeoff --stress 1,10 --strain 3 --out tradeoff-2d")]
    Tradeoff(TradeoffArgs),
}

#[derive(Args)]
struct TradeoffArgs {
    /// Dimension.
    #[arg(long, default_value_t = 2)]
    dim: usize,
    /// Particles.
    #[arg(long, default_value_t = 500)]
    particles: usize,
    /// Packing fraction.
    #[arg(long, default_value_t = 0.78)]
    phi: f64,
    /// Imposed stresses σ̃ (a CST and a DST state by default), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,10")]
    stress: Vec<f64>,
    /// Strain of each run.
    #[arg(long, default_value_t = 3.0)]
    strain: f64,
    /// Strain between frames.
    #[arg(long, default_value_t = 0.02)]
    frame_every: f64,
    /// Strain dropped from the averages.
    #[arg(long, default_value_t = 1.0)]
    transient: f64,
    /// Seed shared by every variant.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Only these variants (names as in the table; the reference is always run).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Instead of one run per variant, compare them from WINDOWS states of one reference run
    /// (paired windows: the resolved measurement in the thickened, chaotic state; `--strain`
    /// is then not used). Writes paired-windows.csv and paired.md.
    #[arg(long, value_name = "WINDOWS")]
    paired: Option<usize>,
    /// Paired: strain measured per window.
    #[arg(long, default_value_t = 0.1, requires = "paired")]
    window: f64,
    /// Paired: strain of the reference run between window starts.
    #[arg(long, default_value_t = 0.2, requires = "paired")]
    spacing: f64,
    /// Paired: strain each variant shears from the shared state before its window (a
    /// different stiffness or fidelity relaxes from the reference's state meanwhile).
    #[arg(long, default_value_t = 0.1, requires = "paired")]
    settle: f64,
    /// Output folder.
    #[arg(long, default_value = "study-tradeoff")]
    out: PathBuf,
}

#[derive(Args)]
struct SweepArgs {
    /// Dimension(s), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "2")]
    dim: Vec<usize>,
    /// Packing fractions, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    phi: Vec<f64>,
    /// Imposed stresses σ̃, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    stress: Vec<f64>,
    /// Particle count(s), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "500")]
    particles: Vec<usize>,
    #[command(flatten)]
    common: CommonArgs,
    /// Output (sweep) folder.
    #[arg(long)]
    out: PathBuf,
    /// Where the points run: local (this machine, --jobs at a time) or slurm (one job array;
    /// the output folder must be on storage every node sees).
    #[arg(long, value_enum, default_value = "local")]
    engine: study::slurm::Engine,
    #[command(flatten)]
    slurm: study::slurm::SlurmOptions,
}

#[derive(Args)]
struct CommonArgs {
    /// Strain of each run.
    #[arg(long, default_value_t = 20.0)]
    strain: f64,
    /// Strain between frames.
    #[arg(long, default_value_t = 0.01)]
    frame_every: f64,
    /// Simulator fidelity: drag, normal, full (the reference model, 5–10× the cost of drag).
    #[arg(long, value_enum, default_value = "full")]
    fidelity: suspension::Fidelity,
    /// Strain dropped from averages.
    #[arg(long, default_value_t = 1.0)]
    transient: f64,
    /// Fill triangles in the persistence computation.
    #[arg(long)]
    triangles: bool,
    /// Base seed (point k uses seed + k).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The simulator's step bound (its accuracy setting; default: the simulator's own).
    #[arg(long, conflicts_with = "tolerance")]
    disp_max: Option<f64>,
    /// The simulator's accuracy as the relative η_r error wanted (e.g. 0.003), instead of
    /// --disp-max.
    #[arg(long)]
    tolerance: Option<f64>,
    /// What a 2D stress is divided by when forces are scaled: `area` (the simulator's σ̃) or
    /// `monolayer-depth` (F 2.8× larger in 2D: the published 2D figures' scale, for runs at
    /// 2.8× the paper's 2D stresses).
    #[arg(long, value_enum, default_value = "area")]
    force_scale: study::convert::ForceScale,
    /// The simulator's time integrator: `euler` (one solve per step) or the second-order
    /// `heun` / `midpoint` (two solves per step, far smaller errors at the same step; with
    /// them give --disp-max, not --tolerance).
    #[arg(long, value_enum, default_value = "euler")]
    integrator: suspension::Integrator,
    /// Simulations run at the same time (at least 1).
    #[arg(long, default_value_t = 2, value_parser = suspension::pool::parse_jobs)]
    jobs: usize,
}

impl CommonArgs {
    fn settings(&self) -> SweepSettings {
        SweepSettings {
            strain: self.strain,
            frame_every: self.frame_every,
            fidelity: self.fidelity,
            transient: self.transient,
            triangles: self.triangles,
            seed: self.seed,
            disp_max: self.disp_max,
            tolerance: self.tolerance,
            force_scale: self.force_scale,
            integrator: self.integrator,
        }
    }
}

#[derive(Args)]
struct BoundaryArgs {
    /// Dimension.
    #[arg(long, default_value_t = 3)]
    dim: usize,
    /// Packing fraction.
    #[arg(long, default_value_t = 0.56)]
    phi: f64,
    /// System sizes, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "500,1000,2000")]
    particles: Vec<usize>,
    /// Imposed stresses σ̃, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    stress: Vec<f64>,
    #[command(flatten)]
    common: CommonArgs,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
}

/// Errors are printed on one line, the causes after the message (`study: what: why`), never
/// with a backtrace; with `--verbose`, a line per cause.
fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let verbose = cli.verbose;
    match run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            if verbose {
                eprintln!("study: {e}");
                for cause in e.chain().skip(1) {
                    eprintln!("  caused by: {cause}");
                }
            } else {
                eprintln!("study: {}", suspension::error::one_line(e.as_ref()));
            }
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Network {
            run_dir,
            out,
            triangles,
            transient,
            force_scale,
        } => {
            let out = out.unwrap_or_else(|| run_dir.join("network"));
            let opts = NetworkOptions {
                analysis: AnalysisOptions {
                    triangles,
                    force_scale,
                    ..Default::default()
                },
                transient,
                progress: true,
            };
            let t = Instant::now();
            let avg = run_network(&run_dir, &out, &opts)
                .with_context(|| format!("network of {}", run_dir.display()))?;
            let facts = avg.facts.clone();
            if let Some(f) = facts {
                eprintln!(
                    "{} frames ({}D, N = {}, φ = {:.4}, σ̃ = {}) in {:.1} s → {}",
                    f.frames,
                    f.dim,
                    f.particles,
                    f.phi,
                    f.stress,
                    t.elapsed().as_secs_f64(),
                    out.display()
                );
            }
            for c in &avg.conventions {
                eprintln!(
                    "  {:9} frames averaged {:4}  τ0 = {:.3} ± {:.3}  τ1 = {:.3} ± {:.3}",
                    study::analysis::boundary_name(c.boundary),
                    c.frames,
                    avg.get(c.boundary, Measure::Tau0).m(),
                    avg.get(c.boundary, Measure::Tau0).s(),
                    avg.get(c.boundary, Measure::Tau1).m(),
                    avg.get(c.boundary, Measure::Tau1).s()
                );
            }
        }
        Command::Sweep(a) if a.engine == study::slurm::Engine::Slurm => {
            let states = grid(&a.dim, &a.phi, &a.stress, &a.particles);
            let exe = std::env::current_exe().context("the path of this `study` binary")?;
            study::slurm::sweep_on_slurm(
                &a.out,
                "study sweep",
                a.common.settings(),
                &states,
                &a.slurm,
                &exe,
            )?;
        }
        Command::Sweep(a) => {
            let states = grid(&a.dim, &a.phi, &a.stress, &a.particles);
            run_sweep(
                &a.out,
                "study sweep",
                a.common.settings(),
                &states,
                a.common.jobs,
            )?;
        }
        Command::RunPoint { dir, k } => {
            let sweep = Sweep::open(&dir)?;
            let outcome = sweep.run_point(k, &study::simulator::default_simulator(), &|_| {})?;
            eprintln!("point {k}: {outcome:?}");
        }
        Command::Status { dir } => status(&dir)?,
        Command::Report { dir } => report(&dir)?,
        Command::Archive { from, to } => {
            let s = study::archive::archive(&from, &to)?;
            eprintln!(
                "archive: {} ended points and {} parked (checkpoint without frames) of {} sweeps \
                 in {} ({} files written, {:.1} MB)",
                s.points,
                s.parked,
                s.sweeps,
                to.display(),
                s.written,
                s.bytes as f64 / 1e6
            );
        }
        Command::Boundary(a) => {
            let states = grid(&[a.dim], &[a.phi], &a.stress, &a.particles);
            run_sweep(
                &a.out,
                "study boundary",
                a.common.settings(),
                &states,
                a.common.jobs,
            )?;
            boundary_outputs(&a.out)?;
            report(&a.out)?;
        }
        Command::Quick { out, jobs } => {
            run_preset(&out, study::presets::quick(), jobs, "study quick")?
        }
        Command::Full {
            out,
            sweeps,
            jobs,
            engine,
            slurm,
        } => {
            let chosen = study::presets::select(study::presets::full(), &sweeps)
                .map_err(|e| anyhow::anyhow!("--sweeps: {e}"))?;
            match engine {
                study::slurm::Engine::Slurm => {
                    run_preset_on_slurm(&out, chosen, &slurm, "study full")?
                }
                study::slurm::Engine::Local => run_preset(&out, chosen, jobs, "study full")?,
            }
        }
        Command::Tradeoff(a) => tradeoff(&a)?,
    }
    Ok(())
}

fn run_sweep(
    dir: &Path,
    label: &str,
    settings: SweepSettings,
    states: &[(usize, f64, f64, usize)],
    jobs: usize,
) -> Result<()> {
    study::simulator::suspension_config(
        &study::sweep::StatePoint {
            index: 0,
            dim: states.first().map_or(2, |s| s.0),
            phi: states.first().map_or(0.5, |s| s.1),
            stress: states.first().map_or(1.0, |s| s.2),
            particles: states.first().map_or(100, |s| s.3),
            seed: settings.seed,
        },
        &settings,
    )
    .map_err(anyhow::Error::msg)
    .context("the simulator refuses this sweep's settings")?;
    let sweep = Sweep::create_or_extend(dir, label, settings, states)?;
    let t = Instant::now();
    eprintln!(
        "sweep {}: {} state points, {} at a time",
        dir.display(),
        sweep.manifest.points.len(),
        jobs
    );
    let rep = sweep.run_all(&study::simulator::default_simulator(), jobs)?;
    let busy = if rep.busy.is_empty() {
        String::new()
    } else {
        format!(", {} left to another process", rep.busy.len())
    };
    eprintln!(
        "sweep {}: {} points ({} already done, {} run now{busy}) in {:.0} s; summary.csv written",
        dir.display(),
        rep.total,
        rep.already_done,
        rep.outcomes.len(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `study status DIR`: a sweep folder, or every sweep one level below DIR (as `study full`
/// writes them), then one line of totals.
fn status(dir: &Path) -> Result<()> {
    if dir.join(study::sweep::MANIFEST).is_file() {
        let counts = sweep_status(dir)?;
        println!("{}", status_totals(&counts));
        return Ok(());
    }
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join(study::sweep::MANIFEST).is_file())
        .collect();
    if subs.is_empty() {
        bail!(
            "{} holds no sweep ({} is neither in it nor in any of its sub-folders)",
            dir.display(),
            study::sweep::MANIFEST
        );
    }
    subs.sort();
    let mut all = std::collections::BTreeMap::new();
    for sub in &subs {
        println!("== {}", sub.display());
        for (k, n) in sweep_status(sub)? {
            *all.entry(k).or_insert(0) += n;
        }
    }
    println!("{} (in {} sweeps)", status_totals(&all), subs.len());
    Ok(())
}

/// "N points: a done, b running, ..." from the counts of [`sweep_status`].
fn status_totals(counts: &std::collections::BTreeMap<&'static str, usize>) -> String {
    let total: usize = counts.values().sum();
    let parts: Vec<String> = counts.iter().map(|(k, n)| format!("{n} {k}")).collect();
    format!("{total} points: {}", parts.join(", "))
}

/// One line per point of the sweep in `dir`; returns how many points are in each state.
fn sweep_status(dir: &Path) -> Result<std::collections::BTreeMap<&'static str, usize>> {
    let sweep = Sweep::open(dir)?;
    // The queue, asked once, only to tell a stale marker (a task killed hard) from a live one.
    let live = study::slurm::live_tasks_of(&sweep);
    let mut counts = std::collections::BTreeMap::new();
    for p in &sweep.manifest.points {
        let status = sweep.status(p);
        // Another local process holding the point's lock (a finished point has none left).
        let holder =
            study::lock::live_holder(&sweep.point_dir(p)).filter(|_| !status.is_complete());
        let text = study::slurm::status_text(&sweep, p, live.as_deref());
        let kind = match (study::slurm::task_state(&sweep, p), &status) {
            _ if text.as_ref().is_some_and(|t| t.starts_with("stale")) => "stale",
            (None, _) if holder.is_some() => "running",
            (Some(study::slurm::TaskState::Queued { .. }), _) => "pending",
            (Some(study::slurm::TaskState::Running { .. }), _) => "running",
            (None, PointStatus::Done) => "done",
            (None, PointStatus::Jammed(_)) => "jammed",
            (None, PointStatus::Failed(_)) => "failed",
            (None, PointStatus::Pending) => "pending",
            (None, _) => "started",
        };
        *counts.entry(kind).or_insert(0) += 1;
        // Queued or running as a Slurm task (from the point's markers), else the folder's state.
        let text = match (text, holder) {
            (Some(t), _) => t,
            (None, Some(h)) => format!(
                "running ({h}, {})",
                study::sweep::progress(&sweep.run_folder(p))
            ),
            (None, None) => match status {
                PointStatus::Failed(m) => format!(
                    "failed: {} (log: {})",
                    m.lines().next().unwrap_or(""),
                    study::slurm::failure_log(&sweep, p).display()
                ),
                PointStatus::Partial => partial_state(&sweep.run_folder(p)),
                PointStatus::Jammed(m) => {
                    if sweep.has_network(p) {
                        format!("{m} (eta_r infinite; network of the frames before it)")
                    } else {
                        format!("{m} (eta_r infinite; no network)")
                    }
                }
                other => format!("{other:?}").to_lowercase(),
            },
        };
        println!("{:4} {:40} {}", p.index, p.dir_name(), text);
    }
    Ok(counts)
}

/// A started point that is not running: where it resumes (its last checkpoint), and whether it
/// was restored from an archive without its earlier frames.
fn partial_state(run: &suspension::folder::RunFolder) -> String {
    let at = match suspension::run_status(run.path()) {
        Ok(suspension::RunStatus::InProgress { strain, .. })
        | Ok(suspension::RunStatus::Stopped { strain, .. }) => {
            format!("resumes from strain {strain:.2}")
        }
        _ => format!("strain {:.2}", run.latest_strain()),
    };
    if run
        .frames_dir()
        .join(suspension::frames_io::LOST_PREFIX_MARKER)
        .is_file()
    {
        format!("parked ({at}; the frames before it were not archived)")
    } else {
        format!("started ({at})")
    }
}

fn report(dir: &Path) -> Result<()> {
    let rep = make_report(dir)?;
    eprintln!(
        "report: {} figures in {} (report.md){}",
        rep.figures.len(),
        rep.dir.display(),
        if rep.missing.is_empty() {
            String::new()
        } else {
            format!("; missing: {}", rep.missing.len())
        }
    );
    for m in &rep.missing {
        eprintln!("  missing {m}");
    }
    Ok(())
}

fn boundary_outputs(dir: &Path) -> Result<()> {
    let md = study::boundary::write_boundary_outputs(dir)?;
    println!("{md}");
    Ok(())
}

/// A preset on Slurm: one job array per sweep of the preset, all submitted before any is
/// waited for (with `--wait` the arrays run side by side and the report follows; without it
/// the job ids are printed and the command returns).
fn run_preset_on_slurm(
    out: &Path,
    sweeps: Vec<study::presets::PresetSweep>,
    opts: &study::slurm::SlurmOptions,
    label: &str,
) -> Result<()> {
    if !opts.dry_run {
        // One "no Slurm" line, before anything is written.
        study::slurm::check_slurm()?;
    }
    let exe = std::env::current_exe().context("the path of this `study` binary")?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let submit = |s: &study::presets::PresetSweep| {
        study::slurm::sweep_on_slurm(
            &out.join(s.name),
            label,
            s.settings.clone(),
            &s.states,
            opts,
            &exe,
        )
    };
    let results: Vec<_> = if opts.wait && !opts.dry_run {
        // sbatch --wait blocks until its array ends: one waiting thread per sweep.
        std::thread::scope(|scope| {
            let handles: Vec<_> = sweeps
                .iter()
                .map(|s| scope.spawn(move || submit(s)))
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(study::slurm::SlurmError::Submit("panicked".into()))
                    })
                })
                .collect()
        })
    } else {
        sweeps.iter().map(submit).collect()
    };
    let mut failures = Vec::new();
    for (s, r) in sweeps.iter().zip(results) {
        if let Err(e) = r {
            if matches!(e, study::slurm::SlurmError::NoSlurm(_)) {
                return Err(e.into());
            }
            eprintln!("{}: {e}", s.name);
            failures.push(format!("{}: {e}", s.name));
        }
    }
    if opts.dry_run {
        return Ok(());
    }
    if opts.wait {
        report(out)?;
    } else {
        eprintln!(
            "{label}: submitted; watch with `study status {}`; once every point is done, \
             `study report {}` makes the figures (rerunning this command resubmits only the \
             points that are not done, queued or running)",
            out.display(),
            out.display()
        );
    }
    if !failures.is_empty() {
        bail!(
            "some Slurm tasks failed (rerun the same command to resubmit only those):\n{}",
            failures.join("\n")
        );
    }
    Ok(())
}

fn run_preset(
    out: &Path,
    sweeps: Vec<study::presets::PresetSweep>,
    jobs: usize,
    label: &str,
) -> Result<()> {
    let t = Instant::now();
    std::fs::create_dir_all(out)?;
    let mut failures = Vec::new();
    for s in &sweeps {
        if let Err(e) = run_sweep(
            &out.join(s.name),
            label,
            s.settings.clone(),
            &s.states,
            jobs,
        ) {
            eprintln!("{}", suspension::error::one_line(e.as_ref()));
            failures.push(format!("{}: {e}", s.name));
        }
    }
    report(out)?;
    eprintln!(
        "{label}: {:.0} s in total; report: {}",
        t.elapsed().as_secs_f64(),
        out.join("report/report.md").display()
    );
    if !failures.is_empty() {
        bail!(
            "some runs failed (rerun the same command to retry them):\n{}",
            failures.join("\n")
        );
    }
    Ok(())
}

fn tradeoff(a: &TradeoffArgs) -> Result<()> {
    use study::tradeoff::{default_variants, run_tradeoff, Scene, REFERENCE};
    let all = default_variants();
    for name in &a.only {
        if !all.iter().any(|v| &v.name == name) {
            let names: Vec<&str> = all.iter().map(|v| v.name.as_str()).collect();
            bail!("unknown variant `{name}` (known: {})", names.join(", "));
        }
    }
    let variants: Vec<_> = all
        .into_iter()
        .filter(|v| a.only.is_empty() || v.name == REFERENCE || a.only.contains(&v.name))
        .collect();
    let scene = Scene {
        dim: a.dim,
        particles: a.particles,
        phi: a.phi,
        stresses: a.stress.clone(),
        strain: a.strain,
        frame_every: a.frame_every,
        transient: a.transient,
        seed: a.seed,
    };
    if let Some(count) = a.paired {
        let windows = study::paired::Windows {
            count,
            window: a.window,
            spacing: a.spacing,
            settle: a.settle,
        };
        eprintln!(
            "tradeoff, paired: {} variants × {count} windows × {} stresses, into {}",
            variants.len(),
            scene.stresses.len(),
            a.out.display()
        );
        let rows = study::paired::run_paired(&scene, &variants, &windows, &a.out, &mut |line| {
            eprintln!("  {line}")
        })?;
        println!(
            "tradeoff, paired: {} window rows in {}",
            rows.len(),
            a.out.join("paired.md").display()
        );
        return Ok(());
    }
    eprintln!(
        "tradeoff: {} variants × {} stresses, one run at a time, into {}",
        variants.len(),
        scene.stresses.len(),
        a.out.display()
    );
    let rows = run_tradeoff(&scene, &variants, &a.out, &mut |line| eprintln!("  {line}"))?;
    let failed = rows.iter().filter(|r| r.outcome.is_err()).count();
    println!(
        "tradeoff: {} rows ({failed} failed) in {}",
        rows.len(),
        a.out.join("tradeoff.md").display()
    );
    Ok(())
}
