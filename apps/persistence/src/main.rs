//! `persistence`: weighted-graph CSV in, persistence diagrams and summaries out (JSON).

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use graph_persistence::{
    bottleneck, persistence, persistence_with_cycles, wasserstein, Boundary, Cycles,
    EssentialPolicy, Options, Order,
};
use persistence_cli::diagram_file::{close_at, read_diagram};
use persistence_cli::input::{self, Parallel};
use persistence_cli::output::{self, AtomicFile, BettiGrid, Number, Report};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Exit status of `distance` when the distance is infinite (the JSON is still written).
const EXIT_INFINITE: i32 = 3;

/// The most `--betti-grid` points: its JSON alone would pass 4 GB beyond this.
const MAX_GRID: usize = 100_000_000;

#[derive(Parser)]
#[command(
    name = "persistence",
    version,
    about = "Persistent homology (β0, β1) of weighted networks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum OrderArg {
    Superlevel,
    Sublevel,
}

#[derive(Clone, Copy, ValueEnum)]
enum BoundaryArg {
    Open,
    Periodic,
}

#[derive(Clone, Copy, ValueEnum)]
enum MetricArg {
    Bottleneck,
    Wasserstein,
}

#[derive(Clone, Copy, ValueEnum)]
enum EssentialArg {
    Floor,
    Match,
}

#[derive(Subcommand)]
enum Command {
    /// Persistence diagrams of a weighted graph given as CSV (`source,target,weight`, optional
    /// `shift_x,shift_y[,shift_z]`); `-` reads standard input.
    #[command(
        after_help = "Example: persistence diagram forces.csv --boundary periodic --triangles -o diagrams.json"
    )]
    Diagram {
        /// The CSV edge list, or `-` for standard input.
        graph: PathBuf,
        /// Filtration direction.
        #[arg(long, value_enum, default_value = "superlevel")]
        order: OrderArg,
        /// Superlevel: edges below this weight are left out (default 0; `-inf` keeps all).
        #[arg(long, conflicts_with = "ceiling", allow_hyphen_values = true)]
        floor: Option<f64>,
        /// Sublevel: edges above this weight are left out (default: none).
        #[arg(long, allow_hyphen_values = true)]
        ceiling: Option<f64>,
        /// Declares the vertex set as the ids 0..N (ids must be below N; "vertices" reports
        /// N). Default: the ids that occur.
        #[arg(long, value_name = "N", allow_hyphen_values = true)]
        vertices: Option<String>,
        /// Keep points whose death equals their birth.
        #[arg(long)]
        keep_zero: bool,
        /// Also write β curves sampled at K evenly spaced thresholds (K ≤ 10^8).
        #[arg(long, value_name = "K", allow_hyphen_values = true)]
        betti_grid: Option<String>,
        /// `open` drops edges that cross the periodic boundary; `periodic` keeps them (the
        /// quotient on the torus). Default: periodic when the CSV has shift columns.
        #[arg(long, value_enum)]
        boundary: Option<BoundaryArg>,
        /// Fill every 3-cycle with a triangle, so that loops can die.
        #[arg(long)]
        triangles: bool,
        /// Attach a representative cycle (edge indices, 0-based data rows) to each loop.
        #[arg(long)]
        cycles: bool,
        /// With --cycles: refuse, before writing anything, when the cycles would list more
        /// than this many edges in all (about 13 bytes of JSON each; loops on large random
        /// networks average hundreds of edges, so the cycles can outgrow the disk).
        #[arg(long, value_name = "N", default_value_t = 100_000_000)]
        max_cycle_entries: u64,
        /// Parallel edges (same endpoints and shift): `keep` every copy (each closes a
        /// loop), keep the `first` to enter the filtration, or refuse them (`error`).
        #[arg(long, value_enum, default_value = "keep")]
        parallel: Parallel,
        /// Indent the JSON (default: compact).
        #[arg(long)]
        pretty: bool,
        /// Write the JSON here instead of standard output (complete or not at all).
        #[arg(long, short)]
        output: Option<PathBuf>,
    },
    /// Distance between two diagrams written by `persistence diagram`. Exit status 3: the
    /// distance is infinite (written as "infinity").
    #[command(
        after_help = "Example: persistence distance a.json b.json --metric wasserstein --p 2"
    )]
    Distance {
        /// First diagram file (JSON).
        a: PathBuf,
        /// Second diagram file (JSON).
        b: PathBuf,
        /// Bottleneck or p-Wasserstein (ground metric L∞).
        #[arg(long, value_enum, default_value = "bottleneck")]
        metric: MetricArg,
        /// Exponent of the Wasserstein distance (≥ 1; default 1).
        #[arg(long, allow_hyphen_values = true)]
        p: Option<f64>,
        /// Homological dimension to compare.
        #[arg(long, default_value_t = 0)]
        dimension: usize,
        /// `floor`: essential points are closed at each diagram's filtration end; `match`:
        /// matched among themselves by birth (different counts give an infinite distance).
        #[arg(long, value_enum, default_value = "floor")]
        essential: EssentialArg,
        /// Indent the JSON (default: compact).
        #[arg(long)]
        pretty: bool,
    },
}

fn main() {
    match run(Cli::parse()) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("persistence: {e:#}");
            std::process::exit(1);
        }
    }
}

fn run(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Diagram {
            graph,
            order,
            floor,
            ceiling,
            vertices,
            keep_zero,
            betti_grid,
            boundary,
            triangles,
            cycles,
            max_cycle_entries,
            parallel,
            pretty,
            output,
        } => {
            let order = match order {
                OrderArg::Superlevel => Order::Superlevel,
                OrderArg::Sublevel => Order::Sublevel,
            };
            // Every request is checked before the input is read or anything allocated.
            let vertices = vertices
                .map(|s| {
                    s.parse::<u64>()
                        .ok()
                        .filter(|&n| n <= graph_persistence::csv::MAX_ID + 1)
                        .with_context(|| {
                            format!("--vertices {s}: expected a count from 0 to 2^63 (ids are below 2^63)")
                        })
                })
                .transpose()?;
            let betti_grid = betti_grid
                .map(|s| {
                    s.parse::<usize>()
                        .ok()
                        .filter(|&k| k <= MAX_GRID)
                        .with_context(|| {
                            format!("--betti-grid {s}: expected a number of thresholds from 0 to {MAX_GRID}")
                        })
                })
                .transpose()?;
            if order == Order::Superlevel && ceiling.is_some() {
                bail!(
                    "--ceiling applies to --order sublevel; superlevel filtrations stop at --floor"
                );
            }
            if order == Order::Sublevel && floor.is_some() {
                bail!(
                    "--floor applies to --order superlevel; sublevel filtrations stop at --ceiling"
                );
            }
            let name = graph.display().to_string();
            let input = if graph.as_os_str() == "-" {
                let stdin = std::io::stdin().lock();
                input::read(stdin, "<stdin>", vertices, parallel, order)?
            } else {
                let file =
                    std::fs::File::open(&graph).with_context(|| format!("cannot open {name}"))?;
                input::read(file, &name, vertices, parallel, order)?
            };
            let g = &input.graph;
            let boundary = match boundary {
                Some(BoundaryArg::Open) => Boundary::Open,
                Some(BoundaryArg::Periodic) => Boundary::Periodic,
                None if g.shift_dim() > 0 => Boundary::Periodic,
                None => Boundary::Open,
            };
            if boundary == Boundary::Periodic && g.shift_dim() == 0 {
                bail!("{name}: --boundary periodic needs shift columns (shift_x,shift_y[,shift_z]) in the CSV");
            }
            let options = Options {
                order,
                floor: floor.unwrap_or(0.0),
                ceiling: ceiling.unwrap_or(f64::INFINITY),
                boundary,
                triangles,
                cycles: false,
                keep_zero,
            };
            if let Some(r) = input.first_parallel {
                let what = match parallel {
                    Parallel::Keep => "each copy closes a loop (--parallel first keeps one)",
                    _ => "all but the first to enter the filtration left out",
                };
                eprintln!(
                    "persistence: {name}: {} parallel edge(s) (counted in \"parallel_edges\"), the first on line {}: {}-{} as on line {}; {what}",
                    input.parallel_edges, r.line, r.ids.0, r.ids.1, r.earlier_line,
                );
            }
            // Cycles are walked while they are written, never all held.
            let (p, reps) = if cycles {
                let (p, c) = persistence_with_cycles(g, &options).with_context(|| name.clone())?;
                check_cycle_entries(&c, max_cycle_entries).with_context(|| name.clone())?;
                (p, Some(c))
            } else {
                (
                    persistence(g, &options).with_context(|| name.clone())?,
                    None,
                )
            };
            if p.excluded_edges > 0 {
                let (side, limit) = match order {
                    Order::Superlevel => ("below the floor", options.floor),
                    Order::Sublevel => ("above the ceiling", options.ceiling),
                };
                eprintln!(
                    "persistence: {name}: {} edge(s) {side} {limit} left out of the complex (counted in \"excluded_edges\")",
                    p.excluded_edges
                );
            }
            let total_persistence: Vec<f64> = (0..p.diagrams.len())
                .map(|d| p.total_persistence(d))
                .collect();
            for (d, tau) in total_persistence.iter().enumerate() {
                if !tau.is_finite() {
                    eprintln!(
                        "persistence: {name}: the total persistence of dimension {d} exceeds the largest f64; written as \"infinity\""
                    );
                }
            }
            let grid = betti_grid.map(|k| {
                let included = g.edges().iter().filter(|e| match order {
                    Order::Superlevel => e.weight >= options.floor,
                    Order::Sublevel => e.weight <= options.ceiling,
                });
                let start = match order {
                    Order::Superlevel => included.map(|e| e.weight).fold(p.end, f64::max),
                    Order::Sublevel => included.map(|e| e.weight).fold(p.end, f64::min),
                };
                BettiGrid {
                    start,
                    k,
                    curves: (0..p.diagrams.len()).map(|d| p.betti_curve(d)).collect(),
                }
            });
            let report = Report {
                p: &p,
                options: &options,
                vertices: vertices.unwrap_or(g.vertex_count() as u64),
                parallel_edges: input.parallel_edges,
                parallel,
                cycles: reps.as_ref(),
                rows: input.rows.as_deref(),
                grid,
                total_persistence: &total_persistence,
            };
            write_to(output.as_deref(), |out| {
                output::write_json(out, &report, pretty)
            })?;
            Ok(0)
        }
        Command::Distance {
            a,
            b,
            metric,
            p,
            dimension,
            essential,
            pretty,
        } => {
            if matches!(metric, MetricArg::Bottleneck) && p.is_some() {
                bail!("--p is the Wasserstein exponent; the bottleneck distance has none (use --metric wasserstein)");
            }
            let fa = read_diagram(&a, dimension)?;
            let fb = read_diagram(&b, dimension)?;
            let (na, nb) = (a.display(), b.display());
            if fa.order != fb.order {
                bail!(
                    "{na} is a {:?} diagram and {nb} a {:?} one: a distance compares diagrams of one filtration order",
                    fa.order,
                    fb.order
                );
            }
            if fa.boundary != fb.boundary {
                bail!(
                    "{na} has the {:?} boundary and {nb} the {:?} one: compare diagrams of one convention",
                    fa.boundary,
                    fb.boundary
                );
            }
            let policy = match essential {
                EssentialArg::Floor => EssentialPolicy::Floor,
                EssentialArg::Match => EssentialPolicy::Match,
            };
            // Under `floor` each diagram closes its essential points at its own end.
            let (da, db) = match policy {
                EssentialPolicy::Floor => {
                    (close_at(fa.diagram, fa.end), close_at(fb.diagram, fb.end))
                }
                EssentialPolicy::Match => (fa.diagram, fb.diagram),
            };
            let p = p.unwrap_or(1.0);
            let d = match metric {
                MetricArg::Bottleneck => bottleneck(&da, &db, fa.end, policy)?,
                MetricArg::Wasserstein => wasserstein(&da, &db, p, fa.end, policy)?,
            };
            let metric_name = match metric {
                MetricArg::Bottleneck => "bottleneck",
                MetricArg::Wasserstein => "wasserstein",
            };
            let mut out = serde_json::json!({
                "distance": Number(d),
                "metric": metric_name,
                "dimension": dimension,
                "essential": policy.to_string(),
                "points": [da.pairs.len(), db.pairs.len()],
            });
            if metric_name == "wasserstein" {
                out["p"] = serde_json::json!(p);
            }
            let (ea, eb) = (da.essential_count(), db.essential_count());
            if d.is_infinite() {
                if policy == EssentialPolicy::Match && ea != eb {
                    eprintln!(
                        "persistence: the diagrams have {ea} and {eb} essential points in dimension {dimension}; under --essential match that is an infinite distance (exit status 3)"
                    );
                } else {
                    eprintln!("persistence: the distance exceeds the largest f64 (exit status 3)");
                }
            }
            write_to(None, |w| output::write_json(w, &out, pretty))?;
            Ok(if d.is_infinite() { EXIT_INFINITE } else { 0 })
        }
    }
}

/// Runs `write` on standard output, or on `path` atomically, through one buffer.
fn write_to(
    path: Option<&Path>,
    write: impl FnOnce(&mut BufWriter<&mut dyn Write>) -> Result<()>,
) -> Result<()> {
    let write_into = |out: &mut dyn Write| -> Result<()> {
        let mut buffered = BufWriter::with_capacity(1 << 20, out);
        write(&mut buffered)?;
        buffered.flush()?;
        Ok(())
    };
    match path {
        None => write_into(&mut std::io::stdout().lock()).context("writing standard output"),
        Some(path) => {
            let mut file = AtomicFile::create(path)?;
            write_into(file.file()).with_context(|| format!("cannot write {}", path.display()))?;
            file.commit()
        }
    }
}

/// Refuses cycles that would list more than `max` edges in all, counting (and walking) only
/// until the limit is passed, so that a refusal costs at most `max` steps and writes nothing.
fn check_cycle_entries(cycles: &Cycles<'_>, max: u64) -> Result<()> {
    let mut total = 0u64;
    for j in 0..cycles.len() {
        total += cycles.cycle_walk(j).len() as u64;
        total += cycles.death_cycle(j).map_or(0, |d| d.len() as u64);
        if total > max {
            bail!(
                "the representative cycles list more than {max} edges in all (--max-cycle-entries; \
                 {} of {} loops walked): raise the limit or leave out --cycles",
                j + 1,
                cycles.len()
            );
        }
    }
    Ok(())
}
