//! The language test suite: one test per file.
//!
//! - `tests/ui/**/*.imp`: `imp check` is run on the file. Every line that
//!   should get a diagnostic carries an annotation `//~ CODE` (several codes may
//!   follow one `//~`); the harness checks that exactly those codes are reported
//!   on exactly those lines, that the exit code is 1 when an error is expected
//!   and 0 otherwise, and that the rendered output equals `NAME.stderr` beside
//!   the input. All mismatches of a file are reported together.
//! - `tests/fmt/*.imp`: `imp fmt` output equals `NAME.fmt`, and is idempotent.
//! - `tests/compile/*.imp`: `imp compile --explain` writes `NAME.ron` (the
//!   program) and prints `NAME.explain` (derived values and certificates). The
//!   examples of `COMPILED_EXAMPLES` are compiled from `examples/` itself, against
//!   goldens of the same names in `tests/compile/`; no copy of an example is kept
//!   there.
//! - every `.imp` under `examples/` and `tests/run/`: `imp run --json` gives the
//!   summary in `tests/run/NAME.json`, every number rounded to 4 significant
//!   digits (so the goldens pin behaviour, not the last bits of libm); the
//!   exit status is 3 exactly when the summary's `result` is `failed`. A run
//!   that ends in a run error instead has its rendered error in
//!   `tests/run/NAME.stderr` (exit status 1, no summary).
//! - every `.imp` under `examples/` and `tests/ui/`: formatting is idempotent
//!   and the formatted file parses to the same AST.
//!
//! `BLESS=1 cargo test --test ui` rewrites the golden files from the current
//! output; review the diff before committing it.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

fn bless() -> bool {
    std::env::var_os("BLESS").is_some_and(|v| v != "0")
}

fn imp(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(args)
        .env_remove("COLUMNS")
        .env("NO_COLOR", "1")
        .output()
        .expect("the imp binary runs")
}

/// Parses `//~ CODE CODE` annotations: line number → sorted codes.
fn annotations(source: &str) -> BTreeMap<usize, Vec<String>> {
    let mut expected = BTreeMap::new();
    for (i, line) in source.lines().enumerate() {
        if let Some(at) = line.find("//~") {
            let codes: Vec<String> = line[at + 3..]
                .split_whitespace()
                .take_while(|w| is_code(w))
                .map(str::to_string)
                .collect();
            if !codes.is_empty() {
                let mut codes = codes;
                codes.sort();
                expected.insert(i + 1, codes);
            }
        }
    }
    expected
}

fn is_code(w: &str) -> bool {
    w.len() == 5
        && (w.starts_with('E') || w.starts_with('W'))
        && w[1..].chars().all(|c| c.is_ascii_digit())
}

/// Compares `actual` with the golden file, or rewrites it under BLESS.
fn golden(path: &Path, actual: &str, problems: &mut Vec<String>) {
    if bless() {
        if actual.is_empty() {
            let _ = std::fs::remove_file(path);
        } else {
            std::fs::write(path, actual).expect("write golden file");
        }
        return;
    }
    let expected = std::fs::read_to_string(path).unwrap_or_default();
    if expected != actual {
        problems.push(format!(
            "output differs from {} (BLESS=1 to regenerate, then review the diff):\n{}",
            path.display(),
            similar_asserts::SimpleDiff::from_str(&expected, actual, "expected", "actual")
        ));
    }
}

fn ui(path: &Path, source: String) -> datatest_stable::Result<()> {
    let file = path.to_str().expect("UTF-8 path");
    let mut problems = Vec::new();

    // Annotations against the JSON diagnostics.
    let json = imp(&["check", "--message-format", "json", file]);
    let mut actual: BTreeMap<usize, Vec<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&json.stdout).lines() {
        let v: serde_json::Value = serde_json::from_str(line)?;
        let line_no = v["line"].as_u64().unwrap_or(0) as usize;
        let code = v["code"].as_str().unwrap_or("?").to_string();
        actual.entry(line_no).or_default().push(code);
    }
    for codes in actual.values_mut() {
        codes.sort();
    }
    let expected = annotations(&source);
    let lines: std::collections::BTreeSet<usize> =
        expected.keys().chain(actual.keys()).copied().collect();
    for line in lines {
        let e = expected.get(&line).cloned().unwrap_or_default();
        let a = actual.get(&line).cloned().unwrap_or_default();
        if e != a {
            problems.push(format!("line {line}: expected {e:?}, reported {a:?}"));
        }
    }

    // Exit code: 1 when an error is expected, 0 otherwise.
    let expects_error = expected.values().flatten().any(|c| c.starts_with('E'));
    let human = imp(&["check", file]);
    let code = human.status.code();
    let want = if expects_error { 1 } else { 0 };
    if code != Some(want) {
        problems.push(format!("exit code {code:?}, expected {want}"));
    }

    // The rendered output against the golden file.
    let stderr = String::from_utf8_lossy(&human.stderr).replace('\\', "/");
    golden(&path.with_extension("stderr"), &stderr, &mut problems);

    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{file}:\n  {}", problems.join("\n  ")).into())
    }
}

fn fmt_case(path: &Path, source: String) -> datatest_stable::Result<()> {
    let mut problems = Vec::new();
    let formatted = imp_grammar::format::format_source(&source)
        .map_err(|e| format!("{}: does not parse: {e}", path.display()))?;
    golden(&path.with_extension("fmt"), &formatted, &mut problems);
    let again = imp_grammar::format::format_source(&formatted)?;
    if again != formatted {
        problems.push("formatting is not idempotent".to_string());
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{}:\n  {}", path.display(), problems.join("\n  ")).into())
    }
}

/// The examples whose compile goldens are kept in `tests/compile/` (`NAME.ron`,
/// `NAME.explain`), compiled from `examples/NAME.imp` itself: a copy beside the
/// goldens could drift from the example it stands for.
const COMPILED_EXAMPLES: &str =
    r"^(panda_insert|peg_in_hole|pick_and_place|tolerance_gains|wiping)\.imp$";

fn compile_case(path: &Path, _source: String) -> datatest_stable::Result<()> {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("case");
    if Path::new("examples").join(format!("{stem}.imp")).exists() {
        return Err(format!(
            "{}: a copy of examples/{stem}.imp; compile the example itself (COMPILED_EXAMPLES)",
            path.display()
        )
        .into());
    }
    compile_against(path, path)
}

/// An example of `COMPILED_EXAMPLES`, against its goldens in `tests/compile/`.
fn compile_example(path: &Path, _source: String) -> datatest_stable::Result<()> {
    let name = path.file_name().expect("a file name");
    compile_against(path, &Path::new("tests/compile").join(name))
}

/// `imp compile --explain` on `path`, against the goldens `GOLDENS.ron` and
/// `GOLDENS.explain`.
fn compile_against(path: &Path, goldens: &Path) -> datatest_stable::Result<()> {
    let file = path.to_str().expect("UTF-8 path");
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("case");
    let out = std::env::temp_dir().join(format!("imp-compile-{}-{stem}.ron", std::process::id()));
    let run = imp(&[
        "compile",
        file,
        "--explain",
        "-o",
        out.to_str().expect("UTF-8 temp path"),
    ]);
    let mut problems = Vec::new();
    if !run.status.success() {
        problems.push(format!(
            "imp compile failed:\n{}",
            String::from_utf8_lossy(&run.stderr)
        ));
    } else {
        let program = std::fs::read_to_string(&out)?;
        let _ = std::fs::remove_file(&out);
        golden(&goldens.with_extension("ron"), &program, &mut problems);
        golden(
            &goldens.with_extension("explain"),
            &String::from_utf8_lossy(&run.stdout),
            &mut problems,
        );
        // The program the runtime reads back is the one the compiler wrote.
        match imp_runtime::program::Program::from_ron(&program) {
            Ok(p) if p.to_ron() == program => {}
            Ok(_) => problems.push("RON → Program → RON is not exact".to_string()),
            Err(e) => problems.push(format!("the runtime rejects the program: {e}")),
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{file}:\n  {}", problems.join("\n  ")).into())
    }
}

/// Rounds every number in a JSON value to 4 significant digits.
fn round_json(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) => {
            if let Some(x) = n.as_f64()
                && !n.is_i64()
                && !n.is_u64()
            {
                let r = if x == 0.0 || !x.is_finite() {
                    x
                } else {
                    let digits = 3 - x.abs().log10().floor() as i32;
                    let scale = 10f64.powi(digits);
                    (x * scale).round() / scale
                };
                // -0 and 0 print alike.
                let r = if r == 0.0 { 0.0 } else { r };
                if let Some(m) = serde_json::Number::from_f64(r) {
                    *n = m;
                }
            }
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(round_json),
        serde_json::Value::Object(map) => map.values_mut().for_each(round_json),
        _ => {}
    }
}

fn run_case(path: &Path, _source: String) -> datatest_stable::Result<()> {
    let file = path.to_str().expect("UTF-8 path");
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("case");
    let out = imp(&["run", file, "--json"]);
    let mut problems = Vec::new();
    // A run that ends in a run error (such as E1050, a grasp where the workpiece is
    // not) has its rendered error in `tests/run/NAME.stderr` instead of a summary:
    // exit status 1, nothing on stdout.
    let error = Path::new("tests/run").join(format!("{stem}.stderr"));
    if error.exists() {
        if out.status.code() != Some(1) || !out.stdout.is_empty() {
            problems.push(format!(
                "a run error was expected (status 1, no summary), got status {:?}",
                out.status.code()
            ));
        }
        let stderr = String::from_utf8_lossy(&out.stderr).replace('\\', "/");
        golden(&error, &stderr, &mut problems);
        return if problems.is_empty() {
            Ok(())
        } else {
            Err(format!("{file}:\n  {}", problems.join("\n  ")).into())
        };
    }
    // A task that ended in `fail` ran as it should and exits with status 3
    // (issue 13 §6): exactly when its summary says so.
    let failed = out.status.code() == Some(3);
    if failed != String::from_utf8_lossy(&out.stdout).contains("\"result\":\"failed\"") {
        problems.push(format!(
            "exit status {:?} disagrees with the summary's result",
            out.status.code()
        ));
    }
    if !out.status.success() && !failed {
        problems.push(format!(
            "imp run failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        ));
    } else {
        let mut summary: serde_json::Value = serde_json::from_slice(&out.stdout)?;
        round_json(&mut summary);
        let text = serde_json::to_string_pretty(&summary)? + "\n";
        golden(
            &Path::new("tests/run").join(format!("{stem}.json")),
            &text,
            &mut problems,
        );
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{file}:\n  {}", problems.join("\n  ")).into())
    }
}

/// The AST with every span removed, for comparing trees parsed from different text.
fn shape(file: &imp_grammar::ast::File) -> String {
    let debug = format!("{file:?}");
    let mut out = String::with_capacity(debug.len());
    let mut rest = debug.as_str();
    while let Some(at) = rest.find("Span { start: ") {
        out.push_str(&rest[..at]);
        let end = rest[at..].find('}').map_or(rest.len(), |n| at + n + 1);
        out.push_str("Span");
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

fn fmt_idempotent(path: &Path, source: String) -> datatest_stable::Result<()> {
    let Ok(tree) = imp_grammar::parse(&source) else {
        // Files with syntax errors are the error tests' business.
        return Ok(());
    };
    let once = imp_grammar::format::format_source(&source)?;
    let twice = imp_grammar::format::format_source(&once)?;
    if once != twice {
        return Err(format!(
            "{}: fmt is not idempotent:\n{}",
            path.display(),
            similar_asserts::SimpleDiff::from_str(&once, &twice, "once", "twice")
        )
        .into());
    }
    let reparsed = imp_grammar::parse(&once)?;
    if shape(&tree) != shape(&reparsed) {
        return Err(format!(
            "{}: the formatted file parses to a different AST",
            path.display()
        )
        .into());
    }
    // Every comment survives.
    let before = imp_grammar::comments::comments(&source).len();
    let after = imp_grammar::comments::comments(&once).len();
    if before != after {
        return Err(format!(
            "{}: {before} comments before fmt, {after} after",
            path.display()
        )
        .into());
    }
    Ok(())
}

datatest_stable::harness! {
    { test = ui, root = "tests/ui", pattern = r"\.imp$" },
    { test = fmt_case, root = "tests/fmt", pattern = r"\.imp$" },
    { test = compile_case, root = "tests/compile", pattern = r"\.imp$" },
    { test = compile_example, root = "examples", pattern = COMPILED_EXAMPLES },
    { test = run_case, root = "examples", pattern = r"\.imp$" },
    { test = run_case, root = "tests/run", pattern = r"\.imp$" },
    { test = fmt_idempotent, root = "examples", pattern = r"\.imp$" },
    { test = fmt_idempotent, root = "tests/ui", pattern = r"\.imp$" },
}
