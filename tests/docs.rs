//! The examples in docs/language.md are real: every ```imp block parses, and
//! the opening example checks clean.

fn blocks(markdown: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = markdown;
    while let Some(start) = rest.find("```imp\n") {
        let body = &rest[start + "```imp\n".len()..];
        let Some(end) = body.find("```") else { break };
        out.push(body[..end].to_string());
        rest = &body[end..];
    }
    out
}

#[test]
fn every_example_in_the_language_reference_parses() {
    let text = std::fs::read_to_string("docs/language.md").expect("docs/language.md");
    let blocks = blocks(&text);
    assert!(
        blocks.len() >= 15,
        "the reference has an example per construct"
    );
    for (i, b) in blocks.iter().enumerate() {
        if let Err(e) = imp_grammar::parse(b) {
            panic!("example {} does not parse: {e}\n{b}", i + 1);
        }
    }
    let errors: Vec<String> = imp_compiler::check(&blocks[0])
        .iter()
        .filter(|d| d.is_error())
        .map(|d| d.to_string())
        .collect();
    assert!(
        errors.is_empty(),
        "the opening example has errors: {errors:?}"
    );
}
