//! Figures 2 and 3: snapshots of the frictional network, and one frame's filtration.

use super::*;

// ---------------------------------------------------------------- figures 2 and 3

/// A drawn network panel.
struct NetPanel {
    title: String,
    frame: Frame,
    /// Draw only frictional contacts with F ≥ threshold (the filtration view).
    threshold: Option<f64>,
    /// What multiplies `f_n/σ̃` to give F (the sweep's force scale).
    force_factor: f64,
}

struct NetworkFigure {
    title: String,
    grid: (usize, usize),
    panel: u32,
    panels: Vec<NetPanel>,
    legend: String,
}

/// Clip segment a→b to the rectangle [0, lx] × [0, ly] (Liang–Barsky).
pub(super) fn clip(
    a: (f64, f64),
    b: (f64, f64),
    lx: f64,
    ly: f64,
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [(-dx, a.0), (dx, lx - a.0), (-dy, a.1), (dy, ly - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

fn draw_network<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &NetPanel,
) -> Result<(), PlotError> {
    let f = &p.frame;
    let [lx, ly, lz] = f.box_lengths;
    // A 3D frame is drawn projected on the flow–gradient (x–y) plane: its spheres faint and
    // its lubrication pairs left out, or the contacts would be lost among them.
    let flat = f.dim == 2;
    let mut chart = ChartBuilder::on(area)
        .caption(txt(&p.title), ("sans-serif", 17))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..lx, 0.0..ly)
        .or_plot()?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x/a")
        .y_desc("y/a")
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .x_labels(5)
        .y_labels(5)
        .draw()
        .or_plot()?;
    let grey = if flat {
        RGBColor(175, 175, 175)
    } else {
        RGBColor(222, 222, 222)
    };
    chart
        .draw_series(f.positions.iter().zip(&f.radii).map(|(x, &r)| {
            let pts: Vec<(f64, f64)> = (0..=20)
                .map(|k| {
                    let t = k as f64 / 20.0 * std::f64::consts::TAU;
                    (x[0] + r * t.cos(), x[1] + r * t.sin())
                })
                .collect();
            PathElement::new(pts, grey.stroke_width(1))
        }))
        .or_plot()?;
    let bx = if flat {
        PeriodicBox::new_2d(lx, ly)
    } else {
        PeriodicBox::new_3d(lx, ly, lz)
    }
    .and_then(|b| b.with_shear_offset(f.shear_offset))
    .map_err(|e| PlotError::Draw(e.to_string()))?;
    let order = |k: InteractionKind| match k {
        InteractionKind::Lubrication => 0,
        InteractionKind::Frictionless => 1,
        InteractionKind::Frictional => 2,
    };
    let mut inter: Vec<_> = f.interactions.iter().collect();
    inter.sort_by_key(|i| order(i.kind));
    let mut segs = Vec::new();
    for it in inter {
        if !flat && it.kind == InteractionKind::Lubrication {
            continue;
        }
        let fval = p.force_factor * it.fn_total / f.stress;
        if let Some(t) = p.threshold {
            if it.kind != InteractionKind::Frictional || fval < t {
                continue;
            }
        }
        let (color, width) = match it.kind {
            InteractionKind::Lubrication => (RGBColor(70, 110, 230), 1),
            InteractionKind::Frictionless => (
                RGBColor(30, 160, 60),
                (1.5 * fval).round().clamp(1.0, 8.0) as u32,
            ),
            InteractionKind::Frictional => (
                RGBColor(215, 25, 28),
                (1.5 * fval).round().clamp(1.0, 8.0) as u32,
            ),
        };
        let (xi, xj) = (f.positions[it.i], f.positions[it.j]);
        let t = bx.translation(it.shift);
        let r = [xj[0] + t[0] - xi[0], xj[1] + t[1] - xi[1]];
        for (a, b) in [
            ((xi[0], xi[1]), (xi[0] + r[0], xi[1] + r[1])),
            ((xj[0], xj[1]), (xj[0] - r[0], xj[1] - r[1])),
        ] {
            if it.shift == [0; 3] && a.0 != xi[0] {
                continue; // inside the box one segment is enough
            }
            if let Some((c, d)) = clip(a, b, lx, ly) {
                segs.push(PathElement::new(vec![c, d], color.stroke_width(width)));
            }
        }
    }
    chart.draw_series(segs).or_plot()?;
    Ok(())
}

impl Figure for NetworkFigure {
    fn size(&self) -> (u32, u32) {
        (
            self.panel * self.grid.1 as u32,
            self.panel * self.grid.0 as u32 + 70,
        )
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = root
            .titled(&txt(&self.title), ("sans-serif", 21))
            .or_plot()?;
        let (w, h) = area.dim_in_pixel();
        let (body, foot) = area.split_vertically(h.saturating_sub(28));
        let _ = w;
        for (cell, p) in body.split_evenly(self.grid).iter().zip(&self.panels) {
            draw_network(cell, p)?;
        }
        foot.draw(&Text::new(txt(&self.legend), (10, 4), ("sans-serif", 15)))
            .or_plot()?;
        Ok(())
    }
}

/// `k` indices spread evenly over `0..n`, ends included.
pub(super) fn spread(n: usize, k: usize) -> Vec<usize> {
    if n <= k {
        return (0..n).collect();
    }
    let mut idx: Vec<usize> = (0..k)
        .map(|i| (i * (n - 1) + (k - 1) / 2) / (k - 1))
        .collect();
    idx.dedup();
    idx
}

pub(super) fn fig2_3_network(points: &[PointData], out: &Path) -> anyhow::Result<Vec<FigureEntry>> {
    let (key, group) =
        pick_drawn_group(points).ok_or_else(|| anyhow::anyhow!("no complete state point"))?;
    let dim = key.0;
    // A point archived without its frames keeps its averages but cannot be drawn: the figure
    // draws the others and its caption names what it left out.
    let (framed, unframed) = with_last_frames(&group);
    if framed.is_empty() {
        anyhow::bail!(
            "no point of {} has frames in this folder.{}",
            group_label(&key),
            left_out(&unframed)
        );
    }
    let chosen = spread(framed.len(), 4);
    let mut panels = Vec::new();
    for &i in &chosen {
        let (p, f) = &framed[i];
        panels.push(NetPanel {
            title: format!("σ̃ = {}, strain γ = {:.2}", p.stress(), f.strain),
            frame: f.clone(),
            threshold: None,
            force_factor: p.force_factor(),
        });
    }
    let drawn: Vec<&PointData> = chosen.iter().map(|&i| framed[i].0).collect();
    let has_lubrication = panels.iter().any(|p| {
        p.frame
            .interactions
            .iter()
            .any(|i| i.kind == InteractionKind::Lubrication)
    });
    let cols = panels.len().min(4);
    let rows = panels.len().div_ceil(cols.max(1));
    let fig = NetworkFigure {
        title: format!(
            "Interaction networks, {} (last frame of each run)",
            group_label(&key)
        ),
        grid: (rows, cols),
        panel: 520,
        panels,
        legend: if dim == 2 {
            format!(
                "red: frictional contacts, green: frictionless contacts, blue: lubrication pairs{}; line width ∝ F = f_n/σ̃",
                if has_lubrication { "" } else { " (none in these frames)" }
            )
        } else {
            "projected on the flow–gradient (x–y) plane; red: frictional contacts, green: frictionless \
             contacts (lubrication pairs not drawn); line width ∝ F = f_n/σ̃"
                .into()
        },
    };
    saved(&fig, out, "fig2a_networks")?;
    let (p, frame) = one_frame_state(points, &framed);
    let frame_key = (p.point.dim, OrderedFloat(p.point.phi), p.n());
    let fmax = frame
        .interactions
        .iter()
        .filter(|i| i.kind == InteractionKind::Frictional)
        .map(|i| p.force_factor() * i.fn_total / frame.stress)
        .fold(0.0, f64::max);
    let thresholds = filtration_thresholds(fmax);
    let fpanels = thresholds
        .iter()
        .map(|&t| NetPanel {
            title: format!("F ≥ {t}"),
            frame: frame.clone(),
            threshold: Some(t),
            force_factor: p.force_factor(),
        })
        .collect();
    let fig = NetworkFigure {
        title: format!(
            "Filtration of the frictional network, {}, σ̃ = {}, γ = {:.2}",
            group_label(&frame_key),
            p.stress(),
            frame.strain
        ),
        grid: (2, 4),
        panel: 430,
        panels: fpanels,
        legend: "frictional contacts with normalised normal force F = f_n/σ̃ ≥ threshold; width ∝ F"
            .into(),
    };
    saved(&fig, out, "fig2b_filtration")?;
    let mut entries = vec![
        entry(
            "2a",
            "fig2a_networks",
            format!(
                "The {dim}D interaction network at {} stresses ({}): last frame of each run{}; red frictional \
                 (sticking or sliding) contacts, green frictionless contacts{}, line width ∝ F = f_n/σ̃; \
                 segments across the periodic boundary are drawn on both sides.{} {}",
                chosen.len(),
                group_label(&key),
                if dim == 2 {
                    ""
                } else {
                    ", projected on the flow–gradient (x–y) plane"
                },
                if dim == 2 {
                    ", blue lubrication pairs"
                } else {
                    " (lubrication pairs not drawn)"
                },
                left_out(&unframed),
                provenance(&drawn)
            ),
        ),
        entry(
            "2b",
            "fig2b_filtration",
            format!(
                "Superlevel filtration of one frame ({}, σ̃ = {}, strain {:.2}{}): frictional contacts \
                 with F ≥ t for t = {}; the largest F in this frame is {:.2} (the paper's frame reaches \
                 6, so its thresholds 4, 3, 2, 1.6, 1.3, 1, 0.5, 0 are scaled to this frame's largest \
                 force when it is below 4).",
                group_label(&frame_key),
                p.stress(),
                frame.strain,
                if is_paper_frame_state(p) {
                    "; the paper's state of its filtration figure"
                } else {
                    "; the paper's state, 2D φ_A = 0.76 at σ̃ = 10, has no frames here"
                },
                thresholds
                    .iter()
                    .map(|t| format!("{t}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                fmax
            ),
        ),
    ];
    entries.extend(fig3_one_frame(&frame, p, &frame_key, &thresholds, out)?);
    Ok(entries)
}

/// The paper's one-frame state (its filtration, Betti-number and diagram figures): 2D
/// φ_A = 0.76 at σ̃ = 10 on its force scale.
const PAPER_FRAME_STATE: (usize, f64, f64) = (2, 0.76, 10.0);

fn is_paper_frame_state(p: &PointData) -> bool {
    let (dim, phi, stress) = PAPER_FRAME_STATE;
    p.point.dim == dim && (p.point.phi - phi).abs() < 1e-9 && (p.stress() - stress).abs() < 1e-6
}

/// The group's points with their last frames, in the group's order, and a description of each
/// point whose frames could not be read.
fn with_last_frames<'a>(group: &[&'a PointData]) -> (Vec<(&'a PointData, Frame)>, Vec<String>) {
    let mut framed = Vec::new();
    let mut unframed = Vec::new();
    for &p in group {
        match crate::source::last_frame(&p.run_dir()) {
            Ok(f) => framed.push((p, f)),
            Err(_) if !p.run_dir().exists() => {
                unframed.push(format!("σ̃ = {} (its frames were not kept)", p.stress()))
            }
            Err(e) => unframed.push(format!("σ̃ = {} ({e})", p.stress())),
        }
    }
    (framed, unframed)
}

/// The caption's sentence for points a figure could not draw (empty when there are none).
pub(super) fn left_out(what: &[String]) -> String {
    if what.is_empty() {
        String::new()
    } else {
        format!(" Left out, not readable here: {}.", what.join("; "))
    }
}

/// The point and frame of figures 2b and 3: the last frame of the paper's state where the
/// campaign has it with its frames, else that of the drawn group's largest stress with frames
/// (`framed` is not empty).
fn one_frame_state<'a>(
    points: &'a [PointData],
    framed: &[(&'a PointData, Frame)],
) -> (&'a PointData, Frame) {
    if let Some(p) = points.iter().find(|p| is_paper_frame_state(p)) {
        if let Ok(f) = crate::source::last_frame(&p.run_dir()) {
            return (p, f);
        }
    }
    let (p, f) = &framed[framed.len() - 1];
    (p, f.clone())
}

fn fig3_one_frame(
    frame: &Frame,
    p: &PointData,
    key: &GroupKey,
    thresholds: &[f64],
    out: &Path,
) -> anyhow::Result<Vec<FigureEntry>> {
    let fmax = frame
        .interactions
        .iter()
        .filter(|i| i.kind == InteractionKind::Frictional)
        .map(|i| p.force_factor() * i.fn_total / frame.stress)
        .fold(0.0, f64::max)
        .max(4.5);
    let grid = ForceGrid {
        start: 0.0,
        step: fmax * 1.05 / 400.0,
        count: 401,
    };
    let r = analyse_frame(
        0,
        frame,
        &AnalysisOptions {
            triangles: p.settings.triangles,
            grid: grid.clone(),
            force_scale: p.settings.force_scale,
        },
    )?;
    let xs = grid.values();
    let mut betti = Vec::new();
    for (bi, b) in r.results.iter().enumerate() {
        let dashed = b.boundary == "open";
        for (d, curve) in [(0usize, &b.beta0), (1, &b.beta1)] {
            betti.push(Series {
                label: format!("β{d} ({})", b.boundary),
                points: xs
                    .iter()
                    .zip(curve.iter())
                    .map(|(&x, &y)| (x, y as f64))
                    .collect(),
                color: d * 2 + bi,
                line: true,
                dashed,
                ..Default::default()
            });
        }
    }
    let refs: Vec<RefLine> = thresholds
        .iter()
        .map(|&t| RefLine {
            at: t,
            vertical: true,
            label: format!("{t}"),
        })
        .collect();
    let mut diag_charts = Vec::new();
    for d in 0..2 {
        let mut series = Vec::new();
        let mut hi: f64 = 0.0;
        for b in &r.results {
            if let Some(dg) = b.diagrams.get(d) {
                for q in &dg.pairs {
                    hi = hi.max(q.birth);
                }
            }
        }
        let hi = hi.max(1.0);
        let ess_y = -0.08 * hi;
        for (bi, b) in r.results.iter().enumerate() {
            let Some(dg) = b.diagrams.get(d) else {
                continue;
            };
            let fin: Vec<(f64, f64)> = dg
                .pairs
                .iter()
                .filter_map(|q| q.death().map(|de| (q.birth, de)))
                .collect();
            let ess: Vec<(f64, f64)> = dg
                .pairs
                .iter()
                .filter(|q| q.is_essential())
                .map(|q| (q.birth, ess_y))
                .collect();
            series.push(Series {
                label: format!("{} ({} points)", b.boundary, fin.len()),
                points: fin,
                color: bi * 3,
                markers: true,
                ..Default::default()
            });
            series.push(Series {
                label: format!("{} essential ({})", b.boundary, ess.len()),
                points: ess,
                color: bi * 3 + 1,
                markers: true,
                ..Default::default()
            });
        }
        series.push(Series {
            label: String::new(),
            points: vec![(0.0, 0.0), (hi, hi)],
            color: 7,
            line: true,
            dashed: true,
            ..Default::default()
        });
        diag_charts.push(Chart {
            title: format!("β{d} persistence diagram"),
            x_label: "birth F".into(),
            y_label: "death F".into(),
            series,
            ref_lines: vec![RefLine {
                at: ess_y * 0.5,
                vertical: false,
                label: "essential (never die) drawn below the axis".into(),
            }],
            x_range: Some((0.0, hi * 1.05)),
            y_range: Some((ess_y * 1.8, hi * 1.05)),
            ..Default::default()
        });
    }
    let mut charts = vec![Chart {
        title: "Betti numbers along the filtration".into(),
        x_label: "threshold F = f_n/σ̃".into(),
        y_label: "Betti number β0, β1".into(),
        series: betti,
        ref_lines: refs,
        legend: Legend::UpperRight,
        ..Default::default()
    }];
    charts.extend(diag_charts);
    let fig = Panels {
        title: format!(
            "One frame: {}, σ̃ = {}, γ = {:.2} (open: dashed / periodic: solid)",
            group_label(key),
            p.stress(),
            frame.strain
        ),
        grid: (1, 3),
        panel_size: (620, 560),
        charts,
    };
    saved(&fig, out, "fig3_betti_diagrams")?;
    let (o, q) = (&r.results[0], &r.results[1]);
    Ok(vec![entry(
        "3",
        "fig3_betti_diagrams",
        format!(
            "The frame of figure 2b: β0(F) and β1(F) (left; the drawn thresholds marked), and its β0 and \
             β1 persistence diagrams (birth > death in the superlevel filtration; essential classes, closed at \
             the floor F = 0 for τ, drawn below the axis). Open convention: τ0 = {:.3}, τ1 = {:.3}; periodic: \
             τ0 = {:.3}, τ1 = {:.3}, {} of {} loops wind (winding rank {} at the floor).",
            o.tau0, o.tau1, q.tau0, q.tau1, q.winding_loops, q.loops, q.winding_rank
        ),
    )])
}
