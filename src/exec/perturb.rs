//! Seeded start-pose perturbations (`--perturb 2mm,2deg --seed N`): a translation uniform in the
//! ball of the given radius and a rotation about a uniformly random axis by an angle uniform in
//! `[0, bound]`, the rotation about the held object's own origin.

use crate::geom::{na, Pose, Vector};

/// An offset of a start pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbation {
    /// mm, environment frame.
    pub translation: Vector,
    /// Rotation vector (rad) in the held object's frame.
    pub rotation: Vector,
}

impl Perturbation {
    pub const NONE: Perturbation = Perturbation {
        translation: Vector::new(0.0, 0.0, 0.0),
        rotation: Vector::new(0.0, 0.0, 0.0),
    };

    /// A seeded random perturbation within `millimetres` and `radians`.
    pub fn random(millimetres: f64, radians: f64, seed: u64) -> Perturbation {
        let mut random = SplitMix(seed ^ 0x5DEE_CE66_D1CE_4E5B);
        let mut in_ball = || loop {
            let p = Vector::new(
                2.0 * random.uniform() - 1.0,
                2.0 * random.uniform() - 1.0,
                2.0 * random.uniform() - 1.0,
            );
            if p.norm_squared() <= 1.0 && p.norm() > 1e-9 {
                return p;
            }
        };
        let translation = in_ball() * millimetres;
        let axis = in_ball().normalize();
        let angle = random.uniform() * radians;
        Perturbation {
            translation,
            rotation: axis * angle,
        }
    }

    /// `pose` displaced: translated in the environment frame, turned about its own origin.
    pub fn apply(&self, pose: &Pose) -> Pose {
        Pose::from_parts(
            na::Translation3::from(pose.translation.vector + self.translation),
            pose.rotation * na::UnitQuaternion::from_scaled_axis(self.rotation),
        )
    }
}

/// SplitMix64: small, seeded and identical on every platform.
struct SplitMix(u64);

impl SplitMix {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perturbations_are_seeded_and_bounded() {
        let a = Perturbation::random(2.0, 2f64.to_radians(), 3);
        assert_eq!(a, Perturbation::random(2.0, 2f64.to_radians(), 3));
        assert_ne!(a, Perturbation::random(2.0, 2f64.to_radians(), 4));
        for seed in 0..200 {
            let p = Perturbation::random(2.0, 2f64.to_radians(), seed);
            assert!(p.translation.norm() <= 2.0 + 1e-12);
            assert!(p.rotation.norm() <= 2f64.to_radians() + 1e-12);
        }
    }
}
