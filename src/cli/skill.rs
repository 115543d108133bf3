//! `apo fmt PROGRAM [--check]` and `apo check PROGRAM [--tolerance T]`.

use std::path::Path;

use super::Output;
use crate::check::{check_program, AnalysisGeometry};
use crate::lang::format_source;

fn read(path: &Path) -> Result<String, Output> {
    std::fs::read_to_string(path).map_err(|error| {
        Output::failure(format!(
            "error: cannot read {}: {error}\n  help: check the path; programs are `*.skill` text files\n",
            path.display()
        ))
    })
}

/// Prints the canonical form of a program, or with `check` says whether it is in it.
pub fn fmt(program: &Path, check: bool) -> Output {
    let text = match read(program) {
        Ok(text) => text,
        Err(output) => return output,
    };
    match format_source(&program.display().to_string(), &text) {
        Ok(formatted) if check => {
            if formatted == text {
                Output::success(String::new())
            } else {
                Output::failure(format!(
                    "{} is not in canonical form\n  help: `apo fmt {}` prints it\n",
                    program.display(),
                    program.display()
                ))
            }
        }
        Ok(formatted) => Output::success(formatted),
        Err(report) => Output::failure(report.render()),
    }
}

/// Checks a program (names, types, units, then the DOF replay against its scene's geometry);
/// warnings alone still succeed.
pub fn check(program: &Path, tolerance: Option<f64>) -> Output {
    let mut geometry = AnalysisGeometry { tolerance };
    match check_program(program, &mut geometry) {
        Ok(report) if report.report.is_empty() => {
            Output::success(format!("{}: ok\n", program.display()))
        }
        Ok(report) => Output {
            stdout: String::new(),
            stderr: report.render(),
            status: u8::from(report.has_errors()),
        },
        Err(error) => Output::failure(format!("error: {error}\n")),
    }
}
