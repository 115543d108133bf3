//! Degrees of freedom of a contact set: cone dimensions, ranks and the paper's indices.

use crate::geom::{na, Point, Vector};

/// One first-order contact constraint: row `(n, p × n)`, constraint `a · t ≥ 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointContact {
    pub point: Point,
    pub normal: na::Unit<Vector>,
}
