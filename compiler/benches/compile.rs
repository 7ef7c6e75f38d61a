//! Speed of the whole compilation — check, lowering and every analysis (curl,
//! passivity, speed bound, reachability, equilibrium and trap search) — over
//! generated tasks of 100, 1 k and 10 k primitives.
//!
//! Run with `cargo bench -p imp-compiler --bench compile`; the figures are
//! recorded in `BENCHMARKS.md` under "Compiler".

use divan::Bencher;

fn main() {
    divan::main();
}

const SIZES: &[usize] = &[100, 1_000, 10_000];

/// A task with `primitives` lines cycling through every kind the analyses
/// look at: valleys (some derived from tolerances), hills of several shapes,
/// linear and nonlinear dampers, a user potential and a force field.
fn generate(primitives: usize) -> String {
    let mut source = String::from(
        "robot arm = planar {\n\
         \x20   link upper length 0.5 m, mass 2 kg\n\
         \x20   link fore length 0.4 m, mass 1.5 kg\n\
         }\n\
         \n\
         endpoint {\n\
         \x20   mass 2 kg\n\
         }\n\
         \n\
         task many {\n\
         \x20   workspace from (0.1 m, 0.0 m) to (0.8 m, 0.6 m)\n",
    );
    for i in 0..primitives {
        let a = (i % 40) as f64 * 0.005;
        let line = match i % 8 {
            0 => format!(
                "    valley v{i} at ({:.3} m, 0.3 m) stiffness 200 N/m bound 2 N\n",
                0.4 + a
            ),
            1 => format!(
                "    valley t{i} at ({:.3} m, 0.35 m) tolerance (force 5 N, position 2 mm)\n",
                0.4 + a
            ),
            2 => format!(
                "    hill h{i} at (0.2 m, {:.3} m) radius 30 mm height 0.1 J\n",
                0.05 + a
            ),
            3 => format!(
                "    hill s{i} segment from (0.7 m, {:.3} m) to (0.75 m, {:.3} m) radius 20 mm height 0.1 J\n",
                a,
                a + 0.02
            ),
            4 => format!("    damper d{i} 2 N*s/m\n"),
            5 => format!("    damper n{i} force -(0.5 N*s^2/m^2) * norm(v) * v\n"),
            6 => format!(
                "    spring p{i} potential 0.5 * 10 N/m * ((x - {:.3} m)^2 + (y - 0.3 m)^2)\n",
                0.4 + a
            ),
            _ => format!(
                "    field f{i} force -(5 N/m) * (p - ({:.3} m, 0.3 m))\n",
                0.4 + a
            ),
        };
        source.push_str(&line);
    }
    source.push_str("}\n");
    source
}

fn clean(primitives: usize) -> String {
    let source = generate(primitives);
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

#[divan::bench(args = SIZES, sample_count = 10, sample_size = 1)]
fn compile(bencher: Bencher, primitives: usize) {
    let source = clean(primitives);
    bencher.bench(|| {
        imp_compiler::compile(
            divan::black_box(&source),
            "bench.imp",
            &imp_compiler::NoFiles,
        )
    });
}
