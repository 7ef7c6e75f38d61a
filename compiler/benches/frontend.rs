//! Speed of the front end: parse alone, check alone (of a parsed file) and
//! parse + check, over generated files of 1 k, 10 k and 100 k primitives, in
//! bytes of source per second.
//!
//! Run with `cargo bench -p imp-compiler --bench frontend`; the figures are
//! recorded in `BENCHMARKS.md` under "Front end".

use divan::Bencher;
use divan::counter::BytesCount;

fn main() {
    divan::main();
}

/// The sizes measured, in primitives.
const SIZES: &[usize] = &[1_000, 10_000, 100_000];

/// A clean file: a two-link planar arm, an end-point and one task with
/// `primitives` lines cycling through a valley, a sphere hill and a damper.
fn generate(primitives: usize) -> String {
    let mut source = String::from(
        "// Generated for the front-end benchmark.\n\
         robot arm = planar {\n\
         \x20   link upper length 0.5 m, mass 2 kg\n\
         \x20   link fore length 0.4 m, mass 1.5 kg\n\
         \x20   gravity (0, -9.81) m/s^2\n\
         }\n\
         \n\
         endpoint { mass 2 kg }\n\
         \n\
         let home = (0.5 m, 0.3 m)\n\
         \n\
         task many {\n",
    );
    for i in 0..primitives {
        let line = match i % 3 {
            0 => format!(
                "    valley v{i} at home + ({} mm, 0 m) stiffness 200 N/m damping 20 N*s/m\n",
                i % 50
            ),
            1 => format!(
                "    hill h{i} sphere at (0.4 m, {} cm) core 5 mm radius 80 mm height 0.5 J\n",
                i % 50
            ),
            _ => format!("    damper d{i} 4 N*s/m\n"),
        };
        source.push_str(&line);
    }
    source.push_str("}\n");
    source
}

/// The generated file, after making sure it checks clean (a benchmark of
/// error reporting would measure something else).
fn clean_source(primitives: usize) -> String {
    let source = generate(primitives);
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
