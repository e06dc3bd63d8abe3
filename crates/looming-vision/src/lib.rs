//! # looming-vision
//!
//! The vision chain of looming: FAST-9 corners, pyramidal Lucas–Kanade
//! tracking, and flow divergence from the change of distances between
//! corner pairs. `no_std` + `alloc`.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

extern crate alloc;
