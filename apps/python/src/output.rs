//! From the library's results to flat arrays (numpy's layout) and to the JSON the
//! `persistence` command line writes.

use crate::input::InputError;
use graph_persistence::{Diagram, Options, Order, Persistence, PersistencePair};
use serde::Serialize;

/// The death an essential class gets in the array form: the far end of the filtration's
/// direction (`-inf` when thresholds fall, `+inf` when they rise), so that `death - birth` has
/// the sign of every other point's and `-death` is GUDHI's `inf` for a superlevel filtration.
pub fn essential_death(order: Order) -> f64 {
    match order {
        Order::Superlevel => f64::NEG_INFINITY,
        Order::Sublevel => f64::INFINITY,
    }
}

/// `(birth, death)` rows, row-major, essential deaths at [`essential_death`].
pub fn points(d: &Diagram, order: Order) -> Vec<f64> {
    let far = essential_death(order);
    let mut out = crate::memory::huge_vec(2 * d.pairs.len());
    for p in &d.pairs {
        out.push(p.birth);
        out.push(p.death().unwrap_or(far));
    }
    out
}

/// The winding rows of a dimension-1 diagram, `dim` components each, row-major.
pub fn windings(d: &Diagram, dim: usize) -> Vec<i32> {
    let mut out = Vec::with_capacity(dim * d.pairs.len());
    for p in &d.pairs {
        match p.winding() {
            Some(w) if w.len() == dim => out.extend_from_slice(w),
            _ => out.extend(std::iter::repeat_n(0, dim)),
        }
    }
    out
}

/// The strongest weight within the floor (the weakest within the ceiling for sublevel), if
/// any: where the command line's sampled Betti curve starts. Shifted edges count even when the
/// open boundary cuts them, as in the command line. Taken from the weights the caller passed,
/// one pass over 8 bytes an edge.
pub fn extreme_weight(weights: &[f64], options: &Options) -> Option<f64> {
    let w = weights.iter().copied();
    match options.order {
        Order::Superlevel => w.filter(|&x| x >= options.floor).reduce(f64::max),
        Order::Sublevel => w.filter(|&x| x <= options.ceiling).reduce(f64::min),
    }
}

/// The first threshold of the command line's `--betti-grid`: the extreme weight, or the end.
pub fn grid_start(extreme: Option<f64>, order: Order, end: f64) -> f64 {
    match (extreme, order) {
        (None, _) => end,
        (Some(x), Order::Superlevel) => x.max(end),
        (Some(x), Order::Sublevel) => x.min(end),
    }
}

/// The command line's `betti_curve` object.
#[derive(Serialize)]
struct BettiGrid {
    thresholds: Vec<f64>,
    betti0: Vec<usize>,
    betti1: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    betti2: Option<Vec<usize>>,
}

/// The layout of `persistence diagram`'s output, key for key, so that files written from
/// Python and from the command line can be read by the same code (and by `persistence
/// distance`).
#[derive(Serialize)]
struct CliJson<'a> {
    order: Order,
    #[serde(skip_serializing_if = "Option::is_none")]
    floor: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ceiling: Option<Option<f64>>,
    end: f64,
    boundary: graph_persistence::Boundary,
    vertices: usize,
    edges: usize,
    excluded_edges: usize,
    cut_edges: usize,
    parallel_edges: usize,
    parallel: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    triangles: Option<usize>,
    diagrams: &'a [Diagram],
    total_persistence: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    spanning: Option<&'a graph_persistence::Spanning>,
    #[serde(skip_serializing_if = "Option::is_none")]
    betti_curve: Option<BettiGrid>,
}

/// Edges repeating an earlier one (same endpoints and the same shift seen from the smaller
/// endpoint), as the command line counts them in `"parallel_edges"`.
pub fn parallel_edges(graph: &graph_persistence::WeightedGraph) -> usize {
    let mut seen = std::collections::HashSet::with_capacity(graph.edges().len());
    graph
        .edges()
        .iter()
        .filter(|e| {
            let key = if e.u <= e.v {
                (e.u, e.v, e.shift)
            } else {
                (e.v, e.u, e.shift.map(|c| -c))
            };
            !seen.insert(key)
        })
        .count()
}

/// The JSON `persistence diagram` writes for the same graph and options (pretty-printed, as
/// the command line writes it, or on one line), with `betti_grid` thresholds sampled.
/// `vertices` is the caller's vertex count (the library's graph may hold more, see `ids`).
pub fn cli_json(
    p: &Persistence,
    options: &Options,
    vertices: usize,
    parallel_edges: usize,
    grid_start: f64,
    betti_grid: Option<usize>,
    pretty: bool,
) -> Result<String, serde_json::Error> {
    let dims = p.diagrams.len();
    let betti_curve = betti_grid.map(|k| {
        let thresholds = graph_persistence::linear_grid(grid_start, p.end, k);
        let sample = |d: usize| p.betti_curve(d).sample(&thresholds);
        BettiGrid {
            betti0: sample(0),
            betti1: sample(1),
            betti2: (dims > 2).then(|| sample(2)),
            thresholds,
        }
    });
    let out = CliJson {
        order: p.order,
        floor: (p.order == Order::Superlevel).then_some(options.floor),
        ceiling: (p.order == Order::Sublevel)
            .then_some(options.ceiling.is_finite().then_some(options.ceiling)),
        end: p.end,
        boundary: p.boundary,
        vertices,
        edges: p.edges,
        excluded_edges: p.excluded_edges,
        cut_edges: p.cut_edges,
        parallel_edges,
        // The binding keeps every copy, as the command line's default `--parallel keep`.
        parallel: "keep",
        triangles: options.triangles.then_some(p.triangles),
        diagrams: &p.diagrams,
        total_persistence: (0..dims).map(|d| p.total_persistence(d)).collect(),
        spanning: p.spanning.as_ref(),
        betti_curve,
    };
    if pretty {
        serde_json::to_string_pretty(&out)
    } else {
        serde_json::to_string(&out)
    }
}

/// A diagram from `(birth, death)` rows: an infinite death (either sign) is an essential
/// class. `which` names the argument in messages.
pub fn diagram_from_points(rows: &[f64], which: &str) -> Result<Diagram, InputError> {
    let mut pairs = Vec::with_capacity(rows.len() / 2);
    for (i, row) in rows.chunks_exact(2).enumerate() {
        let (birth, death) = (row[0], row[1]);
        if !birth.is_finite() {
            return Err(InputError::value(format!(
                "{which}: point {i} has birth {birth}: births must be finite numbers"
            )));
        }
        if death.is_nan() {
            return Err(InputError::value(format!(
                "{which}: point {i} has death NaN: deaths are numbers, or ±inf for an essential class"
            )));
        }
        pairs.push(PersistencePair::new(
            birth,
            death.is_finite().then_some(death),
        ));
    }
    Ok(Diagram {
        dimension: 0,
        pairs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use graph_persistence::{persistence, Boundary, Edge, WeightedGraph};

    fn weights(g: &WeightedGraph) -> Vec<f64> {
        g.edges().iter().map(|e| e.weight).collect()
    }

    /// The README's four-edge example and the JSON it documents for the command line.
    #[test]
    fn json_has_the_command_lines_layout() {
        let g =
            WeightedGraph::from_triples(4, &[(0, 1, 5.0), (2, 3, 4.0), (1, 2, 2.0), (0, 2, 1.5)])
                .unwrap();
        let o = Options::default();
        let p = persistence(&g, &o).unwrap();
        let text = cli_json(
            &p,
            &o,
            p.vertices,
            parallel_edges(&g),
            grid_start(extreme_weight(&weights(&g), &o), o.order, p.end),
            None,
            false,
        )
        .unwrap();
        assert_eq!(
            text,
            r#"{"order":"superlevel","floor":0.0,"end":0.0,"boundary":"open","vertices":4,"edges":4,"excluded_edges":0,"cut_edges":0,"parallel_edges":0,"parallel":"keep","diagrams":[{"dimension":0,"pairs":[{"birth":4.0,"death":2.0},{"birth":5.0,"death":null}]},{"dimension":1,"pairs":[{"birth":1.5,"death":null}]}],"total_persistence":[7.0,1.5]}"#
        );
        let with_grid = cli_json(
            &p,
            &o,
            p.vertices,
            parallel_edges(&g),
            grid_start(extreme_weight(&weights(&g), &o), o.order, p.end),
            Some(3),
            false,
        )
        .unwrap();
        assert!(with_grid.ends_with(
            r#""betti_curve":{"thresholds":[5.0,2.5,0.0],"betti0":[1,2,1],"betti1":[0,0,1]}}"#
        ));
    }

    #[test]
    fn periodic_json_and_arrays() {
        let edges = vec![
            Edge::new(0, 1, 3.0),
            Edge::new(1, 2, 2.0),
            Edge::new(2, 0, 1.0).with_shift([1, 0, 0]),
        ];
        let g = WeightedGraph::periodic(3, edges, 2).unwrap();
        let o = Options {
            boundary: Boundary::Periodic,
            order: Order::Sublevel,
            ..Options::default()
        };
        let p = persistence(&g, &o).unwrap();
        assert_eq!(
            points(p.diagram(0).unwrap(), o.order),
            vec![1.0, f64::INFINITY]
        );
        assert_eq!(
            points(p.diagram(1).unwrap(), o.order),
            vec![3.0, f64::INFINITY]
        );
        assert_eq!(windings(p.diagram(1).unwrap(), 2), vec![1, 0]);
        let text = cli_json(
            &p,
            &o,
            p.vertices,
            parallel_edges(&g),
            grid_start(extreme_weight(&weights(&g), &o), o.order, p.end),
            None,
            false,
        )
        .unwrap();
        assert!(text
            .starts_with(r#"{"order":"sublevel","ceiling":null,"end":3.0,"boundary":"periodic""#));
        assert!(text.contains(r#""winding":[1,0]"#));
        assert!(text.ends_with(
            r#""spanning":{"rank_thresholds":[3.0,null],"axis_thresholds":[3.0,null]}}"#
        ));
    }

    #[test]
    fn diagrams_from_rows() {
        let d = diagram_from_points(&[3.0, 1.0, 2.0, f64::NEG_INFINITY], "a").unwrap();
        assert_eq!(d.pairs[1].death(), None);
        assert_eq!(d.essential_count(), 1);
        let e = diagram_from_points(&[f64::INFINITY, 1.0], "b").unwrap_err();
        assert_eq!(
            e.message,
            "b: point 0 has birth inf: births must be finite numbers"
        );
        assert!(diagram_from_points(&[1.0, f64::NAN], "a").is_err());
    }
}
