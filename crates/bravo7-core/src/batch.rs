//! One batch driver for every per-configuration kernel: items `0..count`, each writing its own
//! slice of one output buffer, sequentially on a caller's workspace or over threads (each with its
//! own [`Data`]). The core's `*_batch` functions and the Python binding's batch calls both run on it,
//! so the path that is benchmarked is the path that is used.

use crate::data::Data;
use crate::error::{Error, Result};
use crate::model::Model;

/// The first error of a batch: the item it occurred at, and the error.
pub type BatchError = (usize, Error);

/// Runs `kernel(model, data, item, out_item)` for `item` in `first..first + count`, where `out_item`
/// is the `item_len` values of `out` that belong to it (`out` holds `count × item_len` values).
///
/// `threads <= 1` runs in order on `data`; more split the items into `threads` contiguous ranges,
/// each on a fresh workspace (so results do not depend on the thread count when the kernel depends
/// only on its item). On failure the error of the lowest failing item is returned. No allocation
/// when sequential.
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
    if out.len() != count * item_len {
        return Err((first, Error::SizeMismatch { what: "out (count × item)", expected: count * item_len, got: out.len() }));
    }
    if item_len == 0 {
        // Items with no output (checks, side effects on the workspace): run in order.
        return (first..first + count).try_for_each(|item| kernel(model, data, item, &mut []).map_err(|e| (item, e)));
    }
    let run = |data: &mut Data, start: usize, chunk: &mut [f64]| -> std::result::Result<(), BatchError> {
        for (k, o) in chunk.chunks_exact_mut(item_len).enumerate() {
            let item = start + k;
            kernel(model, data, item, o).map_err(|e| (item, e))?;
        }
        Ok(())
    };
    let threads = threads.clamp(1, count.max(1));
    if threads == 1 {
        return run(data, first, out);
    }
    let per = count.div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = out
            .chunks_mut(per * item_len)
            .enumerate()
            .map(|(c, chunk)| {
                let run = &run;
                scope.spawn(move || run(&mut Data::new(model), first + c * per, chunk))
            })
            .collect();
        // Joined in order: the first error found is the lowest item's.
        let mut result = Ok(());
        for h in handles {
            let r = h.join().unwrap_or_else(|_| {
                Err((first, Error::InvalidArgument { what: "batch".into(), reason: "a worker thread panicked".into() }))
            });
            if result.is_ok() {
                result = r;
            }
        }
        result
    })
}
