//! Building a `Robot`: the presets, DH tables and URDF.

use bravo7_core::model::dh::{DhConvention, DhRow, DhTable, RowKind};
use bravo7_core::model::{presets, urdf, JointLimits};
use pyo3::prelude::*;

use crate::convert::{any_vector, opt_vector, transform, vector};
use crate::errors::{core, ArgumentError, ShapeError};
use crate::robot::Robot;

/// The most rows a DH table may have (moving rows are bounded further by the core's MAX_DOF).
const MAX_DH_ROWS: usize = 1024;

#[pymethods]
impl Robot {
    /// The thesis's model (Table 6.2 and Appendix D), in SI, to reproduce its published numbers.
    #[staticmethod]
    fn thesis() -> PyResult<Self> {
        Ok(Robot::new(presets::thesis().map_err(core)?, vec![]))
    }

    /// The Reach Bravo 7 from the manufacturer's 2020 document (the default, physically faithful model).
    #[staticmethod]
    fn bravo7() -> PyResult<Self> {
        Ok(Robot::new(presets::bravo7().map_err(core)?, vec![]))
    }

    /// The Reach Bravo 7 MK2 from the manufacturer's 2022 (V2.0) document.
    #[staticmethod]
    fn bravo7_mk2() -> PyResult<Self> {
        Ok(Robot::new(presets::bravo7_mk2().map_err(core)?, vec![]))
    }

    /// The Reach Bravo 7 MK2 with the wrist force-torque sensor (the V2.0 document's FT tables).
    #[staticmethod]
    fn bravo7_mk2_ft() -> PyResult<Self> {
        Ok(Robot::new(presets::bravo7_mk2_ft().map_err(core)?, vec![]))
    }

    /// The four-joint Reach Bravo 5 MK2 (the V2.0 document, §2).
    #[staticmethod]
    fn bravo5_mk2() -> PyResult<Self> {
        Ok(Robot::new(presets::bravo5_mk2().map_err(core)?, vec![]))
    }

    /// The four-joint Reach Alpha 5 (Blueprint Lab's Alpha V7 document, 2022).
    #[staticmethod]
    fn alpha5() -> PyResult<Self> {
        Ok(Robot::new(presets::alpha5().map_err(core)?, vec![]))
    }

    /// A preset by name, one of ``bravo7.PRESETS``: "thesis", "bravo7", "bravo7_mk2",
    /// "bravo7_mk2_ft", "bravo5_mk2" or "alpha5".
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        match presets::by_name(name) {
            Some(m) => Ok(Robot::new(m.map_err(core)?, vec![])),
            None => Err(ArgumentError::new_err(format!("name: expected one of {:?}, got {name:?}", presets::PRESET_NAMES))),
        }
    }

    /// A model from a DH table. Arrays have one entry per row (m, rad):
    ///
    /// - ``d``, ``a``, ``alpha``: the row parameters; ``offset``: θ offset of revolute rows, d offset
    ///   of prismatic rows, the constant θ of fixed rows (default 0);
    /// - ``joint_types``: a string or list of "R" (revolute), "P" (prismatic), "F" (fixed), default all "R";
    /// - ``convention``: "standard" (distal: Rz(θ) Tz(d) Tx(a) Rx(α)) or "modified" (Craig: Rx(α) Tx(a) Rz(θ) Tz(d));
    /// - ``base``, ``tool``: 4 × 4 transforms world ← frame 0 and last frame ← tool (default identity);
    /// - ``joint_names``, ``lower``, ``upper``, ``velocity_limit``, ``effort_limit``: one per moving
    ///   row (limits default to none, i.e. ±inf).
    #[staticmethod]
    #[pyo3(signature = (d, a, alpha, offset=None, joint_types=None, convention="standard", base=None, tool=None, joint_names=None, lower=None, upper=None, velocity_limit=None, effort_limit=None, name="dh"))]
    #[allow(clippy::too_many_arguments)]
    fn from_dh(
        d: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
        alpha: &Bound<'_, PyAny>,
        offset: Option<&Bound<'_, PyAny>>,
        joint_types: Option<&Bound<'_, PyAny>>,
        convention: &str,
        base: Option<&Bound<'_, PyAny>>,
        tool: Option<&Bound<'_, PyAny>>,
        joint_names: Option<Vec<String>>,
        lower: Option<&Bound<'_, PyAny>>,
        upper: Option<&Bound<'_, PyAny>>,
        velocity_limit: Option<&Bound<'_, PyAny>>,
        effort_limit: Option<&Bound<'_, PyAny>>,
        name: &str,
    ) -> PyResult<Self> {
        let d = any_vector(d, "d")?;
        let rows = d.len();
        // Fixed rows do not count towards MAX_DOF; bound the table before anything is built from it.
        if rows > MAX_DH_ROWS {
            return Err(ArgumentError::new_err(format!("d: a DH table has at most {MAX_DH_ROWS} rows, got {rows}")));
        }
        crate::convert::finite(&d, "d")?;
        let a = vector(a, "a", rows)?;
        let alpha = vector(alpha, "alpha", rows)?;
        let offset = opt_vector(offset, "offset", rows)?.unwrap_or_else(|| vec![0.0; rows]);
        let kinds: Vec<RowKind> = match joint_types {
            None => vec![RowKind::Revolute; rows],
            Some(t) => {
                let letters: Vec<String> = match t.extract::<String>() {
                    Ok(s) => s.chars().map(String::from).collect(),
                    Err(_) => t.extract::<Vec<String>>().map_err(|_| {
                        crate::errors::InputTypeError::new_err(format!(
                            "joint_types: expected a string or a list of \"R\", \"P\", \"F\", got {}",
                            t.get_type().name().map(|n| n.to_string()).unwrap_or_default()
                        ))
                    })?,
                };
                if letters.len() != rows {
                    return Err(ShapeError::new_err(format!("joint_types: expected {rows} entries, got {}", letters.len())));
                }
                letters
                    .iter()
                    .map(|l| match l.to_ascii_uppercase().as_str() {
                        "R" => Ok(RowKind::Revolute),
                        "P" => Ok(RowKind::Prismatic),
                        "F" => Ok(RowKind::Fixed),
                        other => Err(ArgumentError::new_err(format!("joint_types: expected \"R\", \"P\" or \"F\", got {other:?}"))),
                    })
                    .collect::<PyResult<_>>()?
            }
        };
        let convention = match convention {
            "standard" => DhConvention::Standard,
            "modified" => DhConvention::Modified,
            other => return Err(ArgumentError::new_err(format!("convention: expected \"standard\" or \"modified\", got {other:?}"))),
        };
        let table_rows = (0..rows).map(|i| DhRow::from_table(kinds[i], d[i], a[i], alpha[i], offset[i])).collect();
        let mut table = DhTable::new(name, convention, table_rows);
        let moving = table.dof();
        if let Some(b) = base {
            table.base = transform(b, "base")?;
        }
        if let Some(t) = tool {
            table.tool = transform(t, "tool")?;
        }
        table.joint_names = joint_names;
        let lo = opt_limits(lower, "lower", moving)?;
        let hi = opt_limits(upper, "upper", moving)?;
        let ve = opt_limits(velocity_limit, "velocity_limit", moving)?;
        let ef = opt_limits(effort_limit, "effort_limit", moving)?;
        if lo.is_some() || hi.is_some() || ve.is_some() || ef.is_some() {
            let pick = |v: &Option<Vec<f64>>, i: usize, default: f64| v.as_ref().map_or(default, |v| v[i]);
            table.limits = Some(
                (0..moving)
                    .map(|i| JointLimits {
                        lower: pick(&lo, i, f64::NEG_INFINITY),
                        upper: pick(&hi, i, f64::INFINITY),
                        velocity: pick(&ve, i, f64::INFINITY),
                        effort: pick(&ef, i, f64::INFINITY),
                    })
                    .collect(),
            );
        }
        Ok(Robot::new(table.build().map_err(core)?, vec![]))
    }

    /// A model from URDF: ``source`` is a file path or the XML text itself. ``base_link`` defaults to
    /// the root link, ``tip_link`` (the tool frame) to the only leaf below the base. What the reader
    /// had to interpret is listed in ``import_notes``.
    #[staticmethod]
    #[pyo3(signature = (source, base_link=None, tip_link=None))]
    fn from_urdf(py: Python<'_>, source: &Bound<'_, PyAny>, base_link: Option<&str>, tip_link: Option<&str>) -> PyResult<Self> {
        let text: String = if let Ok(s) = source.extract::<String>() {
            s
        } else {
            // os.PathLike
            let not_a_source = || {
                crate::errors::InputTypeError::new_err(format!(
                    "source: expected a file path (str or os.PathLike) or URDF text, got {}",
                    source.get_type().name().map(|n| n.to_string()).unwrap_or_default()
                ))
            };
            let fspath = py.import("os")?.getattr("fspath")?.call1((source,)).map_err(|_| not_a_source())?;
            fspath.extract::<String>().map_err(|_| not_a_source())?
        };
        let import = if text.trim_start().starts_with('<') {
            urdf::import_urdf_str(&text, base_link, tip_link)
        } else {
            urdf::import_urdf_file(&text, base_link, tip_link)
        }
        .map_err(core)?;
        Ok(Robot::new(import.model, import.notes))
    }
}

/// Like `vector`, but infinities are allowed (limits).
fn opt_limits(obj: Option<&Bound<'_, PyAny>>, what: &str, len: usize) -> PyResult<Option<Vec<f64>>> {
    let Some(o) = obj else { return Ok(None) };
    let v = any_vector(o, what)?;
    if v.len() != len {
        return Err(ShapeError::new_err(format!("{what}: expected shape ({len},), got ({},)", v.len())));
    }
    if let Some(i) = v.iter().position(|x| x.is_nan()) {
        return Err(crate::errors::NonFiniteError::new_err(format!("{what}: element [{i}] is NaN")));
    }
    Ok(Some(v))
}
