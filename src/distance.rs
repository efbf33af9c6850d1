//! Exact distances between persistence diagrams: bottleneck and p-Wasserstein.
//!
//! Both use the ground metric L∞ between points, `‖(b, d) − (b', d')‖∞ = max(|b − b'|, |d − d'|)`,
//! and let any point go to the diagonal at cost `|d − b| / 2` (its L∞ distance to the diagonal).
//! The absolute values make everything independent of the filtration order: superlevel points
//! (birth > death) and sublevel points (birth < death) are handled alike.
//!
//! The standard construction makes the matching square: diagram A is augmented with the
//! diagonal projections of B's points and B with those of A's, a point may go to its own
//! projection, and projections match each other at cost 0. Then
//!
//! * bottleneck = `min over perfect matchings M of max_{(x, y) ∈ M} c(x, y)`: found by binary
//!   search over the sorted candidate values (every pairwise L∞ distance and every diagonal
//!   cost), testing each with a Hopcroft–Karp maximum matching; the result is one of the
//!   candidates, bit for bit.
//! * `W_p = (min over M of Σ c(x, y)^p)^(1/p)`: the optimal assignment of the augmented
//!   `(n + m) × (n + m)` cost matrix by the Hungarian algorithm (shortest augmenting paths with
//!   potentials, O(N³), f64 costs).
//!
//! Essential points (`death: None`) follow an [`EssentialPolicy`].

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

use crate::diagram::Diagram;

/// What to do with essential points (classes that never die) when comparing diagrams.
///
/// Consecutive frames of a simulation often differ in their Betti numbers, so the choice
/// matters: `Floor` keeps every distance finite, `Match` keeps essential classes apart from
/// ordinary ones and reports `f64::INFINITY` when their counts differ.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EssentialPolicy {
    /// Close each essential point at the filtration's end `end` (as total persistence τ does)
    /// and treat it as an ordinary point `(birth, end)`.
    #[default]
    Floor,
    /// Match essential points only among themselves, at cost `|birth − birth'|`; ordinary
    /// points are matched among themselves and with the diagonal. Diagrams with different
    /// numbers of essential points are at distance `f64::INFINITY`: a caller printing the
    /// distance (the CLI) must say plainly that the essential counts differ.
    Match,
}

impl fmt::Display for EssentialPolicy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            EssentialPolicy::Floor => "floor",
            EssentialPolicy::Match => "match",
        })
    }
}

impl FromStr for EssentialPolicy {
    type Err = String;

    /// Parses `floor` or `match` (the CLI's `--essential` values), ignoring ASCII case.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "floor" => Ok(EssentialPolicy::Floor),
            "match" => Ok(EssentialPolicy::Match),
            _ => Err(format!(
                "unknown essential policy `{s}`: expected `floor` or `match`"
            )),
        }
    }
}

/// Why two diagrams could not be compared.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DistanceError {
    /// The Wasserstein exponent must be a finite number ≥ 1.
    #[error(
        "invalid Wasserstein exponent p = {p}: p must be a finite number >= 1 \
         (for p = infinity use the bottleneck distance)"
    )]
    InvalidExponent {
        /// The exponent given.
        p: f64,
    },
    /// The diagrams belong to different homological dimensions.
    #[error(
        "cannot compare a dimension-{first} diagram with a dimension-{second} diagram: \
         pick the same dimension in both"
    )]
    DimensionMismatch {
        /// Dimension of the first diagram.
        first: usize,
        /// Dimension of the second diagram.
        second: usize,
    },
    /// A point has a NaN or infinite coordinate.
    #[error(
        "{diagram} diagram, point {index}: birth {birth}, death {death}: \
         coordinates must be finite numbers (an essential class has no death, not an infinite one)"
    )]
    NonFinitePoint {
        /// `"first"` or `"second"`.
        diagram: &'static str,
        /// Index of the point in `Diagram::pairs`.
        index: usize,
        /// Its birth.
        birth: f64,
        /// Its death (`NaN` shown as `NaN`); essential points are reported as `none`.
        death: String,
    },
    /// Under [`EssentialPolicy::Floor`] essential points are closed at `end`, which must then
    /// be finite.
    #[error(
        "the filtration end {end} is not finite, but the floor policy closes essential points \
         there: give a finite end or use the match policy"
    )]
    NonFiniteEnd {
        /// The end given.
        end: f64,
    },
}

/// A finite point `(birth, death)` after the essential policy has been applied.
type Point = (f64, f64);

/// The two diagrams reduced to what the matching needs.
struct Prepared {
    ordinary_a: Vec<Point>,
    ordinary_b: Vec<Point>,
    /// Births of essential points (Match policy only), sorted.
    essential_a: Vec<f64>,
    essential_b: Vec<f64>,
}

/// L∞ distance between two points.
fn linf(x: Point, y: Point) -> f64 {
    (x.0 - y.0).abs().max((x.1 - y.1).abs())
}

/// L∞ distance from a point to the diagonal.
fn diagonal(x: Point) -> f64 {
    (x.1 - x.0).abs() / 2.0
}

fn check_points(d: &Diagram, which: &'static str) -> Result<(), DistanceError> {
    for (index, p) in d.pairs.iter().enumerate() {
        if !p.birth.is_finite() || p.death().is_some_and(|x| !x.is_finite()) {
            return Err(DistanceError::NonFinitePoint {
                diagram: which,
                index,
                birth: p.birth,
                death: p
                    .death()
                    .map_or_else(|| "none".to_string(), |x| x.to_string()),
            });
        }
    }
    Ok(())
}

/// Validates the inputs and applies the essential policy. `None` means the essential counts
/// differ under `Match` (distance infinity).
fn prepare(
    a: &Diagram,
    b: &Diagram,
    end: f64,
    policy: EssentialPolicy,
) -> Result<Option<Prepared>, DistanceError> {
    if a.dimension != b.dimension {
        return Err(DistanceError::DimensionMismatch {
            first: a.dimension,
            second: b.dimension,
        });
    }
    check_points(a, "first")?;
    check_points(b, "second")?;
    match policy {
        EssentialPolicy::Floor => {
            let any_essential = a.pairs.iter().chain(&b.pairs).any(|p| p.is_essential());
            if any_essential && !end.is_finite() {
                return Err(DistanceError::NonFiniteEnd { end });
            }
            let close = |d: &Diagram| -> Vec<Point> {
                d.pairs.iter().map(|p| (p.birth, p.death_or(end))).collect()
            };
            Ok(Some(Prepared {
                ordinary_a: close(a),
                ordinary_b: close(b),
                essential_a: Vec::new(),
                essential_b: Vec::new(),
            }))
        }
        EssentialPolicy::Match => {
            if a.essential_count() != b.essential_count() {
                return Ok(None);
            }
            let split = |d: &Diagram| -> (Vec<Point>, Vec<f64>) {
                let mut ordinary = Vec::new();
                let mut essential = Vec::new();
                for p in &d.pairs {
                    match p.death() {
                        Some(death) => ordinary.push((p.birth, death)),
                        None => essential.push(p.birth),
                    }
                }
                essential.sort_by(f64::total_cmp);
                (ordinary, essential)
            };
            let (ordinary_a, essential_a) = split(a);
            let (ordinary_b, essential_b) = split(b);
            Ok(Some(Prepared {
                ordinary_a,
                ordinary_b,
                essential_a,
                essential_b,
            }))
        }
    }
}

/// The bottleneck distance between two diagrams of the same dimension, exactly.
///
/// `end` closes essential points under [`EssentialPolicy::Floor`] (ignored under `Match`).
/// Returns `f64::INFINITY` under `Match` when the essential counts differ. The value returned
/// is always one of the candidate costs (an L∞ distance between two points, a diagonal cost,
/// a birth difference of essential points, or 0).
///
/// ```
/// use graph_persistence::{bottleneck, Diagram, EssentialPolicy, PersistencePair};
/// let a = Diagram { dimension: 0, pairs: vec![PersistencePair::new(0.0, Some(2.0))] };
/// let empty = Diagram { dimension: 0, pairs: vec![] };
/// // a lone point goes to the diagonal: half its persistence
/// assert_eq!(bottleneck(&a, &empty, 0.0, EssentialPolicy::Floor).unwrap(), 1.0);
/// ```
pub fn bottleneck(
    a: &Diagram,
    b: &Diagram,
    end: f64,
    policy: EssentialPolicy,
) -> Result<f64, DistanceError> {
    let Some(prep) = prepare(a, b, end, policy)? else {
        return Ok(f64::INFINITY);
    };
    let ordinary = bottleneck_points(&prep.ordinary_a, &prep.ordinary_b);
    // Sorted matching is optimal on the line for the bottleneck cost.
    let essential = prep
        .essential_a
        .iter()
        .zip(&prep.essential_b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    Ok(ordinary.max(essential))
}

/// The p-Wasserstein distance `(Σ c^p)^(1/p)` between two diagrams of the same dimension,
/// with the L∞ ground metric, by an exact optimal assignment (Hungarian algorithm).
///
/// `p` must be finite and ≥ 1. `end` closes essential points under [`EssentialPolicy::Floor`]
/// (ignored under `Match`). Returns `f64::INFINITY` under `Match` when the essential counts
/// differ. The costs are scaled by the largest one before raising them to the power `p`, so a
/// large `p` does not overflow; the result is exact up to floating-point rounding.
///
/// ```
/// use graph_persistence::{wasserstein, Diagram, EssentialPolicy, PersistencePair};
/// let pt = |b, d| PersistencePair::new(b, Some(d));
/// let a = Diagram { dimension: 1, pairs: vec![pt(0.0, 2.0)] };
/// let b = Diagram { dimension: 1, pairs: vec![pt(5.0, 8.0)] };
/// // both points go to the diagonal: costs 1 and 1.5
/// let w1 = wasserstein(&a, &b, 1.0, 0.0, EssentialPolicy::Floor).unwrap();
/// assert!((w1 - 2.5).abs() < 1e-12);
/// ```
pub fn wasserstein(
    a: &Diagram,
    b: &Diagram,
    p: f64,
    end: f64,
    policy: EssentialPolicy,
) -> Result<f64, DistanceError> {
    if !p.is_finite() || p < 1.0 {
        return Err(DistanceError::InvalidExponent { p });
    }
    let Some(prep) = prepare(a, b, end, policy)? else {
        return Ok(f64::INFINITY);
    };
    let mut costs = wasserstein_costs(&prep.ordinary_a, &prep.ordinary_b, p);
    // Sorted matching is optimal on the line for any convex cost |x − y|^p, p ≥ 1.
    costs.extend(
        prep.essential_a
            .iter()
            .zip(&prep.essential_b)
            .map(|(x, y)| (x - y).abs()),
    );
    Ok(p_norm(&costs, p))
}

/// `(Σ c^p)^(1/p)` with the costs scaled by their maximum first (no overflow for large p).
fn p_norm(costs: &[f64], p: f64) -> f64 {
    let max = costs.iter().copied().fold(0.0, f64::max);
    if max == 0.0 {
        return 0.0;
    }
    let sum: f64 = costs.iter().map(|&c| (c / max).powf(p)).sum();
    max * sum.powf(1.0 / p)
}

/// Exact bottleneck distance between two sets of finite points.
fn bottleneck_points(a: &[Point], b: &[Point]) -> f64 {
    let (n, m) = (a.len(), b.len());
    if n + m == 0 {
        return 0.0;
    }
    // Sending every point to the diagonal is always a perfect matching: an upper bound.
    let upper = a.iter().chain(b).map(|&x| diagonal(x)).fold(0.0, f64::max);
    let mut candidates: Vec<f64> = Vec::with_capacity(n * m + n + m + 1);
    candidates.push(0.0);
    candidates.extend(a.iter().chain(b).map(|&x| diagonal(x)));
    for &x in a {
        for &y in b {
            let c = linf(x, y);
            if c < upper {
                candidates.push(c);
            }
        }
    }
    candidates.sort_by(f64::total_cmp);
    candidates.dedup();
    // Invariant: candidates[hi] is feasible (the upper bound is feasible and is a candidate);
    // every index below lo is infeasible.
    let mut lo = 0;
    let mut hi = candidates
        .iter()
        .rposition(|&c| c == upper)
        .unwrap_or(candidates.len() - 1);
    let mut graph = BipartiteGraph::default();
    let mut matcher = HopcroftKarp::default();
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        graph.threshold(a, b, candidates[mid]);
        if matcher.is_perfect(&graph) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    candidates[hi]
}

/// The threshold graph of the augmented matching problem, in compressed adjacency form.
///
/// Left vertices: `a_0 … a_{n−1}` then the projections `π(b_0) … π(b_{m−1})`; right vertices:
/// `b_0 … b_{m−1}` then `π(a_0) … π(a_{n−1})`. Edges of cost ≤ t: `a_i – b_j` (L∞),
/// `a_i – π(a_i)` and `π(b_j) – b_j` (diagonal cost), `π(b_j) – π(a_i)` (cost 0).
#[derive(Default)]
struct BipartiteGraph {
    /// `start[u]..start[u + 1]` indexes `adjacency` for left vertex `u`.
    start: Vec<usize>,
    adjacency: Vec<usize>,
}

impl BipartiteGraph {
    fn threshold(&mut self, a: &[Point], b: &[Point], t: f64) {
        let (n, m) = (a.len(), b.len());
        self.start.clear();
        self.adjacency.clear();
        self.start.push(0);
        for (i, &x) in a.iter().enumerate() {
            for (j, &y) in b.iter().enumerate() {
                if linf(x, y) <= t {
                    self.adjacency.push(j);
                }
            }
            if diagonal(x) <= t {
                self.adjacency.push(m + i);
            }
            self.start.push(self.adjacency.len());
        }
        for (j, &y) in b.iter().enumerate() {
            if diagonal(y) <= t {
                self.adjacency.push(j);
            }
            self.adjacency.extend(m..m + n);
            self.start.push(self.adjacency.len());
        }
    }

    fn left_count(&self) -> usize {
        self.start.len() - 1
    }

    fn neighbours(&self, u: usize) -> &[usize] {
        &self.adjacency[self.start[u]..self.start[u + 1]]
    }
}

const NONE: usize = usize::MAX;

/// Hopcroft–Karp maximum bipartite matching, with its scratch memory kept between calls.
#[derive(Default)]
struct HopcroftKarp {
    match_left: Vec<usize>,
    match_right: Vec<usize>,
    layer: Vec<usize>,
    queue: Vec<usize>,
    cursor: Vec<usize>,
    stack: Vec<usize>,
    via: Vec<usize>,
}

impl HopcroftKarp {
    /// True when the graph (square: as many right vertices as left) has a perfect matching.
    fn is_perfect(&mut self, g: &BipartiteGraph) -> bool {
        let nl = g.left_count();
        self.maximum_matching(g, nl) == nl
    }

    /// Size of a maximum matching of `g`, whose right vertices are `0..right_count`.
    fn maximum_matching(&mut self, g: &BipartiteGraph, right_count: usize) -> usize {
        let nl = g.left_count();
        self.match_left.clear();
        self.match_left.resize(nl, NONE);
        self.match_right.clear();
        self.match_right.resize(right_count, NONE);
        self.layer.resize(nl, NONE);
        self.cursor.resize(nl, 0);
        self.via.resize(nl, NONE);
        let mut size = 0;
        // Greedy start: it removes most of the work on easy thresholds.
        for u in 0..nl {
            if let Some(&v) = g
                .neighbours(u)
                .iter()
                .find(|&&v| self.match_right[v] == NONE)
            {
                self.match_left[u] = v;
                self.match_right[v] = u;
                size += 1;
            }
        }
        while size < nl && self.bfs(g) {
            for u in 0..nl {
                self.cursor[u] = g.start[u];
            }
            for u in 0..nl {
                if self.match_left[u] == NONE && self.augment(g, u) {
                    size += 1;
                }
            }
        }
        size
    }

    /// Layers the free left vertices and their alternating paths; true if some free right
    /// vertex is reachable.
    fn bfs(&mut self, g: &BipartiteGraph) -> bool {
        self.queue.clear();
        for u in 0..g.left_count() {
            if self.match_left[u] == NONE {
                self.layer[u] = 0;
                self.queue.push(u);
            } else {
                self.layer[u] = NONE;
            }
        }
        let mut found = false;
        let mut head = 0;
        while head < self.queue.len() {
            let u = self.queue[head];
            head += 1;
            for &v in g.neighbours(u) {
                let w = self.match_right[v];
                if w == NONE {
                    found = true;
                } else if self.layer[w] == NONE {
                    self.layer[w] = self.layer[u] + 1;
                    self.queue.push(w);
                }
            }
        }
        found
    }

    /// Iterative depth-first search for an augmenting path from the free left vertex `root`
    /// along the BFS layers; flips it if found.
    fn augment(&mut self, g: &BipartiteGraph, root: usize) -> bool {
        self.stack.clear();
        self.stack.push(root);
        while let Some(&u) = self.stack.last() {
            if self.cursor[u] < g.start[u + 1] {
                let v = g.adjacency[self.cursor[u]];
                self.cursor[u] += 1;
                let w = self.match_right[v];
                if w == NONE {
                    // Flip the path: each stacked vertex takes the right vertex it went through.
                    self.via[u] = v;
                    for &s in self.stack.iter().rev() {
                        let t = self.via[s];
                        self.match_left[s] = t;
                        self.match_right[t] = s;
                    }
                    return true;
                }
                if self.layer[w] != NONE && self.layer[w] == self.layer[u] + 1 {
                    self.via[u] = v;
                    self.stack.push(w);
                }
            } else {
                // Dead end: never try this vertex again in this phase.
                self.layer[u] = NONE;
                self.stack.pop();
            }
        }
        false
    }
}

/// The costs (not raised to p) of an optimal p-Wasserstein matching between two point sets,
/// diagonal-to-diagonal pairs left out.
fn wasserstein_costs(a: &[Point], b: &[Point], p: f64) -> Vec<f64> {
    let (n, m) = (a.len(), b.len());
    let size = n + m;
    if size == 0 {
        return Vec::new();
    }
    let diag_a: Vec<f64> = a.iter().map(|&x| diagonal(x)).collect();
    let diag_b: Vec<f64> = b.iter().map(|&y| diagonal(y)).collect();
    // Raw cost of row r (a_i, then π(b_j)) and column c (b_j, then π(a_i)). A point may go to
    // any projection of the other side at its own diagonal cost: the projections are
    // interchangeable (they match each other at cost 0), so this has the same optimum as
    // allowing only its own projection, and it keeps every entry finite.
    let raw = |r: usize, c: usize| -> f64 {
        match (r < n, c < m) {
            (true, true) => linf(a[r], b[c]),
            (true, false) => diag_a[r],
            (false, true) => diag_b[c],
            (false, false) => 0.0,
        }
    };
    let max = a
        .iter()
        .flat_map(|&x| b.iter().map(move |&y| linf(x, y)))
        .chain(diag_a.iter().chain(&diag_b).copied())
        .fold(0.0f64, f64::max);
    if max == 0.0 {
        return vec![0.0; size];
    }
    let mut matrix = vec![0.0; size * size];
    for r in 0..size {
        for c in 0..size {
            let x = raw(r, c) / max;
            matrix[r * size + c] = if p == 1.0 { x } else { x.powf(p) };
        }
    }
    let assignment = hungarian(&matrix, size);
    assignment
        .iter()
        .enumerate()
        .map(|(r, &c)| raw(r, c))
        .collect()
}

/// Minimum-cost perfect assignment of a square `size × size` cost matrix (row-major, finite
/// entries): returns the column of each row. Shortest augmenting paths with dual potentials
/// (the Hungarian method in its O(N³) form).
fn hungarian(cost: &[f64], size: usize) -> Vec<usize> {
    // 1-based internally: index 0 is a virtual column/row that starts each augmenting search.
    let n = size;
    let mut row_potential = vec![0.0f64; n + 1];
    let mut col_potential = vec![0.0f64; n + 1];
    let mut row_of_col = vec![0usize; n + 1];
    let mut previous = vec![0usize; n + 1];
    let mut slack = vec![0.0f64; n + 1];
    let mut used = vec![false; n + 1];
    for row in 1..=n {
        row_of_col[0] = row;
        let mut col0 = 0usize;
        slack.fill(f64::INFINITY);
        used.fill(false);
        loop {
            used[col0] = true;
            let r0 = row_of_col[col0];
            let costs = &cost[(r0 - 1) * n..r0 * n];
            let mut delta = f64::INFINITY;
            let mut col1 = 0usize;
            for col in 1..=n {
                if used[col] {
                    continue;
                }
                let reduced = costs[col - 1] - row_potential[r0] - col_potential[col];
                if reduced < slack[col] {
                    slack[col] = reduced;
                    previous[col] = col0;
                }
                if slack[col] < delta {
                    delta = slack[col];
                    col1 = col;
                }
            }
            if col1 == 0 {
                // Unreachable with finite costs: some unused column always has finite slack.
                // Fall back to any unused column so the loop still terminates.
                col1 = (1..=n).find(|&c| !used[c]).unwrap_or(1);
                delta = 0.0;
                previous[col1] = col0;
            }
            for col in 0..=n {
                if used[col] {
                    row_potential[row_of_col[col]] += delta;
                    col_potential[col] -= delta;
                } else {
                    slack[col] -= delta;
                }
            }
            col0 = col1;
            if row_of_col[col0] == 0 {
                break;
            }
        }
        // Flip the augmenting path back to the virtual column.
        loop {
            let col1 = previous[col0];
            row_of_col[col0] = row_of_col[col1];
            col0 = col1;
            if col0 == 0 {
                break;
            }
        }
    }
    let mut col_of_row = vec![0usize; n];
    for col in 1..=n {
        col_of_row[row_of_col[col] - 1] = col - 1;
    }
    col_of_row
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagram::PersistencePair;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn diagram(points: &[(f64, Option<f64>)]) -> Diagram {
        Diagram {
            dimension: 0,
            pairs: points
                .iter()
                .map(|&(b, d)| PersistencePair::new(b, d))
                .collect(),
        }
    }

    /// All permutations of 0..n (Heap's algorithm), passed to `f`.
    fn for_each_permutation(n: usize, mut f: impl FnMut(&[usize])) {
        let mut perm: Vec<usize> = (0..n).collect();
        let mut c = vec![0usize; n];
        f(&perm);
        let mut i = 0;
        while i < n {
            if c[i] < i {
                if i % 2 == 0 {
                    perm.swap(0, i);
                } else {
                    perm.swap(c[i], i);
                }
                f(&perm);
                c[i] += 1;
                i = 0;
            } else {
                c[i] = 0;
                i += 1;
            }
        }
    }

    #[test]
    fn permutations_are_all_visited() {
        let mut count = 0;
        let mut seen = std::collections::HashSet::new();
        for_each_permutation(5, |p| {
            count += 1;
            seen.insert(p.to_vec());
        });
        assert_eq!(count, 120);
        assert_eq!(seen.len(), 120);
    }

    #[test]
    fn hungarian_matches_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for trial in 0..200 {
            let n = 1 + trial % 7;
            let cost: Vec<f64> = (0..n * n)
                .map(|_| {
                    if rng.gen_bool(0.3) {
                        rng.gen_range(0..4) as f64
                    } else {
                        rng.gen_range(0.0..10.0)
                    }
                })
                .collect();
            let assignment = hungarian(&cost, n);
            let mut cols = assignment.clone();
            cols.sort_unstable();
            assert_eq!(cols, (0..n).collect::<Vec<_>>(), "not a permutation");
            let got: f64 = assignment
                .iter()
                .enumerate()
                .map(|(r, &c)| cost[r * n + c])
                .sum();
            let mut best = f64::INFINITY;
            for_each_permutation(n, |perm| {
                let s: f64 = perm.iter().enumerate().map(|(r, &c)| cost[r * n + c]).sum();
                best = best.min(s);
            });
            assert!((got - best).abs() < 1e-9, "trial {trial}: {got} vs {best}");
        }
    }

    /// Maximum matching by Kuhn's simple augmenting-path search (recursive, one path per
    /// left vertex): an independent oracle for Hopcroft–Karp.
    fn simple_max_matching(g: &BipartiteGraph, right: usize) -> usize {
        fn try_kuhn(
            g: &BipartiteGraph,
            u: usize,
            seen: &mut [bool],
            match_right: &mut [usize],
        ) -> bool {
            for &v in g.neighbours(u) {
                if !seen[v] {
                    seen[v] = true;
                    if match_right[v] == NONE || try_kuhn(g, match_right[v], seen, match_right) {
                        match_right[v] = u;
                        return true;
                    }
                }
            }
            false
        }
        let mut match_right = vec![NONE; right];
        (0..g.left_count())
            .filter(|&u| try_kuhn(g, u, &mut vec![false; right], &mut match_right))
            .count()
    }

    #[test]
    fn hopcroft_karp_matches_kuhn() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut hk = HopcroftKarp::default();
        for _ in 0..500 {
            let nl = rng.gen_range(0..12);
            let nr = rng.gen_range(1..12);
            let density = rng.gen_range(0.05..0.6);
            let mut g = BipartiteGraph::default();
            g.start.push(0);
            for _ in 0..nl {
                for v in 0..nr {
                    if rng.gen_bool(density) {
                        g.adjacency.push(v);
                    }
                }
                g.start.push(g.adjacency.len());
            }
            let got = hk.maximum_matching(&g, nr);
            assert_eq!(got, simple_max_matching(&g, nr));
            // The matching it holds is consistent.
            for (u, &v) in hk.match_left.iter().enumerate() {
                if v != NONE {
                    assert_eq!(hk.match_right[v], u);
                    assert!(g.neighbours(u).contains(&v));
                }
            }
        }
    }

    #[test]
    fn threshold_graph_has_the_standard_edges() {
        let a = [(0.0, 4.0)];
        let b = [(1.0, 4.0), (3.0, 3.5)];
        let mut g = BipartiteGraph::default();
        g.threshold(&a, &b, 1.0);
        // a0: b0 (L∞ 1), not b1 (3), not π(a0) (2)
        assert_eq!(g.neighbours(0), &[0]);
        // π(b0): not b0 (1.5), all π(a)
        assert_eq!(g.neighbours(1), &[2]);
        // π(b1): b1 (0.25), all π(a)
        assert_eq!(g.neighbours(2), &[1, 2]);
    }

    #[test]
    fn p_norm_is_scaled_and_exact_on_simple_cases() {
        assert_eq!(p_norm(&[], 2.0), 0.0);
        assert_eq!(p_norm(&[0.0, 0.0], 3.0), 0.0);
        assert!((p_norm(&[3.0, 4.0], 2.0) - 5.0).abs() < 1e-12);
        // no overflow: 10^400 would be infinite
        let big = p_norm(&[10.0, 10.0], 400.0);
        assert!((big - 10.0 * 2f64.powf(1.0 / 400.0)).abs() < 1e-9);
    }

    #[test]
    fn policy_parses_and_prints() {
        assert_eq!(
            "floor".parse::<EssentialPolicy>(),
            Ok(EssentialPolicy::Floor)
        );
        assert_eq!(
            "MATCH".parse::<EssentialPolicy>(),
            Ok(EssentialPolicy::Match)
        );
        assert!("nearest".parse::<EssentialPolicy>().is_err());
        assert_eq!(EssentialPolicy::Match.to_string(), "match");
        assert_eq!(EssentialPolicy::default(), EssentialPolicy::Floor);
    }

    #[test]
    fn bottleneck_returns_a_candidate_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..50 {
            let mk = |rng: &mut ChaCha8Rng| -> Vec<(f64, Option<f64>)> {
                (0..rng.gen_range(0..6))
                    .map(|_| {
                        let b: f64 = rng.gen_range(0.0..1.0);
                        (b, Some(b + rng.gen_range(0.0..1.0)))
                    })
                    .collect()
            };
            let (pa, pb) = (mk(&mut rng), mk(&mut rng));
            let (a, b) = (diagram(&pa), diagram(&pb));
            let d = bottleneck(&a, &b, 0.0, EssentialPolicy::Floor).unwrap();
            let pts = |p: &[(f64, Option<f64>)]| -> Vec<Point> {
                p.iter().map(|&(b, d)| (b, d.unwrap())).collect()
            };
            let (xa, xb) = (pts(&pa), pts(&pb));
            let is_candidate = d == 0.0
                || xa.iter().chain(&xb).any(|&x| diagonal(x) == d)
                || xa.iter().any(|&x| xb.iter().any(|&y| linf(x, y) == d));
            assert!(is_candidate, "{d} is not a candidate value");
        }
    }
}
