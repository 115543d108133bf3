//! Small dense linear algebra for the DOF analysis: row spaces of K-column matrices (K = 3 or 6)
//! kept as a K×K triangular factor, their numerical ranks and null spaces.

use crate::geom::na::{self, SMatrix, SVector};

use super::DofError;

/// Relative rank tolerance: a singular value counts when `σ > RANK_TOLERANCE · max(1, σ_max)`.
///
/// Rows are normalised before they get here (|n| = 1, moment part ≤ 1, see `rows`), so σ_max ≥ 1
/// whenever there is a row. Rows from a corrected pose are exact to about 1e-9 relative, which
/// perturbs singular values by about that much; 1e-7 leaves a factor 100 of margin above that
/// noise while still resolving genuine angles down to ~1e-7 rad.
pub const RANK_TOLERANCE: f64 = 1e-7;

/// The row space of a matrix with `K` columns: an upper-triangular `R` with `RᵀR = MᵀM`.
///
/// Rows are added one at a time by Givens rotations, so a matrix of any height costs a K×K
/// factor and no allocation; `R` has the same singular values and right singular vectors as `M`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowSpace<const K: usize> {
    r: SMatrix<f64, K, K>,
    rows: usize,
}

impl<const K: usize> RowSpace<K> {
    pub(crate) fn new() -> Self {
        Self {
            r: SMatrix::zeros(),
            rows: 0,
        }
    }

    pub(crate) fn rows(&self) -> usize {
        self.rows
    }

    /// Appends one row of `M`.
    pub(crate) fn push(&mut self, row: &SVector<f64, K>) {
        let mut w = *row;
        for j in 0..K {
            if w[j] == 0.0 {
                continue;
            }
            let diagonal = self.r[(j, j)];
            let h = diagonal.hypot(w[j]);
            let (c, s) = (diagonal / h, w[j] / h);
            for k in j..K {
                let (top, bottom) = (self.r[(j, k)], w[k]);
                self.r[(j, k)] = c * top + s * bottom;
                w[k] = c * bottom - s * top;
            }
        }
        self.rows += 1;
    }
}

/// Singular values (descending) and right singular vectors of a row space.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Spectrum<const K: usize> {
    singular_values: SVector<f64, K>,
    /// Rows are the right singular vectors, in the order of `singular_values`.
    v_t: SMatrix<f64, K, K>,
}

impl<const K: usize> Spectrum<K> {
    pub(crate) fn largest(&self) -> f64 {
        self.singular_values.max()
    }

    /// The number of singular values above `threshold`.
    pub(crate) fn rank(&self, threshold: f64) -> usize {
        self.singular_values
            .iter()
            .filter(|&&s| s > threshold)
            .count()
    }

    /// An orthonormal basis of the row space: right singular vectors with `σ > threshold`.
    pub(crate) fn row_basis(&self, threshold: f64) -> Vec<SVector<f64, K>> {
        (0..K)
            .filter(|&i| self.singular_values[i] > threshold)
            .map(|i| self.v_t.row(i).transpose())
            .collect()
    }

    /// An orthonormal basis of the null space: right singular vectors with `σ ≤ threshold`.
    pub(crate) fn null_basis(&self, threshold: f64) -> Vec<SVector<f64, K>> {
        (0..K)
            .filter(|&i| self.singular_values[i] <= threshold)
            .map(|i| self.v_t.row(i).transpose())
            .collect()
    }
}

/// Iteration cap for the SVD; the 3×3 and 6×6 problems here converge in a few dozen sweeps.
const SVD_MAX_ITERATIONS: usize = 10_000;

/// The SVD of a row space; implemented for the two widths used (nalgebra's SVD needs concrete
/// dimensions).
pub(crate) trait SpectrumOf<const K: usize> {
    fn spectrum(&self) -> Result<Spectrum<K>, DofError>;
}

macro_rules! decompose_impl {
    ($k:literal) => {
        impl SpectrumOf<$k> for RowSpace<$k> {
            fn spectrum(&self) -> Result<Spectrum<$k>, DofError> {
                let svd = self
                    .r
                    .try_svd(false, true, f64::EPSILON, SVD_MAX_ITERATIONS)
                    .ok_or(DofError::Numerical {
                        reason: "the singular value decomposition did not converge".into(),
                    })?;
                let v_t = svd.v_t.ok_or(DofError::Numerical {
                    reason: "the singular value decomposition returned no singular vectors".into(),
                })?;
                Ok(Spectrum {
                    singular_values: svd.singular_values,
                    v_t,
                })
            }
        }
    };
}
decompose_impl!(3);
decompose_impl!(6);

/// The rank threshold for a family of matrices whose largest member has spectrum `widest`.
///
/// One absolute threshold per family (N, N_eq, N*; or A, A_eq, A*) keeps ranks monotone: adding
/// rows never lowers a singular value, so the rank of a sub-matrix never exceeds the whole's.
pub(crate) fn threshold<const K: usize>(widest: &Spectrum<K>) -> f64 {
    RANK_TOLERANCE * widest.largest().max(1.0)
}

/// Numerical rank of the rotational parts (last three coordinates) of orthonormal-ish twists.
///
/// The vectors come from orthonormal bases (norm ≤ 1), so the tolerance is absolute.
pub(crate) fn omega_rank<'a>(
    twists: impl IntoIterator<Item = &'a na::Vector6<f64>>,
) -> Result<usize, DofError> {
    let mut space = RowSpace::<3>::new();
    for t in twists {
        space.push(&t.fixed_rows::<3>(3).into_owned());
    }
    if space.rows() == 0 {
        return Ok(0);
    }
    Ok(space.spectrum()?.rank(RANK_TOLERANCE))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::na::{Matrix3, Vector3, Vector6};

    #[test]
    fn triangular_factor_preserves_the_gram_matrix() {
        let rows = [
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(-4.0, 0.5, 2.0),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(7.0, -1.0, 0.0),
        ];
        let mut space = RowSpace::<3>::new();
        let mut gram = Matrix3::zeros();
        for r in &rows {
            space.push(r);
            gram += r * r.transpose();
        }
        let rtr = space.r.transpose() * space.r;
        assert!((rtr - gram).norm() < 1e-12 * gram.norm());
        assert_eq!(space.rows(), 4);
    }

    #[test]
    fn rank_and_null_space_of_dependent_rows() {
        let mut space = RowSpace::<3>::new();
        space.push(&Vector3::new(1.0, 0.0, 0.0));
        space.push(&Vector3::new(2.0, 0.0, 0.0));
        space.push(&Vector3::new(0.0, 1.0, 1.0));
        let spectrum = space.spectrum().unwrap();
        let thr = threshold(&spectrum);
        assert_eq!(spectrum.rank(thr), 2);
        let null = spectrum.null_basis(thr);
        assert_eq!(null.len(), 1);
        let expected = Vector3::new(0.0, 1.0, -1.0).normalize();
        assert!((null[0].dot(&expected).abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rows_below_the_tolerance_do_not_count() {
        let mut space = RowSpace::<3>::new();
        space.push(&Vector3::new(1.0, 0.0, 0.0));
        space.push(&Vector3::new(-1.0, 1e-9, 0.0));
        let spectrum = space.spectrum().unwrap();
        assert_eq!(spectrum.rank(threshold(&spectrum)), 1);
        let mut space = RowSpace::<3>::new();
        space.push(&Vector3::new(1.0, 0.0, 0.0));
        space.push(&Vector3::new(-1.0, 1e-5, 0.0));
        let spectrum = space.spectrum().unwrap();
        assert_eq!(spectrum.rank(threshold(&spectrum)), 2);
    }

    #[test]
    fn omega_rank_counts_rotational_parts_only() {
        let twists = [
            Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            Vector6::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
            Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, -1.0),
        ];
        assert_eq!(omega_rank(&twists).unwrap(), 1);
        assert_eq!(omega_rank(&[]).unwrap(), 0);
    }
}
