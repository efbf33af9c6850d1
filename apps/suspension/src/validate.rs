//! `suspension validate`: flow curves against the literature (the targets of apps/suspension/docs/model.md).
//!
//! Runs a grid of state points `(dim, φ, σ̃)`, each into its own run directory under
//! `OUT/runs/` (a finished point is kept and only re-summarised, an interrupted one resumed:
//! the command is resumable across sessions; the points of an earlier session's
//! `validate.csv`, its record, count as finished where the run folders are gone), then writes
//! ```text
//! OUT/validate.csv    one row per state point (η_r, γ̇, frictional fraction, cost)
//! OUT/validate.md     the table, the derived quantities (φ_J fits, thickening, DST test,
//!                     friction onset) with the published values beside them, PASS/FAIL
//!                     (full variant only), and the command that produced it
//! OUT/flow_curve.png  η_r(σ̃) and the frictional fraction, one line per φ (and .svg)
//! ```
//! The quick variant (2D, N = 500, two φ_A, three σ̃, 1.5 strain units) fits in ~10–15 min on
//! two cores and only reports: with so little strain and so few points its numbers are
//! indications, not tests. The full variant decides PASS/FAIL.

use crate::config::{Config, Fidelity};
use crate::error::SimError;
use crate::folder::RunFolder;
use crate::output::write_atomic;
use crate::plot::{save, Figure, OrPlot, PlotError, TAB10};
use crate::run::{run_status, RunOptions, RunOutcome, RunStatus, RunSummary};
use indicatif::MultiProgress;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One state point of the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// 2 or 3.
    pub dim: usize,
    /// Particles.
    pub particles: usize,
    /// Area / volume fraction.
    pub phi: f64,
    /// Imposed stress σ̃.
    pub stress: f64,
    /// What a row of the extremes table changes besides the state point (the default for
    /// the points of a flow-curve grid).
    pub scene: Scene,
}

/// The settings a row of the extremes table ([`Plan::extremes`]) pushes to an extreme, each
/// unset one the plan's. A flow-curve grid's points have the default (no name, nothing set).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Scene {
    /// The row's name (what it tests; empty on a flow-curve grid); with the dimension, its
    /// id and run folder, `NAME-2d` / `NAME-3d`.
    pub name: &'static str,
    /// End strain of the row (the plan's when unset); its frames come every tenth of it and
    /// its averages are over its second half.
    pub strain: Option<f64>,
    /// Lubrication regularisation δ (config key `delta`).
    pub delta: Option<f64>,
    /// The relative η_r error asked for (config key `tolerance`, which sets `disp_max`).
    pub tolerance: Option<f64>,
    /// `kn = "auto"`: the normal stiffness of the overlap rule ([`crate::config::KnRule`]).
    pub kn_auto: bool,
}

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Quick (report only) or full (PASS/FAIL).
    pub quick: bool,
    /// State points.
    pub points: Vec<Point>,
    /// Strain per point.
    pub strain: f64,
    /// Strain dropped as transient.
    pub transient: f64,
    /// Fidelity of every run.
    pub fidelity: Fidelity,
    /// The extremes table ([`Plan::extremes`]): every point is a row of its own, a row the
    /// simulator refuses (or that fails) is a row with its message instead of an error, and
    /// the reports are `extremes.csv` and `extremes.md`.
    pub extremes: bool,
}

impl Plan {
    /// The quick plan: 2D, N = 500, φ_A ∈ {0.76, 0.78}, σ̃ ∈ {0.1, 1, 10}, 1.5 strain units
    /// (0.5 transient).
    pub fn quick() -> Plan {
        let mut points = Vec::new();
        for phi in [0.76, 0.78] {
            for stress in [0.1, 1.0, 10.0] {
                points.push(Point {
                    dim: 2,
                    particles: 500,
                    phi,
                    stress,
                    scene: Scene::default(),
                });
            }
        }
        Plan {
            quick: true,
            extremes: false,
            points,
            strain: 1.5,
            transient: 0.5,
            fidelity: Fidelity::Full,
        }
    }

    /// The full plan: 2D N = 1000 at φ_A ∈ {0.72, 0.76, 0.78, 0.79} and 3D N = 500 at
    /// φ ∈ {0.50, 0.54, 0.56, 0.57}, σ̃ ∈ {0.1, 0.5, 1, 2, 5, 10, 50}, 4 strain units (1
    /// transient): twice the quick N, 2.7× its strain, 56 points; then the lowest stress
    /// nearer frictionless jamming, 2D φ_A ∈ {0.82, 0.84} and 3D φ ∈ {0.60, 0.62}, for the
    /// φ_J^0 fit (see [`JAMMING_FIT_FRACTIONS`]). Many hours on two cores (N = 2000 and 6
    /// strains would be about a day): run it across sessions, carrying the finished points
    /// over in the grid's record (see [`read_record`]).
    ///
    /// The points run cheapest first: the whole 2D grid (its points cost about a third of
    /// the 3D ones), then the 3D one, each lowest stress first (a point's cost grows with
    /// σ̃: 3D φ = 0.56 took 17 min at σ̃ = 0.1, 51 at 10) and lowest fraction first within a
    /// stress. So the low-stress verdicts (φ_J^0) are decided before the σ̃ = 50 points
    /// that the high-stress ones (φ_J^μ, DST) wait for have run.
    pub fn full() -> Plan {
        let stresses = [0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 50.0];
        let mut points = Vec::new();
        for (dim, particles, curves, near_jamming) in [
            (2, 1000, [0.72, 0.76, 0.78, 0.79], [0.82, 0.84]),
            (3, 500, [0.50, 0.54, 0.56, 0.57], [0.60, 0.62]),
        ] {
            for stress in stresses {
                let extra: &[f64] = if stress == stresses[0] {
                    &near_jamming
                } else {
                    &[]
                };
                for &phi in curves.iter().chain(extra) {
                    points.push(Point {
                        dim,
                        particles,
                        phi,
                        stress,
                        scene: Scene::default(),
                    });
                }
            }
        }
        Plan {
            quick: false,
            extremes: false,
            points,
            strain: 4.0,
            transient: 1.0,
            fidelity: Fidelity::Full,
        }
    }

    /// The simulator configuration of a point.
    pub fn config(&self, p: &Point) -> Config {
        let mut c = Config {
            dim: p.dim,
            particles: p.particles,
            phi: p.phi,
            stress: Some(p.stress),
            strain: self.strain,
            frame_every: 0.05,
            frames_per_chunk: 10,
            transient: self.transient,
            fidelity: self.fidelity,
            seed: 1,
            ..Config::default()
        };
        if !self.extremes {
            // The scheme the committed flow-curve grids ran, pinned so that a resumed grid
            // never mixes two schemes (the default became second order after them). The
            // extremes table tests the default.
            c.integrator = crate::Integrator::Euler;
            c.disp_max = Some(crate::config::EULER_DISP_MAX);
        }
        let scene = &p.scene;
        if let Some(strain) = scene.strain {
            c.strain = strain;
            c.frame_every = strain / 10.0;
            c.transient = strain / 2.0;
        }
        if let Some(delta) = scene.delta {
            c.delta = delta;
        }
        if scene.kn_auto {
            c.kn_rule = crate::config::KnRule::Auto;
        }
        if let Some(t) = scene.tolerance {
            c.set_tolerance(t, None)
                .expect("a tolerance with no integrator named is accepted");
        }
        c
    }
}

/// The run directory of a point.
pub fn point_dir(out: &Path, p: &Point) -> PathBuf {
    if !p.scene.name.is_empty() {
        return out.join("runs").join(crate::extremes::row_id(p));
    }
    out.join("runs").join(format!(
        "{}d-n{}-phi{}-s{}",
        p.dim, p.particles, p.phi, p.stress
    ))
}

/// What a finished point measured: the columns of `validate.csv`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Measured {
    /// Relative viscosity past the transient.
    pub viscosity: f64,
    /// Mean shear rate past the transient.
    pub shear_rate: f64,
    /// Mean fraction of contacts that are frictional.
    pub frictional_fraction: f64,
    /// Mean contacts per particle.
    pub contacts_per_particle: f64,
    /// Mean of the per-frame mean overlaps.
    pub mean_overlap: f64,
    /// Largest overlap in any frame.
    pub max_overlap: f64,
    /// Steps taken.
    pub steps: u64,
    /// Strain reached.
    pub strain: f64,
    /// Wall time of the step loop over all sessions.
    pub wall_seconds: f64,
    /// The run jammed at `strain` (η_r infinite, ⟨γ̇⟩ 0): a result, not a failure, but no
    /// point of a flow curve.
    pub jammed: bool,
    /// The run was refused, or failed, with this message (extremes table only: a grid stops
    /// on the error); the numbers are then NaN.
    pub refusal: Option<Refusal>,
    /// Force and torque balance of the last frame ([`crate::run::checkpoint_balance`];
    /// measured for the extremes table only).
    pub balance: Option<f64>,
    /// Normal stiffness k_n that ran.
    pub kn: f64,
}

/// Why a row of the extremes table has no run.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    /// False: refused before anything was written (the configuration, the box, the initial
    /// packing); true: the run started and failed (unstable, a solve that failed).
    pub started: bool,
    /// The simulator's message, on one line.
    pub message: String,
}

impl Measured {
    /// The outcome's name: `finished`, `jammed`, `refused` or `failed`.
    pub fn outcome(&self) -> &'static str {
        match &self.refusal {
            Some(Refusal { started: false, .. }) => "refused",
            Some(Refusal { started: true, .. }) => "failed",
            None if self.jammed => "jammed",
            None => "finished",
        }
    }
}

impl From<&RunSummary> for Measured {
    fn from(m: &RunSummary) -> Measured {
        Measured {
            viscosity: m.viscosity,
            shear_rate: m.mean_shear_rate,
            frictional_fraction: m.frictional_fraction,
            contacts_per_particle: m.contacts_per_particle,
            mean_overlap: m.mean_overlap,
            max_overlap: m.max_overlap,
            steps: m.steps,
            strain: m.strain,
            wall_seconds: m.wall_seconds,
            jammed: m.outcome == RunOutcome::Jammed,
            refusal: None,
            balance: None,
            kn: m.kn,
        }
    }
}

/// Where a finished point's numbers come from.
#[derive(Clone, Debug, PartialEq)]
pub enum Origin {
    /// Its run directory, here.
    Run(PathBuf),
    /// A row of a validation record written by an earlier session (its run is gone).
    Record {
        /// The record file.
        path: PathBuf,
        /// Its line.
        line: usize,
    },
}

/// A finished point.
#[derive(Clone, Debug, PartialEq)]
pub struct PointResult {
    /// The point.
    pub point: Point,
    /// What it measured.
    pub measured: Measured,
    /// Where that comes from.
    pub origin: Origin,
}

/// Runs, resumes or re-summarises one point.
pub fn run_point(
    plan: &Plan,
    out: &Path,
    p: &Point,
    opts: &RunOptions,
) -> Result<PointResult, SimError> {
    let dir = point_dir(out, p);
    let config = plan.config(p);
    let summary = RunFolder::new(&dir).run_or_resume(&config, opts);
    let measured = match summary {
        Ok(summary) => {
            let mut m = Measured::from(&summary);
            if plan.extremes {
                m.balance = crate::run::checkpoint_balance(&dir)?;
            }
            m
        }
        // A row of the extremes table that the simulator refuses or that fails is a result:
        // the table records the message and goes on. Trouble with the files is no row's.
        Err(e) if plan.extremes && crate::extremes::is_the_scenes(&e) => Measured {
            refusal: Some(Refusal {
                started: RunFolder::new(&dir).is_started(),
                message: crate::error::one_line(&e),
            }),
            ..Measured::nan(config.kn_value())
        },
        Err(e) => return Err(e),
    };
    Ok(PointResult {
        point: *p,
        measured,
        origin: Origin::Run(dir),
    })
}

/// Reads a validation record, the `validate.csv` of an earlier run of `plan` (the grid's
/// copy in the repository carries a grid across machines whose run folders are gone).
/// Every row must be a point of the plan, once, run to the plan's strain or jammed before it
/// (`outcome` `jammed`, viscosity `inf`); anything else is an error naming the line, since a
/// row of another plan or model would mix into the verdicts unseen. Records written before
/// the `outcome` column existed read as all finished. The record cannot tell which model
/// wrote it: start a grid over, without its record, when the model changes.
pub fn read_record(plan: &Plan, path: &Path) -> Result<Vec<PointResult>, SimError> {
    if plan.extremes {
        return crate::extremes::read_record(plan, path);
    }
    let current = CSV_HEADER.trim_end();
    // The header before the outcome column: every row of such a record ran to its end.
    let before_outcome = current.trim_end_matches(",outcome");
    let mut out: Vec<PointResult> = Vec::new();
    for row in RecordRow::read(path, "validate.csv", &[current, before_outcome])? {
        let line = row.line;
        let bad = |message: String| row.error(message);
        let point = Point {
            dim: row.whole("dim")? as usize,
            particles: row.whole("particles")? as usize,
            phi: row.finite("phi")?,
            stress: row.finite("stress")?,
            scene: Scene::default(),
        };
        if !plan.points.contains(&point) {
            return Err(bad(format!(
                "{}D N = {} φ = {} σ̃ = {} is not a point of this plan",
                point.dim, point.particles, point.phi, point.stress
            )));
        }
        if out.iter().any(|r| r.point == point) {
            return Err(bad("the point is listed twice".into()));
        }
        let jammed = match row.get("outcome") {
            None | Some("finished") => false,
            Some("jammed") => true,
            Some(other) => {
                return Err(bad(format!(
                    "column `outcome`: `{other}` is neither `finished` nor `jammed`"
                )))
            }
        };
        // A jammed point's viscosity is `inf` and its averages may be `NaN`, as `csv`
        // writes them (the checks skip them); the point and its strain must be finite.
        let measured = Measured {
            viscosity: row.number("viscosity")?,
            shear_rate: row.number("shear_rate")?,
            frictional_fraction: row.number("frictional_fraction")?,
            contacts_per_particle: row.number("contacts_per_particle")?,
            mean_overlap: row.number("mean_overlap")?,
            max_overlap: row.number("max_overlap")?,
            steps: row.whole("steps")?,
            strain: row.finite("strain")?,
            wall_seconds: row.finite("wall_seconds")?,
            jammed,
            ..Measured::nan(f64::NAN)
        };
        if jammed {
            if measured.viscosity != f64::INFINITY {
                return Err(bad(format!(
                    "a jammed point with viscosity `{}`: a jammed point's is `inf`",
                    row.get("viscosity").unwrap_or("")
                )));
            }
            if measured.strain > plan.strain * (1.0 + 1e-9) {
                return Err(bad(format!(
                    "jammed at strain {}, beyond the plan's {}: not a point of this plan",
                    measured.strain, plan.strain
                )));
            }
        } else if (measured.strain - plan.strain).abs() > 1e-9 * plan.strain {
            return Err(bad(format!(
                "ran to strain {}, the plan runs {}: not a finished point of this plan",
                measured.strain, plan.strain
            )));
        }
        out.push(PointResult {
            point,
            measured,
            origin: Origin::Record {
                path: path.to_path_buf(),
                line: line as usize,
            },
        });
    }
    Ok(out)
}

/// How many of the highest fractions the φ_J fits use. `η ∝ (1 − φ/φ_J)^-2` is the law
/// near jamming only: farther out η grows more slowly, so a fit through every fraction puts
/// φ_J too high (2D at σ̃ = 0.1: 0.934 from φ_A 0.72–0.78 with the one-body stresslet,
/// 0.871 from the pair 0.78–0.82, measured).
pub const JAMMING_FIT_FRACTIONS: usize = 3;

/// `η^(-1/2)` linear in φ (`η ∝ (1 − φ/φ_J)^-2`): the least-squares φ_J, or `None` with
/// fewer than two points or a non-decreasing line.
pub fn fit_phi_j(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let ys: Vec<(f64, f64)> = points.iter().map(|&(p, e)| (p, e.powf(-0.5))).collect();
    let mx = ys.iter().map(|v| v.0).sum::<f64>() / n;
    let my = ys.iter().map(|v| v.1).sum::<f64>() / n;
    let sxx: f64 = ys.iter().map(|v| (v.0 - mx).powi(2)).sum();
    let sxy: f64 = ys.iter().map(|v| (v.0 - mx) * (v.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    if slope >= 0.0 || !slope.is_finite() {
        return None;
    }
    Some(-intercept / slope)
}

/// A derived check: what was measured, against what, and (full variant) whether it passes.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// What is checked.
    pub name: String,
    /// The measured value, in words and numbers.
    pub measured: String,
    /// The target.
    pub target: String,
    /// `Some(pass)` in the full variant when there are enough data; `None` otherwise.
    pub pass: Option<bool>,
}

/// Published jamming fractions `(frictionless φ_J^0, frictional φ_J^μ)` and tolerances.
fn published(dim: usize) -> ((f64, f64), (f64, f64)) {
    if dim == 2 {
        ((0.855, 0.02), (0.795, 0.02))
    } else {
        ((0.65, 0.03), (0.58, 0.02))
    }
}

/// The derived checks of a set of results of `plan`. Which flow curve must be CST and which
/// DST is the plan's (its lowest and highest fraction per dimension), and a curve is whole
/// when it has all of the plan's stresses, so a partial grid decides nothing it has not run.
pub fn checks(plan: &Plan, results: &[PointResult]) -> Vec<Check> {
    let quick = plan.quick;
    let mut out = Vec::new();
    let decide = |ok: bool, enough: bool| if quick || !enough { None } else { Some(ok) };
    for dim in [2usize, 3] {
        let here: Vec<&PointResult> = results.iter().filter(|r| r.point.dim == dim).collect();
        if here.is_empty() {
            continue;
        }
        let mut phis: Vec<f64> = here.iter().map(|r| r.point.phi).collect();
        phis.sort_by(f64::total_cmp);
        phis.dedup();
        let mut stresses: Vec<f64> = here.iter().map(|r| r.point.stress).collect();
        stresses.sort_by(f64::total_cmp);
        stresses.dedup();
        // A jammed point has no steady flow: it is no point of a fit or a flow curve (which
        // then is not whole, so decides nothing), and is reported as such.
        let at = |phi: f64, s: f64| {
            here.iter()
                .find(|r| r.point.phi == phi && r.point.stress == s && !r.measured.jammed)
                .map(|r| &r.measured)
        };
        for r in here.iter().filter(|r| r.measured.jammed) {
            out.push(Check {
                name: format!("{dim}D φ = {}, σ̃ = {}: flow", r.point.phi, r.point.stress),
                measured: format!(
                    "jammed at strain {:.4} (left out of the fits and flow curves)",
                    r.measured.strain
                ),
                target: format!("flows to strain {}", plan.strain),
                pass: None,
            });
        }
        let (lo, hi) = (stresses[0], stresses[stresses.len() - 1]);
        let planned: Vec<&Point> = plan.points.iter().filter(|p| p.dim == dim).collect();
        let planned_at = |phi: f64| planned.iter().filter(|p| p.phi == phi).count();
        // The flow curves are the planned fractions with more than one stress (the jamming
        // points have one).
        let planned_phi = |f: fn(f64, f64) -> f64| {
            planned
                .iter()
                .map(|p| p.phi)
                .filter(|&phi| planned_at(phi) > 1)
                .reduce(f)
                .unwrap_or(f64::NAN)
        };
        let (phi_min, phi_max) = (planned_phi(f64::min), planned_phi(f64::max));
        let ((j0, t0), (jm, tm)) = published(dim);
        // Jamming fractions from the low- and high-stress viscosities.
        for (label, s, target, tol) in [
            ("frictionless φ_J^0 (lowest σ̃)", lo, j0, t0),
            ("frictional φ_J^μ (highest σ̃)", hi, jm, tm),
        ] {
            let mut pts: Vec<(f64, f64)> = phis
                .iter()
                .filter_map(|&p| at(p, s).map(|m| (p, m.viscosity)))
                .filter(|v| v.1.is_finite() && v.1 > 0.0)
                .collect();
            let skip = pts.len().saturating_sub(JAMMING_FIT_FRACTIONS);
            pts.drain(..skip);
            // Decided only when the fit used the plan's fractions nearest jamming at this
            // stress: three lower ones that happened to finish first would fit φ_J too high.
            let mut nearest: Vec<f64> = planned
                .iter()
                .filter(|p| p.stress == s)
                .map(|p| p.phi)
                .collect();
            nearest.sort_by(f64::total_cmp);
            nearest.dedup();
            let nearest = &nearest[nearest.len().saturating_sub(JAMMING_FIT_FRACTIONS)..];
            let nearest_ran = pts.iter().map(|p| p.0).eq(nearest.iter().copied());
            let fit = fit_phi_j(&pts);
            let used: Vec<String> = pts.iter().map(|p| p.0.to_string()).collect();
            out.push(Check {
                name: format!("{dim}D {label}, fit of η_r ∝ (1 − φ/φ_J)^−2 at σ̃ = {s}"),
                measured: match fit {
                    Some(f) => format!("{f:.3} (φ = {})", used.join(", ")),
                    None => format!("no fit ({} φ)", pts.len()),
                },
                target: format!("{target} ± {tol}"),
                pass: decide(
                    fit.is_some_and(|f| (f - target).abs() <= tol),
                    pts.len() >= 3 && nearest_ran,
                ),
            });
        }
        // Thickening at every φ, CST at the plan's lowest and DST at its highest.
        for &phi in &phis {
            let curve: Vec<(f64, f64)> = stresses
                .iter()
                .filter_map(|&s| at(phi, s).map(|m| (s, m.shear_rate)))
                .collect();
            if curve.len() < 2 {
                continue;
            }
            // Decided only on a whole flow curve (a partial grid reports what it has).
            let whole = curve.len() == planned_at(phi);
            let (first, last) = (curve[0], curve[curve.len() - 1]);
            let (e_lo, e_hi) = (first.0 / first.1, last.0 / last.1);
            out.push(Check {
                name: format!(
                    "{dim}D φ = {phi}: thickening η_r(σ̃ = {}) / η_r(σ̃ = {})",
                    last.0, first.0
                ),
                measured: format!("{:.2} ({e_hi:.1} / {e_lo:.1})", e_hi / e_lo),
                target: "> 1.5".into(),
                pass: decide(e_hi / e_lo > 1.5, whole && curve.len() >= 3),
            });
            // Smallest local slope d ln γ̇ / d ln σ̃ of the flow curve: 1 is Newtonian, 0 is
            // the vertical flow curve of DST, negative the S-shape.
            let slope = curve
                .windows(2)
                .map(|w| (w[1].1 / w[0].1).ln() / (w[1].0 / w[0].0).ln())
                .fold(f64::INFINITY, f64::min);
            let (want, target) = if phi == phi_min {
                (slope > 0.2, "> 0.2 (CST: γ̇ keeps growing)")
            } else if phi == phi_max {
                (slope < 0.2, "< 0.2 (DST: γ̇ barely grows or falls)")
            } else {
                continue;
            };
            out.push(Check {
                name: format!("{dim}D φ = {phi}: smallest d ln γ̇ / d ln σ̃"),
                measured: format!("{slope:.3}"),
                target: target.into(),
                pass: decide(want, whole && curve.len() >= 4),
            });
        }
        // Friction onset: ≈ 0 at the lowest stress, most contacts at σ̃ ≥ 10.
        for &phi in &phis {
            if let Some(m) = at(phi, lo) {
                out.push(Check {
                    name: format!("{dim}D φ = {phi}: frictional fraction at σ̃ = {lo}"),
                    measured: format!("{:.3}", m.frictional_fraction),
                    target: "< 0.05".into(),
                    pass: decide(m.frictional_fraction < 0.05, lo <= 0.1),
                });
            }
            if let Some(&s) = stresses.iter().rev().find(|&&s| s >= 10.0) {
                if let Some(m) = at(phi, s) {
                    out.push(Check {
                        name: format!("{dim}D φ = {phi}: frictional fraction at σ̃ = {s}"),
                        measured: format!("{:.3}", m.frictional_fraction),
                        target: "> 0.5".into(),
                        pass: decide(m.frictional_fraction > 0.5, true),
                    });
                }
            }
        }
    }
    out
}

/// One data row of a record CSV (`validate.csv`, `extremes.csv`), its fields read by column
/// name with errors that name the file, the line and the column.
pub(crate) struct RecordRow<'a> {
    path: &'a Path,
    names: std::rc::Rc<Vec<String>>,
    fields: csv::StringRecord,
    /// The row's line in the file (1-based).
    pub line: u64,
}

impl<'a> RecordRow<'a> {
    /// The rows of `path`, whose header must be one of `headers` (comma-separated): blank
    /// rows are skipped, a row with another number of fields than the header is an error.
    pub(crate) fn read(
        path: &'a Path,
        what: &str,
        headers: &[&str],
    ) -> Result<Vec<RecordRow<'a>>, SimError> {
        let bad = |line: u64, message: String| SimError::Record {
            path: path.display().to_string(),
            line: line as usize,
            message,
        };
        let file = std::fs::File::open(path).map_err(|e| SimError::io(path, e))?;
        let mut reader = csv::ReaderBuilder::new()
            .flexible(true)
            .from_reader(std::io::BufReader::new(file));
        let header = reader.headers().map_err(|e| bad(1, e.to_string()))?.clone();
        let names: Vec<String> = header.iter().map(str::to_string).collect();
        if !headers.iter().any(|h| h.split(',').eq(header.iter())) {
            return Err(bad(
                1,
                format!(
                    "the header is not that of {what} (expected `{}`)",
                    headers[0]
                ),
            ));
        }
        let names = std::rc::Rc::new(names);
        let mut rows = Vec::new();
        for record in reader.records() {
            let fields =
                record.map_err(|e| bad(e.position().map_or(0, |p| p.line()), e.to_string()))?;
            let line = fields.position().map_or(0, |p| p.line());
            if fields.iter().all(|f| f.trim().is_empty()) {
                continue;
            }
            if fields.len() != names.len() {
                return Err(bad(
                    line,
                    format!("{} fields, the header has {}", fields.len(), names.len()),
                ));
            }
            rows.push(RecordRow {
                path,
                names: names.clone(),
                fields,
                line,
            });
        }
        Ok(rows)
    }

    /// An error at this row.
    pub(crate) fn error(&self, message: String) -> SimError {
        SimError::Record {
            path: self.path.display().to_string(),
            line: self.line as usize,
            message,
        }
    }

    /// The trimmed field of column `name`, `None` where the header has no such column.
    pub(crate) fn get(&self, name: &str) -> Option<&str> {
        let k = self.names.iter().position(|n| n == name)?;
        self.fields.get(k).map(str::trim)
    }

    fn parse<T: std::str::FromStr>(&self, name: &str, what: &str) -> Result<T, SimError> {
        let text = self.get(name).unwrap_or("");
        text.parse::<T>()
            .map_err(|_| self.error(format!("column `{name}`: `{text}` is not {what}")))
    }

    /// Column `name` as a number (`inf` and `NaN` included).
    pub(crate) fn number(&self, name: &str) -> Result<f64, SimError> {
        self.parse(name, "a number")
    }

    /// Column `name` as a finite number.
    pub(crate) fn finite(&self, name: &str) -> Result<f64, SimError> {
        let v: f64 = self.parse(name, "a finite number")?;
        if v.is_finite() {
            Ok(v)
        } else {
            let text = self.get(name).unwrap_or("");
            Err(self.error(format!("column `{name}`: `{text}` is not a finite number")))
        }
    }

    /// Column `name` as a whole number.
    pub(crate) fn whole(&self, name: &str) -> Result<u64, SimError> {
        self.parse(name, "a whole number")
    }
}

const CSV_HEADER: &str = "dim,particles,phi,stress,viscosity,shear_rate,frictional_fraction,\
contacts_per_particle,mean_overlap,max_overlap,steps,strain,wall_seconds,seconds_per_strain,\
outcome\n";

fn csv(results: &[PointResult]) -> String {
    let mut s = String::from(CSV_HEADER);
    for r in results {
        let m = &r.measured;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{:.3},{:.3},{}",
            r.point.dim,
            r.point.particles,
            r.point.phi,
            r.point.stress,
            m.viscosity,
            m.shear_rate,
            m.frictional_fraction,
            m.contacts_per_particle,
            m.mean_overlap,
            m.max_overlap,
            m.steps,
            m.strain,
            m.wall_seconds,
            m.wall_seconds / m.strain.max(1e-300),
            if m.jammed { "jammed" } else { "finished" }
        );
    }
    s
}

fn markdown(plan: &Plan, results: &[PointResult], checks: &[Check], command: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Validation ({})\n\nProduced by `{command}`; fidelity `{}`, {} strain units per \
         point ({} dropped as transient), seed 1, defaults otherwise.{}\n",
        if plan.quick { "quick" } else { "full" },
        plan.fidelity.as_str(),
        plan.strain,
        plan.transient,
        if plan.quick {
            " The quick variant only reports: too little strain and too few state points \
             to decide."
        } else {
            ""
        }
    );
    let mut records: Vec<(&Path, usize)> = Vec::new();
    for r in results {
        if let Origin::Record { path, .. } = &r.origin {
            match records.iter_mut().find(|(p, _)| p == path) {
                Some(e) => e.1 += 1,
                None => records.push((path, 1)),
            }
        }
    }
    for (path, count) in records {
        let _ = writeln!(
            s,
            "{count} of these {} points come from the record `{}` (finished in earlier \
             sessions and read from it, not from run folders).\n",
            results.len(),
            path.display()
        );
    }
    s.push_str(
        "| dim | N | φ | σ̃ | η_r | ⟨γ̇⟩ | frictional fraction | contacts/particle | mean \
         overlap | steps | s / strain |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let m = &r.measured;
        let viscosity = if m.jammed {
            format!("jammed at strain {:.3}", m.strain)
        } else {
            format!("{:.2}", m.viscosity)
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.3e} | {:.3} | {:.2} | {:.2e} | {} | {:.0} |",
            r.point.dim,
            r.point.particles,
            r.point.phi,
            r.point.stress,
            viscosity,
            m.shear_rate,
            m.frictional_fraction,
            m.contacts_per_particle,
            m.mean_overlap,
            m.steps,
            m.wall_seconds / m.strain.max(1e-300)
        );
    }
    s.push_str("\n| check | measured | target | verdict |\n|---|---|---|---|\n");
    for c in checks {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            c.name,
            c.measured,
            c.target,
            match c.pass {
                Some(true) => "PASS",
                Some(false) => "FAIL",
                None => "(report only)",
            }
        );
    }
    s.push_str("\n![flow curves](flow_curve.png)\n");
    s
}

/// Colour `k` of the flow curves: the [`TAB10`] cycle and two more, one per series of the
/// full grid (8 flow curves and 4 jamming points); 3D points are drawn as triangles, 2D as
/// discs, so the dimension reads even where colours are close.
fn colour(k: usize) -> RGBColor {
    const MORE: [RGBColor; 2] = [RGBColor(0, 0, 128), RGBColor(128, 64, 0)];
    let k = k % (TAB10.len() + MORE.len());
    if k < TAB10.len() {
        TAB10[k]
    } else {
        MORE[k - TAB10.len()]
    }
}

/// Draws the markers of one series: discs in 2D, triangles in 3D.
fn markers<DB: DrawingBackend, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    points: &[(f64, f64)],
    dim: usize,
    colour: RGBColor,
) -> Result<(), PlotError> {
    let style = colour.filled();
    if dim == 3 {
        chart
            .draw_series(points.iter().map(|&p| TriangleMarker::new(p, 6, style)))
            .or_plot()?;
    } else {
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 4, style)))
            .or_plot()?;
    }
    Ok(())
}

/// Draws η_r(σ̃) (log-log) and the frictional fraction (log σ̃) per (dim, φ) into a PNG at
/// `path` and the same drawing as an SVG beside it (`.svg`), for print.
pub fn plot(results: &[PointResult], path: &Path) -> Result<(), SimError> {
    save(&FlowCurves(results), path).map_err(|source| SimError::Plot {
        path: path.display().to_string(),
        source,
    })?;
    Ok(())
}

/// The figure of [`plot`].
struct FlowCurves<'a>(&'a [PointResult]);

impl Figure for FlowCurves<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 460)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        draw_flow_curves(root, self.0)
    }
}

/// The drawing of [`plot`], on any backend.
fn draw_flow_curves<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    results: &[PointResult],
) -> Result<(), PlotError> {
    let w = root.dim_in_pixel().0;
    let (left, right) = root.split_horizontally(w / 2);
    let mut series: Vec<(String, Vec<&PointResult>)> = Vec::new();
    for r in results {
        let key = format!("{}D φ = {}", r.point.dim, r.point.phi);
        match series.iter_mut().find(|s| s.0 == key) {
            Some(s) => s.1.push(r),
            None => series.push((key, vec![r])),
        }
    }
    for s in &mut series {
        s.1.sort_by(|a, b| a.point.stress.total_cmp(&b.point.stress));
    }
    let finite = |v: f64| v.is_finite() && v > 0.0;
    let xs: Vec<f64> = results.iter().map(|r| r.point.stress).collect();
    let ys: Vec<f64> = results
        .iter()
        .map(|r| r.measured.viscosity)
        .filter(|v| finite(*v))
        .collect();
    let (x0, x1) = (
        xs.iter().cloned().fold(f64::INFINITY, f64::min) / 1.5,
        xs.iter().cloned().fold(0.0, f64::max) * 1.5,
    );
    let (y0, y1) = if ys.is_empty() {
        (1.0, 10.0)
    } else {
        (
            ys.iter().cloned().fold(f64::INFINITY, f64::min) / 1.5,
            ys.iter().cloned().fold(0.0, f64::max) * 1.5,
        )
    };
    let mut chart = ChartBuilder::on(&left)
        .caption("relative viscosity", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .or_plot()?;
    chart
        .configure_mesh()
        .x_desc("imposed stress σ̃")
        .y_desc("η_r")
        .draw()
        .or_plot()?;
    for (k, (_, pts)) in series.iter().enumerate() {
        let c = colour(k);
        let line: Vec<(f64, f64)> = pts
            .iter()
            .map(|r| (r.point.stress, r.measured.viscosity))
            .filter(|p| finite(p.1))
            .collect();
        chart
            .draw_series(LineSeries::new(line.clone(), c.stroke_width(2)))
            .or_plot()?;
        markers(&mut chart, &line, pts[0].point.dim, c)?;
    }
    let mut chart = ChartBuilder::on(&right)
        .caption("frictional contacts / contacts", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d((x0..x1).log_scale(), 0.0..1.0)
        .or_plot()?;
    chart
        .configure_mesh()
        .x_desc("imposed stress σ̃")
        .y_desc("fraction")
        .draw()
        .or_plot()?;
    for (k, (name, pts)) in series.iter().enumerate() {
        let c = colour(k);
        let line: Vec<(f64, f64)> = pts
            .iter()
            .map(|r| (r.point.stress, r.measured.frictional_fraction))
            .filter(|p| p.1.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(line.clone(), c.stroke_width(2)))
            .or_plot()?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
        markers(&mut chart, &line, pts[0].point.dim, c)?;
    }
    // The legend goes where this panel is empty (few frictional contacts at low stress):
    // on the viscosity panel it would hide the jamming points.
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .or_plot()
}

/// Runs the plan into `out` (finished points are kept), `jobs` points at a time, then writes
/// the CSV, the Markdown report and the plot; partial reports are written after every point,
/// so an interrupted session still leaves a table. The points of `record` (see
/// [`read_record`]) count as finished and are not run. `log` is told about every point that
/// finishes here. On an error no new point starts; the first error is returned once the
/// running ones end. With `progress`, every running point keeps a bar on stderr (hidden when
/// it is not a terminal) and `log` is called with the bars held out of the way.
pub fn validate(
    plan: &Plan,
    out: &Path,
    command: &str,
    jobs: usize,
    record: &[PointResult],
    progress: bool,
    log: &mut (dyn FnMut(&PointResult) + Send),
) -> Result<(Vec<PointResult>, Vec<Check>), SimError> {
    std::fs::create_dir_all(out).map_err(|e| SimError::io(out, e))?;
    let opts = RunOptions {
        progress_group: progress.then(MultiProgress::new),
        ..Default::default()
    };
    let n = plan.points.len();
    let recorded = |p: &Point| record.iter().find(|r| r.point == *p).cloned();
    let mut results: Vec<Option<PointResult>> = plan.points.iter().map(recorded).collect();
    // Points a killed grid had started finish first (in plan order), then the others.
    let mut to_run: Vec<usize> = (0..n).filter(|&k| results[k].is_none()).collect();
    to_run.sort_by_key(|&k| {
        matches!(
            run_status(&point_dir(out, &plan.points[k])),
            Ok(RunStatus::Absent)
        )
    });
    // On an error no new point starts; the first one is returned once the running ones end.
    let mut report_failed: Option<SimError> = None;
    let ran = crate::pool::run_pool(
        jobs,
        &to_run,
        |k| run_point(plan, out, &plan.points[k], &opts),
        |k, r| {
            let Ok(r) = r else { return false };
            match &opts.progress_group {
                Some(bars) => bars.suspend(|| log(r)),
                None => log(r),
            }
            results[k] = Some(r.clone());
            let done: Vec<PointResult> = results.iter().flatten().cloned().collect();
            if let Err(e) = write_reports(plan, out, command, &done) {
                report_failed = Some(e);
            }
            report_failed.is_none()
        },
    );
    if let Some(e) = ran.into_iter().find_map(|(_, r)| r.err()) {
        return Err(e);
    }
    if let Some(e) = report_failed {
        return Err(e);
    }
    let results: Vec<PointResult> = results.into_iter().flatten().collect();
    let c = write_reports(plan, out, command, &results)?;
    Ok((results, c))
}

/// Writes the reports from the points of the plan that have finished, here or in `record`,
/// running nothing (a table while the grid is still running elsewhere, or from a copy of
/// its folder).
pub fn report_finished(
    plan: &Plan,
    out: &Path,
    command: &str,
    record: &[PointResult],
) -> Result<(Vec<PointResult>, Vec<Check>), SimError> {
    if !out.join("runs").is_dir() && record.is_empty() {
        return Err(SimError::RunDir {
            path: out.display().to_string(),
            message: "holds no state points (no runs/ folder): nothing to report; \
                      `suspension validate --out DIR` runs them"
                .into(),
        });
    }
    std::fs::create_dir_all(out).map_err(|e| SimError::io(out, e))?;
    let mut results = Vec::new();
    for p in &plan.points {
        if let Some(r) = record.iter().find(|r| r.point == *p) {
            results.push(r.clone());
        } else if matches!(
            run_status(&point_dir(out, p))?,
            RunStatus::Finished | RunStatus::Jammed { .. }
        ) {
            results.push(run_point(plan, out, p, &RunOptions::default())?);
        }
    }
    let c = write_reports(plan, out, command, &results)?;
    Ok((results, c))
}

fn write_reports(
    plan: &Plan,
    out: &Path,
    command: &str,
    results: &[PointResult],
) -> Result<Vec<Check>, SimError> {
    if plan.extremes {
        crate::extremes::write_reports(plan, out, command, results)?;
        return Ok(Vec::new());
    }
    // Grid order (dimension, φ, σ̃), whatever order the points ran in.
    let mut sorted = results.to_vec();
    sorted.sort_by(|a, b| {
        let key = |r: &PointResult| (r.point.dim, r.point.phi, r.point.stress);
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let results = &sorted[..];
    let c = checks(plan, results);
    write_atomic(&out.join("validate.csv"), csv(results).as_bytes())?;
    write_atomic(
        &out.join("validate.md"),
        markdown(plan, results, &c, command).as_bytes(),
    )?;
    plot(results, &out.join("flow_curve.png"))?;
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A finished point on the flow curve `γ̇ = σ̃^slope`.
    fn fake(dim: usize, phi: f64, stress: f64, slope: f64) -> PointResult {
        let rate = stress.powf(slope);
        PointResult {
            point: Point {
                dim,
                particles: 10,
                phi,
                stress,
                scene: Scene::default(),
            },
            measured: Measured {
                shear_rate: rate,
                viscosity: stress / rate,
                ..Measured::default()
            },
            origin: Origin::Run(PathBuf::new()),
        }
    }

    #[test]
    fn cst_and_dst_are_judged_at_the_plans_lowest_and_highest_fractions() {
        let plan = Plan::full();
        let stresses = [0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 50.0];
        // A grid stopped after the two lowest 2D fractions: both thicken mildly (slope 0.5).
        let mut results: Vec<PointResult> = [0.72, 0.76]
            .iter()
            .flat_map(|&phi| stresses.iter().map(move |&s| fake(2, phi, s, 0.5)))
            .collect();
        let shape = |results: &[PointResult], phi: &str| {
            checks(&plan, results)
                .into_iter()
                .find(|c| c.name.starts_with(&format!("2D φ = {phi}: smallest")))
        };
        let cst = shape(&results, "0.72").expect("the lowest fraction is checked for CST");
        assert!(
            cst.target.contains("CST") && cst.pass == Some(true),
            "{cst:?}"
        );
        assert!(
            shape(&results, "0.76").is_none(),
            "0.76 is not the plan's highest fraction: no DST verdict on it"
        );
        // The plan's highest fraction, with a flow curve that stalls: decided as DST.
        results.extend(stresses.iter().map(|&s| fake(2, 0.79, s, 0.05)));
        let dst = shape(&results, "0.79").expect("the highest fraction is checked for DST");
        assert!(
            dst.target.contains("DST") && dst.pass == Some(true),
            "{dst:?}"
        );
        // Cut short, the same curve decides nothing.
        results.pop();
        assert_eq!(shape(&results, "0.79").unwrap().pass, None);
    }

    #[test]
    fn the_jamming_fit_takes_the_fractions_nearest_jamming() {
        // η_r = (1 − φ/0.855)^−2 at the three highest 2D fractions of the plan's lowest
        // stress, a slower rise below them (as measured): the fit must see only the three.
        let plan = Plan::full();
        let law = |phi: f64| (1.0 - phi / 0.855).powi(-2);
        let results: Vec<PointResult> = [0.72, 0.76, 0.78, 0.79, 0.82, 0.84]
            .iter()
            .map(|&phi| {
                let eta = if phi >= 0.79 {
                    law(phi)
                } else {
                    0.5 * law(phi)
                };
                let mut r = fake(2, phi, 0.1, 1.0);
                r.measured.viscosity = eta;
                r.measured.shear_rate = 0.1 / eta;
                r
            })
            .collect();
        let fit = checks(&plan, &results)
            .into_iter()
            .find(|c| c.name.starts_with("2D frictionless φ_J^0"))
            .unwrap();
        assert!(
            fit.measured.starts_with("0.855 (φ = 0.79, 0.82, 0.84)"),
            "{fit:?}"
        );
        assert_eq!(fit.pass, Some(true));
        // A grid that has not reached the jamming points fits what it has but decides nothing.
        let partial: Vec<PointResult> = results.into_iter().filter(|r| r.point.phi < 0.8).collect();
        let fit = checks(&plan, &partial)
            .into_iter()
            .find(|c| c.name.starts_with("2D frictionless φ_J^0"))
            .unwrap();
        assert!(fit.measured.contains("(φ = 0.76, 0.78, 0.79)"), "{fit:?}");
        assert_eq!(fit.pass, None, "{fit:?}");
    }

    #[test]
    fn phi_j_fit_recovers_a_known_divergence() {
        let phij: f64 = 0.8;
        let pts: Vec<(f64, f64)> = [0.70, 0.74, 0.78]
            .iter()
            .map(|&p: &f64| (p, 3.0 * (1.0 - p / phij).powi(-2)))
            .collect();
        let f = fit_phi_j(&pts).unwrap();
        assert!((f - phij).abs() < 1e-12, "{f}");
        assert_eq!(fit_phi_j(&pts[..1]), None);
        // A viscosity falling with φ has no divergence.
        assert_eq!(fit_phi_j(&[(0.7, 10.0), (0.8, 5.0)]), None);
    }
}
