//! The one place where a suspension [`Frame`] becomes a library [`WeightedGraph`].
//!
//! The network is the set of **frictional contacts** (sticking or sliding), each weighted by its
//! normalised normal contact force `F = fn_total / frame.stress` (the model: `F = f_n/(σ̃ a²)`
//! with a = 1 and f_n in units of the critical load F0; `frame.stress` is the imposed σ̃ under
//! stress control, the measured shear stress under rate control). Each edge carries the frame's
//! lattice shift of `j` seen from `i`, and the graph is built on the `dim`-torus, so the same
//! graph serves the open convention (the library drops shifted edges) and the periodic quotient.

use graph_persistence::{Edge, GraphError, WeightedGraph};
use serde::{Deserialize, Serialize};
use suspension::frame::{Frame, InteractionKind};

/// The normalisation written into every output's metadata, so a reader can undo it.
pub const NORMALISATION: &str = "F = fn_total / frame.stress: the normal contact force \
(spring + dashpot, in units of the critical load F0, a = 1) divided by the frame's stress \
(the imposed stress sigma/sigma0 under stress control, the measured shear stress under rate \
control); network = frictional contacts (sticking or sliding) only";

/// The diameter of the large particles, `2 × 1.4 a`: the depth some versions of the reference
/// simulator gave a 2D monolayer when turning forces into a stress.
pub const MONOLAYER_DEPTH: f64 = 2.8;

/// What a 2D stress is divided by, which sets the scale of `F` in 2D (3D has one convention).
///
/// The simulator, like the reference simulator LF_DEM since 2016, divides a 2D monolayer's
/// force moments by the box area `L_x L_y`. From 2013 to early 2016 LF_DEM divided by
/// `L_x L_y · 2a_max`, a depth of one large diameter: at the same physical state its σ̃ reads
/// 2.8× smaller and `F = f_n/σ̃` 2.8× larger. The published 2D force networks sit on that
/// scale (largest F just below 6, loops from F ≈ 1.5), 2.5–3.3× above the area convention's;
/// 3D is unaffected.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ForceScale {
    /// `F = f_n/σ̃` with the 2D stress per unit area (the simulator's own σ̃).
    #[default]
    Area,
    /// 2D: `F = 2.8 f_n/σ̃`, the stress per unit area divided by a depth of one large diameter
    /// (LF_DEM 2013–2016, the published 2D figures' scale); 3D: as `area`.
    MonolayerDepth,
}

impl ForceScale {
    /// The factor that multiplies `f_n/σ̃` in dimension `dim`.
    pub fn factor(self, dim: usize) -> f64 {
        match (self, dim) {
            (ForceScale::MonolayerDepth, 2) => MONOLAYER_DEPTH,
            _ => 1.0,
        }
    }

    /// The option's value, as written into tables.
    pub fn name(self) -> &'static str {
        match self {
            ForceScale::Area => "area",
            ForceScale::MonolayerDepth => "monolayer-depth",
        }
    }

    /// The imposed stress on this scale: the simulator's σ̃ divided by the factor (2D
    /// `monolayer-depth` runs at σ̃ = 28 sit at the paper's σ̃ = 10).
    /// Rounded to 12 significant digits, so that 0.28/2.8 reads 0.1 in tables and captions.
    pub fn scaled_stress(self, dim: usize, stress: f64) -> f64 {
        let factor = self.factor(dim);
        let x = stress / factor;
        if factor == 1.0 {
            return x;
        }
        format!("{x:.11e}").parse().unwrap_or(x)
    }

    /// The normalisation as written into outputs.
    pub fn describe(self) -> String {
        match self {
            ForceScale::Area => format!("{NORMALISATION}; force scale `area` (2D stress per unit area)"),
            ForceScale::MonolayerDepth => format!(
                "{NORMALISATION}, times {MONOLAYER_DEPTH} in 2D; force scale `monolayer-depth` (2D stress \
                 per unit area divided by a depth of one large diameter, 2.8 a; the imposed stress \
                 on that scale is sigma/{MONOLAYER_DEPTH})"
            ),
        }
    }
}

/// Why a frame could not be turned into a graph.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// The frame's stress cannot normalise forces.
    #[error("frame at strain {strain}: stress {stress} cannot normalise forces (must be finite and > 0)")]
    BadStress {
        /// Strain of the frame.
        strain: f64,
        /// Its stress.
        stress: f64,
    },
    /// The frame's dimension is not 2 or 3.
    #[error("frame at strain {strain}: dimension {dim} (expected 2 or 3)")]
    BadDimension {
        /// Strain of the frame.
        strain: f64,
        /// The dimension.
        dim: usize,
    },
    /// The library refused the edge list.
    #[error("frame at strain {strain}: interaction {index} ({i}, {j}): {source}")]
    Graph {
        /// Strain of the frame.
        strain: f64,
        /// Index of the interaction in the frame.
        index: usize,
        /// First particle.
        i: usize,
        /// Second particle.
        j: usize,
        /// Library error.
        source: GraphError,
    },
}

/// Counts that describe a frame's network beside the graph itself.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct NetworkCounts {
    /// Particles (vertices).
    pub particles: usize,
    /// All interactions listed in the frame.
    pub interactions: usize,
    /// Contacts (frictionless + frictional).
    pub contacts: usize,
    /// Frictional contacts (the network's edges, both conventions before dropping).
    pub frictional: usize,
    /// Of those, sliding ones.
    pub sliding: usize,
    /// Frictional contacts that cross the periodic boundary (non-zero shift).
    pub crossing: usize,
}

/// `F` of one interaction: its normal contact force over the frame's stress.
pub fn normalised_force(fn_total: f64, stress: f64) -> f64 {
    fn_total / stress
}

/// The frictional-contact network of a frame, on the torus, with its counts.
///
/// Vertices are the frame's particles; each frictional interaction `(i, j)` becomes the edge
/// `i — j` of weight `F = fn_total / stress` with the interaction's shift. Errors name the
/// frame (by strain) and the interaction.
pub fn frame_graph(frame: &Frame) -> Result<(WeightedGraph, NetworkCounts), ConvertError> {
    frame_graph_scaled(frame, ForceScale::Area)
}

/// [`frame_graph`] with the 2D force scale `scale`.
pub fn frame_graph_scaled(
    frame: &Frame,
    scale: ForceScale,
) -> Result<(WeightedGraph, NetworkCounts), ConvertError> {
    let strain = frame.strain;
    let factor = scale.factor(frame.dim);
    if !(frame.stress.is_finite() && frame.stress > 0.0) {
        return Err(ConvertError::BadStress {
            strain,
            stress: frame.stress,
        });
    }
    if !(frame.dim == 2 || frame.dim == 3) {
        return Err(ConvertError::BadDimension {
            strain,
            dim: frame.dim,
        });
    }
    let mut counts = NetworkCounts {
        particles: frame.radii.len(),
        interactions: frame.interactions.len(),
        ..Default::default()
    };
    let mut edges = Vec::new();
    let mut index_of_edge = Vec::new();
    for (k, it) in frame.interactions.iter().enumerate() {
        match it.kind {
            InteractionKind::Lubrication => continue,
            InteractionKind::Frictionless => {
                counts.contacts += 1;
                continue;
            }
            InteractionKind::Frictional => {}
        }
        counts.contacts += 1;
        counts.frictional += 1;
        counts.sliding += usize::from(it.sliding);
        let mut shift = it.shift;
        if frame.dim == 2 {
            shift[2] = 0;
        }
        counts.crossing += usize::from(shift != [0; 3]);
        edges.push(
            Edge::new(
                it.i,
                it.j,
                factor * normalised_force(it.fn_total, frame.stress),
            )
            .with_shift(shift),
        );
        index_of_edge.push(k);
    }
    let graph = WeightedGraph::periodic(counts.particles, edges, frame.dim).map_err(|source| {
        let k = graph_error_edge(&source)
            .and_then(|e| index_of_edge.get(e).copied())
            .unwrap_or(0);
        let it = frame.interactions.get(k);
        ConvertError::Graph {
            strain,
            index: k,
            i: it.map_or(0, |it| it.i),
            j: it.map_or(0, |it| it.j),
            source,
        }
    })?;
    Ok((graph, counts))
}

fn graph_error_edge(e: &GraphError) -> Option<usize> {
    match e {
        GraphError::SelfLoop { edge, .. }
        | GraphError::VertexOutOfRange { edge, .. }
        | GraphError::NonFiniteWeight { edge, .. }
        | GraphError::ShiftBeyondDimension { edge, .. }
        | GraphError::ShiftOutOfRange { edge, .. } => Some(*edge),
        _ => None,
    }
}

/// Packing fraction of a frame from its radii and box: area fraction `Σπa²/(L_x L_y)` in 2D,
/// volume fraction `Σ(4/3)πa³/V` in 3D.
pub fn packing_fraction(frame: &Frame) -> f64 {
    let [lx, ly, lz] = frame.box_lengths;
    let pi = std::f64::consts::PI;
    if frame.dim == 2 {
        frame.radii.iter().map(|a| pi * a * a).sum::<f64>() / (lx * ly)
    } else {
        frame
            .radii
            .iter()
            .map(|a| 4.0 / 3.0 * pi * a * a * a)
            .sum::<f64>()
            / (lx * ly * lz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use suspension::frame::Interaction;

    #[test]
    fn the_monolayer_depth_scales_2d_forces_only() {
        let frame = |dim: usize| Frame {
            dim,
            strain: 0.0,
            shear_offset: 0.0,
            box_lengths: [10.0, 10.0, if dim == 3 { 10.0 } else { 0.0 }],
            shear_rate: 1.0,
            stress: 4.0,
            radii: vec![1.0, 1.0],
            positions: vec![[1.0, 1.0, 1.0], [3.0, 1.0, 1.0]],
            interactions: vec![Interaction {
                i: 0,
                j: 1,
                kind: InteractionKind::Frictional,
                sliding: false,
                fn_total: 2.0,
                fn_spring: 2.0,
                ft: 0.0,
                shift: [0; 3],
            }],
        };
        let weight = |dim: usize, scale: ForceScale| {
            frame_graph_scaled(&frame(dim), scale).unwrap().0.edges()[0].weight
        };
        assert_eq!(weight(2, ForceScale::Area), 0.5);
        assert!((weight(2, ForceScale::MonolayerDepth) - 1.4).abs() < 1e-12);
        assert_eq!(weight(3, ForceScale::MonolayerDepth), 0.5);
        assert!(ForceScale::MonolayerDepth
            .describe()
            .contains("monolayer-depth"));
    }
}
