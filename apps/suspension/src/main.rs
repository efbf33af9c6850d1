//! `suspension`: run or resume a simulation of a sheared frictional suspension.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use suspension::sparse_hydro::SolverMethod;
use suspension::{Config, Fidelity, FrameFormat, FrictionBound, RunSummary};

#[derive(Parser)]
#[command(
    name = "suspension",
    version,
    about = "2D/3D dense frictional suspensions under \
    stress- or rate-controlled Lees-Edwards shear (model: PHYSICS.md)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Start a run into a new directory.
    Run(Box<RunArgs>),
    /// Flow curves against the literature: runs (or resumes) a grid of state points, then
    /// writes validate.csv, validate.md (table, φ_J fits, checks) and flow_curve.png.
    Validate {
        /// The quick subset (2D N = 500, φ_A 0.76 and 0.78, σ̃ 0.1, 1 and 10, 1.5 strain
        /// units; ~10–15 min on 2 cores), report only. Without it: the full, resumable grid
        /// with PASS/FAIL (many hours).
        #[arg(long)]
        quick: bool,
        /// Strain per state point (overrides the variant's).
        #[arg(long)]
        strain: Option<f64>,
        /// Fidelity of the runs (default full).
        #[arg(long, value_parser = ["drag", "normal", "full"])]
        fidelity: Option<String>,
        /// Output folder (state points under OUT/runs are kept and resumed).
        #[arg(long)]
        out: PathBuf,
        /// State points run at the same time (one core each is best: set
        /// RAYON_NUM_THREADS=1 when JOBS equals the cores).
        #[arg(long, default_value_t = 1)]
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
    /// Continue a killed run from its last checkpoint.
    Resume {
        /// The run directory.
        dir: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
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
    #[arg(long, value_parser = ["drag", "normal", "full"])]
    fidelity: Option<String>,
    /// Lubrication range in reduced gap ξ = 2h/(a_i+a_j) (normal/full; default 0.5).
    #[arg(long = "xi-max")]
    xi_max: Option<f64>,
    /// Linear solver of normal/full: auto (default: pcg for 3D N > 1000, else cholesky),
    /// cholesky, lagged (a factor reused as CG preconditioner over several steps) or pcg
    /// (block-Jacobi CG).
    #[arg(long, value_parser = ["auto", "cholesky", "lagged", "pcg"])]
    solver: Option<String>,
    /// Frame format: columnar (Parquet chunks) or lfdem (Parquet plus LF_DEM text).
    #[arg(long, value_parser = ["columnar", "lfdem"])]
    format: Option<String>,
    /// Friction coefficient μ.
    #[arg(long)]
    mu: Option<f64>,
    /// Coulomb bound: fn-minus-f0 (|f_t| ≤ μ(f_n − F0), default) or fn (|f_t| ≤ μ f_n).
    #[arg(long = "friction-bound", value_parser = ["fn-minus-f0", "fn"])]
    friction_bound: Option<String>,
    /// Normal stiffness k_n (default 1000 σ̃/(6π)).
    #[arg(long)]
    kn: Option<f64>,
    /// Largest non-affine displacement per step.
    #[arg(long = "disp-max")]
    disp_max: Option<f64>,
    /// Contact springs by explicit Euler, as the reference simulator (default: implicit, by
    /// linearised backward Euler, with no spring stability bound on the step).
    #[arg(long = "explicit-springs")]
    explicit_springs: bool,
    /// Frames per chunk file (a checkpoint at each chunk).
    #[arg(long = "frames-per-chunk")]
    frames_per_chunk: Option<usize>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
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
    if let Some(v) = &a.fidelity {
        c.fidelity = match v.as_str() {
            "normal" => Fidelity::Normal,
            "full" => Fidelity::Full,
            _ => Fidelity::Drag,
        };
    }
    if let Some(v) = a.xi_max {
        c.xi_max = v;
    }
    if let Some(v) = &a.solver {
        c.solver = SolverMethod::parse(v).expect("clap checked the name");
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
    if let Some(v) = a.kn {
        c.kn = Some(v);
    }
    if let Some(v) = a.disp_max {
        c.disp_max = v;
    }
    if a.explicit_springs {
        c.implicit_springs = false;
    }
    if let Some(v) = a.frames_per_chunk {
        c.frames_per_chunk = v;
    }
    c.validate()?;
    Ok(c)
}

fn report(s: &RunSummary) {
    println!(
        "{} {}D N={}: {} frames, {} steps, strain {:.4}, {:.1} s",
        if s.finished { "finished" } else { "stopped" },
        s.dim,
        s.particles,
        s.frames,
        s.steps,
        s.strain,
        s.wall_seconds
    );
    println!(
        "  eta_r = {:.4}  <shear rate> = {:.4e}  contacts/particle = {:.3}  frictional = {:.1}%",
        s.viscosity,
        s.mean_shear_rate,
        s.contacts_per_particle,
        100.0 * s.frictional_fraction
    );
    println!(
        "  overlap: mean {:.2e} a, max {:.2e} a  (kn = {:.4}, Coulomb bound: {})",
        s.mean_overlap,
        s.max_overlap,
        s.kn,
        if s.friction_bound == "fn" {
            "|f_t| <= mu f_n"
        } else {
            "|f_t| <= mu (f_n - F0)"
        }
    );
    println!("  outputs in {}", s.dir.display());
}

fn resume_dir(dir: &Path, quiet: bool) -> Result<RunSummary> {
    suspension::resume(dir, !quiet).with_context(|| format!("resuming {}", dir.display()))
}

fn validate(
    quick: bool,
    strain: Option<f64>,
    fidelity: Option<String>,
    jobs: usize,
    report_only: bool,
    record: Option<&Path>,
    out: &Path,
) -> Result<()> {
    use suspension::validate::{read_record, report_finished, validate, Plan};
    anyhow::ensure!(jobs >= 1, "--jobs must be at least 1");
    let mut plan = if quick { Plan::quick() } else { Plan::full() };
    if let Some(s) = strain {
        anyhow::ensure!(
            s.is_finite() && s > 0.0,
            "--strain must be a positive number, got {s}"
        );
        plan.strain = s;
        plan.transient = plan.transient.min(s / 3.0);
    }
    if let Some(f) = fidelity {
        plan.fidelity = match f.as_str() {
            "drag" => Fidelity::Drag,
            "normal" => Fidelity::Normal,
            _ => Fidelity::Full,
        };
    }
    let command: Vec<String> = std::env::args()
        .enumerate()
        .map(|(k, a)| if k == 0 { "suspension".to_string() } else { a })
        .collect();
    let record = match record {
        Some(path) => {
            let r = read_record(&plan, path)
                .with_context(|| format!("taking the finished points of {}", path.display()))?;
            println!(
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
        println!("{} of {total} points finished", results.len());
        (results, checks)
    } else {
        validate(&plan, out, &command, jobs, &record, true, &mut |r| {
            done += 1;
            println!(
                "[{done}/{total}] {}D N={} phi={} stress={}: eta_r = {:.3}, frictional {:.1}%, \
             {:.0} s",
                r.point.dim,
                r.point.particles,
                r.point.phi,
                r.point.stress,
                r.measured.viscosity,
                100.0 * r.measured.frictional_fraction,
                r.measured.wall_seconds
            );
        })
        .with_context(|| format!("validating into {}", out.display()))?
    };
    for c in &checks {
        println!(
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
    println!("  report in {}", out.join("validate.md").display());
    Ok(())
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let summary = match cli.command {
        Command::Validate {
            quick,
            strain,
            fidelity,
            out,
            jobs,
            report_only,
            record,
        } => {
            return validate(
                quick,
                strain,
                fidelity,
                jobs,
                report_only,
                record.as_deref(),
                &out,
            )
        }
        Command::Run(a) => {
            let c = build_config(&a)?;
            suspension::run(&c, &a.out, !a.quiet)
                .with_context(|| format!("running into {}", a.out.display()))?
        }
        Command::Resume { dir, quiet } => resume_dir(&dir, quiet)?,
    };
    report(&summary);
    Ok(())
}
