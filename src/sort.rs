//! The one sort of the filtration: edges by key, ties by input index.
//!
//! Records `(key, payload)` arrive in input order and are sorted by the 64-bit
//! order-preserving image of the key with a stable most-significant-digit radix sort. The
//! first level buckets by the top 16 bits (sign, exponent and the leading mantissa bits of a
//! weight): [`sorted_records`] counts the records once and then writes each straight into its
//! bucket. Below it, each level takes its digit from the highest bits that still vary within
//! its bucket, scatters out of place and recurses; once a bucket is small it runs in cache,
//! buckets of a few records end in an insertion sort, and a bucket of equal keys is left as
//! it is. Every step is stable, so equal keys keep their input order: the tie-break by input
//! index costs nothing and the payload need not hold the index.

/// Order-preserving map of an f64 onto u64 (total order, −0 < +0).
#[inline]
pub(crate) fn sortable(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// Inverse of [`sortable`].
#[inline]
pub(crate) fn unsortable(b: u64) -> f64 {
    if b >> 63 == 1 {
        f64::from_bits(b & !(1 << 63))
    } else {
        f64::from_bits(!b)
    }
}

/// Buckets at most this long are finished by insertion sort.
const SMALL: usize = 32;
/// The widest digit of the first level (a 256 KB histogram, held in L2).
const TOP_BITS: u32 = 16;
/// The widest digit below the first level.
const BITS: u32 = 11;

/// Sorts `(key, payload)` records, given in input order, by key; equal keys keep their input
/// order.
pub(crate) fn sort_records<P: Copy + Default>(items: &mut [(u64, P)]) {
    let n = items.len();
    if n <= SMALL {
        insertion_sort(items);
        return;
    }
    // Zeros: the allocator hands out fresh pages without writing them.
    let mut buffer: Vec<(u64, P)> = vec![(0, P::default()); n];
    sort_in_place(items, &mut buffer, TOP_BITS);
}

/// The records that `records()` yields, sorted by key (equal keys in the order yielded).
/// `records` is called twice and must yield the same records both times: the first pass
/// counts them by their top 16 key bits, the second writes each straight into its bucket of
/// the first level, so the records are written once before the buckets are sorted in cache
/// with one bucket-sized scratch buffer. Fewer than 2¹⁶ records are collected and sorted
/// by [`sort_records`] instead.
pub(crate) fn sorted_records<P, I>(records: impl Fn() -> I) -> Vec<(u64, P)>
where
    P: Copy + Default,
    I: Iterator<Item = (u64, P)>,
{
    const SHIFT: u32 = 64 - TOP_BITS;
    // Below this many records the first level's tables would cost more than they save.
    const FEW: usize = 1 << 16;
    let mut few: Vec<(u64, P)> = records().take(FEW).collect();
    if few.len() < FEW {
        sort_records(&mut few);
        return few;
    }
    drop(few);
    let mut start = vec![0u32; (1 << TOP_BITS) + 1];
    let mut n = 0usize;
    for (k, _) in records() {
        start[(k >> SHIFT) as usize + 1] += 1;
        n += 1;
    }
    assert!(
        n <= u32::MAX as usize,
        "the filtration indexes records with u32"
    );
    let mut largest = 0;
    for b in 0..1 << TOP_BITS {
        largest = largest.max(start[b + 1]);
        start[b + 1] += start[b];
    }
    let mut out: Vec<(u64, P)> = crate::pages::filled(n, (0, P::default()));
    let mut fill = start.clone();
    for (k, p) in records().take(n) {
        let d = (k >> SHIFT) as usize;
        out[fill[d] as usize] = (k, p);
        fill[d] += 1;
    }
    debug_assert_eq!(
        fill[..1 << TOP_BITS],
        start[1..],
        "records() yielded the same twice"
    );
    drop(fill);
    let mut scratch: Vec<(u64, P)> = vec![(0, P::default()); largest as usize];
    for w in start.windows(2) {
        let (lo, hi) = (w[0] as usize, w[1] as usize);
        if hi - lo > 1 {
            sort_in_place(&mut out[lo..hi], &mut scratch[..hi - lo], BITS);
        }
    }
    out
}

/// Stable insertion sort by key alone.
fn insertion_sort<P: Copy>(a: &mut [(u64, P)]) {
    for i in 1..a.len() {
        let x = a[i];
        let mut j = i;
        while j > 0 && a[j - 1].0 > x.0 {
            a[j] = a[j - 1];
            j -= 1;
        }
        a[j] = x;
    }
}

/// Stable insertion sort by key of `src` into `dst`.
fn insertion_sort_into<P: Copy>(src: &[(u64, P)], dst: &mut [(u64, P)]) {
    for (i, &x) in src.iter().enumerate() {
        let mut j = i;
        while j > 0 && dst[j - 1].0 > x.0 {
            dst[j] = dst[j - 1];
            j -= 1;
        }
        dst[j] = x;
    }
}

/// The digit of a bucket: `(shift, width)` of the highest `max_bits` bits in which its keys
/// differ, or `None` when they are all equal.
fn digit_of<P>(a: &[(u64, P)], max_bits: u32) -> Option<(u32, u32)> {
    let first = a[0].0;
    let differ = a.iter().fold(0u64, |x, &(k, _)| x | (k ^ first));
    if differ == 0 {
        return None;
    }
    let top = 64 - differ.leading_zeros(); // bits 0..top vary
                                           // Aim at a few records per bucket: wider digits cost a larger histogram to clear.
    let want = (usize::BITS - a.len().leading_zeros()).saturating_sub(2);
    let width = want.clamp(4, max_bits).min(top);
    Some((top - width, width))
}

/// Stable counting scatter of `src` into `dst` by the digit `(shift, width)`; returns the
/// bucket starts (and the end) in `dst`.
fn scatter<P: Copy>(src: &[(u64, P)], dst: &mut [(u64, P)], shift: u32, width: u32) -> Vec<u32> {
    let buckets = 1usize << width;
    let mask = (buckets - 1) as u64;
    let mut start = vec![0u32; buckets + 1];
    for &(k, _) in src {
        start[((k >> shift) & mask) as usize + 1] += 1;
    }
    for b in 0..buckets {
        start[b + 1] += start[b];
    }
    let mut fill = start.clone();
    for &item in src {
        let d = ((item.0 >> shift) & mask) as usize;
        // SAFETY: the counts make `fill[d]` < `dst.len()` for every record of digit `d`.
        unsafe {
            *dst.get_unchecked_mut(*fill.get_unchecked(d) as usize) = item;
            *fill.get_unchecked_mut(d) += 1;
        }
    }
    start
}

/// Sorts `a` in place, with `tmp` (as long) as scratch.
fn sort_in_place<P: Copy>(a: &mut [(u64, P)], tmp: &mut [(u64, P)], max_bits: u32) {
    if a.len() <= SMALL {
        insertion_sort(a);
        return;
    }
    let Some((shift, width)) = digit_of(a, max_bits) else {
        return; // all keys equal: already in input order
    };
    let start = scatter(a, tmp, shift, width);
    for w in start.windows(2) {
        let (lo, hi) = (w[0] as usize, w[1] as usize);
        if hi > lo {
            sort_into(&mut tmp[lo..hi], &mut a[lo..hi]);
        }
    }
}

/// Sorts the records of `src` into `dst` (as long); `src` is left in any order.
fn sort_into<P: Copy>(src: &mut [(u64, P)], dst: &mut [(u64, P)]) {
    if src.len() <= SMALL {
        insertion_sort_into(src, dst);
        return;
    }
    let Some((shift, width)) = digit_of(src, BITS) else {
        dst.copy_from_slice(src);
        return;
    };
    let start = scatter(src, dst, shift, width);
    for w in start.windows(2) {
        let (lo, hi) = (w[0] as usize, w[1] as usize);
        if hi > lo {
            sort_in_place(&mut dst[lo..hi], &mut src[lo..hi], BITS);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sortable_preserves_order() {
        let xs = [-f64::MAX, -2.5, -1.0, -0.0, 0.0, 1e-300, 1.0, 3.0, f64::MAX];
        for w in xs.windows(2) {
            assert!(sortable(w[0]) < sortable(w[1]), "{} < {}", w[0], w[1]);
            assert_eq!(unsortable(sortable(w[0])).to_bits(), w[0].to_bits());
        }
    }

    fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

    /// The radix sort against the standard stable sort, on keys drawn by `key`.
    fn check(n: usize, mut key: impl FnMut(usize) -> u64) {
        let items: Vec<(u64, u32)> = (0..n).map(|i| (key(i), i as u32)).collect();
        let mut a = items.clone();
        sort_records(&mut a);
        let c = sorted_records(|| items.iter().copied());
        let mut b = items;
        b.sort_by_key(|&(k, _)| k);
        assert_eq!(a, b, "n = {n}");
        assert_eq!(c, b, "n = {n}, sorted_records");
    }

    #[test]
    fn radix_sort_matches_comparison_sort_with_ties() {
        let mut next = xorshift(12345);
        for n in [0, 1, 2, 31, 33, 100, 4096, 10_000, 50_000, 300_000] {
            // Few distinct values: long runs of ties.
            check(n, |_| sortable((next() % 1000) as f64 * 0.37 - 100.0));
            // Uniform weights of mixed exponents, as the benchmarks have.
            check(n, |_| {
                sortable(-((next() >> 11) as f64 / (1u64 << 53) as f64) * 10.0)
            });
            // Full 64-bit keys, and keys differing only in their low bits.
            check(n, |_| next());
            check(n, |_| (7 << 60) | (next() & 0xff));
            // All equal; already sorted; reversed; two clusters far apart.
            check(n, |_| 42);
            check(n, |i| i as u64);
            check(n, |i| u64::MAX - i as u64);
            check(n, |i| {
                if i % 2 == 0 {
                    next() >> 40
                } else {
                    u64::MAX - (next() >> 40)
                }
            });
        }
    }

    #[test]
    fn payload_rides_along() {
        let mut next = xorshift(99);
        let items: Vec<(u64, [u32; 2])> = (0..20_000)
            .map(|i| (next() % 5000, [i as u32, !(i as u32)]))
            .collect();
        let mut a = items.clone();
        sort_records(&mut a);
        let mut b = items;
        b.sort_by_key(|&(k, _)| k);
        assert_eq!(a, b);
    }
}
