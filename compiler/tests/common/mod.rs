//! Helpers the compiler's integration tests share: the preamble of arm and
//! end-point, and the codes and program of a compiled source.

// Each test file uses some of these, not all.
#![allow(dead_code, unused_imports)]

mod preamble;
pub mod ratios;

pub use preamble::{PLANAR_ARM, TRIPLE_ROBOT};

use imp_compiler::{NoFiles, compile};
use imp_runtime::program::Program;
use imp_runtime::sim::{RunOptions, RunResult, run};
use miette::Diagnostic;

/// The first program of `source`, which must compile without an error.
pub fn program(source: &str) -> Program {
    let compiled = compile(source, "t.imp", &NoFiles);
    assert!(!compiled.has_errors(), "{:?}", compiled.diags);
    compiled.programs[0].clone()
}

/// A run of `program` with its trace, with the default options otherwise.
pub fn traced(program: &Program) -> RunResult {
    let options = RunOptions {
        trace: true,
        ..RunOptions::default()
    };
    run(program, &options).expect("runs")
}

/// The codes the compiler reports for `source`, in source order.
pub fn codes(source: &str) -> Vec<String> {
    compiled(source).0
}

/// The codes the compiler reports for `source`, and its program when it has
/// no error.
pub fn compiled(source: &str) -> (Vec<String>, Option<Program>) {
    let c = compile(source, "t.imp", &NoFiles);
    let codes = c
        .diags
        .iter()
        .filter_map(|d| d.code().map(|c| c.to_string()))
        .collect();
    let program = (!c.has_errors())
        .then(|| c.programs.into_iter().next())
        .flatten();
    (codes, program)
}
