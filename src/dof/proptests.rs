//! Property tests of the DOF analysis: invariance under rigid transforms, robustness to
//! pose-noise-sized perturbations, `m + d + c = 3`, singular counts, and the cone LP against a
//! per-row LP.

use proptest::prelude::*;

use super::cone::{implicit_equalities, solve_lp};
use super::fixtures::{contact, reference_sets};
use super::indices::Rows;
use super::linalg::{threshold, RowSpace, SpectrumOf};
use super::*;
use crate::geom::na::{Isometry3, SVector, Translation3, UnitQuaternion, Vector3};

fn rigid_transform() -> impl Strategy<Value = Isometry3<f64>> {
    (
        prop::array::uniform3(-std::f64::consts::PI..std::f64::consts::PI),
        prop::array::uniform3(-1e3..1e3f64),
    )
        .prop_map(|(axis_angle, t)| {
            Isometry3::from_parts(
                Translation3::new(t[0], t[1], t[2]),
                UnitQuaternion::from_scaled_axis(Vector3::from(axis_angle)),
            )
        })
}

fn transformed(contacts: &[PointContact], iso: &Isometry3<f64>) -> Vec<PointContact> {
    contacts
        .iter()
        .map(|c| PointContact {
            point: iso * c.point,
            normal: iso.rotation * c.normal,
        })
        .collect()
}

fn unit_direction() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-1.0..1.0f64)
        .prop_filter("not too short", |v| Vector3::from(*v).norm() > 0.1)
}

/// Contacts in general position: points in a 100 mm box, any normals.
fn random_contacts(max: usize) -> impl Strategy<Value = Vec<PointContact>> {
    prop::collection::vec(
        (prop::array::uniform3(-50.0..50.0f64), unit_direction()),
        0..=max,
    )
    .prop_map(|v| v.into_iter().map(|(p, n)| contact(p, n)).collect())
}

/// Degenerate contacts, as real scenes have: points on a 20 mm grid, normals from the axis and
/// diagonal directions, and a third of them paired with an opposing contact (a wall facing a
/// wall, `p + k·20·n` with normal `−n`), so that parallel and opposite rows and implicit
/// equalities of both N and A are common.
fn lattice_contacts(max: usize) -> impl Strategy<Value = Vec<PointContact>> {
    let directions: Vec<[f64; 3]> = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
        [0.0, 1.0, 1.0],
        [1.0, 0.0, -1.0],
    ]
    .to_vec();
    prop::collection::vec(
        (
            prop::array::uniform3(-2i32..=2),
            prop::sample::select(directions),
            prop::option::weighted(1.0 / 3.0, 0i32..=2),
        ),
        0..=max,
    )
    .prop_map(move |v| {
        let mut out: Vec<PointContact> = v
            .into_iter()
            .flat_map(|(p, n, pair)| {
                let p = p.map(|x| 20.0 * f64::from(x));
                let first = contact(p, n);
                let second = pair.map(|k| {
                    let q = Vector3::from(p) + 20.0 * f64::from(k) * Vector3::from(n);
                    contact(q.into(), n.map(|x| -x))
                });
                std::iter::once(first).chain(second)
            })
            .collect();
        out.truncate(max);
        out
    })
}

fn groups(max_groups: usize) -> impl Strategy<Value = Vec<SingularGroup>> {
    prop::collection::vec(
        (
            prop::array::uniform3(-50.0..50.0f64),
            prop::collection::vec(unit_direction(), 1..=3),
        ),
        0..=max_groups,
    )
    .prop_map(|v| {
        v.into_iter()
            .map(|(p, normals)| super::fixtures::group(p, &normals))
            .collect()
    })
}

fn consistent(indices: &DofIndices) -> Result<(), TestCaseError> {
    for t in [indices.translation, indices.rotation] {
        prop_assert_eq!(
            t.maintaining + t.detaching + t.constraining,
            3,
            "{}",
            indices
        );
        prop_assert!(t.maintaining <= 3 && t.detaching <= 3 && t.constraining <= 3);
    }
    let [t, r] = [indices.translation, indices.rotation];
    prop_assert_eq!(
        indices.restricted[0],
        t.detaching + t.constraining + indices.singular[0]
    );
    prop_assert_eq!(
        indices.restricted[1],
        r.detaching + r.constraining + indices.singular[1]
    );
    prop_assert!(indices.restricted[0] <= 3 && indices.restricted[1] <= 3);
    Ok(())
}

/// Whether row i is an implicit equality, by one LP per row: max m_i·x over the cone ∩ box.
fn per_row_equalities<const K: usize>(rows: &[SVector<f64, K>]) -> Vec<bool> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
    let m = rows.len();
    // Constraints: −M x ≤ 0, x ≤ 1, −x ≤ 1.
    let mut dense = vec![vec![0.0; K]; m + 2 * K];
    for (i, r) in rows.iter().enumerate() {
        for j in 0..K {
            dense[i][j] = -r[j];
        }
    }
    for j in 0..K {
        dense[m + 2 * j][j] = 1.0;
        dense[m + 2 * j + 1][j] = -1.0;
    }
    let a = CscMatrix::from(&dense);
    let mut b = vec![0.0; m + 2 * K];
    b[m..].fill(1.0);
    let p = CscMatrix::zeros((K, K));
    rows.iter()
        .map(|row| {
            let q: Vec<f64> = row.iter().map(|x| -x).collect();
            let settings = DefaultSettings {
                verbose: false,
                ..DefaultSettings::default()
            };
            let cones = [SupportedConeT::NonnegativeConeT(m + 2 * K)];
            let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
            solver.solve();
            -solver.solution.obj_val < 1e-6
        })
        .collect()
}

fn lp_equalities<const K: usize>(rows: &[SVector<f64, K>]) -> Vec<bool>
where
    RowSpace<K>: SpectrumOf<K>,
{
    let mut space = RowSpace::<K>::new();
    rows.iter().for_each(|r| space.push(r));
    let thr = threshold(&space.spectrum().unwrap());
    implicit_equalities(rows, &vec![true; rows.len()], thr).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn indices_are_invariant_under_rigid_transforms(iso in rigid_transform()) {
        for (name, contacts, expected) in &reference_sets() {
            let moved = transformed(contacts, &iso);
            let got = analyze(&moved, &[]).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(got.to_string(), *expected, "{}", name);
        }
    }

    #[test]
    fn indices_survive_pose_noise(
        noise in prop::collection::vec(
            (prop::array::uniform3(-1.0..1.0f64), prop::array::uniform3(-1.0..1.0f64)), 24),
    ) {
        // Corrected poses leave rows exact to ~1e-9 relative: 1e-7 mm on ~100 mm points and
        // 1e-9 on normals.
        for (name, contacts, expected) in &reference_sets() {
            prop_assert!(contacts.len() <= noise.len());
            let noisy: Vec<PointContact> = contacts.iter().zip(&noise).map(|(c, (dp, dn))| {
                PointContact::new(
                    c.point + 1e-7 * Vector::from(*dp),
                    c.normal.into_inner() + 1e-9 * Vector::from(*dn),
                )
            }).collect();
            let got = analyze(&noisy, &[]).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(got.to_string(), *expected, "{}", name);
        }
    }

    #[test]
    fn counts_are_consistent_on_random_contacts(contacts in random_contacts(8)) {
        let indices = analyze(&contacts, &[]).map_err(|e| TestCaseError::fail(e.to_string()))?;
        consistent(&indices)?;
        prop_assert_eq!(indices.singular, [0, 0]);
    }

    #[test]
    fn counts_are_consistent_on_degenerate_contacts(contacts in lattice_contacts(8)) {
        let indices = analyze(&contacts, &[]).map_err(|e| TestCaseError::fail(e.to_string()))?;
        consistent(&indices)?;
        let spaces = motion_spaces(&contacts).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(spaces.translations.len(), indices.translation.maintaining);
        prop_assert_eq!(
            spaces.twists.len(),
            indices.translation.maintaining + indices.rotation.maintaining
        );
    }

    #[test]
    fn singular_counts_are_consistent(
        contacts in lattice_contacts(6),
        groups in groups(3),
    ) {
        let with_groups = analyze(&contacts, &groups)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        consistent(&with_groups)?;
        // m/d/c come from the regular rows only.
        let without = analyze(&contacts, &[]).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(with_groups.translation, without.translation);
        prop_assert_eq!(with_groups.rotation, without.rotation);
        // Restricted counts are rank N* and rank A* − rank N*.
        let rows = Rows::build(&contacts, &groups).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let mut n_star = RowSpace::<3>::new();
        let mut a_star = RowSpace::<6>::new();
        rows.normals.iter().chain(&rows.alternative_normals).for_each(|r| n_star.push(r));
        rows.twists.iter().chain(&rows.alternative_twists).for_each(|r| a_star.push(r));
        let (n_star, a_star) = (n_star.spectrum().unwrap(), a_star.spectrum().unwrap());
        let rank_n_star = n_star.rank(threshold(&n_star));
        let rank_a_star = a_star.rank(threshold(&a_star));
        prop_assert_eq!(with_groups.restricted, [rank_n_star, rank_a_star - rank_n_star]);
    }

    #[test]
    fn cone_lp_agrees_with_one_lp_per_row(contacts in lattice_contacts(8)) {
        let rows = Rows::build(&contacts, &[]).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let n_expected = per_row_equalities(&rows.normals);
        let a_expected = per_row_equalities(&rows.twists);
        // The reason only N_eq rows are A-LP candidates: A_eq ⊆ N_eq.
        prop_assert!(a_expected.iter().zip(&n_expected).all(|(&a, &n)| !a || n));
        prop_assert_eq!(&lp_equalities(&rows.normals), &n_expected);
        prop_assert_eq!(&lp_equalities(&rows.twists), &a_expected);
        // The LP alone, without the shortcut that usually settles these sets.
        let flagged = |rows: &[SVector<f64, 6>]| -> Vec<(SVector<f64, 6>, bool)> {
            rows.iter().map(|r| (r.normalize(), true)).collect()
        };
        let flagged3 = |rows: &[Vector3<f64>]| -> Vec<(Vector3<f64>, bool)> {
            rows.iter().map(|r| (r.normalize(), true)).collect()
        };
        prop_assert_eq!(solve_lp(&flagged3(&rows.normals)).unwrap(), n_expected);
        prop_assert_eq!(solve_lp(&flagged(&rows.twists)).unwrap(), a_expected);
    }
}
