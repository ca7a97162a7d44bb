//! The one error type of this crate: every variant names the file and, for a message, its
//! position in the log (topic, log time, sequence).

use std::path::PathBuf;

/// Results of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Where a message sits in a log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogPosition {
    /// The channel's topic.
    pub topic: String,
    /// The message's log time, nanoseconds.
    pub log_time: u64,
    /// The message's sequence number.
    pub sequence: u32,
}

impl std::fmt::Display for LogPosition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "topic {} at log time {} ns (sequence {})",
            self.topic, self.log_time, self.sequence
        )
    }
}

/// What can go wrong reading or writing a drive log.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is not a readable MCAP (truncated, corrupt) or could not be written as one.
    #[error("{}: MCAP: {detail}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The MCAP library's message.
        detail: String,
    },
    /// A message of a known topic does not match its schema, or breaks a range.
    #[error("{}: {position}: {detail}", path.display())]
    Message {
        /// The log.
        path: PathBuf,
        /// The message.
        position: LogPosition,
        /// What is wrong.
        detail: String,
    },
    /// The graph builder rejected the input (scene, map, cooperative message).
    #[error("{}{}: {source}", path.display(), position.as_ref().map(|p| format!(": {p}")).unwrap_or_default())]
    Build {
        /// The log or scene.
        path: PathBuf,
        /// The message being handled, if any.
        position: Option<LogPosition>,
        /// The builder's error.
        source: Box<graph_build::Error>,
    },
    /// The inference engine failed (weights, or a graph it rejects).
    #[error("{}: {source}", path.display())]
    Infer {
        /// The log.
        path: PathBuf,
        /// The engine's error.
        source: Box<infer::Error>,
    },
}
