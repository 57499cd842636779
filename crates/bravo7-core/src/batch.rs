//! One batch driver for every per-configuration kernel: items `0..count`, each writing its own
//! slice of one output buffer, sequentially on a caller's workspace or over threads (each with its
//! own [`Data`]). The core's `*_batch` functions and the Python binding's batch calls both run on it,
//! so the path that is benchmarked is the path that is used.
//!
//! Threaded runs hand the items out in chunks of [`THREADED_CHUNK`], in order, to whichever worker
//! is free (not as one fixed range per thread): on a machine whose cores are shared with other jobs a
//! slowed core then does less of the batch instead of holding the others up at its end. The workers
//! are started once per call; the calling thread only waits, and can be asked to look at something
//! (Python's signals) at a fixed interval while it does.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex, PoisonError};
use std::time::Duration;

use crate::data::Data;
use crate::error::{Error, Result};
use crate::model::Model;

/// The first error of a batch: the item it occurred at, and the error.
pub type BatchError = (usize, Error);

/// Items a worker of a threaded batch takes at a time. At ~0.1–2 µs an item a chunk is 25–500 µs of
/// work: the hand-out (one uncontended lock) is negligible against it, and the last chunks finish
/// close together.
pub const THREADED_CHUNK: usize = 256;

/// Whether a batch of `count` items of `item_len` values each, asked to run on `threads`, runs on
/// worker threads: more than one thread, more than one chunk (a single chunk would go to a single
/// worker, after a thread start that costs more than small batches take) and an output per item.
pub fn runs_threaded(threads: usize, count: usize, item_len: usize) -> bool {
    threads > 1 && count > THREADED_CHUNK && item_len > 0
}

/// How a watched batch ended early (see [`for_each_item_watched`]).
#[derive(Debug)]
pub enum BatchStop<B> {
    /// A kernel failed: the lowest failing item and its error.
    Failed(usize, Error),
    /// The watcher asked to stop, with this value; the items not yet started were left undone.
    Cancelled(B),
}

/// Runs `kernel(model, data, item, out_item)` for `item` in `first..first + count`, where `out_item`
/// is the `item_len` values of `out` that belong to it (`out` holds `count × item_len` values).
///
/// Runs in order on `data` unless [`runs_threaded`] (so also batches of at most one chunk, and items
/// with no output: checks, side effects on the workspace); else on `threads` worker threads, each on
/// a fresh workspace (so results do not depend on the thread count when the kernel depends only on
/// its item). On failure the error of the lowest failing item is returned. No allocation when
/// sequential.
#[allow(clippy::too_many_arguments)] // the range, the output layout and the threads are all the caller's
pub fn for_each_item<K>(
    model: &Model,
    data: &mut Data,
    first: usize,
    count: usize,
    item_len: usize,
    out: &mut [f64],
    threads: usize,
    kernel: K,
) -> std::result::Result<(), BatchError>
where
    K: Fn(&Model, &mut Data, usize, &mut [f64]) -> Result<()> + Sync,
{
    if !runs_threaded(threads, count, item_len) {
        return for_each_item_in_order(model, data, first, count, item_len, out, kernel);
    }
    // Nobody to watch: the waits are long and nothing is looked at between them.
    let never: fn() -> ControlFlow<()> = || ControlFlow::Continue(());
    for_each_item_watched(model, first, count, item_len, out, threads, kernel, Duration::from_secs(3600), never).map_err(
        |stop| match stop {
            BatchStop::Failed(item, e) => (item, e),
            BatchStop::Cancelled(()) => unreachable!("the watcher never cancels"),
        },
    )
}

/// [`for_each_item`] on `threads` worker threads (at least one), with the calling thread calling
/// `watch()` every `interval` until the workers are done; `ControlFlow::Break(b)` from it stops the
/// batch: the workers finish the chunks they hold and start no more, and `BatchStop::Cancelled(b)` is
/// returned. A failing kernel stops the batch the same way, after every chunk before it is done, so
/// the error returned is still the lowest failing item's.
///
/// For a caller that must look at something while a long batch runs (the Python binding checks for
/// Ctrl-C): `watch` runs on the calling thread, never on a worker.
#[allow(clippy::too_many_arguments)] // `for_each_item`'s arguments plus the watcher's two
pub fn for_each_item_watched<K, W, B>(
    model: &Model,
    first: usize,
    count: usize,
    item_len: usize,
    out: &mut [f64],
    threads: usize,
    kernel: K,
    interval: Duration,
    mut watch: W,
) -> std::result::Result<(), BatchStop<B>>
where
    K: Fn(&Model, &mut Data, usize, &mut [f64]) -> Result<()> + Sync,
    W: FnMut() -> ControlFlow<B>,
{
    check_out_len(first, count, item_len, out).map_err(|(i, e)| BatchStop::Failed(i, e))?;
    if count == 0 {
        return Ok(());
    }
    if item_len == 0 {
        // Items with no output (checks, side effects on the workspace): run in order.
        let mut data = Data::new(model);
        return for_each_item_in_order(model, &mut data, first, count, 0, out, kernel).map_err(|(i, e)| BatchStop::Failed(i, e));
    }
    let workers = threads.clamp(1, count.div_ceil(THREADED_CHUNK));
    // The chunks, handed out in order under one lock; `stop` is raised by a failure or the watcher.
    let chunks = Mutex::new(out.chunks_mut(THREADED_CHUNK * item_len).enumerate());
    let stop = AtomicBool::new(false);
    let failure: Mutex<Option<BatchError>> = Mutex::new(None);
    let finished = Finished { workers: Mutex::new(0), changed: Condvar::new() };
    let work = || {
        let _counted = WorkerExit(&finished);
        let mut data = Data::new(model);
        loop {
            // Checked under the lock: once `stop` is raised no chunk is handed out, and every chunk
            // handed out before it (all those below a failing one) is finished.
            let next = {
                let mut chunks = chunks.lock().unwrap_or_else(PoisonError::into_inner);
                if stop.load(Ordering::Relaxed) {
                    None
                } else {
                    chunks.next()
                }
            };
            let Some((c, chunk)) = next else { return };
            let start = first + c * THREADED_CHUNK;
            if let Err(err) = for_each_item_in_order(model, &mut data, start, chunk.len() / item_len, item_len, chunk, &kernel) {
                let mut lowest = failure.lock().unwrap_or_else(PoisonError::into_inner);
                if lowest.as_ref().is_none_or(|(item, _)| err.0 < *item) {
                    *lowest = Some(err);
                }
                stop.store(true, Ordering::Relaxed);
                return;
            }
        }
    };
    let mut cancelled = None;
    let panicked = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers).map(|_| scope.spawn(work)).collect();
        while !finished.wait_all(workers, interval) {
            if let ControlFlow::Break(b) = watch() {
                stop.store(true, Ordering::Relaxed);
                cancelled = Some(b);
                break;
            }
        }
        handles.into_iter().map(|h| h.join().is_err()).fold(false, |a, b| a | b)
    });
    if let Some(err) = failure.into_inner().unwrap_or_else(PoisonError::into_inner) {
        return Err(BatchStop::Failed(err.0, err.1));
    }
    if panicked {
        return Err(BatchStop::Failed(first, Error::InvalidArgument { what: "batch".into(), reason: "a worker thread panicked".into() }));
    }
    match cancelled {
        Some(b) => Err(BatchStop::Cancelled(b)),
        None => Ok(()),
    }
}

/// The items in order on one workspace.
fn for_each_item_in_order<K>(
    model: &Model,
    data: &mut Data,
    first: usize,
    count: usize,
    item_len: usize,
    out: &mut [f64],
    kernel: K,
) -> std::result::Result<(), BatchError>
where
    K: Fn(&Model, &mut Data, usize, &mut [f64]) -> Result<()>,
{
    check_out_len(first, count, item_len, out)?;
    if item_len == 0 {
        return (first..first + count).try_for_each(|item| kernel(model, data, item, &mut []).map_err(|e| (item, e)));
    }
    for (k, o) in out.chunks_exact_mut(item_len).enumerate() {
        let item = first + k;
        kernel(model, data, item, o).map_err(|e| (item, e))?;
    }
    Ok(())
}

/// `out` holds `count × item_len` values, or the batch fails at its first item.
fn check_out_len(first: usize, count: usize, item_len: usize, out: &[f64]) -> std::result::Result<(), BatchError> {
    if out.len() != count * item_len {
        return Err((first, Error::SizeMismatch { what: "out (count × item)", expected: count * item_len, got: out.len() }));
    }
    Ok(())
}

/// How many workers of a threaded batch have returned (or panicked), and a signal when it changes.
struct Finished {
    workers: Mutex<usize>,
    changed: Condvar,
}

impl Finished {
    /// Waits up to `timeout` for `all` workers to have returned; true when they have.
    fn wait_all(&self, all: usize, timeout: Duration) -> bool {
        let done = self.workers.lock().unwrap_or_else(PoisonError::into_inner);
        let (done, _) = self.changed.wait_timeout_while(done, timeout, |n| *n < all).unwrap_or_else(PoisonError::into_inner);
        *done >= all
    }
}

/// Counts its worker as returned when dropped, so that a panicking worker is counted too.
struct WorkerExit<'a>(&'a Finished);

impl Drop for WorkerExit<'_> {
    fn drop(&mut self) {
        *self.0.workers.lock().unwrap_or_else(PoisonError::into_inner) += 1;
        self.0.changed.notify_all();
    }
}
