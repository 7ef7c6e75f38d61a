//! imp-grammar: the pest grammar of imp and the owned AST it is lowered into.
//!
//! `parse` turns source text into an [`ast::File`] with byte spans, or the
//! first syntax error in user terms. No pest type leaves this crate: the pest
//! grammar `imp.pest` is the language's one parser.

pub mod ast;
pub mod comments;
mod error;
pub mod format;
mod parser;

pub use error::SyntaxError;
pub use parser::{MAX_EXPR_DEPTH, MAX_NESTING, parse, parse_expr, parses_on_this_thread};
