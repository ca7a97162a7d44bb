//! Building many graphs at once, and collating them into a [`Batch`].
//!
//! With `threads > 1` the work runs on a rayon pool made for the call and dropped after it; no
//! global pool is ever started. This matters for PyTorch's DataLoader: a process forked while a
//! rayon pool exists inherits a pool with no threads and deadlocks on first use (rayon#708).
//! Forked workers use `threads = 1`, which runs on the calling thread and touches no pool.

use rayon::prelude::*;

use crate::dataset::{Dataset, Sampling};
use crate::error::{Error, Result};
use crate::graph::{Batch, SceneGraph};

/// Runs `job(0..n)` and returns the results in index order (the first error wins). `threads <= 1`
/// runs on the calling thread; more threads use a pool owned by this call.
pub fn run_indexed<T: Send>(
    n: usize,
    threads: usize,
    job: impl Fn(usize) -> Result<T> + Sync,
) -> Result<Vec<T>> {
    if threads <= 1 || n <= 1 {
        return (0..n).map(job).collect();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("cooptraj-build-{i}"))
        .build()
        .map_err(|e| Error::InvalidArgument {
            name: "threads",
            detail: format!("cannot start {threads} threads: {e}"),
        })?;
    pool.install(|| (0..n).into_par_iter().map(&job).collect())
}

/// Builds the graphs of `indices` of `dataset` on `threads` threads, in the order given.
pub fn build_graphs(
    dataset: &Dataset,
    indices: &[usize],
    sampling: &Sampling,
    threads: usize,
) -> Result<Vec<SceneGraph>> {
    run_indexed(indices.len(), threads, |i| {
        dataset.get(indices[i], sampling)
    })
}

/// Builds and collates a batch; bit-identical for any thread count.
pub fn build_batch(
    dataset: &Dataset,
    indices: &[usize],
    sampling: &Sampling,
    threads: usize,
) -> Result<Batch> {
    Ok(Batch::collate(&build_graphs(
        dataset, indices, sampling, threads,
    )?))
}
