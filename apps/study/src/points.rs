//! `points.csv`: one row per state point of a campaign, the numbers the paper's figures are
//! built from, each mean with its standard error from block averaging (frames are correlated)
//! and the effective number of independent frames behind it.

use crate::report::PointData;
use crate::stats::Stat;
use std::fmt::Write as _;

/// The header of `points.csv`.
pub const HEADER: &str = "dim,particles,phi,stress,strain,fidelity,outcome,eta_r,eta_r_err,\
frictional_fraction,frictional_fraction_err,tau0_per_n_open,tau0_per_n_open_err,\
tau0_per_n_periodic,tau0_per_n_periodic_err,tau1_per_n_open,tau1_per_n_open_err,\
tau1_per_n_periodic,tau1_per_n_periodic_err,frames,effective_frames_tau1,\
winding_loops_per_component,winding_rank,span_rank1,seed,simulator";

fn num(x: Option<f64>) -> String {
    x.filter(|v| !v.is_nan())
        .map_or(String::new(), |v| format!("{v}"))
}

/// Quotes a free-text field for CSV.
fn text(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// How the point's run ended. Every point the report collects has finished its run.
fn outcome(_: &PointData) -> &'static str {
    "finished"
}

/// The table, points sorted by (dimension, N, φ, σ̃).
pub fn points_csv(points: &[PointData]) -> String {
    let mut sorted: Vec<&PointData> = points.iter().collect();
    sorted.sort_by(|a, b| {
        (a.point.dim, a.point.particles)
            .cmp(&(b.point.dim, b.point.particles))
            .then(a.point.phi.total_cmp(&b.point.phi))
            .then(a.point.stress.total_cmp(&b.point.stress))
    });
    let mut s = format!("{HEADER}\n");
    for p in sorted {
        let a = &p.averages;
        let both = |q: &str| {
            let (o, r) = (a.get("open", q), a.get("periodic", q));
            format!(
                "{},{},{},{}",
                num(o.mean),
                num(o.sem),
                num(r.mean),
                num(r.sem)
            )
        };
        let ff: Stat = a.get("periodic", "frictional_fraction");
        let rheo = a.rheology.as_ref();
        let tau1 = a.get("periodic", "tau1_per_n");
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            p.point.dim,
            p.point.particles,
            p.point.phi,
            p.point.stress,
            p.settings.strain,
            p.settings.fidelity,
            outcome(p),
            num(rheo.and_then(|r| r.eta_r)),
            num(rheo.and_then(|r| r.eta_r_err)),
            num(ff.mean),
            num(ff.sem),
            both("tau0_per_n"),
            both("tau1_per_n"),
            tau1.n,
            num(Some(tau1.effective_n())),
            num(a.get("periodic", "winding_loops_per_component").mean),
            num(a.get("periodic", "winding_rank").mean),
            num(a.get("periodic", "span_rank1").mean),
            p.point.seed,
            text(&p.simulator),
        );
    }
    s
}
