//! Python exceptions and the mapping from core errors.
//!
//! All are `ValueError` subclasses, so `except ValueError` catches every bad input.

use bravo7_core::Error;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

create_exception!(bravo7, Bravo7Error, PyValueError, "Base class of bravo7's errors (a ValueError).");
create_exception!(bravo7, ShapeError, Bravo7Error, "An array argument has the wrong shape or length.");
create_exception!(bravo7, NonFiniteError, Bravo7Error, "An array argument contains NaN or infinity.");
create_exception!(bravo7, InputTypeError, Bravo7Error, "An argument is not a real number or array of real numbers.");
create_exception!(bravo7, ModelError, Bravo7Error, "A model description is invalid.");
create_exception!(bravo7, UrdfError, ModelError, "A URDF document cannot be read or does not describe a usable chain.");

/// Maps a core error to the matching Python exception. For a batch call, `batch` gives the Python
/// argument's name and shape, so that errors name the argument as the caller wrote it and report
/// the element as `[row, column]` instead of a flat index.
pub fn to_py(e: Error, batch: Option<(&str, &[usize])>) -> PyErr {
    let shape = batch.map(|b| b.1);
    // The core names a batch argument "qs"; Python users passed it under another name.
    let rename = |what: &'static str| -> String {
        match batch {
            Some((arg, _)) if what == "qs" => arg.to_string(),
            _ => what.to_string(),
        }
    };
    match e {
        Error::SizeMismatch { what, expected, got } => ShapeError::new_err(format!("{}: expected {expected} values, got {got}", rename(what))),
        Error::NonFinite { what, index, value } => {
            let what = rename(what);
            let at = match shape {
                Some(dims) if dims.len() > 1 => {
                    let mut rest = index;
                    let mut idx = vec![0; dims.len()];
                    for (k, d) in dims.iter().enumerate().rev() {
                        idx[k] = rest % d;
                        rest /= d;
                    }
                    format!("{idx:?}")
                }
                _ => format!("[{index}]"),
            };
            NonFiniteError::new_err(format!("{what}: element {at} is {value}, expected a finite number"))
        }
        Error::Urdf(_) => UrdfError::new_err(e.to_string()),
        _ => ModelError::new_err(e.to_string()),
    }
}

/// Shorthand: a core error with no batch shape.
pub fn core(e: Error) -> PyErr {
    to_py(e, None)
}
