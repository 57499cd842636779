//! Pickling a `Robot`: the model in postcard behind a versioned header, validated again on load.

use bravo7_core::model::{Model, StoredModelWithoutActuators, StoredModelWithoutGeometry};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::errors::{core, ModelError};
use crate::robot::Robot;

/// What `__reduce__` returns: the rebuilding function and its arguments.
type Reduced<'py> = (Bound<'py, PyAny>, (Bound<'py, PyBytes>, Vec<String>));

#[pymethods]
impl Robot {
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        let mut bytes = PICKLE_MAGIC.to_vec();
        bytes.extend(postcard::to_stdvec(&*self.model()).map_err(|e| ModelError::new_err(format!("cannot serialise the model: {e}")))?);
        let rebuild = py.import("bravo7._bravo7")?.getattr("_robot_from_bytes")?;
        Ok((rebuild, (PyBytes::new(py, &bytes), self.notes.clone())))
    }
}

/// What a pickled model's bytes start with: the format's name and version. The rest is the model
/// in postcard (a maintained serde format); the derived dynamic parameters are not in it and are
/// rebuilt, and the model is validated again, on load. Format 3 stores the model's collision
/// geometry (format 2 added its actuators).
const PICKLE_MAGIC: &[u8] = b"bravo7-model/3\n";

/// Format 2: the model as stored before it carried collision geometry; such a pickle loads without it.
const PICKLE_MAGIC_2: &[u8] = b"bravo7-model/2\n";

/// Format 1: the model as stored before it carried actuators; such a pickle loads without them.
const PICKLE_MAGIC_1: &[u8] = b"bravo7-model/1\n";

/// Rebuilds a pickled Robot (validating the model again). `data` is the pickled payload (bytes,
/// bytearray or memoryview).
#[pyfunction]
pub fn _robot_from_bytes(data: &Bound<'_, PyAny>, notes: &Bound<'_, PyAny>) -> PyResult<Robot> {
    let notes: Vec<String> =
        if notes.is_instance_of::<pyo3::types::PyString>() { None } else { notes.extract().ok() }.ok_or_else(|| {
            crate::errors::InputTypeError::new_err(format!(
                "notes: expected a list of str, got {}",
                notes.get_type().name().map(|n| n.to_string()).unwrap_or_default()
            ))
        })?;
    let bytes: Vec<u8> = if let Ok(b) = data.cast::<PyBytes>() {
        b.as_bytes().to_vec()
    } else if data.is_instance_of::<pyo3::types::PyByteArray>() || data.is_instance_of::<pyo3::types::PyMemoryView>() {
        // Buffers only: `bytes(n)` of an int would allocate n bytes.
        data.py().import("builtins")?.getattr("bytes")?.call1((data,))?.extract::<Vec<u8>>()?
    } else {
        return Err(crate::errors::InputTypeError::new_err(format!(
            "data: expected the bytes of a pickled Robot (bytes, bytearray or memoryview), got {}",
            data.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        )));
    };
    let malformed = |e: postcard::Error| ModelError::new_err(format!("data: malformed pickled model: {e}"));
    let (model, rest): (Model, &[u8]) = if let Some(body) = bytes.strip_prefix(PICKLE_MAGIC) {
        postcard::take_from_bytes(body).map_err(malformed)?
    } else if let Some(body) = bytes.strip_prefix(PICKLE_MAGIC_2) {
        let (stored, rest): (StoredModelWithoutGeometry, &[u8]) = postcard::take_from_bytes(body).map_err(malformed)?;
        (Model::try_from(stored).map_err(core)?, rest)
    } else if let Some(body) = bytes.strip_prefix(PICKLE_MAGIC_1) {
        let (stored, rest): (StoredModelWithoutActuators, &[u8]) = postcard::take_from_bytes(body).map_err(malformed)?;
        (Model::try_from(stored).map_err(core)?, rest)
    } else {
        return Err(ModelError::new_err("data: not a pickled bravo7 Robot of a known format (its header is missing or different)"));
    };
    if !rest.is_empty() {
        return Err(ModelError::new_err(format!("data: malformed pickled model: {} bytes after its end", rest.len())));
    }
    Ok(Robot::new(model.validated().map_err(core)?, notes))
}
