//! Every diagnostic code has a long explanation, `imp explain` prints it, and
//! the explanation's examples are themselves tests: the first ```imp block
//! must produce the code, the second (the fix) must not.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// The codes declared in the diagnostic enums of the libraries.
fn declared_codes() -> BTreeSet<String> {
    let mut codes = BTreeSet::new();
    for file in [
        "grammar/src/error.rs",
        "compiler/src/diag.rs",
        "runtime/src/robot/error.rs",
        "runtime/src/program.rs",
        "runtime/src/sim/error.rs",
        "runtime/src/session.rs",
        "runtime/src/study/error.rs",
        "src/serve/protocol.rs",
        "src/error.rs",
    ] {
        let text = std::fs::read_to_string(file).expect("read diagnostic source");
        for part in text.split("code(").skip(1) {
            let code: String = part
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric())
                .collect();
            if code.len() == 5 {
                codes.insert(code);
            }
        }
    }
    codes
}

fn explanation(code: &str) -> Option<String> {
    std::fs::read_to_string(Path::new("docs/diagnostics").join(format!("{code}.md"))).ok()
}

/// The ```imp code blocks of a markdown text, in order.
fn imp_blocks(markdown: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut rest = markdown;
    while let Some(start) = rest.find("```imp\n") {
        let body = &rest[start + "```imp\n".len()..];
        let Some(end) = body.find("```") else { break };
        blocks.push(body[..end].to_string());
        rest = &body[end..];
    }
    blocks
}

/// Reads the files an example names, relative to docs/diagnostics/.
struct FsFiles;

impl imp_compiler::Files for FsFiles {
    fn read(&self, path: &str) -> Result<String, String> {
        std::fs::read_to_string(path).map_err(|e| e.to_string())
    }
}

/// The codes `imp check` reports for an example, as if it were a file in
/// docs/diagnostics/ (so a URDF it names is found relative to that folder).
fn codes_reported(code: &str, source: &str) -> Vec<String> {
    let file = format!("docs/diagnostics/{code}.md");
    imp_compiler::compile(source, &file, &FsFiles)
        .diags
        .iter()
        .filter_map(|d| miette::Diagnostic::code(d).map(|c| c.to_string()))
        .collect()
}

#[test]
fn every_declared_code_is_explained() {
    let missing: Vec<String> = declared_codes()
        .into_iter()
        .filter(|c| explanation(c).is_none())
        .collect();
    assert!(
        missing.is_empty(),
        "no docs/diagnostics/CODE.md for {missing:?}"
    );
}

#[test]
fn every_explanation_is_of_a_declared_code() {
    let declared = declared_codes();
    for entry in std::fs::read_dir("docs/diagnostics").expect("docs/diagnostics exists") {
        let path = entry.expect("dir entry").path();
        let code = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("")
            .to_string();
        if path.extension().is_some_and(|e| e == "md") && code != "README" {
            assert!(
                declared.contains(&code),
                "{} explains no declared code",
                path.display()
            );
        }
    }
}

/// The warnings of a run's summary (runtime/src/sim/error.rs, `RunWarning`): in the
/// compiler's range of codes, but raised by `imp run`; their examples show the run
/// and are tested by the hostile suite (`tests/hostile/plant.rs`).
const RUN_WARNINGS: &[&str] = &["W0560"];

#[test]
fn erroneous_examples_produce_their_code_and_fixes_do_not() {
    let mut problems = Vec::new();
    for code in declared_codes() {
        let Some(text) = explanation(&code) else {
            continue;
        };
        let blocks = imp_blocks(&text);
        // Codes raised by the compiler have a task file as their example;
        // robot, program and run errors show a command and its output.
        let compiler_code = matches!(&code[1..3], "01" | "02" | "03" | "04" | "05")
            && !RUN_WARNINGS.contains(&code.as_str());
        let Some(bad) = blocks.first() else {
            if compiler_code {
                problems.push(format!("{code}: no ```imp example"));
            } else if !text.contains("## Example") {
                problems.push(format!("{code}: no example"));
            }
            continue;
        };
        let reported = codes_reported(&code, bad);
        if !reported.contains(&code) {
            problems.push(format!("{code}: the example reports {reported:?}"));
        }
        if let Some(fixed) = blocks.get(1) {
            let reported = codes_reported(&code, fixed);
            if reported.contains(&code) {
                problems.push(format!("{code}: the fixed example still reports it"));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn every_code_used_in_the_ui_suite_is_explained() {
    fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("read dir").flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "imp") {
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(Path::new("tests/ui"), &mut files);
    let mut used = BTreeSet::new();
    for f in files {
        let text = std::fs::read_to_string(&f).expect("read ui case");
        for line in text.lines() {
            if let Some(at) = line.find("//~") {
                used.extend(line[at + 3..].split_whitespace().map(str::to_string));
            }
        }
    }
    for code in used {
        let out = Command::new(env!("CARGO_BIN_EXE_imp"))
            .args(["explain", &code])
            .output()
            .expect("run imp explain");
        assert!(out.status.success(), "`imp explain {code}` failed");
        assert!(
            String::from_utf8_lossy(&out.stdout).contains(&code),
            "`imp explain {code}` does not mention the code"
        );
    }
}

#[test]
fn explain_rejects_an_unknown_code() {
    let out = Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(["explain", "E9999"])
        .output()
        .expect("run imp explain");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("E9999"));
}

#[test]
fn the_reserved_words_listed_in_e0102_are_the_grammars() {
    let text = explanation("E0102").expect("E0102.md");
    let listed: Vec<&str> = text
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|w| imp_grammar::ast::is_keyword(w))
        .collect();
    for word in imp_grammar::ast::KEYWORDS {
        assert!(listed.contains(word), "E0102.md does not list `{word}`");
    }
}

/// The run errors whose explanation shows a whole task file and `imp run` on it
/// exactly as the binary prints it (the others elide the file or have drifted; each
/// joins this list once its example is whole and true).
const RUN_EXAMPLES_AS_PRINTED: &[&str] = &["E1013", "E1050"];

#[test]
fn run_error_examples_are_what_imp_run_prints() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("explain-run-examples");
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    for code in RUN_EXAMPLES_AS_PRINTED {
        let text = explanation(code).expect("an explanation");
        // ```text, `$ cat FILE`, the file, `$ imp run FILE`, what it prints, ```.
        let block = text
            .split("```text\n")
            .nth(1)
            .and_then(|b| b.split("```").next())
            .unwrap_or_else(|| panic!("{code}: no text example"));
        let (cat, rest) = block
            .strip_prefix("$ cat ")
            .and_then(|b| b.split_once('\n'))
            .unwrap_or_else(|| panic!("{code}: the example does not open with `$ cat FILE`"));
        let command = format!("$ imp run {cat}\n");
        let (file, shown) = rest
            .split_once(command.as_str())
            .unwrap_or_else(|| panic!("{code}: no `{}`", command.trim()));
        std::fs::write(dir.join(cat), file).expect("write the example");
        let out = Command::new(env!("CARGO_BIN_EXE_imp"))
            .args(["run", cat])
            .current_dir(&dir)
            .env_remove("COLUMNS")
            .env("NO_COLOR", "1")
            .output()
            .expect("imp runs");
        assert_eq!(out.status.code(), Some(1), "{code}: a run error");
        let printed = String::from_utf8_lossy(&out.stderr);
        assert!(
            printed == shown,
            "{code}: the explanation shows\n{shown}\nbut `imp run` prints\n{printed}"
        );
    }
}
