//! `run`: a program simulated on imp's own arm and world, with the per-phase
//! summary as dicts and the trace as numpy arrays by column.

use imp_runtime::sim::{RunOptions, RunSummary, Trace};
use numpy::PyArray1;
use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::to_python;
use crate::errors::run_error;
use crate::program::program_of;

/// Simulates `program` (a `Program`, or a task file's text or path) as `imp run`
/// does. `duration` and `dt` in s override the world's; `seed` replaces the
/// noise seed; `trace=False` skips recording the trace.
///
/// Raises `DivergedError` (E1006) when the state became non-finite and `RunError`
/// (E10xx) when the run cannot be set up.
#[pyfunction]
#[pyo3(signature = (program, duration=None, dt=None, seed=None, trace=true))]
pub fn run(
    py: Python<'_>,
    program: &Bound<'_, PyAny>,
    duration: Option<f64>,
    dt: Option<f64>,
    seed: Option<u64>,
    trace: bool,
) -> PyResult<RunResult> {
    let program = program_of(py, program)?;
    let options = RunOptions {
        duration,
        dt,
        seed,
        trace,
        trace_every: 1,
        urdf: program.urdf.clone(),
        max_steps: None,
    };
    // The simulation holds no Python object: let other threads run meanwhile.
    let result = py
        .detach(|| imp_runtime::sim::run(&program.inner, &options))
        .map_err(|e| run_error(py, &e))?;
    Ok(RunResult {
        summary: result.summary,
        trace: result.trace,
    })
}

/// What a run produced: `summary` and `phases` (dicts, as `imp run --json`) and
/// `trace` (numpy arrays by column name).
#[pyclass(frozen, module = "imp_robot")]
pub struct RunResult {
    summary: RunSummary,
    trace: Option<Trace>,
}

#[pymethods]
impl RunResult {
    /// The whole summary, as `imp run --json` prints it.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.summary)
    }

    /// Per phase: `name`, `start`, `end`, `ended_by`, `valleys` (with
    /// `final_error` m and `settling_time` s), `peak_interface_force` N,
    /// `peak_speed` m/s, `speed_bound`, `hills`, `energy_rise` J, ….
    #[getter]
    fn phases<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.summary.phases)
    }

    /// The trace: a dict from column name (`t`, `x`, `y`, `vx`, …, `energy`,
    /// `q1`…, `qd1`…, `tau1`…) to a float64 numpy array, one value per step;
    /// empty when the run was made with `trace=False`.
    #[getter]
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        if let Some(trace) = &self.trace {
            for name in trace.columns() {
                let values: Vec<f64> = trace.column(name).into_iter().flatten().collect();
                dict.set_item(name, PyArray1::from_vec(py, values))?;
            }
        }
        Ok(dict)
    }

    /// The column names of the trace, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.trace
            .as_ref()
            .map(|t| t.columns().to_vec())
            .unwrap_or_default()
    }

    /// The trace as a `pandas.DataFrame` (one column per trace column). Raises
    /// `ImportError` when pandas is not installed.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|_| {
            PyImportError::new_err("`to_pandas()` needs pandas: `pip install pandas`")
        })?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("columns", self.columns())?;
        pandas.call_method("DataFrame", (self.trace(py)?,), Some(&kwargs))
    }

    fn __repr__(&self) -> String {
        format!(
            "RunResult(task={:?}, duration={}, steps={}, phases={})",
            self.summary.task,
            self.summary.duration,
            self.summary.steps,
            self.summary.phases.len()
        )
    }
}
