//! Union-find over vertices for the elder rule, optionally carrying each vertex's lattice
//! offset relative to its root: the covering space of a periodic graph, one component at a
//! time.

/// One vertex: its parent, its rank, and — meaningful at a root — the birth key of the oldest
/// vertex of its component and whether the component winds (has a lattice). Packed in 16
/// bytes so that one cache line serves a whole `find` step.
#[derive(Clone, Copy, Debug)]
struct Node {
    birth: f64,
    parent: u32,
    rank: u8,
    winds: bool,
}

/// Disjoint sets with path compression and union by rank. With `periodic`, `offset(x)` is the
/// lattice vector `o` such that the copy of `x` in the root's sheet of the cover sits at image
/// `o`; an edge `(u, v, s)` inside a component closes a loop of winding
/// `offset(u) + s − offset(v)`.
#[derive(Clone, Debug)]
pub(crate) struct UnionFind {
    nodes: Vec<Node>,
    /// Offset of each vertex relative to its parent (empty when not periodic).
    offset: Vec<[i32; 3]>,
    /// Some offset passed the `i32` range: every offset since may be wrong.
    overflow: bool,
}

impl UnionFind {
    /// `n` singletons with the given birth keys (`+∞`: not yet entered).
    #[cfg(test)]
    pub(crate) fn new(births: &[f64], periodic: bool) -> Self {
        Self::try_new(births, periodic).expect("test sizes fit")
    }

    /// As `new`, or `None` when the tables cannot be allocated (a vertex count beyond the
    /// machine is an error for the caller to report, not an abort).
    pub(crate) fn try_new(births: &[f64], periodic: bool) -> Option<Self> {
        let n = births.len();
        let mut nodes = crate::pages::try_with_capacity(n)?;
        nodes.extend(births.iter().enumerate().map(|(k, &birth)| Node {
            birth,
            parent: k as u32,
            rank: 0,
            winds: false,
        }));
        let mut offset = Vec::new();
        if periodic {
            offset = crate::pages::try_with_capacity(n)?;
            offset.resize(n, [0; 3]);
        }
        Some(UnionFind {
            nodes,
            offset,
            overflow: false,
        })
    }

    /// Birth key stored at `x` (the component's oldest birth when `x` is a root).
    #[inline]
    pub(crate) fn birth(&self, x: usize) -> f64 {
        self.nodes[x].birth
    }

    /// Marks a not-yet-entered vertex as entering at `key`.
    #[inline]
    pub(crate) fn enter(&mut self, x: usize, key: f64) {
        if self.nodes[x].birth == f64::INFINITY {
            self.nodes[x].birth = key;
        }
    }

    /// Whether root `x`'s component has a winding lattice (periodic bookkeeping).
    #[inline]
    pub(crate) fn winds(&self, x: usize) -> bool {
        self.nodes[x].winds
    }

    /// Records that root `x`'s component has a winding lattice.
    #[inline]
    pub(crate) fn set_winds(&mut self, x: usize) {
        self.nodes[x].winds = true;
    }

    /// Hints the memory system that `x` will be looked up soon.
    #[inline]
    pub(crate) fn prefetch(&self, x: usize) {
        if let Some(node) = self.nodes.get(x) {
            crate::prefetch::read(node);
        }
        if let Some(offset) = self.offset.get(x) {
            crate::prefetch::read(offset);
        }
    }

    /// Root of `x`, halving the path.
    #[inline]
    pub(crate) fn find(&mut self, x: usize) -> usize {
        let mut r = x;
        loop {
            let p = self.nodes[r].parent as usize;
            if p == r {
                return r;
            }
            let g = self.nodes[p].parent;
            self.nodes[r].parent = g;
            r = g as usize;
        }
    }

    /// Whether an offset has passed the `i32` range (shifts adding up to more than 2^31 box
    /// lengths along a path): the offsets, and the windings made of them, are then wrong.
    pub(crate) fn overflowed(&self) -> bool {
        self.overflow
    }

    /// Root of `x` and the offset of `x` relative to it (periodic only).
    pub(crate) fn find_with_offset(&mut self, x: usize) -> (usize, [i32; 3]) {
        // First pass: find the root and the total offset.
        let mut root = x;
        let mut total = [0i32; 3];
        while self.nodes[root].parent as usize != root {
            self.overflow |= !add(&mut total, self.offset[root]);
            root = self.nodes[root].parent as usize;
        }
        // Second pass: point every vertex on the path straight at the root.
        let mut y = x;
        let mut remaining = total;
        while y != root {
            let next = self.nodes[y].parent as usize;
            let own = self.offset[y];
            self.nodes[y].parent = root as u32;
            self.offset[y] = remaining;
            self.overflow |= !sub(&mut remaining, own);
            y = next;
        }
        (root, total)
    }

    /// Joins the distinct roots `a` and `b`; the new root keeps the older birth (the elder
    /// rule). With `periodic`, `b_offset` is the offset of root `b` relative to root `a` in the
    /// merged sheet. Returns the new root.
    pub(crate) fn union_roots(&mut self, a: usize, b: usize, b_offset: [i32; 3]) -> usize {
        let (na, nb) = (self.nodes[a], self.nodes[b]);
        let (root, child, child_offset) = if na.rank >= nb.rank {
            (a, b, b_offset)
        } else {
            let (flipped, ok) = neg(b_offset);
            self.overflow |= !ok;
            (b, a, flipped)
        };
        self.nodes[child].parent = root as u32;
        if !self.offset.is_empty() {
            self.offset[child] = child_offset;
        }
        let r = &mut self.nodes[root];
        if na.rank == nb.rank {
            r.rank += 1;
        }
        r.birth = na.birth.min(nb.birth);
        r.winds = na.winds || nb.winds;
        root
    }
}

/// Prefetches node `x` of a lean union-find (nothing when out of range).
#[inline]
fn prefetch_node<N>(nodes: &[N], x: u32) {
    if let Some(node) = nodes.get(x as usize) {
        crate::prefetch::read(node);
    }
}

/// Prefetches the parent node of `x`, read by `parent` from `x`'s node.
#[inline]
fn prefetch_node_parent<N>(nodes: &[N], x: u32, parent: impl Fn(&N) -> u32) {
    if let Some(node) = nodes.get(x as usize) {
        prefetch_node(nodes, parent(node));
    }
}

/// The union-find of a filtration without lattice offsets, packed for speed: a vertex's
/// 8 bytes hold its parent (or, at a root, its rank; or the mark of a vertex not yet
/// entered) and its birth as the position in the sorted edges of the edge it entered with
/// (at a root: the component's oldest), so a `find` step and the birth lookup of a merge read
/// one node each and the table is half the size a birth key would make it. It makes the same
/// choices as [`UnionFind`] (union by rank, ties to the first root, path halving), so it
/// builds the same trees.
pub(crate) struct PlainUnionFind {
    nodes: Vec<PlainNode>,
}

#[derive(Clone, Copy)]
struct PlainNode {
    /// Parent index (below [`PlainUnionFind::MAX_LEN`]), or a root's code.
    parent: u32,
    /// Rank of the birth edge in the filtration.
    birth: u32,
}

/// Marks a vertex that has not entered the filtration.
const ABSENT: u32 = u32::MAX;
/// A root of rank `r` holds `RANK0 - r`; ranks stay below 64.
const RANK0: u32 = u32::MAX - 1;
/// Values from here up are codes, not parents.
const CODES: u32 = u32::MAX - 64;

impl PlainUnionFind {
    /// The most vertices it can index (the codes take the top of the `u32` range).
    pub(crate) const MAX_LEN: usize = CODES as usize;

    /// `n` vertices, none entered; `None` when the table cannot be allocated.
    pub(crate) fn try_new(n: usize) -> Option<Self> {
        assert!(n <= Self::MAX_LEN);
        let mut nodes = crate::pages::try_with_capacity(n)?;
        // The birth of a vertex is written when it enters.
        nodes.resize(
            n,
            PlainNode {
                parent: ABSENT,
                birth: 0,
            },
        );
        Some(PlainUnionFind { nodes })
    }

    /// Hints the memory system that `x` will be looked up soon.
    #[inline]
    pub(crate) fn prefetch(&self, x: u32) {
        prefetch_node(&self.nodes, x);
    }

    /// Hints the memory system that the parent of `x` will be looked up soon (`x` itself
    /// should be in cache by now, from an earlier [`PlainUnionFind::prefetch`]).
    #[inline]
    pub(crate) fn prefetch_parent(&self, x: u32) {
        prefetch_node_parent(&self.nodes, x, |n| n.parent);
    }

    /// The root of `x`, halving the path; a vertex not yet entered enters with the edge of
    /// rank `rank`, as a component of its own.
    #[inline]
    pub(crate) fn enter_and_find(&mut self, x: u32, rank: u32) -> u32 {
        let nodes = &mut self.nodes[..];
        let mut r = x;
        loop {
            let p = nodes[r as usize].parent;
            if p >= CODES {
                if p == ABSENT {
                    nodes[r as usize] = PlainNode {
                        parent: RANK0,
                        birth: rank,
                    };
                }
                return r;
            }
            let g = nodes[p as usize].parent;
            if g >= CODES {
                return p;
            }
            nodes[r as usize].parent = g;
            r = g;
        }
    }

    /// Birth (edge rank) of root `x`: its component's oldest.
    #[inline]
    pub(crate) fn birth(&self, x: u32) -> u32 {
        self.nodes[x as usize].birth
    }

    /// Joins the distinct roots `a` and `b` (union by rank, ties to `a`); the new root is
    /// born at `birth` (the elder of the two).
    #[inline]
    pub(crate) fn union_roots(&mut self, a: u32, b: u32, birth: u32) {
        let (ca, cb) = (self.nodes[a as usize].parent, self.nodes[b as usize].parent);
        // A smaller code is a higher rank.
        let (root, child) = if ca <= cb { (a, b) } else { (b, a) };
        self.nodes[child as usize].parent = root;
        let r = &mut self.nodes[root as usize];
        if ca == cb {
            r.parent -= 1;
        }
        r.birth = birth;
    }

    /// The roots' births in vertex order: the components that never die.
    pub(crate) fn roots(&self) -> impl Iterator<Item = u32> + '_ {
        self.nodes
            .iter()
            .filter(|n| (CODES..ABSENT).contains(&n.parent))
            .map(|n| n.birth)
    }

    /// Births of the entered vertices (roots: their component's oldest).
    pub(crate) fn entered_births(&self) -> impl Iterator<Item = u32> + '_ {
        self.nodes
            .iter()
            .filter(|n| n.parent != ABSENT)
            .map(|n| n.birth)
    }
}

/// [`PlainUnionFind`] with lattice offsets, for the periodic quotient without cycles or
/// triangles: a vertex's 20 bytes hold its parent (or its root's code), its birth as an edge
/// rank and its offset relative to its parent, so a `find` step reads one node instead of a
/// node and an offset in two tables. A root's code holds its rank and whether its component
/// winds. It makes the same choices as [`UnionFind`] with `periodic` (union by rank, ties to
/// the first root, full path compression), so it builds the same trees, offsets and overflow
/// reports.
pub(crate) struct CoverUnionFind {
    nodes: Vec<CoverNode>,
    overflow: bool,
}

#[derive(Clone, Copy)]
struct CoverNode {
    /// Parent index, or a root's code (see [`cover_code`]), or [`ABSENT`].
    parent: u32,
    /// Rank of the birth edge in the filtration.
    birth: u32,
    /// Offset relative to the parent (unused at a root).
    offset: [i32; 3],
}

/// Values from here up are codes, not parents: a root of rank `r` (below 64) and winding flag
/// `w` holds `COVER_CODES + 2·(63 − r) + w`, below [`ABSENT`]; `COVER_CODES` is even, so the
/// flag is a code's lowest bit.
const COVER_CODES: u32 = u32::MAX - 129;

/// The code of a root of rank `rank` whose component winds or not.
#[inline]
fn cover_code(rank: u32, winds: bool) -> u32 {
    COVER_CODES + 2 * (63 - rank) + winds as u32
}

impl CoverUnionFind {
    /// The most vertices it can index (the codes take the top of the `u32` range).
    pub(crate) const MAX_LEN: usize = COVER_CODES as usize;

    /// `n` vertices, none entered; `None` when the table cannot be allocated.
    pub(crate) fn try_new(n: usize) -> Option<Self> {
        assert!(n <= Self::MAX_LEN);
        let mut nodes = crate::pages::try_with_capacity(n)?;
        nodes.resize(
            n,
            CoverNode {
                parent: ABSENT,
                birth: 0,
                offset: [0; 3],
            },
        );
        Some(CoverUnionFind {
            nodes,
            overflow: false,
        })
    }

    /// Hints the memory system that `x` will be looked up soon.
    #[inline]
    pub(crate) fn prefetch(&self, x: u32) {
        prefetch_node(&self.nodes, x);
    }

    /// Hints the memory system that the parent of `x` will be looked up soon.
    #[inline]
    pub(crate) fn prefetch_parent(&self, x: u32) {
        prefetch_node_parent(&self.nodes, x, |n| n.parent);
    }

    /// The root of `x` and the offset of `x` relative to it, compressing the path; a vertex
    /// not yet entered enters with the edge of rank `rank`, as a component of its own.
    #[inline]
    pub(crate) fn enter_and_find(&mut self, x: u32, rank: u32) -> (u32, [i32; 3]) {
        let nodes = &mut self.nodes[..];
        let mut root = x;
        let mut total = [0i32; 3];
        loop {
            let node = nodes[root as usize];
            if node.parent >= COVER_CODES {
                if node.parent == ABSENT {
                    nodes[root as usize] = CoverNode {
                        parent: cover_code(0, false),
                        birth: rank,
                        offset: [0; 3],
                    };
                }
                break;
            }
            self.overflow |= !add(&mut total, node.offset);
            root = node.parent;
        }
        // Second pass: point every vertex on the path straight at the root.
        let mut y = x;
        let mut remaining = total;
        while y != root {
            let node = &mut nodes[y as usize];
            let (next, own) = (node.parent, node.offset);
            node.parent = root;
            node.offset = remaining;
            self.overflow |= !sub(&mut remaining, own);
            y = next;
        }
        (root, total)
    }

    /// Birth (edge rank) of root `x`: its component's oldest.
    #[inline]
    pub(crate) fn birth(&self, x: u32) -> u32 {
        self.nodes[x as usize].birth
    }

    /// Whether root `x`'s component has a winding lattice.
    #[inline]
    pub(crate) fn winds(&self, x: u32) -> bool {
        (self.nodes[x as usize].parent - COVER_CODES) & 1 == 1
    }

    /// Records that root `x`'s component has a winding lattice.
    #[inline]
    pub(crate) fn set_winds(&mut self, x: u32) {
        self.nodes[x as usize].parent |= 1;
    }

    /// Whether an offset has passed the `i32` range (see [`UnionFind::overflowed`]).
    pub(crate) fn overflowed(&self) -> bool {
        self.overflow
    }

    /// Joins the distinct roots `a` and `b` as [`UnionFind::union_roots`] does; the new root is
    /// born at `birth` (the elder of the two). Returns the new root.
    #[inline]
    pub(crate) fn union_roots(&mut self, a: u32, b: u32, b_offset: [i32; 3], birth: u32) -> u32 {
        let rank = |code: u32| 63 - ((code - COVER_CODES) >> 1);
        let (ca, cb) = (self.nodes[a as usize].parent, self.nodes[b as usize].parent);
        let (ra, rb) = (rank(ca), rank(cb));
        let (root, child, child_offset) = if ra >= rb {
            (a, b, b_offset)
        } else {
            let (flipped, ok) = neg(b_offset);
            self.overflow |= !ok;
            (b, a, flipped)
        };
        let winds = (ca | cb) & 1 == 1;
        let c = &mut self.nodes[child as usize];
        c.parent = root;
        c.offset = child_offset;
        let r = &mut self.nodes[root as usize];
        r.parent = cover_code(ra.max(rb) + (ra == rb) as u32, winds);
        r.birth = birth;
        root
    }

    /// The roots' births in vertex order: the components that never die.
    pub(crate) fn roots(&self) -> impl Iterator<Item = u32> + '_ {
        self.nodes
            .iter()
            .filter(|n| (COVER_CODES..ABSENT).contains(&n.parent))
            .map(|n| n.birth)
    }

    /// Births of the entered vertices (roots: their component's oldest).
    pub(crate) fn entered_births(&self) -> impl Iterator<Item = u32> + '_ {
        self.nodes
            .iter()
            .filter(|n| n.parent != ABSENT)
            .map(|n| n.birth)
    }
}

/// `a += b` componentwise; `false` when a component overflowed (it then wrapped).
#[inline]
pub(crate) fn add(a: &mut [i32; 3], b: [i32; 3]) -> bool {
    let mut ok = true;
    for k in 0..3 {
        let (x, o) = a[k].overflowing_add(b[k]);
        a[k] = x;
        ok &= !o;
    }
    ok
}

/// `a -= b` componentwise; `false` when a component overflowed (it then wrapped).
#[inline]
pub(crate) fn sub(a: &mut [i32; 3], b: [i32; 3]) -> bool {
    let mut ok = true;
    for k in 0..3 {
        let (x, o) = a[k].overflowing_sub(b[k]);
        a[k] = x;
        ok &= !o;
    }
    ok
}

/// `-a`, and `false` when a component was `i32::MIN`.
#[inline]
pub(crate) fn neg(a: [i32; 3]) -> ([i32; 3], bool) {
    let mut out = [0; 3];
    let mut ok = true;
    for k in 0..3 {
        let (x, o) = a[k].overflowing_neg();
        out[k] = x;
        ok &= !o;
    }
    (out, ok)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_compose_along_paths() {
        let mut uf = UnionFind::new(&[0.0; 4], true);
        // 0 —(+x)→ 1 —(+y)→ 2, built so paths get deep before compression.
        let r = uf.union_roots(1, 2, [0, 1, 0]);
        assert_eq!(r, 1);
        let r = uf.union_roots(0, 1, [1, 0, 0]);
        assert_eq!(r, 1); // rank of 1 is larger
        let (r3, o3) = uf.find_with_offset(3);
        assert_eq!((r3, o3), (3, [0; 3]));
        let (root, o2) = uf.find_with_offset(2);
        let (_, o0) = uf.find_with_offset(0);
        let mut rel = o2;
        sub(&mut rel, o0);
        assert_eq!(root, 1);
        assert_eq!(rel, [1, 1, 0], "2 sits at +x+y from 0");
        // After compression the offsets are unchanged.
        assert_eq!(uf.find_with_offset(2).1, o2);
        assert_eq!(uf.find_with_offset(0).1, o0);
    }

    #[test]
    fn union_keeps_the_elder_birth() {
        let mut uf = UnionFind::new(&[3.0, 1.0, 2.0, 5.0, 4.0], false);
        let r = uf.union_roots(0, 1, [0; 3]);
        let r2 = uf.union_roots(r, 2, [0; 3]);
        assert_eq!(uf.find(0), uf.find(2));
        assert_eq!(uf.find(1), r2);
        assert_eq!(uf.birth(r2), 1.0);
        assert_ne!(uf.find(3), uf.find(0));
    }
}
