//! Comparing the cones of feasible twists of two contact configurations: whether two relations
//! are the same contact state (equal cones) and whether one state's cone is a face of another's
//! (contacts only added, the graph-neighbour test).
//!
//! Cones of two frames are never literally equal: the held body moves between them, and the
//! contact points move with it. So both relations are compared *at one pose*: the feature pairs
//! of one frame are evaluated (point, normal, gap) at the other frame's corrected pose, and they
//! must still hold there (gap within the detection tolerance). At one pose, two descriptions of
//! the same principal contact (say a tower edge lying on a peg face, as two FV, or as an FV and
//! an EE after a shift along the edge) have rows with the same normal at points on the same line;
//! they differ only in how far along the line the points reach. The cones are then compared by
//! their dual: `{t : A t ≥ 0} = {t : B t ≥ 0}` exactly when every row of each lies in the other's
//! conic hull (Farkas). The test asks for
//! - the same DOF indices,
//! - the same row span (hence the same maintaining twists, null A), also with the singular
//!   alternatives (the span of A*), to a tight relative rank tolerance,
//! - every regular row of each in the conic hull of the other's, to `cone_tolerance` relative
//!   residual (a different clipping of the same line contact leaves a residual of the order of the
//!   clipped length over the contacts' spread; a reversed constraint leaves about 1).
//!
//! Rows are scaled as in `dof`: unit normals, moments about the centroid of all contact points
//! divided by their spread, so that the residuals are unit-free.

use crate::contact::{self, Contact, ContactSet};
use crate::dof::DofIndices;
use crate::geom::na::{DMatrix, DVector, Matrix6, SymmetricEigen, Vector6};
use crate::geom::{Point, Polyhedron, Pose, Vector};

/// Relative singular-value threshold of the span comparisons. Rows of the same principal contact
/// evaluated at one corrected pose agree to ~1e-9.
const SPAN_TOLERANCE: f64 = 1e-6;

/// The two polyhedra and the detection tolerance: what evaluating contacts needs.
#[derive(Clone, Copy)]
pub(crate) struct Geometry<'a> {
    pub held: &'a Polyhedron,
    pub environment: &'a Polyhedron,
    /// A contact evaluated at another pose still holds when its gap is within this.
    pub tolerance: f64,
    pub cone_tolerance: f64,
}

/// One observed configuration: the corrected pose, its contacts and their indices.
#[derive(Clone, Copy)]
pub(crate) struct Configuration<'a> {
    pub pose: &'a Pose,
    pub contacts: &'a ContactSet,
    pub indices: &'a DofIndices,
}

/// A contact row in plain form: point, normal, and whether it is a singular alternative.
#[derive(Debug, Clone, Copy)]
struct Row {
    point: Point,
    normal: Vector,
    alternative: bool,
}

fn rows_of(set: &ContactSet) -> Vec<Row> {
    set.contacts.iter().map(row_of).collect()
}

fn row_of(c: &Contact) -> Row {
    Row {
        point: c.point,
        normal: c.normal.into_inner(),
        alternative: c.group.is_some(),
    }
}

impl Geometry<'_> {
    /// The contacts of `set` evaluated with the held body at `pose`, if every one still holds.
    fn rows_at(&self, set: &ContactSet, pose: &Pose) -> Option<Vec<Row>> {
        set.contacts
            .iter()
            .map(|c| {
                let at = contact::evaluate(self.held, self.environment, pose, c.pair())?;
                (at.gap.abs() <= self.tolerance).then(|| Row {
                    alternative: c.group.is_some(),
                    ..row_of(&at)
                })
            })
            .collect()
    }

    /// Whether `a` and `b` are the same contact state: equal indices and equal cones at each
    /// one's pose (see the module docs).
    pub(crate) fn equivalent(&self, a: Configuration, b: Configuration) -> bool {
        if a.indices != b.indices {
            return false;
        }
        let (Some(a_at_b), Some(b_at_a)) = (
            self.rows_at(a.contacts, b.pose),
            self.rows_at(b.contacts, a.pose),
        ) else {
            return false;
        };
        self.same_cone(&a_at_b, &rows_of(b.contacts))
            && self.same_cone(&rows_of(a.contacts), &b_at_a)
    }

    /// Whether `inner`'s cone lies in `outer`'s (a face of it): `outer`'s contacts still hold at
    /// `inner`'s pose and each of their rows is implied by `inner`'s. This is a move that only
    /// adds contacts (or, read backwards, only removes them).
    pub(crate) fn contained(&self, inner: Configuration, outer: Configuration) -> bool {
        let Some(outer_at_inner) = self.rows_at(outer.contacts, inner.pose) else {
            return false;
        };
        let inner_rows = rows_of(inner.contacts);
        let frame = ScaledFrame::of(inner_rows.iter().chain(&outer_at_inner));
        let generators: Vec<Vector6<f64>> = inner_rows
            .iter()
            .filter(|r| !r.alternative)
            .map(|r| frame.row(r))
            .collect();
        outer_at_inner
            .iter()
            .filter(|r| !r.alternative)
            .all(|r| hull_residual(&generators, &frame.row(r)) <= self.cone_tolerance)
    }

    fn same_cone(&self, a: &[Row], b: &[Row]) -> bool {
        let frame = ScaledFrame::of(a.iter().chain(b));
        let scaled = |rows: &[Row], alternatives: bool| -> Vec<Vector6<f64>> {
            rows.iter()
                .filter(|r| alternatives || !r.alternative)
                .map(|r| frame.row(r))
                .collect()
        };
        let (a_regular, b_regular) = (scaled(a, false), scaled(b, false));
        if !same_span(&a_regular, &b_regular) || !same_span(&scaled(a, true), &scaled(b, true)) {
            return false;
        }
        let within = |rows: &[Vector6<f64>], hull: &[Vector6<f64>]| {
            rows.iter()
                .all(|r| hull_residual(hull, r) <= self.cone_tolerance)
        };
        within(&a_regular, &b_regular) && within(&b_regular, &a_regular)
    }
}

/// Rows `(n, (p − c) × n / L)` about the centroid `c` of a set of points, `L` their spread.
pub(crate) struct ScaledFrame {
    centre: Point,
    length: f64,
}

impl ScaledFrame {
    fn of<'r>(rows: impl Iterator<Item = &'r Row> + Clone) -> ScaledFrame {
        ScaledFrame::of_points(rows.map(|r| &r.point))
    }

    pub(crate) fn of_points<'p>(points: impl Iterator<Item = &'p Point> + Clone) -> ScaledFrame {
        let mut sum = Vector::zeros();
        let mut count = 0usize;
        let mut magnitude = 0.0f64;
        for p in points.clone() {
            sum += p.coords;
            count += 1;
            magnitude = magnitude.max(p.coords.amax());
        }
        let centre = if count == 0 {
            Point::origin()
        } else {
            Point::from(sum / count as f64)
        };
        let spread = points.map(|p| (p - centre).norm()).fold(0.0, f64::max);
        let length = if spread > 1e-9 * (1.0 + magnitude) {
            spread
        } else {
            1.0
        };
        ScaledFrame { centre, length }
    }

    fn row(&self, r: &Row) -> Vector6<f64> {
        self.scaled(&r.point, &r.normal)
    }

    pub(crate) fn scaled(&self, point: &Point, normal: &Vector) -> Vector6<f64> {
        let m = (point - self.centre).cross(normal) / self.length;
        Vector6::new(normal.x, normal.y, normal.z, m.x, m.y, m.z)
    }
}

/// The numerical rank of a set of scaled rows.
pub(crate) fn rank(rows: &[Vector6<f64>]) -> usize {
    let values = gram_spectrum(rows).0;
    let largest = values.iter().cloned().fold(0.0, f64::max).max(1.0);
    values
        .iter()
        .filter(|&&s| s > SPAN_TOLERANCE * largest)
        .count()
}

/// Singular values and right singular vectors of the rows (from the 6×6 Gram matrix).
fn gram_spectrum(rows: &[Vector6<f64>]) -> ([f64; 6], Matrix6<f64>) {
    let mut gram = Matrix6::<f64>::zeros();
    for r in rows {
        gram += r * r.transpose();
    }
    let eigen = SymmetricEigen::new(gram);
    let mut values = [0.0; 6];
    for (v, e) in values.iter_mut().zip(eigen.eigenvalues.iter()) {
        *v = e.max(0.0).sqrt();
    }
    (values, eigen.eigenvectors)
}

fn same_span(a: &[Vector6<f64>], b: &[Vector6<f64>]) -> bool {
    let joint: Vec<Vector6<f64>> = a.iter().chain(b).copied().collect();
    let r = rank(&joint);
    rank(a) == r && rank(b) == r
}

/// `min ‖Σ λᵢ gᵢ − b‖ / ‖b‖` over `λ ≥ 0`: how far `b` is from the conic hull of the generators
/// (Lawson–Hanson non-negative least squares).
pub(crate) fn hull_residual(generators: &[Vector6<f64>], b: &Vector6<f64>) -> f64 {
    let scale = b.norm();
    if scale == 0.0 {
        return 0.0;
    }
    let k = generators.len();
    if k == 0 {
        return 1.0;
    }
    let combination = |x: &[f64]| -> Vector6<f64> {
        generators
            .iter()
            .zip(x)
            .map(|(g, &xi)| g * xi)
            .sum::<Vector6<f64>>()
    };
    let mut x = vec![0.0; k];
    let mut passive = vec![false; k];
    let gradient_floor = 1e-12 * scale;
    for _ in 0..(3 * k + 6) {
        let r = b - combination(&x);
        let w: Vec<f64> = generators.iter().map(|g| g.dot(&r)).collect();
        let Some(j) = (0..k)
            .filter(|&i| !passive[i] && w[i] > gradient_floor)
            .max_by(|&i, &j| w[i].total_cmp(&w[j]))
        else {
            break;
        };
        passive[j] = true;
        for _ in 0..(3 * k + 6) {
            let z = passive_least_squares(generators, &passive, b);
            if (0..k).all(|i| !passive[i] || z[i] > 0.0) {
                x = z;
                break;
            }
            let mut alpha = 1.0f64;
            for i in 0..k {
                if passive[i] && z[i] <= 0.0 {
                    let denominator = x[i] - z[i];
                    if denominator > 0.0 {
                        alpha = alpha.min(x[i] / denominator);
                    }
                }
            }
            for i in 0..k {
                x[i] += alpha * (z[i] - x[i]);
                if passive[i] && x[i] <= 1e-15 {
                    passive[i] = false;
                    x[i] = 0.0;
                }
            }
        }
    }
    (b - combination(&x)).norm() / scale
}

/// The unconstrained least-squares coefficients on the passive generators (zero elsewhere).
fn passive_least_squares(
    generators: &[Vector6<f64>],
    passive: &[bool],
    b: &Vector6<f64>,
) -> Vec<f64> {
    let columns: Vec<usize> = (0..generators.len()).filter(|&i| passive[i]).collect();
    let mut matrix = DMatrix::<f64>::zeros(6, columns.len());
    for (c, &i) in columns.iter().enumerate() {
        matrix.set_column(c, &generators[i]);
    }
    let rhs = DVector::from_column_slice(b.as_slice());
    let solution = matrix
        .svd(true, true)
        .solve(&rhs, 1e-12)
        .unwrap_or_else(|_| DVector::zeros(columns.len()));
    let mut z = vec![0.0; generators.len()];
    for (c, &i) in columns.iter().enumerate() {
        z[i] = solution[c];
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(p: [f64; 3], n: [f64; 3]) -> Vector6<f64> {
        let frame = ScaledFrame {
            centre: Point::origin(),
            length: 10.0,
        };
        frame.scaled(&Point::from(p), &Vector::from(n).normalize())
    }

    #[test]
    fn conic_hull_membership() {
        let floor = [
            row([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            row([10.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ];
        // A point between the two is a positive combination.
        assert!(hull_residual(&floor, &row([4.0, 0.0, 0.0], [0.0, 0.0, 1.0])) < 1e-9);
        // Beyond the segment it is not, by about the overshoot over the scale.
        let beyond = hull_residual(&floor, &row([12.0, 0.0, 0.0], [0.0, 0.0, 1.0]));
        assert!(beyond > 0.01 && beyond < 0.25, "{beyond}");
        // The reversed constraint is far outside.
        assert!(hull_residual(&floor, &row([4.0, 0.0, 0.0], [0.0, 0.0, -1.0])) > 0.9);
        // Opposing walls make the whole line of the wall normal available.
        let walls = [
            row([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
            row([5.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ];
        assert!(hull_residual(&walls, &row([0.0, 0.0, 0.0], [-1.0, 0.0, 0.0])) < 1e-9);
        assert!(hull_residual(&[], &row([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])) == 1.0);
    }

    #[test]
    fn spans_and_null_spaces() {
        let line = [
            row([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            row([10.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ];
        assert_eq!(rank(&line), 2);
        let other = [
            row([3.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            row([7.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ];
        assert!(same_span(&line, &other));
        let shifted = [
            row([3.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
            row([7.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ];
        assert!(!same_span(&line, &shifted));
    }
}
