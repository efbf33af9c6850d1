//! Property tests against brute force: random multigraphs, every threshold recomputed from
//! scratch.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{betti_at, edges_at, walk_shift};
use graph_persistence::{persistence, Boundary, Edge, Options, Order, WeightedGraph};
use proptest::prelude::*;

/// Random multigraph: weights from a small set so that ties are frequent.
fn multigraph(
    max_n: usize,
    max_e: usize,
    periodic: bool,
) -> impl Strategy<Value = (usize, Vec<Edge>)> {
    (2..=max_n).prop_flat_map(move |n| {
        let edge =
            (0..n, 1..n, 0u8..12, -1i32..=1, -1i32..=1).prop_map(move |(u, d, w, sx, sy)| {
                let v = (u + d) % n;
                let e = Edge::new(u, v, w as f64 * 0.5);
                if periodic && (sx != 0 || sy != 0) && w % 3 == 0 {
                    e.with_shift([sx, sy, 0])
                } else {
                    e
                }
            });
        (Just(n), prop::collection::vec(edge, 0..=max_e))
    })
}

fn thresholds(edges: &[Edge]) -> Vec<f64> {
    let mut t: Vec<f64> = edges.iter().map(|e| e.weight).collect();
    t.sort_by(f64::total_cmp);
    t.dedup();
    // Between and beyond the values too.
    let mut all = t.clone();
    for w in t.windows(2) {
        all.push(0.5 * (w[0] + w[1]));
    }
    all.push(t.last().copied().unwrap_or(0.0) + 1.0);
    all
}

fn check_betti(
    n: usize,
    edges: &[Edge],
    opts: Options,
    periodic_graph: bool,
) -> Result<(), TestCaseError> {
    let g = if periodic_graph {
        WeightedGraph::periodic(n, edges.to_vec(), 2).unwrap()
    } else {
        WeightedGraph::new(n, edges.to_vec()).unwrap()
    };
    let p = persistence(&g, &opts).unwrap();
    let keep = |e: &Edge| opts.boundary == Boundary::Periodic || !e.is_shifted();
    let periodic = opts.boundary == Boundary::Periodic;
    for t in thresholds(edges) {
        let in_range = match opts.order {
            Order::Superlevel => t >= opts.floor,
            Order::Sublevel => t <= opts.ceiling,
        };
        if !in_range {
            continue;
        }
        let want = betti_at(n, edges, opts.order, t, &keep, opts.triangles, periodic);
        let dims = if opts.triangles { 3 } else { 2 };
        for (dim, &expected) in want.iter().enumerate().take(dims) {
            prop_assert_eq!(p.betti(dim, t), expected, "β{} at t = {}", dim, t);
        }
        if opts.triangles {
            // Euler: β0 − β1 + β2 = V − E + T.
            let present = edges_at(edges, opts.order, t, &keep);
            let (v, _) = common::vertices_and_components(n, edges, &present);
            let tri = common::triangles_among(edges, &present, periodic).len();
            prop_assert_eq!(
                want[0] as i64 - want[1] as i64 + want[2] as i64,
                v as i64 - present.len() as i64 + tri as i64
            );
        }
    }
    Ok(())
}

/// ∫ β(t) dt over the filtration's range, from the exact step function.
fn integral_of_betti(p: &graph_persistence::Persistence, dim: usize, lo: f64, hi: f64) -> f64 {
    let curve = p.betti_curve(dim);
    let mut cuts: Vec<f64> = curve
        .steps
        .iter()
        .map(|s| s.0)
        .filter(|&x| x > lo && x < hi)
        .collect();
    cuts.push(lo);
    cuts.push(hi);
    cuts.sort_by(f64::total_cmp);
    cuts.windows(2)
        .map(|w| {
            let mid = 0.5 * (w[0] + w[1]);
            (w[1] - w[0]) * p.betti(dim, mid) as f64
        })
        .sum()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

    #[test]
    fn betti_curves_match_brute_force((n, edges) in multigraph(8, 14, false), sub in any::<bool>(), floor in 0u8..4) {
        let opts = Options {
            order: if sub { Order::Sublevel } else { Order::Superlevel },
            floor: floor as f64,
            ceiling: if floor == 0 { f64::INFINITY } else { floor as f64 + 1.5 },
            ..Options::default()
        };
        check_betti(n, &edges, opts, false)?;
    }

    #[test]
    fn triangles_match_boundary_ranks((n, edges) in multigraph(7, 14, false)) {
        let opts = Options { triangles: true, ..Options::default() };
        check_betti(n, &edges, opts, false)?;
    }

    #[test]
    fn periodic_and_open_match_brute_force((n, edges) in multigraph(7, 14, true), triangles in any::<bool>()) {
        for boundary in [Boundary::Open, Boundary::Periodic] {
            let opts = Options { boundary, triangles, ..Options::default() };
            check_betti(n, &edges, opts, true)?;
        }
    }

    #[test]
    fn diagrams_match_the_rank_invariant((n, edges) in multigraph(7, 12, true), triangles in any::<bool>(), periodic in any::<bool>()) {
        // The number of points born by s and still alive at t is the rank of H(K_s) → H(K_t):
        // this pins the pairing itself (the elder rule), not only the Betti numbers.
        let boundary = if periodic { Boundary::Periodic } else { Boundary::Open };
        let g = WeightedGraph::periodic(n, edges.clone(), 2).unwrap();
        let opts = Options { boundary, triangles, ..Options::default() };
        let p = persistence(&g, &opts).unwrap();
        let keep = |e: &Edge| periodic || !e.is_shifted();
        let ts = thresholds(&edges);
        for &s in &ts {
            for &t in ts.iter().filter(|&&t| t <= s && t >= 0.0) {
                let want = common::rank_between(n, &edges, Order::Superlevel, s, t, &keep, triangles, periodic);
                for dim in 0..2 {
                    let got = p.diagrams[dim]
                        .pairs
                        .iter()
                        .filter(|q| q.birth >= s && q.death().is_none_or(|d| d < t))
                        .count();
                    prop_assert_eq!(got, want[dim], "dim {} over [{}, {}]", dim, s, t);
                }
            }
        }
    }

    #[test]
    fn spanning_thresholds_match_brute_force((n, edges) in multigraph(7, 14, true)) {
        let g = WeightedGraph::periodic(n, edges.clone(), 2).unwrap();
        let p = persistence(&g, &Options { boundary: Boundary::Periodic, ..Options::default() }).unwrap();
        let spanning = p.spanning.unwrap();
        let mut ts: Vec<f64> = edges.iter().map(|e| e.weight).collect();
        ts.sort_by(|a, b| b.total_cmp(a));
        ts.dedup();
        let mut want_rank = vec![None; 2];
        let mut want_axis = vec![None; 2];
        for &t in &ts {
            let present = edges_at(&edges, Order::Superlevel, t, &|_| true);
            let (rank, axes) = common::spanning_at(n, &edges, &present, 2);
            for k in 0..2 {
                if rank > k && want_rank[k].is_none() {
                    want_rank[k] = Some(t);
                }
                if axes & (1 << k) != 0 && want_axis[k].is_none() {
                    want_axis[k] = Some(t);
                }
            }
        }
        prop_assert_eq!(spanning.rank_thresholds, want_rank);
        prop_assert_eq!(spanning.axis_thresholds, want_axis);
    }

    #[test]
    fn total_persistence_is_the_integral_of_betti((n, edges) in multigraph(8, 14, false), sub in any::<bool>()) {
        let order = if sub { Order::Sublevel } else { Order::Superlevel };
        let g = WeightedGraph::new(n, edges.clone()).unwrap();
        let p = persistence(&g, &Options { order, ..Options::default() }).unwrap();
        let max = edges.iter().map(|e| e.weight).fold(0.0, f64::max);
        let min = edges.iter().map(|e| e.weight).fold(f64::INFINITY, f64::min);
        let (lo, hi) = match order { Order::Superlevel => (0.0, max), Order::Sublevel => (min.min(max), max) };
        for dim in 0..2 {
            let tau = p.total_persistence(dim);
            let integral = integral_of_betti(&p, dim, lo, hi);
            prop_assert!((tau - integral).abs() < 1e-9, "dim {}: τ = {}, ∫β = {}", dim, tau, integral);
        }
    }

    #[test]
    fn invariant_under_edge_permutation_and_relabelling(
        (n, edges) in multigraph(8, 14, true),
        seed in any::<u64>(),
        triangles in any::<bool>(),
    ) {
        use rand::{seq::SliceRandom, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut perm: Vec<usize> = (0..n).collect();
        perm.shuffle(&mut rng);
        let mut shuffled: Vec<Edge> = edges
            .iter()
            .map(|e| Edge { u: perm[e.u], v: perm[e.v], ..*e })
            .collect();
        shuffled.shuffle(&mut rng);
        // Reversing an edge negates its shift.
        for e in shuffled.iter_mut().step_by(2) {
            *e = Edge { u: e.v, v: e.u, weight: e.weight, shift: [-e.shift[0], -e.shift[1], -e.shift[2]] };
        }
        for boundary in [Boundary::Open, Boundary::Periodic] {
            let opts = Options { boundary, triangles, ..Options::default() };
            let a = persistence(&WeightedGraph::periodic(n, edges.clone(), 2).unwrap(), &opts).unwrap();
            let b = persistence(&WeightedGraph::periodic(n, shuffled.clone(), 2).unwrap(), &opts).unwrap();
            for dim in 0..a.diagrams.len() {
                let pa: Vec<_> = a.diagrams[dim].pairs.iter().map(|p| (p.birth, p.death())).collect();
                let pb: Vec<_> = b.diagrams[dim].pairs.iter().map(|p| (p.birth, p.death())).collect();
                prop_assert_eq!(pa, pb, "dimension {}", dim);
            }
            prop_assert_eq!(a.spanning, b.spanning);
        }
    }

    #[test]
    fn representative_cycles_are_valid((n, edges) in multigraph(8, 14, true), triangles in any::<bool>()) {
        let g = WeightedGraph::periodic(n, edges.clone(), 2).unwrap();
        let opts = Options { boundary: Boundary::Periodic, cycles: true, triangles, ..Options::default() };
        let p = persistence(&g, &opts).unwrap();
        for pair in &p.diagram(1).unwrap().pairs {
            let cycle = pair.cycle().unwrap();
            let cyc: Vec<Edge> = cycle.iter().map(|&k| edges[k]).collect();
            // A closed walk whose shifts sum to the reported winding exactly.
            let total = walk_shift(&edges, cycle, pair.cycle_directions().unwrap());
            prop_assert!(total.is_ok(), "not a closed walk: {:?}: {:?}", cycle, total);
            let (total, w) = (total.unwrap(), pair.winding().unwrap());
            prop_assert_eq!(&total[..2], w, "cycle {:?}", cycle);
            // It starts with its birth edge.
            prop_assert_eq!(edges[cycle[0]].weight, pair.birth);
            // Within the complex at birth, and containing an edge born exactly then.
            prop_assert!(cyc.iter().all(|e| e.weight >= pair.birth));
            prop_assert!(cyc.iter().any(|e| e.weight == pair.birth));
            if let Some(dc) = pair.death_cycle() {
                // A mod-2 cycle (every vertex of even degree), entered before the death.
                let mut degree = vec![0; n];
                for &k in dc {
                    degree[edges[k].u] += 1;
                    degree[edges[k].v] += 1;
                    prop_assert!(edges[k].weight >= pair.death().unwrap());
                }
                prop_assert!(degree.iter().all(|d| d % 2 == 0));
                prop_assert!(!dc.is_empty());
            }
        }
    }
}
