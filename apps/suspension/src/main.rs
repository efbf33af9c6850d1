//! `suspension`: run or resume a simulation of a sheared frictional suspension.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use suspension::sparse_hydro::SolverMethod;
use suspension::{
    Config, Fidelity, FrameFormat, FrictionBound, Integrator, KnRule, RunOutcome, RunSummary,
};

/// Prints a line to stdout, ignoring a closed pipe (`suspension run … | head -1`): the
/// run's results are its files, so a reader that stopped listening must not end it.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// Exit status of a run that ended shear-jammed (`run`, `resume`).
const EXIT_JAMMED: u8 = 3;
/// Exit status of a run stopped by `--max-steps` / `--max-wall` (resumable).
const EXIT_STOPPED: u8 = 4;

/// The exit statuses, for `--help`.
macro_rules! exit_help {
    () => {
        "Exit status of `run` and `resume`: 0 finished (end strain reached), \
    1 error (one line on stderr says what was wrong), 2 bad command line, 3 jammed (the flow \
    stopped before the end strain: eta_r is infinite; a resume does not continue it), 4 \
    stopped by --max-steps or --max-wall (checkpoint written: `suspension resume DIR` \
    continues). `validate` exits 0 when its grid ran, jammed points included."
    };
}
const EXIT_HELP: &str = exit_help!();

#[derive(Parser)]
#[command(
    name = "suspension",
    version,
    about = "2D/3D dense frictional suspensions under \
    stress- or rate-controlled Lees-Edwards shear (model: apps/suspension/docs/model.md)",
    after_help = EXIT_HELP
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
    /// Start a run into a new directory.
    #[command(after_help = concat!(
        "Example: suspension run --dim 3 --particles 500 --phi 0.56 --stress 10 --strain 5 \
         --tolerance 0.003 --out runs/3d-s10\n\n",
        exit_help!()
    ))]
    Run(Box<RunArgs>),
    /// Flow curves against the literature: runs (or resumes) a grid of state points, then
    /// writes validate.csv, validate.md (table, φ_J fits, checks) and flow_curve.png.
    #[command(after_help = "Example: suspension validate --quick --out validate-quick --jobs 2")]
    Validate {
        /// The quick subset (2D N = 500, φ_A 0.76 and 0.78, σ̃ 0.1, 1 and 10, 1.5 strain
        /// units; ~10–15 min on 2 cores), report only. Without it: the full, resumable grid
        /// with PASS/FAIL (many hours).
        #[arg(long)]
        quick: bool,
        /// The extremes table instead of a flow-curve grid: σ̃ 0.01–1000, φ beyond jamming,
        /// δ = 1e-4, the largest tolerance, N = 2 (refused) to 8000, each in 2D and 3D at
        /// `full`, with outcome, force balance, overlaps and cost per row (extremes.csv,
        /// extremes.md; ~16 min on one core). A refused or failed row is a row, not an error.
        #[arg(long, conflicts_with_all = ["quick", "strain", "fidelity"])]
        extremes: bool,
        /// With --extremes: only these rows, a comma-separated list of names (`stress-100`,
        /// both dimensions) or ids (`stress-100-3d`).
        #[arg(long, requires = "extremes", value_name = "ROWS")]
        only: Option<String>,
        /// Strain per state point (overrides the variant's).
        #[arg(long)]
        strain: Option<f64>,
        /// Fidelity of the runs (default full).
        #[arg(long, value_enum)]
        fidelity: Option<Fidelity>,
        /// Output folder (state points under OUT/runs are kept and resumed).
        #[arg(long)]
        out: PathBuf,
        /// State points run at the same time, at least 1 (one core each is best: set
        /// RAYON_NUM_THREADS=1 when JOBS equals the cores).
        #[arg(long, default_value_t = 1, value_parser = suspension::pool::parse_jobs)]
        jobs: usize,
        /// Only write the reports from the points already finished (runs nothing).
        #[arg(long)]
        report_only: bool,
        /// The validate.csv of an earlier session of the same plan and model: its points
        /// count as finished and are not run again (the grid's record in the repository,
        /// apps/suspension/docs/validate-full/validate.csv, continues the grid on a new
        /// machine).
        #[arg(long, value_name = "CSV")]
        record: Option<PathBuf>,
    },
    /// Continue a killed or stopped run from its last checkpoint (a finished or jammed one
    /// is left alone and its summary printed).
    #[command(after_help = concat!(
        "Example: suspension resume runs/3d-s10 --max-wall 3600\n\n",
        exit_help!()
    ))]
    Resume {
        /// The run directory.
        dir: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// End this session cleanly after this many steps (checkpoint, exit status 4).
        #[arg(long = "max-steps")]
        max_steps: Option<u64>,
        /// End this session cleanly after this many seconds of stepping (as --max-steps).
        #[arg(long = "max-wall")]
        max_wall: Option<f64>,
    },
}

#[derive(Args)]
struct RunArgs {
    /// Scene TOML file (every flag below has the same key; flags override it).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Dimension: 2 (monolayer) or 3.
    #[arg(long)]
    dim: Option<usize>,
    /// Number of particles.
    #[arg(long)]
    particles: Option<usize>,
    /// Area (2D) or volume (3D) fraction.
    #[arg(long)]
    phi: Option<f64>,
    /// Imposed shear stress σ̃ (stress control).
    #[arg(long, conflicts_with = "rate")]
    stress: Option<f64>,
    /// Imposed shear rate (rate control).
    #[arg(long)]
    rate: Option<f64>,
    /// End strain.
    #[arg(long)]
    strain: Option<f64>,
    /// Strain between frames.
    #[arg(long = "frame-every")]
    frame_every: Option<f64>,
    /// Seed of the initial configuration.
    #[arg(long)]
    seed: Option<u64>,
    /// Hydrodynamics: drag (one-body drag), normal (+ squeeze lubrication) or full
    /// (+ shear and rotation lubrication).
    #[arg(long, value_enum)]
    fidelity: Option<Fidelity>,
    /// Lubrication range in reduced gap ξ = 2h/(a_i+a_j) (normal/full; default 0.5).
    #[arg(long = "xi-max")]
    xi_max: Option<f64>,
    /// Linear solver of normal/full: auto (default: cholesky in 2D, sparsified in
    /// 3D up to 3000 particles, pcg above),
    /// cholesky, sparsified (CG preconditioned by the factor of the strong couplings),
    /// lagged (a factor reused as CG preconditioner over several steps) or pcg
    /// (block-Jacobi CG).
    #[arg(long, value_parser = ["auto", "cholesky", "sparsified", "lagged", "pcg"])]
    solver: Option<String>,
    /// Relative residual at which the conjugate-gradient solves stop (sparsified, lagged,
    /// pcg; default 1e-6).
    #[arg(long = "cg-tolerance")]
    cg_tolerance: Option<f64>,
    /// Frame format: columnar (Parquet chunks) or lfdem (Parquet plus LF_DEM text).
    #[arg(long, value_parser = ["columnar", "lfdem"])]
    format: Option<String>,
    /// Friction coefficient μ.
    #[arg(long)]
    mu: Option<f64>,
    /// Coulomb bound: fn-minus-f0 (|f_t| ≤ μ(f_n − F0), default) or fn (|f_t| ≤ μ f_n).
    #[arg(long = "friction-bound", value_parser = ["fn-minus-f0", "fn"])]
    friction_bound: Option<String>,
    /// Normal stiffness k_n (default 1000 σ̃/(6π)), or `auto`: the default times 1.5 (2D) or
    /// 2.2 (3D), which holds the 5 % / 1 % overlap targets (docs/validate-extremes).
    #[arg(long, value_parser = parse_kn)]
    kn: Option<Kn>,
    /// Lubrication regularisation δ, in reduced gap (default 1e-3): the squeeze resistance
    /// goes as 1/(ξ + δ), and δ sets the contact dashpots.
    #[arg(long)]
    delta: Option<f64>,
    /// Largest non-affine displacement per step. Default, with the midpoint integrator under
    /// stress control: the longest step measured as accurate as the reference simulator's
    /// scheme at that stress (1.2e-2 up to σ̃ = 1, down to 3e-3 in the thickened states);
    /// otherwise 3e-3. run.toml records it.
    #[arg(long = "disp-max", conflicts_with = "tolerance")]
    disp_max: Option<f64>,
    /// Accuracy wanted instead of a step bound: the largest relative error of the
    /// time-averaged η_r, e.g. 0.003. Sets the integrator and disp_max: the cheaper of
    /// midpoint at 3e-3 (where its measured error meets it) and Euler by its measured error
    /// model (implicit springs, stress control).
    #[arg(long, allow_negative_numbers = true)]
    tolerance: Option<f64>,
    /// Contact springs by explicit Euler, as the reference simulator (default: implicit, by
    /// linearised backward Euler, with no spring stability bound on the step).
    #[arg(long = "explicit-springs")]
    explicit_springs: bool,
    /// Time integrator: midpoint (default) or heun, second order with two velocity solves per
    /// step, or euler (first order). With --tolerance it is chosen unless named here.
    #[arg(long, value_enum)]
    integrator: Option<Integrator>,
    /// Frames per chunk file (a checkpoint at each chunk).
    #[arg(long = "frames-per-chunk")]
    frames_per_chunk: Option<usize>,
    /// Strain left out of the summary's averages (default 1): the frames at or past it are
    /// averaged, so one beyond the end strain leaves nothing and is refused.
    #[arg(long)]
    transient: Option<f64>,
    /// Jamming test: blocks of this many steps (default 1000; 0 turns the test off).
    #[arg(long = "jam-steps")]
    jam_steps: Option<u64>,
    /// Jamming test: a block whose viscosity σ̃ Δt / Δγ exceeds this means jammed
    /// (default 1e6).
    #[arg(long = "jam-viscosity")]
    jam_viscosity: Option<f64>,
    /// End the run cleanly after this many steps (checkpoint, exit status 4, resumable).
    #[arg(long = "max-steps")]
    max_steps: Option<u64>,
    /// End the run cleanly after this many seconds of stepping (as --max-steps).
    #[arg(long = "max-wall")]
    max_wall: Option<f64>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// `--kn`: a stiffness or the `auto` rule.
#[derive(Clone, Copy, Debug)]
enum Kn {
    Value(f64),
    Auto,
}

fn parse_kn(text: &str) -> Result<Kn, String> {
    if text == "auto" {
        return Ok(Kn::Auto);
    }
    text.parse::<f64>()
        .map(Kn::Value)
        .map_err(|_| format!("`{text}` is neither a number nor `auto`"))
}

fn build_config(a: &RunArgs) -> Result<Config> {
    let mut c = match &a.config {
        Some(p) => Config::from_toml_file(p)?,
        None => Config::default(),
    };
    if let Some(v) = a.dim {
        c.dim = v;
    }
    if let Some(v) = a.particles {
        c.particles = v;
    }
    if let Some(v) = a.phi {
        c.phi = v;
    }
    if let Some(v) = a.stress {
        c.stress = Some(v);
        c.rate = None;
    }
    if let Some(v) = a.rate {
        c.rate = Some(v);
        c.stress = None;
    }
    if let Some(v) = a.strain {
        c.strain = v;
    }
    if let Some(v) = a.frame_every {
        c.frame_every = v;
    }
    if let Some(v) = a.seed {
        c.seed = v;
    }
    if let Some(v) = a.fidelity {
        c.fidelity = v;
    }
    if let Some(v) = a.xi_max {
        c.xi_max = v;
    }
    if let Some(v) = &a.solver {
        c.solver = SolverMethod::parse(v).expect("clap checked the name");
    }
    if let Some(v) = a.cg_tolerance {
        c.cg_tolerance = v;
    }
    if let Some(v) = &a.format {
        c.format = if v == "lfdem" {
            FrameFormat::Lfdem
        } else {
            FrameFormat::Columnar
        };
    }
    if let Some(v) = a.mu {
        c.mu = v;
    }
    if let Some(v) = &a.friction_bound {
        c.friction_bound = if v == "fn" {
            FrictionBound::Fn
        } else {
            FrictionBound::FnMinusF0
        };
    }
    match a.kn {
        Some(Kn::Value(v)) => {
            c.kn = Some(v);
            c.kn_rule = KnRule::Stress;
        }
        Some(Kn::Auto) => {
            c.kn = None;
            c.kn_rule = KnRule::Auto;
        }
        None => {}
    }
    if let Some(v) = a.delta {
        c.delta = v;
    }
    if let Some(v) = a.disp_max {
        c.disp_max = Some(v);
        c.tolerance = None;
    }
    if let Some(v) = a.tolerance {
        c.tolerance = Some(v);
    }
    if a.explicit_springs {
        c.implicit_springs = false;
    }
    if let Some(v) = a.integrator {
        c.integrator = v;
    }
    if let Some(v) = a.frames_per_chunk {
        c.frames_per_chunk = v;
    }
    if let Some(v) = a.transient {
        c.transient = v;
    }
    if let Some(v) = a.jam_steps {
        c.jam_steps = v;
    }
    if let Some(v) = a.jam_viscosity {
        c.jam_viscosity = v;
    }
    if let Some(v) = a.max_steps {
        c.max_steps = Some(v);
    }
    if let Some(v) = a.max_wall {
        c.max_wall = Some(v);
    }
    // Last, so that the step follows the dimension however the two were given.
    if let Some(t) = c.tolerance {
        let named = match (a.integrator, &a.config) {
            (Some(i), _) => Some(i),
            (None, Some(scene)) => Config::integrator_named_in(scene)?,
            (None, None) => None,
        };
        c.set_tolerance(t, named)?;
    }
    c.validate()?;
    // Refused here, before any work: the summary averages the frames at or past the
    // transient only, and the last frame is the one at the end strain.
    anyhow::ensure!(
        c.transient <= c.strain,
        "config key `transient`: {} is beyond the end strain {}, so no frame would be \
         averaged; give one up to the end strain (--transient, or `transient` in the scene file)",
        c.transient,
        c.strain
    );
    Ok(c)
}

/// Prints the summary of a run with configuration `c` and returns the exit status its outcome
/// calls for; a finished run with no frame past its transient is an error (nothing was
/// averaged).
fn report(s: &RunSummary, c: &Config) -> Result<ExitCode> {
    let transient = c.transient;
    say!(
        "{} {}D N={}: {} frames, {} steps ({} at disp_max {:e}), strain {:.4}, {:.1} s",
        s.outcome.as_str(),
        s.dim,
        s.particles,
        s.frames,
        s.steps,
        // Said because the default step follows the stress.
        c.integrator,
        c.disp_max_value(),
        s.strain,
        s.wall_seconds
    );
    if s.rejected_steps > 0 {
        say!(
            "  {} two-stage steps rejected and retried shorter (the velocities grew more than \
             {}-fold within a step)",
            s.rejected_steps,
            suspension::sim::REJECT_GROWTH
        );
    }
    if s.outcome == RunOutcome::Jammed {
        say!(
            "  eta_r = inf (jammed: the flow stopped at strain {:.4})",
            s.strain
        );
    } else if s.averaged_frames == 0 {
        say!("  no frames after the transient (strain {transient}): nothing averaged");
    } else {
        say!(
            "  eta_r = {:.4}  <shear rate> = {:.4e}  contacts/particle = {:.3}  frictional = {:.1}%",
            s.viscosity,
            s.mean_shear_rate,
            s.contacts_per_particle,
            100.0 * s.frictional_fraction
        );
    }
    let mean_overlap = if s.averaged_frames > 0 {
        format!("mean {:.2e} a, ", s.mean_overlap)
    } else {
        String::new()
    };
    say!(
        "  overlap: {mean_overlap}max {:.2e} a  (kn = {:.4}, Coulomb bound: {})",
        s.max_overlap,
        s.kn,
        if s.friction_bound == "fn" {
            "|f_t| <= mu f_n"
        } else {
            "|f_t| <= mu (f_n - F0)"
        }
    );
    say!("  outputs in {}", s.dir.display());
    match s.outcome {
        RunOutcome::Finished => {
            anyhow::ensure!(
                s.averaged_frames > 0,
                "{}: no frames after the transient (strain {transient}, the run ends at {}): \
                 nothing was averaged",
                s.dir.display(),
                s.strain
            );
            Ok(ExitCode::SUCCESS)
        }
        RunOutcome::Jammed => Ok(ExitCode::from(EXIT_JAMMED)),
        RunOutcome::Stopped => {
            say!(
                "  stopped by a guard; `suspension resume {}` continues",
                s.dir.display()
            );
            Ok(ExitCode::from(EXIT_STOPPED))
        }
    }
}

fn resume_dir(dir: &Path, opts: &suspension::RunOptions) -> Result<(RunSummary, Config)> {
    let summary = suspension::resume_with(dir, opts)
        .with_context(|| format!("resuming {}", dir.display()))?;
    let config = suspension::folder::RunFolder::new(dir).config()?;
    Ok((summary, config))
}

#[allow(clippy::too_many_arguments)]
fn validate(
    quick: bool,
    extremes: Option<Option<&str>>,
    strain: Option<f64>,
    fidelity: Option<Fidelity>,
    jobs: usize,
    report_only: bool,
    record: Option<&Path>,
    out: &Path,
) -> Result<()> {
    use suspension::validate::{read_record, report_finished, validate, Plan};
    let mut plan = match extremes {
        Some(only) => {
            let all = Plan::extremes();
            match only {
                Some(list) => all
                    .select(list)
                    .map_err(|e| anyhow::anyhow!("--only: {e}"))?,
                None => all,
            }
        }
        None if quick => Plan::quick(),
        None => Plan::full(),
    };
    if let Some(s) = strain {
        anyhow::ensure!(
            s.is_finite() && s > 0.0,
            "--strain must be a positive number, got {s}"
        );
        plan.strain = s;
        plan.transient = plan.transient.min(s / 3.0);
    }
    if let Some(f) = fidelity {
        plan.fidelity = f;
    }
    let command: Vec<String> = std::env::args()
        .enumerate()
        .map(|(k, a)| if k == 0 { "suspension".to_string() } else { a })
        .collect();
    let record = match record {
        Some(path) => {
            let r = read_record(&plan, path)
                .with_context(|| format!("taking the finished points of {}", path.display()))?;
            say!(
                "{} finished points taken from {} (not run again)",
                r.len(),
                path.display()
            );
            r
        }
        None => Vec::new(),
    };
    let total = plan.points.len();
    let mut done = record.len();
    let command = command.join(" ");
    let (_, checks) = if report_only {
        let (results, checks) = report_finished(&plan, out, &command, &record)
            .with_context(|| format!("reporting from {}", out.display()))?;
        say!("{} of {total} points finished", results.len());
        (results, checks)
    } else {
        validate(&plan, out, &command, jobs, &record, true, &mut |r| {
            done += 1;
            let eta = if let Some(refusal) = &r.measured.refusal {
                format!("{} ({})", r.measured.outcome(), refusal.message)
            } else if r.measured.jammed {
                format!("inf (jammed at strain {:.4})", r.measured.strain)
            } else {
                format!("{:.3}", r.measured.viscosity)
            };
            say!(
                "[{done}/{total}] {}D N={} phi={} stress={}: eta_r = {eta}, frictional {:.1}%, \
             {:.0} s",
                r.point.dim,
                r.point.particles,
                r.point.phi,
                r.point.stress,
                100.0 * r.measured.frictional_fraction,
                r.measured.wall_seconds
            );
        })
        .with_context(|| format!("validating into {}", out.display()))?
    };
    for c in &checks {
        say!(
            "  {}: {} (target {}){}",
            c.name,
            c.measured,
            c.target,
            match c.pass {
                Some(true) => " PASS",
                Some(false) => " FAIL",
                None => "",
            }
        );
    }
    let report = if plan.extremes {
        "extremes.md"
    } else {
        "validate.md"
    };
    say!("  report in {}", out.join(report).display());
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let verbose = cli.verbose;
    match run_cli(cli) {
        Ok(code) => code,
        Err(e) => {
            // One line, the causes joined by ": " (never a backtrace); a line each with
            // --verbose.
            if verbose {
                eprintln!("Error: {e}");
                for cause in e.chain().skip(1) {
                    eprintln!("  caused by: {cause}");
                }
            } else {
                eprintln!("Error: {}", suspension::error::one_line(e.as_ref()));
            }
            ExitCode::FAILURE
        }
    }
}

fn run_cli(cli: Cli) -> Result<ExitCode> {
    let (summary, config) = match cli.command {
        Command::Validate {
            quick,
            extremes,
            only,
            strain,
            fidelity,
            out,
            jobs,
            report_only,
            record,
        } => {
            validate(
                quick,
                extremes.then_some(only.as_deref()),
                strain,
                fidelity,
                jobs,
                report_only,
                record.as_deref(),
                &out,
            )?;
            return Ok(ExitCode::SUCCESS);
        }
        Command::Run(a) => {
            let c = build_config(&a)?;
            let s = suspension::run(&c, &a.out, !a.quiet)
                .with_context(|| format!("running into {}", a.out.display()))?;
            (s, c)
        }
        Command::Resume {
            dir,
            quiet,
            max_steps,
            max_wall,
        } => {
            anyhow::ensure!(max_steps != Some(0), "--max-steps must be at least 1");
            anyhow::ensure!(
                max_wall.is_none_or(|w| w.is_finite() && w > 0.0),
                "--max-wall must be a positive number of seconds"
            );
            let opts = suspension::RunOptions {
                progress: !quiet,
                max_steps,
                max_wall,
                ..Default::default()
            };
            resume_dir(&dir, &opts)?
        }
    };
    report(&summary, &config)
}
