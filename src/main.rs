//! The `imp` command line: parses flags, calls the libraries, prints.
//!
//! This is the only code in the workspace that reads files, writes files or prints.

mod inspect;

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

/// imp: robot tasks as sums of impedances (Hogan, 1985).
#[derive(Parser)]
#[command(name = "imp", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print kinematics and dynamics of a robot at a joint state.
    Inspect(inspect::InspectArgs),
    /// Print a shell completion script.
    Completions {
        /// The shell to generate completions for.
        shell: clap_complete::Shell,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Inspect(args) => inspect::run(args),
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), "imp", &mut std::io::stdout());
            ExitCode::SUCCESS
        }
    }
}
