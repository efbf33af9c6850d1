//! What the library refuses instead of aborting, and representative cycles walked on demand
//! being exactly the ones `persistence` attaches.

use graph_persistence::{
    persistence, persistence_with_cycles, Boundary, Edge, GraphError, Options, PersistenceError,
    WeightedGraph, MAX_SHIFT, MAX_VERTICES,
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

/// Found by fuzzing (apps/fuzz): shifts of `i32::MIN` overflowed the filtration's negations,
/// and large shifts its sums of offsets. Shifts are bounded by `MAX_SHIFT`; offsets that still
/// pass `i32` along a long path are an error, never wrapped into wrong windings.
#[test]
fn shifts_beyond_the_bound_and_offsets_beyond_i32_are_refused() {
    let edge = Edge::new(0, 1, 1.0).with_shift([0, i32::MIN, 0]);
    let err = WeightedGraph::periodic(2, vec![edge], 2).unwrap_err();
    assert!(
        matches!(err, GraphError::ShiftOutOfRange { edge: 0, max, .. } if max == MAX_SHIFT),
        "{err}"
    );
    let edge = Edge::new(0, 1, 1.0).with_shift([MAX_SHIFT, -MAX_SHIFT, 0]);
    assert!(WeightedGraph::periodic(2, vec![edge], 2).is_ok());
    let periodic = Options {
        boundary: Boundary::Periodic,
        ..Options::default()
    };
    // A chain whose every edge crosses MAX_SHIFT boxes: its ends sit `edges · 2^20` boxes
    // apart in the cover, past 2^31 for 2100 edges.
    let chain = |edges: usize| {
        let e = (0..edges)
            .map(|k| Edge::new(k, k + 1, 1.0 + k as f64).with_shift([MAX_SHIFT, 0, 0]))
            .collect();
        WeightedGraph::periodic(edges + 1, e, 1).unwrap()
    };
    assert_eq!(
        persistence(&chain(2100), &periodic).unwrap_err(),
        PersistenceError::OffsetOverflow
    );
    // Half as far fits: one component, no loop.
    let p = persistence(&chain(1000), &periodic).unwrap();
    assert_eq!(p.diagram(0).unwrap().essential_count(), 1);
    assert!(p.diagram(1).unwrap().pairs.is_empty());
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
                    assert_eq!((p.birth, p.death()), (bare1[j].birth, bare1[j].death()));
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
