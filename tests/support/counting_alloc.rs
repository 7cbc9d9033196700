//! The counting global allocator of the zero-allocation tests, one copy for every crate's
//! (`#[path = ".../tests/support/counting_alloc.rs"] mod counting_alloc;`). Only allocations of
//! threads that set [`TRACKED`] are counted (not the test harness's).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Allocations (alloc, alloc_zeroed, realloc) of tracked threads so far.
pub static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread's allocations are counted.
    pub static TRACKED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if TRACKED.try_with(Cell::get).unwrap_or(false) {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
    }
}

/// The system allocator, counting.
pub struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations of this thread during `f`.
#[allow(dead_code)] // not every test binary counts through it
pub fn allocations(f: impl FnOnce()) -> usize {
    TRACKED.with(|t| t.set(true));
    let before = ALLOCS.load(Ordering::SeqCst);
    f();
    let n = ALLOCS.load(Ordering::SeqCst) - before;
    TRACKED.with(|t| t.set(false));
    n
}
