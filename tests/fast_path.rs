//! The open filtration without triangles or cycles runs on its own lean path (endpoints in
//! the sort records, a packed union-find, diagrams written directly). Asking for cycles sends
//! the same filtration down the general path: the diagrams must agree bit for bit, signed
//! zeros and tie orders included, on small graphs full of ties and on large ones that reach
//! every branch of the radix sort. The periodic quotient without triangles or cycles has a lean
//! path too, checked the same way.

use graph_persistence::{
    persistence, persistence_with_cycles, Boundary, Edge, Options, Order, Persistence,
    WeightedGraph,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};

/// A diagram's points as bits, in order.
type Points = Vec<(u64, Option<u64>)>;

/// Every point as bits, in order, per dimension; the end; and the counts around them.
fn bits(p: &Persistence) -> (Vec<Points>, u64, [usize; 4]) {
    let diagrams = p
        .diagrams
        .iter()
        .map(|d| {
            d.pairs
                .iter()
                .map(|q| (q.birth.to_bits(), q.death().map(f64::to_bits)))
                .collect()
        })
        .collect();
    let counts = [p.vertices, p.edges, p.excluded_edges, p.cut_edges];
    (diagrams, p.end.to_bits(), counts)
}

fn both_paths_agree(g: &WeightedGraph, opts: Options) -> Result<(), TestCaseError> {
    let fast = persistence(g, &opts).unwrap();
    let general = persistence(
        g,
        &Options {
            cycles: true,
            ..opts
        },
    )
    .unwrap();
    prop_assert_eq!(bits(&fast), bits(&general), "options {:?}", opts);
    Ok(())
}

fn options(sub: bool, limit: u8, keep_zero: bool) -> Options {
    let limit = match limit {
        0 => None,
        1 => Some(0.0),
        2 => Some(-0.0),
        k => Some(k as f64 * 0.5 - 1.0),
    };
    Options {
        order: if sub {
            Order::Sublevel
        } else {
            Order::Superlevel
        },
        floor: if sub {
            0.0
        } else {
            limit.unwrap_or(f64::NEG_INFINITY)
        },
        ceiling: if sub {
            limit.unwrap_or(f64::INFINITY)
        } else {
            f64::INFINITY
        },
        keep_zero,
        ..Options::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, .. ProptestConfig::default() })]

    /// Weights from a few values, signed zeros among them: ties everywhere.
    #[test]
    fn small_graphs_with_ties(
        n in 2usize..12,
        raw in prop::collection::vec((0usize..12, 1usize..12, 0u8..9), 0..40),
        sub in any::<bool>(),
        limit in 0u8..6,
        keep_zero in any::<bool>(),
    ) {
        let edges: Vec<Edge> = raw
            .iter()
            .map(|&(u, d, w)| {
                let (u, v) = (u % n, (u + 1 + d % (n - 1)) % n);
                let weight = match w {
                    0 => 0.0,
                    1 => -0.0,
                    w => (w as f64 - 4.0) * 0.5,
                };
                Edge::new(u, v, weight)
            })
            .collect();
        let g = WeightedGraph::new(n, edges).unwrap();
        both_paths_agree(&g, options(sub, limit, keep_zero))?;
    }
}

#[test]
fn large_graphs_of_several_weight_laws() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for (m, law) in [(100, 0), (5_000, 1), (40_000, 2), (60_000, 3), (200_000, 0)] {
        let n = m / 2 + 1;
        let edges: Vec<Edge> = (0..m)
            .map(|_| {
                let u = rng.gen_range(0..n);
                let v = (u + rng.gen_range(1..n)) % n;
                let w: f64 = match law {
                    0 => rng.gen_range(0.0..10.0),
                    1 => -rng.gen_range(1e-12f64..1.0).ln(),
                    2 => rng.gen_range(0..50) as f64,
                    _ => 1.0 + rng.gen_range(0.0..1e-9),
                };
                Edge::new(u, v, w)
            })
            .collect();
        let g = WeightedGraph::new(n, edges).unwrap();
        for sub in [false, true] {
            both_paths_agree(&g, options(sub, 0, false)).unwrap();
        }
        both_paths_agree(&g, options(false, 4, true)).unwrap();
    }
}

/// The periodic quotient has a lean path of its own; `persistence_with_cycles` sends it down
/// the general one (the cycles themselves are not walked). Windings and spanning included.
fn periodic_paths_agree(g: &WeightedGraph, opts: Options) -> Result<(), TestCaseError> {
    let opts = Options {
        boundary: Boundary::Periodic,
        ..opts
    };
    let fast = persistence(g, &opts).unwrap();
    let (general, _) = persistence_with_cycles(g, &opts).unwrap();
    let windings = |p: &Persistence| -> Vec<Option<Vec<i32>>> {
        p.diagrams[1]
            .pairs
            .iter()
            .map(|q| q.winding().map(<[i32]>::to_vec))
            .collect()
    };
    prop_assert_eq!(bits(&fast), bits(&general), "options {:?}", opts);
    prop_assert_eq!(windings(&fast), windings(&general));
    prop_assert_eq!(&fast.spanning, &general.spanning);
    Ok(())
}

/// A periodic graph: `(u, d, w, sx, sy)` as in `small_graphs_with_ties`, shifts in -1..=2.
fn periodic_graph(n: usize, raw: &[(usize, usize, u8, i32, i32)]) -> WeightedGraph {
    let edges: Vec<Edge> = raw
        .iter()
        .map(|&(u, d, w, sx, sy)| {
            let (u, v) = (u % n, (u + 1 + d % (n - 1)) % n);
            let weight = match w {
                0 => 0.0,
                1 => -0.0,
                w => (w as f64 - 4.0) * 0.5,
            };
            Edge::new(u, v, weight).with_shift([sx, sy, 0])
        })
        .collect();
    WeightedGraph::periodic(n, edges, 2).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, .. ProptestConfig::default() })]

    /// Periodic graphs full of ties, signed zeros and windings.
    #[test]
    fn small_periodic_graphs_with_ties(
        n in 2usize..12,
        raw in prop::collection::vec(
            (0usize..12, 1usize..12, 0u8..9, -1i32..3, prop_oneof![3 => Just(0i32), 1 => -1i32..3]),
            0..40,
        ),
        sub in any::<bool>(),
        limit in 0u8..6,
        keep_zero in any::<bool>(),
    ) {
        let g = periodic_graph(n, &raw);
        periodic_paths_agree(&g, options(sub, limit, keep_zero))?;
    }
}

#[test]
fn large_periodic_graphs() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    for (m, law) in [(5_000, 1), (70_000, 2), (200_000, 0)] {
        let n = m / 2 + 1;
        let raw: Vec<(usize, usize, u8, i32, i32)> = (0..m)
            .map(|_| {
                let shifted = rng.gen_range(0..20) == 0;
                let s = |rng: &mut rand_chacha::ChaCha8Rng| {
                    if shifted {
                        rng.gen_range(-1..2)
                    } else {
                        0
                    }
                };
                let (sx, sy) = (s(&mut rng), s(&mut rng));
                (rng.gen_range(0..n), rng.gen_range(1..n), 0, sx, sy)
            })
            .collect();
        let edges: Vec<Edge> = raw
            .iter()
            .map(|&(u, d, _, sx, sy)| {
                let w: f64 = match law {
                    0 => rng.gen_range(0.0..10.0),
                    1 => -rng.gen_range(1e-12f64..1.0).ln(),
                    _ => rng.gen_range(0..50) as f64,
                };
                Edge::new(u, (u + d) % n, w).with_shift([sx, sy, 0])
            })
            .collect();
        let g = WeightedGraph::periodic(n, edges, 2).unwrap();
        for sub in [false, true] {
            periodic_paths_agree(&g, options(sub, 0, false)).unwrap();
        }
        periodic_paths_agree(&g, options(false, 4, true)).unwrap();
    }
}
