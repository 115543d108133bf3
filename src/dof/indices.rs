//! The indices of a contact set (docs/dof.md): maintaining / detaching / constraining counts in
//! translation and rotation from the regular rows, restricted and singular counts with the
//! singular groups' alternatives.

use crate::geom::na::{SVector, Vector3, Vector6};

use super::cone::implicit_equalities;
use super::linalg::{omega_rank, threshold, RowSpace, SpectrumOf};
use super::rows::{all_contacts, checked_normal, Frame};
use super::{ContactRef, DofError, DofIndices, PointContact, SingularGroup, Triple};

/// The constraint rows of one analysis, in the frame's coordinates (see `rows`).
pub(crate) struct Rows {
    pub(crate) frame: Frame,
    /// Normal parts of the regular rows (the matrix N).
    pub(crate) normals: Vec<Vector3<f64>>,
    /// The regular rows (the matrix A).
    pub(crate) twists: Vec<Vector6<f64>>,
    /// Normal parts and rows of every singular alternative.
    pub(crate) alternative_normals: Vec<Vector3<f64>>,
    pub(crate) alternative_twists: Vec<Vector6<f64>>,
}

impl Rows {
    /// Checks every contact and builds the rows about the centroid of all contact points.
    pub(crate) fn build(
        regular: &[PointContact],
        singular: &[SingularGroup],
    ) -> Result<Rows, DofError> {
        // Check everything before the centroid is taken, so that it is finite.
        for (contact, at) in all_contacts(regular, singular) {
            checked_normal(contact, at)?;
        }
        let frame = Frame::of(all_contacts(regular, singular).map(|(c, _)| &c.point));
        let n_alternatives = singular.iter().map(|g| g.alternatives.len()).sum();
        let mut rows = Rows {
            frame,
            normals: Vec::with_capacity(regular.len()),
            twists: Vec::with_capacity(regular.len()),
            alternative_normals: Vec::with_capacity(n_alternatives),
            alternative_twists: Vec::with_capacity(n_alternatives),
        };
        for (contact, at) in all_contacts(regular, singular) {
            let n = checked_normal(contact, at)?;
            let (normals, twists) = match at {
                ContactRef::Regular { .. } => (&mut rows.normals, &mut rows.twists),
                ContactRef::Alternative { .. } => {
                    (&mut rows.alternative_normals, &mut rows.alternative_twists)
                }
            };
            normals.push(n);
            twists.push(frame.row(&contact.point, &n));
        }
        Ok(rows)
    }
}

fn row_space<const K: usize>(rows: &[SVector<f64, K>]) -> RowSpace<K> {
    let mut space = RowSpace::<K>::new();
    rows.iter().for_each(|r| space.push(r));
    space
}

fn inconsistent(what: &str) -> DofError {
    DofError::Numerical {
        reason: format!("inconsistent numerical ranks ({what})"),
    }
}

/// The indices of a contact set: `regular` contacts and `singular` groups (docs/dof.md).
///
/// `m/d/c` come from the regular rows only; the alternatives of the singular groups enter the
/// restricted and singular counts. Solves at most two small LPs (for N and for A), none when the
/// cones' implicit equalities are certain without one.
pub fn analyze(
    regular: &[PointContact],
    singular: &[SingularGroup],
) -> Result<DofIndices, DofError> {
    let rows = Rows::build(regular, singular)?;
    let has_groups = !rows.alternative_twists.is_empty();

    let n_space = row_space(&rows.normals);
    let a_space = row_space(&rows.twists);
    let n_spectrum = n_space.spectrum()?;
    let a_spectrum = a_space.spectrum()?;
    // N* and A*: the regular rows plus every alternative row (only needed with groups).
    let (n_star, a_star) = if has_groups {
        let mut n_star = n_space;
        let mut a_star = a_space;
        rows.alternative_normals.iter().for_each(|r| n_star.push(r));
        rows.alternative_twists.iter().for_each(|r| a_star.push(r));
        (Some(n_star.spectrum()?), Some(a_star.spectrum()?))
    } else {
        (None, None)
    };
    let n_threshold = threshold(n_star.as_ref().unwrap_or(&n_spectrum));
    let a_threshold = threshold(a_star.as_ref().unwrap_or(&a_spectrum));

    // Translation: m_t = 3 − rank N, c_t = 3 − dim cone(N) = rank N_eq, d_t the rest.
    let rank_n = n_spectrum.rank(n_threshold);
    let n_equality =
        implicit_equalities(&rows.normals, &vec![true; rows.normals.len()], n_threshold)?;
    let n_eq_rows: Vec<Vector3<f64>> = select(&rows.normals, &n_equality);
    let rank_n_eq = if n_eq_rows.is_empty() {
        0
    } else {
        row_space(&n_eq_rows).spectrum()?.rank(n_threshold)
    };
    let translation = Triple {
        maintaining: 3 - rank_n,
        detaching: rank_n
            .checked_sub(rank_n_eq)
            .ok_or_else(|| inconsistent("rank N_eq > rank N"))?,
        constraining: rank_n_eq,
    };

    // Rotation: m_r = (6 − rank A) − m_t, which is the rank of the ω-block of null(A) (null(A)
    // meets ω = 0 exactly in null(N) × {0}); computed that way it is ≤ 3 by construction.
    let maintaining_twists = a_spectrum.null_basis(a_threshold);
    let m_r = omega_rank(&maintaining_twists)?;
    // A row of A that is an implicit equality stays one when ω is fixed at 0, so A_eq ⊆ N_eq:
    // only N_eq rows can be A equalities (and none need the LP when N_eq is empty).
    let a_equality = implicit_equalities(&rows.twists, &n_equality, a_threshold)?;
    let a_eq_rows: Vec<Vector6<f64>> = select(&rows.twists, &a_equality);
    let span_of_cone = if a_eq_rows.is_empty() {
        (0..6)
            .map(Vector6::ith_axis)
            .map(|a| a.into_inner())
            .collect()
    } else {
        row_space(&a_eq_rows).spectrum()?.null_basis(a_threshold)
    };
    // c_r = 3 − rank of the ω-block of span cone(A) = null(A_eq). null(A) ⊆ null(A_eq); adding
    // its basis changes nothing exactly and keeps the numerical rank ≥ m_r, so d_r ≥ 0.
    let reachable_axes = omega_rank(maintaining_twists.iter().chain(&span_of_cone))?;
    let c_r = 3 - reachable_axes;
    let rotation = Triple {
        maintaining: m_r,
        detaching: reachable_axes
            .checked_sub(m_r)
            .ok_or_else(|| inconsistent("ω-rank of null(A_eq) < m_r"))?,
        constraining: c_r,
    };

    let no_singular = [
        translation.detaching + translation.constraining,
        rotation.detaching + rotation.constraining,
    ];
    let (restricted, singular_counts) = match (n_star, a_star) {
        (Some(n_star), Some(a_star)) => {
            // t_r = rank N*. r_r = rank A* − rank N* = 3 − (ω-rank of null(A*)), by the same
            // identity as m_r. null(A*) ⊆ null(A): projecting its basis onto null(A) changes
            // nothing exactly and cannot raise the numerical ω-rank above m_r, so s_r ≥ 0.
            let t_r = n_star.rank(n_threshold);
            let projected: Vec<Vector6<f64>> = a_star
                .null_basis(a_threshold)
                .iter()
                .map(|t| {
                    maintaining_twists
                        .iter()
                        .map(|b| b * b.dot(t))
                        .sum::<Vector6<f64>>()
                })
                .collect();
            let r_r = 3 - omega_rank(&projected)?;
            let s_t = t_r
                .checked_sub(no_singular[0])
                .ok_or_else(|| inconsistent("rank N* < rank N"))?;
            let s_r = r_r
                .checked_sub(no_singular[1])
                .ok_or_else(|| inconsistent("ω-rank of null(A*) > m_r"))?;
            ([t_r, r_r], [s_t, s_r])
        }
        _ => (no_singular, [0, 0]),
    };
    Ok(DofIndices {
        translation,
        rotation,
        restricted,
        singular: singular_counts,
    })
}

fn select<T: Copy>(rows: &[T], keep: &[bool]) -> Vec<T> {
    rows.iter()
        .zip(keep)
        .filter(|(_, &k)| k)
        .map(|(r, _)| *r)
        .collect()
}
