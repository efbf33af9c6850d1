//! What the library refuses instead of aborting, and representative cycles walked on demand
//! being exactly the ones `persistence` attaches.

use graph_persistence::{
    persistence, persistence_with_cycles, Boundary, Edge, GraphError, Options, WeightedGraph,
    MAX_VERTICES,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn vertex_counts_beyond_the_index_are_refused() {
    let edges = vec![Edge::new(0, 1, 1.0)];
    let err = WeightedGraph::new(MAX_VERTICES + 1, edges.clone()).unwrap_err();
    assert!(
        matches!(err, GraphError::TooManyVertices { vertices, max } if vertices == MAX_VERTICES + 1 && max == MAX_VERTICES),
        "{err}"
    );
    assert!(WeightedGraph::periodic(usize::MAX, edges, 2).is_err());
    // At the limit the graph is legal; nothing is allocated per vertex until persistence.
    assert_eq!(
        WeightedGraph::new(MAX_VERTICES, vec![Edge::new(0, MAX_VERTICES - 1, 1.0)])
            .unwrap()
            .vertex_count(),
        MAX_VERTICES
    );
}

/// A jittered triangulated torus with random weights: loops that wind, loops that do not, and
/// (with triangles) loops that die.
fn torus(side: usize, seed: u64) -> WeightedGraph {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let id = |i: usize, j: usize| (j % side) * side + (i % side);
    let mut edges = Vec::new();
    for j in 0..side {
        for i in 0..side {
            for (di, dj) in [(1, 0), (0, 1), (1, 1)] {
                let shift = [((i + di) / side) as i32, ((j + dj) / side) as i32, 0];
                let w = rng.gen_range(0.0..1.0);
                edges.push(Edge::new(id(i, j), id(i + di, j + dj), w).with_shift(shift));
            }
        }
    }
    WeightedGraph::periodic(side * side, edges, 2).unwrap()
}

#[test]
fn cycles_on_demand_equal_the_attached_ones() {
    for (side, seed) in [(5, 1), (8, 2), (12, 3)] {
        let g = torus(side, seed);
        for boundary in [Boundary::Open, Boundary::Periodic] {
            for triangles in [false, true] {
                let options = Options {
                    boundary,
                    triangles,
                    cycles: true,
                    ..Options::default()
                };
                let attached = persistence(&g, &options).unwrap();
                let (bare, cycles) = persistence_with_cycles(&g, &options).unwrap();
                let d1 = &attached.diagram(1).unwrap().pairs;
                let bare1 = &bare.diagram(1).unwrap().pairs;
                assert_eq!(cycles.len(), d1.len());
                assert!(
                    bare1.iter().all(|p| p.cycle().is_none()),
                    "nothing attached"
                );
                let mut deaths = 0;
                for (j, p) in d1.iter().enumerate() {
                    assert_eq!((p.birth, p.death), (bare1[j].birth, bare1[j].death));
                    let walk = cycles.cycle_walk(j);
                    let edges: Vec<usize> = walk.iter().map(|&(k, _)| k).collect();
                    let dirs: Vec<i8> = walk.iter().map(|&(_, d)| d).collect();
                    assert_eq!(Some(&edges[..]), p.cycle(), "point {j}");
                    assert_eq!(Some(&dirs[..]), p.cycle_directions(), "point {j}");
                    assert_eq!(cycles.death_cycle(j).as_deref(), p.death_cycle());
                    deaths += usize::from(p.death_cycle().is_some());
                }
                assert_eq!(deaths > 0, triangles, "{boundary:?}: triangles kill loops");
            }
        }
    }
}
