//! Batch work on rayon, outside the GIL, with every item's panic caught (a panic must never
//! unwind into the interpreter; an item that panics reports an internal error and the rest go
//! on).

use std::panic::{AssertUnwindSafe, catch_unwind};

use rayon::prelude::*;

/// Maps `f` over `items` in parallel, each rayon worker with its own clone of `state` (solvers
/// carry scratch space). `threads`: None = rayon's global pool (one thread per core), Some(n) =
/// a pool of n threads for this call. Results are in input order.
pub fn map_items<I, S, R, F>(
    items: &[I],
    threads: Option<usize>,
    state: &S,
    f: F,
) -> Result<Vec<Result<R, String>>, String>
where
    I: Sync,
    S: Clone + Send + Sync,
    R: Send,
    F: Fn(&mut S, &I) -> Result<R, String> + Sync + Send,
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
                        Err(format!(
                            "internal error (please report it): the solver panicked: {text}"
                        ))
                    }
                },
            )
            .collect::<Vec<_>>()
    };
    match threads {
        None => Ok(run()),
        Some(0) => Err("`threads` must be at least 1 (or None for one per core)".to_string()),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| format!("cannot start {n} threads: {e}"))?;
            Ok(pool.install(run))
        }
    }
}
