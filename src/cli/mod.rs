//! The command line: one subcommand per pipeline entry point. Commands return their output as
//! text so that tests can read it; only `main` prints.

mod analyze;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "apo",
    version,
    about = "Robot assembly programming by demonstration"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Contacts, corrected pose and DOF indices of one frame of a demonstration.
    Analyze {
        /// A scene file (.toml) or an APO pose list (.list).
        demo: PathBuf,
        /// The frame to analyse, numbered from 1.
        #[arg(long)]
        frame: usize,
        /// Print one JSON object instead of the readable report.
        #[arg(long)]
        json: bool,
        /// Contact distance tolerance in scene units (default: the scene's, else 1 mm).
        #[arg(long, allow_hyphen_values = true)]
        tolerance: Option<f64>,
    },
}

pub fn run(cli: Cli) -> miette::Result<String> {
    match cli.command {
        Command::Analyze {
            demo,
            frame,
            json,
            tolerance,
        } => analyze::run(&demo, frame, json, tolerance),
    }
}
