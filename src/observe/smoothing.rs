//! Dense streams averaged over the span within which they show tracking noise rather than
//! motion. A 360 Hz tracker repeats each pose hundreds of times with fresh noise; sparse
//! snapshots of the same motion show each pose once. Averaging the dense stream over the frames
//! in which the part has not yet moved farther than the noise gives both the same evidence per
//! pose, so that neither the tolerance estimated from the penetrations nor the segmentation
//! depends on how many frames a recording happens to have.
//!
//! The span is measured, not assumed: over `k` frames a noise-dominated stream moves back and
//! forth (two successive `k`-frame displacements point against each other: their cosine is
//! about −½ for white noise), a motion-dominated one moves on (cosine near 1). The window is the
//! longest power-of-two lag up to [`LONGEST_WINDOW`] at which the median cosine is still below
//! [`NOISE_COSINE`], from the shortest lag up; a stream whose noise does not dominate over
//! [`SHORTEST_WINDOW`] frames (every sparse recording we have seen) is left as it is.

use super::Demonstration;
use crate::geom::{na, Point, Pose};

/// Frames: a stream is averaged only when noise dominates over at least this many (fewer would
/// smear the short states of a sparse recording).
pub const SHORTEST_WINDOW: usize = 8;
/// Frames: the longest window (a fifth of a second at 360 Hz; a state lasts longer).
pub const LONGEST_WINDOW: usize = 64;
/// The median cosine of successive displacements below which they are noise: halfway between
/// white noise's −½ and a standing stream's 0.
pub const NOISE_COSINE: f64 = -0.25;
/// A frame farther from the one averaged than this many median steps between neighbouring
/// frames is across a jump, not within the noise.
pub const JUMP: f64 = 3.0;
/// At most this many displacement pairs are measured per lag, evenly spaced.
const SAMPLED_PAIRS: usize = 4_000;

/// How a demonstration's poses were averaged before analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Smoothing {
    /// Frames: the lag over which the stream is noise; each pose is averaged over the frames
    /// up to half of it before and after (1: the poses as recorded).
    pub window: usize,
}

impl Smoothing {
    /// The poses as recorded.
    pub const NONE: Smoothing = Smoothing { window: 1 };

    /// What the penetration was measured on: "raw poses", or "poses averaged over N frames".
    pub fn poses(&self) -> String {
        match self.window {
            1 => "raw poses".to_string(),
            window => format!("poses averaged over {window} frames"),
        }
    }

    /// One clause for the tolerance line, or `None` when nothing was averaged.
    pub fn describe(&self) -> Option<String> {
        (self.window > 1).then(|| {
            format!(
                "averaged because over {} frames the stream shows tracking noise rather than motion",
                self.window
            )
        })
    }
}

/// Averages a dense stream's relative poses over its noise window (nothing for a sparse one).
pub fn smooth(demonstration: &mut Demonstration) -> Smoothing {
    let tracks = tracks(demonstration);
    let window = noise_window(&tracks);
    if window > 1 {
        let averaged = averaged(&demonstration.frames, &tracks, window);
        for (frame, pose) in demonstration.frames.iter_mut().zip(averaged) {
            frame.held_in_environment = pose;
            frame.held_world = frame.environment_world * pose;
        }
    }
    Smoothing { window }
}

/// Each frame's markers placed by its relative pose.
pub(crate) fn tracks(demonstration: &Demonstration) -> Vec<[Point; 3]> {
    let markers = markers(demonstration);
    demonstration
        .frames
        .iter()
        .map(|f| markers.map(|m| f.held_in_environment * m))
        .collect()
}

/// The longest lag over which the stream is noise (1 when it is not, even at
/// [`SHORTEST_WINDOW`]).
fn noise_window(tracks: &[[Point; 3]]) -> usize {
    let mut window = 1;
    let mut lag = 1;
    while lag <= LONGEST_WINDOW {
        match median_cosine(tracks, lag) {
            Some(cosine) if cosine < NOISE_COSINE => window = lag,
            _ => break,
        }
        lag *= 2;
    }
    if window >= SHORTEST_WINDOW {
        window
    } else {
        1
    }
}

/// Three points on the held part, so that turns show as well as shifts: its bounding box's
/// centre and that centre moved by the box's size along two axes.
fn markers(demonstration: &Demonstration) -> [Point; 3] {
    let vertices = &demonstration.held.mesh.vertices;
    let (low, high) = vertices.iter().fold(
        (
            na::Vector3::repeat(f64::INFINITY),
            na::Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(low, high), v| (low.inf(&v.coords), high.sup(&v.coords)),
    );
    if vertices.is_empty() {
        return [
            Point::origin(),
            Point::new(1.0, 0.0, 0.0),
            Point::new(0.0, 1.0, 0.0),
        ];
    }
    let centre = Point::from((low + high) / 2.0);
    let size = (high - low).norm().max(f64::MIN_POSITIVE);
    [
        centre,
        centre + na::Vector3::x() * size,
        centre + na::Vector3::y() * size,
    ]
}

/// The median cosine between successive `lag`-frame displacements of the markers (as one
/// nine-component vector), or `None` when the stream is too short or stands still.
fn median_cosine(tracks: &[[Point; 3]], lag: usize) -> Option<f64> {
    let displacement = |i: usize| -> na::SVector<f64, 9> {
        let (a, b) = (&tracks[i], &tracks[i + lag]);
        let mut joined = na::SVector::<f64, 9>::zeros();
        for m in 0..3 {
            joined.fixed_rows_mut::<3>(3 * m).copy_from(&(b[m] - a[m]));
        }
        joined
    };
    let pairs = tracks.len().checked_sub(2 * lag)?;
    if pairs == 0 {
        return None;
    }
    let stride = pairs.div_ceil(SAMPLED_PAIRS).max(1);
    let mut cosines: Vec<f64> = (0..pairs)
        .step_by(stride)
        .filter_map(|i| {
            let (first, second) = (displacement(i), displacement(i + lag));
            let norms = first.norm() * second.norm();
            (norms > 1e-12 * (1.0 + first.norm() + second.norm()))
                .then(|| first.dot(&second) / norms)
        })
        .collect();
    if cosines.len() < 8 {
        return None;
    }
    let middle = cosines.len() / 2;
    let (_, median, _) = cosines.select_nth_unstable_by(middle, f64::total_cmp);
    Some(*median)
}

/// Each pose the mean of the frames in the centred window around it (shortened at the ends)
/// whose markers lie within [`JUMP`] times the median step of its own: translations averaged,
/// rotations as the normalised sum of quaternions on the centre's hemisphere. Frames beyond a
/// jump (a pause's end, an occlusion's gap) are left out, so that no pose between is invented.
fn averaged(frames: &[super::Frame], tracks: &[[Point; 3]], window: usize) -> Vec<Pose> {
    let distance = |i: usize, j: usize| -> f64 {
        (0..3)
            .map(|m| (tracks[i][m] - tracks[j][m]).norm_squared())
            .sum::<f64>()
            .sqrt()
    };
    let mut steps: Vec<f64> = (1..tracks.len()).map(|i| distance(i - 1, i)).collect();
    let reach = match steps.len() {
        0 => 0.0,
        n => JUMP * *steps.select_nth_unstable_by(n / 2, f64::total_cmp).1,
    };
    let half = window / 2;
    (0..frames.len())
        .map(|i| {
            let centre = frames[i].held_in_environment.rotation.into_inner();
            let (mut shift, mut turn, mut count) = (
                na::Vector3::zeros(),
                na::Quaternion::new(0.0, 0.0, 0.0, 0.0),
                0.0,
            );
            let span = i.saturating_sub(half)..(i + half + 1).min(frames.len());
            for j in span.filter(|&j| distance(i, j) <= reach) {
                let pose = &frames[j].held_in_environment;
                shift += pose.translation.vector;
                let q = pose.rotation.into_inner();
                turn += if q.dot(&centre) < 0.0 { -q } else { q };
                count += 1.0;
            }
            if count == 0.0 {
                return frames[i].held_in_environment;
            }
            let rotation = na::UnitQuaternion::try_new(turn, 1e-12)
                .unwrap_or(frames[i].held_in_environment.rotation);
            Pose::from_parts(na::Translation3::from(shift / count), rotation)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::shapes::cuboid;
    use crate::observe::{Frame, SceneObject, Units};
    use crate::synth::Gaussian;

    fn demonstration(poses: Vec<Pose>) -> Demonstration {
        let object = |name: &str| SceneObject {
            name: name.to_string(),
            model: format!("{name}.obj").into(),
            mesh: cuboid([-10.0, -10.0, 0.0], [10.0, 10.0, 20.0]),
        };
        Demonstration {
            source: "test.list".into(),
            units: Units::Millimetres,
            tolerance: None,
            friction: None,
            held: object("held"),
            environment: object("environment"),
            frames: poses
                .into_iter()
                .enumerate()
                .map(|(i, pose)| Frame {
                    number: i + 1,
                    time: None,
                    held_world: pose,
                    environment_world: Pose::identity(),
                    held_in_environment: pose,
                })
                .collect(),
            compile: toml::Table::new(),
        }
    }

    fn noisy(at: na::Vector3<f64>, sigma: f64, random: &mut Gaussian) -> Pose {
        let shift = na::Vector3::new(random.next(), random.next(), random.next()) * sigma;
        Pose::translation(at.x + shift.x, at.y + shift.y, at.z + shift.z)
    }

    #[test]
    fn two_noisy_pauses_are_averaged_within_each_and_not_across_the_jump() {
        let mut random = Gaussian::new(3);
        let (first, second) = (na::Vector3::zeros(), na::Vector3::new(5.0, 0.0, 0.0));
        let poses = (0..2_000)
            .map(|i| noisy(if i < 1_000 { first } else { second }, 0.1, &mut random))
            .collect();
        let mut demonstration = demonstration(poses);
        assert_eq!(smooth(&mut demonstration), Smoothing { window: 64 });
        let x: Vec<f64> = demonstration
            .frames
            .iter()
            .map(|f| f.held_in_environment.translation.vector.x)
            .collect();
        // No pose between the pauses is invented, and the noise is some √64 times smaller.
        assert!(
            x.iter().all(|x| x.abs() < 0.1 || (x - 5.0).abs() < 0.1),
            "{x:?}"
        );
        let spread = (x[100..900].iter().map(|x| x * x).sum::<f64>() / 800.0).sqrt();
        assert!(spread < 0.03, "{spread}");
    }

    #[test]
    fn a_motion_that_outruns_its_noise_is_left_as_recorded() {
        let mut random = Gaussian::new(5);
        let poses: Vec<Pose> = (0..2_000)
            .map(|i| {
                noisy(
                    na::Vector3::new(0.5 * i as f64, 0.0, 0.0),
                    0.01,
                    &mut random,
                )
            })
            .collect();
        let mut demonstration = demonstration(poses.clone());
        assert_eq!(smooth(&mut demonstration), Smoothing::NONE);
        let kept: Vec<Pose> = demonstration
            .frames
            .iter()
            .map(|f| f.held_in_environment)
            .collect();
        assert_eq!(kept, poses);
    }

    #[test]
    fn the_shipped_sparse_recordings_are_left_as_recorded_and_their_dense_streams_averaged() {
        use crate::synth::{synthetic, Noise, EXAMPLES};
        for name in EXAMPLES {
            let sparse = synthetic(name).expect("a shipped example");
            let (_, choice) = sparse
                .scene_estimating(Noise::new(1.0, 0.5), 1)
                .expect("it loads");
            assert_eq!(choice.smoothing, Smoothing::NONE, "{name}");
            let duration = (sparse.truth.len() - 1) as f64 * sparse.period;
            let dense = sparse.resampled((duration * 360.0).round() as usize + 1);
            let (_, choice) = dense
                .scene_estimating(Noise::new(1.0, 0.5), 1)
                .expect("it loads");
            assert!(choice.smoothing.window >= SHORTEST_WINDOW, "{name}");
        }
    }
}
