//! The tool's one error type: the libraries' errors, and usage errors clap cannot see.

use std::path::PathBuf;

/// The errors of the tool: those of the libraries, and usage errors clap cannot see.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Build(#[from] graph_build::Error),
    #[error(transparent)]
    Infer(#[from] infer::Error),
    #[error("--weights {}: {source}", path.display())]
    Weights { path: PathBuf, source: infer::Error },
    #[error(transparent)]
    Plot(#[from] scene_plot::Error),
    #[error(transparent)]
    Mcap(#[from] mcap_io::Error),
    #[error("{0}")]
    Usage(String),
}
