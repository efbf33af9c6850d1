//! `study tradeoff`: what each simulator setting costs and what it buys.
//!
//! For each stress, every variant (a fidelity level, a step-size bound `disp_max`, a contact
//! stiffness) runs the same scene from the same seed; the cost is wall time per unit strain,
//! the accuracy is the error of η_r and of τ1/N (the loop total persistence of the frictional
//! network, periodic quotient) against the reference variant (`full` at `disp_max = 10⁻³`).
//! The frame → network conversion lives in the study, which is why this command is here and
//! not in the simulator.
//!
//! Layout: `DIR/<stress>/<variant>/sim` (the run; its checkpoint carries the wall time over
//! all the calls that ran it), `.../network` (its persistence); `DIR/tradeoff.csv` and
//! `DIR/tradeoff.md` are rewritten at the end. Re-running continues: a finished variant is not
//! redone, a killed one is resumed, and a variant that fails is reported and the others go on.

use crate::network::{run_network, NetworkOptions};
use crate::stats::Stat;
use anyhow::Context;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use suspension::error::one_line;

/// One setting to measure.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// Folder name and table label.
    pub name: String,
    /// Fidelity level.
    pub fidelity: suspension::Fidelity,
    /// Largest non-affine displacement per step (units of a).
    pub disp_max: f64,
    /// Multiplier of the default `kn_per_stress`.
    pub kn_factor: f64,
    /// Contact springs integrated implicitly (the step then limited by `disp_max` only).
    pub implicit_springs: bool,
}

/// The scene the variants share.
#[derive(Clone, Debug)]
pub struct Scene {
    /// 2 or 3.
    pub dim: usize,
    /// Particles.
    pub particles: usize,
    /// Area (2D) or volume (3D) fraction.
    pub phi: f64,
    /// Imposed stresses σ̃.
    pub stresses: Vec<f64>,
    /// Strain of each run.
    pub strain: f64,
    /// Strain between frames.
    pub frame_every: f64,
    /// Strain dropped from the averages.
    pub transient: f64,
    /// Seed (the same for every variant).
    pub seed: u64,
}

/// The reference variant's name.
pub const REFERENCE: &str = "full-d1e-3";

/// The default variants: the reference, the cheaper fidelity levels, larger steps, a
/// softer and a stiffer contact, and implicit springs at three step bounds.
pub fn default_variants() -> Vec<Variant> {
    use suspension::Fidelity::*;
    let v = |name: &str, fidelity, disp_max, kn_factor| Variant {
        name: name.into(),
        fidelity,
        disp_max,
        kn_factor,
        implicit_springs: false,
    };
    let implicit = |name: &str, disp_max| Variant {
        implicit_springs: true,
        ..v(name, Full, disp_max, 1.0)
    };
    vec![
        v(REFERENCE, Full, 1e-3, 1.0),
        v("normal-d1e-3", Normal, 1e-3, 1.0),
        v("drag-d1e-3", Drag, 1e-3, 1.0),
        v("full-d3e-3", Full, 3e-3, 1.0),
        v("full-d1e-2", Full, 1e-2, 1.0),
        v("full-d1e-3-kn0.5", Full, 1e-3, 0.5),
        v("full-d1e-3-kn2", Full, 1e-3, 2.0),
        implicit("full-d1e-3-implicit", 1e-3),
        implicit("full-d3e-3-implicit", 3e-3),
        implicit("full-d1e-2-implicit", 1e-2),
    ]
}

/// What one variant measured.
#[derive(Clone, Debug, Default)]
pub struct Measured {
    /// Wall seconds per unit strain.
    pub seconds_per_strain: f64,
    /// Time steps per unit strain.
    pub steps_per_strain: f64,
    /// Relative viscosity after the transient.
    pub eta_r: f64,
    /// τ1/N after the transient, periodic quotient (mean ± std over frames).
    pub tau1_per_n: Stat,
    /// Mean overlap (units of a).
    pub mean_overlap: f64,
}

/// One row of the table.
#[derive(Clone, Debug)]
pub struct Row {
    /// Imposed stress.
    pub stress: f64,
    /// The variant.
    pub variant: Variant,
    /// Its measurements, or why it has none (the error and its causes, as the table shows it).
    pub outcome: Result<Measured, String>,
}

/// Frames between checkpoints of a variant's run.
pub const CHECKPOINT_FRAMES: usize = 10;

/// The configuration of one variant at one stress.
pub fn variant_config(
    scene: &Scene,
    stress: f64,
    v: &Variant,
) -> anyhow::Result<suspension::Config> {
    let base = suspension::Config::default();
    let config = suspension::Config {
        dim: scene.dim,
        particles: scene.particles,
        phi: scene.phi,
        stress: Some(stress),
        rate: None,
        strain: scene.strain,
        frame_every: scene.frame_every,
        seed: scene.seed,
        fidelity: v.fidelity,
        disp_max: Some(v.disp_max),
        kn_per_stress: base.kn_per_stress * v.kn_factor,
        implicit_springs: v.implicit_springs,
        transient: scene.transient,
        // A checkpoint every 10 frames (0.2 strain at the default frame spacing), so that a
        // killed variant resumes close to where it stopped rather than at its last whole
        // strain unit: a 3D reference at σ̃ = 10 takes half an hour per strain.
        frames_per_chunk: CHECKPOINT_FRAMES,
        // Every variant of this table is a first-order step.
        integrator: suspension::Integrator::Euler,
        ..base
    };
    config.validate()?;
    Ok(config)
}

fn stress_dir(out: &Path, stress: f64) -> PathBuf {
    out.join(format!("stress-{stress}"))
}

/// Runs (or resumes, or skips when finished) one variant and measures it.
fn run_variant(scene: &Scene, stress: f64, v: &Variant, dir: &Path) -> anyhow::Result<Measured> {
    let config = variant_config(scene, stress, v)?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let sim = suspension::folder::RunFolder::new(dir.join(crate::sweep::RUN_SUBDIR));
    let summary = sim.run_or_resume(&config, &suspension::RunOptions::default())?;
    anyhow::ensure!(
        summary.outcome != suspension::RunOutcome::Jammed,
        "jammed at strain {} (η_r infinite): no steady state to compare",
        summary.strain
    );
    anyhow::ensure!(
        summary.finished,
        "stopped at strain {} before the end",
        summary.strain
    );
    let wall = summary.wall_seconds;
    let averages = run_network(
        sim.path(),
        &dir.join("network"),
        &NetworkOptions {
            transient: scene.transient,
            progress: false,
            ..NetworkOptions::default()
        },
    )?;
    Ok(Measured {
        seconds_per_strain: wall / scene.strain,
        steps_per_strain: summary.steps as f64 / scene.strain,
        eta_r: summary.viscosity,
        tau1_per_n: averages.get(
            graph_persistence::Boundary::Periodic,
            crate::network::Measure::Tau1PerN,
        ),
        mean_overlap: summary.mean_overlap,
    })
}

/// Runs every variant at every stress, one at a time (timings are not disturbed by a
/// neighbour), rewriting `tradeoff.csv` and `tradeoff.md` after each. `log` receives one line per
/// variant as it ends.
pub fn run_tradeoff(
    scene: &Scene,
    variants: &[Variant],
    out: &Path,
    log: &mut dyn FnMut(&str),
) -> anyhow::Result<Vec<Row>> {
    anyhow::ensure!(
        variants.iter().any(|v| v.name == REFERENCE),
        "the variants must include the reference `{REFERENCE}`"
    );
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut rows = Vec::new();
    for &stress in &scene.stresses {
        for v in variants {
            let dir = stress_dir(out, stress).join(&v.name);
            let outcome = run_variant(scene, stress, v, &dir).map_err(|e| one_line(e.as_ref()));
            log(&match &outcome {
                Ok(m) => format!(
                    "σ̃ = {stress} {}: {:.1} s/strain, η_r = {:.3}, τ1/N = {}",
                    v.name,
                    m.seconds_per_strain,
                    m.eta_r,
                    m.tau1_per_n.show(4)
                ),
                Err(e) => format!("σ̃ = {stress} {}: failed: {e}", v.name),
            });
            rows.push(Row {
                stress,
                variant: v.clone(),
                outcome,
            });
            // Rewritten after every variant: a long run killed part-way still has its table.
            let (csv, md) = tables(scene, &rows);
            for (name, text) in [("tradeoff.csv", csv), ("tradeoff.md", md)] {
                let path = out.join(name);
                crate::network::write_atomic(&path, text.as_bytes())
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
        }
    }
    Ok(rows)
}

/// Relative error in percent against the reference value.
fn error_percent(value: f64, reference: f64) -> f64 {
    100.0 * (value - reference) / reference
}

/// The CSV and Markdown tables of the rows.
pub fn tables(scene: &Scene, rows: &[Row]) -> (String, String) {
    let mut csv = String::from(
        "stress,variant,fidelity,disp_max,kn_factor,springs,seconds_per_strain,steps_per_strain,\
         eta_r,eta_r_error_percent,tau1_per_n,tau1_per_n_std,tau1_error_percent,mean_overlap,error\n",
    );
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Speed/accuracy trade: {}D, N = {}, φ = {}, {} strain units (the first {} dropped), \
         seed {}; errors against `{REFERENCE}` at the same stress; τ1/N on the periodic \
         quotient.\n",
        scene.dim, scene.particles, scene.phi, scene.strain, scene.transient, scene.seed
    );
    md.push_str(
        "| σ̃ | variant | fidelity | disp_max | k_n × | springs | s/strain | steps/strain | η_r | η_r error | τ1/N | τ1/N error |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let reference = rows
            .iter()
            .find(|q| q.stress == r.stress && q.variant.name == REFERENCE)
            .and_then(|q| q.outcome.as_ref().ok());
        let v = &r.variant;
        let key = [
            r.stress.to_string(),
            v.name.clone(),
            v.fidelity.as_str().to_string(),
            v.disp_max.to_string(),
            v.kn_factor.to_string(),
            if v.implicit_springs {
                "implicit"
            } else {
                "explicit"
            }
            .to_string(),
        ];
        let _ = write!(csv, "{},", key.join(","));
        let _ = write!(md, "| {} |", key.join(" | "));
        match &r.outcome {
            Ok(m) => {
                let (e_eta, e_tau) = reference.map_or((f64::NAN, f64::NAN), |q| {
                    (
                        error_percent(m.eta_r, q.eta_r),
                        error_percent(m.tau1_per_n.m(), q.tau1_per_n.m()),
                    )
                });
                let numbers = [
                    m.seconds_per_strain,
                    m.steps_per_strain,
                    m.eta_r,
                    e_eta,
                    m.tau1_per_n.m(),
                    m.tau1_per_n.s(),
                    e_tau,
                    m.mean_overlap,
                ];
                let numbers: Vec<String> = numbers.iter().map(f64::to_string).collect();
                let _ = writeln!(csv, "{},", numbers.join(","));
                let pct = |x: f64| {
                    if x.is_finite() {
                        format!("{x:+.1} %")
                    } else {
                        "–".into()
                    }
                };
                let _ = writeln!(
                    md,
                    " {:.1} | {:.0} | {:.3} | {} | {} | {} |",
                    m.seconds_per_strain,
                    m.steps_per_strain,
                    m.eta_r,
                    pct(e_eta),
                    m.tau1_per_n.show(4),
                    pct(e_tau)
                );
            }
            Err(e) => {
                let one_line = e.lines().next().unwrap_or("").replace(',', ";");
                let _ = writeln!(csv, ",,,,,,,,{one_line}");
                let _ = writeln!(md, " failed: {} | | | | | |", one_line.replace('|', "/"));
            }
        }
    }
    (csv, md)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        Scene {
            dim: 2,
            particles: 40,
            phi: 0.7,
            stresses: vec![1.0],
            strain: 0.5,
            frame_every: 0.05,
            transient: 0.0,
            seed: 3,
        }
    }

    #[test]
    fn variants_change_only_what_they_name() {
        let s = scene();
        let vs = default_variants();
        let reference = variant_config(&s, 2.0, &vs[0]).unwrap();
        let stiff =
            variant_config(&s, 2.0, vs.iter().find(|v| v.kn_factor == 2.0).unwrap()).unwrap();
        assert_eq!(stiff.kn_per_stress, 2.0 * reference.kn_per_stress);
        assert_eq!(
            (stiff.disp_max, stiff.fidelity),
            (reference.disp_max, reference.fidelity)
        );
        let coarse =
            variant_config(&s, 2.0, vs.iter().find(|v| v.disp_max == 1e-2).unwrap()).unwrap();
        assert_eq!(coarse.disp_max, Some(1e-2));
        assert_eq!(coarse.seed, reference.seed);
        assert_eq!(reference.stress, Some(2.0));
        assert!(!reference.implicit_springs && !stiff.implicit_springs);
        let implicit = variant_config(
            &s,
            2.0,
            vs.iter().find(|v| v.name == "full-d1e-3-implicit").unwrap(),
        )
        .unwrap();
        assert_eq!(
            suspension::Config {
                implicit_springs: false,
                ..implicit
            },
            reference
        );
    }

    #[test]
    fn table_errors_are_against_the_reference_and_failures_are_rows() {
        let s = scene();
        let vs = default_variants();
        let m = |eta: f64, tau: f64| Measured {
            seconds_per_strain: 10.0,
            steps_per_strain: 1000.0,
            eta_r: eta,
            tau1_per_n: Stat::of([tau, tau]),
            mean_overlap: 0.01,
        };
        let rows = vec![
            Row {
                stress: 1.0,
                variant: vs[0].clone(),
                outcome: Ok(m(100.0, 0.2)),
            },
            Row {
                stress: 1.0,
                variant: vs[2].clone(),
                outcome: Ok(m(50.0, 0.25)),
            },
            Row {
                stress: 1.0,
                variant: vs[1].clone(),
                outcome: Err("fidelity normal is not built, yet".into()),
            },
        ];
        let (csv, md) = tables(&s, &rows);
        assert!(md.contains("| -50.0 % |"), "{md}");
        assert!(md.contains("| +25.0 % |"), "{md}");
        assert!(
            md.contains("failed: fidelity normal is not built; yet"),
            "{md}"
        );
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 4);
        let cols = lines[0].split(',').count();
        assert!(lines.iter().all(|l| l.split(',').count() == cols), "{csv}");
    }

    #[test]
    fn a_tiny_tradeoff_runs_and_a_rerun_does_not_redo_finished_variants() {
        let dir = tempfile::tempdir().unwrap();
        let s = scene();
        let vs: Vec<Variant> = default_variants()
            .into_iter()
            .filter(|v| v.name == REFERENCE || v.fidelity == suspension::Fidelity::Drag)
            .collect();
        let mut lines = Vec::new();
        let rows = run_tradeoff(&s, &vs, dir.path(), &mut |l| lines.push(l.to_string())).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(lines.len(), 2);
        let drag = rows
            .iter()
            .find(|r| r.variant.name == "drag-d1e-3")
            .unwrap();
        let m = drag.outcome.as_ref().expect("the drag level runs");
        assert!(m.seconds_per_strain > 0.0 && m.steps_per_strain > 0.0 && m.eta_r > 1.0);
        // The rerun finds the run finished: same steps, the wall time recorded the first time.
        let again = run_tradeoff(&s, &vs, dir.path(), &mut |_| {}).unwrap();
        let m2 = again
            .iter()
            .find(|r| r.variant.name == "drag-d1e-3")
            .and_then(|r| r.outcome.as_ref().ok())
            .unwrap();
        assert_eq!(m2.steps_per_strain, m.steps_per_strain);
        assert_eq!(
            m2.seconds_per_strain, m.seconds_per_strain,
            "rerun redid the run"
        );
        assert!(dir.path().join("tradeoff.md").is_file());
    }
}
