//! `apo world SOURCE -o WORLD.json`: the parts a program runs on, as convex pieces with their
//! friction and start pose, for an external physics engine's arm driver (docs/world.md).

use std::path::Path;

use miette::{IntoDiagnostic, WrapErr};

use super::compile::staging_path;
use super::Output;
use crate::arm::world::{World, WorldOptions};

pub fn run(
    source: &Path,
    output: &Path,
    task: Option<&str>,
    tolerance: Option<f64>,
    options: &WorldOptions,
) -> miette::Result<Output> {
    let (parts, start) = match super::source::parts_and_start(source, task, tolerance)? {
        Ok(found) => found,
        Err(failed_check) => return Ok(failed_check),
    };
    let world = World::new(&parts, options)?;
    let json = world.to_json(Some(&start))?;
    let pieces = |key: &str| json[key]["pieces"].as_array().map_or(0, Vec::len);
    let text = format!("{json:#}\n");
    // Staged beside the target so that a failed write leaves nothing half-written.
    let staged = staging_path(output);
    let written = std::fs::write(&staged, text).and_then(|()| std::fs::rename(&staged, output));
    if written.is_err() {
        let _ = std::fs::remove_file(&staged);
    }
    written
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot write {}", output.display()))?;
    Ok(Output::success(format!(
        "{}: `{}` in {} convex piece{}, `{}` in {}, friction {}, clearance {} mm -> {}\n",
        source.display(),
        parts.held.name,
        pieces("held"),
        if pieces("held") == 1 { "" } else { "s" },
        parts.environment.name,
        pieces("environment"),
        world.friction,
        world.clearance,
        output.display()
    )))
}
