//! `imp plot`: the paper's figures for a task (to be written).

use std::path::PathBuf;
use std::process::ExitCode;

/// Flags of `imp plot`.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// A `.imp` task file or a `.ron` program.
    pub file: PathBuf,
}

/// Runs `imp plot`.
pub fn run(_args: PlotArgs) -> ExitCode {
    eprintln!("error: `imp plot` is not implemented yet");
    ExitCode::from(2)
}
