//! The open filtration without triangles or cycles runs on its own lean path (endpoints in
//! the sort records, a packed union-find, diagrams written directly). Asking for cycles sends
//! the same filtration down the general path: the diagrams must agree bit for bit, signed
//! zeros and tie orders included, on small graphs full of ties and on large ones that reach
//! every branch of the radix sort.

use graph_persistence::{persistence, Edge, Options, Order, Persistence, WeightedGraph};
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
                .map(|q| (q.birth.to_bits(), q.death.map(f64::to_bits)))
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
