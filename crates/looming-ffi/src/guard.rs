//! The panic firewall: every extern body runs through [`guarded`].
//!
//! A panic in the library is a bug, but unwinding into C is undefined
//! behaviour, so each body runs under [`std::panic::catch_unwind`]; a
//! caught panic becomes [`LOOMING_ERR_PANIC`] and poisons the handle it
//! ran on (its state may be half-updated). With `panic = "abort"` nothing
//! is caught, and the library relies on never panicking.

use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::status::LOOMING_ERR_PANIC;

/// Runs `body`, turning a panic into [`LOOMING_ERR_PANIC`] and setting
/// `*poisoned`. A handle already poisoned is not run again.
pub(crate) fn guarded(poisoned: &mut bool, body: impl FnOnce() -> i32) -> i32 {
    if *poisoned {
        return LOOMING_ERR_PANIC;
    }
    // Unwind safety: on a panic the handle is poisoned and never used
    // again, so no broken invariant can be observed.
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(status) => status,
        Err(_) => {
            *poisoned = true;
            LOOMING_ERR_PANIC
        }
    }
}

/// Runs a constructor, turning a panic into `None`.
pub(crate) fn guarded_new<T>(body: impl FnOnce() -> Option<T>) -> Option<T> {
    catch_unwind(AssertUnwindSafe(body)).ok().flatten()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::panic)]
    fn a_panic_becomes_a_status_and_poisons() {
        let mut poisoned = false;
        assert_eq!(guarded(&mut poisoned, || 0), 0);
        assert!(!poisoned);
        assert_eq!(guarded(&mut poisoned, || panic!("bug")), LOOMING_ERR_PANIC);
        assert!(poisoned);
        // Poisoned: the body does not run any more.
        assert_eq!(guarded(&mut poisoned, || 0), LOOMING_ERR_PANIC);
        assert_eq!(guarded_new(|| -> Option<u8> { panic!("bug") }), None);
        assert_eq!(guarded_new(|| Some(3)), Some(3));
    }
}
