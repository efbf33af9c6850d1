//! `study report DIR`: figures 1–9 of the study (PNG + SVG) and `report.md` that embeds them,
//! each captioned with what produced it; figures the data cannot support are listed with the
//! reason.
//!
//! DIR is a sweep folder (with `manifest.json`) or a folder whose sub-folders are sweeps (as
//! `study quick` and `study full` write them). The report goes to `DIR/report/`.

use crate::analysis::{analyse_frame, AnalysisOptions, ForceGrid};
use crate::boundary::{table_csv, table_markdown, verdict, BoundaryRow};
use crate::convert::NORMALISATION;
use crate::network::{files, read_averages, read_betti_mean, read_diagrams, Averages};
use crate::plot::{
    density_color, save, txt, Chart, Figure, Legend, OrPlot, Panels, PlotError, RefLine, Series,
};
use crate::source::load_run;
use crate::stats::{critical_fit_with_errors, CriticalInterval, FitPoint, Stat};
use crate::sweep::{PointStatus, StatePoint, Sweep, SweepSettings};
use graph_persistence::PeriodicBox;
use ordered_float::OrderedFloat;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use suspension::frame::{Frame, InteractionKind};

/// The paper's thresholds of its filtration figure (2D φ_A = 0.76, σ̃ = 10), on its scale.
pub const PAPER_FILTRATION_THRESHOLDS: [f64; 8] = [4.0, 3.0, 2.0, 1.6, 1.3, 1.0, 0.5, 0.0];

/// Thresholds drawn in figure 2b (and marked in figure 3) for a frame whose largest F is
/// `fmax`: the paper's when its frame reaches their top, else the same fractions of `fmax`
/// (rounded down to two significant digits), so that no panel is empty whatever the force
/// scale.
pub fn filtration_thresholds(fmax: f64) -> Vec<f64> {
    let top = PAPER_FILTRATION_THRESHOLDS[0];
    if !(fmax.is_finite() && fmax > 0.0) || fmax >= top {
        return PAPER_FILTRATION_THRESHOLDS.to_vec();
    }
    PAPER_FILTRATION_THRESHOLDS
        .iter()
        .map(|&t| {
            let x = t / top * fmax * 0.95;
            if x <= 0.0 {
                return 0.0;
            }
            let unit = 10f64.powf(x.log10().floor() - 1.0);
            (x / unit).floor() * unit
        })
        .collect()
}
/// The paper's exponent of `η_r ∝ ((τ1^J − τ1)/N)^α`.
pub const PAPER_EXPONENT: f64 = -1.8;
/// The paper's τ1^J/N: 2D (φ_A = 0.79) and 3D (φ = 0.57).
pub const PAPER_TAU1J: [(usize, f64); 2] = [(2, 0.42), (3, 0.34)];

/// One complete state point with its averages.
#[derive(Clone, Debug)]
pub struct PointData {
    /// The sweep folder it belongs to.
    pub sweep: PathBuf,
    /// Settings of that sweep.
    pub settings: SweepSettings,
    /// The point.
    pub point: StatePoint,
    /// Its folder.
    pub dir: PathBuf,
    /// Its averages.
    pub averages: Averages,
    /// The simulator's description (from the `sim.done` marker).
    pub simulator: String,
}

impl PointData {
    fn network(&self) -> PathBuf {
        self.dir.join("network")
    }
    fn run_dir(&self) -> PathBuf {
        self.dir.join("sim")
    }
    fn n(&self) -> usize {
        self.point.particles
    }
}

/// Why the report failed as a whole (single figures fail softly, into the "missing" list).
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// No sweep found.
    #[error("{0}: no sweep found (expected manifest.json here or in a sub-folder)")]
    NoSweep(PathBuf),
    /// I/O.
    #[error("{path}: {message}")]
    Io {
        /// Path.
        path: PathBuf,
        /// Message.
        message: String,
    },
}

/// Sweep folders under `dir`: itself and sub-folders (two levels) holding a manifest.
pub fn find_sweeps(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if dir.join(crate::sweep::MANIFEST).is_file() {
        out.push(dir.to_path_buf());
    }
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .filter(|p| p.is_dir())
                .collect()
        })
        .unwrap_or_default();
    subs.sort();
    for s in subs {
        if s.file_name()
            .is_some_and(|n| n == "points" || n == "report")
        {
            continue;
        }
        if s.join(crate::sweep::MANIFEST).is_file() {
            out.push(s);
        } else {
            let mut subs2: Vec<PathBuf> = std::fs::read_dir(&s)
                .map(|rd| {
                    rd.flatten()
                        .map(|e| e.path())
                        .filter(|p| p.join(crate::sweep::MANIFEST).is_file())
                        .collect()
                })
                .unwrap_or_default();
            subs2.sort();
            out.extend(subs2);
        }
    }
    out
}

/// Every complete point of every sweep under `dir`, with notes on what was skipped.
pub fn collect(dir: &Path) -> Result<(Vec<PointData>, Vec<String>), ReportError> {
    let sweeps = find_sweeps(dir);
    if sweeps.is_empty() {
        return Err(ReportError::NoSweep(dir.to_path_buf()));
    }
    let mut points = Vec::new();
    let mut notes = Vec::new();
    for sd in sweeps {
        let sweep = match Sweep::open(&sd) {
            Ok(s) => s,
            Err(e) => {
                notes.push(format!("skipped sweep {}: {e}", sd.display()));
                continue;
            }
        };
        for p in &sweep.manifest.points {
            let pd = sweep.point_dir(p);
            match sweep.status(p) {
                PointStatus::Done => {}
                PointStatus::Jammed(m) => {
                    notes.push(format!(
                        "point {} {m} (η_r infinite): no steady state, left out of the figures",
                        pd.display()
                    ));
                    continue;
                }
                other => {
                    notes.push(format!(
                        "point {} not complete ({other:?}): left out",
                        pd.display()
                    ));
                    continue;
                }
            }
            match read_averages(&pd.join("network").join(files::AVERAGES_JSON)) {
                Ok(averages) => points.push(PointData {
                    sweep: sd.clone(),
                    settings: sweep.manifest.settings.clone(),
                    point: p.clone(),
                    simulator: std::fs::read_to_string(pd.join(crate::sweep::SIM_DONE))
                        .unwrap_or_default()
                        .trim()
                        .to_string(),
                    dir: pd,
                    averages,
                }),
                Err(e) => notes.push(format!("point {}: {e}", pd.display())),
            }
        }
    }
    Ok((points, notes))
}

/// A figure entry of the report.
#[derive(Clone, Debug)]
pub struct FigureEntry {
    /// Number (1–9, with letters for parts).
    pub number: String,
    /// File stem inside the report folder.
    pub stem: String,
    /// Caption: what is shown and what produced it.
    pub caption: String,
}

/// What the report contains.
#[derive(Clone, Debug, Default)]
pub struct ReportSummary {
    /// Folder written.
    pub dir: PathBuf,
    /// Figures made.
    pub figures: Vec<FigureEntry>,
    /// Figures not made, with the reason.
    pub missing: Vec<String>,
    /// Notes (skipped points…).
    pub notes: Vec<String>,
}

/// A packing fraction as a map key, ordered numerically.
type Phi = OrderedFloat<f64>;

/// A series key: (dimension, φ, N).
type GroupKey = (usize, Phi, usize);
/// One series: its key and its state points.
type Group<'a> = (GroupKey, Vec<&'a PointData>);

/// Groups of points with the same (dim, φ, N), stresses ascending.
fn groups(points: &[PointData]) -> BTreeMap<GroupKey, Vec<&PointData>> {
    let mut g: BTreeMap<GroupKey, Vec<&PointData>> = BTreeMap::new();
    for p in points {
        g.entry((p.point.dim, OrderedFloat(p.point.phi), p.n()))
            .or_default()
            .push(p);
    }
    for v in g.values_mut() {
        v.sort_by(|a, b| a.point.stress.total_cmp(&b.point.stress));
        v.dedup_by(|a, b| a.point.stress == b.point.stress);
    }
    g
}

/// For each (dim, φ), the main N: the one with the most stresses; ties go to the N used at
/// the most packing fractions of that dimension (the sweep's main size, not a size-study
/// extra), then to the larger N. These are the series of figures 1–8.
fn main_groups(points: &[PointData]) -> Vec<Group<'_>> {
    let g = groups(points);
    let mut phis_of_n: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    for k in g.keys() {
        *phis_of_n.entry((k.0, k.2)).or_default() += 1;
    }
    let mut best: BTreeMap<(usize, Phi), Group> = BTreeMap::new();
    let score = |k: &GroupKey, v: &Vec<&PointData>| (v.len(), phis_of_n[&(k.0, k.2)], k.2);
    for (k, v) in g {
        let slot = best.entry((k.0, k.1)).or_insert_with(|| (k, v.clone()));
        if score(&k, &v) > score(&slot.0, &slot.1) {
            *slot = (k, v);
        }
    }
    best.into_values().collect()
}

fn group_label(k: &GroupKey) -> String {
    let sym = if k.0 == 2 { "φ_A" } else { "φ" };
    format!("{}D {sym} = {}, N = {}", k.0, k.1, k.2)
}

fn stat_series(
    label: String,
    color: usize,
    pts: &[&PointData],
    x: impl Fn(&PointData) -> f64,
    y: impl Fn(&PointData) -> Stat,
    dashed: bool,
) -> Series {
    let mut points = Vec::new();
    let mut err = Vec::new();
    for p in pts {
        let s = y(p);
        points.push((x(p), s.m()));
        err.push(s.e());
    }
    Series {
        label,
        points,
        y_err: Some(err),
        color,
        line: true,
        markers: true,
        dashed,
    }
}

/// Build the whole report.
pub fn make_report(dir: &Path) -> Result<ReportSummary, ReportError> {
    let (points, notes) = collect(dir)?;
    let out = dir.join("report");
    std::fs::create_dir_all(&out).map_err(|e| ReportError::Io {
        path: out.clone(),
        message: e.to_string(),
    })?;
    let mut rep = ReportSummary {
        dir: out.clone(),
        notes,
        ..Default::default()
    };
    let table = out.join("points.csv");
    let jammed = crate::points::jammed_points(dir);
    crate::network::write_atomic(
        &table,
        crate::points::points_csv(&points, &jammed).as_bytes(),
    )
    .map_err(|e| ReportError::Io {
        path: table.clone(),
        message: e.to_string(),
    })?;
    if points.is_empty() {
        rep.missing
            .push("every figure: no complete state point was found".into());
    } else {
        let mut add = |r: Result<Vec<FigureEntry>, String>, what: &str| match r {
            Ok(v) => rep.figures.extend(v),
            Err(e) => rep.missing.push(format!("{what}: {e}")),
        };
        add(fig1_flow_curves(&points, &out), "Figure 1 (flow curves)");
        add(
            fig2_3_network(&points, &out),
            "Figures 2–3 (network, filtration, Betti curves, diagrams)",
        );
        add(
            fig4_total_persistence(&points, &out),
            "Figure 4 (τ0, τ1 vs σ̃)",
        );
        add(
            fig5_densities(&points, &out),
            "Figure 5 (β0 diagram densities)",
        );
        add(
            fig6_betti_curves(&points, &out),
            "Figure 6 (β0/N, β1/N curves)",
        );
        add(
            fig7_viscosity_topology(&points, &out),
            "Figure 7 (η_r vs τ1/N)",
        );
        add(
            fig8_spanning(&points, &out),
            "Figure 8 (spanning thresholds)",
        );
        add(fig9_boundary(&points, &out), "Figure 9 (boundary study)");
        add(
            fig10_fabric(&points, &out),
            "Figure 10 (fabric of the frictional network)",
        );
    }
    write_markdown(&rep, &points, dir)?;
    Ok(rep)
}

fn entry(number: &str, stem: &str, caption: String) -> FigureEntry {
    FigureEntry {
        number: number.into(),
        stem: stem.into(),
        caption,
    }
}

fn saved(fig: &impl Figure, out: &Path, stem: &str) -> Result<(), String> {
    save(fig, &out.join(stem))
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn provenance(pts: &[&PointData]) -> String {
    let mut sims: Vec<String> = pts.iter().map(|p| p.simulator.clone()).collect();
    sims.sort();
    sims.dedup();
    let mut sweeps: Vec<String> = pts
        .iter()
        .map(|p| {
            p.sweep
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default()
        })
        .collect();
    sweeps.sort();
    sweeps.dedup();
    let transient = pts.first().map_or(1.0, |p| p.settings.transient);
    format!(
        "Data: sweep folder(s) {}; simulator: {}; averages over frames with strain ≥ {transient} (transient dropped).",
        sweeps.join(", "),
        sims.join("; ")
    )
}

// ---------------------------------------------------------------- figure 1

fn fig1_flow_curves(points: &[PointData], out: &Path) -> Result<Vec<FigureEntry>, String> {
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
        let gdot = |p: &PointData| {
            p.averages
                .rheology
                .as_ref()
                .map_or(f64::NAN, |r| r.shear_rate.m())
        };
        // η_r = σ̃/⟨γ̇⟩: its spread from the spread of γ̇ to first order.
        let eta_err = |p: &PointData| {
            let r = p.averages.rheology.as_ref();
            let g = r.map_or(f64::NAN, |r| r.shear_rate.m());
            let sg = r.map_or(f64::NAN, |r| r.shear_rate.s());
            p.point.stress * sg / (g * g)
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
            points: with.iter().map(|p| (p.point.stress, eta(p))).collect(),
            y_err: Some(with.iter().map(|p| eta_err(p)).collect()),
            color: c,
            line: true,
            markers: true,
            dashed: false,
        });
    }
    if used.is_empty() {
        return Err("no point has a rheology series (rheology.csv / data_*)".into());
    }
    let fig = Panels {
        title: "Flow curves: relative viscosity η_r (stress-controlled: η_r = σ̃ / mean shear rate)"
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
            "Flow curves: η_r = σ̃/⟨γ̇/γ̇0⟩ against the mean shear rate (left) and the imposed stress \
             (right), one curve per (dimension, φ, N); error bars: first-order spread of η_r from the \
             standard deviation of γ̇ over frames. {}",
            provenance(&used)
        ),
    )])
}

// ---------------------------------------------------------------- figures 2 and 3

/// A drawn network panel.
struct NetPanel {
    title: String,
    frame: Frame,
    /// Draw only frictional contacts with F ≥ threshold (the filtration view).
    threshold: Option<f64>,
}

struct NetworkFigure {
    title: String,
    grid: (usize, usize),
    panel: u32,
    panels: Vec<NetPanel>,
    legend: String,
}

/// Clip segment a→b to the rectangle [0, lx] × [0, ly] (Liang–Barsky).
fn clip(a: (f64, f64), b: (f64, f64), lx: f64, ly: f64) -> Option<((f64, f64), (f64, f64))> {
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
    let [lx, ly, _] = f.box_lengths;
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
    let grey = RGBColor(175, 175, 175);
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
    let bx = PeriodicBox::new_2d(lx, ly)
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
        let fval = it.fn_total / f.stress;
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

fn pick_2d_group(points: &[PointData]) -> Option<Group<'_>> {
    // The 2D group with the most stresses; ties: φ closest to the paper's 0.79.
    main_groups(points)
        .into_iter()
        .filter(|(k, _)| k.0 == 2)
        .max_by(|a, b| {
            let da = (a.0 .1 .0 - 0.79).abs();
            let db = (b.0 .1 .0 - 0.79).abs();
            a.1.len().cmp(&b.1.len()).then(db.total_cmp(&da))
        })
}

fn last_frame(p: &PointData) -> Result<Frame, String> {
    let run = load_run(&p.run_dir()).map_err(|e| e.to_string())?;
    run.frames.last().cloned().ok_or_else(|| "no frames".into())
}

/// `k` indices spread evenly over `0..n`, ends included.
fn spread(n: usize, k: usize) -> Vec<usize> {
    if n <= k {
        return (0..n).collect();
    }
    let mut idx: Vec<usize> = (0..k)
        .map(|i| (i * (n - 1) + (k - 1) / 2) / (k - 1))
        .collect();
    idx.dedup();
    idx
}

fn fig2_3_network(points: &[PointData], out: &Path) -> Result<Vec<FigureEntry>, String> {
    let (key, group) =
        pick_2d_group(points).ok_or("no 2D state point (the network drawings are 2D)")?;
    let chosen = spread(group.len(), 4);
    let mut panels = Vec::new();
    for &i in &chosen {
        let p = group[i];
        let f = last_frame(p)?;
        panels.push(NetPanel {
            title: format!("σ̃ = {}, strain γ = {:.2}", p.point.stress, f.strain),
            frame: f,
            threshold: None,
        });
    }
    let has_lubrication = panels.iter().any(|p| {
        p.frame
            .interactions
            .iter()
            .any(|i| i.kind == InteractionKind::Lubrication)
    });
    let cols = panels.len().min(4);
    let rows = panels.len().div_ceil(cols.max(1));
    let fig = NetworkFigure {
        title: format!("Interaction networks, {} (last frame of each run)", group_label(&key)),
        grid: (rows, cols),
        panel: 520,
        panels,
        legend: format!(
            "red: frictional contacts, green: frictionless contacts, blue: lubrication pairs{}; line width ∝ F = f_n/σ̃",
            if has_lubrication { "" } else { " (none in these frames)" }
        ),
    };
    saved(&fig, out, "fig2a_networks")?;
    // The filtration of one frame: the largest stress of the group.
    let p = group[group.len() - 1];
    let frame = last_frame(p)?;
    let fmax = frame
        .interactions
        .iter()
        .filter(|i| i.kind == InteractionKind::Frictional)
        .map(|i| i.fn_total / frame.stress)
        .fold(0.0, f64::max);
    let thresholds = filtration_thresholds(fmax);
    let fpanels = thresholds
        .iter()
        .map(|&t| NetPanel {
            title: format!("F ≥ {t}"),
            frame: frame.clone(),
            threshold: Some(t),
        })
        .collect();
    let fig = NetworkFigure {
        title: format!(
            "Filtration of the frictional network, {}, σ̃ = {}, γ = {:.2}",
            group_label(&key),
            p.point.stress,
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
                "The 2D interaction network at {} stresses ({}): last frame of each run; red frictional \
                 (sticking or sliding) contacts, green frictionless contacts, blue lubrication pairs, line \
                 width ∝ F = f_n/σ̃; segments across the periodic boundary are drawn on both sides. {}",
                chosen.len(),
                group_label(&key),
                provenance(&group)
            ),
        ),
        entry(
            "2b",
            "fig2b_filtration",
            format!(
                "Superlevel filtration of one frame (σ̃ = {}, strain {:.2}): frictional contacts with F ≥ t \
                 for t = {}; the largest F in this frame is {:.2} (the paper's frame reaches 6, so its \
                 thresholds 4, 3, 2, 1.6, 1.3, 1, 0.5, 0 are scaled to this frame's largest force when \
                 it is below 4).",
                p.point.stress,
                frame.strain,
                thresholds
                    .iter()
                    .map(|t| format!("{t}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                fmax
            ),
        ),
    ];
    entries.extend(fig3_one_frame(&frame, p, &key, &thresholds, out)?);
    Ok(entries)
}

fn fig3_one_frame(
    frame: &Frame,
    p: &PointData,
    key: &GroupKey,
    thresholds: &[f64],
    out: &Path,
) -> Result<Vec<FigureEntry>, String> {
    let fmax = frame
        .interactions
        .iter()
        .filter(|i| i.kind == InteractionKind::Frictional)
        .map(|i| i.fn_total / frame.stress)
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
            ..Default::default()
        },
    )
    .map_err(|e| e.to_string())?;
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
                .filter_map(|q| q.death.map(|de| (q.birth, de)))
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
            p.point.stress,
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

// ---------------------------------------------------------------- figure 4

fn fig4_total_persistence(points: &[PointData], out: &Path) -> Result<Vec<FigureEntry>, String> {
    let gs = main_groups(points);
    let mut charts = Vec::new();
    let mut any = false;
    for dim in [2usize, 3] {
        for (q, sym) in [("tau0", "τ0"), ("tau1", "τ1")] {
            let mut series = Vec::new();
            for (c, (k, v)) in gs.iter().filter(|(k, _)| k.0 == dim).enumerate() {
                for (b, dashed) in [("periodic", false), ("open", true)] {
                    series.push(stat_series(
                        format!("{} ({b})", group_label(k)),
                        c,
                        v,
                        |p| p.point.stress,
                        |p| p.averages.get(b, q),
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
        return Err("no state points".into());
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

fn fig5_densities(points: &[PointData], out: &Path) -> Result<Vec<FigureEntry>, String> {
    let (key, group) = pick_2d_group(points).ok_or("no 2D state point")?;
    let mut panels = Vec::new();
    let mut hi: f64 = 0.0;
    for p in &group {
        let recs = read_diagrams(&p.network().join(files::DIAGRAMS))?;
        let mut pts = Vec::new();
        let mut ess = 0;
        for r in recs
            .iter()
            .filter(|r| r.boundary == "periodic" && r.strain >= p.settings.transient)
        {
            if let Some(d) = r.diagrams.first() {
                for q in &d.pairs {
                    match q.death {
                        Some(de) => {
                            hi = hi.max(q.birth);
                            pts.push((q.birth, de));
                        }
                        None => ess += 1,
                    }
                }
            }
        }
        panels.push((format!("σ̃ = {}", p.point.stress), pts, ess));
    }
    if panels.iter().all(|p| p.1.is_empty()) {
        return Err("no finite β0 points after the transient".into());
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
             panel titles but not drawn.{phi_note} {}",
            provenance(&group)
        ),
    )])
}

// ---------------------------------------------------------------- figure 6

fn fig6_betti_curves(points: &[PointData], out: &Path) -> Result<Vec<FigureEntry>, String> {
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
                        label: format!("σ̃ = {}", p.point.stress),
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
        return Err("no mean Betti curves (betti_mean.csv)".into());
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

// ---------------------------------------------------------------- figure 7

fn fig7_viscosity_topology(points: &[PointData], out: &Path) -> Result<Vec<FigureEntry>, String> {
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
        for (c, b) in ["open", "periodic"].iter().enumerate() {
            let fit_points: Vec<FitPoint> = pts
                .iter()
                .map(|p| {
                    let tau = p.averages.get(b, "tau1_per_n");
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
        return Err("no state point has both rheology and τ1".into());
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

// ---------------------------------------------------------------- figure 8

fn fig8_spanning(points: &[PointData], out: &Path) -> Result<Vec<FigureEntry>, String> {
    let gs = main_groups(points);
    let mut thr = Vec::new();
    let mut frac = Vec::new();
    for (c, (k, v)) in gs.iter().enumerate() {
        let ranks = if k.0 == 2 { 2 } else { 3 };
        for r in 1..=ranks {
            let name = format!("span_rank{r}");
            let dashed = r > 1;
            thr.push(stat_series(
                format!("{} rank {r}", group_label(k)),
                c,
                v,
                |p| p.point.stress,
                |p| p.averages.get("periodic", &name),
                dashed,
            ));
            frac.push(Series {
                label: format!("{} rank {r}", group_label(k)),
                points: v
                    .iter()
                    .map(|p| {
                        let f = p
                            .averages
                            .convention("periodic")
                            .and_then(|c| c.spanning_fraction.get(&name).copied())
                            .unwrap_or(f64::NAN);
                        (p.point.stress, f)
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

// ---------------------------------------------------------------- figure 9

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
                stress: p.point.stress,
                particles: p.n(),
                open_tau0: a.get("open", "tau0_per_n"),
                periodic_tau0: a.get("periodic", "tau0_per_n"),
                open_tau1: a.get("open", "tau1_per_n"),
                periodic_tau1: a.get("periodic", "tau1_per_n"),
                winding_per_component: a.get("periodic", "winding_loops_per_component"),
                winding_rank: a.get("periodic", "winding_rank"),
                span_rank1: a.get("periodic", "span_rank1"),
            });
        }
    }
    rows
}

/// Figure 9 from boundary rows (also used by `study boundary`).
pub fn boundary_figure(rows: &[BoundaryRow], out: &Path, stem: &str) -> Result<(), String> {
    let mut ns: Vec<usize> = rows.iter().map(|r| r.particles).collect();
    ns.sort();
    ns.dedup();
    let mut stresses: Vec<f64> = rows.iter().map(|r| r.stress).collect();
    stresses.sort_by(f64::total_cmp);
    stresses.dedup();
    let series_vs_n = |pick: fn(&BoundaryRow) -> Stat, dashed: bool, tag: &str| -> Vec<Series> {
        stresses
            .iter()
            .enumerate()
            .map(|(c, &s)| {
                let at: Vec<&BoundaryRow> = rows.iter().filter(|r| r.stress == s).collect();
                Series {
                    label: format!("σ̃ = {s} ({tag})"),
                    points: at
                        .iter()
                        .map(|r| (r.particles as f64, pick(r).m()))
                        .collect(),
                    y_err: Some(at.iter().map(|r| pick(r).e()).collect()),
                    color: c,
                    line: true,
                    markers: true,
                    dashed,
                }
            })
            .collect()
    };
    let mut c0 = series_vs_n(|r| r.open_tau0, true, "open");
    c0.extend(series_vs_n(|r| r.periodic_tau0, false, "periodic"));
    let mut c1 = series_vs_n(|r| r.open_tau1, true, "open");
    c1.extend(series_vs_n(|r| r.periodic_tau1, false, "periodic"));
    let wind = series_vs_n(|r| r.winding_per_component, false, "periodic");
    let head = rows.first().map_or(String::new(), |r| {
        let sym = if r.dim == 2 { "φ_A" } else { "φ" };
        format!("{}D, {sym} = {}", r.dim, r.phi)
    });
    let fig = Panels {
        title: format!(
            "Boundary study, {head}: open convention (dashed) vs periodic quotient (solid)"
        ),
        grid: (1, 3),
        panel_size: (640, 560),
        charts: vec![
            Chart {
                title: "τ0/N vs N".into(),
                x_label: "particles N".into(),
                y_label: "τ0/N (mean ± standard error)".into(),
                log_x: true,
                series: c0,
                ..Default::default()
            },
            Chart {
                title: "τ1/N vs N".into(),
                x_label: "particles N".into(),
                y_label: "τ1/N (mean ± standard error)".into(),
                log_x: true,
                series: c1,
                ..Default::default()
            },
            Chart {
                title: "Winding loops per component".into(),
                x_label: "particles N".into(),
                y_label: "winding loops / components at F = 0".into(),
                log_x: true,
                series: wind,
                ..Default::default()
            },
        ],
    };
    saved(&fig, out, stem)
}

fn fig9_boundary(points: &[PointData], out: &Path) -> Result<Vec<FigureEntry>, String> {
    let rows = boundary_rows(points);
    if rows.is_empty() {
        return Err(
            "needs the same (dimension, φ) at two or more system sizes N; run `study boundary` (it writes a \
             sweep the report picks up)"
                .into(),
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
            format!("fig9_boundary_{d}d_phi{phi}")
        };
        boundary_figure(rs, out, &stem)?;
        crate::network::write_atomic(&out.join(format!("{stem}.csv")), table_csv(rs).as_bytes())
            .map_err(|e| e.to_string())?;
        entries.push(entry(
            "9",
            &stem,
            format!(
                "Boundary study ({d}D, φ = {phi}): τ0/N, τ1/N and the winding loops per component against N \
                 for each σ̃, open (dashed) vs periodic (solid), mean ± standard error over frames after the \
                 transient (block averaging: frames are correlated); table in {stem}.csv and below.\n\n{}\n{}",
                table_markdown(rs),
                verdict(rs)
            ),
        ));
    }
    Ok(entries)
}

// ---------------------------------------------------------------- figure 10

fn fig10_fabric(points: &[PointData], out: &Path) -> Result<Vec<FigureEntry>, String> {
    let gs = main_groups(points);
    let mut anisotropy = Vec::new();
    let mut angle = Vec::new();
    for (c, (k, v)) in gs.iter().enumerate() {
        let label = group_label(k);
        let x = |p: &PointData| p.point.stress;
        anisotropy.push(stat_series(
            label.clone(),
            c,
            v,
            x,
            |p| p.averages.get("periodic", "fabric_anisotropy"),
            false,
        ));
        angle.push(stat_series(
            label,
            c,
            v,
            x,
            |p| p.averages.get("periodic", "fabric_angle"),
            false,
        ));
    }
    let measured = |s: &Vec<Series>| s.iter().any(|s| s.points.iter().any(|p| p.1.is_finite()));
    if !measured(&anisotropy) {
        return Err("no frame with frictional contacts".into());
    }
    let fig = Panels {
        title: "Fabric of the frictional contacts in the flow–gradient plane".into(),
        grid: (1, 2),
        panel_size: (720, 540),
        charts: vec![
            Chart {
                title: "Anisotropy of the fabric tensor ⟨n nᵀ⟩".into(),
                x_label: "imposed stress σ̃".into(),
                y_label: "anisotropy (0 isotropic, 1 one direction; mean ± s.e.)".into(),
                log_x: true,
                series: anisotropy,
                ..Default::default()
            },
            Chart {
                title: "Principal direction (compression axis: 135°)".into(),
                x_label: "imposed stress σ̃".into(),
                y_label: "angle from the flow direction, degrees (mean ± s.e.)".into(),
                log_x: true,
                series: angle,
                y_range: Some((0.0, 180.0)),
                ..Default::default()
            },
        ],
    };
    saved(&fig, out, "fig10_fabric")?;
    let used: Vec<&PointData> = gs.iter().flat_map(|(_, v)| v.iter().copied()).collect();
    Ok(vec![entry(
        "10",
        "fig10_fabric",
        format!(
            "The paper's first claim, measured: chains along the compression axis at low stress, isotropic \
             loops at high stress. For each frame, the fabric tensor R = ⟨n nᵀ⟩ of the frictional contacts' \
             unit normals, projected on the flow (x) – gradient (y) plane: its anisotropy \
             √((Rxx − Ryy)² + 4Rxy²)/(Rxx + Ryy) (left) and the angle of its principal axis from the flow \
             direction (right; the compression axis of the shear is at 135°); mean ± standard error over the \
             frames after the transient. {}",
            provenance(&used)
        ),
    )])
}

// ---------------------------------------------------------------- markdown

fn write_markdown(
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
                p.point.stress,
                a.convention("periodic").map_or(0, |c| c.frames),
                a.rheology
                    .as_ref()
                    .and_then(|r| r.eta_r)
                    .map_or("–".into(), |e| format!("{e:.2}")),
                a.get("periodic", "tau0").show(2),
                a.get("periodic", "tau1").show(2),
                a.get("open", "tau1").show(2),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filtration_panels_are_never_empty() {
        // A frame on the paper's scale keeps the paper's thresholds.
        assert_eq!(
            filtration_thresholds(5.8),
            PAPER_FILTRATION_THRESHOLDS.to_vec()
        );
        // A 2D frame on the area scale (largest F 1.6): every threshold at or below its top.
        let t = filtration_thresholds(1.6);
        assert_eq!(t.len(), 8);
        assert!(t[0] <= 1.6 * 0.95 && t[0] > 1.4, "{t:?}");
        assert!(t.windows(2).all(|w| w[0] > w[1]), "{t:?}");
        assert_eq!(t[7], 0.0);
        assert_eq!(
            filtration_thresholds(f64::NAN),
            PAPER_FILTRATION_THRESHOLDS.to_vec()
        );
    }

    #[test]
    fn clipping_keeps_the_inside_part() {
        let (a, b) = clip((9.0, 5.0), (11.0, 5.0), 10.0, 10.0).unwrap();
        assert_eq!((a, b), ((9.0, 5.0), (10.0, 5.0)));
        assert!(clip((11.0, 5.0), (12.0, 5.0), 10.0, 10.0).is_none());
    }

    #[test]
    fn spread_picks_ends() {
        assert_eq!(spread(7, 4), vec![0, 2, 4, 6]);
        assert_eq!(spread(3, 4), vec![0, 1, 2]);
    }
}
