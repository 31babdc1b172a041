//! A counting global allocator for the tests that check "no allocation in the control
//! loop": it counts the allocations made on the calling thread while [`allocations`] runs
//! its closure. Shared by `cc-dmp/tests/no_allocation.rs` and
//! `controllers/tests/no_allocation.rs` (included by path).

// The counting allocator is the only `unsafe` outside control-loop's FFI module.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to the system allocator; the counter only reads and
// writes thread-local cells, which never allocate.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(std::cell::Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        // SAFETY: forwards the caller's layout unchanged to the system allocator, whose
        // contract is the one GlobalAlloc::alloc promises the caller.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` above (i.e. from System) with this `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Number of allocations `f` makes on this thread.
pub fn allocations(mut f: impl FnMut()) -> usize {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    COUNT.with(std::cell::Cell::get)
}
