//! `imp fmt` on files: in place, `--check`, and a file that does not parse is left alone.

use std::process::Command;

fn imp(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("the imp binary runs")
}

#[test]
fn fmt_rewrites_in_place_and_check_reports_unformatted_files() {
    let dir = std::env::temp_dir().join(format!("imp-fmt-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let messy = dir.join("messy.imp");
    let broken = dir.join("broken.imp");
    std::fs::write(&messy, "let  a=1 m // one\nlet b = a*2\n").unwrap();
    std::fs::write(&broken, "let a = (1 m\n").unwrap();

    let check = imp(&["fmt", "--check", messy.to_str().unwrap()]);
    assert_eq!(check.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&check.stderr).contains("not formatted"));
    assert_eq!(
        std::fs::read_to_string(&messy).unwrap(),
        "let  a=1 m // one\nlet b = a*2\n"
    );

    let fmt = imp(&["fmt", messy.to_str().unwrap()]);
    assert!(fmt.status.success());
    assert_eq!(
        std::fs::read_to_string(&messy).unwrap(),
        "let a = 1 m  // one\nlet b = a * 2\n"
    );
    let again = imp(&["fmt", "--check", messy.to_str().unwrap()]);
    assert!(again.status.success());

    let bad = imp(&["fmt", broken.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("E0104"));
    assert_eq!(
        std::fs::read_to_string(&broken).unwrap(),
        "let a = (1 m\n",
        "nothing lost"
    );

    let missing = imp(&["fmt", dir.join("none.imp").to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fmt_in_place_keeps_a_crlf_file_crlf() {
    // Issue 15: `imp fmt` silently turned CRLF into LF. The bytes on disk are what
    // an editor on Windows sees, so they are read back as bytes.
    let dir = std::env::temp_dir().join(format!("imp-fmt-crlf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("crlf.imp");
    std::fs::write(
        &file,
        "let  a=1 m // one\r\nlet b = (\r\n  1 m, // x\r\n 2 m)\r\n",
    )
    .unwrap();
    let fmt = imp(&["fmt", file.to_str().unwrap()]);
    assert!(
        fmt.status.success(),
        "{}",
        String::from_utf8_lossy(&fmt.stderr)
    );
    let bytes = std::fs::read(&file).unwrap();
    assert_eq!(
        String::from_utf8(bytes).unwrap(),
        "let a = 1 m  // one\r\nlet b = (\r\n    1 m,  // x\r\n    2 m\r\n)\r\n"
    );
    let again = imp(&["fmt", "--check", file.to_str().unwrap()]);
    assert!(again.status.success(), "a formatted CRLF file is formatted");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_exit_codes_and_completions() {
    assert_eq!(
        imp(&["check", "examples/tolerance_gains.imp"])
            .status
            .code(),
        Some(0)
    );
    assert_eq!(
        imp(&["check", "tests/ui/units/bare_number.imp"])
            .status
            .code(),
        Some(1)
    );
    assert_eq!(imp(&["check", "no/such.imp"]).status.code(), Some(2));
    assert_eq!(imp(&["check"]).status.code(), Some(2), "usage error");
    let bash = imp(&["completions", "bash"]);
    assert!(bash.status.success());
    assert!(String::from_utf8_lossy(&bash.stdout).contains("imp"));
}
