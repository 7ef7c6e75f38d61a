//! `study` and `merge`: the runtime's robustness studies from Python, whole or
//! one shard at a time (for Ray or any other scheduler).

use imp_runtime::study::{
    Partial, Shard, StudySpec, Variation, merge as merge_partials, run_study, variant,
};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::to_python;
use crate::errors::{StudyError, coded};
use crate::program::{Program, program_of};

fn study_error(py: Python<'_>, e: &imp_runtime::study::StudyError) -> PyErr {
    coded::<StudyError>(py, e)
}

/// The variations of `vary`: a dict or a list of pairs from a parameter name to
/// a range, written as on the command line (`"-30%..30%"`) or as a `(low,
/// high)` pair of SI numbers (ratios, rad or m, whole seeds).
fn variations(py: Python<'_>, vary: &Bound<'_, PyAny>) -> PyResult<Vec<Variation>> {
    let pairs: Vec<(String, Bound<'_, PyAny>)> = if let Ok(dict) = vary.cast::<PyDict>() {
        dict.iter()
            .map(|(k, v)| Ok((k.extract::<String>()?, v)))
            .collect::<PyResult<_>>()?
    } else if vary.is_none() {
        Vec::new()
    } else {
        vary.try_iter()?
            .map(|item| item?.extract::<(String, Bound<'_, PyAny>)>())
            .collect::<PyResult<_>>()?
    };
    pairs
        .into_iter()
        .map(|(name, range)| {
            let text = if let Ok(text) = range.extract::<String>() {
                text
            } else if let Ok((low, high)) = range.extract::<(f64, f64)>() {
                format!("{low:?}..{high:?}")
            } else {
                return Err(PyTypeError::new_err(format!(
                    "the range of `{name}` must be a string like \"-30%..30%\" or a (low, high) pair"
                )));
            };
            Variation::parse(&name, Some(&text)).map_err(|e| study_error(py, &e))
        })
        .collect()
}

/// Runs a robustness study of `program` (a `Program`, or a task file's text or
/// path): `runs` runs, run i drawing each varied parameter uniformly from its
/// range with the study `seed` and i alone (so the result is the same on any
/// number of threads). `vary` maps parameter names (`"model error mass"`,
/// `"model error length"`, `"model error friction"`, `"start q"`, `"noise
/// seed"`, `"invader NAME time"`) to ranges (`"-30%..30%"` or `(low, high)` in
/// SI). `duration` and `dt` (s) override the world's; `threads` defaults to all
/// cores; `shard=(k, n)` runs only the runs i with i mod n = k − 1, for
/// `merge`. Raises `StudyError` (E13xx).
#[pyfunction]
#[pyo3(signature = (program, vary=None, runs=100, seed=0, duration=None, dt=None, threads=None, shard=None))]
#[allow(clippy::too_many_arguments)]
pub fn study(
    py: Python<'_>,
    program: &Bound<'_, PyAny>,
    vary: Option<&Bound<'_, PyAny>>,
    runs: u64,
    seed: u64,
    duration: Option<f64>,
    dt: Option<f64>,
    threads: Option<usize>,
    shard: Option<(u64, u64)>,
) -> PyResult<Study> {
    let program = program_of(py, program)?;
    let variations = match vary {
        Some(v) => variations(py, v)?,
        None => Vec::new(),
    };
    let shard = match shard {
        None => Shard::WHOLE,
        Some((k, n)) => Shard::new(k, n).ok_or_else(|| {
            study_error(
                py,
                &imp_runtime::study::StudyError::Shard {
                    text: format!("{k}/{n}"),
                },
            )
        })?,
    };
    let spec = StudySpec {
        runs,
        seed,
        variations,
        duration,
        dt,
    };
    let partial = py
        .detach(|| {
            run_study(
                &program.inner,
                &spec,
                shard,
                program.urdf.as_deref(),
                threads,
                &|_| {},
            )
        })
        .map_err(|e| study_error(py, &e))?;
    Ok(Study { program, partial })
}

/// Merges the shards of one study (`Study` objects or the JSON text of their
/// `to_json()`) into the report of the whole study: exactly the report of the
/// unsharded study. Raises `StudyError` (E1306 different studies, E1307 shards
/// missing or repeated, E1308 not a partial study).
#[pyfunction]
pub fn merge<'py>(py: Python<'py>, partials: &Bound<'py, PyList>) -> PyResult<Bound<'py, PyAny>> {
    let mut all = Vec::new();
    for (i, item) in partials.iter().enumerate() {
        if let Ok(study) = item.cast::<Study>() {
            all.push(study.get().partial.clone());
        } else {
            let text: String = item.extract()?;
            all.push(
                Partial::from_json(&format!("partials[{i}]"), &text)
                    .map_err(|e| study_error(py, &e))?,
            );
        }
    }
    let report = merge_partials(&all).map_err(|e| study_error(py, &e))?;
    to_python(py, &report)
}

/// The runs of a study (or of one shard) and their report.
#[pyclass(frozen, module = "imp_robot")]
pub struct Study {
    program: Program,
    partial: Partial,
}

#[pymethods]
impl Study {
    /// The report, as `imp study --json` prints it: per phase the success rate and
    /// quantiles (`min`, `p05`, `p50`, `p95`, `max`) of `final_error` (m),
    /// `peak_force` (N), `peak_speed` (m/s), `settling_time` (s) and
    /// `energy_rise` (J); `worst` with the exact parameters of the worst run.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.partial.report())
    }

    /// Every run: its index, the values drawn, and what each phase did.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.partial.records)
    }

    /// This shard as `(k, n)`; `(1, 1)` for a whole study.
    #[getter]
    fn shard(&self) -> (u64, u64) {
        (self.partial.shard.index, self.partial.shard.count)
    }

    /// The partial result as JSON, the format `imp study --partial` writes and
    /// `merge` (and `imp study merge`) reads.
    fn to_json(&self) -> String {
        self.partial.to_json()
    }

    /// The program run `run` simulated (the worst run's by default): `run()` on it
    /// gives that run's numbers.
    #[pyo3(signature = (run=None))]
    fn program(&self, run: Option<u64>) -> Program {
        let run = run.unwrap_or_else(|| self.partial.report().worst.run);
        Program {
            inner: variant(&self.program.inner, &self.partial.spec, run),
            urdf: self.program.urdf.clone(),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Study(task={:?}, runs={}, shard={}/{})",
            self.partial.task,
            self.partial.records.len(),
            self.partial.shard.index,
            self.partial.shard.count
        )
    }
}
