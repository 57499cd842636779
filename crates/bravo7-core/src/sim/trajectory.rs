//! Joint-space references for the controllers: a held configuration, quintic point-to-point
//! motions, and sampled paths (straight Cartesian lines solved by IK sample to sample).

use std::f64::consts::{PI, TAU};

use nalgebra::{IsometryMatrix3, Rotation3, SymmetricEigen, UnitQuaternion, Vector6};
use serde::{Deserialize, Serialize};

use crate::data::Data;
use crate::error::{bad_argument, check_vector, Error, Result};
use crate::ik::{self, IkOptions};
use crate::jacobian::tool_acceleration_bias;
use crate::jacobian::{tool_jacobian, JacobianFrame};
use crate::kinematics::forward_kinematics;
use crate::model::Model;

/// Quintic time scaling `s(u) = 10u³ − 15u⁴ + 6u⁵` on `u ∈ [0, 1]` and its first two derivatives
/// with respect to `u`: zero velocity and acceleration at both ends.
pub fn quintic_scaling(u: f64) -> (f64, f64, f64) {
    let u = u.clamp(0.0, 1.0);
    let (u2, u3) = (u * u, u * u * u);
    (u3 * (10.0 - 15.0 * u + 6.0 * u2), 30.0 * u2 * (1.0 - u) * (1.0 - u), 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u))
}

/// A quintic point-to-point motion in joint space, from `start` at t = 0 to `goal` at
/// `t = duration`, at rest at both ends; held at `goal` afterwards.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Quintic {
    /// Start configuration (dof), rad or m.
    pub start: Vec<f64>,
    /// Goal configuration (dof), rad or m.
    pub goal: Vec<f64>,
    /// Duration, s (0: the goal at once).
    pub duration: f64,
}

impl Quintic {
    /// A motion of the given `duration` (s, ≥ 0).
    pub fn new(start: Vec<f64>, goal: Vec<f64>, duration: f64) -> Result<Self> {
        check_vector("goal", &goal, start.len())?;
        crate::error::check_finite("start", &start)?;
        // Between 0 (the goal at once) and a nanosecond, the accelerations (1/T²) overflow.
        if !(duration == 0.0 || (duration >= 1e-9 && duration.is_finite())) {
            return Err(bad_argument("duration", format!("expected 0 or a finite duration ≥ 1e-9 s, got {duration}")));
        }
        Ok(Quintic { start, goal, duration })
    }

    /// The shortest motion whose peak joint speeds (15/8 · |Δq| / T for a quintic) stay within
    /// `speed_fraction` (0, 1] of the model's velocity limits. Joints without a finite limit do not
    /// constrain it; if none has one, an error asks for a duration.
    pub fn time_scaled(model: &Model, start: Vec<f64>, goal: Vec<f64>, speed_fraction: f64) -> Result<Self> {
        model.check_q("start", &start)?;
        model.check_q("goal", &goal)?;
        if !(speed_fraction > 0.0 && speed_fraction <= 1.0) {
            return Err(bad_argument("speed_fraction", format!("expected a value in (0, 1], got {speed_fraction}")));
        }
        if model.joints().iter().all(|j| !j.limits.velocity.is_finite()) {
            return Err(bad_argument("model", "has no finite velocity limit to scale the motion by; give a duration"));
        }
        let duration = start
            .iter()
            .zip(&goal)
            .zip(model.joints())
            .filter(|(_, j)| j.limits.velocity.is_finite())
            .map(|((a, b), j)| 15.0 / 8.0 * (b - a).abs() / (speed_fraction * j.limits.velocity))
            .fold(0.0, f64::max);
        Quintic::new(start, goal, duration)
    }

    fn sample(&self, t: f64, q: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        if self.duration <= 0.0 || t >= self.duration {
            q.copy_from_slice(&self.goal);
            v.fill(0.0);
            a.fill(0.0);
            return;
        }
        let (s, ds, dds) = quintic_scaling(t / self.duration);
        let inv = 1.0 / self.duration;
        for i in 0..q.len() {
            let d = self.goal[i] - self.start[i];
            q[i] = self.start[i] + s * d;
            v[i] = ds * inv * d;
            a[i] = dds * inv * inv * d;
        }
    }
}

/// A joint path sampled every `dt` from t = 0: positions, velocities and accelerations. Between
/// samples it is interpolated linearly; after the last sample it holds the last position at rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampledPath {
    /// Sample spacing, s.
    pub dt: f64,
    /// Positions, samples × dof, row-major.
    pub q: Vec<f64>,
    /// Velocities, same layout.
    pub v: Vec<f64>,
    /// Accelerations, same layout.
    pub a: Vec<f64>,
    dof: usize,
}

impl SampledPath {
    /// A path from positions, velocities and accelerations (each `samples × dof`, row-major, at
    /// least 2 samples) every `dt` seconds.
    pub fn new(dof: usize, dt: f64, q: Vec<f64>, v: Vec<f64>, a: Vec<f64>) -> Result<Self> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(bad_argument("dt", format!("expected a finite step > 0 s, got {dt}")));
        }
        if dof == 0 || !q.len().is_multiple_of(dof) || q.len() < 2 * dof {
            return Err(bad_argument("q", format!("expected at least 2 samples of {dof} values, got {} values", q.len())));
        }
        for (what, x) in [("q", &q), ("qd", &v), ("qdd", &a)] {
            if x.len() != q.len() {
                return Err(bad_argument(what, format!("expected {} values (as q), got {}", q.len(), x.len())));
            }
            crate::error::check_finite(what, x)?;
        }
        Ok(SampledPath { dt, q, v, a, dof })
    }

    /// A path from positions alone (`samples × dof`, row-major): velocities by central differences
    /// (one-sided at the ends), accelerations by second differences (those of the neighbouring
    /// interior sample at the ends; zero with only 2 samples). Differences amplify noise in the
    /// positions by 1/dt²: prefer [`SampledPath::new`] with exact derivatives where known.
    pub fn from_positions(dof: usize, dt: f64, q: Vec<f64>) -> Result<Self> {
        let checked = SampledPath::new(dof, dt, q.clone(), vec![0.0; q.len()], vec![0.0; q.len()])?;
        let m = checked.samples();
        let (mut v, mut a) = (checked.v, checked.a);
        for k in 0..m {
            let (lo, hi) = (k.saturating_sub(1), (k + 1).min(m - 1));
            let mid = k.clamp(1, (m - 2).max(1)); // the interior sample whose second difference is used
            for i in 0..dof {
                v[k * dof + i] = (q[hi * dof + i] - q[lo * dof + i]) / ((hi - lo) as f64 * dt);
                if m >= 3 {
                    a[k * dof + i] = (q[(mid + 1) * dof + i] - 2.0 * q[mid * dof + i] + q[(mid - 1) * dof + i]) / (dt * dt);
                }
            }
        }
        SampledPath::new(dof, dt, q, v, a)
    }

    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.q.len() / self.dof
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.dof
    }

    fn sample(&self, t: f64, q: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        let n = self.dof;
        let last = self.samples() - 1;
        let x = (t / self.dt).max(0.0);
        if x >= last as f64 {
            q.copy_from_slice(&self.q[last * n..]);
            v.fill(0.0);
            a.fill(0.0);
            return;
        }
        let k = x.floor() as usize;
        let w = x - k as f64;
        for i in 0..n {
            let lerp = |s: &[f64]| (1.0 - w) * s[k * n + i] + w * s[(k + 1) * n + i];
            q[i] = lerp(&self.q);
            v[i] = lerp(&self.v);
            a[i] = lerp(&self.a);
        }
    }
}

/// What a controller follows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Reference {
    /// A fixed configuration, at rest.
    Hold(Vec<f64>),
    /// A quintic point-to-point motion.
    Quintic(Quintic),
    /// A sampled path.
    Sampled(SampledPath),
}

impl Reference {
    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        match self {
            Reference::Hold(q) => q.len(),
            Reference::Quintic(p) => p.start.len(),
            Reference::Sampled(p) => p.dof,
        }
    }

    /// When the motion ends, s (0 for a hold).
    pub fn duration(&self) -> f64 {
        match self {
            Reference::Hold(_) => 0.0,
            Reference::Quintic(p) => p.duration,
            Reference::Sampled(p) => (p.samples() - 1) as f64 * p.dt,
        }
    }

    /// Position, velocity and acceleration at time `t` (each `dof` long). No allocation.
    pub fn sample(&self, t: f64, q: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        match self {
            Reference::Hold(h) => {
                q.copy_from_slice(h);
                v.fill(0.0);
                a.fill(0.0);
            }
            Reference::Quintic(p) => p.sample(t, q, v, a),
            Reference::Sampled(p) => p.sample(t, q, v, a),
        }
    }
}

/// Settings of [`cartesian_line`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineOptions {
    /// Sample spacing, s (default 1e-3).
    pub dt: f64,
    /// Smallest singular value of the tool Jacobian (world frame, its linear rows in m/rad, angular
    /// in rad/rad) accepted on the path (default 1e-3).
    pub min_singular_value: f64,
    /// IK settings for each sample (restarts are switched off: a restart could jump to another branch).
    pub ik: IkOptions,
}

/// The most samples a sampled path may hold (time, q, q̇ and q̈ per sample: 200 MB at six joints).
pub const MAX_PATH_SAMPLES: usize = 1_000_000;

impl Default for LineOptions {
    fn default() -> Self {
        LineOptions { dt: 1e-3, min_singular_value: 1e-3, ik: IkOptions::default() }
    }
}

/// A straight line of the tool from its pose at `q_start` to `goal` (world ← tool) in `duration`
/// seconds: the origin moves on the segment and the orientation turns about one fixed axis
/// (`R(s) = R₀ exp(s log(R₀ᵀ R₁))`, the SO(3) geodesic), both with the quintic time scaling, so the
/// tool starts and stops at rest. Each sample is solved by IK warm-started from the previous one;
/// its joint velocity and acceleration come from the line's exact tool velocity and acceleration
/// through the Jacobian (`q̇ = J⁺ ẋ`, `q̈ = J⁺ (ẍ − J̇ q̇)`).
///
/// Errors name the sample and time where the path cannot be followed: IK does not converge (the line
/// leaves the workspace or the joint limits), the Jacobian's smallest singular value falls below
/// `min_singular_value` (a singularity), or a joint would exceed its velocity limit (lengthen the
/// duration; near a singularity, the edge of the workspace included, joint speeds grow without bound,
/// so this is often the first sign of one). With `options.ik.clearance` set, every sample must keep
/// it ([`IkOptions::clearance`]): the line stops short with an error naming the first sample that
/// comes closer and the pair of objects (a straight line has no room to slide along an obstacle;
/// plan around it, e.g. with IK to a waypoint, and check the whole path with
/// [`crate::clearance::check_path`]).
pub fn cartesian_line(
    model: &Model,
    data: &mut Data,
    q_start: &[f64],
    goal: &IsometryMatrix3<f64>,
    duration: f64,
    options: &LineOptions,
) -> Result<SampledPath> {
    cartesian_line_interruptible(model, data, q_start, goal, duration, options, &mut || false)
}

/// [`cartesian_line`], asking `interrupted` every [`super::INTERRUPT_PERIODS`] samples whether to
/// stop (then [`Error::Interrupted`]).
pub fn cartesian_line_interruptible(
    model: &Model,
    data: &mut Data,
    q_start: &[f64],
    goal: &IsometryMatrix3<f64>,
    duration: f64,
    options: &LineOptions,
    interrupted: &mut dyn FnMut() -> bool,
) -> Result<SampledPath> {
    let n = model.dof();
    model.check_q("q_start", q_start)?;
    if !(duration > 0.0 && duration.is_finite()) {
        return Err(bad_argument("duration", format!("expected a finite duration > 0 s, got {duration}")));
    }
    if !(options.dt > 0.0 && options.dt <= duration) {
        return Err(bad_argument("dt", format!("expected a step in (0, duration = {duration}] s, got {}", options.dt)));
    }
    let samples = (duration / options.dt).round() + 1.0;
    if !(samples <= MAX_PATH_SAMPLES as f64) {
        return Err(bad_argument(
            "dt",
            format!("duration / dt + 1 = {samples:.3e} samples, more than the {MAX_PATH_SAMPLES} (MAX_PATH_SAMPLES) a sampled path may hold: lengthen dt"),
        ));
    }
    if !(options.min_singular_value.is_finite() && options.min_singular_value >= 0.0) {
        return Err(bad_argument("min_singular_value", format!("expected a finite number >= 0, got {}", options.min_singular_value)));
    }
    crate::model::transform::check_tool_target(goal).map_err(|message| bad_argument("goal", message))?;
    let start = *forward_kinematics(model, data, q_start)?;
    let turn = UnitQuaternion::from_rotation_matrix(&(start.rotation.inverse() * goal.rotation)).scaled_axis();
    let steps = (duration / options.dt).round().max(1.0) as usize;
    let mut ik_workspace = ik::IkWorkspace::new(model);
    let dt = duration / steps as f64;
    let ik_options = IkOptions { max_restarts: 0, ..options.ik };
    let mut q = Vec::with_capacity((steps + 1) * n);
    let (mut v, mut a) = (Vec::with_capacity((steps + 1) * n), Vec::with_capacity((steps + 1) * n));
    q.extend_from_slice(q_start);
    // The tool's velocity and acceleration along the line are known exactly: ẋ = ṡ [Δp; R₀ turn]
    // (the axis is fixed, so ẍ = s̈ [Δp; R₀ turn]); the joints' follow from q̇ = J⁺ ẋ and
    // q̈ = J⁺ (ẍ − J̇ q̇), not from differences of IK solutions (whose 1e-6 jitter over dt² is noise).
    let delta_p = goal.translation.vector - start.translation.vector;
    let delta_w = start.rotation * turn;
    let direction = Vector6::new(delta_p.x, delta_p.y, delta_p.z, delta_w.x, delta_w.y, delta_w.z);
    let derivatives = |q_k: &[f64], t: f64, data: &mut Data, v: &mut Vec<f64>, a: &mut Vec<f64>| -> Result<()> {
        let (_, ds, dds) = quintic_scaling(t / duration);
        let (s_dot, s_ddot) = (ds / duration, dds / (duration * duration));
        let svd = tool_jacobian(model, data, q_k, JacobianFrame::World)?.clone().svd(true, true);
        let qd = svd.solve(&(direction * s_dot), 1e-12).map_err(|e| Error::Trajectory(format!("t = {t:.4} s: {e}")))?;
        let bias = tool_acceleration_bias(model, data, q_k, qd.as_slice())?;
        let qdd = svd.solve(&(direction * s_ddot - bias), 1e-12).map_err(|e| Error::Trajectory(format!("t = {t:.4} s: {e}")))?;
        v.extend(qd.iter());
        a.extend(qdd.iter());
        Ok(())
    };
    derivatives(q_start, 0.0, data, &mut v, &mut a)?;
    let mut sol = vec![0.0; n];
    for k in 1..=steps {
        if k % super::INTERRUPT_PERIODS == 0 && interrupted() {
            return Err(Error::Interrupted);
        }
        let t = k as f64 * dt;
        let (s, _, _) = quintic_scaling(t / duration);
        let pose = IsometryMatrix3::from_parts(
            (start.translation.vector + s * (goal.translation.vector - start.translation.vector)).into(),
            start.rotation * Rotation3::from_scaled_axis(s * turn),
        );
        let previous = &q[(k - 1) * n..k * n];
        let report = ik::solve(model, &mut ik_workspace, &pose, previous, &mut sol, &ik_options)?;
        if !report.converged && ik_options.clearance.is_some() {
            // Whether the clearance is what stops the line: the pose solved without it, and its
            // closest pair there.
            let free = IkOptions { clearance: None, ..ik_options };
            if ik::solve(model, &mut ik_workspace, &pose, previous, &mut sol, &free)?.converged {
                let closest = crate::clearance::closest_pair(model, data, &sol)?;
                let objects = model.collision_geometry().objects();
                if let Some(c) = closest {
                    return Err(Error::Trajectory(format!(
                        "sample {k} (t = {t:.4} s, {:.1} % along the line): the line comes closer than the clearance {} m: '{}' and '{}' would be {:.4} m apart",
                        100.0 * s,
                        ik_options.clearance.unwrap_or(f64::NAN),
                        objects[c.first].name,
                        objects[c.second].name,
                        c.distance.distance
                    )));
                }
            }
        }
        if !report.converged {
            return Err(Error::Trajectory(format!(
                "sample {k} (t = {t:.4} s, {:.1} % along the line): IK did not converge (position error {:.3e} m, orientation error {:.3e} rad): the line leaves the workspace or the joint limits",
                100.0 * s,
                report.position_error,
                report.orientation_error
            )));
        }
        // IK returns continuous joints wrapped to [−π, π): the path keeps them unwrapped, each the
        // value nearest its previous sample, so that a wrist roll turning through ±π is no jump.
        for (i, j) in model.joints().iter().enumerate() {
            if j.continuous {
                let step = (sol[i] - previous[i] + PI).rem_euclid(TAU) - PI;
                sol[i] = previous[i] + step;
            }
        }
        let jac = tool_jacobian(model, data, &sol, JacobianFrame::World)?;
        // The smallest of the Jacobian's min(6, dof) singular values (JᵀJ is dof × dof: for an arm of
        // fewer than six joints JJᵀ is singular everywhere).
        let jtj = jac.transpose() * jac;
        let sigma_min = SymmetricEigen::new(jtj).eigenvalues.min().max(0.0).sqrt();
        if sigma_min < options.min_singular_value {
            return Err(Error::Trajectory(format!(
                "sample {k} (t = {t:.4} s, {:.1} % along the line): the path crosses a singularity (smallest singular value of the Jacobian {sigma_min:.3e} < {:.3e})",
                100.0 * s,
                options.min_singular_value
            )));
        }
        for (i, j) in model.joints().iter().enumerate() {
            let speed = (sol[i] - previous[i]).abs() / dt;
            // A sample-to-sample speed is a mean over the step: allow the step's rounding.
            if speed > j.limits.velocity * (1.0 + 1e-6) {
                return Err(Error::Trajectory(format!(
                    "sample {k} (t = {t:.4} s, {:.1} % along the line): joint {} ({}) would move at {speed:.3} rad/s, above its velocity limit {:.3} rad/s: lengthen the duration, or the path passes near a singularity (the boundary of the workspace is one)",
                    100.0 * s,
                    i + 1,
                    j.name,
                    j.limits.velocity
                )));
            }
        }
        derivatives(&sol, t, data, &mut v, &mut a)?;
        q.extend_from_slice(&sol);
    }
    SampledPath::new(n, dt, q, v, a)
}
