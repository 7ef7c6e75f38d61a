//! Inputs the fuzzer found that once crashed the compiler.

/// A file whose definitions use each other (found by `fuzz/` as a stack
/// overflow in the checker's expansion of `use`).
#[test]
fn mutually_recursive_definitions_are_an_error_not_a_stack_overflow() {
    let source = include_str!("recursive_use.imp.txt");
    let _ = imp_compiler::check(source);
    let direct = "def a(p: m) = {\n    use b = a(p)\n}\ntask t {\n    use c = a((1 m, 1 m))\n}\n";
    let codes: Vec<String> = imp_compiler::check(direct)
        .iter()
        .filter_map(|d| miette::Diagnostic::code(d).map(|c| c.to_string()))
        .collect();
    assert!(codes.contains(&"E0208".to_string()), "{codes:?}");
}
