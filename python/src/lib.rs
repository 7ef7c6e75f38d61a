//! `imp_robot`: imp's compiler, simulator and controller as a Python extension
//! module (PyO3), in-process: no subprocess, no wire format.
//!
//! The module is a thin layer over the public APIs of `imp-compiler` and
//! `imp-runtime`, as the `imp` command line is: `check` and `compile` call
//! [`imp_compiler::compile`], `run` calls [`imp_runtime::sim::run`], `Controller`
//! wraps the runtime's [`imp_runtime::session::Session`] (the implementation `imp
//! serve` uses), `study` calls [`imp_runtime::study::run_study`]. Values are
//! SI, world frame.
//! Errors with a diagnostic code raise a subclass of `ImpError` carrying `code`
//! and `help`.

use pyo3::prelude::*;

mod controller;
mod convert;
mod errors;
mod inspect;
mod program;
mod simulate;
mod study;

/// The Python module `imp_robot`.
#[pymodule]
fn imp_robot(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ImpError", py.get_type::<errors::ImpError>())?;
    m.add("CompileError", py.get_type::<errors::CompileError>())?;
    m.add("ProgramError", py.get_type::<errors::ProgramError>())?;
    m.add("RobotError", py.get_type::<errors::RobotError>())?;
    m.add("RunError", py.get_type::<errors::RunError>())?;
    m.add("DivergedError", py.get_type::<errors::DivergedError>())?;
    m.add("StateError", py.get_type::<errors::StateError>())?;
    m.add("StudyError", py.get_type::<errors::StudyError>())?;
    m.add_class::<program::Program>()?;
    m.add_class::<simulate::RunResult>()?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<study::Study>()?;
    m.add_function(wrap_pyfunction!(program::check, m)?)?;
    m.add_function(wrap_pyfunction!(program::compile, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::run, m)?)?;
    m.add_function(wrap_pyfunction!(inspect::inspect, m)?)?;
    m.add_function(wrap_pyfunction!(study::study, m)?)?;
    m.add_function(wrap_pyfunction!(study::merge, m)?)?;
    Ok(())
}
