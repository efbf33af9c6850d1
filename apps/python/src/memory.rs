//! Large buffers backed by huge pages where the kernel offers them (Linux, transparent huge
//! pages in `madvise` mode). A fresh 40 MB vector of edges otherwise costs ten thousand page
//! faults, measured here at 16 ms: as much as the rest of the conversion of a million edges.

/// An empty vector with room for `n` elements, its memory advised for huge pages when it is
/// large enough to matter.
pub fn huge_vec<T>(n: usize) -> Vec<T> {
    let v: Vec<T> = Vec::with_capacity(n);
    #[cfg(target_os = "linux")]
    advise_huge(v.as_ptr() as usize, n * std::mem::size_of::<T>());
    v
}

#[cfg(target_os = "linux")]
fn advise_huge(start: usize, bytes: usize) {
    const HUGE: usize = 2 << 20;
    if bytes < 2 * HUGE {
        return;
    }
    let (from, to) = (start.next_multiple_of(HUGE), (start + bytes) & !(HUGE - 1));
    if to > from {
        // SAFETY: [from, to) lies inside the vector's allocation, which this process owns;
        // the advice changes how pages are backed, not what they hold. Failure is harmless.
        unsafe {
            libc::madvise(from as *mut libc::c_void, to - from, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn huge_vec_is_an_ordinary_vector() {
        let mut v = super::huge_vec::<u64>(1 << 20);
        assert!(v.capacity() >= 1 << 20 && v.is_empty());
        v.extend(0..1 << 20);
        assert_eq!(v.iter().sum::<u64>(), (1u64 << 20) * ((1 << 20) - 1) / 2);
    }
}
