//! What a recording says about its own tracking noise. Solid parts cannot interpenetrate, so
//! wherever the raw poses push one part into the other, the depth is tracking error: the
//! deepest such penetration over the recording is a lower bound on the noise along the contact
//! normals, measured without knowing the task.

use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};

use super::Demonstration;
use crate::geom::{Pose, TriangleMesh};

/// At most this many frames are measured, evenly spaced.
const SAMPLED_FRAMES: usize = 5_000;
/// Scene units: a vertex this close to the other part's surface lies on it (rounding).
const ON_SURFACE: f64 = 1e-9;

/// How deep the parts penetrate each other over a recording's raw poses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penetration {
    /// Scene units: the deepest frame's depth (a vertex of one part inside the other, at its
    /// distance from that part's surface).
    pub depth: f64,
    /// The deepest frame's number (0 when no frame penetrates).
    pub frame: usize,
    /// How many frames show any penetration.
    pub penetrating: usize,
    /// How many frames were measured (every frame, or an even sample of a long stream).
    pub frames: usize,
}

/// A model that is no closed triangle mesh, so that inside and outside are not defined.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the model {model} is not a closed triangle mesh: {reason}")]
pub struct OpenMesh {
    pub model: String,
    pub reason: String,
}

/// The deepest penetration over all frames: each part's vertices inside the other, at their
/// distance from its surface. (Edges that cross without a vertex inside are not seen, so the
/// figure is a lower bound.)
pub fn penetration(demonstration: &Demonstration) -> Result<Penetration, OpenMesh> {
    let solid = |object: &super::SceneObject| {
        solid(&object.mesh).map_err(|reason| OpenMesh {
            model: object.model.display().to_string(),
            reason,
        })
    };
    let held = solid(&demonstration.held)?;
    let environment = solid(&demonstration.environment)?;
    // A dense stream's deepest frames are as deep in an even sample of it.
    let stride = demonstration.frames.len().div_ceil(SAMPLED_FRAMES).max(1);
    let mut penetration = Penetration {
        depth: 0.0,
        frame: 0,
        penetrating: 0,
        frames: 0,
    };
    for frame in demonstration.frames.iter().step_by(stride) {
        let pose = frame.held_in_environment;
        let depth = depth_inside(&environment, &demonstration.held.mesh, &pose).max(depth_inside(
            &held,
            &demonstration.environment.mesh,
            &pose.inverse(),
        ));
        penetration.frames += 1;
        penetration.penetrating += usize::from(depth > 0.0);
        if depth > penetration.depth {
            (penetration.depth, penetration.frame) = (depth, frame.number);
        }
    }
    Ok(penetration)
}

/// The deepest of `mesh`'s vertices, placed by `pose` in `solid`'s frame, inside `solid`.
fn depth_inside(solid: &TriMesh, mesh: &TriangleMesh, pose: &Pose) -> f64 {
    mesh.vertices
        .iter()
        .map(|v| {
            let p = pose * v;
            let (projection, _) = solid.project_local_point_and_get_location(&p, false);
            let depth = (projection.point - p).norm();
            if projection.is_inside && depth > ON_SURFACE {
                depth
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max)
}

/// The mesh as a solid whose inside parry can tell (outward-oriented, shared vertices merged).
fn solid(mesh: &TriangleMesh) -> Result<TriMesh, String> {
    let indices = mesh.triangles.iter().map(|t| t.map(|i| i as u32)).collect();
    TriMesh::with_flags(
        mesh.vertices.clone(),
        indices,
        TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
    )
    .map_err(|error| error.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::shapes;
    use crate::observe::{Frame, SceneObject, Units};

    fn object(name: &str, mesh: TriangleMesh) -> SceneObject {
        SceneObject {
            name: name.into(),
            model: format!("{name}.obj").into(),
            mesh,
        }
    }

    /// A 20 mm cube over a table whose top is z = 0, its bottom at each of `heights`.
    fn cube_over_table(heights: &[f64]) -> Demonstration {
        let frames = heights
            .iter()
            .enumerate()
            .map(|(i, &z)| Frame {
                number: i + 1,
                time: None,
                held_world: Pose::translation(0.0, 0.0, z),
                environment_world: Pose::identity(),
                held_in_environment: Pose::translation(0.0, 0.0, z),
            })
            .collect();
        Demonstration {
            source: "test.toml".into(),
            units: Units::Millimetres,
            tolerance: None,
            friction: None,
            held: object(
                "cube",
                shapes::cuboid([-10.0, -10.0, 0.0], [10.0, 10.0, 20.0]),
            ),
            environment: object(
                "table",
                shapes::cuboid([-100.0, -100.0, -10.0], [100.0, 100.0, 0.0]),
            ),
            frames,
            compile: Default::default(),
        }
    }

    #[test]
    fn a_cube_pushed_into_a_table_penetrates_as_deep_as_its_deepest_frame() {
        let demonstration = cube_over_table(&[5.0, 0.02, -0.3, -0.75, -0.1, 1.0]);
        let deepest = penetration(&demonstration).expect("closed meshes");
        assert!((deepest.depth - 0.75).abs() < 1e-9, "{deepest:?}");
        assert_eq!(
            (deepest.frame, deepest.penetrating, deepest.frames),
            (4, 3, 6)
        );
    }

    #[test]
    fn a_recording_whose_parts_never_overlap_shows_no_penetration() {
        let penetration = penetration(&cube_over_table(&[3.0, 0.0, 0.5])).expect("closed");
        assert_eq!((penetration.depth, penetration.penetrating), (0.0, 0));
    }
}
