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
create_exception!(bravo7, ArgumentError, Bravo7Error, "An option, name, count or range argument is out of what the call accepts.");
create_exception!(bravo7, ModelError, Bravo7Error, "A model description is invalid.");
create_exception!(
    bravo7,
    ProtocolError,
    Bravo7Error,
    "Bytes that are not a packet of the Reach serial protocol (size, COBS, length or CRC)."
);
create_exception!(bravo7, UrdfError, ModelError, "A URDF document cannot be read or does not describe a usable chain.");
create_exception!(
    bravo7,
    DivergenceError,
    Bravo7Error,
    "A simulation diverged (non-finite or implausibly fast state); the message gives the time."
);
create_exception!(
    bravo7,
    TrajectoryError,
    Bravo7Error,
    "A trajectory cannot be followed: it leaves the workspace or the limits, or crosses a singularity."
);

/// Maps a core error to the matching Python exception. `row` is the configuration's index in a
/// batch call, so that errors report the element as `[row, column]`.
pub fn to_py(e: Error, row: Option<usize>) -> PyErr {
    match e {
        Error::SizeMismatch { .. } => ShapeError::new_err(e.to_string()),
        Error::NonFinite { what, index, value } => {
            let at = match row {
                Some(r) => format!("[{r}, {index}]"),
                None => format!("[{index}]"),
            };
            NonFiniteError::new_err(format!("{what}: element {at} is {value}, expected a finite number"))
        }
        Error::Urdf(_) => UrdfError::new_err(e.to_string()),
        Error::Diverged { .. } => DivergenceError::new_err(e.to_string()),
        Error::Trajectory(_) => TrajectoryError::new_err(e.to_string()),
        Error::InvalidArgument { .. } => ArgumentError::new_err(e.to_string()),
        Error::NonFiniteResult { .. } => NonFiniteError::new_err(e.to_string()),
        _ => ModelError::new_err(e.to_string()),
    }
}

/// Shorthand: a core error with no batch shape.
pub fn core(e: Error) -> PyErr {
    to_py(e, None)
}

/// Runs `f` with the GIL released, handing it a callback that says whether a Python signal handler
/// has raised (Ctrl-C) since; the core's long calls ask it now and then and stop with
/// `Error::Interrupted`, which becomes that exception here.
pub fn detach_interruptible<T: Send>(
    py: pyo3::Python<'_>,
    f: impl FnOnce(&mut dyn FnMut() -> bool) -> bravo7_core::Result<T> + Send,
) -> pyo3::PyResult<T> {
    let mut pending: Option<PyErr> = None;
    let result = py.detach(|| {
        let mut interrupted = || {
            pyo3::Python::attach(|py| match py.check_signals() {
                Ok(()) => false,
                Err(e) => {
                    pending = Some(e);
                    true
                }
            })
        };
        f(&mut interrupted)
    });
    match result {
        Err(Error::Interrupted) => Err(pending.unwrap_or_else(|| pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted"))),
        other => other.map_err(core),
    }
}
