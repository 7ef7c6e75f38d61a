//! The exception types of `imp_robot`: one per family of diagnostic codes, each
//! carrying the `code` (`"E1006"`) and the `help` of the diagnostic.

use miette::Diagnostic;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    imp_robot,
    ImpError,
    PyException,
    "Base of every error imp reports with a diagnostic code (`code`, `help`)."
);
create_exception!(
    imp_robot,
    CompileError,
    ImpError,
    "A task file has errors: `diagnostics` lists every one; `str()` renders them as `imp check` does."
);
create_exception!(
    imp_robot,
    ProgramError,
    ImpError,
    "A program (RON) cannot be loaded (E09xx)."
);
create_exception!(
    imp_robot,
    RobotError,
    ImpError,
    "A robot model cannot be built or evaluated (E08xx)."
);
create_exception!(
    imp_robot,
    RunError,
    ImpError,
    "A run cannot be set up or failed while running (E10xx)."
);
create_exception!(
    imp_robot,
    DivergedError,
    RunError,
    "The run became unusable: the state diverged (E1006), or the controller met a non-finite or absurd torque (E1010) or state (E1011)."
);
create_exception!(
    imp_robot,
    StateError,
    ImpError,
    "A state given to `Controller.tick` was refused (E11xx); the last good torque stays valid."
);
create_exception!(
    imp_robot,
    StudyError,
    ImpError,
    "A study cannot be set up, or partial studies cannot be merged (E13xx)."
);

/// An exception of type `E` with the diagnostic's message, `code` and `help`.
pub fn coded<E: pyo3::PyTypeInfo>(py: Python<'_>, diagnostic: &dyn Diagnostic) -> PyErr {
    let code = diagnostic.code().map(|c| c.to_string());
    let help = diagnostic.help().map(|h| h.to_string());
    let message = match &code {
        Some(code) => format!("[{code}] {diagnostic}"),
        None => diagnostic.to_string(),
    };
    let error = PyErr::new::<E, _>(message);
    let value = error.value(py);
    // Setting attributes on a fresh exception instance cannot fail.
    let _ = value.setattr("code", code);
    let _ = value.setattr("help", help);
    let _ = value.setattr("message", diagnostic.to_string());
    error
}

/// A run error, as `DivergedError` for a run that became unusable (E1006,
/// E1010, E1011) and `RunError` otherwise.
pub fn run_error(py: Python<'_>, error: &imp_runtime::sim::RuntimeError) -> PyErr {
    use imp_runtime::sim::RuntimeError as E;
    match error {
        E::Diverged { .. } | E::UnsafeTorque { .. } | E::UnsafeState { .. } => {
            coded::<DivergedError>(py, error)
        }
        _ => coded::<RunError>(py, error),
    }
}
