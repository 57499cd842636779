//! `Robot.view()`: the 3-D view in the browser, which is Python (`bravo7.viewer`, on viser).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::robot::Robot;

#[pymethods]
impl Robot {
    /// A 3-D view of this robot in the browser: ``bravo7.viewer.View(robot, **options)`` (see it for
    /// the options: ``host`` default 127.0.0.1, ``port`` default a free one (a given port that is
    /// busy is an error), ``q`` the first pose, ``show`` a list of groups to draw, ``frames``
    /// (``"tool"`` or ``"all"``), ``water_surface`` (m, world z), ``label`` (the page's title),
    /// ``meshes`` (your own URDF, whose visual meshes are drawn) and ``package_dirs``). Open its
    /// ``url``; ``close()`` it or use it in a ``with``. Needs viser: ``pip install "bravo7[view]"``.
    #[pyo3(signature = (**options))]
    fn view<'py>(slf: &Bound<'py, Self>, options: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyAny>> {
        let view = slf.py().import("bravo7.viewer")?.getattr("View")?;
        view.call((slf,), options)
    }
}
