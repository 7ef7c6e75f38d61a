//! Speed of the whole compilation — check, lowering and every analysis (curl,
//! passivity, speed bound, force bound, reachability, equilibrium and trap
//! search) — over generated tasks of 100, 1 k, 10 k and 100 k primitives of
//! every kind.
//!
//! Beside them, a baseline measured in the same run (1000 dependent `f64`
//! adds, `common/baseline.rs`, shared with the front-end bench), so that a reader on
//! another machine, or on this one under another load, compares ratios.
//!
//! Run with `cargo bench -p imp-compiler --bench compile`; the figures are
//! recorded in `BENCHMARKS.md` under "Compiler".

use divan::Bencher;
use divan::counter::BytesCount;

#[path = "common/tasks.rs"]
mod tasks;

/// The add-chain baseline of the same run (`common/baseline.rs`).
#[path = "common/baseline.rs"]
mod baseline;

fn main() {
    divan::main();
}

/// The sizes measured, in primitives.
const SIZES: &[usize] = &[100, 1_000, 10_000, 100_000];

/// The generated task, after making sure it compiles with no error into one
/// program (a benchmark of error reporting would measure something else).
fn clean(primitives: usize) -> String {
    let source = tasks::every_kind(primitives);
    let compiled = imp_compiler::compile(&source, "bench.imp", &imp_compiler::NoFiles);
    let errors: Vec<String> = compiled
        .diags
        .iter()
        .filter(|d| d.is_error())
        .map(|d| d.to_string())
        .collect();
    assert!(
        errors.is_empty(),
        "the generated task has errors: {errors:?}"
    );
    assert_eq!(compiled.programs.len(), 1);
    source
}

#[divan::bench(args = SIZES, sample_count = 5, sample_size = 1)]
fn compile(bencher: Bencher, primitives: usize) {
    let source = clean(primitives);
    bencher.counter(BytesCount::of_str(&source)).bench(|| {
        imp_compiler::compile(
            divan::black_box(&source),
            "bench.imp",
            &imp_compiler::NoFiles,
        )
    });
}
