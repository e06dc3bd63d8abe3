//! # looming-core
//!
//! Height and vertical-velocity estimation from optical-flow divergence, and
//! landing control on those estimates, after Ho, de Croon & Chu (IMAV 2016).
//!
//! `no_std` (the default `std` feature only adds `std::error::Error` impls);
//! no heap is needed anywhere in this crate.
//!
//! ## Conventions
//!
//! | quantity | symbol | unit | sign |
//! | --- | --- | --- | --- |
//! | height above the surface | Z | m | > 0 |
//! | vertical velocity dZ/dt | Vz | m/s | < 0 descending |
//! | flow divergence Vz/Z | D | 1/s | < 0 approaching |
//! | vertical acceleration input | μ | m/s² | > 0 up, gravity compensated |
//! | time | t | s | from the data's timestamps |
//!
//! ## Modules
//!
//! - [`estimation`] — the paper's EKF on [Z, Vz] (Eqs. 7–13).
//! - [`filter`] — low-pass and jump-limit filters for the divergence.
//! - [`flight`] — the on-board loop ([`flight::Autopilot`]): one sample
//!   in, one command out; the simulator, the CLI and the bindings run it.
//! - [`control`] — constant-divergence P/PI (Eq. 2) and the linear PI height
//!   controller (Eq. 15).
//! - [`guidance`] — height profiles to track.
//! - [`landing`] — the landing state machine (the paper's strategies).
//! - [`model`] — the vertical double integrator (Eq. 3).
//! - [`oscillation`] — self-induced oscillations: detection, the
//!   critical gain of the loop, and the height it reveals.
//! - [`rng`] — a seeded `no_std` random generator.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

pub mod control;
pub mod estimation;
pub mod filter;
pub mod flight;
pub mod guidance;
pub mod landing;
pub mod model;
pub mod oscillation;
pub mod rng;
