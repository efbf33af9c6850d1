//! Figures 4, 5, 6 and 8: total persistence against σ̃, diagram densities, Betti curves per
//! particle and the spanning thresholds.

use super::*;
use crate::network::Measure;
use graph_persistence::Boundary;

// ---------------------------------------------------------------- figure 4

pub(super) fn fig4_total_persistence(
    points: &[PointData],
    out: &Path,
) -> anyhow::Result<Vec<FigureEntry>> {
    let gs = main_groups(points);
    let mut charts = Vec::new();
    let mut any = false;
    for dim in [2usize, 3] {
        for (q, sym) in [(Measure::Tau0, "τ0"), (Measure::Tau1, "τ1")] {
            let mut series = Vec::new();
            for (c, (k, v)) in gs.iter().filter(|(k, _)| k.0 == dim).enumerate() {
                for (boundary, dashed) in [(Boundary::Periodic, false), (Boundary::Open, true)] {
                    let b = crate::analysis::boundary_name(boundary);
                    series.push(stat_series(
                        format!("{} ({b})", group_label(k)),
                        c,
                        v,
                        |p| p.stress(),
                        |p| p.averages.get(boundary, q),
                        dashed,
                    ));
                }
            }
            any |= !series.is_empty();
            charts.push(Chart {
                title: format!("{dim}D: {sym} vs σ̃"),
                x_label: "imposed stress σ̃".into(),
                y_label: format!("total persistence {sym} (mean ± standard error)"),
                log_x: true,
                series,
                empty_note: format!("no {dim}D state points in this report's data"),
                ..Default::default()
            });
        }
    }
    if !any {
        anyhow::bail!("no state points");
    }
    let fig = Panels {
        title:
            "Total persistence of the frictional network (solid: periodic quotient, dashed: open)"
                .into(),
        grid: (2, 2),
        panel_size: (700, 520),
        charts,
    };
    saved(&fig, out, "fig4_total_persistence")?;
    let used: Vec<&PointData> = gs.iter().flat_map(|(_, v)| v.iter().copied()).collect();
    Ok(vec![entry(
        "4",
        "fig4_total_persistence",
        format!(
            "τ0 and τ1 (Σ|death − birth|, floor F = 0) against σ̃, one curve per (φ, N), 2D (top) and 3D \
             (bottom); mean ± standard error (block averaging over the correlated frames); solid: periodic \
             quotient, dashed: open convention (the paper's). {}",
            provenance(&used)
        ),
    )])
}

// ---------------------------------------------------------------- figure 5

type DensityPanel = (String, Vec<(f64, f64)>, usize);

struct DensityFigure {
    title: String,
    /// (label, density points, number of frames) per panel.
    panels: Vec<DensityPanel>,
    hi: f64,
}

impl Figure for DensityFigure {
    fn size(&self) -> (u32, u32) {
        let cols = self.panels.len().min(4) as u32;
        let rows = self.panels.len().div_ceil(4) as u32;
        (cols * 430, rows * 430 + 40)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = root
            .titled(&txt(&self.title), ("sans-serif", 20))
            .or_plot()?;
        let cols = self.panels.len().min(4);
        let rows = self.panels.len().div_ceil(4);
        let bins = 40usize;
        let hi = self.hi;
        let w = hi / bins as f64;
        for (cell, (title, pts, ess)) in area.split_evenly((rows, cols)).iter().zip(&self.panels) {
            let mut h = vec![0usize; bins * bins];
            for &(b, d) in pts {
                let (i, j) = ((b / w) as usize, (d / w) as usize);
                if i < bins && j < bins {
                    h[j * bins + i] += 1;
                }
            }
            let max = h.iter().copied().max().unwrap_or(0).max(1) as f64;
            let mut chart = ChartBuilder::on(cell)
                .caption(
                    txt(&format!(
                        "{title} ({} points, {ess} essential not shown)",
                        pts.len()
                    )),
                    ("sans-serif", 14),
                )
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(44)
                .build_cartesian_2d(0.0..hi, 0.0..hi)
                .or_plot()?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("birth F")
                .y_desc("death F")
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 13))
                .draw()
                .or_plot()?;
            chart
                .draw_series(h.iter().enumerate().filter(|(_, &c)| c > 0).map(|(k, &c)| {
                    let (i, j) = (k % bins, k / bins);
                    let t = (c as f64).ln_1p() / max.ln_1p();
                    Rectangle::new(
                        [
                            (i as f64 * w, j as f64 * w),
                            ((i + 1) as f64 * w, (j + 1) as f64 * w),
                        ],
                        density_color(0.1 + 0.9 * t).filled(),
                    )
                }))
                .or_plot()?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(0.0, 0.0), (hi, hi)],
                    BLACK.stroke_width(1),
                )))
                .or_plot()?;
        }
        Ok(())
    }
}

pub(super) fn fig5_densities(points: &[PointData], out: &Path) -> anyhow::Result<Vec<FigureEntry>> {
    let (key, group) =
        pick_drawn_group(points).ok_or_else(|| anyhow::anyhow!("no complete state point"))?;
    let mut panels = Vec::new();
    let mut hi: f64 = 0.0;
    // A point archived without its diagrams keeps its averages but cannot be drawn: the figure
    // draws the others and its caption names what it left out.
    let mut unread = Vec::new();
    let mut drawn = Vec::new();
    for &p in &group {
        let path = p.network().join(files::DIAGRAMS);
        if !path.exists() {
            unread.push(format!("σ̃ = {} (its diagrams were not kept)", p.stress()));
            continue;
        }
        drawn.push(p);
        let recs = read_diagrams(&path)?;
        let mut pts = Vec::new();
        let mut ess = 0;
        for r in recs
            .iter()
            .filter(|r| r.boundary == "periodic" && r.strain >= p.settings.transient)
        {
            if let Some(d) = r.diagrams.first() {
                for q in &d.pairs {
                    match q.death() {
                        Some(de) => {
                            hi = hi.max(q.birth);
                            pts.push((q.birth, de));
                        }
                        None => ess += 1,
                    }
                }
            }
        }
        panels.push((format!("σ̃ = {}", p.stress()), pts, ess));
    }
    if drawn.is_empty() {
        anyhow::bail!(
            "no point of {} has its diagrams in this folder.{}",
            group_label(&key),
            super::network::left_out(&unread)
        );
    }
    if panels.iter().all(|p| p.1.is_empty()) {
        anyhow::bail!("no finite β0 points after the transient");
    }
    let fig = DensityFigure {
        title: format!(
            "Superposed β0 persistence diagrams, {} (periodic; colour: log count)",
            group_label(&key)
        ),
        panels,
        hi: (hi * 1.05).max(1.0),
    };
    saved(&fig, out, "fig5_beta0_densities")?;
    let phi_note = if key.1 == OrderedFloat(0.79) {
        String::new()
    } else {
        format!(" The paper shows φ_A = 0.79; these data have φ_A = {} (the 2D φ with the most stresses).", key.1)
    };
    Ok(vec![entry(
        "5",
        "fig5_beta0_densities",
        format!(
            "Densities (40 × 40 bins, colour ∝ log(1 + count)) of the superposed β0 diagrams over all frames \
             after the transient, periodic quotient, one panel per σ̃; essential classes are counted in the \
             panel titles but not drawn.{phi_note}{} {}",
            super::network::left_out(&unread),
            provenance(&drawn)
        ),
    )])
}

// ---------------------------------------------------------------- figure 6

pub(super) fn fig6_betti_curves(
    points: &[PointData],
    out: &Path,
) -> anyhow::Result<Vec<FigureEntry>> {
    let gs = main_groups(points);
    let mut charts = Vec::new();
    let mut used = Vec::new();
    for dim in [2usize, 3] {
        // One (φ, N) per dimension: the one with most stresses.
        let best = gs
            .iter()
            .filter(|(k, _)| k.0 == dim)
            .max_by_key(|(_, v)| v.len());
        for d in 0..2 {
            let mut series = Vec::new();
            let mut title = format!("{dim}D: β{d}/N");
            if let Some((k, v)) = best {
                title = format!("{}: β{d}(F)/N", group_label(k));
                for (c, p) in v.iter().enumerate() {
                    let Ok(rows) = read_betti_mean(&p.network().join(files::BETTI_MEAN)) else {
                        continue;
                    };
                    used.push(*p);
                    series.push(Series {
                        label: format!("σ̃ = {}", p.stress()),
                        points: rows
                            .iter()
                            .filter(|r| r.boundary == "periodic")
                            .map(|r| (r.f, if d == 0 { r.beta0_per_n } else { r.beta1_per_n }))
                            .collect(),
                        color: c,
                        line: true,
                        ..Default::default()
                    });
                }
            }
            charts.push(Chart {
                title,
                x_label: "threshold F = f_n/σ̃".into(),
                y_label: format!("⟨β{d}⟩/N"),
                series,
                empty_note: format!("no {dim}D state points in this report's data"),
                ..Default::default()
            });
        }
    }
    if used.is_empty() {
        anyhow::bail!("no mean Betti curves (betti_mean.csv)");
    }
    let fig = Panels {
        title: "Mean Betti curves per particle after the transient (periodic quotient)".into(),
        grid: (2, 2),
        panel_size: (700, 500),
        charts,
    };
    saved(&fig, out, "fig6_betti_curves")?;
    Ok(vec![entry(
        "6",
        "fig6_betti_curves",
        format!(
            "⟨β0(F)⟩/N and ⟨β1(F)⟩/N on the fixed grid F = 0, 0.05, …, 8 for several σ̃, 2D (top) and 3D \
             (bottom), periodic quotient (the open convention's curves are in each point's betti_mean.csv). \
             β0 counts the components of the frictional network at threshold F as the library counts them: a \
             particle enters with its first contact. {}",
            provenance(&used)
        ),
    )])
}

// ---------------------------------------------------------------- figure 8

pub(super) fn fig8_spanning(points: &[PointData], out: &Path) -> anyhow::Result<Vec<FigureEntry>> {
    let gs = main_groups(points);
    let mut thr = Vec::new();
    let mut frac = Vec::new();
    for (c, (k, v)) in gs.iter().enumerate() {
        let ranks = if k.0 == 2 { 2 } else { 3 };
        for r in 1..=ranks {
            let name = Measure::SPAN_RANK[r - 1];
            let dashed = r > 1;
            thr.push(stat_series(
                format!("{} rank {r}", group_label(k)),
                c,
                v,
                |p| p.stress(),
                |p| p.averages.get(Boundary::Periodic, name),
                dashed,
            ));
            frac.push(Series {
                label: format!("{} rank {r}", group_label(k)),
                points: v
                    .iter()
                    .map(|p| {
                        let f = p
                            .averages
                            .convention(graph_persistence::Boundary::Periodic)
                            .and_then(|c| c.spanning_fraction.get(&name).copied())
                            .unwrap_or(f64::NAN);
                        (p.stress(), f)
                    })
                    .collect(),
                color: c,
                line: true,
                markers: true,
                dashed,
                ..Default::default()
            });
        }
    }
    let fig = Panels {
        title: "Percolation of the frictional network on the torus (periodic quotient)".into(),
        grid: (1, 2),
        panel_size: (720, 540),
        charts: vec![
            Chart {
                title: "Spanning threshold: F at which the windings first reach rank k".into(),
                x_label: "imposed stress σ̃".into(),
                y_label: "spanning threshold F_k (mean ± s.e., spanning frames)".into(),
                log_x: true,
                series: thr,
                ..Default::default()
            },
            Chart {
                title: "Fraction of frames that span (rank k above the floor F = 0)".into(),
                x_label: "imposed stress σ̃".into(),
                y_label: "fraction of frames".into(),
                log_x: true,
                series: frac,
                y_range: Some((-0.05, 1.05)),
                ..Default::default()
            },
        ],
    };
    saved(&fig, out, "fig8_spanning")?;
    let used: Vec<&PointData> = gs.iter().flat_map(|(_, v)| v.iter().copied()).collect();
    Ok(vec![entry(
        "8",
        "fig8_spanning",
        format!(
            "New (periodic quotient): the threshold F at which the frictional network's winding vectors first \
             span a lattice of rank k (rank 1: the network first wraps around the box in some direction; rank \
             d: in every direction), mean ± standard error over the frames that reach it (left), and the fraction of \
             frames that reach it at all above F = 0 (right). {}",
            provenance(&used)
        ),
    )])
}
