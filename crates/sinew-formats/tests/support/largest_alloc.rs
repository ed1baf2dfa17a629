//! A global allocator that records the largest single request made by the calling thread,
//! for tests that check a malformed file cannot make a reader allocate much more than the
//! file's size. Per thread: tests run in parallel threads of one binary, and another test's
//! allocations must not count against this one.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Forwards to the system allocator; remembers each thread's largest request since [`reset`].
pub struct Largest;

thread_local! {
    // `const` and without a destructor: usable from inside the allocator.
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn record(size: usize) {
    let _ = LARGEST.try_with(|c| c.set(c.get().max(size)));
}

/// Forgets this thread's requests so far.
pub fn reset() {
    LARGEST.with(|c| c.set(0));
}

/// This thread's largest request since the last [`reset`], in bytes.
pub fn largest() -> usize {
    LARGEST.with(Cell::get)
}

// SAFETY: forwards to the system allocator; only records the largest request.
unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Another thread's allocation, made between [`reset`] and [`largest`], is not counted (the
/// check that made CI flaky when the record was one global).
pub fn other_threads_do_not_count() {
    reset();
    std::thread::spawn(|| std::hint::black_box(vec![1u8; 64 << 20]).len())
        .join()
        .unwrap();
    let seen = largest();
    assert!(seen < 1 << 20, "another thread's 64 MiB counted: {seen}");
    let v = std::hint::black_box(vec![1u8; 3 << 20]);
    assert!(largest() >= v.len(), "this thread's 3 MiB not counted");
}
