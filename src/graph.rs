//! A validated weighted multigraph, optionally on a periodic domain.
//!
//! Validation happens once, at construction: every later stage may assume finite weights,
//! in-range endpoints and no self-loops. Invalid input is an error naming the offending edge or
//! line; nothing is silently fixed.

use serde::{Deserialize, Serialize};
use std::io::Read;
use thiserror::Error;

/// At most this many vertices (and edges): the filtration indexes both with `u32`, keeping
/// `u32::MAX` as a sentinel. A larger count is refused at construction instead of aborting
/// later on an allocation that cannot succeed.
pub const MAX_VERTICES: usize = u32::MAX as usize;

/// The largest magnitude of a lattice shift component: a shift says which periodic image an
/// edge reaches, a few box lengths at most in any network, and this bound (2^20) keeps the
/// filtration's sums and negations of shifts far inside `i32`.
pub const MAX_SHIFT: i32 = 1 << 20;

/// One edge `u — v` of weight `w`. On a periodic domain `shift` says which image of `v` the
/// edge reaches from `u` (in units of the box vectors); reversing the edge negates it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Edge {
    /// First endpoint (0-based).
    pub u: usize,
    /// Second endpoint (0-based).
    pub v: usize,
    /// Filtration value of the edge.
    pub weight: f64,
    /// Lattice shift of the image of `v` seen from `u`; all zeros off the torus.
    #[serde(default)]
    pub shift: [i32; 3],
}

impl Edge {
    /// An edge with no lattice shift.
    pub fn new(u: usize, v: usize, weight: f64) -> Self {
        Edge {
            u,
            v,
            weight,
            shift: [0; 3],
        }
    }

    /// The same edge reaching the image of `v` translated by `shift` box vectors.
    pub fn with_shift(mut self, shift: [i32; 3]) -> Self {
        self.shift = shift;
        self
    }

    /// True when the edge crosses the periodic boundary.
    pub fn is_shifted(&self) -> bool {
        self.shift != [0; 3]
    }
}

/// What was wrong with a graph's input.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum GraphError {
    /// An edge joins a vertex to itself.
    #[error("edge {edge} is a self-loop on vertex {vertex}")]
    SelfLoop {
        /// Index of the edge in the input.
        edge: usize,
        /// The vertex.
        vertex: usize,
    },
    /// An endpoint is not below the vertex count.
    #[error("edge {edge} names vertex {vertex}, but the graph has {vertices} vertices (ids 0..{vertices})")]
    VertexOutOfRange {
        /// Index of the edge in the input.
        edge: usize,
        /// The offending endpoint.
        vertex: usize,
        /// The vertex count.
        vertices: usize,
    },
    /// A weight is NaN or infinite.
    #[error("edge {edge} has weight {weight}: weights must be finite numbers")]
    NonFiniteWeight {
        /// Index of the edge in the input.
        edge: usize,
        /// The offending weight.
        weight: f64,
    },
    /// A shift has components beyond the declared periodic dimension.
    #[error("edge {edge} has shift {shift:?}, which has components beyond dimension {dim}")]
    ShiftBeyondDimension {
        /// Index of the edge in the input.
        edge: usize,
        /// The shift.
        shift: [i32; 3],
        /// The declared periodic dimension.
        dim: usize,
    },
    /// A shift component is beyond ±[`MAX_SHIFT`].
    #[error("edge {edge} has shift {shift:?}: shift components are integers from -{max} to {max}")]
    ShiftOutOfRange {
        /// Index of the edge in the input.
        edge: usize,
        /// The shift.
        shift: [i32; 3],
        /// The bound, [`MAX_SHIFT`].
        max: i32,
    },
    /// The periodic dimension is not 1, 2 or 3.
    #[error("periodic dimension must be 1, 2 or 3, got {0}")]
    BadDimension(usize),
    /// Vertex values were given for the wrong number of vertices.
    #[error("{given} vertex values given for a graph of {vertices} vertices")]
    VertexValueCount {
        /// Number of values given.
        given: usize,
        /// The vertex count.
        vertices: usize,
    },
    /// A vertex value is NaN or infinite.
    #[error("vertex {vertex} has value {value}: vertex values must be finite numbers")]
    NonFiniteVertexValue {
        /// The vertex.
        vertex: usize,
        /// The offending value.
        value: f64,
    },
    /// More vertices than the filtration can index ([`MAX_VERTICES`]).
    #[error("{vertices} vertices: at most {max} can be indexed (renumber sparse ids densely)")]
    TooManyVertices {
        /// The vertex count asked for.
        vertices: usize,
        /// The limit, [`MAX_VERTICES`].
        max: usize,
    },
    /// More edges than the filtration can index ([`MAX_VERTICES`]).
    #[error("{edges} edges: at most {max} can be indexed")]
    TooManyEdges {
        /// The edge count given.
        edges: usize,
        /// The limit, [`MAX_VERTICES`].
        max: usize,
    },
    /// A malformed line of a CSV input.
    #[error("{source_name}, line {line}: {message}")]
    Csv {
        /// File name (or `<stdin>`).
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// What was wrong.
        message: String,
    },
}

/// A weighted multigraph on `n` vertices: parallel edges allowed (they close loops), finite
/// weights, no self-loops. Optionally periodic (edges carry lattice shifts in `Z^d`) and with
/// explicit vertex values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeightedGraph {
    vertices: usize,
    edges: Vec<Edge>,
    shift_dim: usize,
    vertex_values: Option<Vec<f64>>,
}

impl WeightedGraph {
    /// A graph off the torus: every edge's shift must be zero. At most [`MAX_VERTICES`]
    /// vertices and edges; nothing here allocates per vertex.
    pub fn new(vertices: usize, edges: Vec<Edge>) -> Result<Self, GraphError> {
        Self::build(vertices, edges, 0)
    }

    /// A graph on the `dim`-torus (`dim` = 1, 2 or 3): edges may carry shifts in `Z^dim`.
    pub fn periodic(vertices: usize, edges: Vec<Edge>, dim: usize) -> Result<Self, GraphError> {
        if !(1..=3).contains(&dim) {
            return Err(GraphError::BadDimension(dim));
        }
        Self::build(vertices, edges, dim)
    }

    /// A graph from `(u, v, w)` triples.
    pub fn from_triples(
        vertices: usize,
        triples: &[(usize, usize, f64)],
    ) -> Result<Self, GraphError> {
        Self::new(
            vertices,
            triples
                .iter()
                .map(|&(u, v, w)| Edge::new(u, v, w))
                .collect(),
        )
    }

    fn build(vertices: usize, edges: Vec<Edge>, shift_dim: usize) -> Result<Self, GraphError> {
        if vertices > MAX_VERTICES {
            return Err(GraphError::TooManyVertices {
                vertices,
                max: MAX_VERTICES,
            });
        }
        if edges.len() > MAX_VERTICES {
            return Err(GraphError::TooManyEdges {
                edges: edges.len(),
                max: MAX_VERTICES,
            });
        }
        for (k, e) in edges.iter().enumerate() {
            for vertex in [e.u, e.v] {
                if vertex >= vertices {
                    return Err(GraphError::VertexOutOfRange {
                        edge: k,
                        vertex,
                        vertices,
                    });
                }
            }
            if e.u == e.v {
                return Err(GraphError::SelfLoop {
                    edge: k,
                    vertex: e.u,
                });
            }
            if !e.weight.is_finite() {
                return Err(GraphError::NonFiniteWeight {
                    edge: k,
                    weight: e.weight,
                });
            }
            if e.shift[shift_dim..].iter().any(|&c| c != 0) {
                return Err(GraphError::ShiftBeyondDimension {
                    edge: k,
                    shift: e.shift,
                    dim: shift_dim,
                });
            }
            if e.shift.iter().any(|c| c.unsigned_abs() > MAX_SHIFT as u32) {
                return Err(GraphError::ShiftOutOfRange {
                    edge: k,
                    shift: e.shift,
                    max: MAX_SHIFT,
                });
            }
        }
        Ok(WeightedGraph {
            vertices,
            edges,
            shift_dim,
            vertex_values: None,
        })
    }

    /// The same graph with explicit vertex values (one per vertex). Whether each value is
    /// compatible with the filtration order (a vertex must enter no later than its edges) is
    /// checked by [`crate::persistence()`], which knows the order.
    pub fn with_vertex_values(mut self, values: Vec<f64>) -> Result<Self, GraphError> {
        if values.len() != self.vertices {
            return Err(GraphError::VertexValueCount {
                given: values.len(),
                vertices: self.vertices,
            });
        }
        if let Some((vertex, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(GraphError::NonFiniteVertexValue { vertex, value });
        }
        self.vertex_values = Some(values);
        Ok(self)
    }

    /// Builds a graph from any petgraph graph (`Graph`, `StableGraph`, `GraphMap`, …), with
    /// `weight` giving each edge's filtration value. Vertices are numbered by petgraph's
    /// `NodeIndexable::to_index` (holes of a `StableGraph` become vertices without edges).
    pub fn from_petgraph<G, F>(graph: G, mut weight: F) -> Result<Self, GraphError>
    where
        G: petgraph::visit::IntoEdgeReferences + petgraph::visit::NodeIndexable,
        F: FnMut(G::EdgeRef) -> f64,
    {
        use petgraph::visit::EdgeRef;
        let edges = graph
            .edge_references()
            .map(|e| {
                Edge::new(
                    graph.to_index(e.source()),
                    graph.to_index(e.target()),
                    weight(e),
                )
            })
            .collect();
        Self::new(graph.node_bound(), edges)
    }

    /// Reads a CSV edge list with a header naming the columns `source,target,weight` (any
    /// order, extra columns ignored) and optionally `shift_x,shift_y[,shift_z]`, which make the
    /// graph periodic. Vertex ids are the 0-based vertex indices (below [`MAX_VERTICES`]); the
    /// vertex count is `vertices` if given, else the largest id + 1. `source_name` is used in
    /// error messages. Sparse ids (database keys) are better read with [`crate::EdgeReader`]
    /// and renumbered, as the command line does.
    pub fn from_csv<R: Read>(
        reader: R,
        source_name: &str,
        vertices: Option<usize>,
    ) -> Result<Self, GraphError> {
        crate::csv::read_edge_list(reader, source_name, vertices)
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.vertices
    }

    /// The edges, in input order (their indices are the ones results refer to).
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// Periodic dimension `d` of the shifts; 0 for a graph off the torus.
    pub fn shift_dim(&self) -> usize {
        self.shift_dim
    }

    /// Explicit vertex values, if any.
    pub fn vertex_values(&self) -> Option<&[f64]> {
        self.vertex_values.as_deref()
    }
}
