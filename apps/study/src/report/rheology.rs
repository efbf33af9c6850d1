//! Figures 1 and 7: flow curves, and the viscosity against the loops' total persistence
//! with the paper's critical fit.

use super::*;
use crate::analysis::boundary_name;
use crate::network::Measure;
use graph_persistence::Boundary;

// ---------------------------------------------------------------- figure 1

pub(super) fn fig1_flow_curves(
    points: &[PointData],
    out: &Path,
) -> anyhow::Result<Vec<FigureEntry>> {
    let gs = main_groups(points);
    let mut rate = Vec::new();
    let mut stress = Vec::new();
    let mut used = Vec::new();
    for (c, (k, v)) in gs.iter().enumerate() {
        let with: Vec<&PointData> = v
            .iter()
            .copied()
            .filter(|p| p.averages.rheology.as_ref().and_then(|r| r.eta_r).is_some())
            .collect();
        if with.is_empty() {
            continue;
        }
        used.extend(with.iter().copied());
        let eta = |p: &PointData| {
            p.averages
                .rheology
                .as_ref()
                .and_then(|r| r.eta_r)
                .unwrap_or(f64::NAN)
        };
        // The time-averaged rate Δγ/Δt = σ̃/η_r, the one η_r is the viscosity of.
        let gdot = |p: &PointData| p.point.stress / eta(p) / p.force_factor();
        let eta_err = |p: &PointData| {
            p.averages
                .rheology
                .as_ref()
                .and_then(|r| r.eta_r_err)
                .unwrap_or(f64::NAN)
        };
        rate.push(Series {
            label: group_label(k),
            points: with.iter().map(|p| (gdot(p), eta(p))).collect(),
            y_err: Some(with.iter().map(|p| eta_err(p)).collect()),
            color: c,
            line: true,
            markers: true,
            dashed: false,
        });
        stress.push(Series {
            label: group_label(k),
            points: with.iter().map(|p| (p.stress(), eta(p))).collect(),
            y_err: Some(with.iter().map(|p| eta_err(p)).collect()),
            color: c,
            line: true,
            markers: true,
            dashed: false,
        });
    }
    if used.is_empty() {
        anyhow::bail!("no point has a rheology series (rheology.csv / data_*)");
    }
    let fig = Panels {
        title: "Flow curves: relative viscosity η_r (stress-controlled: the time average σ̃ Δt/Δγ)"
            .into(),
        grid: (1, 2),
        panel_size: (720, 560),
        charts: vec![
            Chart {
                title: "η_r vs shear rate".into(),
                x_label: "shear rate γ̇/γ̇0".into(),
                y_label: "relative viscosity η_r".into(),
                log_x: true,
                log_y: true,
                series: rate,
                ..Default::default()
            },
            Chart {
                title: "η_r vs imposed stress".into(),
                x_label: "imposed stress σ̃".into(),
                y_label: "relative viscosity η_r".into(),
                log_x: true,
                log_y: true,
                series: stress,
                ..Default::default()
            },
        ],
    };
    saved(&fig, out, "fig1_flow_curves")?;
    Ok(vec![entry(
        "1",
        "fig1_flow_curves",
        format!(
            "Flow curves: η_r, the time average σ̃ Δt/Δγ = σ̃⟨1/γ̇⟩ over the frames past the \
             transient, against the time-averaged shear rate σ̃/η_r (left) and the imposed stress \
             (right), one curve per (dimension, φ, N); error bars: standard error of η_r from block \
             averaging over the correlated frames. {}",
            provenance(&used)
        ),
    )])
}

// ---------------------------------------------------------------- figure 7

pub(super) fn fig7_viscosity_topology(
    points: &[PointData],
    out: &Path,
) -> anyhow::Result<Vec<FigureEntry>> {
    let gs = main_groups(points);
    let eta = |p: &PointData| p.averages.rheology.as_ref().and_then(|r| r.eta_r);
    let mut charts = Vec::new();
    let mut captions = Vec::new();
    let mut used = Vec::new();
    for dim in [2usize, 3] {
        let pts: Vec<&PointData> = gs
            .iter()
            .filter(|(k, _)| k.0 == dim)
            .flat_map(|(_, v)| v.iter().copied())
            .filter(|p| eta(p).is_some())
            .collect();
        let mut left = Vec::new();
        let mut right = Vec::new();
        let paper_j = PAPER_TAU1J
            .iter()
            .find(|(d, _)| *d == dim)
            .map_or(f64::NAN, |x| x.1);
        for (c, boundary) in [Boundary::Open, Boundary::Periodic].into_iter().enumerate() {
            let b = boundary_name(boundary);
            let fit_points: Vec<FitPoint> = pts
                .iter()
                .map(|p| {
                    let tau = p.averages.get(boundary, Measure::Tau1PerN);
                    FitPoint {
                        t: tau.m(),
                        t_err: tau.e(),
                        eta: eta(p).unwrap_or(f64::NAN),
                        eta_err: p
                            .averages
                            .rheology
                            .as_ref()
                            .and_then(|r| r.eta_r_err)
                            .unwrap_or(f64::NAN),
                    }
                })
                .collect();
            let xy: Vec<(f64, f64)> = fit_points.iter().map(|p| (p.t, p.eta)).collect();
            left.push(Series {
                label: b.to_string(),
                points: xy.clone(),
                y_err: Some(fit_points.iter().map(|p| p.eta_err).collect()),
                color: c,
                markers: true,
                ..Default::default()
            });
            match critical_fit_with_errors(&fit_points, 1000, 1) {
                Some(CriticalInterval {
                    fit,
                    exponent_95,
                    tau1_j_95,
                    ..
                }) => {
                    let shifted: Vec<(f64, f64)> =
                        xy.iter().map(|&(t, e)| (fit.tau1_j - t, e)).collect();
                    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
                    for &(x, _) in &shifted {
                        lo = lo.min(x);
                        hi = hi.max(x);
                    }
                    right.push(Series {
                        label: format!(
                            "{b}: fit α = {:.2}, τ1^J/N = {:.3}",
                            fit.exponent, fit.tau1_j
                        ),
                        points: shifted,
                        color: c,
                        markers: true,
                        ..Default::default()
                    });
                    right.push(Series {
                        label: String::new(),
                        points: (0..=20)
                            .map(|k| {
                                let x = lo * (hi / lo).powf(k as f64 / 20.0);
                                (x, fit.prefactor * x.powf(fit.exponent))
                            })
                            .collect(),
                        color: c,
                        line: true,
                        dashed: true,
                        ..Default::default()
                    });
                    captions.push(format!(
                        "{dim}D {b}: fitted exponent {:.2} (95 % interval {:.2} to {:.2}; paper −1.8), τ1^J/N = \
                         {:.3} ({:.3} to {:.3}; paper {paper_j}), r² = {:.3}, {} points",
                        fit.exponent,
                        exponent_95.0,
                        exponent_95.1,
                        fit.tau1_j,
                        tau1_j_95.0,
                        tau1_j_95.1,
                        fit.r2,
                        fit.points
                    ));
                }
                None => captions.push(format!(
                    "{dim}D {b}: no fit (needs ≥ 3 state points with η_r; {} here)",
                    xy.iter()
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .count()
                )),
            }
        }
        used.extend(pts.iter().copied());
        charts.push(Chart {
            title: format!("{dim}D: η_r vs τ1/N"),
            x_label: "τ1/N".into(),
            y_label: "relative viscosity η_r".into(),
            log_y: true,
            series: left,
            empty_note: format!("no {dim}D state points with rheology"),
            ..Default::default()
        });
        charts.push(Chart {
            title: format!("{dim}D: η_r vs (τ1^J − τ1)/N (paper: α = −1.8, τ1^J/N = {paper_j})"),
            x_label: "(τ1^J − τ1)/N".into(),
            y_label: "relative viscosity η_r".into(),
            log_x: true,
            log_y: true,
            series: right,
            empty_note: "fewer than 3 points: no fit".into(),
            ..Default::default()
        });
    }
    if used.is_empty() {
        anyhow::bail!("no state point has both rheology and τ1");
    }
    let fig = Panels {
        title: "Viscosity against loop persistence".into(),
        grid: (2, 2),
        panel_size: (720, 520),
        charts,
    };
    saved(&fig, out, "fig7_viscosity_vs_tau1")?;
    Ok(vec![entry(
        "7",
        "fig7_viscosity_vs_tau1",
        format!(
            "Left: η_r against τ1/N, every state point (all φ and σ̃ of the largest N), open and periodic \
             conventions. Right: η_r against (τ1^J − τ1)/N in log–log, with the least-squares fit of \
             η_r = A((τ1^J − τ1)/N)^α (τ1^J scanned above the largest τ1/N; each point weighted by its η_r error; \
             95 % intervals from 1000 resamples of the points within their block-averaged errors). {}. {}",
            captions.join("; "),
            provenance(&used)
        ),
    )])
}
