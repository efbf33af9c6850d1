//! Which loops wind: a loop winds when its birth enlarges the lattice of its component's
//! windings. Checked against a brute force that recomputes every component's lattice from
//! scratch (rank and the gcd of maximal minors, no normal form), on random periodic multigraphs
//! and lattices in 2D and 3D, tori and cylinders; and shown not to depend on vertex labels or
//! row order.

mod common;

use common::{walk_shift, winding_births};
use graph_persistence::{persistence, Boundary, Edge, Options, Order, Persistence, WeightedGraph};
use proptest::prelude::*;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn periodic_options(cycles: bool) -> Options {
    Options {
        boundary: Boundary::Periodic,
        cycles,
        floor: f64::NEG_INFINITY,
        ..Options::default()
    }
}

fn run(n: usize, edges: &[Edge], dim: usize, cycles: bool) -> Persistence {
    let g = WeightedGraph::periodic(n, edges.to_vec(), dim).unwrap();
    persistence(&g, &periodic_options(cycles)).unwrap()
}

/// Birth values of the loops the library says wind, sorted.
fn library_winding_births(p: &Persistence) -> Vec<f64> {
    let mut b: Vec<f64> = p
        .diagram(1)
        .unwrap()
        .pairs
        .iter()
        .filter(|q| q.winds())
        .map(|q| q.birth)
        .collect();
    b.sort_by(f64::total_cmp);
    b
}

/// Every loop's representative is a closed walk from its birth edge whose shifts sum to its
/// reported winding, zero for a loop that does not wind.
fn check_cycles(edges: &[Edge], p: &Persistence, dim: usize) -> Result<(), TestCaseError> {
    for pair in &p.diagram(1).unwrap().pairs {
        let cycle = pair.cycle().unwrap();
        let total = walk_shift(edges, cycle, pair.cycle_directions().unwrap());
        prop_assert!(total.is_ok(), "{:?}", total);
        let w = pair.winding().unwrap();
        prop_assert_eq!(&total.unwrap()[..dim], w, "cycle {:?}", cycle);
        prop_assert_eq!(edges[cycle[0]].weight, pair.birth);
        prop_assert!(cycle.iter().all(|&k| edges[k].weight >= pair.birth));
    }
    Ok(())
}

/// Random periodic multigraph: few vertices, shifts in {−2, …, 2} along the periodic axes
/// (the first `axes`), distinct weights (ties would make the order, and so
/// which of two tied loops winds, depend on the rows).
fn periodic_multigraph(axes: usize) -> impl Strategy<Value = (usize, Vec<Edge>)> {
    (2usize..=6).prop_flat_map(move |n| {
        let edge = (0..n, 0..n, prop::array::uniform3(-2i32..=2), 0u8..3).prop_map(
            move |(u, v, s, kind)| {
                let mut shift = [0; 3];
                // A third of the edges unshifted, so that contractible loops are common.
                if kind > 0 {
                    shift[..axes].copy_from_slice(&s[..axes]);
                }
                (u, v, shift)
            },
        );
        (Just(n), prop::collection::vec(edge, 0..=12)).prop_map(move |(n, raw)| {
            let edges = raw
                .into_iter()
                .enumerate()
                .filter(|(_, (u, v, _))| u != v)
                .map(|(k, (u, v, s))| Edge::new(u, v, 100.0 - k as f64).with_shift(s))
                .collect::<Vec<_>>();
            (n, edges)
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn winding_loops_match_brute_force_2d((n, edges) in periodic_multigraph(2)) {
        let p = run(n, &edges, 2, true);
        let (grows, raises) = winding_births(n, &edges, Order::Superlevel);
        prop_assert_eq!(library_winding_births(&p), grows.clone());
        // Raising the rank always enlarges the lattice.
        prop_assert!(raises.iter().all(|b| grows.contains(b)));
        prop_assert_eq!(p.winding_loops(), grows.len());
        check_cycles(&edges, &p, 2)?;
    }

    #[test]
    fn winding_loops_match_brute_force_3d((n, edges) in periodic_multigraph(3)) {
        let p = run(n, &edges, 3, true);
        prop_assert_eq!(library_winding_births(&p), winding_births(n, &edges, Order::Superlevel).0);
        check_cycles(&edges, &p, 3)?;
    }

    #[test]
    fn winding_loops_match_brute_force_on_cylinders((n, edges) in periodic_multigraph(1)) {
        // Periodic along x only (a 3D box with walls in y and z).
        let p = run(n, &edges, 3, true);
        prop_assert_eq!(library_winding_births(&p), winding_births(n, &edges, Order::Superlevel).0);
        check_cycles(&edges, &p, 3)?;
    }

    #[test]
    fn winding_does_not_depend_on_labels_rows_or_directions(
        (n, edges) in periodic_multigraph(2),
        seed in any::<u64>(),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut label: Vec<usize> = (0..n).collect();
        label.shuffle(&mut rng);
        let mut other: Vec<Edge> = edges
            .iter()
            .map(|e| {
                let (u, v) = (label[e.u], label[e.v]);
                if rng.gen_bool(0.5) {
                    Edge::new(v, u, e.weight).with_shift(e.shift.map(|c| -c))
                } else {
                    Edge::new(u, v, e.weight).with_shift(e.shift)
                }
            })
            .collect();
        other.shuffle(&mut rng);
        let (a, b) = (run(n, &edges, 2, false), run(n, &other, 2, false));
        prop_assert_eq!(library_winding_births(&a), library_winding_births(&b));
        prop_assert_eq!(a.spanning, b.spanning);
    }
}

/// A periodic grid with random distinct weights: `side^dim` vertices, one edge per vertex and
/// axis to its neighbour, shifted where it wraps; along axes past `periodic` the wrapping
/// edges are left out (a cylinder or slab).
fn grid(side: usize, dim: usize, periodic: usize, seed: u64) -> (usize, Vec<Edge>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = side.pow(dim as u32);
    let mut edges = Vec::new();
    for x in 0..n {
        let mut c = [0usize; 3];
        let mut r = x;
        for coordinate in c.iter_mut().take(dim) {
            *coordinate = r % side;
            r /= side;
        }
        for a in 0..dim {
            let wraps = c[a] + 1 == side;
            if wraps && a >= periodic {
                continue;
            }
            let mut d = c;
            d[a] = (c[a] + 1) % side;
            let y = (0..dim).rev().fold(0, |acc, b| acc * side + d[b]);
            let mut shift = [0; 3];
            if wraps {
                shift[a] = 1;
            }
            edges.push(Edge::new(x, y, rng.gen::<f64>()).with_shift(shift));
        }
    }
    (n, edges)
}

#[test]
fn grids_wind_as_brute_force_says_tori_and_cylinders() {
    for (side, dim, periodic) in [(4, 2, 2), (5, 2, 1), (3, 3, 3), (3, 3, 2), (3, 3, 1)] {
        for seed in 0..6 {
            let (n, edges) = grid(side, dim, periodic, seed);
            let p = run(n, &edges, dim, true);
            let (grows, _) = winding_births(n, &edges, Order::Superlevel);
            assert_eq!(
                library_winding_births(&p),
                grows,
                "{side}^{dim}, {periodic} periodic, seed {seed}"
            );
            check_cycles(&edges, &p, dim).unwrap();
            // At the floor the grid is one component whose lattice is the periodic axes.
            assert!(p.winding_loops() >= periodic);
            let ranks = &p.spanning.as_ref().unwrap().rank_thresholds;
            assert_eq!(ranks.iter().filter(|t| t.is_some()).count(), periodic);
        }
    }
}

#[test]
fn a_large_torus_winds_a_handful_of_times_whatever_the_labels() {
    // The forest's windings would count dozens of the 401 loops of a 20 × 20 torus.
    let (n, edges) = grid(20, 2, 2, 7);
    let p = run(n, &edges, 2, true);
    assert_eq!(p.diagram(1).unwrap().pairs.len(), 401);
    let count = p.winding_loops();
    assert!((2..=20).contains(&count), "{count} winding loops");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut label: Vec<usize> = (0..n).collect();
    label.shuffle(&mut rng);
    let relabelled: Vec<Edge> = edges
        .iter()
        .map(|e| Edge::new(label[e.u], label[e.v], e.weight).with_shift(e.shift))
        .collect();
    assert_eq!(
        library_winding_births(&run(n, &relabelled, 2, false)),
        library_winding_births(&p)
    );
}

/// The corner where a winding lies in the rational span of the lattice but not in the lattice:
/// a component that so far winds only twice along x gains a loop winding once. That loop
/// winds (every cycle through its birth edge winds an odd number of times, so none is
/// contractible), though the rank stays 1.
#[test]
fn a_loop_winding_once_where_the_lattice_winds_twice_winds() {
    let edges = vec![
        Edge::new(0, 1, 6.0),
        Edge::new(0, 1, 5.0).with_shift([2, 0, 0]),
        Edge::new(0, 1, 4.0).with_shift([1, 0, 0]),
        Edge::new(0, 1, 3.0).with_shift([3, 0, 0]), // 3 = 3·1: held already
        Edge::new(1, 0, 1.0).with_shift([-1, 0, 0]), // closes a cycle winding −1: held
    ];
    let p = run(2, &edges, 2, true);
    let loops = &p.diagram(1).unwrap().pairs;
    let by_birth = |b: f64| loops.iter().find(|q| q.birth == b).unwrap();
    assert_eq!(by_birth(5.0).winding(), Some(&[2, 0][..]));
    assert_eq!(
        by_birth(4.0).winding(),
        Some(&[1, 0][..]),
        "winds although the rank stays 1"
    );
    assert_eq!(by_birth(3.0).winding(), Some(&[0, 0][..]));
    assert_eq!(by_birth(1.0).winding(), Some(&[0, 0][..]));
    assert_eq!(p.winding_loops(), 2);
    assert_eq!(
        p.spanning.as_ref().unwrap().rank_thresholds,
        vec![Some(5.0), None]
    );
    assert_eq!(p.diagram(1).unwrap().pairs.len(), 4);
    // The contractible representatives go backwards round the loops they cancel.
    let third = by_birth(3.0);
    assert_eq!(
        walk_shift(
            &edges,
            third.cycle().unwrap(),
            third.cycle_directions().unwrap()
        ),
        Ok([0; 3])
    );
    assert!(third.cycle().unwrap().len() >= 2);
    let last = by_birth(1.0);
    assert_eq!(
        walk_shift(
            &edges,
            last.cycle().unwrap(),
            last.cycle_directions().unwrap()
        ),
        Ok([0; 3])
    );
}

/// Merging two components that already wind is no birth; the loop that then closes between
/// them winds by a vector both hold, so it does not wind.
#[test]
fn merging_winding_components_adds_no_winding_loop() {
    let edges = vec![
        Edge::new(0, 1, 7.0),
        Edge::new(2, 3, 6.0),
        Edge::new(0, 1, 5.0).with_shift([1, 0, 0]),
        Edge::new(2, 3, 4.0).with_shift([1, 0, 0]),
        Edge::new(1, 2, 3.0),
        Edge::new(0, 3, 2.0).with_shift([1, 0, 0]),
    ];
    let p = run(4, &edges, 2, true);
    assert_eq!(p.diagram(1).unwrap().pairs.len(), 3);
    assert_eq!(library_winding_births(&p), vec![4.0, 5.0]);
    check_cycles(&edges, &p, 2).unwrap();
}
