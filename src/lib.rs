//! Persistent homology of weighted networks: superlevel (or sublevel) filtrations of any
//! weighted multigraph, components (β0) and loops (β1), optionally with 3-cycles filled by
//! triangles, optionally on a periodic domain where loops carry winding vectors and the
//! network's spanning thresholds are reported.
//!
//! The front door is [`persistence()`]:
//!
//! ```
//! use graph_persistence::{persistence, Edge, Options, Boundary, WeightedGraph};
//! // A ring of three edges that wraps once around a periodic box along x.
//! let edges = vec![
//!     Edge::new(0, 1, 3.0),
//!     Edge::new(1, 2, 2.0),
//!     Edge::new(2, 0, 1.0).with_shift([1, 0, 0]),
//! ];
//! let g = WeightedGraph::periodic(3, edges, 2)?;
//! let torus = persistence(&g, &Options { boundary: Boundary::Periodic, ..Options::default() })?;
//! assert_eq!(torus.diagram(1).unwrap().pairs[0].winding(), Some(&[1, 0][..]));
//! assert_eq!(torus.spanning.unwrap().axis_thresholds, vec![Some(1.0), None]);
//! let cut = persistence(&g, &Options::default())?; // open: the shifted edge is left out
//! assert!(cut.diagram(1).unwrap().pairs.is_empty());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod csv;
pub mod diagram;
pub mod distance;
pub mod graph;
mod lattice;
mod pages;
pub mod periodic_box;
pub mod persistence;
mod prefetch;
mod sort;
pub mod summary;
mod triangles;
mod unionfind;

pub use csv::{EdgeReader, EdgeRow};
pub use diagram::{Diagram, PersistencePair, WindingLengthError};
pub use distance::{bottleneck, wasserstein, DistanceError, EssentialPolicy};
pub use graph::{Edge, GraphError, WeightedGraph, MAX_SHIFT, MAX_VERTICES};
pub use periodic_box::{BoxError, PeriodicBox};
pub use persistence::{
    persistence, persistence_batch, persistence_with_cycles, Boundary, Cycles, Options, Order,
    Persistence, PersistenceError, Spanning,
};
pub use summary::{
    diagram_density, linear_grid, linear_grid_at, total_persistence, BettiCurve, DiagramDensity,
};

/// The README's Rust examples, compiled and run as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
