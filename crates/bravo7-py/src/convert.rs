//! Array-like → contiguous float64 NumPy arrays, with errors that name the argument.

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyAny;

use crate::errors::{InputTypeError, NonFiniteError, ShapeError};

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static FLOAT64: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static EMPTY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// The largest array a call reads or writes (float64 values: 2 GB); larger requests are refused
/// before anything is allocated.
pub const MAX_RESULT_ELEMENTS: usize = 1 << 28;

/// NumPy dtype kinds that are real numbers: signed and unsigned integers, floats. Booleans,
/// complex, strings (which NumPy would parse), datetimes, timedeltas, structured and object arrays
/// of anything else are refused.
const REAL_KINDS: [&str; 3] = ["i", "u", "f"];

/// `obj` as a C-contiguous float64 array of the same shape (0-d stays 0-d): the array itself when it
/// already is one (no copy), else `numpy.asarray(obj, dtype=float64, order="C")`. Anything that is
/// not real numbers is an [`InputTypeError`] naming the argument.
pub fn as_array<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        if a.is_c_contiguous() {
            return Ok(a.clone());
        }
    }
    let py = obj.py();
    let type_name = || obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    if obj.is_none() {
        return Err(InputTypeError::new_err(format!("{what}: expected an array-like of real numbers, got NoneType")));
    }
    let numpy = || py.import("numpy");
    let asarray = ASARRAY.get_or_try_init(py, || numpy()?.getattr("asarray").map(Bound::unbind))?.bind(py);
    let dtype = FLOAT64.get_or_try_init(py, || numpy()?.getattr("float64").map(Bound::unbind))?.bind(py);
    // Read the array-like as it is first, to refuse what is not real numbers by its kind.
    let as_is = asarray.call1((obj,)).map_err(|e| conversion_error(py, e, what, &type_name()))?;
    let dtype_of = as_is.getattr("dtype")?;
    let kind: String = dtype_of.getattr("kind")?.extract()?;
    if !REAL_KINDS.contains(&kind.as_str()) {
        let name: String = dtype_of.getattr("name")?.extract().unwrap_or_default();
        if kind == "c" {
            return Err(InputTypeError::new_err(format!("{what}: expected real numbers, got complex values (dtype {name})")));
        }
        return Err(InputTypeError::new_err(format!(
            "{what}: expected an array-like of real numbers, got {} of dtype {name} (integers and floats only)",
            type_name()
        )));
    }
    // Refuse what is too large to copy before NumPy tries (a broadcast view can claim terabytes).
    let size: usize = as_is.getattr("size")?.extract()?;
    if size > MAX_RESULT_ELEMENTS {
        return Err(crate::errors::ArgumentError::new_err(format!(
            "{what}: {size} values, more than the {} one call accepts",
            MAX_RESULT_ELEMENTS
        )));
    }
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("dtype", dtype)?;
    kwargs.set_item("order", "C")?;
    let converted = asarray.call((as_is,), Some(&kwargs)).map_err(|e| conversion_error(py, e, what, &type_name()))?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
}

/// A read borrow of argument `what`: refused, with an error naming it, while a call running in
/// another thread (with the GIL released) is writing its result into the same memory (its `out=`).
pub fn read<'py>(a: &Bound<'py, PyArrayDyn<f64>>, what: &str) -> PyResult<numpy::PyReadonlyArrayDyn<'py, f64>> {
    a.try_readonly().map_err(|_| {
        crate::errors::ArgumentError::new_err(format!(
            "{what}: expected an array no other call is writing, got one that a running call is writing its result into (its out=)"
        ))
    })
}

/// A new float64 array of shape `dims` from `numpy.empty`: its values are whatever its memory held,
/// for a caller that writes every one of them. A large result made this way costs no zero-fill in
/// the calling thread (the workers of a threaded batch touch its pages first, in parallel).
pub fn empty_array<'py>(py: Python<'py>, dims: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let empty = EMPTY.get_or_try_init(py, || py.import("numpy")?.getattr("empty").map(Bound::unbind))?.bind(py);
    Ok(empty.call1((pyo3::types::PyTuple::new(py, dims)?,))?.cast_into::<PyArrayDyn<f64>>()?)
}

/// What NumPy's failure to read argument `what` means: too large (MemoryError) is an
/// `ArgumentError`, not numbers (TypeError, ValueError) an `InputTypeError`; anything else (Ctrl-C
/// during a conversion, ...) is raised as it is.
fn conversion_error(py: Python<'_>, e: PyErr, what: &str, type_name: &str) -> PyErr {
    if e.is_instance_of::<pyo3::exceptions::PyMemoryError>(py) {
        crate::errors::ArgumentError::new_err(format!("{what}: too large to convert to float64 ({})", e.value(py)))
    } else if e.is_instance_of::<pyo3::exceptions::PyTypeError>(py) || e.is_instance_of::<pyo3::exceptions::PyValueError>(py) {
        InputTypeError::new_err(format!("{what}: expected an array-like of real numbers, got {type_name} ({})", e.value(py)))
    } else {
        e
    }
}

/// A readable view of a contiguous float64 array (no copy).
pub fn slice<'a>(a: &'a numpy::PyReadonlyArrayDyn<'_, f64>) -> &'a [f64] {
    a.as_slice().expect("as_array returns C-contiguous arrays")
}

/// Whether `q` holds one configuration (`(dof,)`) or a batch (`(N, dof)`); anything else is a
/// [`ShapeError`] naming the expected and received shapes.
pub enum Batch {
    Single,
    Many(usize),
}

pub fn batch_shape(shape: &[usize], item: &[usize], what: &str) -> PyResult<Batch> {
    if shape == item {
        return Ok(Batch::Single);
    }
    if shape.len() == item.len() + 1 && shape[1..] == *item {
        return Ok(Batch::Many(shape[0]));
    }
    let inner = item.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ");
    Err(ShapeError::new_err(format!("{what}: expected shape {} or (N, {inner}), got {}", fmt_shape(item), fmt_shape(shape))))
}

pub fn fmt_shape(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// A 1-D float vector of exactly `len` finite values (names the argument otherwise).
pub fn vector(obj: &Bound<'_, PyAny>, what: &str, len: usize) -> PyResult<Vec<f64>> {
    let v = vector_of_len(obj, what, len)?;
    finite(&v, what)?;
    Ok(v)
}

/// A 1-D float vector of exactly `len` values, NaN and infinity allowed (for values whose
/// non-finiteness is reported elsewhere, as a simulation's divergence).
pub fn vector_of_len(obj: &Bound<'_, PyAny>, what: &str, len: usize) -> PyResult<Vec<f64>> {
    let a = as_array(obj, what)?;
    let shape = a.shape().to_vec();
    if shape != [len] {
        return Err(ShapeError::new_err(format!("{what}: expected shape ({len},), got {}", fmt_shape(&shape))));
    }
    let r = read(&a, what)?;
    Ok(slice(&r).to_vec())
}

/// A 1-D float vector of any length.
pub fn any_vector(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let a = as_array(obj, what)?;
    let shape = a.shape().to_vec();
    if shape.len() != 1 {
        return Err(ShapeError::new_err(format!("{what}: expected a 1-D array, got shape {}", fmt_shape(&shape))));
    }
    let r = read(&a, what)?;
    Ok(slice(&r).to_vec())
}

/// A 4 × 4 rigid transform (orthonormal rotation, last row 0 0 0 1) as an isometry.
pub fn transform(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<nalgebra::IsometryMatrix3<f64>> {
    let a = as_array(obj, what)?;
    let shape = a.shape().to_vec();
    if shape != [4, 4] {
        return Err(ShapeError::new_err(format!("{what}: expected shape (4, 4), got {}", fmt_shape(&shape))));
    }
    let r = read(&a, what)?;
    rigid(slice(&r), what)
}

/// `(N, 4, 4)` rigid transforms; an error names the element, `what[k]`.
pub fn transforms(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<nalgebra::IsometryMatrix3<f64>>> {
    let a = as_array(obj, what)?;
    let shape = a.shape().to_vec();
    if shape.len() != 3 || shape[1..] != [4, 4] {
        return Err(ShapeError::new_err(format!("{what}: expected shape (N, 4, 4), got {}", fmt_shape(&shape))));
    }
    let r = read(&a, what)?;
    slice(&r).chunks_exact(16).enumerate().map(|(k, m)| rigid(m, &format!("{what}[{k}]"))).collect()
}

/// 16 row-major values as a rigid transform: NaN or ±inf is a `NonFiniteError`, anything else that
/// is not a rigid transform an `ArgumentError`, both naming `what`.
fn rigid(m: &[f64], what: &str) -> PyResult<nalgebra::IsometryMatrix3<f64>> {
    finite(m, what)?;
    bravo7_core::model::transform::from_row_major(m).map_err(|message| crate::errors::ArgumentError::new_err(format!("{what}: {message}")))
}

pub fn finite(v: &[f64], what: &str) -> PyResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(NonFiniteError::new_err(format!("{what}: element [{i}] is {}, expected a finite number", v[i]))),
    }
}

/// An optional `(len,)` vector argument.
pub(crate) fn opt_vector(obj: Option<&Bound<'_, PyAny>>, what: &str, len: usize) -> PyResult<Option<Vec<f64>>> {
    obj.map(|o| vector(o, what, len)).transpose()
}

/// A non-negative integer argument `what`, with errors that name it: PyO3's own conversion raises
/// `OverflowError` for a negative number and a `TypeError` whose message leaves the name out.
pub fn count_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<u64> {
    let type_name = || obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    if obj.is_instance_of::<pyo3::types::PyBool>() || !obj.hasattr("__index__")? {
        return Err(InputTypeError::new_err(format!("{what}: expected a non-negative integer, got {}", type_name())));
    }
    let value: i128 = obj.call_method0("__index__")?.extract().map_err(|_| {
        crate::errors::ArgumentError::new_err(format!(
            "{what}: expected a non-negative integer below 2^64, got {}",
            obj.str().map(|s| s.to_string()).unwrap_or_default()
        ))
    })?;
    u64::try_from(value)
        .map_err(|_| crate::errors::ArgumentError::new_err(format!("{what}: expected a non-negative integer below 2^64, got {value}")))
}

/// A real-number argument `what`, with errors that name it: PyO3's own conversion raises a
/// `TypeError` whose message leaves the name out (it only adds a note). Accepts what PyO3 accepts
/// (anything with `__float__`: ints, NumPy scalars); range and NaN checks are the core's.
pub fn real_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    obj.extract::<f64>().map_err(|_| {
        let type_name = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        InputTypeError::new_err(format!("{what}: expected a real number, got {type_name}"))
    })
}

/// Named extractors for `#[pyo3(from_py_with = ...)]`, one per real-number argument of the API;
/// `opt::name` for those whose default is `None`.
pub mod reals {
    use pyo3::prelude::*;

    macro_rules! named_reals {
        ($($name:ident),*) => {$(
            #[doc = concat!("`", stringify!($name), "`: a real number.")]
            pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
                super::real_arg(obj, stringify!($name))
            }
        )*};
    }
    named_reals!(
        mass,
        volume,
        position_tolerance,
        orientation_tolerance,
        min_distance,
        margin,
        t_end,
        dt,
        rtol,
        atol,
        max_speed,
        duration,
        min_singular_value,
        t
    );

    /// Real-number arguments that may be `None`.
    pub mod opt {
        use pyo3::prelude::*;

        macro_rules! named_optional_reals {
            ($($name:ident),*) => {$(
                #[doc = concat!("`", stringify!($name), "`: `None` or a real number.")]
                pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
                    if obj.is_none() {
                        return Ok(None);
                    }
                    super::super::real_arg(obj, stringify!($name)).map(Some)
                }
            )*};
        }
        named_optional_reals!(density, length, radius, drag_normal, drag_axial, drag_linear, added_mass, jaw_stroke, clearance);
    }
}

/// Named extractors for `#[pyo3(from_py_with = ...)]`, one per integer argument of the API.
pub mod counts {
    use pyo3::prelude::*;

    macro_rules! named_counts {
        ($($name:ident),*) => {$(
            #[doc = concat!("`", stringify!($name), "`: a non-negative integer.")]
            pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
                let v = super::count_arg(obj, stringify!($name))?;
                usize::try_from(v).map_err(|_| crate::errors::ArgumentError::new_err(format!("{}: {v} is too large", stringify!($name))))
            }
        )*};
    }
    named_counts!(max_iterations, max_restarts, candidates, threads, attempts, index);

    /// `threads` of a batch call: `None` (the default: automatic) or an integer from 0 (all cores)
    /// to [`MAX_BATCH_THREADS`].
    pub fn threads_opt(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
        if obj.is_none() {
            return Ok(None);
        }
        let t = threads(obj)?;
        if t > MAX_BATCH_THREADS {
            return Err(crate::errors::ArgumentError::new_err(format!(
                "threads: expected None (automatic), 0 (all cores) or at most {MAX_BATCH_THREADS} threads, got {t}"
            )));
        }
        Ok(Some(t))
    }

    /// The most threads a batch call starts (far more than any machine has cores: a bound, so that
    /// `threads=10**9` is an error rather than a billion threads).
    pub const MAX_BATCH_THREADS: usize = 1024;

    /// `seed`: a non-negative integer below 2^64.
    pub fn seed(obj: &Bound<'_, PyAny>) -> PyResult<u64> {
        super::count_arg(obj, "seed")
    }
}

/// Writes `m` (any nalgebra matrix, column-major) row-major into `out`, with row stride `stride`
/// and column offset `offset` (an `(rows, stride)` row-major block): a NumPy item from a core result.
pub fn write_row_major<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::Storage<f64, R, C>>(
    m: &nalgebra::Matrix<f64, R, C, S>,
    out: &mut [f64],
    stride: usize,
    offset: usize,
) {
    for r in 0..m.nrows() {
        for c in 0..m.ncols() {
            out[r * stride + offset + c] = m[(r, c)];
        }
    }
}

/// `(rows, cols)` float64 array from a flat row-major vector.
pub fn matrix<'py>(py: Python<'py>, flat: &[f64], cols: usize) -> PyResult<Bound<'py, PyAny>> {
    let rows = flat.len().checked_div(cols).unwrap_or(0);
    Ok(numpy::PyArray1::from_slice(py, flat).reshape([rows, cols])?.into_any())
}
