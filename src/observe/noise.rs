//! What a recording says about its own tracking noise. Solid parts cannot interpenetrate, so
//! wherever the raw poses push one part into the other, the depth is tracking error: the
//! deepest such penetration over the recording is a lower bound on the noise along the contact
//! normals, measured without knowing the task.
//!
//! The deepest of a few dozen frames is erratic (the same noise gives one recording twice the
//! depth of another), so it is checked against the noise the frames' jitter shows: where the
//! motion is straight over three frames, their second difference is noise alone, and the deepest
//! penetration such noise would reach over the penetrating frames follows from it.

use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};

use super::Demonstration;
use crate::geom::{Pose, TriangleMesh};

/// At most this many frames are measured, evenly spaced.
const SAMPLED_FRAMES: usize = 5_000;
/// Scene units: a vertex this close to the other part's surface lies on it (rounding).
const ON_SURFACE: f64 = 1e-9;

/// The median length of a 3-D normal vector of unit standard deviation per axis (the square
/// root of the χ² median with 3 degrees of freedom).
const UNIT_NORMAL_MEDIAN_LENGTH: f64 = 1.538;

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

/// Scene units: the standard deviation of the tracking noise at points on the held part, read
/// from the second differences of three points on it over successive frames (white noise of σ
/// per axis gives second differences of √6 σ per axis; their median length is taken, so that
/// the frames where the motion bends do not count). A frame that repeats the one before (a
/// snapshot held) is one pose, not three noiseless ones. `None` for fewer than three poses.
pub fn jitter(demonstration: &Demonstration) -> Option<f64> {
    // The points the averaging follows (its bounding box's centre and two offsets).
    let mut tracks = super::smoothing::tracks(demonstration);
    tracks.dedup();
    let mut lengths: Vec<f64> = tracks
        .windows(3)
        .flat_map(|w| {
            (0..3).map(move |m| (w[0][m].coords - 2.0 * w[1][m].coords + w[2][m].coords).norm())
        })
        .collect();
    if lengths.is_empty() {
        return None;
    }
    let middle = lengths.len() / 2;
    let (_, median, _) = lengths.select_nth_unstable_by(middle, f64::total_cmp);
    Some(*median / (6f64.sqrt() * UNIT_NORMAL_MEDIAN_LENGTH))
}

/// Scene units: the median of the deepest of `frames` penetrations by noise of standard
/// deviation `sigma` (each a half-normal sample: the noise pushes a part in as often as it pulls
/// it out), `x` with `(2 Φ(x / σ) − 1)^frames = ½`.
pub fn expected_deepest(sigma: f64, frames: usize) -> f64 {
    let frames = frames.max(1) as f64;
    sigma * probit((1.0 + 0.5f64.powf(1.0 / frames)) / 2.0)
}

/// The standard normal quantile Φ⁻¹(p) for p in (0, 1), by Acklam's rational approximation
/// (relative error below 1.2e-9).
fn probit(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    }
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
    fn the_normal_quantile_matches_its_tables() {
        for (p, x) in [
            (0.5, 0.0),
            (0.975, 1.959_963_985),
            (0.999, 3.090_232_306),
            (0.01, -2.326_347_874),
            (0.999_999, 4.753_424_309),
        ] {
            assert!((probit(p) - x).abs() < 1e-8, "Φ⁻¹({p}) = {}", probit(p));
        }
    }

    #[test]
    fn the_deepest_of_one_half_normal_sample_is_its_median_and_grows_with_the_frames() {
        // One sample: the half-normal's median, Φ⁻¹(¾) σ.
        assert!((expected_deepest(2.0, 1) - 2.0 * 0.674_489_750).abs() < 1e-8);
        let depths: Vec<f64> = [10, 100, 1_000, 10_000]
            .map(|n| expected_deepest(1.0, n))
            .to_vec();
        assert!(depths.windows(2).all(|w| w[1] > w[0]), "{depths:?}");
        // Of 26 frames (a sparse recording's penetrating frames): Φ⁻¹((1 + 2^(−1/26)) / 2) σ,
        // 2.221 645 σ by Python's `statistics.NormalDist().inv_cdf`.
        assert!((expected_deepest(1.0, 26) - 2.221_645_398).abs() < 1e-8);
    }

    #[test]
    fn a_still_part_jitters_by_its_tracking_noise() {
        let mut random = crate::synth::Gaussian::new(7);
        let mut demonstration = cube_over_table(&[5.0; 400]);
        for frame in &mut demonstration.frames {
            let shift = random.vector(0.2);
            frame.held_in_environment = Pose::translation(shift.x, shift.y, 5.0 + shift.z);
        }
        let sigma = jitter(&demonstration).expect("frames");
        assert!((sigma - 0.2).abs() < 0.02, "σ {sigma}");
        assert_eq!(jitter(&cube_over_table(&[1.0, 2.0])), None);
        // Each pose held for three frames: the same noise, not a third of it.
        let mut held = demonstration.clone();
        held.frames = demonstration
            .frames
            .iter()
            .flat_map(|f| [f.clone(), f.clone(), f.clone()])
            .collect();
        assert_eq!(jitter(&held), Some(sigma));
        // A steady motion shows no jitter at all.
        let steady = cube_over_table(&[1.0, 2.0, 3.0, 4.0]);
        assert!(jitter(&steady).expect("frames") < 1e-12);
    }

    #[test]
    fn a_recording_whose_parts_never_overlap_shows_no_penetration() {
        let penetration = penetration(&cube_over_table(&[3.0, 0.0, 0.5])).expect("closed");
        assert_eq!((penetration.depth, penetration.penetrating), (0.0, 0));
    }
}
