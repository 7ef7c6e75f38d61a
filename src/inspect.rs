//! `imp inspect`: kinematics and dynamics of a robot at a joint state.

use std::process::ExitCode;

/// Flags of `imp inspect`.
#[derive(clap::Args)]
pub struct InspectArgs {}

/// Runs `imp inspect`.
pub fn run(_args: InspectArgs) -> ExitCode {
    eprintln!("error: `imp inspect` is not implemented yet");
    ExitCode::from(2)
}
