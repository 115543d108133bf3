//! The `apo` command: parses the command line, runs the command, renders diagnostics.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = apo::cli::Cli::parse();
    match apo::cli::run(cli) {
        Ok(output) => {
            print!("{output}");
            ExitCode::SUCCESS
        }
        Err(report) => {
            eprintln!("{report:?}");
            ExitCode::FAILURE
        }
    }
}
