//! `suspension validate --extremes`: the simulator at the edges of what it accepts.
//!
//! One row per scene, each at `full` fidelity in 2D and in 3D, run by the `validate`
//! machinery ([`crate::validate::validate`]: a run folder per row under `OUT/runs/`, finished
//! rows kept and only re-summarised, interrupted ones resumed, a record of an earlier session
//! taken as finished rows). What differs from a flow-curve grid: a row the simulator refuses
//! (or that fails while running) is a row with its one-line message instead of an error that
//! stops the table, every row measures the force and torque balance of its last frame, and the
//! reports are
//! ```text
//! OUT/extremes.csv   one row per scene and dimension
//! OUT/extremes.md    the table, what each row tests, the command that produced it
//! ```

use crate::config::TOLERANCE_RANGE;
use crate::error::SimError;
use crate::output::write_atomic;
use crate::validate::{Measured, Origin, Plan, Point, PointResult, RecordRow, Refusal, Scene};
use std::fmt::Write as _;
use std::path::Path;

/// Particles of the rows that do not test the particle count.
pub const BASE_PARTICLES: usize = 256;
/// The fractions of the rows that do not test φ (2D area, 3D volume): the flow-curve grid's
/// densest flowing ones.
pub const BASE_PHI: [f64; 2] = [0.78, 0.56];
/// The fractions of the jamming row: beyond the frictional jamming fraction φ_J^μ (0.795 in
/// 2D, 0.58 in 3D), below the frictionless one (0.855, 0.65).
pub const JAMMED_PHI: [f64; 2] = [0.82, 0.60];
/// Imposed stress of the rows that do not test the stress (frictional: most contacts slide
/// or stick at their Coulomb bound).
pub const BASE_STRESS: f64 = 10.0;

/// One scene: the row's name, what it tests, and its settings per dimension.
struct Row {
    name: &'static str,
    tests: &'static str,
    particles: usize,
    stress: f64,
    strain: f64,
    jammed_phi: bool,
    delta: Option<f64>,
    tolerance: Option<f64>,
    kn_auto: bool,
}

const fn row(name: &'static str, tests: &'static str, stress: f64, strain: f64) -> Row {
    Row {
        name,
        tests,
        particles: BASE_PARTICLES,
        stress,
        strain,
        jammed_phi: false,
        delta: None,
        tolerance: None,
        kn_auto: false,
    }
}

/// The scenes, in table order.
fn rows() -> Vec<Row> {
    vec![
        row(
            "reference",
            "the base scene every other row changes one thing of: defaults, σ̃ = 10",
            BASE_STRESS,
            0.5,
        ),
        row(
            "stress-0.01",
            "σ̃ = 0.01: almost no friction, lubrication-dominated, soft springs (k_n ∝ σ̃)",
            0.01,
            0.5,
        ),
        row(
            "stress-0.1",
            "σ̃ = 0.1: the flow-curve grid's lowest stress",
            0.1,
            0.5,
        ),
        row(
            "stress-100",
            "σ̃ = 100: twice the grid's highest stress, frictional",
            100.0,
            0.5,
        ),
        row(
            "stress-1000",
            "σ̃ = 1000: stiff springs (k_n ∝ σ̃), fast flow",
            1000.0,
            0.5,
        ),
        Row {
            jammed_phi: true,
            ..row(
                "jammed",
                "φ beyond frictional jamming at σ̃ = 100: must end as `jammed` (at most 0.5)",
                100.0,
                0.5,
            )
        },
        Row {
            delta: Some(1e-4),
            ..row(
                "delta-1e-4",
                "lubrication regularisation δ = 1e-4 (default 1e-3): 10× stiffer \
                 squeeze resistance at contact",
                BASE_STRESS,
                0.5,
            )
        },
        Row {
            tolerance: Some(TOLERANCE_RANGE.1),
            ..row(
                "tolerance-max",
                "the largest `--tolerance` accepted (2e-2): the largest step the error \
                 model allows",
                BASE_STRESS,
                0.5,
            )
        },
        Row {
            kn_auto: true,
            ..row(
                "kn-auto",
                "`kn = \"auto\"`: k_n × 1.5 (2D) / × 2.2 (3D) to hold the overlap targets",
                BASE_STRESS,
                0.5,
            )
        },
        Row {
            particles: 2,
            ..row(
                "n2",
                "N = 2: a box too small for the contact range, to be refused",
                BASE_STRESS,
                0.5,
            )
        },
        Row {
            particles: 8000,
            ..row(
                "n8000",
                "N = 8000: the largest system, over a tiny strain",
                BASE_STRESS,
                0.02,
            )
        },
    ]
}

/// The row's id: its name and dimension, `NAME-2d` or `NAME-3d` (its run folder's name).
pub fn row_id(p: &Point) -> String {
    format!("{}-{}d", p.scene.name, p.dim)
}

/// What a row tests, in words (empty for a point that is no row).
pub fn tests(name: &str) -> &'static str {
    rows()
        .into_iter()
        .find(|r| r.name == name)
        .map_or("", |r| r.tests)
}

impl Plan {
    /// The extremes table: every scene of the list in 2D and 3D, `full` fidelity, seed 1.
    /// 2D rows run at φ_A = 0.78 and 3D ones at φ = 0.56 (the jamming row beyond φ_J^μ), N =
    /// 256 and σ̃ = 10 unless the row tests them; each row runs 0.5 strain units (the
    /// jamming row at most that, N = 8000 only 0.02) and averages the second half.
    pub fn extremes() -> Plan {
        let mut points = Vec::new();
        for r in rows() {
            for dim in [2usize, 3] {
                let k = usize::from(dim == 3);
                points.push(Point {
                    dim,
                    particles: r.particles,
                    phi: if r.jammed_phi {
                        JAMMED_PHI[k]
                    } else {
                        BASE_PHI[k]
                    },
                    stress: r.stress,
                    scene: Scene {
                        name: r.name,
                        strain: Some(r.strain),
                        delta: r.delta,
                        tolerance: r.tolerance,
                        kn_auto: r.kn_auto,
                    },
                });
            }
        }
        Plan {
            quick: false,
            extremes: true,
            points,
            strain: 0.5,
            transient: 0.25,
            fidelity: crate::config::Fidelity::Full,
        }
    }

    /// The rows of this plan that `list` names, in plan order: a comma-separated list of row
    /// ids (`stress-100-3d`) or names (`stress-100`, both dimensions). An empty list, or a
    /// name that is no row, is an error that lists the names.
    pub fn select(&self, list: &str) -> Result<Plan, String> {
        let mut keep = vec![false; self.points.len()];
        let mut any = false;
        for token in list.split(',').map(str::trim).filter(|t| !t.is_empty()) {
            any = true;
            let mut found = false;
            for (k, p) in self.points.iter().enumerate() {
                if p.scene.name == token || row_id(p) == token {
                    keep[k] = true;
                    found = true;
                }
            }
            if !found {
                return Err(format!(
                    "no row `{token}` in the table; its rows are {} (add -2d or -3d for one \
                     dimension)",
                    self.names().join(", ")
                ));
            }
        }
        if !any {
            return Err(format!(
                "no row named; the rows are {}",
                self.names().join(", ")
            ));
        }
        Ok(Plan {
            points: self
                .points
                .iter()
                .zip(&keep)
                .filter(|(_, &k)| k)
                .map(|(p, _)| *p)
                .collect(),
            ..self.clone()
        })
    }

    /// The row names, in plan order, each once.
    pub fn names(&self) -> Vec<&'static str> {
        let mut names: Vec<&'static str> = Vec::new();
        for p in &self.points {
            if !names.contains(&p.scene.name) {
                names.push(p.scene.name);
            }
        }
        names
    }
}

/// Whether an error is the scene's (a refusal or a failure of the simulation: a row of the
/// table) rather than trouble with the files (which stops the table).
pub fn is_the_scenes(e: &SimError) -> bool {
    matches!(
        e,
        SimError::Config { .. }
            | SimError::Box(_)
            | SimError::Init(_)
            | SimError::Solve(_)
            | SimError::Unstable { .. }
    )
}

impl Measured {
    /// A measurement of nothing (a refused row): NaN numbers, no steps, stiffness `kn`.
    pub fn nan(kn: f64) -> Measured {
        Measured {
            viscosity: f64::NAN,
            shear_rate: f64::NAN,
            frictional_fraction: f64::NAN,
            contacts_per_particle: f64::NAN,
            mean_overlap: f64::NAN,
            max_overlap: f64::NAN,
            steps: 0,
            strain: 0.0,
            wall_seconds: 0.0,
            jammed: false,
            refusal: None,
            balance: None,
            kn,
        }
    }
}

/// The header of `extremes.csv`.
pub const CSV_HEADER: &str = "row,dim,particles,phi,stress,strain_planned,delta,tolerance,\
disp_max,kn,outcome,strain,balance_residual,mean_overlap,max_overlap,viscosity,\
frictional_fraction,contacts_per_particle,steps,steps_per_strain,wall_seconds,message";

/// A message as one CSV field, quoted (RFC 4180) when it holds a comma, a quote or a line
/// break, so that it reads back unchanged.
fn field(message: &str) -> String {
    if message.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", message.replace('"', "\"\""))
    } else {
        message.to_string()
    }
}

/// The plan's settings of a row: `(strain, delta, tolerance or NaN, disp_max)`.
fn settings(plan: &Plan, p: &Point) -> (f64, f64, f64, f64) {
    let c = plan.config(p);
    (
        c.strain,
        c.delta,
        c.tolerance.unwrap_or(f64::NAN),
        c.disp_max_value(),
    )
}

fn csv(plan: &Plan, results: &[PointResult]) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    for r in results {
        let (p, m) = (&r.point, &r.measured);
        let (strain, delta, tolerance, disp_max) = settings(plan, p);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{:e},{},{},{},{},{},{},{:.0},{:.3},{}",
            row_id(p),
            p.dim,
            p.particles,
            p.phi,
            p.stress,
            strain,
            delta,
            tolerance,
            disp_max,
            m.kn,
            m.outcome(),
            m.strain,
            m.balance.unwrap_or(f64::NAN),
            m.mean_overlap,
            m.max_overlap,
            m.viscosity,
            m.frictional_fraction,
            m.contacts_per_particle,
            m.steps,
            m.steps as f64 / m.strain.max(1e-300),
            m.wall_seconds,
            field(m.refusal.as_ref().map_or("", |r| r.message.as_str())),
        );
    }
    s
}

fn sig(v: f64, digits: usize) -> String {
    if v.is_nan() {
        "–".into()
    } else if v == f64::INFINITY {
        "∞".into()
    } else {
        format!("{v:.digits$}")
    }
}

fn markdown(plan: &Plan, results: &[PointResult], command: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Extremes table\n\nProduced by `{command}`; fidelity `{}`, seed 1, defaults \
         otherwise. Each row changes one thing of the reference scene (2D φ_A = {}, 3D φ = \
         {}, N = {BASE_PARTICLES}, σ̃ = {BASE_STRESS}); averages (mean overlap, η_r) are over \
         the second half of the row's strain, the largest overlap over all its frames, the \
         balance residual at its last frame (largest |net force and torque| of a particle \
         over the root-mean-square applied one).\n",
        plan.fidelity.as_str(),
        BASE_PHI[0],
        BASE_PHI[1],
    );
    let from_record = results
        .iter()
        .filter(|r| matches!(r.origin, Origin::Record { .. }))
        .count();
    if from_record > 0 {
        let _ = writeln!(
            s,
            "{from_record} of these {} rows come from a record of an earlier session.\n",
            results.len()
        );
    }
    s.push_str(
        "| row | dim | N | φ | σ̃ | strain | outcome | balance residual | mean overlap (a) | \
         max overlap (a) | η_r | k_n | steps / strain | wall s |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let (p, m) = (&r.point, &r.measured);
        let (strain, ..) = settings(plan, p);
        let outcome = match m.outcome() {
            "jammed" => format!("jammed at {:.3}", m.strain),
            o => o.to_string(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} |",
            p.scene.name,
            p.dim,
            p.particles,
            p.phi,
            p.stress,
            strain,
            outcome,
            m.balance.map_or("–".into(), |b| format!("{b:.1e}")),
            sig(m.mean_overlap, 4),
            sig(m.max_overlap, 3),
            sig(m.viscosity, 1),
            sig(m.kn, 2),
            if m.steps == 0 {
                "–".into()
            } else {
                format!("{:.0}", m.steps as f64 / m.strain.max(1e-300))
            },
            m.wall_seconds,
        );
    }
    let refused: Vec<&PointResult> = results
        .iter()
        .filter(|r| r.measured.refusal.is_some())
        .collect();
    if !refused.is_empty() {
        s.push_str("\nRefused or failed rows, with the simulator's message:\n\n");
        for r in refused {
            let Some(Refusal { started, message }) = &r.measured.refusal else {
                continue;
            };
            let _ = writeln!(
                s,
                "- `{}` ({}): {message}",
                row_id(&r.point),
                if *started {
                    "failed while running"
                } else {
                    "refused before starting"
                }
            );
        }
    }
    s.push_str("\nWhat each row tests:\n\n");
    for name in plan.names() {
        let _ = writeln!(s, "- `{name}`: {}", tests(name));
    }
    s
}

/// Writes `extremes.csv` and `extremes.md` from the rows that have a result, in plan order.
pub fn write_reports(
    plan: &Plan,
    out: &Path,
    command: &str,
    results: &[PointResult],
) -> Result<(), SimError> {
    let sorted: Vec<PointResult> = plan
        .points
        .iter()
        .filter_map(|p| results.iter().find(|r| r.point == *p).cloned())
        .collect();
    write_atomic(&out.join("extremes.csv"), csv(plan, &sorted).as_bytes())?;
    write_atomic(
        &out.join("extremes.md"),
        markdown(plan, &sorted, command).as_bytes(),
    )
}

/// Reads an `extremes.csv` of an earlier session of `plan`: each row must be a row of the
/// plan (same id, dimension, N, φ and σ̃), once, with a known outcome, a finished one run to
/// the row's strain. Refused and failed rows count as done too (their message is kept).
pub fn read_record(plan: &Plan, path: &Path) -> Result<Vec<PointResult>, SimError> {
    let mut out: Vec<PointResult> = Vec::new();
    for row in RecordRow::read(path, "extremes.csv", &[CSV_HEADER])? {
        let line = row.line;
        let bad = |message: String| row.error(message);
        let get = |name: &str| row.get(name).unwrap_or("");
        let id = get("row");
        let Some(point) = plan.points.iter().find(|p| row_id(p) == id).copied() else {
            return Err(bad(format!("`{id}` is not a row of this plan")));
        };
        let same = row.whole("dim")? as usize == point.dim
            && row.whole("particles")? as usize == point.particles
            && row.number("phi")? == point.phi
            && row.number("stress")? == point.stress;
        if !same {
            return Err(bad(format!(
                "`{id}` has another state point than this plan's row"
            )));
        }
        if out.iter().any(|r| r.point == point) {
            return Err(bad(format!("`{id}` is listed twice")));
        }
        let (strain, ..) = settings(plan, &point);
        let message = get("message").to_string();
        let mut m = Measured {
            viscosity: row.number("viscosity")?,
            shear_rate: f64::NAN,
            frictional_fraction: row.number("frictional_fraction")?,
            contacts_per_particle: row.number("contacts_per_particle")?,
            mean_overlap: row.number("mean_overlap")?,
            max_overlap: row.number("max_overlap")?,
            steps: row.whole("steps")?,
            strain: row.number("strain")?,
            wall_seconds: row.number("wall_seconds")?,
            balance: Some(row.number("balance_residual")?).filter(|b| !b.is_nan()),
            kn: row.number("kn")?,
            ..Measured::nan(f64::NAN)
        };
        m.shear_rate = point.stress / m.viscosity;
        match get("outcome") {
            "finished" if (m.strain - strain).abs() <= 1e-9 * strain => {}
            "finished" => {
                return Err(bad(format!(
                    "ran to strain {}, the row runs {strain}: not a finished row of this plan",
                    m.strain
                )))
            }
            "jammed" => m.jammed = true,
            o @ ("refused" | "failed") => {
                m.refusal = Some(Refusal {
                    started: o == "failed",
                    message,
                })
            }
            other => {
                return Err(bad(format!(
                    "column `outcome`: `{other}` is not finished, jammed, refused or failed"
                )))
            }
        }
        out.push(PointResult {
            point,
            measured: m,
            origin: Origin::Record {
                path: path.to_path_buf(),
                line: line as usize,
            },
        });
    }
    Ok(out)
}
