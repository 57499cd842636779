//! The map between the arm's own joint readings (encoders, the Reach protocol) and a model's `q`.

use serde::{Deserialize, Serialize};

use crate::error::{invalid, Error, Result};

/// Maps the arm's own joint readings (encoders, the Reach protocol) to the model's `q` and back:
/// `q[i] = sign[i] · reading[i] + offset[i]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EncoderMap {
    /// `+1` or `-1` per joint.
    pub sign: Vec<f64>,
    /// Offset per joint, rad (or m).
    pub offset: Vec<f64>,
}

impl EncoderMap {
    /// Model variables from arm readings. Both slices have the model's dof.
    pub fn to_model(&self, reading: &[f64], q: &mut [f64]) -> Result<()> {
        crate::error::check_vector("reading", reading, self.sign.len())?;
        if q.len() != self.sign.len() {
            return Err(Error::SizeMismatch { what: "q", expected: self.sign.len(), got: q.len() });
        }
        for i in 0..q.len() {
            q[i] = self.sign[i] * reading[i] + self.offset[i];
        }
        Ok(())
    }

    /// Arm readings from model variables (the inverse of [`EncoderMap::to_model`]).
    pub fn to_reading(&self, q: &[f64], reading: &mut [f64]) -> Result<()> {
        crate::error::check_vector("q", q, self.sign.len())?;
        if reading.len() != self.sign.len() {
            return Err(Error::SizeMismatch { what: "reading", expected: self.sign.len(), got: reading.len() });
        }
        for i in 0..q.len() {
            reading[i] = self.sign[i] * (q[i] - self.offset[i]);
        }
        Ok(())
    }
}

pub(crate) fn validate_encoder(map: &EncoderMap, dof: usize) -> Result<()> {
    if map.sign.len() != dof || map.offset.len() != dof {
        return Err(invalid("encoder map", format!("needs {dof} signs and offsets, got {} and {}", map.sign.len(), map.offset.len())));
    }
    for (i, (&s, &o)) in map.sign.iter().zip(&map.offset).enumerate() {
        if s != 1.0 && s != -1.0 {
            return Err(invalid(format!("encoder map joint {}", i + 1), format!("sign must be +1 or -1, got {s}")));
        }
        if !o.is_finite() {
            return Err(invalid(format!("encoder map joint {}", i + 1), format!("offset must be finite, got {o}")));
        }
    }
    Ok(())
}
