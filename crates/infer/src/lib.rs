//! # cooptraj inference engine
//!
//! The exported network on CPU (faer), loading the trainer's `model.safetensors` and
//! `model.json` (SPEC sections 4 and 6). So far it holds the kernel shared with the trainer:
//! [`csr::sum_rows`], the LaneConv aggregation. The network itself lands with the inference
//! issue.

pub mod csr;
pub mod error;

pub use error::{Error, Result};
