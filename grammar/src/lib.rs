//! imp-grammar: the pest grammar of imp and the owned AST it is lowered into.
//!
//! `parse` turns source text into an [`ast::File`] with byte spans, or the
//! first syntax error in user terms. No pest type leaves this crate.
//! A hand-written parser (`fast`) is tried first; the pest grammar is the
//! reference it must agree with and the only source of syntax errors.

pub mod ast;
pub mod comments;
mod error;
pub mod fast;
pub mod format;
mod parser;

pub use error::SyntaxError;
pub use parser::{parse, parse_expr, parse_reference};
