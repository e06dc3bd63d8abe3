//! A fixed-size bump allocator over a static byte array.
//!
//! Allocations are carved from the front of `N` bytes, each at the next
//! offset aligned for it. Freeing the most recent allocation (the top)
//! gives its bytes back, and growing the top reallocates in place, so that
//! the usual pattern of a growing `Vec` does not waste the arena; any other
//! free only ends that block's use. [`Arena::reset`] starts over when the
//! caller knows nothing allocated is alive. The high-water mark (the
//! largest offset ever reached, bytes) bounds the peak of live memory from
//! above.
//!
//! Thread-safe through one atomic offset (compare-and-swap), no locks.

use core::alloc::{GlobalAlloc, Layout};
use core::cell::UnsafeCell;
use core::ptr;
use core::sync::atomic::{AtomicUsize, Ordering};

/// `N` bytes of static memory handed out front to back.
#[repr(C, align(64))]
pub struct Arena<const N: usize> {
    memory: UnsafeCell<[u8; N]>,
    /// Offset of the first free byte.
    next: AtomicUsize,
    /// Largest `next` ever reached since the last reset.
    high_water: AtomicUsize,
}

// SAFETY: the bytes of `memory` are only reached through pointers handed
// out by `alloc`, whose ranges never overlap while alive: every change of
// `next` is one compare-and-swap, so two threads cannot be given the same
// bytes.
unsafe impl<const N: usize> Sync for Arena<N> {}

impl<const N: usize> Default for Arena<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Arena<N> {
    /// An empty arena.
    pub const fn new() -> Self {
        Self {
            memory: UnsafeCell::new([0; N]),
            next: AtomicUsize::new(0),
            high_water: AtomicUsize::new(0),
        }
    }

    /// Capacity in bytes.
    pub const fn capacity(&self) -> usize {
        N
    }

    /// The largest number of bytes in use at any time since the last
    /// [`Arena::reset`] (alignment padding and freed inner blocks
    /// included).
    pub fn high_water(&self) -> usize {
        self.high_water.load(Ordering::Relaxed)
    }

    /// Bytes in use now (up to the top block).
    pub fn in_use(&self) -> usize {
        self.next.load(Ordering::Relaxed)
    }

    /// Forgets every allocation and the high-water mark.
    ///
    /// # Safety
    ///
    /// No block allocated from this arena may be used after the call.
    pub unsafe fn reset(&self) {
        self.next.store(0, Ordering::Release);
        self.high_water.store(0, Ordering::Relaxed);
    }

    fn base(&self) -> usize {
        self.memory.get() as usize
    }
}

// SAFETY: `alloc` returns null or a block of `layout.size()` bytes at an
// address aligned to `layout.align()` inside `memory`, disjoint from every
// other live block (the offset only moves past it, or back over the top
// block when that one is freed); `dealloc` and `realloc` keep that.
unsafe impl<const N: usize> GlobalAlloc for Arena<N> {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let base = self.base();
        let mut current = self.next.load(Ordering::Relaxed);
        loop {
            // Align the absolute address, not the offset.
            let Some(start) = (base + current)
                .checked_next_multiple_of(layout.align())
                .map(|address| address - base)
            else {
                return ptr::null_mut();
            };
            let Some(end) = start.checked_add(layout.size()).filter(|&end| end <= N) else {
                return ptr::null_mut();
            };
            match self
                .next
                .compare_exchange_weak(current, end, Ordering::AcqRel, Ordering::Relaxed)
            {
                Ok(_) => {
                    self.high_water.fetch_max(end, Ordering::Relaxed);
                    // In bounds: `end ≤ N`. The pointer is derived from the
                    // cell's, so it keeps its provenance.
                    return self.memory.get().cast::<u8>().wrapping_add(start);
                }
                Err(actual) => current = actual,
            }
        }
    }

    unsafe fn dealloc(&self, block: *mut u8, layout: Layout) {
        let start = block as usize - self.base();
        // Only the top block gives its bytes back; if another allocation
        // came after it, the exchange fails and nothing changes.
        let _ = self.next.compare_exchange(
            start + layout.size(),
            start,
            Ordering::AcqRel,
            Ordering::Relaxed,
        );
    }

    unsafe fn realloc(&self, block: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let start = block as usize - self.base();
        let old_end = start + layout.size();
        // The top block grows (or shrinks) in place when it fits.
        if let Some(new_end) = start.checked_add(new_size).filter(|&end| end <= N)
            && self
                .next
                .compare_exchange(old_end, new_end, Ordering::AcqRel, Ordering::Relaxed)
                .is_ok()
        {
            self.high_water.fetch_max(new_end, Ordering::Relaxed);
            return block;
        }
        let Ok(new_layout) = Layout::from_size_align(new_size, layout.align()) else {
            return ptr::null_mut();
        };
        // SAFETY: `new_layout` has a non-zero size (`realloc`'s contract)
        // and a valid alignment.
        let moved = unsafe { self.alloc(new_layout) };
        if !moved.is_null() {
            // SAFETY: both blocks are live, distinct (the new one was
            // carved after the old one) and at least `min(old, new)` long.
            unsafe { ptr::copy_nonoverlapping(block, moved, layout.size().min(new_size)) };
            // SAFETY: `block` was allocated here with `layout`.
            unsafe { self.dealloc(block, layout) };
        }
        moved
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(size: usize, align: usize) -> Layout {
        Layout::from_size_align(size, align).unwrap_or_else(|_| unreachable!())
    }

    #[test]
    fn blocks_are_aligned_disjoint_and_bounded() {
        let arena = Arena::<1024>::new();
        let base = arena.base();
        // SAFETY: allocation has no precondition beyond a non-zero size;
        // the blocks are only compared, never dereferenced.
        let (a, b, c) = unsafe {
            (
                arena.alloc(layout(3, 1)),
                arena.alloc(layout(8, 8)),
                arena.alloc(layout(16, 64)),
            )
        };
        assert_eq!(a as usize, base);
        assert_eq!(b as usize % 8, 0);
        assert!(b as usize >= a as usize + 3);
        assert_eq!(c as usize % 64, 0);
        assert!(c as usize >= b as usize + 8);
        assert_eq!(arena.in_use(), c as usize + 16 - base);
        // Too large: null, nothing changes.
        let used = arena.in_use();
        // SAFETY: as above.
        let too_large = unsafe { arena.alloc(layout(1024, 1)) };
        assert!(too_large.is_null());
        assert_eq!(arena.in_use(), used);
        assert_eq!(arena.high_water(), used);
    }

    #[test]
    fn the_top_block_is_given_back_and_grows_in_place() {
        let arena = Arena::<256>::new();
        // SAFETY: every block is passed back with the layout it has now,
        // and read or written only within its size while alive; nothing is
        // used after the reset.
        unsafe {
            let a = arena.alloc(layout(16, 8));
            let b = arena.alloc(layout(16, 8));
            let grown = arena.realloc(b, layout(16, 8), 64);
            assert_eq!(grown, b); // the top grows in place
            assert_eq!(arena.in_use(), b as usize + 64 - arena.base());
            a.write(7);
            let moved = arena.realloc(a, layout(16, 8), 32); // not the top: moves
            assert_ne!(moved, a);
            assert_eq!(moved.read(), 7);
            arena.dealloc(moved, layout(32, 8)); // the top again: given back
            assert_eq!(arena.in_use(), b as usize + 64 - arena.base());
            arena.dealloc(b, layout(64, 8));
            assert_eq!(arena.in_use(), b as usize - arena.base());
            let high = arena.high_water();
            assert!(high >= 16 + 64 + 32);
            arena.reset();
            assert_eq!((arena.in_use(), arena.high_water()), (0, 0));
        }
    }
}
