//! Graphs for the benchmarks (shared by the criterion bench, the table and the profiling
//! program).
#![allow(dead_code)]

use graph_persistence::{Edge, PeriodicBox, WeightedGraph};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `m` edges between uniformly random distinct vertices of `n`, uniform weights in (0, 10).
pub fn random_graph(n: usize, m: usize, seed: u64) -> WeightedGraph {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let edges = (0..m)
        .map(|_| {
            let u = rng.gen_range(0..n);
            let v = (u + rng.gen_range(1..n)) % n;
            Edge::new(u, v, rng.gen_range(0.0..10.0))
        })
        .collect();
    WeightedGraph::new(n, edges).unwrap()
}

/// A contact-network-like planar graph on the torus: a jittered triangular lattice of
/// `side × side` points, every point joined to its six neighbours (3 edges per point, 2
/// triangles per point), edges crossing the box carrying their shifts; weights are
/// exponentially distributed like contact forces.
pub fn triangulated_torus(side: usize, seed: u64) -> WeightedGraph {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = side * side;
    let id = |i: usize, j: usize| (j % side) * side + (i % side);
    let mut edges = Vec::with_capacity(3 * n);
    for j in 0..side {
        for i in 0..side {
            for (di, dj) in [(1, 0), (0, 1), (1, 1)] {
                let (ii, jj) = (i + di, j + dj);
                let shift = [(ii / side) as i32, (jj / side) as i32, 0];
                let w: f64 = -rng.gen_range(1e-9f64..1.0).ln();
                edges.push(Edge::new(id(i, j), id(ii, jj), w).with_shift(shift));
            }
        }
    }
    WeightedGraph::periodic(n, edges, 2).unwrap()
}

/// Random points in a periodic 2D box joined when closer than `cutoff` (minimum image):
/// mean degree ≈ π cutoff² density.
pub fn random_geometric_torus(n: usize, mean_degree: f64, seed: u64) -> WeightedGraph {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let l = (n as f64).sqrt();
    let b = PeriodicBox::new_2d(l, l).unwrap();
    let cutoff = (mean_degree / std::f64::consts::PI).sqrt();
    let pts: Vec<[f64; 3]> = (0..n)
        .map(|_| [rng.gen_range(0.0..l), rng.gen_range(0.0..l), 0.0])
        .collect();
    let cells = (l / cutoff).floor().max(1.0) as usize;
    let cell_of = |x: f64| ((x / l * cells as f64) as usize).min(cells - 1);
    let mut grid = vec![Vec::new(); cells * cells];
    for (k, p) in pts.iter().enumerate() {
        grid[cell_of(p[1]) * cells + cell_of(p[0])].push(k);
    }
    let mut edges = Vec::new();
    for (k, p) in pts.iter().enumerate() {
        let (ci, cj) = (cell_of(p[0]), cell_of(p[1]));
        for dj in [cells - 1, 0, 1] {
            for di in [cells - 1, 0, 1] {
                for &q in &grid[((cj + dj) % cells) * cells + (ci + di) % cells] {
                    if q <= k {
                        continue;
                    }
                    let (sep, shift) = b.minimum_image(*p, pts[q]);
                    let r = (sep[0] * sep[0] + sep[1] * sep[1]).sqrt();
                    if r < cutoff {
                        edges.push(
                            Edge::new(k, q, -rng.gen_range(1e-9f64..1.0).ln()).with_shift(shift),
                        );
                    }
                }
            }
        }
    }
    edges.sort_by_key(|e| (e.u, e.v));
    edges.dedup_by_key(|e| (e.u, e.v, e.shift));
    WeightedGraph::periodic(n, edges, 2).unwrap()
}

/// The baseline: sorting the edge weights alone.
pub fn sort_weights(g: &WeightedGraph) -> Vec<f64> {
    let mut w: Vec<f64> = g.edges().iter().map(|e| e.weight).collect();
    w.sort_unstable_by(f64::total_cmp);
    w
}
