//! Brute-force oracles: recompute everything from scratch at one threshold.
#![allow(dead_code)]
// Index loops read like the linear algebra they implement.
#![allow(clippy::needless_range_loop, clippy::too_many_arguments)]

use graph_persistence::{Edge, Order};

/// The edges (input indices) in the complex at threshold `t`.
pub fn edges_at(edges: &[Edge], order: Order, t: f64, keep: &dyn Fn(&Edge) -> bool) -> Vec<usize> {
    (0..edges.len())
        .filter(|&k| keep(&edges[k]))
        .filter(|&k| match order {
            Order::Superlevel => edges[k].weight >= t,
            Order::Sublevel => edges[k].weight <= t,
        })
        .collect()
}

fn find(parent: &mut [usize], x: usize) -> usize {
    let mut r = x;
    while parent[r] != r {
        r = parent[r];
    }
    r
}

/// (vertices present, components) of the subgraph made of `present` edges; a vertex is present
/// when some present edge touches it.
pub fn vertices_and_components(n: usize, edges: &[Edge], present: &[usize]) -> (usize, usize) {
    let mut seen = vec![false; n];
    let mut parent: Vec<usize> = (0..n).collect();
    for &k in present {
        let e = &edges[k];
        seen[e.u] = true;
        seen[e.v] = true;
        let (a, b) = (find(&mut parent, e.u), find(&mut parent, e.v));
        parent[a] = b;
    }
    let v = seen.iter().filter(|&&s| s).count();
    let c = (0..n)
        .filter(|&x| seen[x] && find(&mut parent, x) == x)
        .count();
    (v, c)
}

/// Rank over Z/2 of a set of columns given as sorted row lists.
pub fn rank_mod2(mut columns: Vec<Vec<usize>>) -> usize {
    let mut rank = 0;
    let mut pivots: std::collections::HashMap<usize, Vec<usize>> = Default::default();
    for col in columns.iter_mut() {
        while let Some(&low) = col.iter().max() {
            match pivots.get(&low) {
                Some(p) => {
                    let mut set: std::collections::BTreeSet<usize> = col.iter().copied().collect();
                    for x in p {
                        if !set.remove(x) {
                            set.insert(*x);
                        }
                    }
                    *col = set.into_iter().collect();
                }
                None => {
                    pivots.insert(low, col.clone());
                    rank += 1;
                    break;
                }
            }
        }
    }
    rank
}

/// Every 3-cycle among `present` edges (triples of input indices, each once), with zero total
/// shift when `periodic`.
pub fn triangles_among(edges: &[Edge], present: &[usize], periodic: bool) -> Vec<[usize; 3]> {
    let mut out = Vec::new();
    for (a, &i) in present.iter().enumerate() {
        for (b, &j) in present.iter().enumerate().skip(a + 1) {
            for &k in present.iter().skip(b + 1) {
                if let Some(total) = cycle_shift(&[edges[i], edges[j], edges[k]]) {
                    if !periodic || total == [0; 3] {
                        out.push([i, j, k]);
                    }
                }
            }
        }
    }
    out
}

/// If the edges form a closed cycle through distinct vertices (in some order), the sum of the
/// shifts along it (for one of its two orientations); else None.
pub fn cycle_shift(cycle: &[Edge]) -> Option<[i32; 3]> {
    let m = cycle.len();
    let mut used = vec![false; m];
    used[0] = true;
    let start = cycle[0].u;
    let mut at = cycle[0].v;
    let mut total = cycle[0].shift;
    let mut visited = vec![start, at];
    for _ in 1..m {
        let next = (0..m).find(|&k| !used[k] && (cycle[k].u == at || cycle[k].v == at))?;
        used[next] = true;
        let e = cycle[next];
        let (to, s) = if e.u == at {
            (e.v, e.shift)
        } else {
            (e.u, [-e.shift[0], -e.shift[1], -e.shift[2]])
        };
        for d in 0..3 {
            total[d] += s[d];
        }
        at = to;
        visited.push(at);
    }
    if at != start {
        return None;
    }
    visited.pop();
    let mut sorted = visited.clone();
    sorted.sort_unstable();
    sorted.dedup();
    (sorted.len() == visited.len()).then_some(total)
}

/// (β0, β1, β2) of the complex at `t`: present edges, with triangles filled if asked.
pub fn betti_at(
    n: usize,
    edges: &[Edge],
    order: Order,
    t: f64,
    keep: &dyn Fn(&Edge) -> bool,
    triangles: bool,
    periodic: bool,
) -> [usize; 3] {
    let present = edges_at(edges, order, t, keep);
    let (v, c) = vertices_and_components(n, edges, &present);
    let e = present.len();
    let b0 = c;
    let rank1 = v - c; // rank of ∂1 on the present vertices
    if !triangles {
        return [b0, e - rank1, 0];
    }
    let tris = triangles_among(edges, &present, periodic);
    let columns: Vec<Vec<usize>> = tris
        .iter()
        .map(|t| {
            let mut c = t.to_vec();
            c.sort_unstable();
            c
        })
        .collect();
    let rank2 = rank_mod2(columns);
    [b0, e - rank1 - rank2, tris.len() - rank2]
}

/// Edge sets of a basis of the cycle space of the `present` edges (fundamental cycles of a
/// spanning forest).
pub fn cycle_basis(n: usize, edges: &[Edge], present: &[usize]) -> Vec<Vec<usize>> {
    let mut parent: Vec<usize> = (0..n).collect();
    let mut tree: Vec<usize> = Vec::new();
    let mut chords = Vec::new();
    for &k in present {
        let (a, b) = (find(&mut parent, edges[k].u), find(&mut parent, edges[k].v));
        if a == b {
            chords.push(k);
        } else {
            parent[a] = b;
            tree.push(k);
        }
    }
    // Path between two vertices in the forest, by BFS over tree edges.
    let path = |from: usize, to: usize| -> Vec<usize> {
        let mut prev: Vec<Option<(usize, usize)>> = vec![None; n];
        let mut queue = std::collections::VecDeque::from([from]);
        let mut seen = vec![false; n];
        seen[from] = true;
        while let Some(x) = queue.pop_front() {
            for &k in &tree {
                let e = &edges[k];
                let y = if e.u == x {
                    e.v
                } else if e.v == x {
                    e.u
                } else {
                    continue;
                };
                if !seen[y] {
                    seen[y] = true;
                    prev[y] = Some((x, k));
                    queue.push_back(y);
                }
            }
        }
        let mut out = Vec::new();
        let mut at = to;
        while at != from {
            let (p, k) = prev[at].expect("connected in the forest");
            out.push(k);
            at = p;
        }
        out
    };
    chords
        .iter()
        .map(|&k| {
            let mut c = path(edges[k].u, edges[k].v);
            c.push(k);
            c.sort_unstable();
            c
        })
        .collect()
}

/// Rank of the map `H_dim(K_s) → H_dim(K_t)` for `K_s ⊆ K_t`, dimensions 0 and 1 (with filled
/// triangles when `triangles`), from scratch.
pub fn rank_between(
    n: usize,
    edges: &[Edge],
    order: Order,
    s: f64,
    t: f64,
    keep: &dyn Fn(&Edge) -> bool,
    triangles: bool,
    periodic: bool,
) -> [usize; 2] {
    let small = edges_at(edges, order, s, keep);
    let big = edges_at(edges, order, t, keep);
    // Dimension 0: components of K_t that meet a vertex of K_s.
    let mut parent: Vec<usize> = (0..n).collect();
    for &k in &big {
        let (a, b) = (find(&mut parent, edges[k].u), find(&mut parent, edges[k].v));
        parent[a] = b;
    }
    let mut roots: Vec<usize> = small
        .iter()
        .flat_map(|&k| [edges[k].u, edges[k].v])
        .map(|x| find(&mut parent, x))
        .collect();
    roots.sort_unstable();
    roots.dedup();
    // Dimension 1: the image is (Z(K_s) + B(K_t)) / B(K_t).
    let z = cycle_basis(n, edges, &small);
    let b: Vec<Vec<usize>> = if triangles {
        triangles_among(edges, &big, periodic)
            .into_iter()
            .map(|t| {
                let mut c = t.to_vec();
                c.sort_unstable();
                c
            })
            .collect()
    } else {
        Vec::new()
    };
    let rank_b = rank_mod2(b.clone());
    let mut both = z.clone();
    both.extend(b);
    let rank1 = rank_mod2(both) - rank_b;
    [roots.len(), rank1]
}

/// (largest winding rank of a component, bit mask of wrapped axes) of the quotient graph made
/// of the `present` edges, by a BFS that places every vertex in the cover.
pub fn spanning_at(n: usize, edges: &[Edge], present: &[usize], dim: usize) -> (usize, u8) {
    let mut place: Vec<Option<[i64; 3]>> = vec![None; n];
    let mut best = 0;
    let mut axes = 0u8;
    for start in 0..n {
        if place[start].is_some() {
            continue;
        }
        place[start] = Some([0; 3]);
        let mut queue = std::collections::VecDeque::from([start]);
        let mut windings: Vec<Vec<f64>> = Vec::new();
        while let Some(x) = queue.pop_front() {
            let px = place[x].unwrap();
            for &k in present {
                let e = &edges[k];
                let (y, s) = if e.u == x {
                    (
                        e.v,
                        [e.shift[0] as i64, e.shift[1] as i64, e.shift[2] as i64],
                    )
                } else if e.v == x {
                    (
                        e.u,
                        [-e.shift[0] as i64, -e.shift[1] as i64, -e.shift[2] as i64],
                    )
                } else {
                    continue;
                };
                let want = [px[0] + s[0], px[1] + s[1], px[2] + s[2]];
                match place[y] {
                    None => {
                        place[y] = Some(want);
                        queue.push_back(y);
                    }
                    Some(py) => {
                        let w: Vec<f64> = (0..dim).map(|d| (want[d] - py[d]) as f64).collect();
                        for (d, &c) in w.iter().enumerate() {
                            if c != 0.0 {
                                axes |= 1 << d;
                            }
                        }
                        windings.push(w);
                    }
                }
            }
        }
        best = best.max(real_rank(windings, dim));
    }
    (best, axes)
}

/// Rank of real vectors by Gaussian elimination with partial pivoting.
fn real_rank(mut rows: Vec<Vec<f64>>, dim: usize) -> usize {
    let mut rank = 0;
    for col in 0..dim {
        let Some(p) =
            (rank..rows.len()).max_by(|&a, &b| rows[a][col].abs().total_cmp(&rows[b][col].abs()))
        else {
            break;
        };
        if rows[p][col].abs() < 1e-9 {
            continue;
        }
        rows.swap(rank, p);
        for r in 0..rows.len() {
            if r != rank {
                let f = rows[r][col] / rows[rank][col];
                for c in 0..dim {
                    rows[r][c] -= f * rows[rank][c];
                }
            }
        }
        rank += 1;
    }
    rank
}

/// The shift sum of a representative cycle given as a closed walk (edges with directions),
/// after checking that consecutive edges meet and the walk returns to its start.
pub fn walk_shift(edges: &[Edge], cycle: &[usize], directions: &[i8]) -> Result<[i32; 3], String> {
    if cycle.is_empty() || cycle.len() != directions.len() {
        return Err(format!(
            "{} edges, {} directions",
            cycle.len(),
            directions.len()
        ));
    }
    let ends = |k: usize, d: i8| {
        let e = &edges[k];
        if d > 0 {
            (e.u, e.v, e.shift)
        } else {
            (e.v, e.u, e.shift.map(|c| -c))
        }
    };
    let start = ends(cycle[0], directions[0]).0;
    let mut at = start;
    let mut total = [0; 3];
    for (&k, &d) in cycle.iter().zip(directions) {
        let (from, to, s) = ends(k, d);
        if from != at {
            return Err(format!("edge {k} leaves {from}, the walk is at {at}"));
        }
        for c in 0..3 {
            total[c] += s[c];
        }
        at = to;
    }
    if at != start {
        return Err(format!("the walk ends at {at}, not at its start {start}"));
    }
    Ok(total)
}

/// The order in which the library enters edges: by key (weight descending for superlevel),
/// ties by input index.
pub fn filtration_order(edges: &[Edge], order: Order) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..edges.len()).collect();
    idx.sort_by(|&a, &b| {
        let (wa, wb) = (edges[a].weight, edges[b].weight);
        let by_key = match order {
            Order::Superlevel => wb.total_cmp(&wa),
            Order::Sublevel => wa.total_cmp(&wb),
        };
        by_key.then(a.cmp(&b))
    });
    idx
}

/// Windings of the cycles of the component of `x` in the subgraph of `present` edges: one per
/// edge, against positions found by a breadth-first search of the cover (tree edges give 0;
/// the others, the windings of their fundamental cycles, span the component's lattice).
pub fn component_windings(n: usize, edges: &[Edge], present: &[usize], x: usize) -> Vec<[i64; 3]> {
    let mut at: Vec<Option<[i64; 3]>> = vec![None; n];
    at[x] = Some([0; 3]);
    let mut queue = std::collections::VecDeque::from([x]);
    let mut touched = vec![false; edges.len()];
    while let Some(y) = queue.pop_front() {
        let p = at[y].unwrap();
        for &k in present {
            let e = &edges[k];
            let s = e.shift.map(|c| c as i64);
            let (z, pz) = if e.u == y {
                (e.v, [0, 1, 2].map(|c| p[c] + s[c]))
            } else if e.v == y {
                (e.u, [0, 1, 2].map(|c| p[c] - s[c]))
            } else {
                continue;
            };
            touched[k] = true;
            if at[z].is_none() {
                at[z] = Some(pz);
                queue.push_back(z);
            }
        }
    }
    present
        .iter()
        .filter(|&&k| touched[k])
        .map(|&k| {
            let e = &edges[k];
            let (pu, pv) = (at[e.u].unwrap(), at[e.v].unwrap());
            [0, 1, 2].map(|c| pu[c] + e.shift[c] as i64 - pv[c])
        })
        .filter(|w| *w != [0; 3])
        .collect()
}

fn gcd(a: i128, b: i128) -> i128 {
    if b == 0 {
        a.abs()
    } else {
        gcd(b, a % b)
    }
}

fn det(m: &[[i128; 3]], r: usize) -> i128 {
    match r {
        1 => m[0][0],
        2 => m[0][0] * m[1][1] - m[0][1] * m[1][0],
        _ => {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        }
    }
}

fn subsets(m: usize, r: usize) -> Vec<Vec<usize>> {
    if r == 0 {
        return vec![vec![]];
    }
    (r - 1..m)
        .flat_map(|last| {
            subsets(last, r - 1).into_iter().map(move |mut s| {
                s.push(last);
                s
            })
        })
        .collect()
}

/// A lattice's invariants from a generating set, without any normal form: its rank `r` (the
/// largest size of a non-zero minor) and the gcd of its `r × r` minors (which no unimodular
/// change of generators alters). For lattices `A ⊆ B` of one rank, `[B : A]` is the ratio of
/// the gcds, so `A = B` exactly when rank and gcd agree.
pub fn lattice_invariants(generators: &[[i64; 3]]) -> (usize, i128) {
    for r in (1..=3).rev() {
        let mut g = 0i128;
        for rows in subsets(generators.len(), r) {
            for cols in subsets(3, r) {
                let mut m = [[0i128; 3]; 3];
                for (i, &a) in rows.iter().enumerate() {
                    for (j, &b) in cols.iter().enumerate() {
                        m[i][j] = generators[a][b] as i128;
                    }
                }
                g = gcd(g, det(&m, r));
            }
        }
        if g != 0 {
            return (r, g);
        }
    }
    (0, 1)
}

/// Brute force: the birth values of the loops that wind, i.e. whose birth enlarges the
/// lattice of their component's windings; and of those whose birth raises its rank.
pub fn winding_births(n: usize, edges: &[Edge], order: Order) -> (Vec<f64>, Vec<f64>) {
    let mut present: Vec<usize> = Vec::new();
    let (mut grows, mut raises) = (Vec::new(), Vec::new());
    for k in filtration_order(edges, order) {
        let e = &edges[k];
        let mut parent: Vec<usize> = (0..n).collect();
        for &j in &present {
            let (a, b) = (find(&mut parent, edges[j].u), find(&mut parent, edges[j].v));
            parent[a] = b;
        }
        let closes = find(&mut parent, e.u) == find(&mut parent, e.v);
        let before = lattice_invariants(&component_windings(n, edges, &present, e.u));
        present.push(k);
        if closes {
            let after = lattice_invariants(&component_windings(n, edges, &present, e.u));
            if after != before {
                grows.push(e.weight);
            }
            if after.0 > before.0 {
                raises.push(e.weight);
            }
        }
    }
    grows.sort_by(f64::total_cmp);
    raises.sort_by(f64::total_cmp);
    (grows, raises)
}
