//! Speed of the front end: parse alone, check alone (of a parsed file) and
//! parse + check, over generated files of 1 k, 10 k and 100 k primitives, in
//! bytes of source per second.
//!
//! Beside them, a baseline measured in the same run (1000 dependent `f64`
//! adds, `common/baseline.rs`, shared with the compile bench), so that a reader on another
//! machine, or on this one under another load, compares ratios.
//!
//! Run with `cargo bench -p imp-compiler --bench frontend`; the figures are
//! recorded in `BENCHMARKS.md` under "Front end".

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
const SIZES: &[usize] = &[1_000, 10_000, 100_000];

/// The generated file, after making sure it checks clean (a benchmark of
/// error reporting would measure something else).
fn clean_source(primitives: usize) -> String {
    let source = tasks::front_end(primitives);
    let errors: Vec<String> = imp_compiler::check(&source)
        .iter()
        .filter(|d| d.is_error())
        .map(|d| d.to_string())
        .collect();
    assert!(errors.is_empty(), "generated file has errors: {errors:?}");
    source
}

#[divan::bench(args = SIZES, sample_count = 20)]
fn parse(bencher: Bencher, primitives: usize) {
    let source = clean_source(primitives);
    bencher
        .counter(BytesCount::of_str(&source))
        .bench(|| imp_grammar::parse(divan::black_box(&source)).expect("generated file parses"));
}

#[divan::bench(args = SIZES, sample_count = 20)]
fn parse_and_check(bencher: Bencher, primitives: usize) {
    let source = clean_source(primitives);
    bencher
        .counter(BytesCount::of_str(&source))
        .bench(|| imp_compiler::check(divan::black_box(&source)));
}

#[divan::bench(args = SIZES, sample_count = 20)]
fn check_only(bencher: Bencher, primitives: usize) {
    let source = clean_source(primitives);
    let file = imp_grammar::parse(&source).expect("generated file parses");
    bencher
        .counter(BytesCount::of_str(&source))
        .bench(|| imp_compiler::check_file(divan::black_box(&file), &source));
}

/// A 1,000-line task of every primitive kind (the end-to-end benchmark's
/// `every_kind` file, 982 primitive lines): parse + check, which is what an
/// editor runs on a keystroke. The analyses are not part of it.
#[divan::bench(sample_count = 50)]
fn check_1000_lines(bencher: Bencher) {
    let source = tasks::every_kind(982);
    assert_eq!(source.lines().count(), 1000);
    let errors = imp_compiler::check(&source)
        .iter()
        .filter(|d| d.is_error())
        .count();
    assert_eq!(errors, 0, "the every-kind file checks clean");
    bencher
        .counter(BytesCount::of_str(&source))
        .bench(|| imp_compiler::check(divan::black_box(&source)));
}
