//! The heap the whole process has in use, and the memory budget that every
//! decision shares (`--max-memory`).
//!
//! The binary installs [`Counting`] over its allocator; decisions check
//! [`over_budget`] where they already check their deadline (every automaton
//! state, every 4,096 BDD nodes), so the budget is one number for all jobs
//! and for the engine that lost a race, not a ceiling per decision. Without
//! [`Counting`] installed (the library in a test), nothing is counted and no
//! budget is ever reached.

use std::alloc::{GlobalAlloc, Layout};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Bytes allocated and not yet freed, through [`Counting`].
static IN_USE: AtomicUsize = AtomicUsize::new(0);

/// The budget in bytes (`usize::MAX`: none).
static BUDGET: AtomicUsize = AtomicUsize::new(usize::MAX);

/// A global allocator that counts the bytes in use, over `A`.
pub struct Counting<A>(pub A);

/// How far a thread's own count may drift before it is added to
/// [`IN_USE`]: one shared counter updated at every allocation made the
/// 500-tree repository's cold check 30 % slower on two threads (its cache
/// line moving between cores); batched, the budget is exact to within this
/// much per thread.
const BATCH: isize = 1 << 20;

thread_local! {
    /// Bytes this thread allocated minus freed, not yet in [`IN_USE`].
    static PENDING: std::cell::Cell<isize> = const { std::cell::Cell::new(0) };
}

/// Count `delta` bytes on this thread, flushing to [`IN_USE`] in batches.
fn count(delta: isize) {
    // (`try_with`: a thread being torn down counts directly.)
    let flushed = PENDING.try_with(|p| {
        let v = p.get() + delta;
        if v.abs() >= BATCH {
            p.set(0);
            v
        } else {
            p.set(v);
            0
        }
    });
    let v = flushed.unwrap_or(delta);
    if v > 0 {
        IN_USE.fetch_add(v as usize, Ordering::Relaxed);
    } else if v < 0 {
        // (Freed on another thread than allocated: the shared count may
        // dip below this thread's share, never below zero.)
        let _ = IN_USE.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |u| {
            Some(u.saturating_sub(v.unsigned_abs()))
        });
    }
}

// SAFETY: every call is forwarded to `A` unchanged; the counter is only
// arithmetic on the sizes of successful calls.
unsafe impl<A: GlobalAlloc> GlobalAlloc for Counting<A> {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded with the caller's guarantees.
        let p = unsafe { self.0.alloc(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded with the caller's guarantees.
        let p = unsafe { self.0.alloc_zeroed(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { self.0.dealloc(ptr, layout) };
        count(-(layout.size() as isize));
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: forwarded with the caller's guarantees.
        let p = unsafe { self.0.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            count(new_size as isize - layout.size() as isize);
        }
        p
    }
}

/// Bytes in use now (0 without [`Counting`]).
pub fn in_use() -> usize {
    IN_USE.load(Ordering::Relaxed)
}

/// Set the process-wide budget in bytes (`None`: no budget).
pub fn set_budget(bytes: Option<usize>) {
    BUDGET.store(bytes.unwrap_or(usize::MAX), Ordering::Relaxed);
}

/// The budget, when one is set and the heap in use has passed it.
pub fn over_budget() -> Option<usize> {
    let budget = BUDGET.load(Ordering::Relaxed);
    (budget != usize::MAX && in_use() > budget).then_some(budget)
}

thread_local! {
    /// The budget, if an allocation on this thread found it passed since the
    /// last [`take_trip`].
    static TRIPPED: std::cell::Cell<Option<usize>> = const { std::cell::Cell::new(None) };
}

/// Record on this thread that its work stopped at the budget `bytes`.
pub fn note_trip(bytes: usize) {
    TRIPPED.with(|t| t.set(Some(bytes)));
}

/// Whether this thread's work stopped at the budget since the last call
/// (and which), clearing it.
pub fn take_trip() -> Option<usize> {
    TRIPPED.with(|t| t.take())
}

/// A byte count in MiB, rounded down, for messages.
pub fn mib(bytes: usize) -> usize {
    bytes >> 20
}
