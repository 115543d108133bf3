//! The `apo` command: parses the command line, runs the command, prints its output and renders
//! diagnostics.

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = apo::cli::Cli::parse();
    match apo::cli::execute(cli, &mut std::io::stdout()) {
        Ok(output) => {
            let _ = std::io::stdout().write_all(output.stdout.as_bytes());
            let _ = std::io::stderr().write_all(output.stderr.as_bytes());
            ExitCode::from(output.status)
        }
        Err(report) => {
            eprintln!("{report:?}");
            ExitCode::FAILURE
        }
    }
}
