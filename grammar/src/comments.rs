//! Comments: found by a scan of the source beside the grammar, so that the
//! AST stays free of them and `imp fmt` can still put each one back.

use crate::ast::Span;

/// A `// …` comment; `text` includes the slashes, not the line break.
#[derive(Clone, Debug, PartialEq)]
pub struct Comment {
    pub text: String,
    pub span: Span,
}

/// Every comment in `source`, in order. Slashes inside strings are not comments.
pub fn comments(source: &str) -> Vec<Comment> {
    let bytes = source.as_bytes();
    let mut found = Vec::new();
    let mut i = 0;
    let mut in_string = false;
    while i < bytes.len() {
        let b = bytes[i];
        if in_string {
            match b {
                b'\\' => i += 1,
                // A string cannot span lines; `\r` alone is a line break too.
                b'"' | b'\n' | b'\r' => in_string = false,
                _ => {}
            }
        } else if b == b'"' {
            in_string = true;
        } else if b == b'/' && bytes.get(i + 1) == Some(&b'/') {
            // A comment ends where the grammar's NEWLINE starts: at `\n` or `\r`.
            let end = source[i..]
                .find(['\n', '\r'])
                .map_or(source.len(), |n| i + n);
            let text = source[i..end].trim_end();
            found.push(Comment {
                text: text.to_string(),
                span: Span::new(i, i + text.len()),
            });
            i = end;
            continue;
        }
        i += 1;
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_comments_outside_strings() {
        let src = "let a = 1 // one\nrobot r = urdf \"a//b.urdf\" // two\n";
        let texts: Vec<_> = comments(src).into_iter().map(|c| c.text).collect();
        assert_eq!(texts, ["// one", "// two"]);
    }

    #[test]
    fn a_lone_carriage_return_ends_a_comment() {
        // Found by fuzzing: the grammar ends a comment at `\r`, so the scan must
        // too, or `imp fmt` writes the code after it into the comment.
        let src = "let a = 1 // one\rlet b = 2 // two\r\n";
        let texts: Vec<_> = comments(src).into_iter().map(|c| c.text).collect();
        assert_eq!(texts, ["// one", "// two"]);
        let formatted = crate::format::format_source(src).unwrap();
        assert_eq!(crate::format::format_source(&formatted).unwrap(), formatted);
        assert!(formatted.contains("let b = 2"), "{formatted:?}");
    }
}
