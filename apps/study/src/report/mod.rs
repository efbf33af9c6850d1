//! `study report DIR`: figures 1–9 of the study (PNG + SVG) and `report.md` that embeds them,
//! each captioned with what produced it; figures the data cannot support are listed with the
//! reason.
//!
//! DIR is a sweep folder (with `manifest.json`) or a folder whose sub-folders are sweeps (as
//! `study quick` and `study full` write them). The report goes to `DIR/report/`.

use crate::analysis::{analyse_frame, AnalysisOptions, ForceGrid};
use crate::convert::NORMALISATION;
use crate::network::{files, read_averages, read_betti_mean, read_diagrams, Averages};
use crate::plot::{
    density_color, save, txt, Chart, Figure, Legend, OrPlot, Panels, PlotError, RefLine, Series,
};
use crate::stats::{
    critical_fit_at_with_errors, critical_fit_with_errors, CriticalInterval, FitPoint, Stat,
};
use crate::sweep::{PointStatus, StatePoint, Sweep, SweepSettings};
use graph_persistence::PeriodicBox;
use ordered_float::OrderedFloat;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use suspension::error::one_line;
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

/// The paper's densest fraction in `dim` dimensions, where it measures τ1^J and draws its
/// one-fraction figures: φ_A = 0.79 in 2D, φ = 0.57 in 3D.
fn paper_densest_phi(dim: usize) -> f64 {
    if dim == 2 {
        0.79
    } else {
        0.57
    }
}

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
    /// The run shear-jammed (its marker's text): no η_r, and the network averages are those
    /// of the frames before the jam.
    pub jammed: Option<String>,
}

impl PointData {
    fn network(&self) -> PathBuf {
        self.dir.join("network")
    }
    fn run_dir(&self) -> PathBuf {
        self.dir.join(crate::sweep::RUN_SUBDIR)
    }
    fn n(&self) -> usize {
        self.point.particles
    }
    /// The imposed σ̃ on the force scale of the sweep (the paper's scale for 2D sweeps run
    /// with `monolayer-depth`): what every figure and table of the report shows.
    pub fn stress(&self) -> f64 {
        self.settings
            .force_scale
            .scaled_stress(self.point.dim, self.point.stress)
    }
    /// What multiplies `f_n/σ̃` to give the network's F (as `study network` weighted it).
    fn force_factor(&self) -> f64 {
        self.settings.force_scale.factor(self.point.dim)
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
        let mut pending = 0usize;
        for p in &sweep.manifest.points {
            let pd = sweep.point_dir(p);
            let mut jammed = None;
            match sweep.status(p) {
                PointStatus::Done => {}
                PointStatus::Jammed(m) => {
                    if !sweep.has_network(p) {
                        notes.push(format!(
                            "point {} {m} (η_r infinite): no frame past the transient, left out \
                             of the figures",
                            pd.display()
                        ));
                        continue;
                    }
                    notes.push(format!(
                        "point {} {m} (η_r infinite): its network, of the frames before the \
                         jam, is in the figures; no η_r",
                        pd.display()
                    ));
                    jammed = Some(m);
                }
                PointStatus::Pending => {
                    pending += 1;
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
                Ok(mut averages) => {
                    if jammed.is_some() {
                        // The flow stopped: whatever the rows before the jam average to is
                        // not this state's viscosity.
                        if let Some(r) = averages.rheology.as_mut() {
                            r.eta_r = None;
                            r.eta_r_err = None;
                        }
                    }
                    points.push(PointData {
                        sweep: sd.clone(),
                        settings: sweep.manifest.settings.clone(),
                        point: p.clone(),
                        simulator: std::fs::read_to_string(pd.join(crate::sweep::SIM_DONE))
                            .unwrap_or_default()
                            .trim()
                            .to_string(),
                        dir: pd,
                        averages,
                        jammed,
                    })
                }
                Err(e) => notes.push(format!(
                    "point {}: {}",
                    pd.display(),
                    crate::with_causes(&e)
                )),
            }
        }
        if pending > 0 {
            notes.push(format!(
                "{pending} of the {} points of sweep {} not started yet: left out",
                sweep.manifest.points.len(),
                sd.display()
            ));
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
    if points.iter().any(|p| p.force_factor() != 1.0) {
        rep.notes.push(format!(
            "2D sweeps run with force scale `monolayer-depth`: their σ̃ and γ̇ are shown on the \
             paper's scale (the simulator's divided by {}), and F = {} f_n/σ̃_simulator; \
             `points.csv` gives both stresses",
            crate::convert::MONOLAYER_DEPTH,
            crate::convert::MONOLAYER_DEPTH
        ));
    }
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
        let mut add = |r: anyhow::Result<Vec<FigureEntry>>, what: &str| match r {
            Ok(v) => rep.figures.extend(v),
            Err(e) => rep
                .missing
                .push(format!("{what}: {}", one_line(e.as_ref()))),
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

fn saved(fig: &impl Figure, out: &Path, stem: &str) -> anyhow::Result<()> {
    save(fig, &out.join(stem))?;
    Ok(())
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

/// The group the one-group figures draw (networks, one frame's filtration, diagram densities):
/// the 2D group with the most stresses (ties: φ closest to the paper's 0.79), or when there is
/// no 2D point the 3D one (ties: closest to 0.57).
fn pick_drawn_group(points: &[PointData]) -> Option<Group<'_>> {
    let groups = main_groups(points);
    let dim = if groups.iter().any(|(k, _)| k.0 == 2) {
        2
    } else {
        3
    };
    let paper_phi = paper_densest_phi(dim);
    groups
        .into_iter()
        .filter(|(k, _)| k.0 == dim)
        .max_by(|a, b| {
            let da = (a.0 .1 .0 - paper_phi).abs();
            let db = (b.0 .1 .0 - paper_phi).abs();
            a.1.len().cmp(&b.1.len()).then(db.total_cmp(&da))
        })
}

pub mod boundary;
mod fabric;
mod markdown;
mod network;
mod rheology;
mod topology;

use boundary::fig9_boundary;
pub use boundary::{boundary_figure, boundary_rows};
use fabric::fig10_fabric;
use markdown::write_markdown;
use network::fig2_3_network;
use rheology::{fig1_flow_curves, fig7_viscosity_topology};
use topology::{fig4_total_persistence, fig5_densities, fig6_betti_curves, fig8_spanning};

#[cfg(test)]
mod tests {
    use super::network::{clip, spread};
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
