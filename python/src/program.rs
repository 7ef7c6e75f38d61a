//! `check`, `compile` and `Program`: a task file (text or path) through the
//! compiler, and the compiled program with its derived gains and certificates.

use std::path::PathBuf;

use imp_compiler::Diag;
use imp_compiler::report::{PLAIN_WIDTH, SourceFile, plain_handler, summary_line};
use imp_runtime::program::{Program as RuntimeProgram, RobotSpec};
use miette::Diagnostic;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::to_python;
use crate::errors::{CompileError, ProgramError, coded};

/// A task given as text or as a file.
pub struct Source {
    /// The name diagnostics show: the path, or `<string>`.
    pub name: String,
    pub text: String,
    /// Whether the text is a program (RON) rather than a task file.
    pub is_program: bool,
}

/// Reads `source_or_path`: a `pathlib.Path` (any `os.PathLike`) or a string of
/// one line ending in `.imp` or `.ron` is a file; any other string is the text
/// of a task file.
pub fn read_source(value: &Bound<'_, PyAny>) -> PyResult<Source> {
    let path: Option<PathBuf> = if value.hasattr("__fspath__")? {
        Some(value.extract()?)
    } else {
        let text: String = value.extract()?;
        let trimmed = text.trim();
        let looks_like_path =
            !trimmed.contains('\n') && (trimmed.ends_with(".imp") || trimmed.ends_with(".ron"));
        if !looks_like_path {
            return Ok(Source {
                name: "<string>".to_string(),
                text,
                is_program: false,
            });
        }
        Some(PathBuf::from(trimmed))
    };
    let path = path.unwrap_or_default();
    let text = std::fs::read_to_string(&path).map_err(|e| {
        let message = format!("cannot read `{}`: {e}", path.display());
        if e.kind() == std::io::ErrorKind::NotFound {
            PyFileNotFoundError::new_err(message)
        } else {
            PyOSError::new_err(message)
        }
    })?;
    Ok(Source {
        name: path.display().to_string(),
        is_program: path.extension().is_some_and(|e| e == "ron"),
        text,
    })
}

/// Files a task names (URDFs), read from the file system relative to the
/// current directory, as the command line does.
struct FsFiles;

impl imp_compiler::Files for FsFiles {
    fn read(&self, path: &str) -> Result<String, String> {
        std::fs::read_to_string(path).map_err(|e| e.to_string())
    }
}

/// One diagnostic as a dict with the keys of `imp check --message-format json`
/// (the compiler's `report::Record`, which the command line prints).
fn diagnostic_dict<'py>(
    py: Python<'py>,
    diag: &Diag,
    file: &SourceFile,
) -> PyResult<Bound<'py, PyAny>> {
    to_python(py, &file.record(diag))
}

/// One diagnostic rendered as `imp check` renders it off a terminal (no colour,
/// 100 columns).
fn render(diag: &Diag, file: &SourceFile) -> String {
    file.render(&plain_handler(PLAIN_WIDTH), diag)
}

/// Checks a task file and returns every diagnostic (errors and warnings) as a
/// dict: `code`, `severity`, `message`, `file`, `line`, `column`, `span`
/// (`start`, `end` byte offsets), `help`, `labels`. An empty list means clean.
#[pyfunction]
pub fn check<'py>(
    py: Python<'py>,
    source_or_path: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyList>> {
    let source = read_source(source_or_path)?;
    let diags = imp_compiler::compile(&source.text, &source.name, &FsFiles).diags;
    let list = PyList::empty(py);
    let file = SourceFile::new(&source.name, &source.text);
    for d in &diags {
        list.append(diagnostic_dict(py, d, &file)?)?;
    }
    Ok(list)
}

/// The `CompileError` for a file with errors: every diagnostic, rendered.
fn compile_error(py: Python<'_>, diags: &[Diag], source: &Source) -> PyErr {
    let errors = diags.iter().filter(|d| d.is_error()).count();
    // One line index for the file, whatever the number of diagnostics.
    let file = SourceFile::new(&source.name, &source.text);
    let mut text: String = diags.iter().map(|d| render(d, &file)).collect();
    text.push_str(&summary_line(&source.name, errors, diags.len() - errors));
    let error = PyErr::new::<CompileError, _>(text);
    let value = error.value(py);
    let first = diags.iter().find(|d| d.is_error());
    let _ = value.setattr("code", first.and_then(|d| d.code()).map(|c| c.to_string()));
    let _ = value.setattr("help", first.and_then(|d| d.help()).map(|h| h.to_string()));
    let list = PyList::empty(py);
    for d in diags {
        if let Ok(dict) = diagnostic_dict(py, d, &file) {
            let _ = list.append(dict);
        }
    }
    let _ = value.setattr("diagnostics", list);
    error
}

/// Compiles a task file (text or path; a `.ron` path is loaded as a program)
/// into a `Program`. `task` names the task when the file has several.
///
/// Raises `CompileError` (every diagnostic, rendered as `imp check` does) when
/// the file has errors, `ProgramError` for a `.ron` that cannot be loaded.
#[pyfunction]
#[pyo3(signature = (source_or_path, task=None))]
pub fn compile(
    py: Python<'_>,
    source_or_path: &Bound<'_, PyAny>,
    task: Option<&str>,
) -> PyResult<Program> {
    let source = read_source(source_or_path)?;
    if source.is_program {
        return Program::load(py, &source.text);
    }
    let compiled = imp_compiler::compile(&source.text, &source.name, &FsFiles);
    if compiled.has_errors() {
        return Err(compile_error(py, &compiled.diags, &source));
    }
    let names: Vec<String> = compiled.programs.iter().map(|p| p.task.clone()).collect();
    let program = match task {
        Some(t) => compiled
            .programs
            .into_iter()
            .find(|p| p.task == t)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "`{}` has no task `{t}`; its tasks are: {}",
                    source.name,
                    names.join(", ")
                ))
            })?,
        None if names.len() == 1 => compiled
            .programs
            .into_iter()
            .next()
            .unwrap_or_else(|| unreachable!("one program was compiled")),
        None if names.is_empty() => {
            return Err(PyValueError::new_err(format!(
                "`{}` has no task",
                source.name
            )));
        }
        None => {
            return Err(PyValueError::new_err(format!(
                "`{}` has several tasks ({}); choose one with `task=`",
                source.name,
                names.join(", ")
            )));
        }
    };
    Program::new(program)
}

/// A compiled task: fully resolved, SI units, every gain derived, with the
/// certificates the compiler proved. Immutable.
#[pyclass(frozen, module = "imp_robot")]
#[derive(Clone)]
pub struct Program {
    pub inner: RuntimeProgram,
    /// The URDF text of a URDF robot, read when the program was made.
    pub urdf: Option<String>,
}

impl Program {
    /// Wraps a runtime program, reading its URDF (if any) from the path the
    /// compiler resolved.
    pub fn new(inner: RuntimeProgram) -> PyResult<Self> {
        let urdf = match &inner.robot {
            RobotSpec::Urdf { path, .. } => Some(std::fs::read_to_string(path).map_err(|e| {
                PyOSError::new_err(format!("cannot read the robot file `{path}`: {e}"))
            })?),
            _ => None,
        };
        Ok(Self { inner, urdf })
    }

    fn load(py: Python<'_>, text: &str) -> PyResult<Self> {
        let inner = RuntimeProgram::from_ron(text).map_err(|e| coded::<ProgramError>(py, &e))?;
        Self::new(inner)
    }
}

#[pymethods]
impl Program {
    /// Loads a program from the RON text `imp compile` writes (or `to_ron()`
    /// returns). Raises `ProgramError` (E09xx).
    #[staticmethod]
    fn from_ron(py: Python<'_>, text: &str) -> PyResult<Self> {
        Self::load(py, text)
    }

    /// The program as RON text, exactly as `imp compile` writes it.
    fn to_ron(&self) -> String {
        self.inner.to_ron()
    }

    /// The whole program as plain Python data (dicts and lists, SI units).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner)
    }

    /// `imp compile --explain`: every derived value with its rule and equation,
    /// and the certificates.
    fn explain(&self) -> String {
        imp_compiler::explain::explain(&self.inner)
    }

    /// The task's name.
    #[getter]
    fn task(&self) -> String {
        self.inner.task.clone()
    }

    /// Task-space coordinates: 2 (x–y) or 3 (x–y–z).
    #[getter]
    fn space(&self) -> usize {
        self.inner.space
    }

    /// The phase names, in order.
    #[getter]
    fn phases(&self) -> Vec<String> {
        self.inner.phases.iter().map(|p| p.name.clone()).collect()
    }

    /// Control step of the world, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.world.dt
    }

    /// Simulated time of the world, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.world.duration
    }

    /// The world's start joint positions, rad or m, in chain order.
    #[getter]
    fn start_q(&self) -> Vec<f64> {
        self.inner.world.start_q.clone()
    }

    /// Every derived number (gains from tolerances, eqs. 32–33, and the rest) as a
    /// dict keyed by `primitive.quantity`, each with `rule`, `inputs`, `value`
    /// (SI, per component), `unit`, `equation` and `overridden_by`.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for d in &self.inner.derivations {
            dict.set_item(&d.quantity, to_python(py, d)?)?;
        }
        Ok(dict)
    }

    /// What the compiler proved: `passive` with its `reasons`, `speed_bounds` per
    /// phase (m/s), `active_sources`, `hill_peaks` (N).
    #[getter]
    fn certificates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.certificates)
    }

    fn __repr__(&self) -> String {
        format!(
            "Program(task={:?}, space={}, phases={:?})",
            self.inner.task,
            self.inner.space,
            self.phases()
        )
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

/// The `Program` an argument names: a `Program`, or a task file (text or path)
/// compiled on the spot.
pub fn program_of(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<Program> {
    if let Ok(program) = value.cast::<Program>() {
        return Ok(program.get().clone());
    }
    compile(py, value, None)
}
