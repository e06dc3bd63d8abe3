//! # looming-ffi
//!
//! The C API of looming: the per-frame vision [`Pipeline`](looming_vision::Pipeline)
//! and the paper's EKF ([`DivergenceEkf`](looming_core::estimation::DivergenceEkf))
//! behind opaque handles, for autopilots written in C and C++. The header
//! `include/looming.h` is generated from this crate by cbindgen (see
//! `build.rs`); the library builds as `liblooming_ffi.a` and
//! `liblooming_ffi.so`.
//!
//! Conventions are the project's: height `Z` in m (> 0), vertical velocity
//! `Vz` in m/s (< 0 descending), divergence `D = Vz/Z` in 1/s (< 0
//! approaching), acceleration in m/s² (> 0 up, gravity compensated), times
//! in s from the data's own clock. A missing value is NaN.
//!
//! ## Rules of the boundary
//!
//! - Every handle comes from a `_new` function and goes back to its
//!   `_free` function exactly once; `_free(NULL)` does nothing.
//! - Every other function returns an `int` status: [`LOOMING_OK`] (0) or a
//!   negative code (see [`status`]); [`looming_status_message`] names it.
//!   Output structs are written only on success.
//! - No panic crosses the boundary: each body runs under
//!   [`std::panic::catch_unwind`] and a panic becomes
//!   [`LOOMING_ERR_PANIC`]; the handle it happened in is then poisoned
//!   (every later call on it returns [`LOOMING_ERR_PANIC`]) and should be
//!   freed. The library code itself panics only on a bug, so a build with
//!   `panic = "abort"` behaves the same on every input.
//! - A handle is not thread-safe: use one from one thread at a time.
//!
//! # Examples
//!
//! ```
//! use looming_ffi::*;
//! use looming_vision::synthetic::{Texture, render};
//!
//! let texture = Texture::new(7);
//! // SAFETY (whole example): the handle comes from `looming_pipeline_new`
//! // and is freed once; `pixels` holds `height` rows of `width` bytes.
//! unsafe {
//!     let pipeline = looming_pipeline_new();
//!     assert!(!pipeline.is_null());
//!     let mut out = LoomingMeasurement::default();
//!     for k in 0..3 {
//!         let frame = render(&texture, 160, 120, 1.0 + 0.01 * f64::from(k), [0.0, 0.0]);
//!         let pixels = frame.as_slice();
//!         let status = looming_pipeline_process(
//!             pipeline, pixels.as_ptr(), 160, 120, 160, 0.05 * f64::from(k), &mut out,
//!         );
//!         assert_eq!(status, LOOMING_OK);
//!     }
//!     assert_eq!(out.quality, LOOMING_QUALITY_GOOD);
//!     assert!(out.divergence_per_s < 0.0); // approaching
//!     looming_pipeline_free(pipeline);
//!
//!     // The paper's EKF, one row of `looming estimate --filter ekf` per step.
//!     let ekf = looming_ekf_new(std::ptr::null(), 2.0, 0.0, 4.0, 1.0);
//!     assert!(!ekf.is_null());
//!     let mut estimate = LoomingEkfEstimate::default();
//!     assert_eq!(looming_ekf_step(ekf, 0.0, 0.0, -0.1, &mut estimate), LOOMING_OK);
//!     assert_eq!(looming_ekf_step(ekf, 0.1, 0.0, f64::NAN, &mut estimate), LOOMING_OK);
//!     assert!(estimate.innovation_per_s.is_nan()); // predicted only
//!     let late = looming_ekf_step(ekf, 0.1, 0.0, -0.1, &mut estimate);
//!     assert_eq!(late, LOOMING_ERR_NON_INCREASING_TIME);
//!     looming_ekf_free(ekf);
//! }
//! ```
// This crate is the one place in the workspace with `unsafe`: a C API
// dereferences the raw pointers it is given. Every unsafe block states why
// it is sound in a `// SAFETY:` comment (enforced below).
#![allow(unsafe_code)]
#![deny(clippy::undocumented_unsafe_blocks, unsafe_op_in_unsafe_fn)]
#![deny(missing_docs)]

mod autopilot;
mod ekf;
mod guard;
mod pipeline;
pub mod status;
mod version;

pub use autopilot::{
    LOOMING_PHASE_CONSTANT_DIVERGENCE, LOOMING_PHASE_EXCITATION, LOOMING_PHASE_GAIN_RAMP,
    LOOMING_PHASE_HOVER, LOOMING_PHASE_TOUCHDOWN, LOOMING_PHASE_TRACK_PROFILE,
    LOOMING_STRATEGY_CONSTANT_DIVERGENCE, LOOMING_STRATEGY_DIVERGENCE_START,
    LOOMING_STRATEGY_EXCITATION_START, LoomingAutopilot, LoomingAutopilotConfig, LoomingCommand,
    looming_autopilot_config_default, looming_autopilot_free, looming_autopilot_new,
    looming_autopilot_on_sample,
};
pub use ekf::{
    LoomingEkf, LoomingEkfConfig, LoomingEkfEstimate, looming_ekf_config_default, looming_ekf_free,
    looming_ekf_new, looming_ekf_step,
};
pub use pipeline::{
    LOOMING_QUALITY_ESTIMATE_FAILED, LOOMING_QUALITY_FIRST_FRAME, LOOMING_QUALITY_GOOD,
    LOOMING_QUALITY_TEXTURELESS, LOOMING_QUALITY_TOO_FEW_CORNERS,
    LOOMING_QUALITY_TOO_FEW_GRAY_LEVELS, LOOMING_QUALITY_TOO_FEW_TRACKS, LoomingMeasurement,
    LoomingPipeline, looming_pipeline_free, looming_pipeline_new, looming_pipeline_process,
    looming_pipeline_reset,
};
pub use status::{
    LOOMING_ERR_BAD_FRAME, LOOMING_ERR_ESTIMATE_DIVERGED, LOOMING_ERR_INVALID_ARGUMENT,
    LOOMING_ERR_NON_INCREASING_TIME, LOOMING_ERR_NULL_POINTER, LOOMING_ERR_PANIC, LOOMING_OK,
    looming_status_message,
};
pub use version::looming_version;
