//! `imp serve`: the controller as a process (to be written).

use std::path::PathBuf;
use std::process::ExitCode;

/// Flags of `imp serve`.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// A `.imp` task file or a `.ron` program.
    pub file: PathBuf,
}

/// Runs `imp serve`.
pub fn run(_args: ServeArgs) -> ExitCode {
    eprintln!("error: `imp serve` is not implemented yet");
    ExitCode::from(2)
}
