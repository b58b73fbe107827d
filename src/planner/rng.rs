//! The planner's random source: the crate's SplitMix64 ([`crate::rng`]).

pub use crate::rng::SplitMix64;
