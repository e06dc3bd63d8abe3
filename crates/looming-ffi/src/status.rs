//! Status codes: what every function of the C API returns.
//!
//! `0` is success; every error is negative, so `if (status < 0)` catches
//! them all. `looming_status_message` gives a one-line English text for
//! any value (an unknown value gets "unknown status").

use core::ffi::c_char;

/// Success.
pub const LOOMING_OK: i32 = 0;
/// A required pointer argument (handle, pixels or output) was NULL.
pub const LOOMING_ERR_NULL_POINTER: i32 = -1;
/// An argument is out of its domain: a NaN or infinite time, acceleration
/// or measurement, an invalid filter setting.
pub const LOOMING_ERR_INVALID_ARGUMENT: i32 = -2;
/// The frame is unusable: a zero width or height, a stride below the
/// width, a size that overflows, or a size that differs from the previous
/// frame's (call `looming_pipeline_reset` to start a new sequence).
pub const LOOMING_ERR_BAD_FRAME: i32 = -3;
/// The time stamp is not later than the previous call's.
pub const LOOMING_ERR_NON_INCREASING_TIME: i32 = -4;
/// The estimator refused the step because its estimate became unusable: a
/// height at or below zero (where `D = Vz/Z` is undefined; configure a
/// height floor to clamp instead) or a covariance that is no longer
/// positive definite. The filter is unchanged; re-initialise it.
pub const LOOMING_ERR_ESTIMATE_DIVERGED: i32 = -5;
/// An internal error (a bug): a panic was caught at the boundary. The
/// handle is poisoned; free it.
pub const LOOMING_ERR_PANIC: i32 = -6;

/// A static, NUL-terminated English message for `status` (never NULL,
/// never to be freed).
#[unsafe(no_mangle)]
pub extern "C" fn looming_status_message(status: i32) -> *const c_char {
    message(status).as_ptr()
}

/// The message of `status` as a C string.
fn message(status: i32) -> &'static core::ffi::CStr {
    match status {
        LOOMING_OK => c"ok",
        LOOMING_ERR_NULL_POINTER => c"null pointer argument",
        LOOMING_ERR_INVALID_ARGUMENT => c"invalid argument (NaN, infinite or out of range)",
        LOOMING_ERR_BAD_FRAME => c"bad frame (zero size, stride below width, or size changed)",
        LOOMING_ERR_NON_INCREASING_TIME => c"time does not increase",
        LOOMING_ERR_ESTIMATE_DIVERGED => {
            c"estimate diverged (height not positive or covariance not positive definite)"
        }
        LOOMING_ERR_PANIC => c"internal error (panic caught; free the handle)",
        _ => c"unknown status",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_has_its_own_message() {
        let codes = [
            LOOMING_OK,
            LOOMING_ERR_NULL_POINTER,
            LOOMING_ERR_INVALID_ARGUMENT,
            LOOMING_ERR_BAD_FRAME,
            LOOMING_ERR_NON_INCREASING_TIME,
            LOOMING_ERR_ESTIMATE_DIVERGED,
            LOOMING_ERR_PANIC,
        ];
        let unknown = message(1);
        for (i, &a) in codes.iter().enumerate() {
            assert_ne!(message(a), unknown, "{a}");
            for &b in &codes[i + 1..] {
                assert_ne!(message(a), message(b), "{a} {b}");
            }
        }
        assert_eq!(message(-1000), unknown);
        // SAFETY: the returned pointer is a static NUL-terminated string.
        let text =
            unsafe { core::ffi::CStr::from_ptr(looming_status_message(LOOMING_ERR_NULL_POINTER)) };
        assert_eq!(text.to_str(), Ok("null pointer argument"));
    }
}
