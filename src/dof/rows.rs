//! Constraint rows in well-scaled twist coordinates, and the change of coordinates back to the
//! environment frame.
//!
//! A contact at `p` with normal `n` gives the row `(n, p × n)` on twists `(v, ω)` with `v` taken
//! at the frame origin. Scenes are in mm with coordinates up to ~1e3, so the moment part would
//! dwarf the normal part; instead rows are built about the centroid `c` of all contact points
//! with moments divided by a length `L`: `a' = (n, (p − c) × n / L)`. Since
//! `a · t = n·v + (p×n)·ω = n·(v + ω×c) + ((p−c)×n / L)·(Lω)`, this is the invertible linear change
//! of twist coordinates `v' = v + ω × c`, `ω' = L ω`. It maps translations (ω = 0) to themselves
//! and scales the ω-block by `L`, so ranks, cone dimensions, the normal block and the rank of the
//! ω-block of any subspace are all unchanged by it.

use crate::geom::na::{Vector3, Vector6};
use crate::geom::{Point, Vector};

use super::{ContactRef, DofError, PointContact, SingularGroup};

/// The re-centred, scaled twist coordinates of one analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    pub(crate) centre: Point,
    pub(crate) length: f64,
}

/// Below this spread, relative to the coordinates' magnitude, all points count as one point
/// and the moments are left unscaled (`L = 1`).
const COINCIDENT_POINTS: f64 = 1e-9;

impl Frame {
    /// The frame for a set of contact points: their centroid and their largest distance from it.
    pub(crate) fn of<'a>(points: impl Iterator<Item = &'a Point> + Clone) -> Frame {
        let mut sum = Vector::zeros();
        let mut count = 0usize;
        let mut magnitude = 0.0f64;
        for p in points.clone() {
            sum += p.coords;
            count += 1;
            magnitude = magnitude.max(p.coords.amax());
        }
        if count == 0 {
            return Frame {
                centre: Point::origin(),
                length: 1.0,
            };
        }
        let centre = Point::from(sum / count as f64);
        let spread = points.map(|p| (p - centre).norm()).fold(0.0, f64::max);
        let length = if spread > COINCIDENT_POINTS * (1.0 + magnitude) {
            spread
        } else {
            1.0
        };
        Frame { centre, length }
    }

    /// The row of a contact in this frame: `(n, (p − c) × n / L)`.
    pub(crate) fn row(&self, point: &Point, normal: &Vector) -> Vector6<f64> {
        let moment = (point - self.centre).cross(normal) / self.length;
        Vector6::new(normal.x, normal.y, normal.z, moment.x, moment.y, moment.z)
    }

    /// An environment-frame twist `(v at the origin, ω)` in this frame's coordinates.
    pub(crate) fn internal_twist(&self, v: &Vector, omega: &Vector) -> Vector6<f64> {
        let v_internal = v + omega.cross(&self.centre.coords);
        let w = omega * self.length;
        Vector6::new(v_internal.x, v_internal.y, v_internal.z, w.x, w.y, w.z)
    }

    /// A twist in this frame's coordinates as `(v at the environment origin, ω)`.
    pub(crate) fn environment_twist(&self, t: &Vector6<f64>) -> (Vector, Vector) {
        let omega = Vector3::new(t[3], t[4], t[5]) / self.length;
        let v = Vector3::new(t[0], t[1], t[2]) - omega.cross(&self.centre.coords);
        (v, omega)
    }
}

/// The unit normal of a contact after checking the contact is usable.
///
/// `na::Unit` can be built unchecked, so the normal is re-normalised here; a normal that is not
/// finite or has (nearly) zero length is rejected rather than silently producing NaN rows.
pub(crate) fn checked_normal(contact: &PointContact, at: ContactRef) -> Result<Vector, DofError> {
    let n = contact.normal.as_ref();
    if !contact.point.coords.iter().all(|x| x.is_finite()) || !n.iter().all(|x| x.is_finite()) {
        return Err(DofError::NonFinite { at });
    }
    let norm = n.norm();
    if norm < 1e-6 {
        return Err(DofError::ZeroNormal { at, norm });
    }
    Ok(n / norm)
}

/// Every contact of the input, regular ones first, with where it came from.
pub(crate) fn all_contacts<'a>(
    regular: &'a [PointContact],
    singular: &'a [SingularGroup],
) -> impl Iterator<Item = (&'a PointContact, ContactRef)> + Clone {
    let regular_part = regular
        .iter()
        .enumerate()
        .map(|(index, c)| (c, ContactRef::Regular { index }));
    let singular_part = singular.iter().enumerate().flat_map(|(group, g)| {
        g.alternatives
            .iter()
            .enumerate()
            .map(move |(alternative, c)| (c, ContactRef::Alternative { group, alternative }))
    });
    regular_part.chain(singular_part)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn change_of_coordinates_preserves_the_constraint_value() {
        let points = [
            Point::new(100.0, 200.0, 300.0),
            Point::new(150.0, 180.0, 320.0),
        ];
        let frame = Frame::of(points.iter());
        let n = Vector::new(0.3, -0.4, 0.5).normalize();
        let p = Point::new(120.0, 190.0, 310.0);
        let (v, omega) = (Vector::new(1.0, 2.0, -3.0), Vector::new(0.01, -0.02, 0.03));
        let environment_row = Vector6::new(n.x, n.y, n.z, 0.0, 0.0, 0.0);
        let moment = p.coords.cross(&n);
        let value = environment_row.fixed_rows::<3>(0).dot(&v) + moment.dot(&omega);
        let internal = frame.row(&p, &n).dot(&frame.internal_twist(&v, &omega));
        assert!((value - internal).abs() < 1e-12 * value.abs().max(1.0));
        let (v_back, omega_back) = frame.environment_twist(&frame.internal_twist(&v, &omega));
        assert!((v_back - v).norm() < 1e-12 && (omega_back - omega).norm() < 1e-15);
    }

    #[test]
    fn coincident_points_leave_moments_unscaled() {
        let points = [Point::new(5.0, 5.0, 5.0); 3];
        let frame = Frame::of(points.iter());
        assert_eq!(frame.length, 1.0);
        assert_eq!(frame.centre, points[0]);
        assert_eq!(Frame::of([].iter()).length, 1.0);
    }
}
