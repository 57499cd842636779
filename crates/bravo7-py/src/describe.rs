//! What a `Robot` says of its model: names, limits, actuators, bodies, the DH table, the encoder
//! map, and the model as URDF or MJCF text.

use bravo7_core::model::dh::{DhConvention, RowKind};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::robot::{Array1, Robot};

#[pymethods]
impl Robot {
    /// Model name.
    #[getter]
    fn name(&self) -> String {
        self.model().name().to_string()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.model().dof()
    }

    /// Joint names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model().joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Lower position limits, shape (dof,), rad or m (-inf where none).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model().lower())
    }

    /// Upper position limits, shape (dof,), rad or m (+inf where none).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model().upper())
    }

    /// A posture inside the joint limits to start from, shape (dof,), rad or m: the middle of each
    /// joint's range, 1 rad (or m) inside a joint limited on one side only, 0 for a joint without
    /// limits. On the Bravo 7 presets that is one physical pose (the arm forward, shoulder, elbow and
    /// wrist bent about 90°); on ``thesis``, whose ±π ranges put the middle at the straight,
    /// singular q = 0, it is ``bravo7``'s home in the thesis's variables (the same pose).
    #[getter]
    fn home<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let model = self.model();
        let mut q = middle_of_range(&model);
        if model.name() == "thesis" {
            // The thesis's Table 6.2 is the 2020 table without its joint offsets: q_thesis = q + θ.
            let physical = bravo7_core::model::presets::bravo7().map_err(crate::errors::core)?;
            let table = physical.dh_table().expect("the bravo7 preset is built from a DH table");
            let offsets = table.rows.iter().filter(|r| matches!(r.kind, RowKind::Revolute)).map(|r| r.theta);
            q = middle_of_range(&physical).iter().zip(offsets).map(|(x, theta)| x + theta).collect();
        }
        Ok(PyArray1::from_vec(py, q))
    }

    /// Speed limits, shape (dof,), rad/s or m/s (+inf where none).
    #[getter]
    fn velocity_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model().joints().iter().map(|j| j.limits.velocity).collect())
    }

    /// Torque or force limits, shape (dof,), N·m or N (+inf where none).
    #[getter]
    fn effort_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model().joints().iter().map(|j| j.limits.effort).collect())
    }

    /// Which joints are continuous (wrap around), shape (dof,).
    #[getter]
    fn continuous(&self) -> Vec<bool> {
        self.model().joints().iter().map(|j| j.continuous).collect()
    }

    /// Joint torque per motor current of each joint, shape (dof,), N·m/A: the arm's actuators'
    /// ``torque_constant × gear_ratio`` (an ideal gearbox), or None for a model without actuators
    /// (a DH table or URDF; the presets carry their document's).
    #[getter]
    fn torque_per_amp<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.model().torque_per_amp().map(|k| PyArray1::from_vec(py, k))
    }

    /// The motors' torque constants, shape (dof,), N·m/A at the motor, or None without actuators.
    #[getter]
    fn torque_constant<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.model().actuators().map(|a| PyArray1::from_iter(py, a.iter().map(|x| x.torque_constant)))
    }

    /// The gearboxes' ratios (motor turns per joint turn), shape (dof,), or None without actuators.
    #[getter]
    fn gear_ratio<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.model().actuators().map(|a| PyArray1::from_iter(py, a.iter().map(|x| x.gear_ratio)))
    }

    /// Total mass of the bodies, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model().total_mass()
    }

    /// The bodies: a list of dicts with ``name``, ``joint`` (0-based index of the joint whose link frame
    /// holds it, or None for the fixed base), ``mass`` (kg), ``com`` (m, in that link frame),
    /// ``inertia`` (3 × 3 about the COM, kg·m², standard signs), ``volume`` (m³),
    /// ``center_of_buoyancy`` (m).
    #[getter]
    fn bodies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for b in self.model().bodies() {
            let d = PyDict::new(py);
            d.set_item("name", &b.name)?;
            d.set_item("joint", b.joint)?;
            d.set_item("mass", b.inertia.mass)?;
            d.set_item("com", PyArray1::from_slice(py, b.inertia.com.as_slice()))?;
            let i = b.inertia.inertia_com;
            let rows: Vec<Vec<f64>> = (0..3).map(|r| (0..3).map(|c| i[(r, c)]).collect()).collect();
            d.set_item("inertia", PyArray2::from_vec2(py, &rows)?)?;
            d.set_item("volume", b.volume)?;
            d.set_item("center_of_buoyancy", PyArray1::from_slice(py, b.center_of_buoyancy.as_slice()))?;
            match &b.hydrodynamics {
                None => d.set_item("hydrodynamics", py.None())?,
                Some(h) => {
                    let hd = PyDict::new(py);
                    hd.set_item("center", PyArray1::from_slice(py, h.center.as_slice()))?;
                    hd.set_item("axis", PyArray1::from_slice(py, h.axis.as_slice()))?;
                    hd.set_item("length", h.length)?;
                    hd.set_item("radius", h.radius)?;
                    hd.set_item("drag_normal", h.drag_normal)?;
                    hd.set_item("drag_axial", h.drag_axial)?;
                    hd.set_item("drag_linear", h.drag_linear)?;
                    hd.set_item("added_mass", h.added_mass)?;
                    d.set_item("hydrodynamics", hd)?;
                }
            }
            list.append(d)?;
        }
        Ok(list)
    }

    /// The collision objects on the model's frames (empty for a DH table or URDF; the presets carry
    /// their manufacturer URDF's ``<collision>`` primitives, docs/collision.md): a list of dicts with
    /// ``name``, ``frame`` (the index ``frame_pose`` takes: 0 the base, k link frame k, dof + 1 the
    /// tool; ``"world"`` for an obstacle in the world frame), ``placement`` (4 × 4, frame ← shape, m), ``shape`` (``"sphere"``, ``"capsule"``,
    /// ``"cylinder"``, ``"box"``, ``"half_space"`` or ``"tank_wall"``) and its sizes in m:
    /// ``radius`` and ``length`` (a capsule's without its caps, a cylinder's full), ``size`` (a box's
    /// full sides).
    #[getter]
    fn collision_objects<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        use bravo7_core::collision::Shape;
        use bravo7_core::model::Frame;
        let model = self.model();
        let list = PyList::empty(py);
        for o in model.collision_geometry().objects() {
            let d = PyDict::new(py);
            d.set_item("name", &o.name)?;
            match o.frame {
                Frame::Base => d.set_item("frame", 0)?,
                Frame::Link(i) => d.set_item("frame", i + 1)?,
                Frame::Tool => d.set_item("frame", model.dof() + 1)?,
                Frame::World => d.set_item("frame", "world")?,
            }
            let m = o.placement.to_homogeneous();
            let rows: Vec<Vec<f64>> = (0..4).map(|r| (0..4).map(|c| m[(r, c)]).collect()).collect();
            d.set_item("placement", PyArray2::from_vec2(py, &rows)?)?;
            d.set_item("shape", o.shape.kind())?;
            match o.shape {
                Shape::Sphere { radius } | Shape::TankWall { radius } => d.set_item("radius", radius)?,
                Shape::Capsule { radius, length } | Shape::Cylinder { radius, length } => {
                    d.set_item("radius", radius)?;
                    d.set_item("length", length)?;
                }
                Shape::Cuboid { size } => d.set_item("size", PyArray1::from_slice(py, size.as_slice()))?,
                Shape::HalfSpace => {}
            }
            list.append(d)?;
        }
        Ok(list)
    }

    /// The allowed (never checked) pairs of collision objects, as ``(i, j)`` indices into
    /// ``collision_objects`` with ``i < j``, sorted: the parts of one link, neighbouring links, and
    /// the pairs a preset measured in contact (docs/collision.md).
    #[getter]
    fn allowed_collision_pairs(&self) -> Vec<(usize, usize)> {
        self.model().collision_geometry().allowed_pairs().to_vec()
    }

    /// The DH table the model was built from (None for URDF models): a dict with ``convention`` and
    /// arrays ``d``, ``theta`` (offset or constant angle), ``a``, ``alpha`` (m, rad) and ``joint_types``.
    #[getter]
    fn dh_table<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let model = self.model();
        let Some(t) = model.dh_table() else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item(
            "convention",
            match t.convention {
                DhConvention::Standard => "standard",
                DhConvention::Modified => "modified",
            },
        )?;
        d.set_item("d", PyArray1::from_vec(py, t.rows.iter().map(|r| r.d).collect()))?;
        d.set_item("theta", PyArray1::from_vec(py, t.rows.iter().map(|r| r.theta).collect()))?;
        d.set_item("a", PyArray1::from_vec(py, t.rows.iter().map(|r| r.a).collect()))?;
        d.set_item("alpha", PyArray1::from_vec(py, t.rows.iter().map(|r| r.alpha).collect()))?;
        let kinds: String = t
            .rows
            .iter()
            .map(|r| match r.kind {
                RowKind::Revolute => 'R',
                RowKind::Prismatic => 'P',
                RowKind::Fixed => 'F',
            })
            .collect();
        d.set_item("joint_types", kinds)?;
        Ok(Some(d))
    }

    /// Notes from the URDF reader (empty for other models).
    #[getter]
    fn import_notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// The encoder map as ``(sign, offset)`` arrays, or None.
    #[getter]
    fn encoder_map<'py>(&self, py: Python<'py>) -> Option<(Array1<'py>, Array1<'py>)> {
        self.model().encoder().map(|m| (PyArray1::from_slice(py, &m.sign), PyArray1::from_slice(py, &m.offset)))
    }

    /// The model as URDF text: kinematics, limits and inertials in URDF's conventions (inertia about
    /// the COM, standard product signs), with links ``base_link``, ``link1..``, ``frame0..`` and ``tool``.
    /// Buoyancy, drag and friction have no URDF element and are not written. Each collision object is
    /// a ``<collision name=...>`` of the link of its frame (``frame0``, ``frame{k}``, ``tool``) with
    /// its placement as ``<origin>``; a capsule as the same solid, a cylinder and two end spheres
    /// (``name/cylinder``, ``name/end0``, ``name/end1``); half-spaces, tank walls and world objects
    /// have no URDF element and are listed in an XML comment by index. The allowed pairs are in
    /// ``to_srdf()``.
    fn to_urdf(&self) -> String {
        self.model().to_urdf()
    }

    /// The allowed collision pairs as SRDF text for the links of ``to_urdf()`` (for Pinocchio's
    /// ``removeCollisionPairsFromXML``): a ``<disable_collisions>`` for every pair of links between
    /// which every object pair is allowed. A link pair with some object pairs allowed and some
    /// checked is not written (SRDF works per link pair); a comment counts them.
    fn to_srdf(&self) -> String {
        self.model().to_srdf()
    }

    /// The model as MJCF (MuJoCo XML) text, for ``mujoco.MjModel.from_xml_string``: a body
    /// ``link{i}`` per joint in the joint's frame (z along its axis) with its hinge or slide joint and
    /// the combined inertial of its bodies (the payload on the last), ``range`` from the limits,
    /// ``armature``, ``damping`` = viscous friction, ``frictionloss`` = Coulomb friction (MuJoCo's is a
    /// hard, constraint-based dry friction, not bravo7's smooth tanh), a ``<motor>`` per joint with
    /// ``ctrlrange`` ±effort limit, sites ``frame0..`` and ``tool``, and ``<option>`` with the medium's
    /// gravity, density and current (``wind``), SI units, world axes. In water, buoyancy is exact
    /// (a ``gravcomp`` body at each joint's centre of buoyancy); drag and added mass become MuJoCo's
    /// ellipsoid fluid model on the drag cylinders, which is not bravo7's (see docs/mujoco.md). Each
    /// collision object is a geom ``collision{k}`` (``k`` its index; group 3) in its frame's body
    /// (capsule, cylinder, box, sphere; a world or base half-space as a ``plane``), with one
    /// ``<contact><pair>`` per checked pair; a tank wall or a half-space on a moving link has no MJCF
    /// form and is listed in an XML comment.
    fn to_mjcf(&self) -> String {
        self.model().to_mjcf()
    }
}

/// The middle of each joint's range; 1 inside a one-sided limit; 0 without limits.
fn middle_of_range(model: &bravo7_core::model::Model) -> Vec<f64> {
    model
        .joints()
        .iter()
        .map(|j| match (j.limits.lower.is_finite(), j.limits.upper.is_finite()) {
            (true, true) => 0.5 * (j.limits.lower + j.limits.upper),
            (true, false) => j.limits.lower + 1.0,
            (false, true) => j.limits.upper - 1.0,
            (false, false) => 0.0,
        })
        .collect()
}
