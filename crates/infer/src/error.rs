//! The one error type of this crate.

/// Results of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// What can go wrong in the engine's kernels: every variant names the argument at fault.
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
}

impl Error {
    pub(crate) fn invalid(name: &'static str, detail: impl Into<String>) -> Self {
        Error::InvalidArgument {
            name,
            detail: detail.into(),
        }
    }
}
