//! # drilltwin-shared
//!
//! The types that cross a boundary between the drilltwin kernel and host: the configuration
//! schema ([`config`]), the fixed-size wire payloads ([`wire`]) and the single place where
//! oilfield units are converted to SI ([`units`]).
//!
//! `no_std`, no allocation: configuration lists are `heapless` vectors of fixed capacity, so the
//! same type is parsed from TOML by the host and decoded from a postcard blob by a kernel process
//! or an MCU.
#![no_std]
#![deny(missing_docs)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod config;
pub mod units;
pub mod wire;

pub use config::{Config, ConfigError};
pub use wire::{
    Channels, Estimate, EstimatorFlags, Health, Interpolation, SurfaceInput, SurfaceSample,
};
