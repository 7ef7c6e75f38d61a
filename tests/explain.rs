//! Every diagnostic code has a long explanation, listed in
//! docs/diagnostics/README.md, `imp explain` prints it, and the explanation's
//! examples are themselves tests: the first ```imp block must produce the code,
//! the second (the fix) must not, and the shell sessions of the robot, program,
//! run, serve, command-line and study errors (E08xx–E13xx), the fix's too, print
//! what the page shows.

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
fn every_declared_code_is_in_the_index() {
    let index = std::fs::read_to_string("docs/diagnostics/README.md").expect("the index");
    let missing: Vec<String> = declared_codes()
        .into_iter()
        .filter(|c| !index.contains(&format!("| [{c}]({c}.md) |")))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/diagnostics/README.md does not list {missing:?}"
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

/// The families of codes whose pages show a shell session, run by
/// [`the_sessions_shown_for_command_errors_are_what_imp_prints`]: robot (E08xx),
/// program (E09xx), run (E10xx), serve (E11xx), command-line (E12xx) and study
/// (E13xx) errors. (The compiler's codes, E01xx–E05xx and the warnings, have a
/// task file as their example instead.)
const SESSION_FAMILIES: &[&str] = &["E08", "E09", "E10", "E11", "E12", "E13"];

/// Codes of those families that no input produces any more: their page says since
/// when and what refuses the input now ("no longer emitted"), and shows no
/// session that would print them. (Codes are never renumbered or reused, so the
/// code and its page stay.)
const RETIRED_CODES: &[&str] = &[];

/// Codes that remain as a last guard but that no known input reaches, because an
/// earlier check stops every input found so far; the page says which check, in
/// a sentence with "no known input", and its sessions (if any) do not print it.
/// - E1006: a run state that stops being finite; the plant's checks stop first.
/// - E0908: a compiled program the validator refuses; the compiler's checks
///   refuse every such task first.
const GUARD_CODES: &[&str] = &["E1006", "E0908"];

/// Codes whose example cannot be a shell session of the `imp` binary, each with
/// the reason; their page shows the message without a `$` command (its other
/// sessions, run like any, do not print it), and a test of the library produces
/// it (named here).
/// - E0808: a `Workspace` used with another chain is a misuse of the runtime
///   library's API that no `imp` command can commit (runtime/tests/robot_urdf.rs).
/// - E0810: a non-finite joint value reaches the robot library only through its
///   API: `imp inspect` refuses it as a flag's value first (E1210), a program
///   as E0904, `imp serve` as E1103 (runtime/tests/robot_urdf.rs,
///   runtime/src/robot/error.rs for the message).
/// - E0907: an expression 385 levels deep is a program too large to show on a
///   page (runtime/tests/program_validate.rs writes and refuses one).
const NO_SESSION_CODES: &[&str] = &["E0808", "E0810", "E0907"];

/// One step of a shell session shown in an explanation's ```text block.
#[derive(Debug)]
enum Step {
    /// `$ cat FILE` and the file: the test writes it.
    Cat { file: String, text: String },
    /// `$ imp serve …`, the `> ` lines it is sent and the `< ` lines it answers
    /// (a serve that stops before reading is a [`Step::Command`]).
    Serve {
        command: String,
        input: Vec<String>,
        shown: Vec<String>,
    },
    /// Any other command and what it prints (stdout and stderr as a terminal
    /// shows them).
    Command { command: String, shown: String },
}

/// The shell sessions of a markdown text: every ```text block that opens with a
/// `$ ` line, split into its steps.
fn sessions(markdown: &str) -> Vec<Vec<Step>> {
    let mut out = Vec::new();
    for block in markdown.split("```text\n").skip(1) {
        let Some(block) = block.split("```").next() else {
            continue;
        };
        if !block.starts_with("$ ") {
            continue;
        }
        let mut steps = Vec::new();
        for part in block[2..].split("\n$ ") {
            let (command, body) = part.split_once('\n').unwrap_or((part, ""));
            let body = if body.is_empty() || body.ends_with('\n') {
                body.to_string()
            } else {
                format!("{body}\n")
            };
            if let Some(file) = command.strip_prefix("cat ") {
                steps.push(Step::Cat {
                    file: file.to_string(),
                    text: body,
                });
            } else if command.starts_with("imp serve ") && body.lines().any(|l| l.starts_with("> "))
            {
                let lines = || body.lines();
                steps.push(Step::Serve {
                    command: command.to_string(),
                    input: lines()
                        .filter_map(|l| l.strip_prefix("> "))
                        .map(str::to_string)
                        .collect(),
                    shown: lines()
                        .filter_map(|l| l.strip_prefix("< "))
                        .map(str::to_string)
                        .collect(),
                });
            } else {
                steps.push(Step::Command {
                    command: command.to_string(),
                    shown: body,
                });
            }
        }
        out.push(steps);
    }
    out
}

/// Whether `printed` is what `shown` shows, where each `…` of `shown` stands for
/// any text (an elided summary, the rest of a long JSON line).
fn shows(shown: &str, printed: &str) -> bool {
    let parts: Vec<&str> = shown.split('…').collect();
    let (first, rest) = parts.split_first().expect("split yields a part");
    let Some(mut tail) = printed.strip_prefix(first) else {
        return false;
    };
    let Some((last, middle)) = rest.split_last() else {
        return tail.is_empty();
    };
    for part in middle {
        match tail.find(part) {
            Some(at) => tail = &tail[at + part.len()..],
            None => return false,
        }
    }
    tail.ends_with(last)
}

/// Whether a command's output reports an error: a line that is a code alone, as
/// miette prints one.
fn reports_an_error(printed: &str) -> bool {
    printed
        .lines()
        .any(|l| l.len() == 5 && l.starts_with('E') && l[1..].bytes().all(|b| b.is_ascii_digit()))
}

#[test]
fn the_sessions_shown_for_command_errors_are_what_imp_prints() {
    let bin = Path::new(env!("CARGO_BIN_EXE_imp"));
    let path = std::env::join_paths(
        std::iter::once(bin.parent().expect("the binary's folder").to_path_buf()).chain(
            std::env::var_os("PATH")
                .map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
                .unwrap_or_default(),
        ),
    )
    .expect("a PATH");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut problems = Vec::new();
    for code in declared_codes()
        .into_iter()
        .filter(|c| SESSION_FAMILIES.iter().any(|f| c.starts_with(f)))
    {
        let text = explanation(&code).expect("every code is explained");
        let retired = RETIRED_CODES.contains(&code.as_str());
        let guard = GUARD_CODES.contains(&code.as_str());
        // A compiler's code in these ranges (a guard's link, E0813–E0818) has a
        // task file as its example, run by the test above.
        if !imp_blocks(&text).is_empty() {
            continue;
        }
        let no_session = NO_SESSION_CODES.contains(&code.as_str());
        if retired && !text.contains("no longer emitted") {
            problems.push(format!("{code}: retired, but its page does not say so"));
        }
        if guard && !text.to_lowercase().contains("no known input") {
            problems.push(format!(
                "{code}: reached by no known input, but its page does not say so"
            ));
        }
        // Each page's sessions run in order in one fresh folder, beside the examples
        // and the test inputs (read only: every session writes in its folder).
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join("explain-sessions")
            .join(&code);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("a scratch folder");
        for shared in ["examples", "tests"] {
            std::os::unix::fs::symlink(root.join(shared), dir.join(shared))
                .expect("link the examples");
        }
        let sh = |command: &str| {
            let mut c = Command::new("sh");
            c.arg("-c")
                .arg(command)
                .current_dir(&dir)
                .env("PATH", &path)
                .env("NO_COLOR", "1")
                .env_remove("COLUMNS");
            c
        };
        let mut shows_code = false;
        for step in sessions(&text).into_iter().flatten() {
            match step {
                Step::Cat { file, text } => {
                    if text.contains('…') {
                        problems.push(format!("{code}: `$ cat {file}` elides the file"));
                    }
                    std::fs::write(dir.join(&file), text).expect("write the example file");
                }
                Step::Command { command, shown } => {
                    let out = sh(&format!("exec 2>&1; {command}"))
                        .stdin(std::process::Stdio::null())
                        .output()
                        .expect("sh runs");
                    let printed = String::from_utf8_lossy(&out.stdout);
                    if !shows(&shown, &printed) {
                        problems.push(format!(
                            "{code}: for `$ {command}` the page shows\n{shown}\nbut it prints\n{printed}"
                        ));
                    }
                    if out.status.success() == reports_an_error(&printed) {
                        problems.push(format!(
                            "{code}: `$ {command}` exits with {} and prints\n{printed}",
                            out.status
                        ));
                    }
                    shows_code |= command.starts_with("imp ") && printed.contains(code.as_str());
                }
                Step::Serve {
                    command,
                    input,
                    shown,
                } => {
                    use std::io::Write;
                    let mut child = sh(&command)
                        .stdin(std::process::Stdio::piped())
                        .stdout(std::process::Stdio::piped())
                        .stderr(std::process::Stdio::null())
                        .spawn()
                        .expect("imp serve starts");
                    let mut stdin = child.stdin.take().expect("a stdin");
                    for line in &input {
                        writeln!(stdin, "{line}").expect("send a state");
                    }
                    drop(stdin);
                    let out = child.wait_with_output().expect("imp serve ends");
                    let printed = String::from_utf8_lossy(&out.stdout);
                    // Line by line: an elision stands for part of one answer.
                    let answers: Vec<&str> = printed.lines().collect();
                    let same = answers.len() == shown.len()
                        && shown.iter().zip(&answers).all(|(s, p)| shows(s, p));
                    if !out.status.success() || !same {
                        let shown = shown.join("\n");
                        problems.push(format!(
                            "{code}: for `$ {command}` the page shows\n{shown}\nbut it answers ({})\n{printed}",
                            out.status
                        ));
                    }
                    shows_code |= printed.contains(&format!("\"error\":\"{code}\""));
                }
            }
        }
        match (shows_code, retired || guard || no_session) {
            (false, false) => problems.push(format!(
                "{code}: no `$ imp …` session on its page reports it"
            )),
            (true, true) => problems.push(format!(
                "{code}: listed as reached by no input, but its page's session reports it"
            )),
            _ => {}
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n\n"));
}
