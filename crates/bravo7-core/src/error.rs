//! The one error type of the core.
//!
//! Hot calls (kinematics, Jacobians) only produce the variants with `&'static str` names and numbers,
//! so building an error never allocates there. Model construction may allocate its messages.

/// Everything that can go wrong in bravo7-core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input slice or matrix has the wrong length or shape.
    #[error("{what}: expected {expected} values, got {got}")]
    SizeMismatch {
        /// Name of the argument.
        what: &'static str,
        /// Expected number of values.
        expected: usize,
        /// Received number of values.
        got: usize,
    },
    /// An input contains NaN or ±inf.
    #[error("{what}: element {index} is {value}, expected a finite number")]
    NonFinite {
        /// Name of the argument.
        what: &'static str,
        /// Flat index of the first offending element.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A model description is invalid (bad inertia, limits, DH table, ...).
    #[error("invalid model: {what}: {reason}")]
    InvalidModel {
        /// The item that is wrong, e.g. `"joint 3 limits"` or `"body link2 inertia"`.
        what: String,
        /// What is wrong with it, with the expected and received values.
        reason: String,
    },
    /// A URDF document could not be read or does not describe a usable chain.
    #[error("URDF: {0}")]
    Urdf(String),
    /// An argument other than a model is out of its range (a step size, a gain, a duration, ...).
    #[error("{what}: {reason}")]
    InvalidArgument {
        /// Name of the argument.
        what: String,
        /// What was expected and what was received.
        reason: String,
    },
    /// A simulation diverged: its state became non-finite or implausibly fast.
    #[error("simulation diverged at t = {time} s: {reason}")]
    Diverged {
        /// Simulated time of the step where it was detected, s.
        time: f64,
        /// What was detected.
        reason: String,
    },
    /// A computation overflowed: its inputs were finite but too large (or the model too extreme) for
    /// its result to be finite. Never returned as a silent NaN.
    #[error("{what}: the result is not finite (element {index} is {value}); the inputs {inputs} are too large for the model")]
    NonFiniteResult {
        /// The computation, e.g. `"rnea"`.
        what: &'static str,
        /// The arguments that may be too large, e.g. `"q, qd, qdd"`.
        inputs: &'static str,
        /// Flat index of the first non-finite element of the result.
        index: usize,
        /// That element.
        value: f64,
    },
    /// A long call was stopped by its caller (e.g. Ctrl-C in Python) before it finished.
    #[error("interrupted")]
    Interrupted,
    /// A trajectory cannot be followed: it leaves the workspace or the limits, or crosses a singularity.
    #[error("trajectory: {0}")]
    Trajectory(String),
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `values` has `expected` elements, all finite.
#[inline]
pub(crate) fn check_vector(what: &'static str, values: &[f64], expected: usize) -> Result<()> {
    if values.len() != expected {
        return Err(Error::SizeMismatch { what, expected, got: values.len() });
    }
    check_finite(what, values)
}

/// Checks that every element of `values` is finite.
#[inline]
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite { what, index, value: values[index] }),
    }
}

/// Checks that a computed result is finite: inputs that are finite but huge (or a tampered model)
/// make NaN or ±inf, which is reported, never returned.
#[inline]
pub(crate) fn check_result(what: &'static str, inputs: &'static str, values: &[f64]) -> Result<()> {
    // Fast path, vectorised over eight independent lanes: `x · 0` is 0 for every finite x and NaN
    // for NaN and ±inf, so the sums stay 0 exactly when every value is finite.
    let mut lanes = [0.0f64; 8];
    let chunks = values.chunks_exact(8);
    let rest = chunks.remainder();
    for chunk in chunks {
        for k in 0..8 {
            lanes[k] += chunk[k] * 0.0;
        }
    }
    if lanes.iter().chain(rest).fold(0.0, |acc, x| acc + x * 0.0) == 0.0 {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFiniteResult { what, inputs, index, value: values[index] }),
    }
}

/// Shorthand for an [`Error::InvalidModel`].
pub(crate) fn invalid(what: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::InvalidModel { what: what.into(), reason: reason.into() }
}

/// Shorthand for an [`Error::InvalidArgument`].
pub(crate) fn bad_argument(what: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::InvalidArgument { what: what.into(), reason: reason.into() }
}
