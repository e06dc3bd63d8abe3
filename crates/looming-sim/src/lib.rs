//! # looming-sim
//!
//! Closed-loop simulation of vertical landings on flow divergence.
#![deny(missing_docs)]
