//! What the two ratio tests (`speed_ratio.rs`, `angular_speed_ratio.rs`) share:
//! the shipped examples read from disk in name order, a run of a program (with a
//! trace of every step), the peak of a speed over one phase of that trace, and the
//! check of a phase's bound against the test's list of uncertified phases.

use imp_compiler::Files;
use imp_runtime::program::Program;
use imp_runtime::sim::{PhaseSummary, RunOptions, RunResult, Trace, run};

/// Files from disk, relative to the crate's directory (where tests run).
pub struct Disk;

impl Files for Disk {
    fn read(&self, path: &str) -> Result<String, String> {
        std::fs::read_to_string(path).map_err(|e| e.to_string())
    }
}

/// A shipped example: its file stem, its path and its source.
pub struct Example {
    pub name: String,
    pub path: String,
    pub source: String,
}

/// Every `examples/*.imp`, sorted by path.
pub fn examples() -> Vec<Example> {
    let mut paths: Vec<_> = std::fs::read_dir("../examples")
        .expect("examples/")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "imp"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|path| Example {
            name: path.file_stem().unwrap().to_string_lossy().to_string(),
            source: std::fs::read_to_string(&path).unwrap(),
            path: path.to_string_lossy().to_string(),
        })
        .collect()
}

/// `program` run (`name` says whose run failed), with a trace of every step
/// when `traced`.
pub fn run_program(name: &str, program: &Program, traced: bool) -> RunResult {
    let options = RunOptions {
        trace: traced,
        trace_every: 1,
        ..RunOptions::default()
    };
    run(program, &options).unwrap_or_else(|e| panic!("{name} runs: {e}"))
}

/// The largest norm of the trace's `columns` over the samples of `phase`
/// (from its start to its end, both included).
pub fn peak_in_phase(trace: &Trace, phase: &PhaseSummary, columns: &[&str]) -> f64 {
    let axes: Vec<usize> = columns
        .iter()
        .filter_map(|c| trace.column_index(c))
        .collect();
    assert!(!axes.is_empty(), "the trace has a column of {columns:?}");
    let t = trace.column_index("t").expect("t");
    (0..trace.len())
        .map(|i| trace.row(i))
        .filter(|row| row[t] >= phase.start && row[t] <= phase.end)
        .map(|row| axes.iter().map(|&k| row[k] * row[k]).sum::<f64>().sqrt())
        .fold(0.0, f64::max)
}

/// The proved bound of the phase `at` (`example:phase`), checked against the test's
/// list of phases known to have none (`uncertified`, `(at, why)`): a phase without a
/// bound must be listed, and a listed phase must have none (else the list is stale).
pub fn proved_or_listed(
    at: &str,
    proved: Option<f64>,
    uncertified: &[(&str, &str)],
) -> Option<f64> {
    let listed = uncertified.iter().any(|u| u.0 == at);
    match proved {
        None => assert!(listed, "{at} has a proved bound"),
        Some(_) => assert!(!listed, "{at} is bounded now: take it off UNCERTIFIED"),
    }
    proved
}
