//! A program or a demonstration named on the command line, as what a simulated arm needs: the
//! scene's parts and the held part's default start pose (`apo serve-sim`, `apo world`).

use std::path::Path;

use super::Output;
use crate::arm::world::Parts;
use crate::exec::{replay::Replay, ExecError, LoadedProgram, Perturbation};
use crate::geom::Pose;

/// The parts of `source` and its start: a program's task start state (`task`, default the
/// first) or a demonstration's first pose. `Err` is a program that fails `apo check` (its
/// rendered report).
pub(super) fn parts_and_start(
    source: &Path,
    task: Option<&str>,
    tolerance: Option<f64>,
) -> miette::Result<Result<(Parts, Pose), Output>> {
    if source.extension().is_some_and(|e| e == "skill") {
        let loaded = match LoadedProgram::load(source, tolerance) {
            Ok(loaded) => loaded,
            Err(ExecError::Check { report, .. }) => {
                return Ok(Err(Output::failure(report.render())))
            }
            Err(error) => return Err(error.into()),
        };
        let start = loaded.start_pose(loaded.task(task)?)?;
        Ok(Ok((loaded.geometry.parts, start)))
    } else {
        let demonstration = Replay::load(source, tolerance)?;
        let start = demonstration.start(&Perturbation::NONE);
        Ok(Ok((demonstration.geometry.parts, start)))
    }
}
