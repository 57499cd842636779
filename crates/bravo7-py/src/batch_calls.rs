//! The batch machinery the `Robot` methods share: one configuration or a batch of them in, NumPy
//! arrays out (a single call on the stack, a batch with the GIL released, on worker threads when it
//! is large), and `out=` destinations checked before they are written.

use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::Duration;

use bravo7_core::batch::{for_each_item, for_each_item_watched, runs_threaded, BatchStop};
use bravo7_core::model::Model;
use bravo7_core::Data;
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::convert::{as_array, batch_shape, slice, Batch, MAX_RESULT_ELEMENTS};
use crate::errors::{to_py, ShapeError};
use crate::robot::Robot;

/// Batch rows computed in the calling thread between two checks for Ctrl-C (a few milliseconds of
/// the slowest kernel).
const BATCH_CHUNK: usize = 4096;

/// Batch results of at least this many values are made by `numpy.empty` (~1 µs) instead of a
/// zeroed vector (its zero-fill, in the calling thread, costs ~10 ns per 4 × 4 pose).
const UNFILLED_RESULT_MIN_VALUES: usize = 1 << 15;

/// A single call's result of at most this many values is computed on the stack (a 4 × 4 pose, a
/// 6 × 6 Jacobian or mass matrix), a larger one (`fk_all`, the regressor) in a vector.
const SINGLE_RESULT_ON_STACK: usize = 64;

/// How often the calling thread of a threaded batch takes the GIL back to check for Ctrl-C while
/// the workers run (rarely enough that other Python threads barely notice).
const SIGNAL_CHECK_INTERVAL: Duration = Duration::from_millis(50);

/// Batches of at least this many items run on every core when `threads` is not given; smaller
/// ones in the calling thread (starting threads costs tens of µs, more than small batches take).
pub(crate) const AUTO_THREADS_MIN_ITEMS: usize = 2048;

/// The threads a batch of `items` runs on: `threads` if given (0: every core), else every core
/// from [`AUTO_THREADS_MIN_ITEMS`] items on and one below. Results do not depend on it.
pub(crate) fn batch_threads(threads: Option<usize>, items: usize) -> usize {
    let cores = || std::thread::available_parallelism().map_or(1, |n| n.get());
    match threads {
        Some(0) => cores(),
        Some(t) => t,
        None if items >= AUTO_THREADS_MIN_ITEMS => cores(),
        None => 1,
    }
}

impl Robot {
    /// Runs `kernel` on one configuration or on each of a batch. Every input must have shape
    /// `(dof,)` (then the result has shape `item_shape`) or all the same `(N, dof)` (then
    /// `(N, *item_shape)`, computed with the GIL released). `kernel` gets one slice per input and the
    /// item's output slice (row-major `item_shape`). `K` inputs, fixed per call site, so that a single
    /// call allocates nothing but its result.
    pub(crate) fn map_configurations<'py, const K: usize, F>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
        inputs: [(&str, &Bound<'py, PyAny>); K],
        item_shape: &[usize],
        kernel: F,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&Model, &mut Data, &[&[f64]; K], &mut [f64]) -> bravo7_core::Result<()> + Sync,
    {
        let n = self.dof;
        self.map_items(py, threads, out, inputs.map(|(name, obj)| (name, obj, [n, 0])), item_shape, kernel)
    }

    /// [`Robot::map_configurations`] with an item shape per input: `[d, 0]` for a `(d,)` vector per
    /// configuration, `[r, c]` for an `(r, c)` matrix.
    pub(crate) fn map_items<'py, const K: usize, F>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
        inputs: [(&str, &Bound<'py, PyAny>, [usize; 2]); K],
        item_shape: &[usize],
        kernel: F,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&Model, &mut Data, &[&[f64]; K], &mut [f64]) -> bravo7_core::Result<()> + Sync,
    {
        let mut views: [Option<PyReadonlyArrayDyn<'py, f64>>; K] = std::array::from_fn(|_| None);
        let mut lengths = [0usize; K];
        let mut rows: Option<Option<usize>> = None; // None: not seen yet; Some(None): single; Some(Some(m)): batch of m
        for (k, (name, obj, item)) in inputs.iter().enumerate() {
            let a = as_array(obj, name)?;
            let item: &[usize] = if item[1] == 0 { &item[..1] } else { &item[..] };
            lengths[k] = item.iter().product();
            let this = match batch_shape(a.shape(), item, name)? {
                Batch::Single => None,
                Batch::Many(m) => Some(m),
            };
            if rows.is_some_and(|r| r != this) {
                let first = inputs[0].0;
                return Err(ShapeError::new_err(format!(
                    "{name}: expected the same shape as {first}, got {}",
                    crate::convert::fmt_shape(a.shape())
                )));
            }
            rows = Some(this);
            views[k] = Some(crate::convert::read(&a, name)?);
        }
        let slices: [&[f64]; K] = std::array::from_fn(|k| slice(views[k].as_ref().expect("every input was read")));
        let rows = rows.flatten();
        let dims = match rows {
            None => item_shape.to_vec(),
            Some(m) => [&[m][..], item_shape].concat(),
        };
        let total = dims.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d)).filter(|&t| t <= MAX_RESULT_ELEMENTS).ok_or_else(|| {
            crate::errors::ArgumentError::new_err(format!(
                "{}: a batch this large needs a result of shape {dims:?}, more than {MAX_RESULT_ELEMENTS} values",
                inputs[0].0
            ))
        })?;
        // The result goes into `out` when given (checked: float64, this shape, C-contiguous,
        // writeable, not one of the inputs), else into a new array: a large batch's from
        // `numpy.empty` (every kernel writes all of its item; no zero-fill in this thread), a small
        // batch's zeroed, and a single call's copied from this stack once computed (no write borrow
        // to register: ~50 ns). Each is made in its final shape (a vector handed over and reshaped
        // costs two more Python objects: ~190 ns a single call, measured).
        let fresh = match (out, rows) {
            (Some(_), _) | (None, None) => None,
            (None, Some(_)) if total >= UNFILLED_RESULT_MIN_VALUES => Some(crate::convert::empty_array(py, &dims)?),
            (None, Some(_)) => Some(PyArrayDyn::<f64>::zeros(py, dims.as_slice(), false)),
        };
        let mut view = match (out, &fresh) {
            (Some(o), _) => Some(writable_out(o, &dims)?),
            (None, Some(new)) => Some(new.readwrite()),
            (None, None) => None,
        };
        let mut stack = [0.0; SINGLE_RESULT_ON_STACK];
        let mut heap;
        let buf: &mut [f64] = match view.as_mut() {
            Some(v) => v.as_slice_mut().expect("writable_out checks C-contiguity; a new array is contiguous"),
            None if total <= SINGLE_RESULT_ON_STACK => &mut stack[..total],
            None => {
                heap = vec![0.0; total];
                &mut heap
            }
        };
        match rows {
            None => self.with_workspace(|model, data| kernel(model, data, &slices, buf)).map_err(|e| to_py(e, None))?,
            Some(m) => {
                let item = item_shape.iter().product::<usize>().max(1);
                // One model for the whole batch, even if the environment is changed meanwhile: the
                // robot's workspace is used only while it still belongs to that model.
                let model = self.model();
                let threads = batch_threads(threads, m);
                let kernel = |m: &Model, d: &mut Data, row: usize, o: &mut [f64]| {
                    let x: [&[f64]; K] = std::array::from_fn(|k| &slices[k][row * lengths[k]..(row + 1) * lengths[k]]);
                    kernel(m, d, &x, o)
                };
                if runs_threaded(threads, m, item) {
                    // The workers run with the GIL released; the calling thread takes it back every
                    // SIGNAL_CHECK_INTERVAL to run Python's signal handlers, so that Ctrl-C stops a
                    // long batch.
                    let watched = py.detach(|| {
                        for_each_item_watched(&model, 0, m, item, buf, threads, kernel, SIGNAL_CHECK_INTERVAL, || {
                            Python::attach(|py| py.check_signals()).map_or_else(ControlFlow::Break, ControlFlow::Continue)
                        })
                    });
                    match watched {
                        Ok(()) => {}
                        Err(BatchStop::Failed(row, e)) => return Err(to_py(e, Some(row))),
                        Err(BatchStop::Cancelled(interrupt)) => return Err(interrupt),
                    }
                } else {
                    // In the calling thread, on the robot's workspace, in chunks with the GIL
                    // released, and Python's signal handlers run between them.
                    let mut own: Option<Data> = None;
                    for first in (0..m).step_by(BATCH_CHUNK) {
                        let last = (first + BATCH_CHUNK).min(m);
                        let chunk = &mut buf[first * item..last * item];
                        py.detach(|| {
                            let mut run = |data: &mut Data| for_each_item(&model, data, first, last - first, item, chunk, 1, kernel);
                            match self.slot.try_lock() {
                                Ok(mut slot) if Arc::ptr_eq(&slot.model, &model) => run(&mut slot.data),
                                _ => run(own.get_or_insert_with(|| Data::new(&model))),
                            }
                        })
                        .map_err(|(row, e)| to_py(e, Some(row)))?;
                        py.check_signals()?;
                    }
                }
            }
        }
        let result = match (out, fresh) {
            (Some(o), _) => o.clone(),
            (None, Some(new)) => new.into_any(),
            (None, None) => single_result(py, &dims, buf),
        };
        drop(view); // release the write borrow before handing the array back
        Ok(result)
    }
}

/// A new array of shape `dims` (one to three axes: a single call's result) holding `values`. Fixed
/// dimensions: ndarray's dynamic ones cost ~40 ns more a call here.
fn single_result<'py>(py: Python<'py>, dims: &[usize], values: &[f64]) -> Bound<'py, PyAny> {
    use numpy::ndarray::ArrayView;
    let shape = "a single call's dims hold its values";
    match *dims {
        [_] => PyArray1::from_slice(py, values).into_any(),
        [a, b] => PyArray2::from_array(py, &ArrayView::from_shape((a, b), values).expect(shape)).into_any(),
        [a, b, c] => numpy::PyArray3::from_array(py, &ArrayView::from_shape((a, b, c), values).expect(shape)).into_any(),
        _ => PyArrayDyn::from_array(py, &ArrayView::from_shape(dims, values).expect(shape)).into_any(),
    }
}

/// `out` as the destination of a result of shape `dims`: a float64 NumPy array of that shape,
/// C-contiguous and writeable, not borrowed by anyone (in particular not one of the call's inputs).
fn writable_out<'py>(out: &Bound<'py, PyAny>, dims: &[usize]) -> PyResult<numpy::PyReadwriteArrayDyn<'py, f64>> {
    let type_name = || out.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    let Ok(array) = out.cast::<numpy::PyArrayDyn<f64>>() else {
        if let Ok(other) = out.cast::<numpy::PyUntypedArray>() {
            let dtype = other.dtype().str().map(|s| s.to_string()).unwrap_or_default();
            return Err(crate::errors::InputTypeError::new_err(format!("out: expected a float64 array, got an array of dtype {dtype}")));
        }
        return Err(crate::errors::InputTypeError::new_err(format!("out: expected a NumPy float64 array, got {}", type_name())));
    };
    if array.shape() != dims {
        return Err(ShapeError::new_err(format!(
            "out: expected shape {}, got {}",
            crate::convert::fmt_shape(dims),
            crate::convert::fmt_shape(array.shape())
        )));
    }
    if !array.is_c_contiguous() {
        return Err(crate::errors::ArgumentError::new_err(
            "out: expected a C-contiguous array, got a non-contiguous one (a view with strides)",
        ));
    }
    array.try_readwrite().map_err(|e| match e {
        numpy::BorrowError::NotWriteable => crate::errors::ArgumentError::new_err("out: expected a writeable array, got a read-only one"),
        _ => crate::errors::ArgumentError::new_err("out: must not share memory with one of the call's inputs (it is being read)"),
    })
}
