//! Deep and long expressions through the built `imp` (on the main thread's
//! stack): `check`, `compile` and `fmt` end with success or a coded error,
//! never a signal or a panic, on the inputs that used to overflow the stack
//! and on tasks whose fields sit just inside the front end's depth limits.

use std::path::Path;
use std::process::Command;

use imp_grammar::{MAX_EXPR_DEPTH, MAX_NESTING};

const HEAD: &str = "robot arm = planar {
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
}
endpoint { mass 2 kg }
let k = 100 N/m
task t {
    damper d 20 N*s/m
";

/// A task with one more primitive line.
fn task(line: &str) -> String {
    format!("{HEAD}    {line}\n}}\n")
}

/// Runs `imp COMMAND FILE` and returns the exit code and the codes it printed.
fn run(command: &str, path: &Path) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_imp"))
        .args([command, path.to_str().unwrap()])
        .env("NO_COLOR", "1")
        .output()
        .expect("the imp binary runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Every command on `source` ends with exit 0, or exit 1 and `want` among
/// the printed codes.
fn assert_survives(name: &str, source: &str, want: Option<&str>) {
    let dir = std::env::temp_dir().join(format!("imp-deep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.imp"));
    std::fs::write(&path, source).unwrap();
    for command in ["check", "compile", "fmt"] {
        let (code, stderr) = run(command, &path);
        let head: String = stderr.chars().take(600).collect();
        match want {
            Some(want) => {
                assert_eq!(code, Some(1), "{name}: imp {command}: {head}");
                assert!(
                    stderr.contains(want),
                    "{name}: imp {command}: no {want}: {head}"
                );
            }
            None => assert_eq!(code, Some(0), "{name}: imp {command}: {head}"),
        }
    }
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn the_inputs_that_overflowed_the_stack_get_a_code() {
    let sum = format!("let a = {}\n", vec!["1 m"; 10_000].join("+"));
    let parens = format!("let a = {}1 m{}\n", "(".repeat(8_000), ")".repeat(8_000));
    let signs = format!("let a = {}1 m\n", "-".repeat(100_000));
    let powers = format!("let a = 2{}\n", "^2".repeat(100_000));
    assert_survives("sum", &sum, Some("E0106"));
    assert_survives("parens", &parens, Some("E0105"));
    assert_survives("signs", &signs, Some("E0106"));
    assert_survives("powers", &powers, Some("E0106"));
}

/// Fields and potentials just inside the limits go through the checker,
/// the analyses (differentiation included), lowering and the program writer.
#[test]
fn fields_at_the_depth_limit_compile() {
    let n = MAX_EXPR_DEPTH;
    let nest = MAX_NESTING / 2;
    let y = "-k * (y - 0.3 m)";
    let cases = [
        (
            "field_sum",
            format!(
                "field f force ({}, {y})",
                vec!["0.001 * k * x"; n - 4].join(" + ")
            ),
        ),
        (
            "field_product",
            format!("field f force (-k * x{}, {y})", " * 1".repeat(n - 4)),
        ),
        (
            "field_power",
            format!("field f force (-k * x * 1{}, {y})", "^1".repeat(n - 5)),
        ),
        (
            "field_signs",
            format!("field f force ({}k * x, {y})", "-".repeat(n - 4)),
        ),
        (
            "field_parens",
            format!(
                "field f force ({}-k * x{}, {y})",
                "(".repeat(nest),
                ")".repeat(nest)
            ),
        ),
        (
            "spring_sum",
            format!(
                "spring s potential {}",
                vec!["0.001 * k * x^2"; n - 3].join(" + ")
            ),
        ),
        (
            "spring_product",
            format!("spring s potential k * x^2{}", " * 1".repeat(n - 5)),
        ),
        (
            "spring_signs",
            format!("spring s potential {}k * x^2", "-".repeat(n - 6)),
        ),
    ];
    for (name, line) in &cases {
        assert_survives(name, &task(line), None);
    }
    let over = format!(
        "field f force ({}, {y})",
        vec!["0.001 * k * x"; n + 1].join(" + ")
    );
    assert_survives("field_over", &task(&over), Some("E0106"));
}
