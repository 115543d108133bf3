//! The `apo fmt` and `apo check` subcommands: argument structs and one function each, returning
//! the process exit status (0 success, 1 diagnosed error). Output goes to the given writers.

use std::io::Write;
use std::path::{Path, PathBuf};

use apo::check::{check_program, GeometrySource};
use apo::lang::format_source;

/// `apo fmt PROGRAM [--check]`
#[derive(Debug, clap::Args)]
pub struct FmtArgs {
    /// The program file (`*.skill`).
    pub program: PathBuf,
    /// Only verify that the file is in canonical form; exit 1 if it is not.
    #[arg(long)]
    pub check: bool,
}

/// `apo check PROGRAM`
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The program file (`*.skill`).
    pub program: PathBuf,
}

fn read(path: &Path, err: &mut dyn Write) -> Option<String> {
    match std::fs::read_to_string(path) {
        Ok(text) => Some(text),
        Err(error) => {
            let _ = writeln!(err, "error: cannot read {}: {error}", path.display());
            None
        }
    }
}

/// Prints the canonical form of the program (or, with `--check`, says whether it is).
pub fn run_fmt(args: &FmtArgs, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let Some(text) = read(&args.program, err) else {
        return 1;
    };
    match format_source(&args.program.display().to_string(), &text) {
        Ok(formatted) if args.check => {
            if formatted == text {
                0
            } else {
                let _ = writeln!(
                    err,
                    "{} is not in canonical form; run `apo fmt {}` to see it",
                    args.program.display(),
                    args.program.display()
                );
                1
            }
        }
        Ok(formatted) => {
            let _ = out.write_all(formatted.as_bytes());
            0
        }
        Err(report) => {
            let _ = err.write_all(report.render().as_bytes());
            1
        }
    }
}

/// Checks the program; prints every diagnostic. Exit 1 when there is an error.
pub fn run_check(
    args: &CheckArgs,
    geometry: &mut dyn GeometrySource,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> i32 {
    match check_program(&args.program, geometry) {
        Ok(report) => {
            if report.report.is_empty() {
                let _ = writeln!(out, "{}: ok", args.program.display());
                return 0;
            }
            let _ = err.write_all(report.render().as_bytes());
            i32::from(report.has_errors())
        }
        Err(error) => {
            let _ = writeln!(err, "error: {error}");
            1
        }
    }
}
