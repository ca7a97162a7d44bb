//! The one error type of this crate.

use std::path::PathBuf;

/// Results of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// What can go wrong in the engine: every variant names the file, field, tensor or argument at
/// fault.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An argument's shape or contents break the function's stated precondition.
    #[error("invalid argument {name}: {detail}")]
    InvalidArgument {
        /// The argument, as the function's documentation names it.
        name: &'static str,
        /// What is wrong with it.
        detail: String,
    },
    /// A file could not be opened or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// `model.json` is not the export format this engine reads (not JSON, another format tag,
    /// an unsupported `format_version`, a missing key).
    #[error("{}: {detail}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// An architecture field is outside what SPEC section 4 allows.
    #[error("architecture field {name}: {detail}")]
    Architecture {
        /// The field of `model.json`'s `architecture`.
        name: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// A tensor of `model.safetensors` is missing, unexpected, or of the wrong shape or dtype for
    /// the architecture; the first such tensor in state-dict order.
    #[error("{}: tensor {name}: {detail}", path.display())]
    Tensor {
        /// The weights file.
        path: PathBuf,
        /// The tensor's state-dict name.
        name: String,
        /// What is wrong.
        detail: String,
    },
    /// The input graph breaks the graph format (from the graph builder's checks; names the
    /// scene and array).
    #[error(transparent)]
    Graph(#[from] graph_build::Error),
}

impl Error {
    pub(crate) fn invalid(name: &'static str, detail: impl Into<String>) -> Self {
        Error::InvalidArgument {
            name,
            detail: detail.into(),
        }
    }
}
