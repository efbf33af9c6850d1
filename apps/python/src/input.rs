//! From plain arrays and option strings to the library's `WeightedGraph` and `Options`, with
//! every check a Python caller needs, in Rust so that it is tested without an interpreter.
//! Messages name edges by row and vertices by the caller's ids.

use crate::ids::{Id, IdIndex};
use graph_persistence::{
    Boundary, Edge, GraphError, Options, Order, PersistenceError, WeightedGraph,
};

/// A bad value (Python's `ValueError`) and its one-line message. Wrong types and dtypes are
/// caught earlier, where the arrays are read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputError {
    /// The message.
    pub message: String,
}

impl InputError {
    /// The error with this message.
    pub fn value(message: impl Into<String>) -> Self {
        InputError {
            message: message.into(),
        }
    }
}

/// One graph as row-major arrays, borrowed from numpy (or built by a test).
pub struct EdgeArrays<'a, T> {
    /// `(m, 2)` endpoint ids, row-major.
    pub endpoints: &'a [T],
    /// `(m,)` weights.
    pub weights: &'a [f64],
    /// `(m, d)` lattice shifts, row-major, and `d`.
    pub shifts: Option<(&'a [i32], usize)>,
    /// The vertex set, when given: every endpoint must be one of these.
    pub vertices: Option<&'a [T]>,
    /// One value per entry of `vertices`: where each vertex enters the filtration.
    pub vertex_values: Option<&'a [f64]>,
}

/// A validated graph and the caller's ids of its vertices.
pub struct Built<T> {
    /// The graph on vertex indices.
    pub graph: WeightedGraph,
    /// The ids that are vertices (that occur in the edges, or that were listed), ascending.
    pub ids: Vec<T>,
    /// `Some(lo)`: vertex `k` is id `lo + k` (and the graph may hold vertices without edges
    /// for ids of the range that do not occur); `None`: vertex `k` is `ids[k]`.
    pub offset: Option<i128>,
}

/// Builds the graph, or says which edge or vertex is wrong.
pub fn build_graph<T: Id>(input: &EdgeArrays<T>) -> Result<Built<T>, InputError> {
    let m = input.weights.len();
    if input.endpoints.len() != 2 * m {
        return Err(InputError::value(format!(
            "weights has {m} entries but edges has {} rows: give one weight per edge",
            input.endpoints.len() / 2
        )));
    }
    if let Some((shifts, d)) = input.shifts {
        if !(1..=3).contains(&d) {
            return Err(InputError::value(format!(
                "shifts must have 1 to 3 columns (one per periodic axis), got {d}"
            )));
        }
        if shifts.len() != d * m {
            return Err(InputError::value(format!(
                "shifts has {} rows but edges has {m}: give one shift per edge",
                shifts.len() / d
            )));
        }
    }
    let index = match input.vertices {
        None => {
            if input.vertex_values.is_some() {
                return Err(InputError::value(
                    "vertex_values needs vertices: the ids the values belong to",
                ));
            }
            IdIndex::occurring(input.endpoints)
        }
        Some(vertices) => IdIndex::exact(vertices).map_err(|id| {
            InputError::value(format!("vertex {id} appears more than once in vertices"))
        })?,
    };
    let mut edges = crate::memory::huge_vec(m);
    let rows = input.endpoints.chunks_exact(2).zip(input.weights);
    for (k, (pair, &weight)) in rows.enumerate() {
        match (index.get(pair[0]), index.get(pair[1])) {
            (Some(u), Some(v)) if u != v => edges.push(Edge::new(u, v, weight)),
            // Rare: say what is wrong with the edge.
            _ => return Err(edge_error(&index, input, k)),
        }
    }
    if let Some((shifts, d)) = input.shifts {
        for (edge, s) in edges.iter_mut().zip(shifts.chunks_exact(d)) {
            let mut shift = [0; 3];
            shift[..d].copy_from_slice(s);
            *edge = edge.with_shift(shift);
        }
    }
    let n = index.graph_vertices();
    let offset = index.offset();
    let graph = match input.shifts {
        None => WeightedGraph::new(n, edges),
        Some((_, d)) => WeightedGraph::periodic(n, edges, d),
    }
    .map_err(graph_error)?;
    let graph = match (input.vertices, input.vertex_values) {
        (Some(vertices), Some(values)) => {
            if values.len() != vertices.len() {
                return Err(InputError::value(format!(
                    "vertex_values has {} entries but vertices has {}: give one value per vertex",
                    values.len(),
                    vertices.len()
                )));
            }
            let mut dense = vec![0.0; n];
            for (&id, &value) in vertices.iter().zip(values) {
                if !value.is_finite() {
                    return Err(InputError::value(format!(
                        "vertex {id} has value {value}: vertex values must be finite numbers"
                    )));
                }
                // The index was built from `vertices`: every one of them is in it.
                if let Some(k) = index.get(id) {
                    dense[k] = value;
                }
            }
            graph.with_vertex_values(dense).map_err(graph_error)?
        }
        _ => graph,
    };
    let ids = index.into_ids();
    Ok(Built { graph, ids, offset })
}

/// What is wrong with edge `k`, which names an unknown vertex or makes a self-loop.
fn edge_error<T: Id>(index: &IdIndex<T>, input: &EdgeArrays<T>, k: usize) -> InputError {
    let (a, b) = (input.endpoints[2 * k], input.endpoints[2 * k + 1]);
    match [a, b].into_iter().find(|&id| index.get(id).is_none()) {
        Some(id) => InputError::value(format!(
            "edge {k} names vertex {id}, which is not in vertices"
        )),
        // The library would say this too, but with the vertex index for the vertex.
        None => InputError::value(format!("edge {k} is a self-loop on vertex {a}")),
    }
}

fn graph_error(e: GraphError) -> InputError {
    InputError::value(e.to_string())
}

/// The library's error about a computed graph, with vertices named by the caller's ids.
pub fn persistence_error(e: &PersistenceError, name: impl Fn(usize) -> String) -> InputError {
    match e {
        PersistenceError::VertexAfterEdge {
            vertex,
            value,
            edge,
            weight,
            order,
        } => {
            let id = name(*vertex);
            InputError::value(format!(
                "vertex {id} has value {value} but its edge {edge} has weight {weight}: in a \
                 {} filtration a vertex must enter no later than its edges",
                order_name(*order)
            ))
        }
        other => InputError::value(other.to_string()),
    }
}

/// The keyword arguments that choose the filtration, as Python passes them.
pub struct OptionArgs<'a> {
    /// `"superlevel"` or `"sublevel"`.
    pub order: &'a str,
    /// Superlevel only; `None` means 0.
    pub floor: Option<f64>,
    /// Sublevel only; `None` means +∞.
    pub ceiling: Option<f64>,
    /// `"open"`, `"periodic"`, or `None` for periodic exactly when shifts are given.
    pub boundary: Option<&'a str>,
    /// Fill 3-cycles.
    pub triangles: bool,
    /// Representative cycles.
    pub cycles: bool,
    /// Keep points with death = birth.
    pub keep_zero: bool,
}

/// The library's `Options`, for a graph with (`periodic`) or without shifts.
pub fn options(args: &OptionArgs, periodic: bool) -> Result<Options, InputError> {
    let order = match args.order {
        "superlevel" => Order::Superlevel,
        "sublevel" => Order::Sublevel,
        other => {
            return Err(InputError::value(format!(
                "order must be 'superlevel' or 'sublevel', got {other:?}"
            )))
        }
    };
    if order == Order::Sublevel && args.floor.is_some() {
        return Err(InputError::value(
            "floor applies to order='superlevel'; sublevel filtrations stop at ceiling",
        ));
    }
    if order == Order::Superlevel && args.ceiling.is_some() {
        return Err(InputError::value(
            "ceiling applies to order='sublevel'; superlevel filtrations stop at floor",
        ));
    }
    let boundary = match args.boundary {
        None if periodic => Boundary::Periodic,
        None | Some("open") => Boundary::Open,
        Some("periodic") if periodic => Boundary::Periodic,
        Some("periodic") => {
            return Err(InputError::value(
                "boundary='periodic' needs shifts: an (m, d) integer array of lattice shifts",
            ))
        }
        Some(other) => {
            return Err(InputError::value(format!(
                "boundary must be 'open' or 'periodic', got {other:?}"
            )))
        }
    };
    Ok(Options {
        order,
        floor: args.floor.unwrap_or(0.0),
        ceiling: args.ceiling.unwrap_or(f64::INFINITY),
        boundary,
        triangles: args.triangles,
        cycles: args.cycles,
        keep_zero: args.keep_zero,
    })
}

/// The name Python uses for an order.
pub fn order_name(order: Order) -> &'static str {
    match order {
        Order::Superlevel => "superlevel",
        Order::Sublevel => "sublevel",
    }
}

/// The name Python uses for a boundary.
pub fn boundary_name(boundary: Boundary) -> &'static str {
    match boundary {
        Boundary::Open => "open",
        Boundary::Periodic => "periodic",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use graph_persistence::persistence;

    fn arrays<'a, T>(endpoints: &'a [T], weights: &'a [f64]) -> EdgeArrays<'a, T> {
        EdgeArrays {
            endpoints,
            weights,
            shifts: None,
            vertices: None,
            vertex_values: None,
        }
    }

    fn message<T>(r: Result<T, InputError>) -> String {
        match r {
            Ok(_) => panic!("expected an error"),
            Err(e) => e.message,
        }
    }

    #[test]
    fn sparse_ids_give_the_dense_graph_diagram() {
        let sparse = build_graph(&arrays(
            &[-7i64, 1 << 40, 1 << 40, 12, 12, -7],
            &[3.0, 2.0, 1.0],
        ))
        .ok()
        .unwrap();
        assert_eq!(sparse.ids, vec![-7, 12, 1 << 40]);
        let dense =
            WeightedGraph::from_triples(3, &[(0, 2, 3.0), (2, 1, 2.0), (1, 0, 1.0)]).unwrap();
        assert_eq!(sparse.graph, dense);
        let p = persistence(&sparse.graph, &Options::default()).unwrap();
        assert_eq!(p.diagram(1).unwrap().pairs.len(), 1);
    }

    #[test]
    fn ids_with_gaps_are_offsets() {
        let built = build_graph(&arrays(&[13u16, 10, 10, 12], &[2.0, 1.0]))
            .ok()
            .unwrap();
        assert_eq!(built.ids, vec![10, 12, 13]);
        assert_eq!(built.offset, Some(10));
        assert_eq!(
            built.graph.vertex_count(),
            4,
            "11 is a vertex without edges"
        );
        let p = persistence(&built.graph, &Options::default()).unwrap();
        let d0: Vec<_> = p
            .diagram(0)
            .unwrap()
            .pairs
            .iter()
            .map(|q| (q.birth, q.death()))
            .collect();
        // 13 and 10 enter together at 2, 12 joins at 1: one class, born at 2.
        assert_eq!(d0, vec![(2.0, None)]);
    }

    #[test]
    fn errors_name_the_row_and_the_callers_id() {
        assert_eq!(
            message(build_graph(&arrays(&[10u32, 20, 30, 30], &[1.0, 2.0]))),
            "edge 1 is a self-loop on vertex 30"
        );
        assert_eq!(
            message(build_graph(&arrays(&[0i8, 1, 1, 2], &[1.0, f64::NAN]))),
            "edge 1 has weight NaN: weights must be finite numbers"
        );
        assert_eq!(
            message(build_graph(&arrays(&[0i8, 1, 1, 2], &[1.0]))),
            "weights has 1 entries but edges has 2 rows: give one weight per edge"
        );
        let mut a = arrays(&[5i16, 6, 6, 7], &[1.0, 1.0]);
        a.vertices = Some(&[5, 6]);
        assert_eq!(
            message(build_graph(&a)),
            "edge 1 names vertex 7, which is not in vertices"
        );
        a.vertices = Some(&[5, 6, 7, 6]);
        assert_eq!(
            message(build_graph(&a)),
            "vertex 6 appears more than once in vertices"
        );
    }

    #[test]
    fn shifts_make_a_periodic_graph() {
        let mut a = arrays(&[0u8, 1, 1, 2, 2, 0], &[3.0, 2.0, 1.0]);
        a.shifts = Some((&[0, 0, 0, 0, 1, 0], 2));
        let built = build_graph(&a).ok().unwrap();
        assert_eq!(built.graph.shift_dim(), 2);
        assert!(built.graph.edges()[2].is_shifted() && !built.graph.edges()[1].is_shifted());
        let args = OptionArgs {
            order: "superlevel",
            floor: None,
            ceiling: None,
            boundary: None,
            triangles: false,
            cycles: false,
            keep_zero: false,
        };
        let o = options(&args, true).unwrap();
        assert_eq!(o.boundary, Boundary::Periodic);
        let p = persistence(&built.graph, &o).unwrap();
        assert_eq!(p.winding_loops(), 1);
        a.shifts = Some((&[0, 0, 0, 0, 1, 0, 0, 0], 4));
        assert!(message(build_graph(&a)).contains("1 to 3 columns"));
    }

    #[test]
    fn vertex_values_follow_the_ids() {
        let mut a = arrays(&[30i32, 10], &[2.0]);
        a.vertices = Some(&[30, 20, 10]);
        a.vertex_values = Some(&[2.0, 9.0, 5.0]);
        let built = build_graph(&a).ok().unwrap();
        assert_eq!(built.graph.vertex_values(), Some(&[5.0, 9.0, 2.0][..]));
        let p = persistence(&built.graph, &Options::default()).unwrap();
        // The isolated vertex 20 is born at 9 and never dies; 30 enters at 2 with its edge
        // and merges at once into 10 (born at 5): a zero-length point, dropped.
        let d0: Vec<_> = p
            .diagram(0)
            .unwrap()
            .pairs
            .iter()
            .map(|q| (q.birth, q.death()))
            .collect();
        assert_eq!(d0, vec![(9.0, None), (5.0, None)]);
        a.vertex_values = Some(&[1.0, 9.0, 5.0]);
        let built = build_graph(&a).ok().unwrap();
        let e = persistence(&built.graph, &Options::default()).unwrap_err();
        assert_eq!(
            persistence_error(&e, |v| built.ids[v].to_string()).message,
            "vertex 30 has value 1 but its edge 0 has weight 2: in a superlevel filtration a \
             vertex must enter no later than its edges"
        );
        a.vertex_values = Some(&[1.0, f64::INFINITY, 5.0]);
        assert!(message(build_graph(&a)).starts_with("vertex 20 has value inf"));
    }

    #[test]
    fn option_strings() {
        let mut args = OptionArgs {
            order: "sublevel",
            floor: Some(1.0),
            ceiling: None,
            boundary: None,
            triangles: false,
            cycles: false,
            keep_zero: false,
        };
        assert!(message(options(&args, false)).starts_with("floor applies"));
        args.floor = None;
        args.ceiling = Some(4.0);
        assert_eq!(options(&args, false).unwrap().ceiling, 4.0);
        args.boundary = Some("periodic");
        assert!(message(options(&args, false)).contains("needs shifts"));
        args.boundary = Some("torus");
        assert!(message(options(&args, true)).contains("'open' or 'periodic'"));
        args.order = "up";
        assert!(message(options(&args, true)).contains("'superlevel' or 'sublevel'"));
    }
}
