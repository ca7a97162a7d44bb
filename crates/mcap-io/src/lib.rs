//! # cooptraj drive logs (MCAP)
//!
//! Drives as MCAP logs with JSON messages (`docs/mcap.md`): tracked objects per step,
//! cooperative messages, the lane map. [`convert::convert`] turns Argoverse scenes into such
//! logs; [`predict_log::predict_log`] streams over one, predicting every step with 2 s of
//! history, and writes the predictions and a `foxglove.SceneUpdate` beside the input topics
//! ([`scene_update`]). Logs are written to a temporary file and renamed when finished
//! ([`writer::LogWriter`]).

pub mod convert;
pub mod error;
pub mod messages;
pub mod predict_log;
pub mod scene_update;
pub mod schemas;
pub mod writer;

pub use error::{Error, LogPosition, Result};
