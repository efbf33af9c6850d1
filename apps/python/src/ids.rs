//! Vertex ids as the caller wrote them (any integer type, sparse, negative) against the dense
//! indices `0..n` the library works with. Dense indices follow ascending id order, so the
//! numbering depends on the set of ids only, never on the order of the edges.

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

/// The distinct ids of a graph, ascending, and the way back from an id to its dense index.
pub struct IdIndex<T> {
    ids: Vec<T>,
    lookup: Lookup,
}

/// Ids that fill their range densely enough are found by one table read; others by binary
/// search in the sorted ids.
enum Lookup {
    Table { lo: i128, slots: Vec<u32> },
    Sorted,
}

const ABSENT: u32 = u32::MAX;
const SEEN: u32 = u32::MAX - 1;

impl<T: Id> IdIndex<T> {
    /// The ids that occur in `endpoints` (repeats expected).
    pub fn occurring(endpoints: &[T]) -> Self {
        match Self::build(endpoints, false) {
            Ok(index) => index,
            // Repeats are only refused when building from an exact vertex list.
            Err(_) => unreachable!("repeats are allowed here"),
        }
    }

    /// Exactly the ids of `vertices`; `Err(id)` names an id given twice.
    pub fn exact(vertices: &[T]) -> Result<Self, T> {
        Self::build(vertices, true)
    }

    fn build(universe: &[T], exact: bool) -> Result<Self, T> {
        let (Some(&lo), Some(&hi)) = (universe.iter().min(), universe.iter().max()) else {
            return Ok(IdIndex {
                ids: Vec::new(),
                lookup: Lookup::Sorted,
            });
        };
        let span = hi.wide() - lo.wide() + 1;
        // The table costs 4 bytes per id in the range: allow about as much as the input.
        let dense = span <= 2 * universe.len() as i128 + 1024 && universe.len() < SEEN as usize;
        if dense {
            let lo = lo.wide();
            let mut slots = vec![ABSENT; span as usize];
            for &x in universe {
                let slot = &mut slots[(x.wide() - lo) as usize];
                if exact && *slot == SEEN {
                    return Err(x);
                }
                *slot = SEEN;
            }
            let mut ids = Vec::new();
            for (offset, slot) in slots.iter_mut().enumerate() {
                if *slot == SEEN {
                    *slot = ids.len() as u32;
                    // lo ≤ lo + offset ≤ hi, and lo and hi are values of T.
                    ids.push(T::narrow(lo + offset as i128).expect("an id within [lo, hi]"));
                }
            }
            Ok(IdIndex {
                ids,
                lookup: Lookup::Table { lo, slots },
            })
        } else {
            let mut ids = universe.to_vec();
            ids.sort_unstable();
            if exact {
                if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
                    return Err(w[0]);
                }
            } else {
                ids.dedup();
            }
            Ok(IdIndex {
                ids,
                lookup: Lookup::Sorted,
            })
        }
    }

    /// The dense index of `id`, if it is one of the ids.
    #[inline]
    pub fn get(&self, id: T) -> Option<usize> {
        match &self.lookup {
            Lookup::Table { lo, slots } => {
                let offset = id.wide() - lo;
                if offset < 0 || offset >= slots.len() as i128 {
                    return None;
                }
                let s = slots[offset as usize];
                (s < SEEN).then_some(s as usize)
            }
            Lookup::Sorted => self.ids.binary_search(&id).ok(),
        }
    }

    /// Number of distinct ids.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// The ids by dense index.
    pub fn into_ids(self) -> Vec<T> {
        self.ids
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_ids_keep_their_order() {
        let index = IdIndex::occurring(&[3i32, 1, 2, 1, 5]);
        assert_eq!(index.len(), 4);
        assert_eq!(
            [1, 2, 3, 5, 4, 0].map(|x| index.get(x)),
            [Some(0), Some(1), Some(2), Some(3), None, None]
        );
        assert_eq!(index.into_ids(), vec![1, 2, 3, 5]);
    }

    #[test]
    fn sparse_and_extreme_ids() {
        let ids = [u64::MAX, 0, 1 << 40, u64::MAX, 7];
        let index = IdIndex::occurring(&ids);
        assert_eq!(index.get(u64::MAX), Some(3));
        assert_eq!(index.get(1 << 40), Some(2));
        assert_eq!(index.get(8), None);
        assert_eq!(index.into_ids(), vec![0, 7, 1 << 40, u64::MAX]);
        let index = IdIndex::occurring(&[i64::MIN, -1, i64::MAX]);
        assert_eq!(index.get(-1), Some(1));
        assert_eq!(index.get(0), None);
        let signed = IdIndex::occurring(&[-3i8, 127, -128]);
        assert_eq!(signed.into_ids(), vec![-128, -3, 127]);
    }

    #[test]
    fn exact_lists_refuse_repeats_in_both_layouts() {
        assert_eq!(IdIndex::exact(&[4i16, 2, 4]).err(), Some(4));
        assert_eq!(
            IdIndex::exact(&[1i64 << 50, 2, 1 << 50]).err(),
            Some(1 << 50)
        );
        let index = IdIndex::exact(&[9u8, 3]).ok().unwrap();
        assert_eq!(index.get(9), Some(1));
        assert_eq!(index.get(4), None);
    }

    #[test]
    fn empty() {
        let index = IdIndex::<i32>::occurring(&[]);
        assert_eq!(index.len(), 0);
        assert_eq!(index.get(0), None);
    }
}
