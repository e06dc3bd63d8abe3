//! # looming-vision
//!
//! The vision chain of looming: from 8-bit gray frames of a downward camera
//! to the optical-flow divergence `D = Vz / Z` (1/s, negative when
//! approaching), after Ho, de Croon & Chu (IMAV 2016), Section 3.2.
//! `no_std` + `alloc` (the default `std` feature adds `std::error::Error`).
//!
//! ```text
//! frame ─┬─▶ FastDetector (adaptive threshold) ─────────────▶ corners
//!        │                                                     │ (next frame)
//!        └─▶ presmoothing ─▶ Pyramid ─▶ LkTracker (forward–backward) ◀─┘
//!                                          │ tracks
//!                                          ▼
//!          derotation (process_rotated: CameraModel + FrameRotation →
//!                      virtual level pinhole camera, per track)
//!                                          │
//!                                          ▼
//!            DivergenceEstimator ─▶ consistency (track consensus,
//!                                   history gate) ─▶ Measurement (raw D, σ̂)
//! ```
//!
//! The pipeline returns the raw divergence of each frame pair: low-pass
//! filtering, outlier gating and the estimator belong to the caller's loop.
//! Every config type validates on construction (a
//! [`VisionError::InvalidConfig`] names the setting, nothing is clamped);
//! with the `serde` feature they all derive `Serialize` / `Deserialize`
//! (unknown fields refused, missing ones defaulted).
//!
//! - [`GrayImage`] / [`GrayBuffer`] — borrowed view and owned buffer.
//! - [`pyramid`] — Gaussian pyramid (`[1 4 6 4 1]/16`, OpenCV's `pyrDown`),
//!   on the frame [`smoothing`] pre-smoothed against the interpolation bias.
//! - [`fast`] — FAST-9 with score, 3×3 suppression, spread selection and an
//!   adaptive threshold.
//! - [`lk`] — pyramidal Lucas–Kanade (Bouguet) in fixed point, tracking
//!   windows that leave the image, with a forward–backward check.
//! - [`divergence`] — Eq. 14 (pair mean), its robust median / trimmed mean
//!   (the default), and a RANSAC affine flow fit; the pair ratio as Eq. 14
//!   or the exact log ratio ([`RatioForm`]).
//! - [`consistency`] — track consensus on the pairs' distance ratios, the
//!   recent-history gate and the predicted standard error of `D`.
//! - [`CameraModel`] — pinhole intrinsics with radial distortion;
//!   [`Rotation3`] / [`FrameRotation`] — attitude and inter-frame rotation
//!   (axes and signs in their docs); [`derotation`] — per-vector
//!   derotation and tilt correction onto a virtual level camera.
//! - [`Pipeline`] — the per-frame driver owning every buffer: no heap
//!   allocation per frame once warm.
//! - [`synthetic`] — procedural textures and exact synthetic frames for
//!   tests, benchmarks and examples.
//!
//! Positions are in pixels with `(0, 0)` the centre of the top-left pixel,
//! `x` right, `y` down; times in seconds from the frames' own timestamps.
//!
//! # Examples
//!
//! ```
//! use looming_vision::synthetic::{Texture, render};
//! use looming_vision::{Pipeline, PipelineConfig, Quality};
//!
//! let texture = Texture::new(3);
//! let mut pipeline = Pipeline::new(PipelineConfig::default())?;
//! // Approach: each frame the ground looks 1 % larger (Z_prev / Z_curr = 1.01).
//! let mut scale = 1.0;
//! for k in 0..5 {
//!     let frame = render(&texture, 160, 120, scale, [0.0, 0.0]);
//!     let m = pipeline.process(frame.view(), 0.05 * k as f64)?;
//!     if k > 0 {
//!         assert_eq!(m.quality, Quality::Good);
//!         let d = m.divergence_per_s.ok_or("no divergence")?;
//!         assert!((d - (1.0 - 1.01) / 0.05).abs() < 0.02); // −0.2 /s
//!     }
//!     scale *= 1.01;
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

extern crate alloc;

pub mod camera;
pub mod consistency;
pub mod derotation;
pub mod divergence;
mod error;
pub mod fast;
pub mod gray_levels;
mod image;
pub mod lk;
pub mod motion;
mod pipeline;
pub mod pyramid;
pub mod rng;
pub mod smoothing;
pub mod synthetic;

pub use camera::CameraModel;
pub use consistency::{Consistency, ConsistencyConfig};
pub use divergence::{
    DivergenceEstimate, DivergenceEstimator, DivergenceMethod, FlowField, FlowFit, FlowFitConfig,
    PairSampling, PairsConfig, PairsMean, RatioForm, RobustConfig, RobustPairs, RobustStatistic,
};
pub use error::VisionError;
pub use fast::{AdaptiveThreshold, Corner, FastConfig, FastDetector};
pub use image::{GrayBuffer, GrayImage};
pub use lk::{LkConfig, LkTracker, Track, TrackStatus};
pub use motion::{FrameRotation, Rotation3};
pub use pipeline::{Measurement, Pipeline, PipelineConfig, Quality};
pub use pyramid::Pyramid;
pub use smoothing::Presmoothing;
