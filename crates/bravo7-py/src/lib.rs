//! `bravo7._bravo7`: the Python binding of bravo7-core.
//!
//! Thin by design: argument conversion and checks (`convert`), GIL release around batch work, error
//! mapping (`errors`), the Reach protocol's codec (`reach`) and the virtual arm's server
//! (`virtual_arm`, from bravo7-virtual-arm), the collision shapes and their signed distance
//! (`collision`), the `Robot` class (`robot`, with its methods by topic in `build`,
//! `kinematics`, `dynamics`, `regressor`, `environment`, `ik` and `sim`), the references and results of
//! simulations (`sim`) and the built-in controllers (`controllers`).
//! Every algorithm lives in bravo7-core.
#![forbid(unsafe_code)]

mod batch_calls;
mod build;
mod collision;
mod controllers;
mod convert;
mod derivatives;
mod describe;
mod dynamics;
mod environment;
mod errors;
mod ik;
mod kinematics;
mod optimize;
mod pickle;
mod reach;
mod references;
mod regressor;
mod robot;
mod sim;
mod view;
mod virtual_arm;

use pyo3::prelude::*;

#[pymodule]
fn _bravo7(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("Bravo7Error", py.get_type::<errors::Bravo7Error>())?;
    m.add("ShapeError", py.get_type::<errors::ShapeError>())?;
    m.add("NonFiniteError", py.get_type::<errors::NonFiniteError>())?;
    m.add("InputTypeError", py.get_type::<errors::InputTypeError>())?;
    m.add("ArgumentError", py.get_type::<errors::ArgumentError>())?;
    m.add("ModelError", py.get_type::<errors::ModelError>())?;
    m.add("ProtocolError", py.get_type::<errors::ProtocolError>())?;
    m.add("UrdfError", py.get_type::<errors::UrdfError>())?;
    m.add("DivergenceError", py.get_type::<errors::DivergenceError>())?;
    m.add("TrajectoryError", py.get_type::<errors::TrajectoryError>())?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<ik::IkResult>()?;
    m.add_class::<references::Quintic>()?;
    m.add_class::<references::SampledPath>()?;
    m.add_class::<controllers::BuiltinController>()?;
    m.add_class::<controllers::ConstantTorque>()?;
    m.add_class::<controllers::PDGravity>()?;
    m.add_class::<controllers::ComputedTorque>()?;
    m.add_class::<controllers::JointImpedance>()?;
    m.add_class::<sim::Simulation>()?;
    m.add_class::<optimize::OptimalMotion>()?;
    m.add_class::<collision::PyShape>()?;
    m.add_class::<collision::PairDistance>()?;
    m.add_function(wrap_pyfunction!(collision::signed_distance, m)?)?;
    m.add_function(wrap_pyfunction!(pickle::_robot_from_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(reach::_reach_encode, m)?)?;
    m.add_function(wrap_pyfunction!(reach::_reach_decode, m)?)?;
    m.add_function(wrap_pyfunction!(reach::_reach_pose_to_end_pos, m)?)?;
    m.add_class::<reach::FrameReader>()?;
    m.add_function(wrap_pyfunction!(reach::_reach_constants, m)?)?;
    m.add_class::<virtual_arm::VirtualArmHandle>()?;
    m.add_function(wrap_pyfunction!(virtual_arm::_virtual_arm_constants, m)?)?;
    m.add("PRESETS", bravo7_core::model::presets::PRESET_NAMES.to_vec())?;
    Ok(())
}
