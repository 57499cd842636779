//! `Robot.optimize_motion`: the core's trajectory optimiser (box-constrained iLQR with an augmented
//! Lagrangian on the goal), run with the GIL released, and its result as an `OptimalMotion`.

use bravo7_core::optimize::{optimize_motion_interruptible, MotionProblem, OptimalMotion as CoreMotion, OptimizeOptions};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{matrix, vector};
use crate::robot::Robot;

/// A minimum-effort motion from ``Robot.optimize_motion``: the torques held over each period and
/// the states the simulator reaches with them.
#[pyclass(module = "bravo7", frozen)]
pub struct OptimalMotion {
    motion: CoreMotion,
    dof: usize,
    dt: f64,
    integrator: &'static str,
}

#[pymethods]
impl OptimalMotion {
    /// Times of the states, ``(steps + 1,)`` s (``k dt``).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let samples = self.motion.q.len() / self.dof;
        PyArray1::from_iter(py, (0..samples).map(|k| k as f64 * self.dt))
    }

    /// Positions ``(steps + 1, dof)``, rad, at every period boundary.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix(py, &self.motion.q, self.dof)
    }

    /// Velocities ``(steps + 1, dof)``, rad/s.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix(py, &self.motion.v, self.dof)
    }

    /// Torques ``(steps, dof)``, N·m, row ``k`` held over ``[k dt, (k + 1) dt)``.
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix(py, &self.motion.tau, self.dof)
    }

    /// The control period, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// The integrator of the optimiser's (and the re-simulation's) step.
    #[getter]
    fn integrator(&self) -> &'static str {
        self.integrator
    }

    /// The objective ``Σ dt Σ_j w_j τ_j²``: A²·s with the actuators' weights ``1 / k_j²``.
    #[getter]
    fn effort(&self) -> f64 {
        self.motion.effort
    }

    /// The effort weights ``w_j`` used, ``(dof,)``.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.motion.weights)
    }

    /// ``max(|q_N − goal|∞, |q̇_N|∞)`` at the end (rad, rad/s).
    #[getter]
    fn goal_error(&self) -> f64 {
        self.motion.goal_error
    }

    /// The largest excursion beyond a joint's bounds: into a position limit's margin (rad) or
    /// beyond a velocity limit (rad/s); 0 when clear.
    #[getter]
    fn limit_violation(&self) -> f64 {
        self.motion.limit_violation
    }

    /// Whether the goal tolerance was met and the last inner solve converged.
    #[getter]
    fn converged(&self) -> bool {
        self.motion.converged
    }

    /// Every iLQR iteration: dicts with ``outer``, ``effort``, ``goal_error``,
    /// ``limit_violation``, ``step`` (the line search's; 0 when no step was taken) and
    /// ``regularization``.
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.motion
            .history
            .iter()
            .map(|h| {
                let d = PyDict::new(py);
                d.set_item("outer", h.outer)?;
                d.set_item("effort", h.effort)?;
                d.set_item("goal_error", h.goal_error)?;
                d.set_item("limit_violation", h.limit_violation)?;
                d.set_item("step", h.step)?;
                d.set_item("regularization", h.regularization)?;
                Ok(d)
            })
            .collect()
    }

    /// A few lines for a report: iterations, effort, final error, limits, convergence.
    fn report(&self) -> String {
        let m = &self.motion;
        let outer = m.history.last().map_or(0, |h| h.outer + 1);
        format!(
            "iLQR ({}, dt = {} s): {} iterations in {outer} augmented-Lagrangian rounds; effort {:.6e}; final error {:.2e}; largest excursion beyond the joint bounds {:.2e} (rad or rad/s); {}",
            self.integrator,
            self.dt,
            m.history.len(),
            m.effort,
            m.goal_error,
            m.limit_violation,
            if m.converged { "converged" } else { "NOT converged" }
        )
    }

    fn __repr__(&self) -> String {
        format!("OptimalMotion({})", self.report())
    }
}

#[pymethods]
impl Robot {
    /// The joint torques that move the arm from ``start`` at rest to ``goal`` at rest in
    /// ``duration`` seconds with the least actuator effort ``Σ dt Σ_j w_j τ_j²``, under the robot's
    /// dynamics (its medium, payload, friction), within its torque limits (exactly), its joint
    /// position limits (a penalty beyond ``limit_margin`` inside them) and velocity limits (a penalty): box-constrained iLQR on the
    /// simulator's own step, with an augmented Lagrangian on the goal. ``weights``: ``(dof,)``, default
    /// ``1 / k_j²`` from the actuators' torque per amp (the squared motor currents, A²·s), else 1.
    /// ``initial_tau``: ``(steps, dof)`` warm start, ``steps = round(duration / dt)`` (default: the
    /// holding torque at ``start``). ``integrator``: as ``step_derivatives`` (``"auto"`` as
    /// ``simulate``). Re-simulating ``motion.tau`` with ``simulate`` at the same ``dt`` and
    /// integrator (no saturation, limits ignored) gives ``motion.q``.
    #[pyo3(signature = (start, goal, duration, *, dt=0.01, integrator="auto", weights=None, initial_tau=None, goal_tolerance=1e-6, cost_tolerance=1e-6, max_iterations=400, limit_margin=0.02))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments
    fn optimize_motion(
        &self,
        py: Python<'_>,
        start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        duration: f64,
        dt: f64,
        integrator: &str,
        weights: Option<&Bound<'_, PyAny>>,
        initial_tau: Option<&Bound<'_, PyAny>>,
        goal_tolerance: f64,
        cost_tolerance: f64,
        max_iterations: usize,
        limit_margin: f64,
    ) -> PyResult<OptimalMotion> {
        let n = self.dof;
        let model = self.model();
        let chosen = if integrator == "auto" {
            bravo7_core::sim::Integrator::for_model(&model)
        } else {
            crate::sim::parse_integrator(integrator, 1e-8, 1e-10)?
        };
        for (what, x) in [("goal_tolerance", goal_tolerance), ("cost_tolerance", cost_tolerance), ("limit_margin", limit_margin)] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(crate::errors::ArgumentError::new_err(format!("{what}: expected a finite value ≥ 0, got {x}")));
            }
        }
        let problem = MotionProblem {
            start: vector(start, "start", n)?,
            goal: vector(goal, "goal", n)?,
            duration,
            dt,
            integrator: chosen,
            weights: weights.map(|w| vector(w, "weights", n)).transpose()?,
        };
        // The step and the duration first: the warm start's expected shape depends on them.
        if !(dt.is_finite() && dt > 0.0) {
            return Err(crate::errors::ArgumentError::new_err(format!("dt: expected a positive, finite period in seconds, got {dt}")));
        }
        if !(duration.is_finite() && duration >= dt) {
            return Err(crate::errors::ArgumentError::new_err(format!(
                "duration: expected a finite time of at least one period dt = {dt}, got {duration}"
            )));
        }
        let warm = match initial_tau {
            None => None,
            Some(t) => {
                let a = crate::convert::as_array(t, "initial_tau")?;
                let steps = (duration / dt).round().min(usize::MAX as f64) as usize;
                let shape = numpy::PyUntypedArrayMethods::shape(&a).to_vec();
                if shape != [steps, n] {
                    return Err(crate::errors::ShapeError::new_err(format!(
                        "initial_tau: expected shape ({steps}, {n}) (round(duration / dt) periods), got {}",
                        crate::convert::fmt_shape(&shape)
                    )));
                }
                let r = crate::convert::read(&a, "initial_tau")?;
                Some(crate::convert::slice(&r).to_vec())
            }
        };
        let options = OptimizeOptions { goal_tolerance, cost_tolerance, max_iterations, limit_margin, ..OptimizeOptions::default() };
        let motion = crate::errors::detach_interruptible(py, |stop| {
            optimize_motion_interruptible(&model, &problem, &options, warm.as_deref(), stop)
        })?;
        Ok(OptimalMotion { motion, dof: n, dt, integrator: chosen.name() })
    }
}
