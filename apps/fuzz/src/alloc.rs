//! A counting global allocator: [`System`] underneath, with the bytes currently held and the
//! peak since the last [`Measure::start`] kept in atomics, and a hard cap on what one parse
//! may hold.
//!
//! Install it in a binary (or a test) with
//! `#[global_allocator] static A: fuzz_parsers::alloc::CountingAlloc = CountingAlloc;`;
//! without it [`Measure`] sees nothing and [`installed`] says so.
//!
//! Counts are process-wide (an allocation on a helper thread counts too), so measurements
//! must not overlap: the runner measures one parse at a time.

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicUsize, Ordering::Relaxed};

/// Bytes currently allocated through [`CountingAlloc`].
static CURRENT: AtomicUsize = AtomicUsize::new(0);
/// Largest value of `CURRENT` since the last reset.
static PEAK: AtomicUsize = AtomicUsize::new(0);
/// `CURRENT` may not pass this: requests that would are refused (null). `usize::MAX` when no
/// parse is being measured.
static LIMIT: AtomicUsize = AtomicUsize::new(usize::MAX);
/// Size of the largest refused request since the last reset (0: none).
static REFUSED: AtomicUsize = AtomicUsize::new(0);
/// The cap in force (see [`HARD_CAP`], [`set_hard_cap`]).
static CAP: AtomicUsize = AtomicUsize::new(HARD_CAP);
/// Set by the first allocation through [`CountingAlloc`].
static INSTALLED: AtomicBool = AtomicBool::new(false);
/// What is being parsed, for the message printed when a request is refused (a leaked string,
/// or null).
static CONTEXT: AtomicPtr<String> = AtomicPtr::new(std::ptr::null_mut());

/// The allocator. Zero-sized; see the module documentation.
pub struct CountingAlloc;

impl CountingAlloc {
    /// Counts `size` more bytes, or refuses them when the measured parse would pass its cap.
    fn admit(size: usize) -> bool {
        let now = CURRENT.fetch_add(size, Relaxed).saturating_add(size);
        if now > LIMIT.load(Relaxed) {
            CURRENT.fetch_sub(size, Relaxed);
            REFUSED.fetch_max(size, Relaxed);
            refused_message(size);
            return false;
        }
        PEAK.fetch_max(now, Relaxed);
        true
    }

    fn release(size: usize) {
        CURRENT.fetch_sub(size, Relaxed);
    }
}

/// Says on standard error that a request was refused, and for what: the process may abort
/// right after (`handle_alloc_error`), so this is the last word. Formats into a buffer on the
/// stack: nothing here allocates.
#[inline(never)]
fn refused_message(size: usize) {
    struct Buf {
        bytes: [u8; 1024],
        len: usize,
    }
    impl std::fmt::Write for Buf {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            let room = self.bytes.len() - self.len;
            let n = s.len().min(room);
            self.bytes[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
            self.len += n;
            Ok(())
        }
    }
    let mut buf = Buf {
        bytes: [0; 1024],
        len: 0,
    };
    let context = CONTEXT.load(Relaxed);
    // SAFETY: CONTEXT only ever holds null or a pointer from `Box::leak`, never freed.
    let context = unsafe { context.as_ref() }.map_or("(no parse under way)", |s| s.as_str());
    let _ = std::fmt::Write::write_fmt(
        &mut buf,
        format_args!(
            "fuzz-parsers: FINDING (hard cap): refused a request of {size} bytes, which would \
             take the parse past {} bytes; {context}\n",
            CAP.load(Relaxed)
        ),
    );
    let _ = std::io::stderr().write_all(&buf.bytes[..buf.len]);
}

// SAFETY: every method forwards to `System` with the caller's layout; the counters are
// bookkeeping only.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        INSTALLED.store(true, Relaxed);
        if !Self::admit(layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc(layout);
        if p.is_null() {
            Self::release(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        INSTALLED.store(true, Relaxed);
        if !Self::admit(layout.size()) {
            return std::ptr::null_mut();
        }
        let p = System.alloc_zeroed(layout);
        if p.is_null() {
            Self::release(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        Self::release(layout.size());
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let old = layout.size();
        if new_size > old && !Self::admit(new_size - old) {
            return std::ptr::null_mut();
        }
        let p = System.realloc(ptr, layout, new_size);
        if p.is_null() {
            if new_size > old {
                Self::release(new_size - old);
            }
        } else if new_size < old {
            Self::release(old - new_size);
        }
        p
    }
}

/// The most one parse may hold at once (2 GiB): a request that would take it further is
/// refused. Far above any bound the runner checks, it only keeps a runaway parse from taking
/// the machine's memory; the refusal is printed before the process (usually) aborts.
pub const HARD_CAP: usize = 2 << 30;

/// Sets the hard cap (bytes) for the parses measured from now on: lower, it makes a large
/// allocation stop in `refused_message`, where a debugger can show who asked.
pub fn set_hard_cap(bytes: usize) {
    CAP.store(bytes, Relaxed);
}

/// Whether [`CountingAlloc`] is this process's global allocator (it has served a request).
pub fn installed() -> bool {
    // Make sure at least one allocation went through whatever allocator is installed.
    drop(std::hint::black_box(Box::new(0u8)));
    INSTALLED.load(Relaxed)
}

/// Bytes held now.
pub fn current() -> usize {
    CURRENT.load(Relaxed)
}

/// The measurement of one parse: peak bytes above what was held when it started.
pub struct Measure {
    base: usize,
}

/// What a [`Measure`] saw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Usage {
    /// Peak bytes held during the parse, above what was held before it.
    pub peak: usize,
    /// Size of the largest request refused by the hard cap (0: none).
    pub refused: usize,
}

impl Measure {
    /// Starts measuring; `context` (what is parsed, where the input is saved) is printed
    /// should the hard cap refuse a request.
    pub fn start(context: &'static String) -> Measure {
        CONTEXT.store(context as *const String as *mut String, Relaxed);
        let base = CURRENT.load(Relaxed);
        PEAK.store(base, Relaxed);
        REFUSED.store(0, Relaxed);
        LIMIT.store(base.saturating_add(CAP.load(Relaxed)), Relaxed);
        Measure { base }
    }

    /// Stops measuring.
    pub fn finish(self) -> Usage {
        LIMIT.store(usize::MAX, Relaxed);
        CONTEXT.store(std::ptr::null_mut(), Relaxed);
        Usage {
            peak: PEAK.load(Relaxed).saturating_sub(self.base),
            refused: REFUSED.load(Relaxed),
        }
    }
}

impl Drop for Measure {
    fn drop(&mut self) {
        LIMIT.store(usize::MAX, Relaxed);
    }
}
