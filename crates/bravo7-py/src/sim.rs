//! Simulation classes: references (`Quintic`, `SampledPath`), the built-in controllers, and the
//! result of `Robot.simulate`. The loop itself runs in bravo7-core.

use bravo7_core::data::Data;
use bravo7_core::model::Model;
use bravo7_core::sim::{self, Controller, Integrator, JointController, LimitMode, SimOptions};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use bravo7_core::ik;

use crate::controllers::BuiltinController;
use crate::convert::matrix;
use crate::convert::{transform, vector};
use crate::errors::{core, detach_interruptible, ArgumentError, InputTypeError};
use crate::references::SampledPath;
use crate::robot::Robot;

type Array<'py> = Bound<'py, PyAny>;

/// A Python callable `f(t, q, qd) -> tau` as a controller, called once per control period and once
/// more at the final state (for the last row of `tau`). It runs with the GIL held; a Python error is
/// kept and raised after the run stops.
struct CallableController<'py> {
    f: Bound<'py, PyAny>,
    error: Option<PyErr>,
}

impl Controller for CallableController<'_> {
    fn torque(&mut self, model: &Model, _data: &mut Data, t: f64, q: &[f64], v: &[f64], tau: &mut [f64]) -> bravo7_core::Result<()> {
        let py = self.f.py();
        // Shape and type are checked here; a NaN or infinity is left to the simulator, which
        // reports it as a divergence at this time (as for the built-in laws).
        let result = self
            .f
            .call1((t, PyArray1::from_slice(py, q), PyArray1::from_slice(py, v)))
            .and_then(|out| crate::convert::vector_of_len(&out, "controller's return value", model.dof()));
        match result {
            Ok(x) => {
                tau.copy_from_slice(&x);
                Ok(())
            }
            Err(e) => {
                self.error = Some(e);
                Err(bravo7_core::Error::InvalidArgument { what: "controller".into(), reason: "the Python callable raised".into() })
            }
        }
    }
}

/// The integrator `"auto"` stands for: the core's rule, [`Integrator::for_model`].
pub(crate) fn auto_integrator(model: &Model) -> &'static str {
    Integrator::for_model(model).name()
}

/// An integrator by its name (`"auto"` already resolved by the caller).
pub(crate) fn parse_integrator(name: &str, rtol: f64, atol: f64) -> PyResult<Integrator> {
    Ok(match name {
        "rk4" => Integrator::Rk4,
        "semi_implicit_euler" => Integrator::SemiImplicitEuler,
        "implicit_euler" => Integrator::ImplicitEuler,
        "dormand_prince" => Integrator::DormandPrince { rtol, atol },
        other => {
            return Err(ArgumentError::new_err(format!(
                "integrator: expected 'auto', 'rk4', 'semi_implicit_euler', 'implicit_euler' or 'dormand_prince', got {other:?}"
            )))
        }
    })
}

/// The settings of `Robot.simulate` from its keywords.
#[allow(clippy::too_many_arguments)]
pub(crate) fn options(
    dt: f64,
    integrator: &str,
    rtol: f64,
    atol: f64,
    joint_limits: &str,
    saturate: bool,
    max_speed: f64,
    energy: bool,
) -> PyResult<SimOptions> {
    let integrator = parse_integrator(integrator, rtol, atol)?;
    let limits = match joint_limits {
        "hard_stop" => LimitMode::HardStop,
        "ignore" => LimitMode::Ignore,
        other => return Err(ArgumentError::new_err(format!("joint_limits: expected 'hard_stop' or 'ignore', got {other:?}"))),
    };
    Ok(SimOptions { dt, integrator, limits, saturate, max_speed, record_energy: energy })
}

/// Runs a simulation of `model`: built-in controllers with the GIL released, callables with it held.
/// A failed run: the error, and what was recorded up to the failure (when the run had started).
type Failed = (PyErr, Option<Box<sim::SimResult>>);

pub(crate) fn run(
    py: Python<'_>,
    model: &Model,
    q0: &[f64],
    v0: &[f64],
    t_end: f64,
    controller: Option<&Bound<'_, PyAny>>,
    options: &SimOptions,
) -> Result<sim::SimResult, Failed> {
    // A controller in Rust runs with the GIL released, Ctrl-C checked now and then (an interrupt
    // leaves through detach_interruptible, as a KeyboardInterrupt, without the record).
    let detached = |controller: &mut (dyn Controller + Send)| -> Result<sim::SimResult, Failed> {
        let outcome = detach_interruptible(py, |stop| match sim::simulate_recorded(model, q0, v0, t_end, controller, options, stop) {
            Err((bravo7_core::Error::Interrupted, _)) => Err(bravo7_core::Error::Interrupted),
            other => Ok(other),
        });
        match outcome {
            Ok(Ok(result)) => Ok(result),
            Ok(Err((e, partial))) => Err((core(e), Some(partial))),
            Err(e) => Err((e, None)),
        }
    };
    let fail = |e: PyErr| -> Failed { (e, None) };
    match controller {
        None => detached(&mut JointController::constant(model, vec![0.0; model.dof()]).map_err(|e| fail(core(e)))?),
        Some(c) => {
            if let Ok(b) = c.cast::<BuiltinController>() {
                let b = b.get();
                return match b.own_model(py) {
                    None => detached(&mut b.build(model).map_err(fail)?),
                    Some(own) => detached(
                        &mut sim::WithModel::for_plant(model, Model::clone(&own), b.build(&own).map_err(fail)?)
                            .map_err(|e| fail(core(e)))?,
                    ),
                };
            }
            if !c.is_callable() {
                return Err(fail(InputTypeError::new_err(format!(
                    "controller: expected a built-in controller (ConstantTorque, PDGravity, ComputedTorque, JointImpedance) or a callable f(t, q, qd) -> tau, got {}",
                    c.get_type().name().map(|n| n.to_string()).unwrap_or_default()
                ))));
            }
            let mut callable = CallableController { f: c.clone(), error: None };
            let result = sim::simulate_recorded(model, q0, v0, t_end, &mut callable, options, &mut || false);
            match (result, callable.error) {
                (_, Some(e)) => Err((e, None)),
                (Ok(r), None) => Ok(r),
                (Err((e, partial)), None) => Err((core(e), Some(partial))),
            }
        }
    }
}

/// What ``Robot.simulate`` returns: samples at ``t = 0, dt, …, t_end``. Unpacks as
/// ``t, q, qd, tau = robot.simulate(...)``.
#[pyclass(module = "bravo7._bravo7", frozen)]
pub struct Simulation {
    pub(crate) result: sim::SimResult,
    pub(crate) dof: usize,
    pub(crate) integrator: &'static str,
}

#[pymethods]
impl Simulation {
    /// The integrator that ran (what ``"auto"`` chose, or the one asked for).
    #[getter]
    fn integrator(&self) -> &'static str {
        self.integrator
    }

    /// Times, ``(samples,)`` s.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.result.t)
    }

    /// Positions, ``(samples, dof)``.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Array<'py>> {
        matrix(py, &self.result.q, self.dof)
    }

    /// Velocities, ``(samples, dof)``.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Array<'py>> {
        matrix(py, &self.result.v, self.dof)
    }

    /// Torques applied from each sample to the next (after saturation), ``(samples, dof)``.
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> PyResult<Array<'py>> {
        matrix(py, &self.result.tau, self.dof)
    }

    /// Total energy per sample, ``(samples,)`` J (empty unless ``energy=True``).
    #[getter]
    fn energy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.result.energy)
    }

    /// Control periods in which a torque was clipped to its effort limit.
    #[getter]
    fn saturated_periods(&self) -> usize {
        self.result.saturated_periods
    }

    /// Hard-stop events (a joint put back on a limit).
    #[getter]
    fn limit_stops(&self) -> usize {
        self.result.limit_stops
    }

    /// Forward-dynamics evaluations.
    #[getter]
    fn evaluations(&self) -> usize {
        self.result.evaluations
    }

    /// Writes the run as an MCAP file of ROS 2 messages (``sensor_msgs/msg/JointState`` on
    /// ``/joint_states``, ``tf2_msgs/msg/TFMessage`` on ``/tf``) for Foxglove, Lichtblick or
    /// ``ros2 bag``: ``bravo7.mcap.write_simulation(self, robot, path, **options)``, which says the
    /// options (``start_time``, ``frame_prefix``, ``compression``); docs/logs.md. ``robot`` (the
    /// robot that ran) gives the joint names and the frames. Needs ``pip install bravo7[mcap]``.
    #[pyo3(signature = (path, robot, **options))]
    fn to_mcap(
        slf: &Bound<'_, Self>,
        path: &Bound<'_, PyAny>,
        robot: &Bound<'_, PyAny>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let write = slf.py().import("bravo7.mcap")?.getattr("write_simulation")?;
        write.call((slf, robot, path), options)?;
        Ok(())
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let items = [self.t(py).into_any(), self.q(py)?, self.qd(py)?, self.tau(py)?];
        Ok(PyTuple::new(py, items)?.into_any().try_iter()?.into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(samples={}, t_end={}, saturated_periods={}, limit_stops={}, evaluations={})",
            self.result.t.len(),
            self.result.t.last().copied().unwrap_or(0.0),
            self.result.saturated_periods,
            self.result.limit_stops,
            self.result.evaluations
        )
    }
}
#[pymethods]
impl Robot {
    /// Simulates from ``q0``, ``qd0`` (``(dof,)`` rad, rad/s) for ``t_end`` seconds and returns a
    /// ``Simulation`` sampled every ``dt`` (s): ``t``, ``q``, ``qd``, ``tau`` (and ``energy`` in J
    /// with ``energy=True``); it unpacks as ``t, q, qd, tau``.
    ///
    /// ``controller``: ``None`` (zero torque), a built-in controller (``ConstantTorque``,
    /// ``PDGravity``, ``ComputedTorque``, ``JointImpedance``: the loop runs in Rust with the GIL
    /// released), or a callable ``f(t, q, qd) -> tau`` (called once per period, and once more at the
    /// final state for the last row of ``tau``, with the GIL held: about 2 µs per call on top). The
    /// torque is held over each period of ``dt``; the last sample is at ``round(t_end / dt) · dt``.
    /// ``integrator``: ``"auto"`` (the default: ``"implicit_euler"`` when the robot's joint friction
    /// is on and not zero, ``"rk4"`` otherwise — ``robot.default_integrator``; ``Simulation.integrator``
    /// says which ran), ``"rk4"``, ``"semi_implicit_euler"``, ``"implicit_euler"`` (implicit in the
    /// joint friction: for ``bravo7_mk2``'s stiff actuator friction) or ``"dormand_prince"``
    /// (adaptive, with ``rtol`` and ``atol``). ``joint_limits``: ``"hard_stop"`` (inelastic end stops; ``q0`` must be
    /// within the limits) or ``"ignore"``. ``saturate`` clips torques to the effort limits (counted in
    /// ``saturated_periods``). A non-finite state or a joint faster than ``max_speed`` raises
    /// ``DivergenceError`` with the time; its ``simulation`` attribute is the run up to the last good
    /// sample (a ``Simulation``; the last row of its ``tau`` is NaN).
    #[pyo3(signature = (q0, qd0, t_end, *, dt=1e-3, controller=None, integrator="auto", rtol=1e-8, atol=1e-10, joint_limits="hard_stop", saturate=true, max_speed=1e3, energy=false))]
    #[allow(clippy::too_many_arguments)]
    fn simulate(
        &self,
        py: Python<'_>,
        q0: &Bound<'_, PyAny>,
        qd0: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::reals::t_end)] t_end: f64,
        #[pyo3(from_py_with = crate::convert::reals::dt)] dt: f64,
        controller: Option<&Bound<'_, PyAny>>,
        integrator: &str,
        #[pyo3(from_py_with = crate::convert::reals::rtol)] rtol: f64,
        #[pyo3(from_py_with = crate::convert::reals::atol)] atol: f64,
        joint_limits: &str,
        saturate: bool,
        #[pyo3(from_py_with = crate::convert::reals::max_speed)] max_speed: f64,
        energy: bool,
    ) -> PyResult<crate::sim::Simulation> {
        let model = self.model();
        let n = self.dof;
        let (q0, qd0) = (vector(q0, "q0", n)?, vector(qd0, "qd0", n)?);
        let chosen = if integrator == "auto" { auto_integrator(&model) } else { integrator };
        let options = crate::sim::options(dt, chosen, rtol, atol, joint_limits, saturate, max_speed, energy)?;
        let integrator = match chosen {
            "rk4" => "rk4",
            "semi_implicit_euler" => "semi_implicit_euler",
            "implicit_euler" => "implicit_euler",
            _ => "dormand_prince",
        };
        let result = crate::sim::run(py, &model, &q0, &qd0, t_end, controller, &options).map_err(|(e, partial)| {
            if !e.is_instance_of::<crate::errors::DivergenceError>(py) {
                return e;
            }
            // A run that diverges under an explicit integrator on stiff friction: say what fixes it.
            let e = if auto_integrator(&model) == "implicit_euler" && chosen != "implicit_euler" {
                crate::errors::DivergenceError::new_err(format!(
                    "{}; this robot's joint friction is stiff for integrator={chosen:?} at dt = {dt} s: use integrator='implicit_euler' (what the default 'auto' picks for it)",
                    e.value(py)
                ))
            } else {
                e
            };
            // The run up to its divergence, for plots and post-mortems: ``error.simulation``.
            if let Some(result) = partial {
                if let Ok(record) = Py::new(py, crate::sim::Simulation { result: *result, dof: n, integrator }) {
                    // Setting an attribute on a fresh exception instance cannot fail in practice;
                    // if it did, the error itself is still raised.
                    let _ = e.value(py).setattr("simulation", record);
                }
            }
            e
        })?;
        Ok(crate::sim::Simulation { result, dof: n, integrator })
    }

    /// The integrator ``simulate(..., integrator="auto")`` uses for this robot: ``"implicit_euler"``
    /// when its joint friction is on and not zero (stiff for explicit methods), else ``"rk4"``.
    #[getter]
    fn default_integrator(&self) -> &'static str {
        auto_integrator(&self.model())
    }

    /// A straight line of the tool from its pose at ``q_start`` to ``goal`` (4 × 4, world ← tool) in
    /// ``duration`` seconds, orientation turning about one fixed axis, both with a quintic time
    /// scaling (at rest at both ends), solved by IK warm-started sample to sample every ``dt``.
    /// Returns a ``SampledPath``; raises ``TrajectoryError`` naming the sample where the line leaves
    /// the workspace or the limits, passes a singularity (smallest singular value of the Jacobian
    /// below ``min_singular_value``) or needs a joint beyond its velocity limit. With ``clearance``
    /// (m) every sample must keep every checked collision pair that far apart (as ``ik(clearance=)``):
    /// the line stops short, raising ``TrajectoryError`` naming the first sample that comes closer
    /// and its pair of objects.
    #[pyo3(signature = (q_start, goal, duration, *, dt=1e-3, min_singular_value=1e-3, position_tolerance=1e-6, orientation_tolerance=1e-6, clearance=None))]
    #[allow(clippy::too_many_arguments)]
    fn cartesian_line(
        &self,
        py: Python<'_>,
        q_start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::reals::duration)] duration: f64,
        #[pyo3(from_py_with = crate::convert::reals::dt)] dt: f64,
        #[pyo3(from_py_with = crate::convert::reals::min_singular_value)] min_singular_value: f64,
        #[pyo3(from_py_with = crate::convert::reals::position_tolerance)] position_tolerance: f64,
        #[pyo3(from_py_with = crate::convert::reals::orientation_tolerance)] orientation_tolerance: f64,
        #[pyo3(from_py_with = crate::convert::reals::opt::clearance)] clearance: Option<f64>,
    ) -> PyResult<crate::sim::SampledPath> {
        let model = self.model();
        let q_start = vector(q_start, "q_start", self.dof)?;
        let goal = transform(goal, "goal")?;
        let ik = ik::IkOptions { position_tolerance, orientation_tolerance, clearance, ..Default::default() };
        let options = bravo7_core::sim::LineOptions { dt, min_singular_value, ik };
        let inner = detach_interruptible(py, |stop| {
            let mut data = Data::new(&model);
            bravo7_core::sim::cartesian_line_interruptible(&model, &mut data, &q_start, &goal, duration, &options, stop)
        })?;
        Ok(crate::sim::SampledPath { inner })
    }
}
