//! # looming-vision
//!
//! The vision chain of looming: FAST-9 corners, pyramidal Lucas–Kanade
//! tracking, and flow divergence from the change of distances between
//! corner pairs. `no_std` + `alloc`.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

extern crate alloc;

pub mod divergence;
mod error;
pub mod fast;
mod image;
pub mod lk;
mod pipeline;
pub mod pyramid;
pub mod synthetic;

pub use divergence::{
    DivergenceEstimate, DivergenceEstimator, DivergenceMethod, FlowField, FlowFit, FlowFitConfig,
    PairSampling, PairsConfig, PairsMean, RobustConfig, RobustPairs, RobustStatistic,
};
pub use error::VisionError;
pub use fast::{AdaptiveThreshold, Corner, FastConfig, FastDetector};
pub use image::{GrayBuffer, GrayImage};
pub use lk::{LkConfig, LkTracker, Track, TrackStatus};
pub use pipeline::{Measurement, Pipeline, PipelineConfig, Quality};
pub use pyramid::Pyramid;
