//! Huge pages for the large tables of one computation.
//!
//! A persistence of 10⁶ edges fills some 60 MB of fresh tables and diagrams, each written
//! once. On 4 KiB pages the kernel's share of that (a fault, a zeroed page and its
//! bookkeeping per page) was a third of the run. On Linux these tables ask for transparent
//! huge pages (`madvise(MADV_HUGEPAGE)`; the system's policy decides, and with `never` nothing
//! changes), which makes it one fault per 2 MiB. Elsewhere the request is a no-op.

/// Below this size a table is not worth the system call.
const WORTH_ASKING: usize = 4 << 20;

/// An empty vector with room for exactly `n` elements, or `None` when that cannot be
/// allocated. Its memory asks for huge pages; a vector that later grows past `n` moves to
/// memory that does not.
pub(crate) fn try_with_capacity<T>(n: usize) -> Option<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).ok()?;
    ask_for_huge_pages(&v);
    Some(v)
}

/// [`try_with_capacity`] for sizes the caller has already bounded (an allocation failure
/// aborts, as `Vec::with_capacity`'s does).
pub(crate) fn with_capacity<T>(n: usize) -> Vec<T> {
    let v = Vec::with_capacity(n);
    ask_for_huge_pages(&v);
    v
}

/// `n` copies of `value` in memory that asked for huge pages.
pub(crate) fn filled<T: Clone>(n: usize, value: T) -> Vec<T> {
    let mut v = with_capacity(n);
    v.resize(n, value);
    v
}

#[cfg(target_os = "linux")]
fn ask_for_huge_pages<T>(v: &Vec<T>) {
    let bytes = v.capacity().saturating_mul(size_of::<T>());
    if bytes < WORTH_ASKING {
        return;
    }
    // SAFETY: sysconf reads a constant of the system.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    let Ok(page) = usize::try_from(page) else {
        return;
    };
    if page == 0 {
        return;
    }
    // The whole pages inside the vector's own allocation.
    let start = v.as_ptr() as usize;
    let first = start.next_multiple_of(page);
    let whole = (start + bytes).saturating_sub(first) / page * page;
    if whole == 0 {
        return;
    }
    // SAFETY: the range lies inside memory this vector owns, and MADV_HUGEPAGE only changes
    // how the kernel backs it, never its contents; a refusal (an older kernel, a policy of
    // `never`) is harmless and ignored.
    unsafe {
        libc::madvise(first as *mut libc::c_void, whole, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn ask_for_huge_pages<T>(_: &Vec<T>) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_hold_what_was_asked() {
        let big: Vec<u64> = filled(3 << 20, 7);
        assert_eq!(big.len(), 3 << 20);
        assert!(big.iter().all(|&x| x == 7));
        let mut v: Vec<(u64, u32)> = try_with_capacity(1 << 20).unwrap();
        assert!(v.capacity() >= 1 << 20 && v.is_empty());
        v.push((1, 2));
        assert_eq!(v, [(1, 2)]);
        assert!(try_with_capacity::<u64>(usize::MAX / 4).is_none());
    }
}
