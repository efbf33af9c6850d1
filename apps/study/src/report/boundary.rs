//! The boundary study: for the same frames, τ0/N and τ1/N under the open convention and under
//! the periodic quotient, against σ̃ and N, with how the network winds (winding loops per
//! component, the winding rank at the floor, the first spanning threshold); and a plain
//! statement of whether the per-particle values drift with N.
//!
//! The claim under test: under `open`, τ0/N falls and τ1/N rises with N (the paper's
//! observation); under `periodic` they do not drift. A drift is called significant when the
//! change between the smallest and largest N exceeds twice the combined standard error, each
//! error from block averaging over the frames (consecutive frames are correlated).
//!
//! Leaving out the contacts that cross the box's faces removes a layer about one particle
//! thick, a fraction ∝ N^(−1/d) of the network; so each convention's values are also fitted
//! as a + b·N^(−1/d) ([`size_fits`]), and the question becomes whether the open convention's
//! infinite-system limit `a` is the periodic one, and whether the periodic `b` is zero.

use super::*;
use crate::stats::Stat;
use anyhow::Context;
use serde::Serialize;

/// One (σ̃, N) row of the boundary table.
#[derive(Clone, Debug, Serialize)]
pub struct BoundaryRow {
    /// Dimension.
    pub dim: usize,
    /// Packing fraction.
    pub phi: f64,
    /// Imposed stress.
    pub stress: f64,
    /// Particles.
    pub particles: usize,
    /// τ0/N open.
    pub open_tau0: Stat,
    /// τ0/N periodic.
    pub periodic_tau0: Stat,
    /// τ1/N open.
    pub open_tau1: Stat,
    /// τ1/N periodic.
    pub periodic_tau1: Stat,
    /// Winding loops per component at the floor (periodic).
    pub winding_per_component: Stat,
    /// The winding rank at the floor (periodic).
    pub winding_rank: Stat,
    /// The threshold F at which the windings first reach rank 1 (periodic; frames that never
    /// reach it left out).
    pub span_rank1: Stat,
}

/// Verdict for one quantity at one σ̃.
#[derive(Clone, Debug, Serialize)]
pub struct Drift {
    /// Quantity (`tau0/N` or `tau1/N`).
    pub quantity: String,
    /// Convention.
    pub boundary: String,
    /// Stress.
    pub stress: f64,
    /// Smallest and largest N.
    pub n_range: (usize, usize),
    /// Value at the smallest N and at the largest.
    pub values: (f64, f64),
    /// Change (largest N minus smallest N), relative to the smallest-N value.
    pub relative_change: f64,
    /// Change over its combined standard error.
    pub z: f64,
}

/// Reads one statistic of a boundary row.
type StatOf = fn(&BoundaryRow) -> &Stat;

/// The drifts from smallest to largest N at every stress with at least two sizes.
pub fn drifts(rows: &[BoundaryRow]) -> Vec<Drift> {
    let mut stresses: Vec<f64> = rows.iter().map(|r| r.stress).collect();
    stresses.sort_by(f64::total_cmp);
    stresses.dedup();
    let mut out = Vec::new();
    for s in stresses {
        let mut at: Vec<&BoundaryRow> = rows.iter().filter(|r| r.stress == s).collect();
        at.sort_by_key(|r| r.particles);
        if at.len() < 2 {
            continue;
        }
        let (a, b) = (at[0], at[at.len() - 1]);
        let pick: [(&str, &str, StatOf); 4] = [
            ("tau0/N", "open", |r| &r.open_tau0),
            ("tau0/N", "periodic", |r| &r.periodic_tau0),
            ("tau1/N", "open", |r| &r.open_tau1),
            ("tau1/N", "periodic", |r| &r.periodic_tau1),
        ];
        for (q, bnd, f) in pick {
            let (sa, sb) = (f(a), f(b));
            let d = sb.m() - sa.m();
            let err = (sa.e().powi(2) + sb.e().powi(2)).sqrt();
            out.push(Drift {
                quantity: q.into(),
                boundary: bnd.into(),
                stress: s,
                n_range: (a.particles, b.particles),
                values: (sa.m(), sb.m()),
                relative_change: if sa.m() != 0.0 { d / sa.m() } else { f64::NAN },
                z: if err > 0.0 { d / err } else { f64::NAN },
            });
        }
    }
    out
}

/// One convention's τ/N at one σ̃ fitted as `a + b·N^(−1/d)` over the sizes, by least
/// squares weighted by the block-averaged errors.
#[derive(Clone, Debug, Serialize)]
pub struct SizeFit {
    /// Quantity (`tau0/N` or `tau1/N`).
    pub quantity: String,
    /// Convention.
    pub boundary: String,
    /// Stress.
    pub stress: f64,
    /// The sizes fitted.
    pub sizes: Vec<usize>,
    /// `a`: the value extrapolated to an infinite system, and its standard error.
    pub limit: (f64, f64),
    /// `b`: the finite-size term, and its standard error.
    pub slope: (f64, f64),
    /// χ² per degree of freedom; `None` with two sizes (the line passes through both).
    pub chi2_per_dof: Option<f64>,
}

/// Weighted least-squares line `y = a + b x` through `(x, y, error)`: `(a, σ_a, b, σ_b,
/// χ²/dof)`, the parameter errors from the errors given. `None` with fewer than two
/// distinct `x` or an error that is not positive and finite.
fn weighted_line(points: &[(f64, f64, f64)]) -> Option<(f64, f64, f64, f64, Option<f64>)> {
    if points.len() < 2 || points.iter().any(|p| !(p.2.is_finite() && p.2 > 0.0)) {
        return None;
    }
    let (mut sw, mut sx, mut sxx, mut sy, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, e) in points {
        let w = 1.0 / (e * e);
        sw += w;
        sx += w * x;
        sxx += w * x * x;
        sy += w * y;
        sxy += w * x * y;
    }
    let det = sw * sxx - sx * sx;
    if !det.is_finite() || det <= 1e-12 * sw * sxx {
        return None;
    }
    let a = (sxx * sy - sx * sxy) / det;
    let b = (sw * sxy - sx * sy) / det;
    let chi2: f64 = points
        .iter()
        .map(|&(x, y, e)| ((y - a - b * x) / e).powi(2))
        .sum();
    let dof = points.len() - 2;
    Some((
        a,
        (sxx / det).sqrt(),
        b,
        (sw / det).sqrt(),
        (dof > 0).then(|| chi2 / dof as f64),
    ))
}

/// [`SizeFit`]s of every quantity and convention at every stress with at least two sizes
/// (quantities that are zero at every size are left out: there is nothing to extrapolate).
pub fn size_fits(rows: &[BoundaryRow]) -> Vec<SizeFit> {
    let mut stresses: Vec<f64> = rows.iter().map(|r| r.stress).collect();
    stresses.sort_by(f64::total_cmp);
    stresses.dedup();
    let pick: [(&str, &str, StatOf); 4] = [
        ("tau0/N", "open", |r| &r.open_tau0),
        ("tau0/N", "periodic", |r| &r.periodic_tau0),
        ("tau1/N", "open", |r| &r.open_tau1),
        ("tau1/N", "periodic", |r| &r.periodic_tau1),
    ];
    let mut out = Vec::new();
    for s in stresses {
        let mut at: Vec<&BoundaryRow> = rows.iter().filter(|r| r.stress == s).collect();
        at.sort_by_key(|r| r.particles);
        for (q, bnd, f) in pick {
            let pts: Vec<(f64, f64, f64)> = at
                .iter()
                .map(|r| {
                    let x = (r.particles as f64).powf(-1.0 / r.dim as f64);
                    (x, f(r).m(), f(r).e())
                })
                .collect();
            if pts.iter().all(|p| p.1.abs() < 1e-12) {
                continue;
            }
            if let Some((a, ea, b, eb, chi2)) = weighted_line(&pts) {
                out.push(SizeFit {
                    quantity: q.into(),
                    boundary: bnd.into(),
                    stress: s,
                    sizes: at.iter().map(|r| r.particles).collect(),
                    limit: (a, ea),
                    slope: (b, eb),
                    chi2_per_dof: chi2,
                });
            }
        }
    }
    out
}

/// The [`size_fits`] as CSV, one row per (stress, quantity, convention).
pub fn fits_csv(rows: &[BoundaryRow]) -> String {
    let mut s = String::from(
        "stress,quantity,boundary,sizes,limit,limit_err,slope,slope_err,chi2_per_dof\n",
    );
    for f in size_fits(rows) {
        let sizes: Vec<String> = f.sizes.iter().map(usize::to_string).collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            f.stress,
            f.quantity,
            f.boundary,
            sizes.join(";"),
            f.limit.0,
            f.limit.1,
            f.slope.0,
            f.slope.1,
            f.chi2_per_dof.map_or(String::new(), |c| c.to_string())
        );
    }
    s
}

/// The table as Markdown.
pub fn table_markdown(rows: &[BoundaryRow]) -> String {
    let mut s = String::from(
        "| d | φ | σ̃ | N | τ0/N open | τ0/N periodic | τ1/N open | τ1/N periodic | winding loops per component | winding rank | F at rank 1 | frames (effective) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} ({}) |",
            r.dim,
            r.phi,
            r.stress,
            r.particles,
            r.open_tau0.show_error(4),
            r.periodic_tau0.show_error(4),
            r.open_tau1.show_error(4),
            r.periodic_tau1.show_error(4),
            r.winding_per_component.show_error(3),
            r.winding_rank.show_error(2),
            r.span_rank1.show_error(3),
            r.open_tau0.n,
            // A series that never varies (no loops at all) has no error to count samples by.
            match r.periodic_tau1.effective_n() {
                e if e.is_finite() => format!("{e:.0}"),
                _ => "–".to_string(),
            }
        );
    }
    s
}

/// The table as CSV.
pub fn table_csv(rows: &[BoundaryRow]) -> String {
    let mut s = String::from(
        "dim,phi,stress,particles,frames,open_tau0_per_n,open_tau0_per_n_std,periodic_tau0_per_n,periodic_tau0_per_n_std,\
         open_tau1_per_n,open_tau1_per_n_std,periodic_tau1_per_n,periodic_tau1_per_n_std,\
         open_tau0_per_n_err,periodic_tau0_per_n_err,open_tau1_per_n_err,periodic_tau1_per_n_err,\
         winding_loops_per_component,winding_loops_per_component_err,winding_rank,span_rank1,span_rank1_err\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.dim,
            r.phi,
            r.stress,
            r.particles,
            r.open_tau0.n,
            r.open_tau0.m(),
            r.open_tau0.s(),
            r.periodic_tau0.m(),
            r.periodic_tau0.s(),
            r.open_tau1.m(),
            r.open_tau1.s(),
            r.periodic_tau1.m(),
            r.periodic_tau1.s(),
            r.open_tau0.e(),
            r.periodic_tau0.e(),
            r.open_tau1.e(),
            r.periodic_tau1.e(),
            r.winding_per_component.m(),
            r.winding_per_component.e(),
            r.winding_rank.m(),
            r.span_rank1.m(),
            r.span_rank1.e()
        );
    }
    s
}

/// What the data say, in sentences: for each σ̃ and quantity, the drift under each convention,
/// and a closing comparison with the claim.
pub fn verdict(rows: &[BoundaryRow]) -> String {
    let d = drifts(rows);
    if d.is_empty() {
        return "Fewer than two system sizes at a common stress: no size dependence can be measured.\n".into();
    }
    let mut s = String::new();
    let sig = |x: &Drift| x.z.is_finite() && x.z.abs() > 2.0;
    for x in &d {
        if x.values.0.abs() < 1e-12 && x.values.1.abs() < 1e-12 {
            let _ = writeln!(
                s,
                "- σ̃ = {}: {} ({}) is zero at N = {} and {} (no such classes at this stress).",
                x.stress, x.quantity, x.boundary, x.n_range.0, x.n_range.1
            );
            continue;
        }
        let dir = if !sig(x) {
            "no significant drift"
        } else if x.z > 0.0 {
            "rises"
        } else {
            "falls"
        };
        let _ = writeln!(
            s,
            "- σ̃ = {}: {} ({}) {} from N = {} to {}: {:.4} → {:.4} ({:+.1} %, {:.1} standard errors).",
            x.stress,
            x.quantity,
            x.boundary,
            dir,
            x.n_range.0,
            x.n_range.1,
            x.values.0,
            x.values.1,
            100.0 * x.relative_change,
            x.z
        );
    }
    let count = |q: &str, b: &str, want: f64| {
        let all: Vec<&Drift> = d
            .iter()
            .filter(|x| x.quantity == q && x.boundary == b)
            .collect();
        let hits = all
            .iter()
            .filter(|x| sig(x) && x.z.signum() == want)
            .count();
        (hits, all.len())
    };
    let fits = size_fits(rows);
    let (mut agree, mut compared, mut periodic_slopes) = (0, 0, 0);
    if !fits.is_empty() {
        let _ = writeln!(
            s,
            "\nFitted as τ/N = a + b·N^(−1/d) (a: the infinite-system value; weighted by the errors):"
        );
    }
    for f in fits.iter().filter(|f| f.boundary == "open") {
        let Some(p) = fits
            .iter()
            .find(|g| g.boundary == "periodic" && g.quantity == f.quantity && g.stress == f.stress)
        else {
            continue;
        };
        let gap = (f.limit.0 - p.limit.0) / f.limit.1.hypot(p.limit.1);
        let drift = p.slope.0 / p.slope.1;
        compared += 1;
        agree += usize::from(gap.abs() <= 2.0);
        periodic_slopes += usize::from(drift.abs() > 2.0);
        let _ = writeln!(
            s,
            "- σ̃ = {}, {} (N = {:?}): open a = {:.4} ± {:.4} (b = {:.3} ± {:.3}), periodic a = {:.4} ± {:.4} \
             (b = {:.3} ± {:.3}): the open limit {} the periodic one ({:.1} standard errors apart); the periodic \
             values {} ({:.1} standard errors).",
            f.stress,
            f.quantity,
            f.sizes,
            f.limit.0,
            f.limit.1,
            f.slope.0,
            f.slope.1,
            p.limit.0,
            p.limit.1,
            p.slope.0,
            p.slope.1,
            if gap.abs() <= 2.0 { "agrees with" } else { "differs from" },
            gap.abs(),
            if drift.abs() > 2.0 { "drift with N" } else { "do not drift significantly" },
            drift.abs()
        );
    }
    let (o0, n0) = count("tau0/N", "open", -1.0);
    let (o1, n1) = count("tau1/N", "open", 1.0);
    let p_drift = d
        .iter()
        .filter(|x| x.boundary == "periodic" && sig(x))
        .count();
    let p_total = d.iter().filter(|x| x.boundary == "periodic").count();
    let _ = writeln!(
        s,
        "\nSummary: under `open`, τ0/N falls significantly with N at {o0} of {n0} stresses and τ1/N rises \
         significantly at {o1} of {n1} (the paper's observation predicts all). Under `periodic`, {p_drift} of \
         {p_total} (quantity, stress) cases drift significantly (the claim predicts none). \
         Significance: |change| > 2 combined standard errors, each from block averaging over the \
         correlated frames."
    );
    if compared > 0 {
        let _ = writeln!(
            s,
            "Extrapolated to N → ∞, the open convention's value agrees with the periodic quotient's at \
             {agree} of {compared} (quantity, stress) cases (within 2 standard errors), and the periodic \
             values have a significant N^(−1/d) term at {periodic_slopes} of {compared}."
        );
    }
    s
}

/// Boundary-study rows of every (dim, φ) with at least two sizes at a common stress.
pub fn boundary_rows(points: &[PointData]) -> Vec<BoundaryRow> {
    let g = groups(points);
    let mut by_dphi: BTreeMap<(usize, Phi), Vec<&PointData>> = BTreeMap::new();
    for ((d, phi, _), v) in &g {
        by_dphi
            .entry((*d, *phi))
            .or_default()
            .extend(v.iter().copied());
    }
    let mut rows = Vec::new();
    for v in by_dphi.values() {
        let mut ns: Vec<usize> = v.iter().map(|p| p.n()).collect();
        ns.sort();
        ns.dedup();
        if ns.len() < 2 {
            continue;
        }
        let mut sorted = v.clone();
        sorted.sort_by(|a, b| {
            a.point
                .stress
                .total_cmp(&b.point.stress)
                .then(a.n().cmp(&b.n()))
        });
        for p in sorted {
            let a = &p.averages;
            rows.push(BoundaryRow {
                dim: p.point.dim,
                phi: p.point.phi,
                stress: p.stress(),
                particles: p.n(),
                open_tau0: a.get(
                    graph_persistence::Boundary::Open,
                    crate::network::Measure::Tau0PerN,
                ),
                periodic_tau0: a.get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::Tau0PerN,
                ),
                open_tau1: a.get(
                    graph_persistence::Boundary::Open,
                    crate::network::Measure::Tau1PerN,
                ),
                periodic_tau1: a.get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::Tau1PerN,
                ),
                winding_per_component: a.get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::WindingLoopsPerComponent,
                ),
                winding_rank: a.get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::WindingRank,
                ),
                span_rank1: a.get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::SpanRank1,
                ),
            });
        }
    }
    rows
}

/// The boundary figure: τ0/N and τ1/N against N^(−1/d) (N → ∞ at the left edge) at each
/// σ̃ measured at two or more sizes, with each convention's fit `a + b·N^(−1/d)` drawn out to
/// its limit `a` (the marker at N^(−1/d) = 0, ± its error), and the winding loops per
/// component; stresses seen at one size only are in the table, not here.
pub fn boundary_figure(rows: &[BoundaryRow], out: &Path, stem: &str) -> anyhow::Result<()> {
    let mut stresses: Vec<f64> = rows.iter().map(|r| r.stress).collect();
    stresses.sort_by(f64::total_cmp);
    stresses.dedup();
    stresses.retain(|&s| rows.iter().filter(|r| r.stress == s).count() >= 2);
    let x = |r: &BoundaryRow| (r.particles as f64).powf(-1.0 / r.dim as f64);
    let x_max = rows.iter().map(x).fold(0.0, f64::max) * 1.08;
    let fits = size_fits(rows);
    let series = |quantity: &str, pick: fn(&BoundaryRow) -> Stat, boundary: &str| {
        let mut out = Vec::new();
        for (c, &s) in stresses.iter().enumerate() {
            let at: Vec<&BoundaryRow> = rows.iter().filter(|r| r.stress == s).collect();
            let dashed = boundary == "open";
            out.push(Series {
                label: format!("σ̃ = {s} ({boundary})"),
                points: at.iter().map(|r| (x(r), pick(r).m())).collect(),
                y_err: Some(at.iter().map(|r| pick(r).e()).collect()),
                color: c,
                line: false,
                markers: true,
                dashed,
            });
            let fit = fits
                .iter()
                .find(|f| f.quantity == quantity && f.boundary == boundary && f.stress == s);
            if let Some(f) = fit {
                let (a, b) = (f.limit.0, f.slope.0);
                out.push(Series {
                    label: String::new(),
                    points: vec![(0.0, a), (x_max, a + b * x_max)],
                    color: c,
                    line: true,
                    dashed,
                    ..Default::default()
                });
                out.push(Series {
                    label: String::new(),
                    points: vec![(0.0, a)],
                    y_err: Some(vec![f.limit.1]),
                    color: c,
                    markers: true,
                    ..Default::default()
                });
            }
        }
        out
    };
    let mut c0 = series("tau0/N", |r| r.open_tau0, "open");
    c0.extend(series("tau0/N", |r| r.periodic_tau0, "periodic"));
    let mut c1 = series("tau1/N", |r| r.open_tau1, "open");
    c1.extend(series("tau1/N", |r| r.periodic_tau1, "periodic"));
    let wind: Vec<Series> = stresses
        .iter()
        .enumerate()
        .map(|(c, &s)| {
            let at: Vec<&BoundaryRow> = rows.iter().filter(|r| r.stress == s).collect();
            Series {
                label: format!("σ̃ = {s}"),
                points: at
                    .iter()
                    .map(|r| (x(r), r.winding_per_component.m()))
                    .collect(),
                y_err: Some(at.iter().map(|r| r.winding_per_component.e()).collect()),
                color: c,
                line: true,
                markers: true,
                dashed: false,
            }
        })
        .collect();
    let head = rows.first().map_or(String::new(), |r| {
        let sym = if r.dim == 2 { "φ_A" } else { "φ" };
        format!("{}D, {sym} = {}", r.dim, r.phi)
    });
    let d = rows.first().map_or(3, |r| r.dim);
    let x_label = format!("N^(−1/{d})  (N → ∞ at 0)");
    let chart = |title: &str, y_label: &str, series: Vec<Series>| Chart {
        title: title.into(),
        x_label: x_label.clone(),
        y_label: y_label.into(),
        series,
        x_range: Some((-0.03 * x_max, x_max)),
        empty_note: "no stress at two sizes yet".into(),
        ..Default::default()
    };
    let fig = Panels {
        title: format!(
            "Boundary study, {head}: open convention (dashed fits) vs periodic quotient (solid), \
             extrapolated to N → ∞"
        ),
        grid: (1, 3),
        panel_size: (640, 560),
        charts: vec![
            chart("τ0/N", "τ0/N (mean ± standard error)", c0),
            chart("τ1/N", "τ1/N (mean ± standard error)", c1),
            chart(
                "Winding loops per component (periodic)",
                "winding loops / components at F = 0",
                wind,
            ),
        ],
    };
    saved(&fig, out, stem)
}

pub(super) fn fig9_boundary(points: &[PointData], out: &Path) -> anyhow::Result<Vec<FigureEntry>> {
    let rows = boundary_rows(points);
    if rows.is_empty() {
        anyhow::bail!(
            "needs the same (dimension, φ) at two or more system sizes N: the size sweeps of `study \
             full` (size-3d, size-2d) or `study boundary` write them"
        );
    }
    let mut by: BTreeMap<(usize, Phi), Vec<BoundaryRow>> = BTreeMap::new();
    for r in rows {
        by.entry((r.dim, OrderedFloat(r.phi))).or_default().push(r);
    }
    let mut entries = Vec::new();
    for (i, ((d, phi), rs)) in by.iter().enumerate() {
        let stem = if i == 0 {
            "fig9_boundary".to_string()
        } else {
            // No '.' in a stem: the figure writer would read ".56" as an extension.
            format!(
                "fig9_boundary_{d}d_phi{}",
                phi.to_string().replace('.', "p")
            )
        };
        boundary_figure(rs, out, &stem)?;
        let table = out.join(format!("{stem}.csv"));
        crate::network::write_atomic(&table, table_csv(rs).as_bytes())
            .with_context(|| format!("cannot write {}", table.display()))?;
        let fits = out.join(format!("{stem}_fits.csv"));
        crate::network::write_atomic(&fits, fits_csv(rs).as_bytes())
            .with_context(|| format!("cannot write {}", fits.display()))?;
        entries.push(entry(
            "9",
            &stem,
            format!(
                "Boundary study ({d}D, φ = {phi}): τ0/N, τ1/N and the winding loops per component against \
                 N^(−1/d) for each σ̃ measured at two or more sizes, open (dashed fit) vs periodic (solid \
                 fit), mean ± standard error over frames after the transient (block averaging: frames are \
                 correlated); each line is the weighted fit a + b·N^(−1/d), drawn to its limit a at \
                 N^(−1/d) = 0 (the infinite system, marker ± its error). Table in {stem}.csv and below, \
                 the fits in {stem}_fits.csv.\n\n{}\n{}",
                table_markdown(rs),
                verdict(rs)
            ),
        ));
    }
    Ok(entries)
}

/// `study boundary`'s outputs in DIR: `boundary.csv`, `boundary.md` (the table and the
/// verdict) and the figure, from the points of the sweep in DIR. Returns the Markdown.
pub fn write_boundary_outputs(dir: &Path) -> anyhow::Result<String> {
    let (points, _) = collect(dir)?;
    let rows = boundary_rows(&points);
    if rows.is_empty() {
        anyhow::bail!("no boundary table: the sweep needs two or more sizes at a common stress");
    }
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        crate::network::write_atomic(&path, text.as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))
    };
    write("boundary.csv", &table_csv(&rows))?;
    write("boundary_fits.csv", &fits_csv(&rows))?;
    let md = format!(
        "# Boundary study\n\nMade by `study boundary` in {}.\n\n![boundary](boundary.png)\n\n{}\n{}",
        dir.display(),
        table_markdown(&rows),
        verdict(&rows)
    );
    write("boundary.md", &md)?;
    boundary_figure(&rows, dir, "boundary")?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn st(m: f64, sd: f64, n: usize) -> Stat {
        Stat {
            mean: Some(m),
            std: Some(sd),
            n,
            sem: Some(sd / (n as f64).sqrt()),
        }
    }

    #[test]
    fn a_planted_open_drift_is_found_and_a_flat_periodic_one_is_not() {
        let row = |n: usize, o0: f64, o1: f64| BoundaryRow {
            dim: 3,
            phi: 0.56,
            stress: 10.0,
            particles: n,
            open_tau0: st(o0, 0.01, 100),
            periodic_tau0: st(0.5, 0.01, 100),
            open_tau1: st(o1, 0.01, 100),
            periodic_tau1: st(0.2, 0.01, 100),
            winding_per_component: st(0.1, 0.01, 100),
            winding_rank: st(1.0, 0.0, 100),
            span_rank1: st(0.3, 0.01, 100),
        };
        let rows = vec![row(500, 0.6, 0.10), row(2000, 0.5, 0.15)];
        let d = drifts(&rows);
        assert_eq!(d.len(), 4);
        let open0 = d
            .iter()
            .find(|x| x.quantity == "tau0/N" && x.boundary == "open")
            .unwrap();
        assert!(open0.z < -2.0);
        let per1 = d
            .iter()
            .find(|x| x.quantity == "tau1/N" && x.boundary == "periodic")
            .unwrap();
        assert_eq!(per1.z, 0.0);
        let v = verdict(&rows);
        assert!(v.contains("falls significantly with N at 1 of 1"), "{v}");
        assert!(v.contains("0 of 2 (quantity, stress) cases drift"), "{v}");
        let md = table_markdown(&rows);
        assert!(md.contains("| 3 | 0.56 | 10 | 500 |"), "{md}");
        assert!(md.contains("| 100 (100) |"), "{md}");
        // A state without loops: no error, hence no effective count, shown as a dash.
        let mut flat = rows[0].clone();
        flat.periodic_tau1 = st(0.0, 0.0, 100);
        let md = table_markdown(&[flat]);
        assert!(md.contains("| 100 (–) |") && !md.contains("NaN"), "{md}");
    }

    #[test]
    fn size_fits_recover_a_planted_boundary_layer() {
        // Open: 0.2 − 1.5·N^(−1/3), exactly; periodic: 0.2 at every size.
        let x = |n: usize| (n as f64).powf(-1.0 / 3.0);
        let row = |n: usize| BoundaryRow {
            dim: 3,
            phi: 0.56,
            stress: 10.0,
            particles: n,
            open_tau0: st(0.5 + 2.0 * x(n), 0.02, 100),
            periodic_tau0: st(0.5, 0.02, 100),
            open_tau1: st(0.2 - 1.5 * x(n), 0.02, 100),
            periodic_tau1: st(0.2, 0.02, 100),
            winding_per_component: st(0.1, 0.01, 100),
            winding_rank: st(1.0, 0.0, 100),
            span_rank1: st(0.3, 0.01, 100),
        };
        let rows: Vec<_> = [500, 1000, 2000].into_iter().map(row).collect();
        let fits = size_fits(&rows);
        assert_eq!(fits.len(), 4);
        let open1 = fits
            .iter()
            .find(|f| f.quantity == "tau1/N" && f.boundary == "open")
            .unwrap();
        assert!((open1.limit.0 - 0.2).abs() < 1e-12, "{open1:?}");
        assert!((open1.slope.0 + 1.5).abs() < 1e-10, "{open1:?}");
        assert!(open1.chi2_per_dof.unwrap() < 1e-20);
        // Errors 0.002 at x ≈ 0.08–0.13: the extrapolation is far less sure than any point.
        assert!(open1.limit.1 > 0.002, "{open1:?}");
        let v = verdict(&rows);
        assert!(
            v.contains("agrees with the periodic quotient's at 2 of 2"),
            "{v}"
        );
        assert!(v.contains("significant N^(−1/d) term at 0 of 2"), "{v}");
        // A periodic drift and a limit the open convention misses are reported as such.
        let mut shifted = rows.clone();
        for r in &mut shifted {
            r.open_tau1 = st(0.1 - 1.5 * x(r.particles), 0.002, 100);
            r.periodic_tau1 = st(0.2 + 3.0 * x(r.particles), 0.002, 100);
        }
        let v = verdict(&shifted);
        assert!(v.contains("at 1 of 2 (quantity, stress)"), "{v}");
        assert!(v.contains("significant N^(−1/d) term at 1 of 2"), "{v}");
        let csv = fits_csv(&rows);
        assert_eq!(csv.lines().count(), 5, "{csv}");
        assert!(csv.contains("10,tau1/N,open,500;1000;2000,"), "{csv}");
        assert!(weighted_line(&[(1.0, 1.0, 0.1), (1.0, 2.0, 0.1)]).is_none());
        assert!(weighted_line(&[(1.0, 1.0, 0.0), (2.0, 2.0, 0.1)]).is_none());
    }
}
