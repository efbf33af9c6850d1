//! The front door: `persistence(&graph, &options)`.
//!
//! Internally every filtration runs in ascending "key" order: `key = −w` for superlevel
//! (thresholds fall), `key = w` for sublevel. Edges are sorted once by `(key, input index)`,
//! which is the deterministic tie-break; dimension 0 then follows by union-find with the elder
//! rule and every edge closing a cycle gives birth to a loop. Values are turned back into
//! thresholds only when the diagram is written.
//!
//! Periodic graphs: the union-find carries each vertex's offset in the cover, so an edge
//! closing a cycle knows the winding `w` of its fundamental cycle. That `w` depends on the
//! forest; whether `w` lies in the component's winding lattice does not. A loop winds exactly
//! when it does not (no cycle through its birth edge is then contractible); otherwise `w` is a
//! combination of earlier winding loops, and the loop's representative is its fundamental
//! cycle minus that combination, a closed walk with zero shift.

use crate::diagram::{Diagram, PersistencePair};
use crate::graph::{GraphError, WeightedGraph};
use crate::lattice::{Combination, Lattice};
use crate::summary::BettiCurve;
use crate::triangles;
use crate::unionfind::{add, sub, CoverUnionFind, PlainUnionFind, UnionFind};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use thiserror::Error;

/// Direction of the filtration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Order {
    /// Thresholds decrease: an edge is in the complex at `t` when its weight is `≥ t`
    /// (force networks: strongest contacts first).
    #[default]
    Superlevel,
    /// Thresholds increase: an edge is in the complex at `t` when its weight is `≤ t`.
    Sublevel,
}

impl Order {
    /// +1 for sublevel, −1 for superlevel: `key = sign · value` ascends along the filtration.
    pub(crate) fn sign(self) -> f64 {
        match self {
            Order::Superlevel => -1.0,
            Order::Sublevel => 1.0,
        }
    }
}

/// How edges that cross the periodic boundary are treated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// Edges with a non-zero shift are left out: the network is cut at the box boundary (the
    /// convention of the published force-network studies).
    #[default]
    Open,
    /// The quotient on the torus: every edge is kept, loops carry winding vectors and the
    /// spanning thresholds are reported.
    Periodic,
}

/// What to compute.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Options {
    /// Filtration direction.
    pub order: Order,
    /// Superlevel only: edges with weight below the floor are not in the complex, and
    /// essential classes are closed at the floor in total persistence. `-∞` keeps every edge.
    pub floor: f64,
    /// Sublevel only: edges above the ceiling are not in the complex. `+∞` keeps every edge.
    pub ceiling: f64,
    /// Open or periodic treatment of shifted edges.
    pub boundary: Boundary,
    /// Fill every 3-cycle with a triangle when its last edge enters, so that loops can die.
    pub triangles: bool,
    /// Attach a representative cycle (edge indices) to each dimension-1 point.
    pub cycles: bool,
    /// Keep points with `death == birth`.
    pub keep_zero: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            order: Order::Superlevel,
            floor: 0.0,
            ceiling: f64::INFINITY,
            boundary: Boundary::Open,
            triangles: false,
            cycles: false,
            keep_zero: false,
        }
    }
}

/// Why persistence could not be computed.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PersistenceError {
    /// The graph itself was invalid.
    #[error(transparent)]
    Graph(#[from] GraphError),
    /// An explicit vertex value would make the vertex enter after one of its edges.
    #[error("vertex {vertex} has value {value} but its edge {edge} has weight {weight}: in a {order:?} filtration a vertex must enter no later than its edges")]
    VertexAfterEdge {
        /// The vertex.
        vertex: usize,
        /// Its explicit value.
        value: f64,
        /// An incident edge entering earlier.
        edge: usize,
        /// That edge's weight.
        weight: f64,
        /// The filtration order.
        order: Order,
    },
    /// The floor or ceiling was NaN (or infinite in the wrong direction).
    #[error("{name} must be a number (or {allowed}), got {value}")]
    BadLimit {
        /// "floor" or "ceiling".
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The infinity that is allowed.
        allowed: &'static str,
    },
    /// The per-vertex tables could not be allocated: the vertex count is beyond this machine.
    #[error("{vertices} vertices need {bytes} bytes of tables, more than can be allocated")]
    TooLarge {
        /// The graph's vertex count.
        vertices: usize,
        /// The bytes asked for.
        bytes: usize,
    },
    /// The lattice offsets of a component, sums of shifts along paths, passed the `i32` range.
    #[error("the lattice shifts along a path of the graph add up to more than 2^31 box lengths: not a network on the torus")]
    OffsetOverflow,
    /// The periodic quotient was asked of a graph without lattice shifts.
    #[error("the periodic boundary needs a periodic graph (edges with lattice shifts, built by WeightedGraph::periodic or from shift columns)")]
    NotPeriodic,
}

/// When the network first spans the box (periodic quotient only).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spanning {
    /// Entry `k`: the threshold at which some component's windings first span a sublattice of
    /// rank `k + 1`; `None` if never reached.
    pub rank_thresholds: Vec<Option<f64>>,
    /// Entry `k`: the first threshold at which some component wraps along axis `k` (a winding
    /// with a non-zero `k` component); `None` if never.
    pub axis_thresholds: Vec<Option<f64>>,
}

/// The result: diagrams and the counts that explain them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Persistence {
    /// Filtration direction.
    pub order: Order,
    /// Convention used for shifted edges.
    pub boundary: Boundary,
    /// The filtration's end, where essential classes are closed for total persistence: the
    /// floor (superlevel) or the ceiling, or the last included value when that is infinite.
    pub end: f64,
    /// Vertex count of the graph.
    pub vertices: usize,
    /// Edges in the complex.
    pub edges: usize,
    /// Edges beyond the floor (or ceiling): not in the complex.
    pub excluded_edges: usize,
    /// Edges left out because they cross the boundary (open convention only).
    pub cut_edges: usize,
    /// Filled triangles (with `triangles`).
    pub triangles: usize,
    /// Diagrams by dimension: 0 and 1, and 2 when triangles are on.
    pub diagrams: Vec<Diagram>,
    /// Spanning thresholds (periodic only).
    pub spanning: Option<Spanning>,
}

impl Persistence {
    /// The diagram of dimension `dim`, if computed.
    pub fn diagram(&self, dim: usize) -> Option<&Diagram> {
        self.diagrams.get(dim)
    }

    /// Total persistence `τ = Σ |d − b|` in dimension `dim`, essential classes closed at
    /// [`Persistence::end`]; 0 for a dimension not computed.
    pub fn total_persistence(&self, dim: usize) -> f64 {
        self.total_persistence_p(dim, 1.0)
    }

    /// `Σ |d − b|^p` in dimension `dim`.
    pub fn total_persistence_p(&self, dim: usize, p: f64) -> f64 {
        self.diagram(dim)
            .map_or(0.0, |d| crate::summary::total_persistence(d, self.end, p))
    }

    /// The Betti number `β_dim` of the complex at threshold `t`.
    pub fn betti(&self, dim: usize, t: f64) -> usize {
        self.betti_curve(dim).at(t)
    }

    /// The exact Betti curve (a step function) of dimension `dim`.
    pub fn betti_curve(&self, dim: usize) -> BettiCurve {
        match self.diagram(dim) {
            Some(d) => BettiCurve::from_diagram(d, self.order),
            None => BettiCurve::from_diagram(&Diagram::default(), self.order),
        }
    }

    /// Number of loops that wind: births that enlarged their component's winding lattice
    /// (the integer span of its cycles' shift sums). At most the box dimension per component
    /// in practice; more only where a lattice grows without gaining rank (a loop winding once
    /// where the component wound only twice). Merges add none.
    pub fn winding_loops(&self) -> usize {
        self.diagram(1)
            .map_or(0, |d| d.pairs.iter().filter(|p| p.winds()).count())
    }
}

/// One dimension-1 birth: the cycle-closing edge and the winding it reports (zero unless the
/// loop winds).
struct LoopBirth {
    rank: u32,
    winding: [i32; 3],
}

/// Persistent homology of `graph` under `options`.
///
/// ```
/// use graph_persistence::{persistence, Options, WeightedGraph};
/// let g = WeightedGraph::from_triples(4, &[(0, 1, 5.0), (2, 3, 4.0), (1, 2, 2.0), (0, 2, 1.5)])?;
/// let p = persistence(&g, &Options::default())?;
/// assert_eq!(p.total_persistence(0), 7.0); // (4 → 2) and (5 → floor 0)
/// assert_eq!(p.total_persistence(1), 1.5); // the loop born at 1.5 never dies
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn persistence(
    graph: &WeightedGraph,
    options: &Options,
) -> Result<Persistence, PersistenceError> {
    let (mut p, cycles) = compute(graph, options, options.cycles)?;
    if let (Some(c), Some(d1)) = (cycles, p.diagrams.get_mut(1)) {
        for (j, pair) in d1.pairs.iter_mut().enumerate() {
            pair.set_cycle_walk(c.cycle_walk(j));
            if let Some(dc) = c.death_cycle(j) {
                pair.set_death_cycle(dc);
            }
        }
    }
    Ok(p)
}

/// [`persistence()`] with representative cycles (whatever `options.cycles` says) that are not
/// attached to the points but walked on demand, one point at a time: the cycles of a large
/// graph can add up to far more than memory (10⁶ random edges: 1.6·10⁸ cycle entries), and a
/// caller writing them out never needs them all at once. Point `j` of the dimension-1 diagram
/// gets from the [`Cycles`] exactly what `persistence()` with `cycles` would attach to it.
pub fn persistence_with_cycles<'g>(
    graph: &'g WeightedGraph,
    options: &Options,
) -> Result<(Persistence, Cycles<'g>), PersistenceError> {
    let (p, cycles) = compute(graph, options, true)?;
    Ok((p, cycles.expect("cycles were asked for")))
}

/// The representative cycles of a dimension-1 diagram, walked on demand (see
/// [`persistence_with_cycles`]).
pub struct Cycles<'g> {
    edges: &'g [crate::graph::Edge],
    forest: Forest,
    /// Birth edge of each point, in diagram order.
    birth_edge: Vec<u32>,
    /// Points whose fundamental cycle winds by a winding their component already holds: the
    /// earlier loops (birth edges) whose windings add up to it, with their coefficients.
    contractible: HashMap<u32, Vec<(usize, i64)>>,
    /// With triangles, per point: the cycle-closing edges of the column that kills it (empty
    /// for a point that never dies).
    death_members: Vec<Vec<usize>>,
}

impl Cycles<'_> {
    /// Number of points (the dimension-1 diagram's).
    pub fn len(&self) -> usize {
        self.birth_edge.len()
    }

    /// True when the diagram has no points.
    pub fn is_empty(&self) -> bool {
        self.birth_edge.is_empty()
    }

    /// Point `j`'s representative at birth as a closed walk `(edge, direction)` starting with
    /// its birth edge forwards; see [`PersistencePair::cycle`] and
    /// [`PersistencePair::cycle_directions`].
    pub fn cycle_walk(&self, j: usize) -> Vec<(usize, i8)> {
        let birth_edge = self.birth_edge[j] as usize;
        match self.contractible.get(&(j as u32)) {
            None => self.forest.fundamental_cycle(self.edges, birth_edge),
            Some(terms) => self
                .forest
                .contractible_cycle(self.edges, birth_edge, terms),
        }
    }

    /// With triangles, for a point that dies: a cycle still non-trivial just before its
    /// death (edge indices, sorted); see [`PersistencePair::death_cycle`].
    pub fn death_cycle(&self, j: usize) -> Option<Vec<usize>> {
        let members = self.death_members.get(j).filter(|m| !m.is_empty())?;
        Some(self.forest.cycle_sum(self.edges, members))
    }
}

/// Tries to allocate `n` copies of `value`: a vertex count beyond the machine is an error.
fn try_filled<T: Clone>(n: usize, value: T) -> Option<Vec<T>> {
    let mut v = crate::pages::try_with_capacity(n)?;
    v.resize(n, value);
    Some(v)
}

/// The filtration; with `want_cycles`, the representative cycles of its loops (not attached).
fn compute<'g>(
    graph: &'g WeightedGraph,
    options: &Options,
    want_cycles: bool,
) -> Result<(Persistence, Option<Cycles<'g>>), PersistenceError> {
    let limit_key = limit_key(options)?;
    let periodic = options.boundary == Boundary::Periodic;
    if periodic && graph.shift_dim() == 0 {
        return Err(PersistenceError::NotPeriodic);
    }
    let n = graph.vertex_count();
    let edges = graph.edges();
    if !periodic
        && !want_cycles
        && !options.triangles
        && graph.vertex_values().is_none()
        && n <= PlainUnionFind::MAX_LEN
    {
        return Ok((plain(graph, options, limit_key)?, None));
    }
    if periodic
        && !want_cycles
        && !options.triangles
        && graph.vertex_values().is_none()
        && n <= SHIFTED as usize
    {
        return Ok((plain_periodic(graph, options, limit_key)?, None));
    }
    let sign = options.order.sign();
    let (sorted, cut_edges) = select_edges(graph, sign, limit_key, periodic);
    let excluded_edges = edges.len() - cut_edges - sorted.len();
    let births = vertex_births(graph, &sorted, options.order, limit_key)?;
    let mut pass = union_find_pass(graph, &sorted, &births, options, want_cycles)?;
    drop(births);

    let end = filtration_end(options, || {
        let last_edge = sorted.last().map(|&(_, k)| sign * edges[k as usize].weight);
        let last_vertex = (0..n)
            .map(|v| pass.uf.birth(v))
            .filter(|k| k.is_finite())
            .fold(None, |m: Option<f64>, k| Some(m.map_or(k, |m| m.max(k))));
        (last_edge, last_vertex)
    });

    // Triangles: loops may die; voids may be born.
    let mut tri = options.triangles.then(|| {
        let positive: Vec<u32> = pass.loops.iter().map(|l| l.rank).collect();
        triangles::reduce(graph, &sorted, &positive, periodic, want_cycles)
    });
    let (d1, d1_loops) = loop_diagram(
        &sorted,
        &pass.loops,
        tri.as_ref(),
        options,
        graph.shift_dim(),
        want_cycles,
    );
    sort_pairs(&mut pass.d0, sign);
    let cycles =
        want_cycles.then(|| representative_cycles(graph, &sorted, &pass, &d1_loops, tri.as_mut()));
    let mut diagrams = vec![
        Diagram {
            dimension: 0,
            pairs: pass.d0,
        },
        Diagram {
            dimension: 1,
            pairs: d1,
        },
    ];
    if let Some(t) = &tri {
        diagrams.push(Diagram {
            dimension: 2,
            pairs: void_diagram(&sorted, &t.voids, sign),
        });
    }
    let p = Persistence {
        order: options.order,
        boundary: options.boundary,
        end,
        vertices: n,
        edges: sorted.len(),
        excluded_edges,
        cut_edges,
        triangles: tri.as_ref().map_or(0, |t| t.count),
        diagrams,
        spanning: periodic.then(|| pass.span.finish()),
    };
    Ok((p, cycles))
}

/// The largest key in the complex, from the floor or the ceiling: checked before anything
/// else, so that a bad limit is refused whatever the graph.
fn limit_key(options: &Options) -> Result<f64, PersistenceError> {
    match options.order {
        Order::Superlevel => {
            if options.floor.is_nan() || options.floor == f64::INFINITY {
                return Err(PersistenceError::BadLimit {
                    name: "floor",
                    value: options.floor,
                    allowed: "-inf",
                });
            }
            Ok(-options.floor)
        }
        Order::Sublevel => {
            if options.ceiling.is_nan() || options.ceiling == f64::NEG_INFINITY {
                return Err(PersistenceError::BadLimit {
                    name: "ceiling",
                    value: options.ceiling,
                    allowed: "+inf",
                });
            }
            Ok(options.ceiling)
        }
    }
}

/// The per-vertex tables of `n` vertices, `bytes_per_vertex` each, could not be allocated.
fn too_large(n: usize, bytes_per_vertex: usize) -> PersistenceError {
    PersistenceError::TooLarge {
        vertices: n,
        bytes: n.saturating_mul(bytes_per_vertex),
    }
}

/// The edges of the complex as sort records `(key, edge index)` in filtration order, and the
/// number of edges cut at the boundary (open only). Its own phase because every later one
/// (the union-find pass, the triangles, the diagrams) reads the edges by rank in this order.
fn select_edges(
    graph: &WeightedGraph,
    sign: f64,
    limit_key: f64,
    periodic: bool,
) -> (Vec<(u64, u32)>, usize) {
    let edges = graph.edges();
    let cut_edges = if periodic {
        0
    } else {
        edges.iter().filter(|e| e.is_shifted()).count()
    };
    let sorted = crate::sort::sorted_records(|| {
        edges.iter().enumerate().filter_map(move |(k, e)| {
            let key = sign * e.weight;
            ((periodic || !e.is_shifted()) && key <= limit_key)
                .then(|| (crate::sort::sortable(key), k as u32))
        })
    });
    (sorted, cut_edges)
}

/// The key of the edge of rank `rank`: the sort records hold the keys themselves, so there is
/// no trip back to the edges for them.
fn key_at(sorted: &[(u64, u32)], rank: u32) -> f64 {
    crate::sort::unsortable(sorted[rank as usize].0)
}

/// Vertex entry keys: explicit, or `+∞` (not yet entered) until the first edge. Separate from
/// the pass because explicit values are checked against every edge before it starts.
fn vertex_births(
    graph: &WeightedGraph,
    sorted: &[(u64, u32)],
    order: Order,
    limit_key: f64,
) -> Result<Vec<f64>, PersistenceError> {
    let n = graph.vertex_count();
    let sign = order.sign();
    let edges = graph.edges();
    let mut births = try_filled(n, f64::INFINITY).ok_or_else(|| too_large(n, 8))?;
    if let Some(values) = graph.vertex_values() {
        for (v, &x) in values.iter().enumerate() {
            births[v] = sign * x;
        }
        for &(_, k) in sorted {
            let e = &edges[k as usize];
            let key = sign * e.weight;
            for v in [e.u, e.v] {
                if births[v] > key {
                    return Err(PersistenceError::VertexAfterEdge {
                        vertex: v,
                        value: values[v],
                        edge: k as usize,
                        weight: e.weight,
                        order,
                    });
                }
            }
        }
        // Vertices beyond the limit never enter.
        for key in births.iter_mut() {
            if *key > limit_key {
                *key = f64::INFINITY;
            }
        }
    }
    Ok(births)
}

/// What the union-find pass leaves for the later phases.
struct Pass {
    uf: UnionFind,
    /// Dimension 0, deaths in filtration order, then the essential classes.
    d0: Vec<PersistencePair>,
    /// The loop births in filtration order.
    loops: Vec<LoopBirth>,
    /// The spanning forest (with `cycles` only).
    tree_edges: Vec<u32>,
    /// With `cycles`: loops whose fundamental cycle winds by a winding the component already
    /// holds, and that winding as a combination of earlier (winding) loops.
    contractible: HashMap<u32, Combination>,
    span: SpanningTracker,
}

/// Dimension 0 and the loop births: one pass of the union-find over the sorted edges, with
/// the elder rule, and on the torus the offsets in the cover and each component's winding
/// lattice. Its own phase because it is the one that reads the per-vertex tables at random,
/// the cost of the whole filtration on large graphs.
fn union_find_pass(
    graph: &WeightedGraph,
    sorted: &[(u64, u32)],
    births: &[f64],
    options: &Options,
    want_cycles: bool,
) -> Result<Pass, PersistenceError> {
    let n = graph.vertex_count();
    let edges = graph.edges();
    let sign = options.order.sign();
    let periodic = options.boundary == Boundary::Periodic;
    let mut uf = UnionFind::try_new(births, periodic)
        .ok_or_else(|| too_large(n, if periodic { 28 } else { 16 }))?;
    let to_value = |key: f64| sign * key;
    let keep = |b: f64, d: f64| options.keep_zero || d != b;
    // Dimension 0 in filtration order of deaths; the essential classes are appended below.
    let mut d0: Vec<PersistencePair> = crate::pages::with_capacity(n.min(sorted.len() + 1));
    // At least E − V loops: reserve them up front rather than regrow.
    let mut loops: Vec<LoopBirth> = crate::pages::with_capacity(sorted.len().saturating_sub(n));
    let mut tree_edges: Vec<u32> = Vec::new();
    // Winding lattices of the components that wind, by root.
    let mut lattices: HashMap<u32, Lattice> = HashMap::new();
    let mut contractible: HashMap<u32, Combination> = HashMap::new();
    let mut span = SpanningTracker::new(graph.shift_dim());

    const AHEAD: usize = 8;
    for (rank, &(_, k)) in sorted.iter().enumerate() {
        // Overlap the cache misses of the lookups a few edges ahead.
        if let Some(&(_, ahead)) = sorted.get(rank + 2 * AHEAD) {
            crate::prefetch::read(&edges[ahead as usize]);
        }
        if let Some(&(_, ahead)) = sorted.get(rank + AHEAD) {
            let e = &edges[ahead as usize];
            uf.prefetch(e.u);
            uf.prefetch(e.v);
        }
        let e = &edges[k as usize];
        let key = sign * e.weight;
        uf.enter(e.u, key);
        uf.enter(e.v, key);
        let (ru, rv, w) = if periodic {
            let (ru, ou) = uf.find_with_offset(e.u);
            let (rv, ov) = uf.find_with_offset(e.v);
            // Image of v in u's sheet: ou + s; v's own offset in its sheet: ov.
            let mut w = ou;
            let fits = add(&mut w, e.shift) & sub(&mut w, ov);
            // Offsets come from sums of shifts along paths: refused past i32 rather than
            // wrapped into wrong windings (one check per edge, and for the unions before it).
            if !fits || uf.overflowed() {
                return Err(PersistenceError::OffsetOverflow);
            }
            (ru, rv, w)
        } else {
            (uf.find(e.u), uf.find(e.v), [0; 3])
        };
        if ru == rv {
            // `w` winds the fundamental cycle through the forest; the loop winds only when `w`
            // is new to the component's lattice (which no choice of forest changes).
            let mut reported = [0; 3];
            if w != [0; 3] {
                let index = loops.len() as u32;
                let lat = lattices.entry(ru as u32).or_default();
                match lat.express(widen(w)) {
                    Some(of) => {
                        if want_cycles {
                            contractible.insert(index, of);
                        }
                    }
                    None => {
                        lat.insert(widen(w), vec![(index, 1)]);
                        uf.set_winds(ru);
                        span.observe(lat, sign * key);
                        reported = w;
                    }
                }
            }
            loops.push(LoopBirth {
                rank: rank as u32,
                winding: reported,
            });
        } else {
            let (bu, bv) = (uf.birth(ru), uf.birth(rv));
            // The elder rule: the component born later dies; ties go to the larger root.
            let young = if (bu, ru) > (bv, rv) { bu } else { bv };
            if keep(young, key) {
                d0.push(PersistencePair::new(to_value(young), Some(to_value(key))));
            }
            let (wu, wv) = (uf.winds(ru), uf.winds(rv));
            let root = uf.union_roots(ru, rv, w);
            if wu || wv {
                let mut merged = lattices.remove(&(ru as u32)).unwrap_or_default();
                if let Some(other) = lattices.remove(&(rv as u32)) {
                    merged.merge(&other);
                }
                span.observe(&merged, sign * key);
                lattices.insert(root as u32, merged);
            }
            if want_cycles {
                tree_edges.push(k);
            }
        }
    }
    if uf.overflowed() {
        return Err(PersistenceError::OffsetOverflow);
    }
    for v in 0..n {
        if uf.birth(v) != f64::INFINITY && uf.find(v) == v {
            d0.push(PersistencePair::new(to_value(uf.birth(v)), None));
        }
    }
    Ok(Pass {
        uf,
        d0,
        loops,
        tree_edges,
        contractible,
        span,
    })
}

/// The filtration's end, in value space: the floor or ceiling when finite, else the last key
/// that entered, `last()` giving the last edge's and the last vertex's. Shared by both paths,
/// which find those keys in their own tables (only when needed: it is a pass over them).
fn filtration_end(options: &Options, last: impl FnOnce() -> (Option<f64>, Option<f64>)) -> f64 {
    match options.order {
        Order::Superlevel if options.floor.is_finite() => options.floor,
        Order::Sublevel if options.ceiling.is_finite() => options.ceiling,
        _ => {
            let last = match last() {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            };
            options.order.sign() * last.unwrap_or(0.0)
        }
    }
}

/// Dimension 1 in its final order, and with `want_cycles` which loop each point is. After the
/// triangles, which decide the deaths, and before the cycles, which follow the points' order.
fn loop_diagram(
    sorted: &[(u64, u32)],
    loops: &[LoopBirth],
    tri: Option<&triangles::TriangleReduction>,
    options: &Options,
    dim: usize,
    want_cycles: bool,
) -> (Vec<PersistencePair>, Vec<u32>) {
    let sign = options.order.sign();
    let periodic = options.boundary == Boundary::Periodic;
    let mut d1 = crate::pages::with_capacity(loops.len());
    let mut d1_loops: Vec<u32> = Vec::new();
    for (i, l) in loops.iter().enumerate() {
        let birth = key_at(sorted, l.rank);
        let death = tri.and_then(|t| t.death_of[i]).map(|r| key_at(sorted, r));
        if !(options.keep_zero || death != Some(birth)) {
            continue;
        }
        let mut pair = PersistencePair::new(sign * birth, death.map(|d| sign * d));
        if periodic {
            pair.set_winding(&l.winding[..dim])
                .expect("a periodic graph has 1 to 3 shift components");
        }
        if want_cycles {
            d1_loops.push(i as u32);
        }
        d1.push(pair);
    }
    if want_cycles {
        sort_pairs_with(&mut d1, &mut d1_loops, sign);
    } else {
        sort_pairs(&mut d1, sign);
    }
    (d1, d1_loops)
}

/// The representative cycles of the points `d1_loops` (loop indices, in diagram order):
/// everything they are walked from, gathered last because only they need the forest.
fn representative_cycles<'g>(
    graph: &'g WeightedGraph,
    sorted: &[(u64, u32)],
    pass: &Pass,
    d1_loops: &[u32],
    tri: Option<&mut triangles::TriangleReduction>,
) -> Cycles<'g> {
    let edges = graph.edges();
    let edge_of = |i: u32| sorted[pass.loops[i as usize].rank as usize].1;
    let mut death_columns = tri
        .map(|t| std::mem::take(&mut t.death_columns))
        .unwrap_or_default();
    let death_members = if death_columns.is_empty() {
        Vec::new()
    } else {
        d1_loops
            .iter()
            .map(|&i| {
                std::mem::take(&mut death_columns[i as usize])
                    .into_iter()
                    .map(|r| sorted[r as usize].1 as usize)
                    .collect()
            })
            .collect()
    };
    let contractible = d1_loops
        .iter()
        .enumerate()
        .filter_map(|(j, i)| {
            let of = pass.contractible.get(i)?;
            let terms = of.iter().map(|&(g, c)| (edge_of(g) as usize, c)).collect();
            Some((j as u32, terms))
        })
        .collect();
    Cycles {
        edges,
        forest: Forest::new(graph.vertex_count(), edges, &pass.tree_edges),
        birth_edge: d1_loops.iter().map(|&i| edge_of(i)).collect(),
        contractible,
        death_members,
    }
}

/// Dimension 2: the voids (triangles whose columns reduced to zero), essential, in order.
fn void_diagram(sorted: &[(u64, u32)], voids: &[u32], sign: f64) -> Vec<PersistencePair> {
    let mut d2: Vec<PersistencePair> = voids
        .iter()
        .map(|&r| PersistencePair::new(sign * key_at(sorted, r), None))
        .collect();
    sort_pairs(&mut d2, sign);
    d2
}

/// The filtration in its commonest form: open boundary, no triangles, no cycles, no explicit
/// vertex values. The same elder rule as [`compute`] on a leaner path: the sort carries each
/// edge's endpoints instead of its index (its stability keeps the tie-break by index), so the
/// pass over the sorted edges reads them in order instead of at random; the union-find keeps
/// a vertex's parent (or rank) and birth in one 8-byte node; and the points come out of that
/// pass in their final order (loops always, components unless equal deaths arrive with
/// births out of order), written into the diagrams after it.
fn plain(
    graph: &WeightedGraph,
    options: &Options,
    limit_key: f64,
) -> Result<Persistence, PersistenceError> {
    let sign = options.order.sign();
    let n = graph.vertex_count();
    let edges = graph.edges();
    let cut_edges = if graph.shift_dim() == 0 {
        0
    } else {
        edges.iter().filter(|e| e.is_shifted()).count()
    };
    // Endpoints are below the vertex count, itself at most `PlainUnionFind::MAX_LEN`.
    let sorted = crate::sort::sorted_records(|| {
        edges.iter().filter_map(move |e| {
            let key = sign * e.weight;
            (!e.is_shifted() && key <= limit_key)
                .then(|| (crate::sort::sortable(key), [e.u as u32, e.v as u32]))
        })
    });
    let excluded_edges = edges.len() - cut_edges - sorted.len();

    let mut uf = PlainUnionFind::try_new(n).ok_or_else(|| too_large(n, 8))?;
    let elder = Elder::new(&sorted);
    // The pass over the edges is bound by the latency of its lookups: it notes the points in
    // a few bytes each, and the diagrams are written after it in streaming passes.
    let mut deaths = Deaths::new(options.keep_zero, n.min(sorted.len()));
    let mut loop_ranks: Vec<u32> = crate::pages::with_capacity(sorted.len().saturating_sub(n));
    // The endpoints' nodes are asked for well ahead, their parents' nodes once those are in.
    const AHEAD: usize = 16;
    for (rank, &(bits, [u, v])) in sorted.iter().enumerate() {
        if let Some(&(_, [a, b])) = sorted.get(rank + AHEAD) {
            uf.prefetch(a);
            uf.prefetch(b);
        }
        if let Some(&(_, [a, b])) = sorted.get(rank + AHEAD / 2) {
            uf.prefetch_parent(a);
            uf.prefetch_parent(b);
        }
        let key = crate::sort::unsortable(bits);
        let rank = rank as u32;
        let ru = uf.enter_and_find(u, rank);
        let rv = uf.enter_and_find(v, rank);
        if ru == rv {
            loop_ranks.push(rank);
            continue;
        }
        let (young, older) = elder.rule(key, rank, (uf.birth(ru), ru), (uf.birth(rv), rv));
        deaths.note(young, key);
        uf.union_roots(ru, rv, older);
    }
    let d0 = deaths.diagram(uf.roots(), &sorted, sign);
    // Every loop is essential here, born in filtration order: d1's final order.
    let mut d1: Vec<PersistencePair> = crate::pages::with_capacity(loop_ranks.len());
    d1.extend(
        loop_ranks
            .iter()
            .map(|&r| PersistencePair::new(sign * elder.key_of(r), None)),
    );
    drop(loop_ranks);
    debug_assert!(d1.is_sorted_by(|a, b| pair_order(a, b, sign).is_le()));

    let counts = (n, excluded_edges, cut_edges);
    Ok(elder.persistence(options, uf.entered_births(), [d0, d1], counts, None))
}

/// [`plain`] for the periodic quotient (no triangles, no cycles, no explicit vertex values):
/// the same choices as [`compute`]'s union-find pass, so the same forest, offsets, windings
/// and spanning thresholds, on the lean path's tables. A sort record carries an unshifted
/// edge's endpoints, or for a shifted edge its first endpoint marked by [`SHIFTED`] and its
/// index, from which the second endpoint and the shift are fetched: boundary-crossing edges
/// are few in a network, so the pass reads the edges at random only for them. The union-find
/// node holds the offset next to the parent ([`CoverUnionFind`]).
fn plain_periodic(
    graph: &WeightedGraph,
    options: &Options,
    limit_key: f64,
) -> Result<Persistence, PersistenceError> {
    let sign = options.order.sign();
    let n = graph.vertex_count();
    let edges = graph.edges();
    // Endpoints are below the vertex count, itself at most `SHIFTED`.
    let sorted = crate::sort::sorted_records(|| {
        edges.iter().enumerate().filter_map(move |(k, e)| {
            let key = sign * e.weight;
            let payload = if e.is_shifted() {
                [e.u as u32 | SHIFTED, k as u32]
            } else {
                [e.u as u32, e.v as u32]
            };
            (key <= limit_key).then(|| (crate::sort::sortable(key), payload))
        })
    });
    let excluded_edges = edges.len() - sorted.len();
    let endpoints = |[a, b]: [u32; 2]| {
        if a & SHIFTED == 0 {
            (a, b, [0; 3])
        } else {
            let e = &edges[b as usize];
            (a & !SHIFTED, e.v as u32, e.shift)
        }
    };

    let mut uf = CoverUnionFind::try_new(n).ok_or_else(|| too_large(n, 20))?;
    let elder = Elder::new(&sorted);
    let mut deaths = Deaths::new(options.keep_zero, n.min(sorted.len()));
    let mut loop_ranks: Vec<u32> = crate::pages::with_capacity(sorted.len().saturating_sub(n));
    // The few loops that wind, `(index in loop_ranks, winding)`.
    let mut windings: Vec<(usize, [i32; 3])> = Vec::new();
    // Winding lattices of the components that wind, by root.
    let mut lattices: HashMap<u32, Lattice> = HashMap::new();
    let mut span = SpanningTracker::new(graph.shift_dim());
    const AHEAD: usize = 16;
    for (rank, &(bits, ends)) in sorted.iter().enumerate() {
        if let Some(&(_, [a, b])) = sorted.get(rank + AHEAD) {
            uf.prefetch(a & !SHIFTED);
            if a & SHIFTED == 0 {
                uf.prefetch(b);
            } else {
                crate::prefetch::read(&edges[b as usize]);
            }
        }
        if let Some(&(_, [a, b])) = sorted.get(rank + AHEAD / 2) {
            uf.prefetch_parent(a & !SHIFTED);
            uf.prefetch_parent(if a & SHIFTED == 0 {
                b
            } else {
                edges[b as usize].v as u32
            });
        }
        let key = crate::sort::unsortable(bits);
        let rank = rank as u32;
        let (u, v, shift) = endpoints(ends);
        let (ru, ou) = uf.enter_and_find(u, rank);
        let (rv, ov) = uf.enter_and_find(v, rank);
        // Image of v in u's sheet: ou + s; v's own offset in its sheet: ov.
        let mut w = ou;
        let fits = add(&mut w, shift) & sub(&mut w, ov);
        if !fits || uf.overflowed() {
            return Err(PersistenceError::OffsetOverflow);
        }
        if ru == rv {
            if w != [0; 3] {
                let lat = lattices.entry(ru).or_default();
                if lat.express(widen(w)).is_none() {
                    lat.insert(widen(w), vec![(loop_ranks.len() as u32, 1)]);
                    uf.set_winds(ru);
                    span.observe(lat, sign * key);
                    windings.push((loop_ranks.len(), w));
                }
            }
            loop_ranks.push(rank);
            continue;
        }
        let (young, older) = elder.rule(key, rank, (uf.birth(ru), ru), (uf.birth(rv), rv));
        deaths.note(young, key);
        let (wu, wv) = (uf.winds(ru), uf.winds(rv));
        let root = uf.union_roots(ru, rv, w, older);
        if wu || wv {
            let mut merged = lattices.remove(&ru).unwrap_or_default();
            if let Some(other) = lattices.remove(&rv) {
                merged.merge(&other);
            }
            span.observe(&merged, sign * key);
            lattices.insert(root, merged);
        }
    }
    // The last union's offset, checked as on the general path.
    if uf.overflowed() {
        return Err(PersistenceError::OffsetOverflow);
    }
    drop(lattices);
    let d0 = deaths.diagram(uf.roots(), &sorted, sign);
    let dim = graph.shift_dim();
    let mut d1: Vec<PersistencePair> = crate::pages::with_capacity(loop_ranks.len());
    d1.extend(loop_ranks.iter().map(|&r| {
        let mut pair = PersistencePair::new(sign * elder.key_of(r), None);
        pair.set_winding(&[0; 3][..dim])
            .expect("a periodic graph has 1 to 3 shift components");
        pair
    }));
    for (i, w) in windings {
        d1[i]
            .set_winding(&w[..dim])
            .expect("a periodic graph has 1 to 3 shift components");
    }
    drop(loop_ranks);

    let spanning = Some(span.finish());
    let counts = (n, excluded_edges, 0);
    Ok(elder.persistence(options, uf.entered_births(), [d0, d1], counts, spanning))
}

/// Marks a shifted edge's sort record in [`plain_periodic`] (on its first endpoint).
const SHIFTED: u32 = 1 << 31;

/// The elder rule on births given as edge ranks, shared by the lean paths.
struct Elder<'a, P> {
    sorted: &'a [(u64, P)],
    /// The keys −0 and +0, side by side in the sorted order, are the only equal keys whose
    /// bits differ: where both births are among them the rule is applied to the keys.
    zeros: std::ops::Range<usize>,
}

impl<'a, P> Elder<'a, P> {
    fn new(sorted: &'a [(u64, P)]) -> Self {
        let zeros = sorted.partition_point(|&(b, _)| b < crate::sort::sortable(-0.0))
            ..sorted.partition_point(|&(b, _)| b <= crate::sort::sortable(0.0));
        Elder { sorted, zeros }
    }

    /// The key of the edge of rank `rank`.
    #[inline]
    fn key_of(&self, rank: u32) -> f64 {
        crate::sort::unsortable(self.sorted[rank as usize].0)
    }

    /// The largest key among births given as ranks.
    fn last_of(&self, births: impl Iterator<Item = u32>) -> Option<f64> {
        births
            .map(|b| self.key_of(b))
            .fold(None, |m: Option<f64>, k| Some(m.map_or(k, |m| m.max(k))))
    }

    /// A lean path's result: dimensions 0 and 1 over all the sorted edges, no triangles, its
    /// end from the last edge and the `births` of the vertices that entered; `counts` are the
    /// vertices, the edges beyond the floor (or ceiling) and the edges cut by the boundary.
    fn persistence(
        &self,
        options: &Options,
        births: impl Iterator<Item = u32>,
        [d0, d1]: [Vec<PersistencePair>; 2],
        (vertices, excluded_edges, cut_edges): (usize, usize, usize),
        spanning: Option<Spanning>,
    ) -> Persistence {
        let end = filtration_end(options, || {
            let last_edge = self.sorted.last().map(|&(b, _)| crate::sort::unsortable(b));
            (last_edge, self.last_of(births))
        });
        Persistence {
            order: options.order,
            boundary: options.boundary,
            end,
            vertices,
            edges: self.sorted.len(),
            excluded_edges,
            cut_edges,
            triangles: 0,
            diagrams: vec![
                Diagram {
                    dimension: 0,
                    pairs: d0,
                },
                Diagram {
                    dimension: 1,
                    pairs: d1,
                },
            ],
            spanning,
        }
    }

    /// Roots `ru` and `rv` (births `bu`, `bv`) meet at the edge of rank `rank` and key `key`:
    /// the birth key of the one that dies, and the birth (rank) the new root keeps.
    #[inline]
    fn rule(&self, key: f64, rank: u32, (bu, ru): (u32, u32), (bv, rv): (u32, u32)) -> (f64, u32) {
        // The component born later dies, the new root keeps the older birth. Births are ranks,
        // in the order of their keys: a later rank is a key as large, and where the keys are
        // equal they are the same bits, unless both are zeros.
        if self.zeros.contains(&(bu as usize)) && self.zeros.contains(&(bv as usize)) {
            // As on the general path: ties go to the larger root; the older is `min`.
            let (ku, kv) = (self.key_of(bu), self.key_of(bv));
            let young = if (ku, ru) > (kv, rv) { ku } else { kv };
            let older = ku.min(kv);
            (
                young,
                if older.to_bits() == ku.to_bits() {
                    bu
                } else {
                    bv
                },
            )
        } else {
            let later = bu.max(bv);
            let young = if later == rank {
                key
            } else {
                self.key_of(later)
            };
            (young, bu.min(bv))
        }
    }
}

/// The deaths of dimension 0 as the lean paths note them: `(birth, death)` keys in filtration
/// order of deaths, and whether the births are in order within equal deaths too.
struct Deaths {
    pairs: Vec<(f64, f64)>,
    in_order: bool,
    last: (f64, f64),
    keep_zero: bool,
}

impl Deaths {
    /// Room for `capacity` deaths (fewer than the vertices and than the edges).
    fn new(keep_zero: bool, capacity: usize) -> Self {
        Deaths {
            pairs: crate::pages::with_capacity(capacity),
            in_order: true,
            last: (f64::NEG_INFINITY, f64::NEG_INFINITY),
            keep_zero,
        }
    }

    /// A component born at key `young` dies at key `key`.
    #[inline]
    fn note(&mut self, young: f64, key: f64) {
        if self.keep_zero || young != key {
            if key == self.last.0 && young.total_cmp(&self.last.1).is_lt() {
                self.in_order = false;
            }
            self.last = (key, young);
            self.pairs.push((young, key));
        }
    }

    /// Dimension 0 in its final order: the deaths, then the components that never die (the
    /// births, as ranks, of the roots in vertex order) by birth, ties in vertex order.
    fn diagram<P>(
        self,
        roots: impl Iterator<Item = u32>,
        sorted: &[(u64, P)],
        sign: f64,
    ) -> Vec<PersistencePair> {
        let mut essential: Vec<(u64, ())> = roots.map(|b| (sorted[b as usize].0, ())).collect();
        crate::sort::sort_records(&mut essential);
        let mut d0: Vec<PersistencePair> =
            crate::pages::with_capacity(self.pairs.len() + essential.len());
        d0.extend(
            self.pairs
                .iter()
                .map(|&(b, d)| PersistencePair::new(sign * b, Some(sign * d))),
        );
        drop(self.pairs);
        if !self.in_order {
            sort_pairs(&mut d0, sign);
        }
        d0.extend(
            essential
                .iter()
                .map(|&(b, ())| PersistencePair::new(sign * crate::sort::unsortable(b), None)),
        );
        debug_assert!(d0.is_sorted_by(|a, b| pair_order(a, b, sign).is_le()));
        d0
    }
}

/// Persistence of many graphs in parallel (rayon), in input order.
pub fn persistence_batch(
    graphs: &[WeightedGraph],
    options: &Options,
) -> Vec<Result<Persistence, PersistenceError>> {
    graphs.par_iter().map(|g| persistence(g, options)).collect()
}

fn widen(w: [i32; 3]) -> [i64; 3] {
    [w[0] as i64, w[1] as i64, w[2] as i64]
}

/// Deterministic order, the order in which the points are completed along the filtration:
/// finite points by death, then birth; essential points last, by birth.
/// The pairs come out of the filtration nearly in this order (deaths in order, loops by
/// birth), so the common case is one check and no sort.
fn sort_pairs(pairs: &mut [PersistencePair], sign: f64) {
    let order = |a: &PersistencePair, b: &PersistencePair| pair_order(a, b, sign);
    if !pairs.is_sorted_by(|a, b| order(a, b).is_le()) {
        pairs.sort_by(order);
    }
}

/// The order of [`sort_pairs`].
fn pair_order(a: &PersistencePair, b: &PersistencePair, sign: f64) -> std::cmp::Ordering {
    let key = |p: &PersistencePair| {
        (
            p.death().is_none(),
            sign * p.death().unwrap_or(0.0),
            sign * p.birth,
        )
    };
    let (ka, kb) = (key(a), key(b));
    ka.0.cmp(&kb.0)
        .then(ka.1.total_cmp(&kb.1))
        .then(ka.2.total_cmp(&kb.2))
}

/// [`sort_pairs`], carrying a tag per pair along.
fn sort_pairs_with(pairs: &mut Vec<PersistencePair>, tags: &mut Vec<u32>, sign: f64) {
    let key = |p: &PersistencePair| {
        (
            p.death().is_none(),
            sign * p.death().unwrap_or(0.0),
            sign * p.birth,
        )
    };
    let le = |a: &PersistencePair, b: &PersistencePair| {
        let (ka, kb) = (key(a), key(b));
        ka.0.cmp(&kb.0)
            .then(ka.1.total_cmp(&kb.1))
            .then(ka.2.total_cmp(&kb.2))
    };
    if pairs.is_sorted_by(|a, b| le(a, b).is_le()) {
        return;
    }
    let mut both: Vec<(PersistencePair, u32)> = pairs.drain(..).zip(tags.drain(..)).collect();
    both.sort_by(|a, b| le(&a.0, &b.0));
    for (p, t) in both {
        pairs.push(p);
        tags.push(t);
    }
}

/// Records when the whole network first reaches each winding rank and wraps each axis.
struct SpanningTracker {
    dim: usize,
    rank: usize,
    axes: u8,
    rank_thresholds: Vec<Option<f64>>,
    axis_thresholds: Vec<Option<f64>>,
}

impl SpanningTracker {
    fn new(dim: usize) -> Self {
        SpanningTracker {
            dim,
            rank: 0,
            axes: 0,
            rank_thresholds: vec![None; dim],
            axis_thresholds: vec![None; dim],
        }
    }

    /// A component's lattice changed at threshold `value`.
    fn observe(&mut self, lattice: &Lattice, value: f64) {
        while self.rank < lattice.rank().min(self.dim) {
            self.rank_thresholds[self.rank] = Some(value);
            self.rank += 1;
        }
        for k in 0..self.dim {
            if lattice.axes() & (1 << k) != 0 && self.axes & (1 << k) == 0 {
                self.axes |= 1 << k;
                self.axis_thresholds[k] = Some(value);
            }
        }
    }

    fn finish(self) -> Spanning {
        Spanning {
            rank_thresholds: self.rank_thresholds,
            axis_thresholds: self.axis_thresholds,
        }
    }
}

/// The spanning forest built by the union-find, rooted, for tree paths between vertices.
struct Forest {
    parent_edge: Vec<u32>,
    parent: Vec<u32>,
    depth: Vec<u32>,
}

impl Forest {
    fn new(n: usize, edges: &[crate::graph::Edge], tree_edges: &[u32]) -> Self {
        // Adjacency of the forest in one array (CSR): a vector per vertex would cost more
        // than the forest itself on millions of vertices. A tree's paths do not depend on it.
        let mut start = vec![0u32; n + 1];
        for &k in tree_edges {
            let e = &edges[k as usize];
            start[e.u + 1] += 1;
            start[e.v + 1] += 1;
        }
        for x in 0..n {
            start[x + 1] += start[x];
        }
        let mut fill = start.clone();
        let mut neighbours = vec![(0u32, 0u32); 2 * tree_edges.len()];
        for &k in tree_edges {
            let e = &edges[k as usize];
            for (a, b) in [(e.u, e.v), (e.v, e.u)] {
                neighbours[fill[a] as usize] = (b as u32, k);
                fill[a] += 1;
            }
        }
        drop(fill);
        let adjacency = |x: usize| &neighbours[start[x] as usize..start[x + 1] as usize];
        let mut parent = vec![u32::MAX; n];
        let mut parent_edge = vec![u32::MAX; n];
        let mut depth = vec![0u32; n];
        let mut seen = vec![false; n];
        let mut stack = Vec::new();
        for root in 0..n {
            if seen[root] {
                continue;
            }
            seen[root] = true;
            stack.push(root);
            while let Some(x) = stack.pop() {
                for &(y, k) in adjacency(x) {
                    let y = y as usize;
                    if !seen[y] {
                        seen[y] = true;
                        parent[y] = x as u32;
                        parent_edge[y] = k;
                        depth[y] = depth[x] + 1;
                        stack.push(y);
                    }
                }
            }
        }
        Forest {
            parent_edge,
            parent,
            depth,
        }
    }

    /// Tree edges on the path from `a` to `b`, in order from `a`.
    fn path(&self, mut a: usize, mut b: usize) -> Vec<usize> {
        let mut from_a = Vec::new();
        let mut from_b = Vec::new();
        while self.depth[a] > self.depth[b] {
            from_a.push(self.parent_edge[a] as usize);
            a = self.parent[a] as usize;
        }
        while self.depth[b] > self.depth[a] {
            from_b.push(self.parent_edge[b] as usize);
            b = self.parent[b] as usize;
        }
        while a != b {
            from_a.push(self.parent_edge[a] as usize);
            a = self.parent[a] as usize;
            from_b.push(self.parent_edge[b] as usize);
            b = self.parent[b] as usize;
        }
        from_a.extend(from_b.into_iter().rev());
        from_a
    }

    /// The cycle closed by non-tree edge `k`, as a closed walk: `k` itself from its first
    /// endpoint to its second, then the tree path back.
    fn fundamental_cycle(&self, edges: &[crate::graph::Edge], k: usize) -> Walk {
        let e = &edges[k];
        let mut walk = vec![(k, 1)];
        walk.extend(oriented(edges, e.v, self.path(e.v, e.u)));
        walk
    }

    /// A closed walk through the non-tree edge `k` (first, forwards) whose shifts sum to
    /// zero: `k`'s fundamental cycle minus `Σ c · (fundamental cycle of g)` over `terms`
    /// `(g, c)`, the earlier loops whose windings add up to `k`'s. The integer chain balances
    /// at every vertex, so it is walked as an Euler circuit; pieces of it that do not touch are
    /// joined by a tree path walked there and back (which adds no shift).
    fn contractible_cycle(
        &self,
        edges: &[crate::graph::Edge],
        k: usize,
        terms: &[(usize, i64)],
    ) -> Walk {
        let mut chain: HashMap<usize, i64> = HashMap::new();
        for (g, c) in std::iter::once((k, -1)).chain(terms.iter().copied()) {
            for (edge, dir) in self.fundamental_cycle(edges, g) {
                *chain.entry(edge).or_default() -= c * dir as i64;
            }
        }
        let mut arcs: Vec<(usize, i8)> = Vec::new();
        let mut keys: Vec<_> = chain.into_iter().filter(|&(_, m)| m != 0).collect();
        keys.sort_unstable();
        for (edge, m) in keys {
            let dir = if m > 0 { 1 } else { -1 };
            arcs.extend(std::iter::repeat_n((edge, dir), m.unsigned_abs() as usize));
        }
        // Join the pieces to the one through `k`'s first endpoint.
        let start = edges[k].u;
        let mut piece: HashMap<usize, usize> = HashMap::new();
        fn root(piece: &mut HashMap<usize, usize>, x: usize) -> usize {
            let p = *piece.entry(x).or_insert(x);
            if p == x {
                return x;
            }
            let r = root(piece, p);
            piece.insert(x, r);
            r
        }
        for &(edge, _) in &arcs {
            let (a, b) = (
                root(&mut piece, edges[edge].u),
                root(&mut piece, edges[edge].v),
            );
            piece.insert(a, b);
        }
        let mut vertices: Vec<usize> = piece.keys().copied().collect();
        vertices.sort_unstable();
        for x in vertices {
            let (rs, rx) = (root(&mut piece, start), root(&mut piece, x));
            if rs != rx {
                for (edge, dir) in oriented(edges, start, self.path(start, x)) {
                    arcs.push((edge, dir));
                    arcs.push((edge, -dir));
                }
                piece.insert(rx, rs);
            }
        }
        euler_circuit(edges, &arcs, start, k)
    }

    /// The mod-2 sum of the fundamental cycles of the non-tree edges `members`: the unique
    /// cycle whose non-tree edges are exactly those. Returned sorted by edge index.
    fn cycle_sum(&self, edges: &[crate::graph::Edge], members: &[usize]) -> Vec<usize> {
        let mut count: HashMap<usize, u32> = HashMap::new();
        for &k in members {
            for (e, _) in self.fundamental_cycle(edges, k) {
                *count.entry(e).or_default() += 1;
            }
        }
        let mut cycle: Vec<usize> = count
            .into_iter()
            .filter(|&(_, c)| c % 2 == 1)
            .map(|(e, _)| e)
            .collect();
        cycle.sort_unstable();
        cycle
    }
}

/// A closed walk: edge indices in order, each with `+1` when walked from its first endpoint to
/// its second (its shift counts positively) and `−1` against.
type Walk = Vec<(usize, i8)>;

/// Directions for a path of edges walked from vertex `from`.
fn oriented(edges: &[crate::graph::Edge], from: usize, path: Vec<usize>) -> Walk {
    let mut at = from;
    path.into_iter()
        .map(|k| {
            let e = &edges[k];
            if e.u == at {
                at = e.v;
                (k, 1)
            } else {
                at = e.u;
                (k, -1)
            }
        })
        .collect()
}

/// An Euler circuit of the balanced directed multigraph `arcs` (each an edge walked in a
/// direction) through `start`, rotated to begin with the arc of `first` (Hierholzer).
fn euler_circuit(
    edges: &[crate::graph::Edge],
    arcs: &[(usize, i8)],
    start: usize,
    first: usize,
) -> Walk {
    let ends = |&(k, dir): &(usize, i8)| {
        let e = &edges[k];
        if dir > 0 {
            (e.u, e.v)
        } else {
            (e.v, e.u)
        }
    };
    let mut out: HashMap<usize, Vec<usize>> = HashMap::new();
    for (i, arc) in arcs.iter().enumerate().rev() {
        out.entry(ends(arc).0).or_default().push(i);
    }
    let mut stack: Vec<(usize, Option<usize>)> = vec![(start, None)];
    let mut circuit: Vec<usize> = Vec::with_capacity(arcs.len());
    while let Some(&(at, via)) = stack.last() {
        match out.get_mut(&at).and_then(Vec::pop) {
            Some(i) => stack.push((ends(&arcs[i]).1, Some(i))),
            None => {
                stack.pop();
                circuit.extend(via);
            }
        }
    }
    circuit.reverse();
    let mut walk: Walk = circuit.into_iter().map(|i| arcs[i]).collect();
    if let Some(p) = walk.iter().position(|&(k, dir)| k == first && dir > 0) {
        walk.rotate_left(p);
    }
    walk
}
