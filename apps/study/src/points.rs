//! `points.csv`: one row per state point of a campaign, the numbers the paper's figures are
//! built from, each mean with its standard error from block averaging (frames are correlated)
//! and the effective number of independent frames behind it.

use crate::report::{find_sweeps, PointData};
use crate::stats::Stat;
use crate::sweep::{PointStatus, StatePoint, Sweep, SweepSettings};
use std::fmt::Write as _;
use std::path::Path;

/// A point whose run shear-jammed before any frame past the transient: a result (η_r
/// infinite), with no frames to average.
#[derive(Clone, Debug)]
pub struct JammedPoint {
    /// Its sweep's settings.
    pub settings: SweepSettings,
    /// The point.
    pub point: StatePoint,
    /// Where it jammed, as its marker says.
    pub note: String,
}

/// Every jammed point of every sweep under `dir` whose network was not analysed (no frame past
/// the transient); the others are rows of [`points_csv`]'s `points`.
pub fn jammed_points(dir: &Path) -> Vec<JammedPoint> {
    let mut out = Vec::new();
    for sd in find_sweeps(dir) {
        let Ok(sweep) = Sweep::open(&sd) else {
            continue;
        };
        for p in &sweep.manifest.points {
            if let (PointStatus::Jammed(note), false) = (sweep.status(p), sweep.has_network(p)) {
                out.push(JammedPoint {
                    settings: sweep.manifest.settings.clone(),
                    point: p.clone(),
                    note,
                });
            }
        }
    }
    out
}

/// The header of `points.csv`. `stress` is the simulator's σ̃; `stress_paper_scale` the same
/// on the sweep's `force_scale` (the paper's scale: `stress/2.8` for 2D `monolayer-depth`
/// sweeps, else equal), which is what the report's figures show.
pub const HEADER: &str = "dim,particles,phi,stress,stress_paper_scale,force_scale,strain,fidelity,outcome,eta_r,eta_r_err,\
frictional_fraction,frictional_fraction_err,tau0_per_n_open,tau0_per_n_open_err,\
tau0_per_n_periodic,tau0_per_n_periodic_err,tau1_per_n_open,tau1_per_n_open_err,\
tau1_per_n_periodic,tau1_per_n_periodic_err,frames,effective_frames_tau1,\
winding_loops_per_component,winding_rank,span_rank1,seed,simulator";

/// The fields that name a point and its run, up to the outcome.
fn state_fields(settings: &SweepSettings, p: &StatePoint) -> String {
    format!(
        "{},{},{},{},{},{},{},{}",
        p.dim,
        p.particles,
        p.phi,
        p.stress,
        settings.force_scale.scaled_stress(p.dim, p.stress),
        settings.force_scale.name(),
        settings.strain,
        settings.fidelity
    )
}

fn num(x: Option<f64>) -> String {
    x.filter(|v| !v.is_nan())
        .map_or(String::new(), |v| format!("{v}"))
}

/// Quotes a free-text field for CSV.
fn text(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// The table: finished points with their measurements, jammed points with η_r infinite and
/// nothing else measured; rows sorted by (dimension, N, φ, σ̃).
pub fn points_csv(points: &[PointData], jammed: &[JammedPoint]) -> String {
    let mut rows: Vec<(&StatePoint, String)> =
        points.iter().map(|p| (&p.point, finished_row(p))).collect();
    for j in jammed {
        let p = &j.point;
        let empty = ",".repeat(HEADER.split(',').count() - 11);
        rows.push((
            p,
            format!(
                "{},jammed,inf{empty}{},{}",
                state_fields(&j.settings, p),
                p.seed,
                text(&j.note)
            ),
        ));
    }
    rows.sort_by(|(a, _), (b, _)| {
        (a.dim, a.particles)
            .cmp(&(b.dim, b.particles))
            .then(a.phi.total_cmp(&b.phi))
            .then(a.stress.total_cmp(&b.stress))
    });
    let mut s = format!("{HEADER}\n");
    for (_, row) in rows {
        s.push_str(&row);
        s.push('\n');
    }
    s
}

fn finished_row(p: &PointData) -> String {
    let mut s = String::new();
    {
        let a = &p.averages;
        let both = |q: crate::network::Measure| {
            let (o, r) = (
                a.get(graph_persistence::Boundary::Open, q),
                a.get(graph_persistence::Boundary::Periodic, q),
            );
            format!(
                "{},{},{},{}",
                num(o.mean),
                num(o.sem),
                num(r.mean),
                num(r.sem)
            )
        };
        let ff: Stat = a.get(
            graph_persistence::Boundary::Periodic,
            crate::network::Measure::FrictionalFraction,
        );
        let rheo = a.rheology.as_ref();
        let tau1 = a.get(
            graph_persistence::Boundary::Periodic,
            crate::network::Measure::Tau1PerN,
        );
        let (outcome, eta, simulator) = match &p.jammed {
            Some(note) => (
                "jammed",
                "inf".to_string(),
                format!("{note}; network of the frames before it; {}", p.simulator),
            ),
            None => (
                "finished",
                num(rheo.and_then(|r| r.eta_r)),
                p.simulator.clone(),
            ),
        };
        let _ = writeln!(
            s,
            "{},{outcome},{eta},{},{},{},{},{},{},{},{},{},{},{},{}",
            state_fields(&p.settings, &p.point),
            num(rheo.and_then(|r| r.eta_r_err)),
            num(ff.mean),
            num(ff.sem),
            both(crate::network::Measure::Tau0PerN),
            both(crate::network::Measure::Tau1PerN),
            tau1.n,
            num(Some(tau1.effective_n())),
            num(a
                .get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::WindingLoopsPerComponent
                )
                .mean),
            num(a
                .get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::WindingRank
                )
                .mean),
            num(a
                .get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::SpanRank1
                )
                .mean),
            p.point.seed,
            text(&simulator),
        );
    }
    s.pop();
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_jammed_point_is_a_row_with_infinite_viscosity_and_nothing_else_measured() {
        let jammed = JammedPoint {
            settings: SweepSettings::default(),
            point: StatePoint {
                index: 3,
                dim: 3,
                phi: 0.57,
                stress: 100.0,
                particles: 500,
                seed: 4,
            },
            note: "jammed at strain 2.5".into(),
        };
        let table = points_csv(&[], &[jammed]);
        let mut lines = table.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(row.len(), header.len(), "{row:?}");
        let col = |name: &str| row[header.iter().position(|c| *c == name).unwrap()];
        assert_eq!(col("outcome"), "jammed");
        assert_eq!(col("eta_r"), "inf");
        assert_eq!(col("tau1_per_n_periodic"), "");
        assert_eq!(col("seed"), "4");
        assert_eq!(col("stress_paper_scale"), "100");
        assert_eq!(col("force_scale"), "area");
        assert_eq!(col("simulator"), "\"jammed at strain 2.5\"");
    }

    #[test]
    fn a_monolayer_depth_point_gives_its_stress_on_the_papers_scale_beside_the_simulators() {
        let settings = SweepSettings {
            force_scale: crate::convert::ForceScale::MonolayerDepth,
            ..Default::default()
        };
        for (simulator, paper) in [(0.28, "0.1"), (28.0, "10"), (280.0, "100")] {
            let jammed = JammedPoint {
                settings: settings.clone(),
                point: StatePoint {
                    index: 0,
                    dim: 2,
                    phi: 0.76,
                    stress: simulator,
                    particles: 2000,
                    seed: 1,
                },
                note: String::new(),
            };
            let table = points_csv(&[], &[jammed]);
            let mut lines = table.lines();
            let header: Vec<&str> = lines.next().unwrap().split(',').collect();
            let row: Vec<&str> = lines.next().unwrap().split(',').collect();
            let col = |name: &str| row[header.iter().position(|c| *c == name).unwrap()];
            assert_eq!(col("stress"), format!("{simulator}"));
            assert_eq!(col("stress_paper_scale"), paper);
            assert_eq!(col("force_scale"), "monolayer-depth");
        }
    }
}
