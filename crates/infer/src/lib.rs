//! # cooptraj inference engine
//!
//! The exported network on CPU (faer), loading the trainer's `model.safetensors` and
//! `model.json` (SPEC sections 4 and 6). So far it holds:
//!
//! - [`export::Export`]: an export opened and checked against the architecture it declares,
//!   the weights memory-mapped ([`architecture::Architecture::expected_tensors`] derives every
//!   tensor name and shape from SPEC section 4);
//! - [`csr::sum_rows`]: the LaneConv aggregation, shared with the trainer's fast LaneConv;
//! - [`tcn::Tcn`]: the actor TCN in faer (matmul over shifted windows), equal to PyTorch within
//!   1e-4 relative (`tests/tcn_parity.rs`);
//! - [`encoder::NodeEncoder`] and [`lane_conv::LaneConvBlock`] (on [`dense`] layers), equal to
//!   PyTorch within 1e-4 relative on a real scene's lanes (`tests/lanes_parity.rs`).
//!
//! The rest of the forward pass lands with the inference issue.
//!
//! ```no_run
//! let export = infer::export::Export::open("models/small-synth-v2")?;
//! let w = export.tensor("head.0.weight")?;
//! assert_eq!(w.len(), export.architecture.head_width * export.architecture.d);
//! # Ok::<(), infer::Error>(())
//! ```

pub mod architecture;
pub mod csr;
pub mod dense;
pub mod encoder;
pub mod error;
pub mod export;
pub mod fusion;
pub mod lane_conv;
pub mod metrics;
pub mod model;
pub mod prediction;
pub mod profile;
pub mod tcn;
pub mod weights;
pub mod write_export;

pub use error::{Error, Result};
pub use model::{Model, Workspace};
pub use prediction::Prediction;
