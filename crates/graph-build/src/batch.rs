//! Building many graphs at once, and collating them into a [`Batch`].
//!
//! With `threads > 1` the work runs on a rayon pool made for the call and dropped after it; no
//! global pool is ever started. This matters for PyTorch's DataLoader: a process forked while a
//! rayon pool exists inherits a pool with no threads and deadlocks on first use (rayon#708).
//! Forked workers use `threads = 1`, which runs on the calling thread and touches no pool.

use std::sync::{Arc, Mutex};

use rayon::prelude::*;
use rayon::ThreadPool;

use crate::dataset::{Dataset, Sampling};
use crate::error::{Error, Result};
use crate::graph::{Batch, SceneGraph};

/// The pool of the last multi-threaded call, with the process id and thread count it was made
/// for. A forked child sees another process id and makes its own (the inherited pool has no
/// threads in the child and is leaked, never used or dropped).
static POOL: Mutex<Option<(u32, usize, Arc<ThreadPool>)>> = Mutex::new(None);

/// Runs `f` on a rayon pool of `threads` threads owned by this module (made on first use, never
/// rayon's global pool).
fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> Result<R> {
    let pool = {
        let mut slot = POOL.lock().unwrap_or_else(|e| e.into_inner());
        match &*slot {
            Some((pid, n, pool)) if *pid == std::process::id() && *n == threads => pool.clone(),
            _ => {
                let pool = Arc::new(
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .thread_name(|i| format!("cooptraj-build-{i}"))
                        .build()
                        .map_err(|e| Error::InvalidArgument {
                            name: "threads",
                            detail: format!("cannot start {threads} threads: {e}"),
                        })?,
                );
                if let Some((pid, _, old)) = slot.take() {
                    if pid != std::process::id() {
                        std::mem::forget(old); // inherited through fork: its threads are gone
                    }
                }
                *slot = Some((std::process::id(), threads, pool.clone()));
                pool
            }
        }
    };
    Ok(pool.install(f))
}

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
    in_pool(threads, || (0..n).into_par_iter().map(&job).collect())?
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

/// Builds and collates a batch; bit-identical for any thread count. With several threads the
/// collation and the release of the per-scene graphs run in the pool too.
pub fn build_batch(
    dataset: &Dataset,
    indices: &[usize],
    sampling: &Sampling,
    threads: usize,
) -> Result<Batch> {
    if threads <= 1 || indices.len() <= 1 {
        return Ok(Batch::collate(&build_graphs(
            dataset, indices, sampling, 1,
        )?));
    }
    in_pool(threads, || {
        let graphs: Vec<SceneGraph> = indices
            .par_iter()
            .map(|&i| dataset.get(i, sampling))
            .collect::<Result<_>>()?;
        let batch = Batch::collate_in_pool(&graphs);
        graphs.into_par_iter().for_each(drop);
        Ok(batch)
    })?
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_thread_touches_no_pool() {
        let out = run_indexed(8, 1, |i| Ok(i * 2)).unwrap();
        assert_eq!(out, [0, 2, 4, 6, 8, 10, 12, 14]);
        assert!(
            POOL.lock().unwrap().is_none(),
            "threads = 1 must not make a pool"
        );
        let par = run_indexed(8, 2, |i| Ok(i * 2)).unwrap();
        assert_eq!(par, out);
        let slot = POOL.lock().unwrap();
        let (pid, threads, _) = slot.as_ref().unwrap();
        assert_eq!((*pid, *threads), (std::process::id(), 2));
        drop(slot);
        let err = run_indexed(8, 2, |i| {
            if i == 5 {
                Err(Error::NoScenes { dir: "x".into() })
            } else {
                Ok(i)
            }
        });
        assert!(err.is_err());
    }
}
