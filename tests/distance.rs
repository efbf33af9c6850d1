//! Behaviour of the diagram distances through the public API: hand-worked cases, a brute-force
//! oracle over every perfect matching of the augmented problem, metric properties and the
//! essential-point policies.

use graph_persistence::{
    bottleneck, wasserstein, Diagram, DistanceError, EssentialPolicy, PersistencePair,
};
use proptest::prelude::*;

const FLOOR: EssentialPolicy = EssentialPolicy::Floor;
const MATCH: EssentialPolicy = EssentialPolicy::Match;

fn diagram(dimension: usize, points: &[(f64, Option<f64>)]) -> Diagram {
    Diagram {
        dimension,
        pairs: points
            .iter()
            .map(|&(b, d)| PersistencePair::new(b, d))
            .collect(),
    }
}

fn finite(points: &[(f64, f64)]) -> Diagram {
    let v: Vec<_> = points.iter().map(|&(b, d)| (b, Some(d))).collect();
    diagram(1, &v)
}

fn close(x: f64, y: f64) -> bool {
    (x - y).abs() <= 1e-9 * (1.0 + x.abs().max(y.abs()))
}

fn w(a: &Diagram, b: &Diagram, p: f64) -> f64 {
    wasserstein(a, b, p, 0.0, FLOOR).unwrap()
}

fn bn(a: &Diagram, b: &Diagram) -> f64 {
    bottleneck(a, b, 0.0, FLOOR).unwrap()
}

// ---------------------------------------------------------------- hand-worked examples

#[test]
fn empty_diagrams_are_at_distance_zero() {
    let e = finite(&[]);
    assert_eq!(bn(&e, &e), 0.0);
    assert_eq!(w(&e, &e, 1.0), 0.0);
    assert_eq!(w(&e, &e, 2.0), 0.0);
}

#[test]
fn a_lone_point_goes_to_the_diagonal_at_half_its_persistence() {
    let e = finite(&[]);
    let a = finite(&[(0.0, 2.0)]);
    assert_eq!(bn(&a, &e), 1.0);
    assert_eq!(bn(&e, &a), 1.0);
    for p in [1.0, 2.0, 3.5] {
        assert!(close(w(&a, &e, p), 1.0));
    }
    // Superlevel point (birth > death): the same.
    let s = finite(&[(2.0, 0.0)]);
    assert_eq!(bn(&s, &e), 1.0);
    assert!(close(w(&e, &s, 2.0), 1.0));
}

#[test]
fn two_nearby_single_points_match_each_other() {
    // L∞ distance 1; diagonal costs 2 and 1.5: matching the points wins.
    let a = finite(&[(0.0, 4.0)]);
    let b = finite(&[(1.0, 4.0)]);
    assert_eq!(bn(&a, &b), 1.0);
    assert!(close(w(&a, &b, 1.0), 1.0));
    assert!(close(w(&a, &b, 2.0), 1.0));
}

#[test]
fn two_far_single_points_both_go_to_the_diagonal() {
    // L∞ distance 6; diagonal costs 1 and 1.5.
    let a = finite(&[(0.0, 2.0)]);
    let b = finite(&[(5.0, 8.0)]);
    assert_eq!(bn(&a, &b), 1.5);
    assert!(close(w(&a, &b, 1.0), 2.5));
    assert!(close(w(&a, &b, 2.0), 3.25f64.sqrt()));
}

/// A = {a1 = (0,4), a2 = (1,3)}, B = {b1 = (0,5), b2 = (3,4)}.
/// Diagonal costs: a1 2, a2 1, b1 2.5, b2 0.5. L∞: a1b1 1, a1b2 3, a2b1 2, a2b2 2.
/// Matchings (W1 / sum of squares / max):
///   a1b1 + a2b2:            3   / 5     / 2
///   a1b1 + a2Δ + b2Δ:       2.5 / 2.25  / 1     <- optimal for all three
///   a1b2 + a2b1:            5   / 13    / 3
///   a1Δ + a2b1 + b2Δ:       4.5 / 8.25  / 2
///   a1Δ + a2b2 + b1Δ:       6.5 / 14.25 / 2.5
///   a1b2 + a2Δ + b1Δ:       6.5 / 16.25 / 3
///   everything to Δ:        6   / 11.5  / 2.5
/// a1 costs at least 1 wherever it goes, so the bottleneck is 1.
#[test]
fn worked_two_by_two_example() {
    let a = finite(&[(0.0, 4.0), (1.0, 3.0)]);
    let b = finite(&[(0.0, 5.0), (3.0, 4.0)]);
    assert_eq!(bn(&a, &b), 1.0);
    assert!(close(w(&a, &b, 1.0), 2.5));
    assert!(close(w(&a, &b, 2.0), 1.5));
    // The same diagrams in superlevel form (birth and death swapped): same distances.
    let sa = finite(&[(4.0, 0.0), (3.0, 1.0)]);
    let sb = finite(&[(5.0, 0.0), (4.0, 3.0)]);
    assert_eq!(bn(&sa, &sb), 1.0);
    assert!(close(w(&sa, &sb, 1.0), 2.5));
    assert!(close(w(&sb, &sa, 2.0), 1.5));
}

// ---------------------------------------------------------------- essential policies

#[test]
fn floor_closes_essential_points_at_the_end() {
    // Superlevel: an essential class born at 3, filtration ends at the floor 0: point (3, 0).
    let a = diagram(0, &[(3.0, None)]);
    let e = diagram(0, &[]);
    assert_eq!(bottleneck(&a, &e, 0.0, FLOOR).unwrap(), 1.5);
    assert!(close(wasserstein(&a, &e, 2.0, 0.0, FLOOR).unwrap(), 1.5));
    // Sublevel: born at 1, end 10: point (1, 10).
    let s = diagram(0, &[(1.0, None)]);
    assert_eq!(bottleneck(&s, &e, 10.0, FLOOR).unwrap(), 4.5);
    // Different Betti numbers stay at a finite distance.
    let b = diagram(0, &[(3.0, None), (2.0, None)]);
    let d = bottleneck(&a, &b, 0.0, FLOOR).unwrap();
    assert!(d.is_finite());
    assert_eq!(d, 1.0); // (2, 0) to the diagonal
                        // An essential point is the same as an ordinary one dying at the end.
    let c = diagram(0, &[(3.0, Some(0.0))]);
    assert_eq!(bottleneck(&a, &c, 0.0, FLOOR).unwrap(), 0.0);
    assert_eq!(wasserstein(&a, &c, 1.0, 0.0, FLOOR).unwrap(), 0.0);
}

#[test]
fn match_with_different_essential_counts_is_infinite() {
    let a = diagram(0, &[(3.0, None), (1.0, Some(0.5))]);
    let b = diagram(0, &[(3.0, None), (2.0, None)]);
    let e = diagram(0, &[]);
    for (x, y) in [(&a, &b), (&b, &a), (&a, &e), (&e, &b)] {
        assert_eq!(bottleneck(x, y, 0.0, MATCH).unwrap(), f64::INFINITY);
        assert_eq!(wasserstein(x, y, 1.0, 0.0, MATCH).unwrap(), f64::INFINITY);
        assert_eq!(wasserstein(x, y, 2.0, 0.0, MATCH).unwrap(), f64::INFINITY);
        // The floor policy keeps them finite.
        assert!(bottleneck(x, y, 0.0, FLOOR).unwrap().is_finite());
        assert!(wasserstein(x, y, 2.0, 0.0, FLOOR).unwrap().is_finite());
    }
}

#[test]
fn match_pairs_essential_points_by_birth() {
    // Essential: births {0, 5} vs {1, 7}: sorted matching, costs 1 and 2.
    // Ordinary: (0, 2) alone goes to the diagonal, cost 1.
    let a = diagram(1, &[(5.0, None), (0.0, None), (0.0, Some(2.0))]);
    let b = diagram(1, &[(1.0, None), (7.0, None)]);
    // `end` is ignored by the match policy, even a non-finite one.
    for end in [0.0, 100.0, f64::NAN] {
        assert_eq!(bottleneck(&a, &b, end, MATCH).unwrap(), 2.0);
        assert!(close(wasserstein(&a, &b, 1.0, end, MATCH).unwrap(), 4.0));
        assert!(close(
            wasserstein(&a, &b, 2.0, end, MATCH).unwrap(),
            6f64.sqrt()
        ));
    }
    // An essential point is never sent to the diagonal, even when that would be cheaper.
    let c = diagram(1, &[(0.0, None)]);
    let d = diagram(1, &[(100.0, None)]);
    assert_eq!(bottleneck(&c, &d, 0.0, MATCH).unwrap(), 100.0);
}

// ---------------------------------------------------------------- errors

#[test]
fn invalid_inputs_are_errors_with_clear_messages() {
    let a = finite(&[(0.0, 1.0)]);
    for p in [0.5, 0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = wasserstein(&a, &a, p, 0.0, FLOOR).unwrap_err();
        assert!(matches!(err, DistanceError::InvalidExponent { .. }));
        assert!(err.to_string().contains(">= 1"), "{err}");
    }
    let nan_birth = finite(&[(0.0, 1.0), (f64::NAN, 1.0)]);
    let err = bottleneck(&a, &nan_birth, 0.0, FLOOR).unwrap_err();
    assert!(matches!(
        err,
        DistanceError::NonFinitePoint {
            diagram: "second",
            index: 1,
            ..
        }
    ));
    assert!(err.to_string().contains("point 1"), "{err}");
    let nan_death = finite(&[(0.0, f64::NAN)]);
    let err = wasserstein(&nan_death, &a, 1.0, 0.0, FLOOR).unwrap_err();
    assert!(matches!(
        err,
        DistanceError::NonFinitePoint {
            diagram: "first",
            index: 0,
            ..
        }
    ));
    let inf_death = finite(&[(0.0, f64::INFINITY)]);
    assert!(bottleneck(&inf_death, &a, 0.0, MATCH).is_err());

    let other_dimension = Diagram {
        dimension: 0,
        pairs: a.pairs.clone(),
    };
    let err = bottleneck(&a, &other_dimension, 0.0, FLOOR).unwrap_err();
    assert_eq!(
        err,
        DistanceError::DimensionMismatch {
            first: 1,
            second: 0
        }
    );
    assert!(err.to_string().contains("dimension-1"), "{err}");

    let essential = diagram(1, &[(0.0, None)]);
    let err = bottleneck(&essential, &a, f64::NAN, FLOOR).unwrap_err();
    assert!(matches!(err, DistanceError::NonFiniteEnd { .. }));
    assert!(wasserstein(&a, &essential, 2.0, f64::INFINITY, FLOOR).is_err());
    // No essential point: the end is not needed.
    assert!(bottleneck(&a, &a, f64::NAN, FLOOR).is_ok());
}

// ---------------------------------------------------------------- brute-force oracle

/// The strict augmented construction: rows are A then the projections of B, columns B then
/// the projections of A; a point may go only to its own projection; projections match each
/// other at 0. Under `Match`, essential points may go only to essential points (cost by
/// birth). Returns (bottleneck, [W_p for each p]) by trying every permutation.
fn oracle(
    a: &Diagram,
    b: &Diagram,
    end: f64,
    policy: EssentialPolicy,
    ps: &[f64],
) -> (f64, Vec<f64>) {
    let (n, m) = (a.pairs.len(), b.pairs.len());
    let size = n + m;
    let point = |p: &PersistencePair| -> (f64, Option<f64>) {
        match policy {
            EssentialPolicy::Floor => (p.birth, Some(p.death_or(end))),
            EssentialPolicy::Match => (p.birth, p.death()),
        }
    };
    let pa: Vec<_> = a.pairs.iter().map(point).collect();
    let pb: Vec<_> = b.pairs.iter().map(point).collect();
    let diag = |x: (f64, Option<f64>)| match x.1 {
        Some(d) => (d - x.0).abs() / 2.0,
        None => f64::INFINITY,
    };
    let mut cost = vec![f64::INFINITY; size * size];
    for r in 0..size {
        for c in 0..size {
            cost[r * size + c] = match (r < n, c < m) {
                (true, true) => match (pa[r].1, pb[c].1) {
                    (Some(d1), Some(d2)) => (pa[r].0 - pb[c].0).abs().max((d1 - d2).abs()),
                    (None, None) => (pa[r].0 - pb[c].0).abs(),
                    _ => f64::INFINITY,
                },
                (true, false) if c - m == r => diag(pa[r]),
                (false, true) if r - n == c => diag(pb[c]),
                (false, false) => 0.0,
                _ => f64::INFINITY,
            };
        }
    }
    let mut best_max = f64::INFINITY;
    let mut best_sum = vec![f64::INFINITY; ps.len()];
    let mut perm: Vec<usize> = (0..size).collect();
    let mut counters = vec![0usize; size];
    let mut visit = |perm: &[usize]| {
        let costs = perm.iter().enumerate().map(|(r, &c)| cost[r * size + c]);
        let max = costs.clone().fold(0.0, f64::max);
        if max.is_infinite() {
            return;
        }
        best_max = best_max.min(max);
        for (k, &p) in ps.iter().enumerate() {
            let s: f64 = costs.clone().map(|c| c.powf(p)).sum();
            best_sum[k] = best_sum[k].min(s);
        }
    };
    // Heap's algorithm.
    visit(&perm);
    let mut i = 0;
    while i < size {
        if counters[i] < i {
            if i % 2 == 0 {
                perm.swap(0, i);
            } else {
                perm.swap(counters[i], i);
            }
            visit(&perm);
            counters[i] += 1;
            i = 0;
        } else {
            counters[i] = 0;
            i += 1;
        }
    }
    let ws = best_sum
        .iter()
        .zip(ps)
        .map(|(&s, &p)| s.powf(1.0 / p))
        .collect();
    (best_max, ws)
}

fn coordinate() -> impl Strategy<Value = f64> {
    // Half-integers give ties (equal candidates, zero-persistence points); floats the rest.
    prop_oneof![(0i32..7).prop_map(|x| x as f64 * 0.5), -3.0f64..3.0]
}

fn point(essential_weight: f64) -> impl Strategy<Value = (f64, Option<f64>)> {
    (
        coordinate(),
        coordinate(),
        prop::bool::weighted(essential_weight),
    )
        .prop_map(|(b, d, essential)| (b, if essential { None } else { Some(d) }))
}

fn small_diagram(max: usize) -> impl Strategy<Value = Diagram> {
    prop::collection::vec(point(0.2), 0..=max).prop_map(|v| diagram(1, &v))
}

/// Half the points essential, and both diagrams with the same number of essential points:
/// exercises the `Match` policy's matching among essential points.
fn essential_heavy_pair() -> impl Strategy<Value = (Diagram, Diagram)> {
    (1usize..=3, 0usize..=2, 0usize..=2).prop_flat_map(|(k, oa, ob)| {
        let ess = || prop::collection::vec(coordinate(), k);
        let ord = |n| prop::collection::vec(point(0.0), n);
        (ess(), ord(oa), ess(), ord(ob)).prop_map(|(ea, pa, eb, pb)| {
            let build = |e: Vec<f64>, p: Vec<(f64, Option<f64>)>| {
                let mut v: Vec<_> = e.into_iter().map(|b| (b, None)).collect();
                v.extend(p);
                diagram(1, &v)
            };
            (build(ea, pa), build(eb, pb))
        })
    })
}

fn policy() -> impl Strategy<Value = EssentialPolicy> {
    prop_oneof![Just(FLOOR), Just(MATCH)]
}

const PS: [f64; 3] = [1.0, 2.0, 3.0];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn agrees_with_the_brute_force_oracle(
        a in small_diagram(4), b in small_diagram(4), end in coordinate(), policy in policy()
    ) {
        let (ob, ows) = oracle(&a, &b, end, policy, &PS);
        let got = bottleneck(&a, &b, end, policy).unwrap();
        prop_assert_eq!(got, ob, "bottleneck");
        for (&p, &ow) in PS.iter().zip(&ows) {
            let got = wasserstein(&a, &b, p, end, policy).unwrap();
            if ow.is_infinite() {
                prop_assert_eq!(got, f64::INFINITY);
            } else {
                prop_assert!(close(got, ow), "W_{} = {} but the oracle says {}", p, got, ow);
            }
        }
    }

    #[test]
    fn agrees_with_the_oracle_on_essential_points((a, b) in essential_heavy_pair(),
                                                  end in coordinate(), policy in policy()) {
        let (ob, ows) = oracle(&a, &b, end, policy, &PS);
        prop_assert_eq!(bottleneck(&a, &b, end, policy).unwrap(), ob, "bottleneck");
        for (&p, &ow) in PS.iter().zip(&ows) {
            let got = wasserstein(&a, &b, p, end, policy).unwrap();
            prop_assert!(close(got, ow), "W_{} = {} but the oracle says {}", p, got, ow);
        }
    }

    #[test]
    fn zero_on_identical_and_reordered_diagrams(a in small_diagram(6), end in coordinate(),
                                                policy in policy()) {
        prop_assert_eq!(bottleneck(&a, &a, end, policy).unwrap(), 0.0);
        prop_assert_eq!(wasserstein(&a, &a, 2.0, end, policy).unwrap(), 0.0);
        let mut r = a.clone();
        r.pairs.reverse();
        prop_assert_eq!(bottleneck(&a, &r, end, policy).unwrap(), 0.0);
        prop_assert!(wasserstein(&a, &r, 1.0, end, policy).unwrap() < 1e-12);
    }

    #[test]
    fn symmetric(a in small_diagram(6), b in small_diagram(6), end in coordinate(),
                 policy in policy()) {
        prop_assert_eq!(bottleneck(&a, &b, end, policy).unwrap(),
                        bottleneck(&b, &a, end, policy).unwrap());
        for p in [1.0, 2.5] {
            let ab = wasserstein(&a, &b, p, end, policy).unwrap();
            let ba = wasserstein(&b, &a, p, end, policy).unwrap();
            prop_assert!(ab == ba || close(ab, ba), "{} vs {}", ab, ba);
        }
    }

    #[test]
    fn triangle_inequality(a in small_diagram(6), b in small_diagram(6), c in small_diagram(6),
                           end in coordinate(), policy in policy()) {
        let slack = |x: f64| 1e-9 * (1.0 + x);
        let d = |x: &Diagram, y: &Diagram| bottleneck(x, y, end, policy).unwrap();
        let (ac, ab, bc) = (d(&a, &c), d(&a, &b), d(&b, &c));
        prop_assert!(ac <= ab + bc + slack(ab + bc), "bottleneck {} > {} + {}", ac, ab, bc);
        for p in [1.0, 2.0] {
            let d = |x: &Diagram, y: &Diagram| wasserstein(x, y, p, end, policy).unwrap();
            let (ac, ab, bc) = (d(&a, &c), d(&a, &b), d(&b, &c));
            prop_assert!(ac <= ab + bc + slack(ab + bc), "W_{} {} > {} + {}", p, ac, ab, bc);
        }
    }

    /// For any fixed matching ‖c‖∞ ≤ ‖c‖_q ≤ ‖c‖_p (p ≤ q) and ‖c‖_p ≤ N^(1/p)‖c‖∞, with at
    /// most N = n + m non-zero costs; taking the optimal matchings gives
    /// bottleneck ≤ W_q ≤ W_p ≤ N^(1/p) · bottleneck.
    #[test]
    fn norm_bounds(a in small_diagram(8), b in small_diagram(8), end in coordinate()) {
        let bott = bottleneck(&a, &b, end, FLOOR).unwrap();
        let n = (a.pairs.len() + b.pairs.len()) as f64;
        let ws: Vec<f64> = [1.0, 1.5, 2.0, 4.0, 50.0]
            .iter()
            .map(|&p| wasserstein(&a, &b, p, end, FLOOR).unwrap())
            .collect();
        let tol = 1e-9 * (1.0 + ws[0]);
        prop_assert!(bott <= ws[4] + tol, "bottleneck {} > W_50 {}", bott, ws[4]);
        for k in 1..ws.len() {
            prop_assert!(ws[k] <= ws[k - 1] + tol, "W_p not decreasing in p: {:?}", ws);
        }
        for (&p, &wp) in [1.0, 1.5, 2.0, 4.0, 50.0].iter().zip(&ws) {
            prop_assert!(wp <= n.max(1.0).powf(1.0 / p) * bott + tol, "W_{} = {} vs {}", p, wp, bott);
        }
    }
}

// ---------------------------------------------------------------- timing (not a test)

/// Two random diagrams of 500 finite points each; prints the time of each distance.
/// `cargo test --release -p graph-persistence --test distance -- --ignored --nocapture`
#[test]
#[ignore]
fn time_500_point_diagrams() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let mut random = |count: usize| {
        let v: Vec<(f64, Option<f64>)> = (0..count)
            .map(|_| {
                let birth: f64 = rng.gen_range(0.0..1.0);
                (birth, Some(birth - rng.gen_range(0.0..birth.max(1e-9))))
            })
            .collect();
        diagram(1, &v)
    };
    let (a, b) = (random(500), random(500));
    let t = std::time::Instant::now();
    let d = bottleneck(&a, &b, 0.0, FLOOR).unwrap();
    println!("bottleneck, 500 x 500 points: {d:.6} in {:?}", t.elapsed());
    for p in [1.0, 2.0] {
        let t = std::time::Instant::now();
        let d = wasserstein(&a, &b, p, 0.0, FLOOR).unwrap();
        println!("W_{p}, 500 x 500 points: {d:.6} in {:?}", t.elapsed());
    }
}
