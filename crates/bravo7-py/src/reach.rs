//! The Reach serial protocol's codec for Python (`bravo7.reach` wraps it): frames to packets and
//! back, and a stream splitter. The codec itself is `bravo7_reach`.

use bravo7_reach::{FrameReader as CoreReader, Packet, MAX_FRAME};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::errors::ProtocolError;

fn byte(value: i64, what: &str) -> PyResult<u8> {
    u8::try_from(value).map_err(|_| crate::errors::ArgumentError::new_err(format!("{what}: expected an integer in 0..=255, got {value}")))
}

/// The frame of one packet: ``data`` (at most 60 bytes) for ``device_id`` and ``packet_id``
/// (0..=255), COBS-encoded and ended by ``0x00``.
#[pyfunction]
pub fn _reach_encode<'py>(py: Python<'py>, device_id: i64, packet_id: i64, data: &[u8]) -> PyResult<Bound<'py, PyBytes>> {
    let packet = Packet::new(byte(device_id, "device_id")?, byte(packet_id, "packet_id")?, data)
        .map_err(|e| crate::errors::ArgumentError::new_err(format!("data: {e}")))?;
    let mut frame = [0u8; MAX_FRAME];
    let n = packet.encode(&mut frame);
    Ok(PyBytes::new(py, &frame[..n]))
}

/// ``(device_id, packet_id, data)`` of one frame (with or without its ``0x00``); a bad frame (size,
/// COBS, length, CRC) is a ``ProtocolError`` saying which.
#[pyfunction]
pub fn _reach_decode<'py>(py: Python<'py>, frame: &[u8]) -> PyResult<(u8, u8, Bound<'py, PyBytes>)> {
    let packet = Packet::decode(frame).map_err(|e| ProtocolError::new_err(format!("frame: {e}")))?;
    Ok((packet.device_id, packet.packet_id, PyBytes::new(py, packet.data())))
}

/// Splits a byte stream into frames at each ``0x00``, keeping a partial frame for the next bytes.
#[pyclass(module = "bravo7._bravo7")]
#[derive(Default)]
pub struct FrameReader {
    inner: CoreReader,
}

#[pymethods]
impl FrameReader {
    #[new]
    fn new() -> Self {
        FrameReader::default()
    }

    /// The complete frames in what has arrived so far (without their terminators).
    fn feed<'py>(&mut self, py: Python<'py>, data: &[u8]) -> Vec<Bound<'py, PyBytes>> {
        let mut frames = Vec::new();
        self.inner.feed(data, |f| frames.push(PyBytes::new(py, f)));
        frames
    }

    /// Frames dropped because they were longer than a packet can be.
    #[getter]
    fn oversized(&self) -> usize {
        self.inner.oversized
    }
}

/// The protocol's named ids, from the core: ``{"packet_ids": {...}, "modes": {...}, "devices": {...}}``.
#[pyfunction]
pub fn _reach_constants(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    use bravo7_reach::{device as d, mode as m, packet_id as p};
    let packet_ids: &[(&str, u8)] = &[
        ("MODE", p::MODE),
        ("VELOCITY", p::VELOCITY),
        ("POSITION", p::POSITION),
        ("CURRENT", p::CURRENT),
        ("TORQUE", p::TORQUE),
        ("INDEXED_POSITION", p::INDEXED_POSITION),
        ("RELATIVE_POSITION", p::RELATIVE_POSITION),
        ("POSITION_LIMITS", p::POSITION_LIMITS),
        ("VELOCITY_LIMITS", p::VELOCITY_LIMITS),
        ("CURRENT_LIMITS", p::CURRENT_LIMITS),
        ("SAVE", p::SAVE),
        ("REQUEST", p::REQUEST),
        ("SERIAL_NUMBER", p::SERIAL_NUMBER),
        ("MODEL_NUMBER", p::MODEL_NUMBER),
        ("HUMIDITY", p::HUMIDITY),
        ("TEMPERATURE", p::TEMPERATURE),
        ("HARDWARE_STATUS", p::HARDWARE_STATUS),
        ("SOFTWARE_VERSION", p::SOFTWARE_VERSION),
        ("PRESSURE", p::PRESSURE),
        ("VOLTAGE", p::VOLTAGE),
        ("HEARTBEAT_PACKETS", p::HEARTBEAT_PACKETS),
        ("HEARTBEAT_FREQUENCY", p::HEARTBEAT_FREQUENCY),
        ("KM_END_POS", p::KM_END_POS),
        ("KM_END_VEL", p::KM_END_VEL),
        ("KM_END_VEL_LOCAL", p::KM_END_VEL_LOCAL),
        ("BOX_OBSTACLE_1", p::BOX_OBSTACLE_1),
        ("BOX_OBSTACLE_2", p::BOX_OBSTACLE_2),
        ("BOX_OBSTACLE_3", p::BOX_OBSTACLE_3),
        ("BOX_OBSTACLE_4", p::BOX_OBSTACLE_4),
        ("CYLINDER_OBSTACLE_1", p::CYLINDER_OBSTACLE_1),
        ("CYLINDER_OBSTACLE_2", p::CYLINDER_OBSTACLE_2),
        ("CYLINDER_OBSTACLE_3", p::CYLINDER_OBSTACLE_3),
        ("CYLINDER_OBSTACLE_4", p::CYLINDER_OBSTACLE_4),
        ("COLLISION_FLAG", p::COLLISION_FLAG),
        ("COLLISION_COORDINATES", p::COLLISION_COORDINATES),
        ("FORCE_TORQUE", p::FORCE_TORQUE),
    ];
    let modes: &[(&str, u8)] = &[
        ("STANDBY", m::STANDBY),
        ("DISABLE", m::DISABLE),
        ("POSITION", m::POSITION),
        ("VELOCITY", m::VELOCITY),
        ("CURRENT", m::CURRENT),
        ("INDEXED_RELATIVE_POSITION", m::INDEXED_RELATIVE_POSITION),
        ("KINEMATIC_POSITION", m::KINEMATIC_POSITION),
        ("KINEMATIC_VELOCITY", m::KINEMATIC_VELOCITY),
        ("KINEMATIC_VELOCITY_END_EFFECTOR", m::KINEMATIC_VELOCITY_END_EFFECTOR),
        ("POSITION_HOLD", m::POSITION_HOLD),
        ("PASSIVE", m::PASSIVE),
    ];
    let devices: &[(&str, u8)] = &[
        ("JAWS", d::JAWS),
        ("WRIST_ROTATE", d::WRIST_ROTATE),
        ("BASE_ROTATE", d::BASE_ROTATE),
        ("ROUTER", d::ROUTER),
        ("COMPUTER", d::COMPUTER),
        ("ALL", d::ALL),
    ];
    let out = pyo3::types::PyDict::new(py);
    for (key, table) in [("packet_ids", packet_ids), ("modes", modes), ("devices", devices)] {
        let t = pyo3::types::PyDict::new(py);
        for (name, value) in table {
            t.set_item(*name, *value)?;
        }
        out.set_item(key, t)?;
    }
    out.set_item("joint_devices", d::JOINTS.to_vec())?;
    Ok(out)
}

/// ``pose`` (4, 4), base ← tool, m, as the six floats of KM_END_POS ``[x, y, z, yaw, pitch, roll]``
/// (mm, rad; ``R = Rz(yaw) Ry(pitch) Rx(roll)``): the protocol's convention, kept in one place
/// (`bravo7_reach::kinematic`) for the client and the virtual arm. A pose that is not a finite rigid
/// transform is an error naming ``pose``.
#[pyfunction]
pub fn _reach_pose_to_end_pos(pose: &Bound<'_, PyAny>) -> PyResult<[f64; 6]> {
    let pose = crate::convert::transform(pose, "pose")?;
    Ok(bravo7_reach::kinematic::pose_to_end_pos(&pose))
}
