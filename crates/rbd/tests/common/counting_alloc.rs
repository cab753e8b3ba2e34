//! A global allocator that counts the allocations (`alloc`, `alloc_zeroed`, `realloc`) made by
//! the calling thread inside [`count`], and only those: the test harness's own threads allocate
//! when they like (more so on a loaded machine), and other test functions of the same binary may
//! run meanwhile. Shared by the no-allocation tests of gid-rbd, gid-solve and gid-control
//! (included with `#[path]`); including it installs the allocator for that test binary.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The counting allocator, over the system allocator.
pub struct Counting;

thread_local! {
    /// Whether this thread's allocations are counted now.
    static ON: Cell<bool> = const { Cell::new(false) };
    /// This thread's allocations counted so far.
    static COUNTED: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: a thread being torn down has no thread-locals left; it is not counted.
    if ON.try_with(Cell::get).unwrap_or(false) {
        let _ = COUNTED.try_with(|c| c.set(c.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` and returns how many allocations this thread made in it.
pub fn count<F: FnOnce()>(f: F) -> usize {
    let before = COUNTED.with(Cell::get);
    let was = ON.with(|on| on.replace(true));
    f();
    ON.with(|on| on.set(was));
    COUNTED.with(Cell::get) - before
}

/// Asserts that the counter sees an allocation, so that a zero from [`count`] means something.
pub fn assert_counter_counts() {
    let n = count(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert_eq!(
        n, 1,
        "the counter must see one allocation of a 16-byte vector"
    );
}
