//! The `apo` command line (minimal: the language commands; the lead merges the rest).

use clap::{Parser, Subcommand};

#[path = "cli/lang_commands.rs"]
mod lang_commands;

#[derive(Parser)]
#[command(name = "apo", about = "Robot assembly programming by demonstration")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a program in canonical form (`--check` only verifies).
    Fmt(lang_commands::FmtArgs),
    /// Check a program: names, types, units, and the DOF replay against the scene.
    Check(lang_commands::CheckArgs),
}

fn main() {
    let cli = Cli::parse();
    let mut out = std::io::stdout();
    let mut err = std::io::stderr();
    let status = match &cli.command {
        Command::Fmt(args) => lang_commands::run_fmt(args, &mut out, &mut err),
        Command::Check(args) => {
            lang_commands::run_check(args, &mut apo::check::NoGeometry, &mut out, &mut err)
        }
    };
    std::process::exit(status);
}
