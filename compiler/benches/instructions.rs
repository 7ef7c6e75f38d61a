//! Instruction counts of the compiler, for callgrind: each measurement runs
//! its call once inside a `measure_*` function on a generated file (the files
//! of `compile.rs` and `frontend.rs`, `common/tasks.rs`), so that
//! `valgrind --tool=callgrind --toggle-collect='*measure_*'` counts that call
//! and nothing of the setup. Counts do not depend on the machine's load,
//! unlike times.
//!
//! Usage: `target/release/deps/instructions-* KIND PRIMITIVES` (built by `cargo bench
//! -p imp-compiler --bench instructions --no-run`), KIND one of `compile` (the whole
//! pipeline on the every-kind task), `parse`, `check` (of a parsed file) and
//! `parse_check` (on the front-end file) and `check_every_kind` (parse + check
//! of the every-kind task: 982 primitives make the 1,000-line file of the
//! front-end bench). `benches/count-compiler.sh` runs them and prints the counts.

#[path = "common/tasks.rs"]
mod tasks;

use std::hint::black_box;

#[inline(never)]
fn measure_compile(source: &str) -> usize {
    let compiled = imp_compiler::compile(black_box(source), "bench.imp", &imp_compiler::NoFiles);
    compiled.programs.len() + compiled.diags.len()
}

#[inline(never)]
fn measure_parse(source: &str) -> usize {
    // The tree is dropped inside the measurement, as in the divan bench.
    imp_grammar::parse(black_box(source))
        .expect("the generated file parses")
        .items
        .len()
}

#[inline(never)]
fn measure_check(file: &imp_grammar::ast::File, source: &str) -> usize {
    imp_compiler::check_file(black_box(file), source).len()
}

#[inline(never)]
fn measure_parse_check(source: &str) -> usize {
    imp_compiler::check(black_box(source)).len()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(kind), Some(size)) = (args.first(), args.get(1)) else {
        eprintln!(
            "usage: instructions compile|parse|check|parse_check|check_every_kind PRIMITIVES"
        );
        std::process::exit(2);
    };
    let Ok(primitives) = size.parse::<usize>() else {
        eprintln!("PRIMITIVES must be a number, not `{size}`");
        std::process::exit(2);
    };
    let out = match kind.as_str() {
        "compile" => {
            let source = tasks::every_kind(primitives);
            let compiled = imp_compiler::compile(&source, "bench.imp", &imp_compiler::NoFiles);
            assert!(
                !compiled.has_errors() && compiled.programs.len() == 1,
                "the generated task compiles"
            );
            drop(compiled);
            measure_compile(&source)
        }
        "parse" => {
            let source = tasks::front_end(primitives);
            measure_parse(&source)
        }
        "check" => {
            let source = tasks::front_end(primitives);
            let file = imp_grammar::parse(&source).expect("the generated file parses");
            measure_check(&file, &source)
        }
        "parse_check" => {
            let source = tasks::front_end(primitives);
            measure_parse_check(&source)
        }
        "check_every_kind" => {
            let source = tasks::every_kind(primitives);
            measure_parse_check(&source)
        }
        other => {
            eprintln!("unknown measurement `{other}`");
            std::process::exit(2);
        }
    };
    black_box(out);
}
