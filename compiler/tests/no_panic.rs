//! The front end never panics: random bytes and random token soup go through
//! `check` and the formatter, and a formatted file formats to itself.
//!
//! The fuzz target in `fuzz/` explores the same property for much longer; this
//! test keeps it in the normal suite. `PROPTEST_CASES=N` runs more cases.

use imp_grammar::ast::KEYWORDS;
use imp_grammar::format::format_source;
use proptest::prelude::*;

/// Runs the whole front end on `source` and checks the formatter's promise.
fn front_end(source: &str) {
    let _ = imp_compiler::check(source);
    if let Ok(formatted) = format_source(source) {
        let again = format_source(&formatted)
            .unwrap_or_else(|e| panic!("formatted output does not parse: {e}\n---\n{formatted}"));
        assert_eq!(formatted, again, "formatting is not idempotent");
    }
}

/// Words that are not keywords: user names, statement heads, functions, context variables.
const NAMES: &[&str] = &[
    "arm", "seat", "home", "k", "x", "y", "z", "v", "p", "r", "sqrt", "sin", "norm", "line",
    "circle", "polyline", "column", "boom", "_a1",
];

const UNITS: &[&str] = &[
    "m", "mm", "kg", "s", "ms", "N", "kN/m", "N/m", "N*s/m", "m/s", "m/s^2", "J", "deg", "rad",
    "N*m/rad", "N^2*s", "kg*m^2", "%", "Hz", "s^-1",
];

const PUNCTUATION: &[&str] = &[
    "(", ")", "[", "]", "{", "}", ",", ";", "=", "+", "-", "*", "/", "^", ">", "<", ">=", "<=",
    ":", "\"", "//", ".",
];

/// One token of the soup, with the separator that follows it.
fn token() -> impl Strategy<Value = String> {
    let word = prop_oneof![
        4 => prop::sample::select(KEYWORDS).prop_map(str::to_string),
        2 => prop::sample::select(NAMES).prop_map(str::to_string),
        3 => prop::sample::select(PUNCTUATION).prop_map(str::to_string),
        2 => prop::sample::select(UNITS).prop_map(str::to_string),
        2 => (0u32..1000, prop::option::of(0u32..100)).prop_map(|(i, f)| match f {
            Some(f) => format!("{i}.{f}"),
            None => i.to_string(),
        }),
        1 => (0u32..10, -20i32..20).prop_map(|(m, e)| format!("{m}e{e}")),
        1 => "[a-z ]{0,6}".prop_map(|s| format!("\"{s}\"")),
        1 => Just("\n".to_string()),
    ];
    let separator = prop_oneof![6 => Just(" "), 2 => Just(""), 1 => Just("\n"), 1 => Just("\t")];
    (word, separator).prop_map(|(w, s)| w + s)
}

/// A sequence of tokens joined into source text.
fn soup() -> impl Strategy<Value = String> {
    prop::collection::vec(token(), 0..60).prop_map(|tokens| tokens.concat())
}

/// A plausible file skeleton with soup inside its blocks, to reach the checker
/// past the parser more often.
fn skeleton() -> impl Strategy<Value = String> {
    (soup(), soup(), soup()).prop_map(|(a, b, c)| {
        format!(
            "robot arm = planar {{\n    link a length 1 m, mass 1 kg\n    {a}\n}}\n\
             endpoint {{ mass 1 kg }}\n\
             task t {{\n    valley v at (1 m, 0 m) stiffness 10 N/m\n    {b}\n}}\n\
             world {{ {c} }}\n"
        )
    })
}

proptest! {
    // The default 256 cases per test; `PROPTEST_CASES` overrides it.
    #[test]
    fn random_bytes_do_not_panic(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        front_end(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn token_soup_does_not_panic(source in soup()) {
        front_end(&source);
    }

    #[test]
    fn soup_inside_a_file_does_not_panic(source in skeleton()) {
        front_end(&source);
    }
}
