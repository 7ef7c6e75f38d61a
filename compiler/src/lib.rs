//! imp-compiler: resolves names, checks units and task structure, lowers a
//! checked task to the runtime's program and proves what can be proved about
//! it (`pipeline::compile`: parse, check, lower, analyse).
//!
//! Pure: takes source text, returns data. No IO.

mod analysis;
mod check;
pub mod diag;
pub mod equilibrium;
pub mod eval;
pub mod explain;
mod lines;
mod lower;
/// The one number style, shared with the runtime's messages (it lives there, the
/// lowest crate that writes numbers).
pub use imp_runtime::number;
mod pipeline;
pub mod prove;
pub mod report;
pub mod schema;
pub mod symbolic;
mod task;
mod tree;
pub mod units;
mod validate;

/// The arm and end-point the tests share with the integration tests.
#[cfg(test)]
#[path = "../tests/common/preamble.rs"]
mod preamble;

pub use check::{check, check_file};
pub use diag::Diag;
pub use lines::{LineIndex, line_column, line_of};
pub use lower::{Files, NoFiles};
pub use pipeline::{Compiled, compile};
