//! Small graphs worked by hand: every expected diagram below was computed on paper.

use graph_persistence::{
    persistence, Boundary, Edge, Options, Order, PersistenceError, WeightedGraph,
};

fn pts(p: &graph_persistence::Persistence, dim: usize) -> Vec<(f64, Option<f64>)> {
    p.diagram(dim)
        .map(|d| d.pairs.iter().map(|q| (q.birth, q.death())).collect())
        .unwrap_or_default()
}

fn run(n: usize, triples: &[(usize, usize, f64)], opts: Options) -> graph_persistence::Persistence {
    persistence(&WeightedGraph::from_triples(n, triples).unwrap(), &opts).unwrap()
}

fn triangles() -> Options {
    Options {
        triangles: true,
        ..Options::default()
    }
}

#[test]
fn issue_example_superlevel() {
    let p = run(
        4,
        &[(0, 1, 5.0), (2, 3, 4.0), (1, 2, 2.0), (0, 2, 1.5)],
        Options::default(),
    );
    assert_eq!(pts(&p, 0), vec![(4.0, Some(2.0)), (5.0, None)]);
    assert_eq!(pts(&p, 1), vec![(1.5, None)]);
    assert_eq!(p.total_persistence(0), 7.0);
    assert_eq!(p.total_persistence(1), 1.5);
    assert_eq!((p.vertices, p.edges, p.excluded_edges), (4, 4, 0));
}

#[test]
fn issue_example_sublevel() {
    let opts = Options {
        order: Order::Sublevel,
        ..Options::default()
    };
    let p = run(
        4,
        &[(0, 1, 5.0), (2, 3, 4.0), (1, 2, 2.0), (0, 2, 1.5)],
        opts,
    );
    // 1.5: {0,2}; 2: 1 joins; 4: 3 joins; 5: closes the loop 0-1-2.
    assert_eq!(pts(&p, 0), vec![(1.5, None)]);
    assert_eq!(pts(&p, 1), vec![(5.0, None)]);
    assert_eq!(p.end, 5.0, "infinite ceiling closes at the largest weight");
    assert_eq!(p.total_persistence(0), 3.5);
    assert_eq!(p.total_persistence(1), 0.0);
}

#[test]
fn path() {
    let p = run(
        4,
        &[(0, 1, 3.0), (1, 2, 2.0), (2, 3, 1.0)],
        Options::default(),
    );
    assert_eq!(pts(&p, 0), vec![(3.0, None)]);
    assert!(pts(&p, 1).is_empty());
    // No loops: τ1 is +0, not the −0 that an empty f64 sum gives (a table would print "-0").
    assert_eq!(p.total_persistence(1).to_bits(), 0.0f64.to_bits());
    assert_eq!(p.total_persistence_p(1, 2.0).to_bits(), 0.0f64.to_bits());
    let z = run(
        4,
        &[(0, 1, 3.0), (1, 2, 2.0), (2, 3, 1.0)],
        Options {
            keep_zero: true,
            ..Options::default()
        },
    );
    assert_eq!(
        pts(&z, 0),
        vec![
            (3.0, Some(3.0)),
            (2.0, Some(2.0)),
            (1.0, Some(1.0)),
            (3.0, None)
        ]
    );
}

#[test]
fn triangle_bare_and_filled() {
    let t = [(0, 1, 3.0), (1, 2, 2.0), (0, 2, 1.0)];
    let p = run(3, &t, Options::default());
    assert_eq!(pts(&p, 0), vec![(3.0, None)]);
    assert_eq!(pts(&p, 1), vec![(1.0, None)]);
    let f = run(3, &t, triangles());
    assert!(pts(&f, 1).is_empty(), "the loop dies the moment it is born");
    assert_eq!(f.triangles, 1);
    let fz = run(
        3,
        &t,
        Options {
            keep_zero: true,
            ..triangles()
        },
    );
    assert_eq!(pts(&fz, 1), vec![(1.0, Some(1.0))]);
    assert!(pts(&fz, 2).is_empty());
}

#[test]
fn two_triangles_sharing_an_edge() {
    let t = [
        (0, 1, 5.0),
        (1, 2, 4.0),
        (0, 2, 3.0),
        (1, 3, 2.0),
        (2, 3, 1.0),
    ];
    let p = run(4, &t, Options::default());
    assert_eq!(pts(&p, 1), vec![(3.0, None), (1.0, None)]);
    let f = run(4, &t, triangles());
    assert!(pts(&f, 1).is_empty());
    assert_eq!(f.triangles, 2);
}

#[test]
fn square_with_diagonal() {
    let t = [
        (0, 1, 4.0),
        (1, 2, 3.0),
        (2, 3, 2.0),
        (3, 0, 1.5),
        (0, 2, 1.0),
    ];
    let p = run(4, &t, Options::default());
    assert_eq!(pts(&p, 0), vec![(4.0, None)]);
    assert_eq!(pts(&p, 1), vec![(1.5, None), (1.0, None)]);
    // The diagonal fills both halves at 1.0: the square loop born at 1.5 dies there.
    let f = run(4, &t, triangles());
    assert_eq!(pts(&f, 1), vec![(1.5, Some(1.0))]);
    assert_eq!(f.total_persistence(1), 0.5);
    assert_eq!(f.triangles, 2);
}

#[test]
fn k4_encloses_a_void() {
    let t = [
        (0, 1, 6.0),
        (0, 2, 5.0),
        (0, 3, 4.0),
        (1, 2, 3.0),
        (1, 3, 2.0),
        (2, 3, 1.0),
    ];
    let f = run(4, &t, triangles());
    // Four triangles, three of them kill loops, the last closes the sphere.
    assert_eq!(f.triangles, 4);
    assert_eq!(pts(&f, 1), vec![]);
    assert_eq!(pts(&f, 2), vec![(1.0, None)]);
}

#[test]
fn parallel_edges_close_a_loop_that_no_triangle_fills() {
    let t = [(0, 1, 2.0), (0, 1, 1.0)];
    assert_eq!(pts(&run(2, &t, Options::default()), 1), vec![(1.0, None)]);
    let f = run(2, &t, triangles());
    assert_eq!(pts(&f, 1), vec![(1.0, None)]);
    assert_eq!(f.triangles, 0);
}

#[test]
fn parallel_edges_make_two_triangles() {
    // 0-1 twice, then 1-2 and 0-2: two distinct 3-cycles.
    let t = [(0, 1, 4.0), (0, 1, 3.0), (1, 2, 2.0), (0, 2, 1.0)];
    let f = run(3, &t, triangles());
    assert_eq!(f.triangles, 2);
    // Loop born at 3 (the 2-cycle) dies at 1 with the two triangles; the one born at 1 too.
    assert_eq!(pts(&f, 1), vec![(3.0, Some(1.0))]);
}

#[test]
fn ties() {
    let t = [(0, 1, 1.0), (1, 2, 1.0), (2, 0, 1.0), (3, 4, 1.0)];
    let p = run(5, &t, Options::default());
    assert_eq!(pts(&p, 0), vec![(1.0, None), (1.0, None)]);
    assert_eq!(pts(&p, 1), vec![(1.0, None)]);
}

#[test]
fn disconnected_with_isolated_vertices() {
    let p = run(6, &[(0, 1, 2.0), (2, 3, 1.0)], Options::default());
    assert_eq!(pts(&p, 0), vec![(2.0, None), (1.0, None)]);
    assert_eq!(p.total_persistence(0), 3.0);
    assert_eq!(p.betti(0, 1.5), 1);
    assert_eq!(p.betti(0, 0.5), 2);
}

#[test]
fn empty_graphs() {
    for n in [0, 3] {
        let p = run(n, &[], Options::default());
        assert!(pts(&p, 0).is_empty() && pts(&p, 1).is_empty());
        assert_eq!(p.total_persistence(0), 0.0);
    }
}

#[test]
fn floor_excludes_and_closes() {
    let t = [(0, 1, 5.0), (2, 3, 4.0), (1, 2, 2.0), (0, 2, 1.5)];
    let p = run(
        4,
        &t,
        Options {
            floor: 1.8,
            ..Options::default()
        },
    );
    assert_eq!(p.excluded_edges, 1);
    assert_eq!(pts(&p, 1), vec![]);
    assert_eq!(p.end, 1.8);
    assert!((p.total_persistence(0) - (2.0 + 5.0 - 1.8)).abs() < 1e-12);
}

#[test]
fn explicit_vertex_values() {
    let g = WeightedGraph::from_triples(3, &[(0, 1, 3.0)])
        .unwrap()
        .with_vertex_values(vec![5.0, 4.0, 2.0])
        .unwrap();
    let p = persistence(&g, &Options::default()).unwrap();
    // 0 enters at 5, 1 at 4, they merge at 3; 2 is alone from 2 on.
    assert_eq!(pts(&p, 0), vec![(4.0, Some(3.0)), (5.0, None), (2.0, None)]);

    let bad = WeightedGraph::from_triples(2, &[(0, 1, 3.0)])
        .unwrap()
        .with_vertex_values(vec![2.0, 3.0])
        .unwrap();
    match persistence(&bad, &Options::default()) {
        Err(PersistenceError::VertexAfterEdge { vertex, edge, .. }) => {
            assert_eq!((vertex, edge), (0, 0))
        }
        other => panic!("expected VertexAfterEdge, got {other:?}"),
    }
}

#[test]
fn ring_around_the_torus() {
    // Four vertices in a row along x, the last edge wraps to the first vertex's next image.
    let edges = vec![
        Edge::new(0, 1, 4.0),
        Edge::new(1, 2, 3.0),
        Edge::new(2, 3, 2.0),
        Edge::new(3, 0, 1.0).with_shift([1, 0, 0]),
    ];
    let g = WeightedGraph::periodic(4, edges, 2).unwrap();
    let open = persistence(&g, &Options::default()).unwrap();
    assert_eq!(pts(&open, 0), vec![(4.0, None)]);
    assert!(pts(&open, 1).is_empty(), "open: a path, no loop");
    assert_eq!(open.cut_edges, 1);
    let torus = persistence(
        &g,
        &Options {
            boundary: Boundary::Periodic,
            ..Options::default()
        },
    )
    .unwrap();
    assert_eq!(pts(&torus, 1), vec![(1.0, None)]);
    assert_eq!(
        torus.diagram(1).unwrap().pairs[0].winding(),
        Some(&[1, 0][..])
    );
    assert_eq!(torus.winding_loops(), 1);
    let s = torus.spanning.unwrap();
    assert_eq!(s.rank_thresholds, vec![Some(1.0), None]);
    assert_eq!(s.axis_thresholds, vec![Some(1.0), None]);
}

#[test]
fn components_merge_across_the_boundary() {
    // Two clusters joined only through the boundary.
    let edges = vec![
        Edge::new(0, 1, 3.0),
        Edge::new(2, 3, 2.0),
        Edge::new(1, 2, 1.0).with_shift([0, -1, 0]),
    ];
    let g = WeightedGraph::periodic(4, edges, 2).unwrap();
    let open = persistence(&g, &Options::default()).unwrap();
    assert_eq!(pts(&open, 0), vec![(3.0, None), (2.0, None)]);
    let torus = persistence(
        &g,
        &Options {
            boundary: Boundary::Periodic,
            ..Options::default()
        },
    )
    .unwrap();
    assert_eq!(pts(&torus, 0), vec![(2.0, Some(1.0)), (3.0, None)]);
    assert_eq!(torus.spanning.unwrap().rank_thresholds, vec![None, None]);
}

#[test]
fn winding_in_two_directions_reaches_rank_two() {
    // One vertex pair with edges wrapping x (at 3) and y (at 2), then a contractible loop (1).
    let edges = vec![
        Edge::new(0, 1, 5.0),
        Edge::new(0, 1, 3.0).with_shift([1, 0, 0]),
        Edge::new(1, 0, 2.0).with_shift([0, 1, 0]),
        Edge::new(0, 1, 1.0),
    ];
    let g = WeightedGraph::periodic(2, edges, 2).unwrap();
    let torus = persistence(
        &g,
        &Options {
            boundary: Boundary::Periodic,
            ..Options::default()
        },
    )
    .unwrap();
    let w: Vec<_> = torus
        .diagram(1)
        .unwrap()
        .pairs
        .iter()
        .map(|p| p.winding().unwrap().to_vec())
        .collect();
    assert_eq!(w, vec![vec![1, 0], vec![0, 1], vec![0, 0]]);
    let s = torus.spanning.unwrap();
    assert_eq!(s.rank_thresholds, vec![Some(3.0), Some(2.0)]);
    assert_eq!(s.axis_thresholds, vec![Some(3.0), Some(2.0)]);
}

#[test]
fn periodic_triangle_that_winds_is_not_filled() {
    // A 3-cycle whose shifts sum to (1, 0): it wraps, so it is not a triangle of the cover.
    let edges = vec![
        Edge::new(0, 1, 3.0),
        Edge::new(1, 2, 2.0),
        Edge::new(2, 0, 1.0).with_shift([1, 0, 0]),
    ];
    let g = WeightedGraph::periodic(3, edges, 2).unwrap();
    let opts = Options {
        boundary: Boundary::Periodic,
        triangles: true,
        ..Options::default()
    };
    let p = persistence(&g, &opts).unwrap();
    assert_eq!(p.triangles, 0);
    assert_eq!(pts(&p, 1), vec![(1.0, None)]);
}

#[test]
fn periodic_needs_shifts_and_limits_must_be_numbers() {
    let g = WeightedGraph::from_triples(2, &[(0, 1, 1.0)]).unwrap();
    let periodic = Options {
        boundary: Boundary::Periodic,
        ..Options::default()
    };
    assert_eq!(
        persistence(&g, &periodic),
        Err(PersistenceError::NotPeriodic)
    );
    let nan = Options {
        floor: f64::NAN,
        ..Options::default()
    };
    assert!(matches!(
        persistence(&g, &nan),
        Err(PersistenceError::BadLimit { .. })
    ));
}

#[test]
fn graph_validation_names_the_edge() {
    use graph_persistence::GraphError;
    assert_eq!(
        WeightedGraph::from_triples(3, &[(0, 1, 1.0), (2, 2, 1.0)]),
        Err(GraphError::SelfLoop { edge: 1, vertex: 2 })
    );
    assert_eq!(
        WeightedGraph::from_triples(3, &[(0, 3, 1.0)]),
        Err(GraphError::VertexOutOfRange {
            edge: 0,
            vertex: 3,
            vertices: 3
        })
    );
    assert!(matches!(
        WeightedGraph::from_triples(3, &[(0, 1, f64::NAN)]),
        Err(GraphError::NonFiniteWeight { edge: 0, .. })
    ));
    let shifted = vec![Edge::new(0, 1, 1.0).with_shift([0, 0, 1])];
    assert!(matches!(
        WeightedGraph::periodic(2, shifted, 2),
        Err(GraphError::ShiftBeyondDimension { edge: 0, .. })
    ));
}

#[test]
fn cycles_are_closed_and_contain_their_birth_edge() {
    let t = [
        (0, 1, 4.0),
        (1, 2, 3.0),
        (2, 3, 2.0),
        (3, 0, 1.5),
        (0, 2, 1.0),
    ];
    let f = run(
        4,
        &t,
        Options {
            cycles: true,
            triangles: true,
            ..Options::default()
        },
    );
    let pair = &f.diagram(1).unwrap().pairs[0];
    let mut cycle = pair.cycle().unwrap().to_vec();
    cycle.sort_unstable();
    assert_eq!(cycle, vec![0, 1, 2, 3], "the square");
    assert_eq!(pair.death_cycle().map(|c| c.len()), Some(4));
}

#[test]
fn petgraph_graphs_convert() {
    use petgraph::graph::UnGraph;
    use petgraph::graphmap::UnGraphMap;
    use petgraph::stable_graph::StableUnGraph;
    let g = UnGraph::<(), f64>::from_edges([(0, 1, 5.0), (2, 3, 4.0), (1, 2, 2.0), (0, 2, 1.5)]);
    let a = WeightedGraph::from_petgraph(&g, |e| *e.weight()).unwrap();
    let mut s = StableUnGraph::<(), f64>::default();
    let n: Vec<_> = (0..5).map(|_| s.add_node(())).collect();
    s.remove_node(n[4]);
    for &(u, v, w) in &[(0, 1, 5.0), (2, 3, 4.0), (1, 2, 2.0), (0, 2, 1.5)] {
        s.add_edge(n[u], n[v], w);
    }
    let b = WeightedGraph::from_petgraph(&s, |e| *e.weight()).unwrap();
    let m =
        UnGraphMap::<u32, f64>::from_edges([(0, 1, 5.0), (2, 3, 4.0), (1, 2, 2.0), (0, 2, 1.5)]);
    let c = WeightedGraph::from_petgraph(&m, |e| *e.2).unwrap();
    for g in [a, b, c] {
        let p = persistence(&g, &Options::default()).unwrap();
        assert_eq!(pts(&p, 0), vec![(4.0, Some(2.0)), (5.0, None)]);
        assert_eq!(pts(&p, 1), vec![(1.5, None)]);
    }
}
