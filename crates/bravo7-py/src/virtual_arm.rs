//! The virtual Reach arm (Bravo 7, Bravo 5, Alpha 5) for Python (`bravo7.reach.VirtualArm` wraps it): a `bravo7-virtual-arm`
//! server running on its own Rust thread, so it keeps its 1 kHz period whatever Python does.

use std::sync::Mutex;

use bravo7_core::sim::Integrator;
use bravo7_virtual_arm::firmware::{FirmwareOptions, JawModel};
use bravo7_virtual_arm::{Serial, ServerOptions, Status, VirtualArm as Server};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::ArgumentError;
use crate::robot::Robot;

/// A running virtual arm (see ``bravo7.reach.VirtualArm``).
#[pyclass(module = "bravo7._bravo7", name = "_VirtualArm")]
pub struct VirtualArmHandle {
    server: Mutex<Option<Server>>,
    dof: usize,
    udp: Option<(String, u16)>,
    serial: Option<String>,
}

fn status_dict<'py>(py: Python<'py>, s: &Status) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time", s.time)?;
    d.set_item("periods", s.periods)?;
    d.set_item("late_periods", s.late_periods)?;
    d.set_item("max_lateness", s.max_lateness)?;
    d.set_item("resyncs", s.resyncs)?;
    d.set_item("real_time_factor", s.real_time_factor)?;
    d.set_item("busy_per_period", s.busy_per_period)?;
    d.set_item("margin", if s.periods > 0 { s.margin() } else { f64::NAN })?;
    d.set_item("clients", s.clients)?;
    d.set_item("send_errors", s.send_errors)?;
    d.set_item("state_errors", s.state_errors)?;
    let c = s.counters;
    let counters = PyDict::new(py);
    for (name, value) in [
        ("packets", c.packets),
        ("sent", c.sent),
        ("commands", c.commands),
        ("crc_errors", c.crc_errors),
        ("cobs_errors", c.cobs_errors),
        ("malformed", c.malformed),
        ("unknown_device", c.unknown_device),
        ("unknown_packet", c.unknown_packet),
        ("bad_payload", c.bad_payload),
        ("non_finite", c.non_finite),
        ("out_of_limits", c.out_of_limits),
        ("ignored", c.ignored),
        ("unreachable", c.unreachable),
        ("unsupported", c.unsupported),
        ("dropped", c.dropped()),
    ] {
        counters.set_item(name, value)?;
    }
    d.set_item("counters", counters)?;
    Ok(d)
}

#[pymethods]
impl VirtualArmHandle {
    /// Starts a virtual arm of ``robot``'s current model. ``udp``: ``"host:port"`` to bind (port 0:
    /// a free one) or None; ``serial``: a device path, ``"pty"`` (a new pseudo-terminal) or None;
    /// ``start``: model ``q`` (dof,), rad; ``trace``: periods to record (0: none); ``jaw_stroke``: m
    /// (default the MK1 jaws' 35 mm); ``torque_per_amp``: (dof,) N·m/A (default the model's actuators',
    /// ``robot.torque_per_amp``; required for a model without them); ``integrator``: None or
    /// ``"auto"`` (the model's: ``robot.default_integrator``), ``"rk4"``, ``"implicit_euler"``,
    /// ``"semi_implicit_euler"``; ``state``: the state file's path (the obstacles kept across a
    /// restart) or None.
    #[new]
    #[pyo3(signature = (robot, *, udp=Some("127.0.0.1:0".to_string()), serial=None, baud=115200, noise=true, seed=0, integrator=None, start=None, trace=0, jaw_stroke=None, torque_per_amp=None, state=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: &Robot,
        udp: Option<String>,
        serial: Option<String>,
        baud: u32,
        noise: bool,
        seed: u64,
        integrator: Option<&str>,
        start: Option<Bound<'_, PyAny>>,
        trace: usize,
        #[pyo3(from_py_with = crate::convert::reals::opt::jaw_stroke)] jaw_stroke: Option<f64>,
        torque_per_amp: Option<Bound<'_, PyAny>>,
        state: Option<std::path::PathBuf>,
    ) -> PyResult<Self> {
        let model = (*robot.model()).clone();
        // None or "auto": the model's integrator (the core's rule, Integrator::for_model).
        let integrator = match integrator {
            None | Some("auto") => None,
            Some("rk4") => Some(Integrator::Rk4),
            Some("implicit_euler") => Some(Integrator::ImplicitEuler),
            Some("semi_implicit_euler") => Some(Integrator::SemiImplicitEuler),
            Some(other) => {
                return Err(ArgumentError::new_err(format!(
                    "integrator: expected 'auto', 'rk4', 'implicit_euler' or 'semi_implicit_euler', got {other:?}"
                )))
            }
        };
        let start = match start {
            Some(q) => Some(crate::convert::vector_of_len(&q, "start", model.dof())?),
            None => None,
        };
        let torque_per_amp = match torque_per_amp {
            Some(k) => Some(crate::convert::vector_of_len(&k, "torque_per_amp", model.dof())?),
            None => None,
        };
        let dof = model.dof();
        let jaw_stroke = jaw_stroke.unwrap_or(JawModel::default().stroke);
        if !(jaw_stroke > 0.0 && jaw_stroke <= 0.3) {
            return Err(ArgumentError::new_err(format!("jaw_stroke: expected an opening in (0, 0.3] m, got {jaw_stroke}")));
        }
        let udp_addr = match &udp {
            Some(text) => Some(
                text.parse::<std::net::SocketAddr>()
                    .map_err(|_| ArgumentError::new_err(format!("udp: expected \"host:port\" with a numeric IP address, got {text:?}")))?,
            ),
            None => None,
        };
        let serial = match serial.as_deref() {
            None => None,
            Some("pty") => Some(Serial::Pty),
            Some(path) => Some(Serial::Path(path.to_string(), baud)),
        };
        let firmware = FirmwareOptions {
            noise,
            seed,
            integrator,
            start,
            jaws: JawModel { stroke: jaw_stroke, ..JawModel::default() },
            torque_per_amp,
        };
        let options = ServerOptions { udp: udp_addr, serial, trace_capacity: trace, state };
        let server = py.detach(|| Server::start(model, firmware, options)).map_err(ArgumentError::new_err)?;
        let udp = server.udp_addr().map(|a| (a.ip().to_string(), a.port()));
        let serial = server.serial_path().map(str::to_string);
        Ok(VirtualArmHandle { server: Mutex::new(Some(server)), dof, udp, serial })
    }

    /// ``(host, port)`` of the UDP socket, or None.
    #[getter]
    fn udp_address(&self) -> Option<(String, u16)> {
        self.udp.clone()
    }

    /// The serial device a client opens, or None.
    #[getter]
    fn serial_path(&self) -> Option<String> {
        self.serial.clone()
    }

    /// True while the arm's loop runs.
    #[getter]
    fn running(&self) -> bool {
        self.server.lock().unwrap_or_else(|e| e.into_inner()).as_ref().is_some_and(|s| s.is_running())
    }

    /// Timekeeping and traffic so far (a dict; ``counters`` inside).
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let guard = self.server.lock().unwrap_or_else(|e| e.into_inner());
        match guard.as_ref() {
            Some(s) => status_dict(py, &s.status()),
            None => Err(ArgumentError::new_err("the virtual arm is stopped")),
        }
    }

    /// The recorded trace: ``t`` (N,), ``q``, ``qd``, ``tau`` (N, dof), ``jaw`` (N,), SI.
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let guard = self.server.lock().unwrap_or_else(|e| e.into_inner());
        let Some(s) = guard.as_ref() else { return Err(ArgumentError::new_err("the virtual arm is stopped")) };
        let t = s.trace();
        let n = t.t.len();
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, t.t))?;
        let dof = self.dof;
        d.set_item("q", PyArray1::from_vec(py, t.q).reshape([n, dof])?)?;
        d.set_item("qd", PyArray1::from_vec(py, t.v).reshape([n, dof])?)?;
        d.set_item("tau", PyArray1::from_vec(py, t.torque).reshape([n, dof])?)?;
        d.set_item("jaw", PyArray1::from_vec(py, t.jaw))?;
        Ok(d)
    }

    /// Stops the loop (idempotent) and returns the final status; an error that stopped the loop
    /// is raised.
    fn stop<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let taken = self.server.lock().unwrap_or_else(|e| e.into_inner()).take();
        match taken {
            Some(mut server) => {
                let status = py
                    .detach(move || server.stop())
                    .map_err(|e| crate::errors::ProtocolError::new_err(format!("the virtual arm stopped: {e}")))?;
                Ok(Some(status_dict(py, &status)?))
            }
            None => Ok(None),
        }
    }
}

/// The firmware's constants Python reports and its tests use: the servo time constants and the
/// reading noise. (The joints' torque per amp is the model's: `Robot.torque_per_amp`.)
#[pyfunction]
pub fn _virtual_arm_constants(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    use bravo7_virtual_arm::firmware as fw;
    let d = PyDict::new(py);
    d.set_item("period", fw::PERIOD)?;
    d.set_item("velocity_time_constant", fw::VELOCITY_TIME_CONSTANT)?;
    d.set_item("integral_time_constant", fw::INTEGRAL_TIME_CONSTANT)?;
    d.set_item("position_time_constant", fw::POSITION_TIME_CONSTANT)?;
    d.set_item("max_joints", fw::MAX_JOINTS)?;
    d.set_item("position_quantum", fw::noise::POSITION_QUANTUM)?;
    Ok(d)
}
