//! Persistence of each frame's frictional network under both boundary conventions.
//!
//! The graph comes from [`crate::convert::frame_graph`] (the one conversion); this module only
//! runs the library twice per frame — `Boundary::Open` (edges across the periodic boundary
//! dropped, as the paper did) and `Boundary::Periodic` (the quotient on the torus) — with the
//! superlevel filtration stopped at the floor F = 0, and extracts the summaries the study uses.

use crate::convert::{frame_graph_scaled, ConvertError, NetworkCounts};
use graph_persistence::{persistence, Boundary, Diagram, Options, Order, Spanning};
use serde::{Deserialize, Serialize};
use suspension::frame::Frame;

/// The fixed grid of thresholds F on which β0(F) and β1(F) are sampled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForceGrid {
    /// First threshold.
    pub start: f64,
    /// Spacing.
    pub step: f64,
    /// Number of thresholds.
    pub count: usize,
}

impl Default for ForceGrid {
    /// F = 0, 0.05, …, 8 (161 values): the paper's forces F = f_n/σ̃ rarely exceed 5.
    fn default() -> Self {
        ForceGrid {
            start: 0.0,
            step: 0.05,
            count: 161,
        }
    }
}

impl ForceGrid {
    /// The threshold values.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count)
            .map(|k| self.start + self.step * k as f64)
            .collect()
    }
}

/// What to compute for each frame.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct AnalysisOptions {
    /// Fill 3-cycles with triangles (the "trivial loops" convention) before computing β1.
    pub triangles: bool,
    /// The Betti-curve grid.
    pub grid: ForceGrid,
    /// The 2D force scale.
    #[serde(default)]
    pub force_scale: crate::convert::ForceScale,
}

/// The boundary conventions, in output order.
pub const BOUNDARIES: [Boundary; 2] = [Boundary::Open, Boundary::Periodic];

/// `open` or `periodic`, as written in the outputs.
pub fn boundary_name(b: Boundary) -> &'static str {
    match b {
        Boundary::Open => "open",
        Boundary::Periodic => "periodic",
    }
}

/// One convention's results for one frame.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BoundaryResult {
    /// `open` or `periodic`.
    pub boundary: String,
    /// Frictional contacts in this convention's network (open: those not crossing the boundary).
    pub edges: usize,
    /// Edges left out by the convention (open: crossing the boundary).
    pub excluded_edges: usize,
    /// Total persistence of dimension 0, essential classes closed at the floor F = 0.
    pub tau0: f64,
    /// Total persistence of dimension 1, same convention.
    pub tau1: f64,
    /// β0 at the floor (connected components of the whole network, isolated particles included
    /// as the library counts them).
    pub beta0_end: usize,
    /// β1 at the floor (independent loops of the whole network).
    pub beta1_end: usize,
    /// Points of the dimension-1 diagram.
    pub loops: usize,
    /// Of those, loops that wind: births that gave their component a winding it did not hold
    /// (periodic only; 0 under open). A property of the network, not of the algorithm.
    pub winding_loops: usize,
    /// Periodic only: the winding rank at the floor, the most independent directions in which
    /// one component wraps the box (0 under open).
    #[serde(default)]
    pub winding_rank: usize,
    /// Periodic only: thresholds at which the winding rank reaches 1, 2(, 3), and at which each
    /// axis is first spanned (`None`: never above the floor).
    pub spanning: Option<Spanning>,
    /// β0 on the force grid.
    pub beta0: Vec<usize>,
    /// β1 on the force grid.
    pub beta1: Vec<usize>,
    /// Where essential classes are closed (the floor).
    pub end: f64,
    /// The diagrams (index = dimension).
    pub diagrams: Vec<Diagram>,
}

/// Both conventions' results for one frame.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FrameResult {
    /// 0-based index in file order.
    pub frame: usize,
    /// Accumulated strain.
    pub strain: f64,
    /// Stress that normalised F.
    pub stress: f64,
    /// Network counts (particles, contacts, frictional, crossing…).
    pub counts: NetworkCountsOut,
    /// Open convention, then periodic.
    pub results: Vec<BoundaryResult>,
    /// The frictional contacts' fabric in the flow–gradient plane (`None` without any).
    #[serde(default)]
    pub fabric: Option<crate::fabric::Fabric>,
}

/// Serialisable copy of [`NetworkCounts`].
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct NetworkCountsOut {
    /// Particles.
    pub particles: usize,
    /// Contacts (frictionless + frictional).
    pub contacts: usize,
    /// Frictional contacts.
    pub frictional: usize,
    /// Sliding frictional contacts.
    pub sliding: usize,
    /// Frictional contacts across the periodic boundary.
    pub crossing: usize,
}

impl From<NetworkCounts> for NetworkCountsOut {
    fn from(c: NetworkCounts) -> Self {
        NetworkCountsOut {
            particles: c.particles,
            contacts: c.contacts,
            frictional: c.frictional,
            sliding: c.sliding,
            crossing: c.crossing,
        }
    }
}

/// Why a frame could not be analysed.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// Conversion failed.
    #[error(transparent)]
    Convert(#[from] ConvertError),
    /// The library failed.
    #[error("frame {frame} (strain {strain}), {boundary} boundary: {message}")]
    Persistence {
        /// Frame index.
        frame: usize,
        /// Its strain.
        strain: f64,
        /// Convention.
        boundary: &'static str,
        /// Library message.
        message: String,
    },
}

/// The library options of one convention (superlevel, floor 0).
pub fn library_options(boundary: Boundary, triangles: bool) -> Options {
    Options {
        order: Order::Superlevel,
        floor: 0.0,
        boundary,
        triangles,
        ..Options::default()
    }
}

/// Persistence of one frame under both conventions.
pub fn analyse_frame(
    index: usize,
    frame: &Frame,
    opts: &AnalysisOptions,
) -> Result<FrameResult, AnalysisError> {
    let (graph, counts) = frame_graph_scaled(frame, opts.force_scale)?;
    let grid = opts.grid.values();
    let mut results = Vec::with_capacity(2);
    for b in BOUNDARIES {
        let p = persistence(&graph, &library_options(b, opts.triangles)).map_err(|e| {
            AnalysisError::Persistence {
                frame: index,
                strain: frame.strain,
                boundary: boundary_name(b),
                message: e.to_string(),
            }
        })?;
        let d1 = p.diagrams.get(1);
        let loops = d1.map_or(0, |d| d.pairs.len());
        let winding_loops = p.winding_loops();
        let beta0_end = p.diagrams.first().map_or(0, |d| d.essential_count());
        let beta1_end = d1.map_or(0, |d| d.essential_count());
        results.push(BoundaryResult {
            boundary: boundary_name(b).to_string(),
            edges: p.edges,
            excluded_edges: p.excluded_edges,
            tau0: p.total_persistence(0),
            tau1: p.total_persistence(1),
            beta0_end,
            beta1_end,
            loops,
            winding_loops,
            winding_rank: p.spanning.as_ref().map_or(0, |s| {
                s.rank_thresholds.iter().filter(|t| t.is_some()).count()
            }),
            spanning: p.spanning.clone(),
            beta0: {
                let c = p.betti_curve(0);
                grid.iter().map(|&t| c.at(t)).collect()
            },
            beta1: {
                let c = p.betti_curve(1);
                grid.iter().map(|&t| c.at(t)).collect()
            },
            end: p.end,
            diagrams: p.diagrams.clone(),
        });
    }
    Ok(FrameResult {
        frame: index,
        strain: frame.strain,
        stress: frame.stress,
        counts: counts.into(),
        results,
        fabric: crate::fabric::frame_fabric(frame),
    })
}
