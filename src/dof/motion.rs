//! The spaces of maintaining motions of a contact set: twists and translations that keep every
//! regular contact with equality (`A t = 0`, `N v = 0`), for the static checker and the
//! recognizer.

use serde::Serialize;

use crate::geom::na::Vector6;
use crate::geom::Vector;

use super::indices::Rows;
use super::linalg::{threshold, RowSpace, SpectrumOf};
use super::{DofError, PointContact};

/// Relative tolerance of the membership tests: a motion is maintaining when its component
/// outside the maintaining space is at most `MOTION_TOLERANCE` times its length (for twists,
/// measured in the analysis' well-scaled coordinates, so the test does not depend on units).
pub const MOTION_TOLERANCE: f64 = 1e-6;

/// A rigid-body velocity in the environment frame: `v` is the velocity of the held body's point
/// at the frame origin, `omega` its angular velocity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Twist {
    pub v: Vector,
    pub omega: Vector,
}

impl Twist {
    pub fn new(v: Vector, omega: Vector) -> Self {
        Self { v, omega }
    }

    /// The twist `(v, ω)` as one 6-vector.
    pub fn to_vector(self) -> Vector6<f64> {
        Vector6::new(
            self.v.x,
            self.v.y,
            self.v.z,
            self.omega.x,
            self.omega.y,
            self.omega.z,
        )
    }
}

/// Maintaining motions of a set of regular contacts, in the environment frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionSpaces {
    /// Orthonormal basis (Euclidean in the environment coordinates `(v, ω)`) of the twists that
    /// keep every contact: null(A). Its dimension is `6 − rank A`.
    pub twists: Vec<Twist>,
    /// Orthonormal basis of the translations that keep every contact: null(N), `m_t` vectors.
    pub translations: Vec<Vector>,
    /// The same twist space in the analysis' coordinates (orthonormal there), for the tests.
    #[serde(skip)]
    internal: Vec<Vector6<f64>>,
    #[serde(skip)]
    frame: super::rows::Frame,
}

impl MotionSpaces {
    /// Whether translating along `direction` keeps every contact (first order). The zero
    /// vector is maintaining; a non-finite one is not.
    pub fn is_maintaining_translation(&self, direction: &Vector) -> bool {
        let residual = direction
            - self
                .translations
                .iter()
                .map(|b| b * b.dot(direction))
                .sum::<Vector>();
        within_tolerance(residual.norm(), direction.norm())
    }

    /// Whether `twist` keeps every contact (first order). The zero twist is maintaining; a
    /// non-finite one is not.
    pub fn is_maintaining_twist(&self, twist: &Twist) -> bool {
        let t = self.frame.internal_twist(&twist.v, &twist.omega);
        let residual = t - self
            .internal
            .iter()
            .map(|b| b * b.dot(&t))
            .sum::<Vector6<f64>>();
        within_tolerance(residual.norm(), t.norm())
    }
}

fn within_tolerance(residual: f64, length: f64) -> bool {
    length.is_finite() && residual <= MOTION_TOLERANCE * length
}

/// The maintaining twists and translations of `regular` contacts (singular groups play no
/// part: any motion that keeps a singular contact keeps one of its alternatives, which this
/// does not choose). Bases are orthonormal and in the environment frame.
pub fn motion_spaces(regular: &[PointContact]) -> Result<MotionSpaces, DofError> {
    let rows = Rows::build(regular, &[])?;
    let mut n_space = RowSpace::<3>::new();
    rows.normals.iter().for_each(|r| n_space.push(r));
    let mut a_space = RowSpace::<6>::new();
    rows.twists.iter().for_each(|r| a_space.push(r));
    let n_spectrum = n_space.spectrum()?;
    let a_spectrum = a_space.spectrum()?;
    let translations = n_spectrum.null_basis(threshold(&n_spectrum));
    let internal = a_spectrum.null_basis(threshold(&a_spectrum));

    // The change of coordinates is linear and invertible: the converted basis spans the same
    // space in the environment frame; re-orthonormalise it there (Gram–Schmidt, twice for
    // accuracy: L and |c| up to ~1e3 make the converted vectors far from orthogonal).
    let mut environment: Vec<Vector6<f64>> = Vec::with_capacity(internal.len());
    for t in &internal {
        let (v, omega) = rows.frame.environment_twist(t);
        let mut u = Twist::new(v, omega).to_vector();
        for _ in 0..2 {
            for e in &environment {
                u -= e * e.dot(&u);
            }
        }
        environment.push(u.normalize());
    }
    Ok(MotionSpaces {
        twists: environment
            .iter()
            .map(|u| Twist::new(u.fixed_rows::<3>(0).into(), u.fixed_rows::<3>(3).into()))
            .collect(),
        translations,
        internal,
        frame: rows.frame,
    })
}
