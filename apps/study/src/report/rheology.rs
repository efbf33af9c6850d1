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
    // Shear-jammed points have no finite η_r: drawn on the stress panel at twice the largest
    // measured one, marked as such, so that a flow curve's end is not mistaken for its last point.
    let top = 2.0
        * stress
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .filter(|y| y.is_finite())
            .fold(0.0, f64::max);
    let mut jammed = 0;
    for (c, (k, v)) in gs.iter().enumerate() {
        let at: Vec<f64> = v
            .iter()
            .filter(|p| p.jammed.is_some())
            .map(|p| p.stress())
            .collect();
        if at.is_empty() || top <= 0.0 {
            continue;
        }
        jammed += at.len();
        stress.push(Series {
            label: format!("{}: shear-jammed (η_r = ∞)", group_label(k)),
            points: at.iter().map(|&x| (x, top)).collect(),
            color: c,
            markers: true,
            ..Default::default()
        });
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
             averaging over the correlated frames.{} {}",
            if jammed > 0 {
                format!(
                    " The {jammed} shear-jammed point(s) (η_r infinite: the flow stopped under the \
                     imposed stress) are drawn on the right at twice the largest measured η_r."
                )
            } else {
                String::new()
            },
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
    let jamming = jamming_values(&gs);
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
                         {:.3} ({:.3} to {:.3}; paper {paper_j}), r² = {:.3}, χ²/dof {:.1}, {} points",
                        fit.exponent,
                        exponent_95.0,
                        exponent_95.1,
                        fit.tau1_j,
                        tau1_j_95.0,
                        tau1_j_95.1,
                        fit.r2,
                        fit.chi2_per_dof,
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
            // The paper's way: τ1^J/N measured at its jamming state, not fitted.
            let measured_j = jamming
                .iter()
                .find(|m| m.dim == dim)
                .map(|m| match boundary {
                    Boundary::Open => m.open,
                    Boundary::Periodic => m.periodic,
                })
                .filter(|j| j.m().is_finite());
            if let Some(j) = measured_j {
                // The jamming state defines τ1^J; it is not a point of the law below it.
                let below: Vec<FitPoint> = fit_points
                    .iter()
                    .zip(&pts)
                    .filter(|(_, p)| !is_jamming_state(p))
                    .map(|(f, _)| *f)
                    .collect();
                captions.push(
                    match critical_fit_at_with_errors(&below, (j.m(), j.e()), 1000, 1) {
                        Some(CriticalInterval {
                            fit, exponent_95, ..
                        }) => format!(
                            "{dim}D {b} with τ1^J/N fixed at its measured jamming value {} (the \
                             paper's procedure; the points below it): exponent {:.2} (95 % \
                             interval {:.2} to {:.2}, τ1^J's error included; paper −1.8), r² = \
                             {:.3}, χ²/dof {:.1}, {} points",
                            j.show_error(3),
                            fit.exponent,
                            exponent_95.0,
                            exponent_95.1,
                            fit.r2,
                            fit.chi2_per_dof,
                            fit.points
                        ),
                        None => format!(
                            "{dim}D {b} with τ1^J/N fixed at its measured value {}: fewer than 3 \
                             points below it",
                            j.show_error(3)
                        ),
                    },
                );
            }
            let phis: Vec<f64> = pts.iter().map(|p| p.point.phi).collect();
            if let Some(t) = lowest_fraction_test(&fit_points, &phis) {
                captions.push(format!("{dim}D {b}: {t}"));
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
    if let Some(j) = jamming_reading(&gs) {
        captions.push(j);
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
             95 % intervals from 1000 resamples, the points drawn with replacement and each moved within its \
             block-averaged errors, which widens them where the points miss the law by more than their errors, \
             χ²/dof ≫ 1). {}. {}",
            captions.join("; "),
            provenance(&used)
        ),
    )])
}

/// Does the law hold at the lowest packing fraction? The paper says its lowest fractions
/// (φ = 0.50, φ_A = 0.72) leave it. The law is fitted to the points of every other fraction
/// (`phis[k]` is point k's), and the lowest fraction's points are measured against that fit:
/// χ² per point of `ln η_r` in units of its error. `None` without two fractions or three
/// other points to fit.
pub(super) fn lowest_fraction_test(points: &[FitPoint], phis: &[f64]) -> Option<String> {
    let lowest = phis.iter().copied().fold(f64::INFINITY, f64::min);
    let usable = |p: &FitPoint| p.t.is_finite() && p.eta.is_finite() && p.eta > 0.0;
    let of_fraction = |low: bool| -> Vec<FitPoint> {
        points
            .iter()
            .zip(phis)
            .filter(|&(p, &phi)| usable(p) && (phi == lowest) == low)
            .map(|(p, _)| *p)
            .collect()
    };
    let (low, rest) = (of_fraction(true), of_fraction(false));
    if low.is_empty() || rest.len() < 3 {
        return None;
    }
    let fit = critical_fit_with_errors(&rest, 0, 1)?.fit;
    // Beyond the fit's τ1^J the law predicts nothing: such a point is off the law.
    let (mut chi2, mut beyond) = (0.0, 0);
    for p in &low {
        if p.t >= fit.tau1_j {
            beyond += 1;
            continue;
        }
        let predicted = fit.prefactor * (fit.tau1_j - p.t).powf(fit.exponent);
        let sigma = (p.eta_err / p.eta).max(1e-3);
        chi2 += ((p.eta / predicted).ln() / sigma).powi(2);
    }
    let per_point = chi2 / (low.len() - beyond).max(1) as f64;
    let off = beyond > 0 || per_point > 4.0;
    Some(format!(
        "the {} points at the lowest fraction φ = {lowest} {} the law fitted to the other fractions \
         (α = {:.2}, τ1^J/N = {:.3}): χ² of ln η_r per point {:.1}{}",
        low.len(),
        if off { "leave" } else { "lie on" },
        fit.exponent,
        fit.tau1_j,
        per_point,
        if beyond > 0 {
            format!(", {beyond} of them beyond its τ1^J")
        } else {
            String::new()
        }
    ))
}

/// τ1^J/N as the paper measured it: τ1/N at its densest fraction (φ = 0.57 in 3D, φ_A = 0.79 in
/// 2D) at its largest stress σ̃ = 100, under the paper's open convention (the periodic value
/// beside it). The paper gives 0.34 and 0.42, and its text and its caption disagree on which
/// is 2D; the sentence says which assignment the measured values are nearer to, in standard
/// errors. `None` when neither dimension has that state point.
pub(super) fn jamming_reading(groups: &[Group<'_>]) -> Option<String> {
    jamming_sentence(&jamming_values(groups))
}

/// τ1/N at the paper's jamming state of each dimension that has that state point.
fn jamming_values(groups: &[Group<'_>]) -> Vec<JammingValue> {
    let mut measured = Vec::new();
    for dim in [2usize, 3] {
        let phi = paper_densest_phi(dim);
        let at_jamming = groups
            .iter()
            .filter(|(k, _)| k.0 == dim)
            .flat_map(|(_, v)| v.iter().copied())
            .find(|p| is_jamming_state(p));
        if let Some(p) = at_jamming {
            measured.push(JammingValue {
                dim,
                phi,
                open: p.averages.get(Boundary::Open, Measure::Tau1PerN),
                periodic: p.averages.get(Boundary::Periodic, Measure::Tau1PerN),
            });
        }
    }
    measured
}

/// Is this the paper's jamming state of its dimension: the densest fraction at σ̃ = 100?
fn is_jamming_state(p: &PointData) -> bool {
    (p.point.phi - paper_densest_phi(p.point.dim)).abs() < 1e-9 && (p.stress() - 100.0).abs() < 1e-6
}

/// τ1/N of one dimension at the paper's jamming state.
pub(super) struct JammingValue {
    pub dim: usize,
    pub phi: f64,
    pub open: crate::stats::Stat,
    pub periodic: crate::stats::Stat,
}

/// The sentence of [`jamming_reading`]: each value, and which assignment of the paper's 0.42
/// and 0.34 to 2D and 3D the open values are nearer to (summed squared standard errors).
pub(super) fn jamming_sentence(measured: &[JammingValue]) -> Option<String> {
    if measured.is_empty() {
        return None;
    }
    let paper = |dim: usize| {
        PAPER_TAU1J
            .iter()
            .find(|(d, _)| *d == dim)
            .map_or(f64::NAN, |x| x.1)
    };
    let (mut as_read, mut swapped) = (0.0, 0.0);
    let mut parts = Vec::new();
    for m in measured {
        let e = m.open.e().max(1e-6);
        as_read += ((m.open.m() - paper(m.dim)) / e).powi(2);
        let other = if m.dim == 2 { 3 } else { 2 };
        swapped += ((m.open.m() - paper(other)) / e).powi(2);
        parts.push(format!(
            "{}D φ = {} at σ̃ = 100: τ1/N = {} open ({} periodic)",
            m.dim,
            m.phi,
            m.open.show_error(3),
            m.periodic.show_error(3)
        ));
    }
    let verdict = if as_read <= swapped {
        "nearer the reading 2D 0.42, 3D 0.34 than the swapped one"
    } else {
        "nearer the swapped reading 2D 0.34, 3D 0.42 than 2D 0.42, 3D 0.34"
    };
    Some(format!(
        "measured jamming values, the paper's way: {}; {verdict} ({:.1} against {:.1} squared standard \
         errors)",
        parts.join(", "),
        as_read.min(swapped),
        as_read.max(swapped)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::Stat;

    fn stat(m: f64, e: f64) -> Stat {
        Stat {
            mean: Some(m),
            std: Some(e * 10.0),
            n: 100,
            sem: Some(e),
        }
    }

    /// Points on η = 2 (0.3 − t)^−1.8 at three fractions, and a lowest fraction on or off it.
    #[test]
    fn the_lowest_fraction_is_tested_against_the_law_of_the_others() {
        let law = |t: f64| 2.0 * (0.3f64 - t).powf(-1.8);
        let at = |t: f64, scale: f64| FitPoint {
            t,
            t_err: 0.001,
            eta: law(t) * scale,
            eta_err: 0.02 * law(t) * scale,
        };
        let mut points = Vec::new();
        let mut phis = Vec::new();
        for (phi, ts) in [
            (0.54, [0.02, 0.08]),
            (0.56, [0.12, 0.18]),
            (0.57, [0.22, 0.26]),
        ] {
            for t in ts {
                points.push(at(t, 1.0));
                phis.push(phi);
            }
        }
        let mut on = points.clone();
        on.extend([at(0.01, 1.0), at(0.05, 1.0)]);
        let mut phis_low = phis.clone();
        phis_low.extend([0.5, 0.5]);
        let t = lowest_fraction_test(&on, &phis_low).unwrap();
        assert!(
            t.contains("2 points at the lowest fraction φ = 0.5 lie on"),
            "{t}"
        );
        let mut off = points.clone();
        off.extend([at(0.01, 0.5), at(0.05, 0.5)]);
        let t = lowest_fraction_test(&off, &phis_low).unwrap();
        assert!(t.contains("leave the law"), "{t}");
        // One fraction only: nothing to test against.
        assert!(lowest_fraction_test(&points[..2], &phis[..2]).is_none());
    }

    #[test]
    fn the_jamming_values_pick_the_nearer_reading_of_the_paper() {
        let v = |dim, open: f64| JammingValue {
            dim,
            phi: paper_densest_phi(dim),
            open: stat(open, 0.01),
            periodic: stat(2.0 * open, 0.01),
        };
        let s = jamming_sentence(&[v(2, 0.41), v(3, 0.35)]).unwrap();
        assert!(s.contains("nearer the reading 2D 0.42, 3D 0.34"), "{s}");
        let s = jamming_sentence(&[v(2, 0.33), v(3, 0.44)]).unwrap();
        assert!(s.contains("nearer the swapped reading"), "{s}");
        assert!(s.contains("2D φ = 0.79 at σ̃ = 100"), "{s}");
        assert!(jamming_sentence(&[]).is_none());
    }
}
