//! # looming-nostd
//!
//! The proof that looming's vision chain and estimators run with no `std`
//! at all: a `#![no_std]` static library linking `looming-core` and
//! `looming-vision` (both without their `std` feature) with
//!
//! - its own fixed-size allocator ([`arena::Arena`], a bump allocator over
//!   a static byte array, the `#[global_allocator]`),
//! - its own `#[panic_handler]` (the code panics only on a bug; the handler
//!   spins, so that a watchdog can reset the vehicle),
//! - and `panic = "abort"` (its own workspace, see `Cargo.toml`).
//!
//! If anything in the dependency graph linked `std`, `std`'s panic handler
//! and this one would both be defined: the build fails with a duplicate
//! lang item (`panic_impl`). Building this crate is therefore the check.
//!
//! It exports C functions (declared in `harness.c`): [`looming_nostd_demo`]
//! runs the default [`Pipeline`](looming_vision::Pipeline) on a
//! procedurally generated frame pair (a 1 % expansion in 1/30 s, true
//! divergence −0.3 1/s) and one update of the paper's EKF with the result;
//! [`looming_nostd_prepare`] and [`looming_nostd_second_frame`] split it so
//! that one pipeline frame can be measured alone;
//! [`looming_nostd_heap_high_water`] reports the arena's high-water mark.
//! `harness.c` links it into a C program, runs it on a thread whose stack
//! it painted, and reports the heap and stack used.
//!
//! Units: divergence in 1/s (< 0 approaching), velocity in m/s (< 0
//! descending), time in s.
// `cargo test` builds the crate with std's test harness (unit tests of the
// arena); the library itself is `no_std`, with its allocator and panic
// handler.
#![cfg_attr(not(test), no_std)]

extern crate alloc;

pub mod arena;
mod demo;

pub use demo::{
    LOOMING_NOSTD_BUSY, LOOMING_NOSTD_EKF_FAILED, LOOMING_NOSTD_NOT_MEASURED,
    LOOMING_NOSTD_NOT_PREPARED, LOOMING_NOSTD_OK, LOOMING_NOSTD_OUT_OF_MEMORY,
    LOOMING_NOSTD_VISION_FAILED, looming_nostd_arena_capacity, looming_nostd_demo,
    looming_nostd_heap_high_water, looming_nostd_prepare, looming_nostd_second_frame,
};

/// The allocator of the whole library: 8 MiB of static memory (in `.bss`,
/// not in the library file), enough for a 640×480 pipeline.
#[cfg_attr(not(test), global_allocator)]
static ARENA: arena::Arena<{ 8 << 20 }> = arena::Arena::new();

/// On a panic (a bug: the library does not panic on any input), spin
/// forever: no unwinding, no output device assumed.
#[cfg(not(test))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
