//! Batch work on rayon, outside the GIL, with every item's panic caught (a panic must never
//! unwind into the interpreter; an item that panics reports an internal error and the rest go
//! on).

use std::panic::{AssertUnwindSafe, catch_unwind};

use rayon::prelude::*;

/// A panic caught in one batch item (a bug): the item reports an internal error, the rest go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("internal error (please report it): the solver panicked: {0}")]
pub struct Panicked(pub String);

/// Why a batch could not run at all.
#[derive(Debug, thiserror::Error)]
pub enum PoolError {
    /// `threads = 0`.
    #[error("`threads` must be at least 1 (or None for one per core)")]
    ZeroThreads,
    /// The thread pool could not be built.
    #[error("cannot start {threads} threads")]
    Build {
        /// Threads asked for.
        threads: usize,
        /// rayon's error.
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
}

/// Maps `f` over `items` in parallel, each rayon worker with its own clone of `state` (solvers
/// carry scratch space). `threads`: None = rayon's global pool (one thread per core), Some(n) =
/// a pool of n threads for this call. Results are in input order.
pub fn map_items<I, S, R, E, F>(
    items: &[I],
    threads: Option<usize>,
    state: &S,
    f: F,
) -> Result<Vec<Result<R, E>>, PoolError>
where
    I: Sync,
    S: Clone + Send + Sync,
    R: Send,
    E: From<Panicked> + Send,
    F: Fn(&mut S, &I) -> Result<R, E> + Sync + Send,
{
    let run = || {
        items
            .par_iter()
            .map_init(
                || state.clone(),
                |s, item| match catch_unwind(AssertUnwindSafe(|| f(s, item))) {
                    Ok(r) => r,
                    Err(payload) => {
                        // The solver's scratch may be half-written: start the next item afresh.
                        *s = state.clone();
                        let text = payload
                            .downcast_ref::<&str>()
                            .map(|s| (*s).to_string())
                            .or_else(|| payload.downcast_ref::<String>().cloned())
                            .unwrap_or_default();
                        Err(Panicked(text).into())
                    }
                },
            )
            .collect::<Vec<_>>()
    };
    match threads {
        None => Ok(run()),
        Some(0) => Err(PoolError::ZeroThreads),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|source| PoolError::Build { threads: n, source })?;
            Ok(pool.install(run))
        }
    }
}
