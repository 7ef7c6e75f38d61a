//! imp-compiler: resolves names, checks units and task structure, and (in
//! later phases) lowers a checked task to the runtime's program.
//!
//! Pure: takes source text, returns data. No IO.

mod analysis;
mod check;
pub mod diag;
pub mod equilibrium;
pub mod eval;
pub mod explain;
mod lower;
pub mod prove;
pub mod schema;
pub mod symbolic;
pub mod units;

pub use check::{check, check_file, line_column, line_of};
pub use diag::Diag;
pub use lower::{Compiled, Files, NoFiles, compile};
