//! Vertex ids as the caller wrote them (any integer type, sparse, negative) against the vertex
//! indices `0..n` the library works with.
//!
//! Three layouts, by how the ids fill their range `[lo, hi]`:
//! - **offset** (ids taken from the edges, range at most about twice their count): vertex
//!   `id - lo`. Ids of the range that no edge names become vertices without edges, which never
//!   enter the filtration and change no diagram; this costs a subtraction per endpoint where a
//!   table would cost a random memory read, which is most of the conversion of a million edges.
//! - **table** (an exact vertex list over a dense range): one read in a table of the range.
//! - **sorted** (sparse ids): binary search in the sorted ids.
//!
//! In every layout the vertex order follows ascending ids, so it depends on the set of ids
//! only, never on the order of the edges.

/// An integer vertex id of one of numpy's integer dtypes.
pub trait Id: Copy + Ord + Send + Sync + std::fmt::Display + 'static {
    /// The id as an `i128`, which holds every value of every integer dtype.
    fn wide(self) -> i128;
    /// The id of value `x`, if this type can hold it.
    fn narrow(x: i128) -> Option<Self>;
}

macro_rules! impl_id {
    ($($t:ty),*) => {
        $(impl Id for $t {
            #[inline]
            fn wide(self) -> i128 {
                self as i128
            }
            fn narrow(x: i128) -> Option<Self> {
                <$t>::try_from(x).ok()
            }
        })*
    };
}
impl_id!(i8, i16, i32, i64, u8, u16, u32, u64);

/// The ids of a graph and the way from an id to its vertex index.
pub struct IdIndex<T> {
    /// The ids that are vertices (that occur, or that were listed), ascending.
    ids: Vec<T>,
    lookup: Lookup,
}

enum Lookup {
    Offset { lo: i128, span: usize },
    Table { lo: i128, slots: Vec<u32> },
    Sorted,
}

const ABSENT: u32 = u32::MAX;

/// The range `[lo, hi]` of `ids`, and whether it is dense enough for an offset or a table
/// (4 bytes an id of the range: about as much as the input).
fn range<T: Id>(ids: &[T]) -> Option<(i128, i128, bool)> {
    let &first = ids.first()?;
    let (lo, hi) = ids
        .iter()
        .fold((first, first), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    let (lo, hi) = (lo.wide(), hi.wide());
    let dense = hi - lo < 2 * ids.len() as i128 + 1024 && ids.len() < ABSENT as usize;
    Some((lo, hi, dense))
}

/// The id `lo + offset` (lo ≤ lo + offset ≤ hi, both values of `T`).
fn id_at<T: Id>(lo: i128, offset: usize) -> T {
    T::narrow(lo + offset as i128).expect("an id within [lo, hi] fits its type")
}

impl<T: Id> IdIndex<T> {
    /// The ids that occur in `endpoints` (repeats expected).
    pub fn occurring(endpoints: &[T]) -> Self {
        let Some((lo, hi, dense)) = range(endpoints) else {
            return Self::empty();
        };
        if !dense {
            let mut ids = endpoints.to_vec();
            ids.sort_unstable();
            ids.dedup();
            return IdIndex {
                ids,
                lookup: Lookup::Sorted,
            };
        }
        let span = (hi - lo + 1) as usize;
        // Which ids occur: a bitmap of the range, small enough to stay in cache.
        let mut seen = vec![0u64; span.div_ceil(64)];
        for &x in endpoints {
            let k = (x.wide() - lo) as usize;
            seen[k / 64] |= 1 << (k % 64);
        }
        let mut ids = Vec::new();
        for (w, &word) in seen.iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                ids.push(id_at(lo, 64 * w + bits.trailing_zeros() as usize));
                bits &= bits - 1;
            }
        }
        IdIndex {
            ids,
            lookup: Lookup::Offset { lo, span },
        }
    }

    /// Exactly the ids of `vertices`; `Err(id)` names an id given twice.
    pub fn exact(vertices: &[T]) -> Result<Self, T> {
        let Some((lo, hi, dense)) = range(vertices) else {
            return Ok(Self::empty());
        };
        if !dense {
            let mut ids = vertices.to_vec();
            ids.sort_unstable();
            if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
                return Err(w[0]);
            }
            return Ok(IdIndex {
                ids,
                lookup: Lookup::Sorted,
            });
        }
        let mut slots = vec![ABSENT; (hi - lo + 1) as usize];
        for &x in vertices {
            let slot = &mut slots[(x.wide() - lo) as usize];
            if *slot != ABSENT {
                return Err(x);
            }
            *slot = 0;
        }
        let mut ids = Vec::with_capacity(vertices.len());
        for (offset, slot) in slots.iter_mut().enumerate() {
            if *slot != ABSENT {
                *slot = ids.len() as u32;
                ids.push(id_at(lo, offset));
            }
        }
        Ok(IdIndex {
            ids,
            lookup: Lookup::Table { lo, slots },
        })
    }

    fn empty() -> Self {
        IdIndex {
            ids: Vec::new(),
            lookup: Lookup::Sorted,
        }
    }

    /// The vertex index of `id`, if it is a vertex. The hot path of every call from Python.
    #[inline]
    pub fn get(&self, id: T) -> Option<usize> {
        match &self.lookup {
            Lookup::Offset { lo, span } => {
                let k = id.wide() - lo;
                (0..*span as i128).contains(&k).then_some(k as usize)
            }
            Lookup::Table { lo, slots } => {
                let k = id.wide() - lo;
                if !(0..slots.len() as i128).contains(&k) {
                    return None;
                }
                let s = slots[k as usize];
                (s != ABSENT).then_some(s as usize)
            }
            Lookup::Sorted => self.ids.binary_search(&id).ok(),
        }
    }

    /// Number of vertices of the library's graph: in the offset layout the whole range.
    pub fn graph_vertices(&self) -> usize {
        match &self.lookup {
            Lookup::Offset { span, .. } => *span,
            _ => self.ids.len(),
        }
    }

    /// The first id of the range when vertex `k` is id `offset + k` (the offset layout).
    pub fn offset(&self) -> Option<i128> {
        match &self.lookup {
            Lookup::Offset { lo, .. } => Some(*lo),
            _ => None,
        }
    }

    /// The ids that are vertices, ascending.
    pub fn into_ids(self) -> Vec<T> {
        self.ids
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_ids_are_offsets() {
        let index = IdIndex::occurring(&[3i32, 1, 2, 1, 5]);
        assert_eq!(index.offset(), Some(1));
        assert_eq!(index.graph_vertices(), 5, "4 is a vertex without edges");
        assert_eq!(
            [1, 2, 3, 5, 0, 6].map(|x| index.get(x)),
            [Some(0), Some(1), Some(2), Some(4), None, None]
        );
        assert_eq!(index.into_ids(), vec![1, 2, 3, 5]);
        let bytes = IdIndex::occurring(&[-128i8, 127, 0]);
        assert_eq!(bytes.into_ids(), vec![-128, 0, 127]);
    }

    #[test]
    fn sparse_and_extreme_ids() {
        let ids = [u64::MAX, 0, 1 << 40, u64::MAX, 7];
        let index = IdIndex::occurring(&ids);
        assert_eq!(index.offset(), None);
        assert_eq!(index.get(u64::MAX), Some(3));
        assert_eq!(index.get(1 << 40), Some(2));
        assert_eq!(index.get(8), None);
        assert_eq!(index.into_ids(), vec![0, 7, 1 << 40, u64::MAX]);
        let index = IdIndex::occurring(&[i64::MIN, -1, i64::MAX]);
        assert_eq!(index.get(-1), Some(1));
        assert_eq!(index.get(0), None);
    }

    #[test]
    fn exact_lists_in_both_layouts() {
        assert_eq!(IdIndex::exact(&[4i16, 2, 4]).err(), Some(4));
        assert_eq!(
            IdIndex::exact(&[1i64 << 50, 2, 1 << 50]).err(),
            Some(1 << 50)
        );
        let table = IdIndex::exact(&[9u8, 3, 5]).ok().unwrap();
        assert_eq!(table.graph_vertices(), 3);
        assert_eq!(
            [3, 5, 9, 4, 2].map(|x| table.get(x)),
            [Some(0), Some(1), Some(2), None, None]
        );
        let sorted = IdIndex::exact(&[u64::MAX, 3]).ok().unwrap();
        assert_eq!(
            [3, u64::MAX, 4].map(|x| sorted.get(x)),
            [Some(0), Some(1), None]
        );
    }

    #[test]
    fn empty() {
        let index = IdIndex::<i32>::occurring(&[]);
        assert_eq!(index.graph_vertices(), 0);
        assert_eq!(index.get(0), None);
    }
}
