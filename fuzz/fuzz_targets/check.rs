//! Fuzz target: arbitrary bytes through the whole front end.
//!
//! Valid UTF-8 input goes to `imp_compiler::check` and to the formatter; when
//! the formatter succeeds its output must parse to the same AST (spans aside)
//! and formatting it again must change nothing. The parser is the pest grammar
//! alone; a crash anywhere in it, the checker or the formatter is a finding.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(source) = std::str::from_utf8(data) else {
        return;
    };
    let _ = imp_compiler::check(source);
    let Ok(formatted) = imp_grammar::format::format_source(source) else {
        return;
    };
    let original =
        imp_grammar::parse(source).expect("format_source succeeded, so the input parses");
    let reparsed = match imp_grammar::parse(&formatted) {
        Ok(file) => file,
        Err(error) => panic!("formatted output does not parse: {error}\n---\n{formatted}"),
    };
    assert_eq!(
        without_spans(&format!("{original:?}")),
        without_spans(&format!("{reparsed:?}")),
        "formatting changed the AST\n---\n{formatted}"
    );
    let again = imp_grammar::format::format_source(&formatted).expect("formatted output parses");
    assert_eq!(formatted, again, "formatting is not idempotent");
});

/// The debug rendering of an AST with every `Span { start: .., end: .. }` removed,
/// so that trees parsed from differently laid-out text compare equal.
fn without_spans(debug: &str) -> String {
    const OPEN: &str = "Span { start: ";
    let mut out = String::with_capacity(debug.len());
    let mut rest = debug;
    while let Some(at) = rest.find(OPEN) {
        out.push_str(&rest[..at]);
        let after = &rest[at..];
        let close = after.find('}').map_or(after.len(), |i| i + 1);
        out.push_str("Span");
        rest = &after[close..];
    }
    out.push_str(rest);
    out
}
