//! The sublattice of `Z^d` spanned by a component's loop windings: which windings it already
//! holds (a loop winds exactly when its winding is new to it), its rank (in how many independent
//! directions the component wraps the torus) and which axes it touches.
//!
//! The basis is kept in Hermite normal form over the integers, so membership is exact: `(1, 0)`
//! is not in the lattice spanned by `(2, 0)`, although it is in its rational span. Each basis
//! row also carries its expression as an integer combination of the loops that generated it,
//! so that a winding the lattice holds can be written as a combination of earlier loops (from
//! which the contractible representative cycle of a non-winding loop is built).

/// An integer combination of generator loops: `(loop index, coefficient)`, no zero entries.
pub(crate) type Combination = Vec<(u32, i64)>;

/// One basis vector, zero before its pivot, pivot entry positive.
#[derive(Clone, Debug, PartialEq)]
struct Row {
    v: [i64; 3],
    pivot: usize,
    of: Combination,
}

/// A lattice basis in Hermite normal form (rows sorted by pivot), plus the set of axes on
/// which some winding is non-zero.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Lattice {
    rows: Vec<Row>,
    axes: u8,
}

/// `(g, x, y)` with `g = gcd(a, b) > 0` and `x·a + y·b = g`.
fn extended_gcd(a: i64, b: i64) -> (i64, i64, i64) {
    let (mut r0, mut r1) = (a, b);
    let (mut x0, mut x1) = (1i64, 0i64);
    let (mut y0, mut y1) = (0i64, 1i64);
    while r1 != 0 {
        let q = r0.div_euclid(r1);
        (r0, r1) = (r1, r0 - q * r1);
        (x0, x1) = (x1, x0 - q * x1);
        (y0, y1) = (y1, y0 - q * y1);
    }
    if r0 < 0 {
        (-r0, -x0, -y0)
    } else {
        (r0, x0, y0)
    }
}

/// `a·x + b·y` for vectors and for combinations alike.
fn combine_vec(a: i64, x: &[i64; 3], b: i64, y: &[i64; 3]) -> [i64; 3] {
    [0, 1, 2].map(|k| a * x[k] + b * y[k])
}

fn combine(a: i64, x: &Combination, b: i64, y: &Combination) -> Combination {
    let mut out: Combination = Vec::with_capacity(x.len() + y.len());
    for &(g, c) in x {
        out.push((g, a * c));
    }
    for &(g, c) in y {
        match out.iter_mut().find(|(h, _)| *h == g) {
            Some(entry) => entry.1 += b * c,
            None => out.push((g, b * c)),
        }
    }
    out.retain(|&(_, c)| c != 0);
    out
}

impl Lattice {
    /// Rank over the rationals (= over the integers) of the windings seen so far.
    pub(crate) fn rank(&self) -> usize {
        self.rows.len()
    }

    /// Bit `k` set when some winding has a non-zero component `k`.
    pub(crate) fn axes(&self) -> u8 {
        self.axes
    }

    /// If `w` lies in the lattice, its expression as a combination of generator loops.
    pub(crate) fn express(&self, w: [i64; 3]) -> Option<Combination> {
        let mut v = w;
        let mut of = Combination::new();
        for row in &self.rows {
            // Entries before this pivot are zero already (earlier rows cleared them).
            if v[..row.pivot].iter().any(|&c| c != 0) {
                return None;
            }
            let (a, b) = (row.v[row.pivot], v[row.pivot]);
            if b % a != 0 {
                return None;
            }
            let q = b / a;
            if q != 0 {
                v = combine_vec(1, &v, -q, &row.v);
                of = combine(1, &of, q, &row.of);
            }
        }
        (v == [0; 3]).then_some(of)
    }

    /// Adds the winding `w` of combination `of`; returns true if the lattice grew (a winding
    /// it did not hold, whether or not the rank rose).
    pub(crate) fn insert(&mut self, w: [i64; 3], of: Combination) -> bool {
        for (k, &c) in w.iter().enumerate() {
            if c != 0 {
                self.axes |= 1 << k;
            }
        }
        let (mut v, mut of) = (w, of);
        let mut grew = false;
        for col in 0..3 {
            if v[col] == 0 {
                continue;
            }
            let Some(i) = self.rows.iter().position(|r| r.pivot == col) else {
                // A new direction: v is zero before `col`, so it slots in by pivot.
                let (v, of) = if v[col] < 0 {
                    (v.map(|c| -c), combine(-1, &of, 0, &Vec::new()))
                } else {
                    (v, of)
                };
                let at = self.rows.iter().take_while(|r| r.pivot < col).count();
                self.rows.insert(at, Row { v, pivot: col, of });
                self.reduce();
                return true;
            };
            let row = &mut self.rows[i];
            let (a, b) = (row.v[col], v[col]);
            if b % a == 0 {
                let q = b / a;
                v = combine_vec(1, &v, -q, &row.v);
                of = combine(1, &of, -q, &row.of);
            } else {
                // Replace {row, v} by {gcd row, remainder}: a unimodular change of basis.
                let (g, x, y) = extended_gcd(a, b);
                let new_row = (combine_vec(x, &row.v, y, &v), combine(x, &row.of, y, &of));
                v = combine_vec(a / g, &v, -(b / g), &row.v);
                of = combine(a / g, &of, -(b / g), &row.of);
                (row.v, row.of) = new_row;
                grew = true;
            }
        }
        if grew {
            self.reduce();
        }
        grew
    }

    /// Adds every basis vector of `other` (the lattice of a union is the sum of the lattices).
    pub(crate) fn merge(&mut self, other: &Lattice) {
        self.axes |= other.axes;
        for row in &other.rows {
            self.insert(row.v, row.of.clone());
        }
    }

    /// Reduces the entries above each pivot to `[0, pivot)`, which keeps the numbers small.
    fn reduce(&mut self) {
        for j in 0..self.rows.len() {
            let (p, pv) = (self.rows[j].pivot, self.rows[j].v[self.rows[j].pivot]);
            for i in 0..j {
                let q = self.rows[i].v[p].div_euclid(pv);
                if q != 0 {
                    let (vj, ofj) = (self.rows[j].v, self.rows[j].of.clone());
                    let row = &mut self.rows[i];
                    row.v = combine_vec(1, &row.v, -q, &vj);
                    row.of = combine(1, &row.of, -q, &ofj);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(ws: &[[i64; 3]]) -> Lattice {
        let mut l = Lattice::default();
        for (g, &w) in ws.iter().enumerate() {
            l.insert(w, vec![(g as u32, 1)]);
        }
        l
    }

    /// The combination must reproduce the vector from the generators.
    fn evaluate(of: &Combination, generators: &[[i64; 3]]) -> [i64; 3] {
        of.iter().fold([0; 3], |acc, &(g, c)| {
            combine_vec(1, &acc, c, &generators[g as usize])
        })
    }

    #[test]
    fn rank_counts_independent_directions() {
        let mut l = Lattice::default();
        assert!(l.insert([2, 0, 0], vec![(0, 1)]));
        assert!(!l.insert([-2, 0, 0], vec![(1, 1)]), "already held");
        assert!(l.insert([1, 1, 0], vec![(2, 1)]));
        assert_eq!(l.rank(), 2);
        assert_eq!(l.axes(), 0b011);
        assert!(l.insert([0, 7, -1], vec![(3, 1)]));
        assert_eq!(l.rank(), 3);
    }

    #[test]
    fn membership_is_over_the_integers() {
        let gens = [[2, 0, 0]];
        let l = lattice(&gens);
        assert_eq!(l.express([1, 0, 0]), None, "in the rational span only");
        let of = l.express([-4, 0, 0]).unwrap();
        assert_eq!(evaluate(&of, &gens), [-4, 0, 0]);
        // Adding (3, 0) makes the lattice grow without raising the rank: now it is all of Z.
        let mut l = l;
        assert!(l.insert([3, 0, 0], vec![(1, 1)]));
        assert_eq!(l.rank(), 1);
        let gens = [[2, 0, 0], [3, 0, 0]];
        let of = l.express([1, 0, 0]).unwrap();
        assert_eq!(evaluate(&of, &gens), [1, 0, 0]);
    }

    #[test]
    fn expressions_reproduce_every_member() {
        let gens = [[2, 1, 0], [0, 3, 1], [4, -1, 5], [6, 4, 1]];
        let l = lattice(&gens);
        // g0 + g1, 2·g2 − g1, g3 − g0, g0 − g1 + g2 − g3.
        for w in [[2, 4, 1], [8, -5, 9], [4, 3, 1], [0, -7, 3]] {
            let of = l
                .express(w)
                .unwrap_or_else(|| panic!("{w:?} is an integer combination"));
            assert_eq!(evaluate(&of, &gens), w);
        }
        assert_eq!(
            l.express([1, 0, 0]),
            None,
            "every generator is even along x"
        );
    }

    #[test]
    fn merge_of_two_rank_one_lattices() {
        let a = lattice(&[[0, 1, 0]]);
        let mut b = Lattice::default();
        b.insert([0, -3, 0], vec![(5, 1)]);
        let mut c = a.clone();
        c.merge(&b);
        assert_eq!(c.rank(), 1);
        assert_eq!(c, a, "3y adds nothing to y");
        b.insert([1, 1, 0], vec![(6, 1)]);
        let mut a = a;
        a.merge(&b);
        assert_eq!(a.rank(), 2);
        assert_eq!(a.axes(), 0b011);
    }
}
