//! Building many graphs at once, and collating them into a [`Batch`].
//!
//! With `threads > 1` the work runs on a rayon pool owned by this module, made on first use and
//! kept per process id; rayon's global pool is never started. This matters for PyTorch's
//! DataLoader: a process forked while a rayon pool exists inherits a pool with no threads and
//! deadlocks on first use (rayon#708), so a forked child makes a pool of its own. Forked workers
//! usually pass `threads = 1`, which runs on the calling thread and touches no pool.

use std::sync::{Arc, Mutex};

use rayon::prelude::*;
use rayon::ThreadPool;

use crate::dataset::{Dataset, Sampling};
use crate::error::{Error, Result};
use crate::graph::{Batch, SceneGraph};
use crate::stream::SceneStream;

/// The largest thread count a user may ask for ([`resolve_threads`]).
pub const MAX_THREADS: i64 = 1024;

/// The cores this process may use (`std::thread::available_parallelism`, 1 if unknown).
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The thread count a user's `requested` means, for every surface that takes one (the CLI's
/// `--threads`, `cooptraj.Engine(threads=)`, `python -m cooptraj.train --threads`): the range is
/// `0..=MAX_THREADS`; 0 means every core ([`available_cores`]); a count above the cores is capped
/// at the cores (more threads than cores only add switching: 128 threads on two cores took 20
/// times as long as one). Results do not depend on the count. Outside the range (a negative
/// count, or above [`MAX_THREADS`]) is an [`Error::InvalidArgument`] naming `threads`.
pub fn resolve_threads(requested: i64) -> Result<usize> {
    if !(0..=MAX_THREADS).contains(&requested) {
        return Err(Error::InvalidArgument {
            name: "threads",
            detail: format!(
                "{requested} is outside 0..={MAX_THREADS} (0 = all {} cores)",
                available_cores()
            ),
        });
    }
    let cores = available_cores();
    Ok(match requested as usize {
        0 => cores,
        n => n.min(cores),
    })
}

/// The pool of the last multi-threaded call, with the process id and thread count it was made
/// for. A forked child sees another process id and makes its own (the inherited pool has no
/// threads in the child and is leaked, never used or dropped).
///
/// Fork window: the mutex is held only to compare the process id and clone or swap an `Arc`,
/// never while threads are spawned (the pool is built with the lock released). A child forked by
/// another thread at the instant this lock is held would inherit it locked and block on its first
/// multi-threaded call; the window is a few instructions long, where before it spanned the
/// spawning of every thread (milliseconds). Forking from the thread that calls in here, as
/// PyTorch's DataLoader does from the main thread, cannot hit it.
static POOL: Mutex<Option<(u32, usize, Arc<ThreadPool>)>> = Mutex::new(None);

/// The pool of this process for `threads` threads, if one was made.
fn current_pool(threads: usize) -> Option<Arc<ThreadPool>> {
    let slot = POOL.lock().unwrap_or_else(|e| e.into_inner());
    match &*slot {
        Some((pid, n, pool)) if *pid == std::process::id() && *n == threads => Some(pool.clone()),
        _ => None,
    }
}

/// Runs `f` on a rayon pool of `threads` threads owned by this module (made on first use, never
/// rayon's global pool): rayon work `f` starts (for example faer's parallel matmuls) runs on it.
pub fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> Result<R> {
    let pool = match current_pool(threads) {
        Some(pool) => pool,
        None => {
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
            let old = POOL.lock().unwrap_or_else(|e| e.into_inner()).replace((
                std::process::id(),
                threads,
                pool.clone(),
            ));
            if let Some((pid, _, old)) = old {
                if pid != std::process::id() {
                    std::mem::forget(old); // inherited through fork: its threads are gone
                }
            }
            pool
        }
    };
    Ok(pool.install(f))
}

/// The results in index order, or the error of the lowest failing index (deterministic, whatever
/// the thread count and scheduling).
fn in_order<T>(results: Vec<Result<T>>) -> Result<Vec<T>> {
    results.into_iter().collect()
}

/// Runs `job(0..n)` and returns the results in index order; if several jobs fail, the error of
/// the lowest index. `threads <= 1` runs on the calling thread; more threads use the module's
/// pool.
pub fn run_indexed<T: Send>(
    n: usize,
    threads: usize,
    job: impl Fn(usize) -> Result<T> + Sync,
) -> Result<Vec<T>> {
    if threads <= 1 || n <= 1 {
        return (0..n).map(job).collect();
    }
    in_order(in_pool(threads, || {
        (0..n).into_par_iter().map(&job).collect()
    })?)
}

/// Anything that builds the graph of a sample index under a [`Sampling`]: scene files
/// ([`Dataset`]) or generated scenes ([`SceneStream`]).
pub trait GraphSource: Sync {
    /// The graph of sample `index`.
    fn graph(&self, index: usize, sampling: &Sampling) -> Result<SceneGraph>;
}

impl GraphSource for Dataset {
    fn graph(&self, index: usize, sampling: &Sampling) -> Result<SceneGraph> {
        self.get(index, sampling)
    }
}

impl GraphSource for SceneStream {
    fn graph(&self, index: usize, sampling: &Sampling) -> Result<SceneGraph> {
        self.get(index, sampling)
    }
}

/// Builds the graphs of `indices` of `dataset` on `threads` threads, in the order given; if
/// several fail, the error of the lowest position in `indices`.
pub fn build_graphs(
    dataset: &impl GraphSource,
    indices: &[usize],
    sampling: &Sampling,
    threads: usize,
) -> Result<Vec<SceneGraph>> {
    run_indexed(indices.len(), threads, |i| {
        dataset.graph(indices[i], sampling)
    })
}

/// Builds and collates a batch; bit-identical for any thread count. With several threads the
/// collation and the release of the per-scene graphs run in the pool too. If several scenes
/// fail, the error is that of the lowest position in `indices`.
pub fn build_batch(
    dataset: &impl GraphSource,
    indices: &[usize],
    sampling: &Sampling,
    threads: usize,
) -> Result<Batch> {
    if threads <= 1 || indices.len() <= 1 {
        return Batch::collate(&build_graphs(dataset, indices, sampling, 1)?);
    }
    in_pool(threads, || {
        let graphs: Vec<SceneGraph> = in_order(
            indices
                .par_iter()
                .map(|&i| dataset.graph(i, sampling))
                .collect(),
        )?;
        let batch = Batch::collate_in_pool(&graphs);
        graphs.into_par_iter().for_each(drop);
        batch
    })?
}

#[cfg(test)]
mod tests {
    #[test]
    fn thread_counts_resolve_within_the_cores() {
        use super::{available_cores, resolve_threads, MAX_THREADS};
        let cores = available_cores();
        assert_eq!(resolve_threads(0).unwrap(), cores);
        assert_eq!(resolve_threads(1).unwrap(), 1);
        assert_eq!(resolve_threads(MAX_THREADS).unwrap(), cores);
        for bad in [-1, MAX_THREADS + 1, i64::MAX, i64::MIN] {
            let e = resolve_threads(bad).unwrap_err().to_string();
            assert!(e.contains("threads") && e.contains("0..=1024"), "{e}");
        }
    }

    use super::*;

    /// The tests here share the process's pool; they run one at a time.
    static SERIAL: Mutex<()> = Mutex::new(());

    #[test]
    fn one_thread_touches_no_pool() {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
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

    #[test]
    fn the_lowest_failing_index_is_reported() {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        // Index 1 fails late, index 6 at once: a first-come error would usually be index 6.
        for _ in 0..10 {
            let err = run_indexed(8, 2, |i| match i {
                1 => {
                    std::thread::sleep(std::time::Duration::from_millis(30));
                    Err(Error::NoScenes { dir: "1".into() })
                }
                6 => Err(Error::NoScenes { dir: "6".into() }),
                _ => Ok(i),
            })
            .unwrap_err();
            assert!(
                matches!(&err, Error::NoScenes { dir } if dir.as_os_str() == "1"),
                "{err}"
            );
        }
        // Leave no pool behind for `one_thread_touches_no_pool`, whichever runs first.
        *POOL.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }
}
