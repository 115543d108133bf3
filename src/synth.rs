//! Synthetic demonstrations: the shipped example tasks, built in code (models from
//! `geom::shapes`, motions from keyframes that make their contacts exactly), observed through
//! seeded Gaussian tracking noise, and written out as scene files.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use crate::geom::{na, shapes, Pose, TriangleMesh};

/// A demonstration whose true motion is known.
#[derive(Debug, Clone)]
pub struct Synthetic {
    pub name: &'static str,
    pub description: &'static str,
    pub held_name: &'static str,
    pub environment_name: &'static str,
    pub held: TriangleMesh,
    pub environment: TriangleMesh,
    /// The held object's true pose in the environment frame, per frame (millimetres).
    pub truth: Vec<Pose>,
    /// Seconds between frames.
    pub period: f64,
    /// The contact tolerance the scene file declares (millimetres).
    pub tolerance: f64,
    /// The tracking noise of its shipped recording (`apo example`'s default).
    pub noise: Noise,
}

/// Standard deviations of tracking noise: position (mm) and angle (rad, about a random axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    pub position: f64,
    pub angle: f64,
}

impl Noise {
    pub const NONE: Noise = Noise {
        position: 0.0,
        angle: 0.0,
    };
    /// 0.15 mm / 0.15°: the shipped recordings' noise, where the fit allows it.
    pub const SHIPPED: Noise = Noise {
        position: 0.15,
        angle: 0.15 * PI / 180.0,
    };

    /// Noise of `millimetres` in position and `degrees` in orientation.
    pub fn new(millimetres: f64, degrees: f64) -> Noise {
        Noise {
            position: millimetres,
            angle: degrees.to_radians(),
        }
    }
}

/// The names of the shipped examples, for `synthetic`.
pub const EXAMPLES: [&str; 4] = ["t-slot", "box-corner", "square-peg", "tight-square-peg"];

/// The shipped example called `name`.
pub fn synthetic(name: &str) -> Option<Synthetic> {
    match name {
        "t-slot" => Some(t_slot()),
        "box-corner" => Some(box_corner()),
        "square-peg" => Some(square_peg()),
        "tight-square-peg" => Some(tight_square_peg()),
        _ => None,
    }
}

/// The real recording's T-peg set down on the U-block's right tower, slid left along the
/// tower's top until it is over the slot, dropped in and seated.
pub fn t_slot() -> Synthetic {
    let upright = |x: f64, y: f64| Pose::translation(x, y, 0.0);
    Synthetic {
        name: "t-slot",
        description: "A T-peg (the real recording's dimensions) set down on the right tower of a \
                      U-block, slid left along the tower's top until it is over the slot, dropped \
                      in and seated.",
        held_name: "peg",
        environment_name: "block",
        held: shapes::t_peg(),
        environment: shapes::u_block(),
        truth: keyframes(&[
            (upright(100.0, 150.0), 0),
            // The stem's bottom lands flat on the tower's top (y = 35).
            (upright(35.0, 70.0), 10),
            // Slid left until the stem is over the slot.
            (upright(0.0, 70.0), 19),
            // Dropped into the zero-clearance slot and seated at its floor.
            (upright(0.0, 0.0), 20),
            (upright(0.0, 0.0), 5),
        ]),
        period: 0.1,
        tolerance: 3.0,
        noise: Noise::SHIPPED,
    }
}

/// A box set down on a floor, pushed along it into a wall, then along the wall into the corner.
pub fn box_corner() -> Synthetic {
    // Floor z in [-10, 0]; walls x in [60, 80] and y in [60, 80], up to z = 40.
    let environment = shapes::rectilinear(
        &[-100.0, 60.0, 80.0],
        &[-100.0, 60.0, 80.0],
        &[-10.0, 0.0, 40.0],
        |i, j, k| k == 0 || i == 1 || j == 1,
    );
    Synthetic {
        name: "box-corner",
        description:
            "A 40 x 30 x 20 mm box set down on a floor, pushed along it into a wall, then \
                      along the wall into the corner.",
        held_name: "box",
        environment_name: "corner",
        held: shapes::cuboid([-20.0, -15.0, 0.0], [20.0, 15.0, 20.0]),
        environment,
        truth: keyframes(&[
            (Pose::translation(-30.0, -40.0, 60.0), 0),
            (Pose::translation(0.0, 0.0, 0.0), 12),
            (Pose::translation(40.0, 0.0, 0.0), 15),
            (Pose::translation(40.0, 45.0, 0.0), 15),
            (Pose::translation(40.0, 45.0, 0.0), 5),
        ]),
        period: 0.1,
        tolerance: 3.0,
        noise: Noise::SHIPPED,
    }
}

/// A 20 mm square peg into a blind square hole 30 mm wide and 30 mm deep by tilt-and-slide.
/// Leaning back 30° (its top towards +x, where it comes from), its lowest edge is set down on
/// the block beside the hole and slid to the hole's near rim; there it drops in, its trailing
/// face sliding down the near rim, until its far bottom edge meets the far wall (the classic
/// two-point contact). It is lifted 3 mm, that edge sliding up the far wall, and turned upright
/// about it, which leaves the rim and lays its leading face flat on the far wall; then it is
/// pushed down that wall to the floor.
///
/// The clearance (5 mm per side) keeps the peg's corners (y = ±10) off the rim's saddle
/// corners (y = ±15), so the edge landing on the rim puts them on a convex rim edge's interior,
/// where contact detection forms singular groups; and it is twice the scene's 2.5 mm contact
/// tolerance, so that 1 mm of tracking noise does not bring the opposite wall within it. The
/// turn takes a second and the states a second or so each, so that noise does not merge or
/// split them. The lift makes the `depart` from the rim a translation (`depart` does not turn):
/// the rim lets go in the turn's first frames, and the demonstrated motion there is the lift.
pub fn square_peg() -> Synthetic {
    let task = TiltAndSlide {
        half: 15.0,
        tilt: 30f64.to_radians(),
        // The rim 1.5 mm off, still within the contact tolerance: it lets go in the turn.
        lift: 3.0,
        drop: (12, 0),
        lifting: (5, 0),
    };
    task.synthetic(
        "square-peg",
        "A 20 mm square peg into a 30 mm wide, 30 mm deep blind square hole by \
         tilt-and-slide: leaning back 30 degrees, its lowest edge set down beside \
         the hole and slid to the near rim, dropped in along that rim until its far \
         bottom edge meets the far wall, turned upright about that edge (leaving \
         the rim) until its face lies on the far wall, and pushed down the far \
         wall to the bottom.",
        2.5,
        Noise::SHIPPED,
    )
}

/// A 20 mm square peg into a blind square hole 20.5 mm wide (0.25 mm clearance per side) and
/// 30 mm deep by tilt-and-slide. Leaning back 5° (its top towards +x; a 20 mm peg in a 20.5 mm
/// hole meets the far wall inside the hole only below 12.7°), its lowest edge is set down beside
/// the hole and slid to the near rim, where its corners (y = ±10) come within 0.25 mm of the
/// rim's saddle corners (y = ±10.25); it drops in along the near rim until its far bottom edge
/// meets the far wall (the two-point contact); it is lifted 2.5 mm, that edge sliding up the
/// far wall, until the rim is 0.2 mm off (twice the tolerance: at 5° the trailing face leaves
/// the rim at only 0.087 mm per mm of lift); it is turned upright about that edge (the near
/// bottom edge swings through 20 mm, inside the hole), which lays its leading face flat on the
/// far wall; and it is pushed down that wall to the floor. The small tilt keeps the turning edge
/// deep enough below the far rim that the leading face comes within the tolerance of the rim
/// only at the end of the turn.
pub fn tight_square_peg() -> Synthetic {
    let task = TiltAndSlide {
        half: 10.25,
        tilt: 5f64.to_radians(),
        // The far bottom edge 2.3 mm below the rim then, the near rim 0.2 mm open.
        lift: 2.5,
        drop: (10, 4),
        lifting: (5, 3),
    };
    task.synthetic(
        "tight-square-peg",
        "A 20 mm square peg into a 20.5 mm wide (0.25 mm clearance per side), 30 mm \
         deep blind square hole by tilt-and-slide: leaning back 5 degrees, its \
         lowest edge set down beside the hole and slid to the near rim, dropped in \
         along that rim until its far bottom edge meets the far wall, turned \
         upright about that edge (leaving the rim) until its face lies on the far \
         wall, and pushed down the far wall to the bottom.",
        0.1,
        // A tracker good enough for a 0.25 mm clearance: well below it, and below the tolerance.
        Noise::new(0.03, 0.03),
    )
}

/// The square pegs' demonstration: a 20 mm square peg, leaning back by `tilt` (its top towards
/// +x), into a blind square hole `2 × half` wide and 30 mm deep. Its lowest edge is set down
/// beside the hole and slid to the near rim; it drops in, its trailing face sliding down the
/// near rim, until its far bottom edge meets the far wall (the two-point contact); it is lifted
/// by `lift`, that edge sliding up the far wall; it is turned upright about that edge in a
/// second, which lays its leading face flat on the far wall; and it is pushed down that wall to
/// the floor. `drop` and `lifting` are the frames of the drop and the lift and of a hold after
/// each.
struct TiltAndSlide {
    half: f64,
    tilt: f64,
    lift: f64,
    drop: (usize, usize),
    lifting: (usize, usize),
}

impl TiltAndSlide {
    const DEPTH: f64 = 30.0;

    fn peg() -> TriangleMesh {
        shapes::cuboid([-10.0, -10.0, 0.0], [10.0, 10.0, 40.0])
    }

    /// The task named `name` at contact tolerance `tolerance`, recorded with `noise`.
    fn synthetic(
        &self,
        name: &'static str,
        description: &'static str,
        tolerance: f64,
        noise: Noise,
    ) -> Synthetic {
        Synthetic {
            name,
            description,
            held_name: "peg",
            environment_name: "block",
            held: Self::peg(),
            environment: self.block(),
            truth: self.frames(),
            period: 0.1,
            tolerance,
            noise,
        }
    }

    fn block(&self) -> TriangleMesh {
        let w = [-40.0, -self.half, self.half, 40.0];
        let depth = Self::DEPTH;
        shapes::rectilinear(&w, &w, &[-depth - 10.0, -depth, 0.0], |i, j, k| {
            k == 0 || !(i == 1 && j == 1)
        })
    }

    fn frames(&self) -> Vec<Pose> {
        let (half, tilt) = (self.half, self.tilt);
        // The peg leaning back by `angle` with its lowest edge (peg frame x = 10, z = 0) at (x, z).
        let leaning = |angle: f64, x: f64, z: f64| {
            let (c, s) = (angle.cos(), angle.sin());
            Pose::from_parts(
                na::Translation3::new(x - 10.0 * c, 0.0, z + 10.0 * s),
                na::UnitQuaternion::from_axis_angle(&na::Vector3::y_axis(), angle),
            )
        };
        // Leaning by `angle` with its far bottom edge (peg frame x = −10, z = 0) at (x, z).
        let far_edge_at = |angle: f64, x: f64, z: f64| {
            leaning(angle, x + 20.0 * angle.cos(), z - 20.0 * angle.sin())
        };
        // Dropped along the near rim until the far bottom edge is on the far wall: the lowest
        // edge has moved `drop` along the trailing face.
        let drop = (2.0 * half - 20.0 * tilt.cos()) / tilt.sin();
        let (lowest_x, lowest_z) = (half - drop * tilt.sin(), -drop * tilt.cos());
        let lifted_z = lowest_z + 20.0 * tilt.sin() + self.lift;
        let mut frames = vec![
            (leaning(tilt, 40.0, 20.0), 0),
            // The lowest edge lands on the block's top (z = 0), right of the hole.
            (leaning(tilt, 25.0, 0.0), 10),
            // Slid left until it is on the near rim.
            (leaning(tilt, half, 0.0), 10),
        ];
        let mut reach = |pose: Pose, (steps, hold): (usize, usize)| {
            frames.push((pose, steps));
            if hold > 0 {
                frames.push((pose, hold));
            }
        };
        reach(leaning(tilt, lowest_x, lowest_z), self.drop);
        reach(far_edge_at(tilt, -half, lifted_z), self.lifting);
        let turns = 10;
        for k in 1..=turns {
            let angle = tilt * (1.0 - k as f64 / turns as f64);
            frames.push((far_edge_at(angle, -half, lifted_z), 1));
        }
        // Pushed down the far wall to the hole's floor and held there.
        let seated = Pose::translation(10.0 - half, 0.0, -Self::DEPTH);
        frames.push((seated, 12));
        frames.push((seated, 5));
        keyframes(&frames)
    }
}

/// Poses through the keyframes: each keyframe is reached `steps` frames after the previous one
/// (linear in position, spherical in rotation); the first keyframe is frame 1.
fn keyframes(frames: &[(Pose, usize)]) -> Vec<Pose> {
    let mut poses = Vec::new();
    for (k, (pose, steps)) in frames.iter().enumerate() {
        match k.checked_sub(1).map(|j| frames[j].0) {
            None => poses.push(*pose),
            Some(previous) => {
                for s in 1..=*steps {
                    let t = s as f64 / *steps as f64;
                    poses.push(previous.lerp_slerp(pose, t));
                }
            }
        }
    }
    poses
}

impl Synthetic {
    /// The same motion over the same duration, sampled at `frames` frames (for long streams).
    pub fn resampled(&self, frames: usize) -> Synthetic {
        let frames = frames.max(2);
        let last = (self.truth.len().max(1) - 1) as f64;
        let truth = (0..frames)
            .map(|i| {
                let at = i as f64 * last / (frames - 1) as f64;
                let k = (at.floor() as usize).min(self.truth.len().saturating_sub(2));
                match (self.truth.get(k), self.truth.get(k + 1)) {
                    (Some(a), Some(b)) => a.lerp_slerp(b, at - k as f64),
                    (Some(a), None) => *a,
                    _ => Pose::identity(),
                }
            })
            .collect();
        Synthetic {
            truth,
            period: self.period * last / (frames - 1) as f64,
            ..self.clone()
        }
    }

    /// The observed relative poses: the truth with seeded Gaussian noise on every frame.
    pub fn observe(&self, noise: Noise, seed: u64) -> Vec<Pose> {
        let mut random = Gaussian::new(seed);
        self.truth
            .iter()
            .map(|truth| {
                let shift =
                    na::Vector3::new(random.next(), random.next(), random.next()) * noise.position;
                let axis = na::Vector3::new(random.next(), random.next(), random.next());
                let angle = random.next() * noise.angle;
                let turn = na::Unit::try_new(axis, 1e-12)
                    .map(|axis| na::UnitQuaternion::from_axis_angle(&axis, angle))
                    .unwrap_or_else(na::UnitQuaternion::identity);
                Pose::from_parts(
                    na::Translation3::from(truth.translation.vector + shift),
                    turn * truth.rotation,
                )
            })
            .collect()
    }

    /// [`Self::scene`] without its declared tolerance: estimated from the noisy recording
    /// itself, as for a user's own recording.
    pub fn scene_estimating(
        &self,
        noise: Noise,
        seed: u64,
    ) -> Result<
        (crate::analysis::Scene, crate::analysis::ToleranceChoice),
        crate::analysis::AnalysisError,
    > {
        let demonstration = crate::observe::Demonstration {
            tolerance: None,
            ..self.demonstration(noise, seed)
        };
        crate::analysis::Scene::from_demonstration(demonstration, None)
    }

    /// The demonstration as if loaded from its scene file, observed with `noise` (frames with
    /// times; the environment fixed at the world origin).
    pub fn scene(
        &self,
        noise: Noise,
        seed: u64,
    ) -> Result<crate::analysis::Scene, crate::geom::GeometryError> {
        let analyzer = crate::analysis::Analyzer::new(
            crate::geom::Polyhedron::from_mesh(&self.held)?,
            crate::geom::Polyhedron::from_mesh(&self.environment)?,
            crate::contact::ContactSettings::new(self.tolerance),
        );
        let mut demonstration = self.demonstration(noise, seed);
        crate::observe::smoothing::smooth(&mut demonstration);
        Ok(crate::analysis::Scene {
            demonstration,
            analyzer,
        })
    }

    /// The recording [`Self::scene`] analyses, with the scene's declared tolerance.
    fn demonstration(&self, noise: Noise, seed: u64) -> crate::observe::Demonstration {
        use crate::observe::{Demonstration, Frame, SceneObject, Units};
        let object = |name: &str, mesh: &TriangleMesh| SceneObject {
            name: name.to_string(),
            model: format!("{name}.obj").into(),
            mesh: mesh.clone(),
        };
        let frames = self
            .observe(noise, seed)
            .into_iter()
            .enumerate()
            .map(|(i, pose)| Frame {
                number: i + 1,
                time: Some(i as f64 * self.period),
                held_world: pose,
                environment_world: Pose::identity(),
                held_in_environment: pose,
            })
            .collect();
        Demonstration {
            source: format!("{}/scene.toml", self.name).into(),
            units: Units::Millimetres,
            tolerance: Some(self.tolerance),
            friction: None,
            held: object(self.held_name, &self.held),
            environment: object(self.environment_name, &self.environment),
            frames,
            compile: toml::Table::new(),
        }
    }

    /// Writes `scene.toml`, both models (OBJ) and the held object's trajectory (CSV) into `dir`.
    pub fn write_scene(&self, dir: &Path, noise: Noise, seed: u64) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        let held_file = format!("{}.obj", self.held_name);
        let environment_file = format!("{}.obj", self.environment_name);
        let trajectory_file = format!("{}.csv", self.held_name);
        std::fs::write(dir.join(&held_file), obj(&self.held, self.held_name))?;
        std::fs::write(
            dir.join(&environment_file),
            obj(&self.environment, self.environment_name),
        )?;
        let mut csv = String::from("time,x,y,z,qx,qy,qz,qw\n");
        for (i, pose) in self.observe(noise, seed).iter().enumerate() {
            let t = pose.translation.vector;
            let q = pose.rotation.quaternion();
            let _ = writeln!(
                csv,
                "{:.6},{:.4},{:.4},{:.4},{:.7},{:.7},{:.7},{:.7}",
                i as f64 * self.period,
                t.x,
                t.y,
                t.z,
                q.i,
                q.j,
                q.k,
                q.w
            );
        }
        std::fs::write(dir.join(&trajectory_file), csv)?;
        let scene = format!(
            "# {description}\n# Generated by `apo example {name}` (noise {position} mm / {angle:.3}°, seed {seed}).\n\
             units = \"mm\"\ntolerance = {tolerance:?}\nheld = \"{held}\"\nenvironment = \"{environment}\"\n\n\
             [objects.{held}]\nmodel = \"{held_file}\"\ntrajectory = \"{trajectory_file}\"\n\n\
             [objects.{environment}]\nmodel = \"{environment_file}\"\npose = [0, 0, 0, 0, 0, 0, 1]\n",
            description = self.description,
            name = self.name,
            position = noise.position,
            angle = noise.angle.to_degrees(),
            tolerance = self.tolerance,
            held = self.held_name,
            environment = self.environment_name,
        );
        std::fs::write(dir.join("scene.toml"), scene)
    }
}

/// `mesh` as the text of an OBJ file (millimetres), its object called `name`.
pub fn obj(mesh: &TriangleMesh, name: &str) -> String {
    let mut text = format!("# {name}: written by apo (millimetres)\no {name}\n");
    for v in &mesh.vertices {
        let _ = writeln!(text, "v {} {} {}", v.x, v.y, v.z);
    }
    for t in &mesh.triangles {
        let _ = writeln!(text, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    text
}

/// Seeded standard normal numbers: SplitMix64 and the Box–Muller transform. Small and exactly
/// reproducible across platforms, which golden files need.
pub struct Gaussian {
    state: u64,
    spare: Option<f64>,
}

impl Gaussian {
    pub fn new(seed: u64) -> Gaussian {
        Gaussian {
            state: seed,
            spare: None,
        }
    }

    fn uniform(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        // 53 random bits in (0, 1].
        ((z >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// A vector of three independent samples with standard deviation `sigma`.
    pub fn vector(&mut self, sigma: f64) -> na::Vector3<f64> {
        na::Vector3::new(self.next(), self.next(), self.next()) * sigma
    }

    /// `pose` (a part's pose in the world) as a tracker sees it: shifted by `millimetres` per
    /// axis and turned by `degrees` about a random axis, both standard deviations.
    pub fn pose(&mut self, pose: &Pose, millimetres: f64, degrees: f64) -> Pose {
        let axis = na::Unit::try_new(self.vector(1.0), 1e-12).unwrap_or(na::Vector3::x_axis());
        let turn = na::UnitQuaternion::from_axis_angle(&axis, self.next() * degrees.to_radians());
        Pose::from_parts(
            na::Translation3::from(pose.translation.vector + self.vector(millimetres)),
            turn * pose.rotation,
        )
    }

    /// The next standard normal sample.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> f64 {
        if let Some(spare) = self.spare.take() {
            return spare;
        }
        let (u, v) = (self.uniform(), self.uniform());
        let radius = (-2.0 * u.ln()).sqrt();
        self.spare = Some(radius * (2.0 * PI * v).sin());
        radius * (2.0 * PI * v).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_seeded_and_has_the_requested_spread() {
        let demo = box_corner();
        let a = demo.observe(Noise::new(0.5, 0.5), 7);
        assert_eq!(a, demo.observe(Noise::new(0.5, 0.5), 7));
        assert_ne!(a, demo.observe(Noise::new(0.5, 0.5), 8));
        assert_eq!(demo.observe(Noise::NONE, 7), demo.truth);
        let errors: Vec<f64> = a
            .iter()
            .zip(&demo.truth)
            .flat_map(|(o, t)| {
                (o.translation.vector - t.translation.vector)
                    .iter()
                    .copied()
                    .collect::<Vec<_>>()
            })
            .collect();
        let sigma = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        assert!((sigma - 0.5).abs() < 0.1, "σ = {sigma}");
    }

    #[test]
    fn keyframes_are_reached_exactly() {
        let demo = t_slot();
        assert_eq!(demo.truth.len(), 1 + 10 + 19 + 20 + 5);
        assert_eq!(demo.truth[10], Pose::translation(35.0, 70.0, 0.0));
        assert_eq!(demo.truth[29], Pose::translation(0.0, 70.0, 0.0));
        assert_eq!(*demo.truth.last().expect("frames"), Pose::identity());
    }
}
