//! `report.md`: the figures with their captions, the missing list and the notes.

use super::*;

// ---------------------------------------------------------------- markdown

pub(super) fn write_markdown(
    rep: &ReportSummary,
    points: &[PointData],
    dir: &Path,
) -> Result<(), ReportError> {
    let mut s = String::from("# Study report: force-network topology vs rheology\n\n");
    let _ = writeln!(
        s,
        "Made by `study report {}` (study {}).\n",
        dir.display(),
        env!("CARGO_PKG_VERSION")
    );
    let mut sims: Vec<String> = points.iter().map(|p| p.simulator.clone()).collect();
    sims.sort();
    sims.dedup();
    let _ = writeln!(
        s,
        "- **Fidelity / simulator**: {}",
        if sims.is_empty() {
            "–".into()
        } else {
            sims.join("; ")
        }
    );
    let mut trans: Vec<String> = points
        .iter()
        .map(|p| format!("{}", p.settings.transient))
        .collect();
    trans.sort();
    trans.dedup();
    let _ = writeln!(
        s,
        "- **Transient**: frames with strain below {} are dropped from every average.",
        if trans.is_empty() {
            "1".into()
        } else {
            trans.join(" / ")
        }
    );
    let _ = writeln!(s, "- **Normalisation**: {NORMALISATION}.");
    let _ = writeln!(
        s,
        "- **Conventions**: `open` leaves out the contacts that cross the periodic boundary (as the paper \
         did); `periodic` computes on the torus (the library's quotient): loops carry winding vectors."
    );
    let _ = writeln!(s, "- **State points**: {} complete.\n", points.len());
    if !points.is_empty() {
        s.push_str("Means ± standard errors (block averaging over the correlated frames).\n\n");
        s.push_str("| d | φ | N | σ̃ | frames averaged | η_r | τ0 (periodic) | τ1 (periodic) | τ1 (open) |\n|---|---|---|---|---|---|---|---|---|\n");
        let mut ps: Vec<&PointData> = points.iter().collect();
        ps.sort_by(|a, b| {
            (a.point.dim, a.n())
                .cmp(&(b.point.dim, b.n()))
                .then(a.point.phi.total_cmp(&b.point.phi))
                .then(a.point.stress.total_cmp(&b.point.stress))
        });
        for p in ps {
            let a = &p.averages;
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                p.point.dim,
                p.point.phi,
                p.n(),
                p.stress(),
                a.convention(graph_persistence::Boundary::Periodic)
                    .map_or(0, |c| c.frames),
                a.rheology
                    .as_ref()
                    .map_or("–".into(), |r| match (r.eta_r, r.eta_r_err) {
                        (Some(e), Some(err)) => format!("{e:.2} ± {err:.2}"),
                        (Some(e), None) => format!("{e:.2}"),
                        _ => "–".into(),
                    }),
                a.get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::Tau0
                )
                .show_error(2),
                a.get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::Tau1
                )
                .show_error(2),
                a.get(
                    graph_persistence::Boundary::Open,
                    crate::network::Measure::Tau1
                )
                .show_error(2),
            );
        }
        s.push('\n');
    }
    for f in &rep.figures {
        let _ = writeln!(
            s,
            "## Figure {}\n\n![Figure {}]({}.png)\n\n{} (files: `{}.png`, `{}.svg`)\n",
            f.number, f.number, f.stem, f.caption, f.stem, f.stem
        );
    }
    if !rep.missing.is_empty() {
        s.push_str("## Missing figures\n\n");
        for m in &rep.missing {
            let _ = writeln!(s, "- {m}");
        }
        s.push('\n');
    }
    if !rep.notes.is_empty() {
        s.push_str("## Notes\n\n");
        for m in &rep.notes {
            let _ = writeln!(s, "- {m}");
        }
    }
    let path = rep.dir.join("report.md");
    crate::network::write_atomic(&path, s.as_bytes()).map_err(|e| ReportError::Io {
        path,
        message: e.to_string(),
    })
}
