//! Reference values of the DOF analysis on point-contact sets (docs/dof.md), singular groups,
//! motion spaces and bad input.

use super::fixtures::*;
use super::*;

fn indices_of(regular: &[PointContact], singular: &[SingularGroup]) -> DofIndices {
    match analyze(regular, singular) {
        Ok(indices) => indices,
        Err(e) => panic!("analysis failed: {e}"),
    }
}

fn expect(name: &str) {
    let sets = reference_sets();
    let (_, contacts, expected) = sets
        .iter()
        .find(|(n, _, _)| *n == name)
        .unwrap_or_else(|| panic!("no reference set {name}"));
    let got = indices_of(contacts, &[]);
    assert_eq!(got.to_string(), *expected, "{name}");
    assert_eq!(got, expected.parse::<DofIndices>().unwrap());
}

// docs/dof.md's reference table, row by row.
#[test]
fn none() {
    expect("none");
}
#[test]
fn one_vertex_on_a_face() {
    expect("one vertex on a face");
}
#[test]
fn edge_on_a_face() {
    expect("edge on a face");
}
#[test]
fn face_on_face() {
    expect("face on face");
}
#[test]
fn face_on_floor_and_face_on_wall() {
    expect("floor and wall");
}
#[test]
fn square_peg_in_a_through_hole() {
    expect("square peg in a through hole");
}
#[test]
fn square_peg_in_a_blind_hole_at_the_bottom() {
    expect("square peg in a blind hole");
}
/// The case `6 − dim cone(A) − c_t` gets wrong: no row is an implicit equality of A (tilting
/// lets either wall detach), so dim cone(A) = 6, while c_t = 1; that formula gives c_r = −1.
#[test]
fn tilted_cube_wedged_between_two_walls() {
    expect("tilted cube wedged");
}

// The ten translational classes (m_t + d_t + c_t = 3). The rotational values not in docs/dof.md's
// table, by hand (cube [0,40]³, moments about the origin):
// - three-face corner: A has rank 6 (floor gives vz, ωx, ωy; wall x gives vx, ωy, ωz; wall y gives
//   vy, ωx, ωz) and lifting along (1,1,1) detaches every row: r(0,3,0).
// - two parallel walls x = 0 and x = 40 over the full face: the left rows are f(y,z) =
//   vx + z ωy − y ωz ≥ 0 and the right rows are −f(y,z) ≥ 0 at the same 4 (y,z), so every row
//   is an equality: rotations about y and z are blocked (c_r = 2), about x kept (m_r = 1):
//   r(1,0,2). Unlike the tilted cube, the contacts face each other at the same heights.
// - slot with bottom: the walls pin vx, ωy, ωz as above; the floor leaves ωx free only by
//   lifting: m_r = 6 − 5 − 1 = 0, c_r = 2, d_r = 1: r(0,1,2); with the end wall too, A has
//   rank 6 and the same equalities: r(0,1,2).
// - fully enclosed: every row is an equality, null(A_eq) = {0}: r(0,0,3).
#[test]
fn class_free() {
    expect("none");
}
#[test]
fn class_face_on_a_table() {
    expect("face on face");
}
#[test]
fn class_floor_and_wall() {
    expect("floor and wall");
}
#[test]
fn class_three_face_corner() {
    expect("three-face corner");
}
#[test]
fn class_between_two_parallel_walls() {
    expect("between two parallel walls");
}
#[test]
fn class_slot_with_bottom() {
    expect("slot with bottom");
}
#[test]
fn class_slot_with_bottom_and_end_wall() {
    expect("slot with bottom and end wall");
}
#[test]
fn class_square_through_hole() {
    expect("square peg in a through hole");
}
#[test]
fn class_blind_hole_at_the_bottom() {
    expect("square peg in a blind hole");
}
#[test]
fn class_fully_enclosed() {
    expect("fully enclosed");
}

/// Like the square hole, but no two walls oppose: the three normals at 120° sum to zero, so
/// all are N equalities (c_t = 2, m_t = 1) and, with contacts spread along z on every wall, all
/// are A equalities: rank A = 5, m_r = 0, c_r = 3. Settled by the two LPs, not the shortcut.
#[test]
fn triangular_peg_in_a_through_hole() {
    expect("triangular peg in a through hole");
}

#[test]
fn all_ten_translational_classes_are_distinct_and_reached() {
    let names = [
        "none",
        "face on face",
        "floor and wall",
        "three-face corner",
        "between two parallel walls",
        "slot with bottom",
        "slot with bottom and end wall",
        "square peg in a through hole",
        "square peg in a blind hole",
        "fully enclosed",
    ];
    let sets = reference_sets();
    let mut classes: Vec<Triple> = names
        .iter()
        .map(|name| {
            let (_, contacts, _) = sets.iter().find(|(n, _, _)| n == name).unwrap();
            indices_of(contacts, &[]).translation
        })
        .collect();
    classes.sort_by_key(|t| (t.maintaining, t.detaching, t.constraining));
    classes.dedup();
    assert_eq!(classes.len(), 10);
    assert!(classes
        .iter()
        .all(|t| t.maintaining + t.detaching + t.constraining == 3));
}

// The recording's T-peg in its U-slot.
#[test]
fn t_peg_seated() {
    expect("T-peg seated");
}
#[test]
fn t_peg_upright_part_way_down() {
    expect("T-peg part-way down");
}
#[test]
fn two_non_parallel_line_contacts() {
    expect("two line contacts");
}

// Singular groups. Regular rows give m/d/c; A* = regular + all alternative rows gives
// t_r = rank N*, r_r = rank A* − t_r, and s = restricted − (d + c).

/// A held vertex on an environment convex edge (faces with normals +z and +x), nothing else:
/// no regular rows, so t(3,0,0) r(3,0,0) and d + c = 0. N* = {z, x} has rank 2; A* is the two
/// rows (n, p×n), independent, rank 2: t_r = 2, r_r = 0, s = (2, 0).
#[test]
fn vertex_on_a_convex_edge() {
    let groups = [group(
        [30.0, 10.0, 5.0],
        &[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
    )];
    let got = indices_of(&[], &groups);
    assert_eq!(
        got.to_string(),
        "t(3,0,0) r(3,0,0) restricted(2,0) singular(2,0)"
    );
}

/// A held vertex on an environment convex vertex (a box corner: faces +x, +y, +z; the held
/// corner's negated face normals are the same three): N* rank 3, A* three rows, rank 3:
/// t_r = 3, r_r = 0, s = (3, 0).
#[test]
fn vertex_on_a_vertex() {
    let normals = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let groups = [group([12.0, -7.0, 40.0], &normals)];
    let got = indices_of(&[], &groups);
    assert_eq!(
        got.to_string(),
        "t(3,0,0) r(3,0,0) restricted(3,0) singular(3,0)"
    );
}

/// A held vertical edge along an environment convex vertical edge (faces +x, +y): its two
/// endpoints, at z = 0 and z = 40, are each a vertex on the edge. Rows (n, p×n) with p = (0,0,h):
/// (x; 0,h,0), (y; −h,0,0) for h = 0, 40: rank 4, N* = {x, y} rank 2: t_r = 2, r_r = 2, s = (2, 2).
#[test]
fn edge_along_a_convex_edge() {
    let normals = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let groups = [
        group([0.0, 0.0, 0.0], &normals),
        group([0.0, 0.0, 40.0], &normals),
    ];
    let got = indices_of(&[], &groups);
    assert_eq!(
        got.to_string(),
        "t(3,0,0) r(3,0,0) restricted(2,2) singular(2,2)"
    );
}

/// A block flat on the floor (face on face: t(2,1,0) r(1,2,0), d + c = (1, 2)) whose vertical
/// edge at (40, 40, 0..40) leans on a post's convex vertical edge (faces with normals
/// (−1,0,0) and (0,−1,0)). The floor rows span exactly {vz, ωx, ωy}; modulo those, each
/// alternative row reduces to (n_x, n_y; ωz: p_x n_y − p_y n_x), the same at both heights, so
/// the 4 alternatives add rank 2: rank A* = 5; N* = {z, −x, −y} has rank 3. t_r = 3,
/// r_r = 5 − 3 = 2: s = (3 − 1, 2 − 2) = (2, 0).
#[test]
fn block_on_the_floor_against_a_post_edge() {
    let normals = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]];
    let groups = [
        group([40.0, 40.0, 0.0], &normals),
        group([40.0, 40.0, 40.0], &normals),
    ];
    let got = indices_of(&floor(), &groups);
    assert_eq!(
        got.to_string(),
        "t(2,1,0) r(1,2,0) restricted(3,2) singular(2,0)"
    );
}

/// Alternatives that add nothing new leave the counts as without the group.
#[test]
fn redundant_singular_group_adds_nothing() {
    let groups = [group([20.0, 20.0, 0.0], &[[0.0, 0.0, 1.0]])];
    let got = indices_of(&floor(), &groups);
    assert_eq!(got, indices_of(&floor(), &[]));
    assert_eq!(got.singular, [0, 0]);
}

#[test]
fn a_group_without_alternatives_is_no_constraint() {
    let groups = [SingularGroup {
        alternatives: vec![],
    }];
    assert_eq!(indices_of(&floor(), &groups), indices_of(&floor(), &[]));
}

// Bad input.

#[test]
fn non_finite_points_and_normals_are_rejected() {
    let mut bad_point = floor();
    bad_point[2].point.y = f64::NAN;
    assert_eq!(
        analyze(&bad_point, &[]),
        Err(DofError::NonFinite {
            at: ContactRef::Regular { index: 2 }
        })
    );
    let groups = [group(
        [0.0, 0.0, 0.0],
        &[[1.0, 0.0, 0.0], [0.0, f64::INFINITY, 0.0]],
    )];
    assert_eq!(
        analyze(&floor(), &groups),
        Err(DofError::NonFinite {
            at: ContactRef::Alternative {
                group: 0,
                alternative: 1
            }
        })
    );
    // `PointContact::new` with a zero direction normalises to NaN, which is caught.
    let zero = PointContact::new(Point::origin(), Vector::zeros());
    assert!(matches!(
        analyze(&[zero], &[]),
        Err(DofError::NonFinite { .. })
    ));
    assert!(matches!(
        motion_spaces(&[zero]),
        Err(DofError::NonFinite { .. })
    ));
}

#[test]
fn zero_normals_are_rejected() {
    let zero = PointContact {
        point: Point::new(1.0, 2.0, 3.0),
        normal: na::Unit::new_unchecked(Vector::zeros()),
    };
    let err = analyze(&[contact([0.0; 3], [0.0, 0.0, 1.0]), zero], &[]).unwrap_err();
    assert_eq!(
        err,
        DofError::ZeroNormal {
            at: ContactRef::Regular { index: 1 },
            norm: 0.0
        }
    );
    let diagnostic: &dyn miette::Diagnostic = &err;
    assert!(diagnostic.help().is_some());
    assert_eq!(
        err.to_string(),
        "regular contact 1 has a zero normal (length 0e0)"
    );
}

#[test]
fn unnormalised_unit_normals_are_renormalised() {
    let long = PointContact {
        point: Point::new(30.0, -20.0, 0.0),
        normal: na::Unit::new_unchecked(Vector::new(0.0, 0.0, 5.0)),
    };
    assert_eq!(
        indices_of(&[long], &[]),
        indices_of(&super::fixtures::one_vertex_on_a_face(), &[])
    );
}

#[test]
fn solver_errors_are_diagnostics_with_help() {
    let err = DofError::Solver {
        status: "MaxIterations".into(),
        rows: 12,
    };
    let diagnostic: &dyn miette::Diagnostic = &err;
    assert!(diagnostic.help().is_some());
    assert_eq!(
        err.to_string(),
        "the cone LP over 12 constraint rows failed: solver status MaxIterations"
    );
}

// Motion spaces.

fn environment_rows(contacts: &[PointContact]) -> Vec<na::Vector6<f64>> {
    contacts
        .iter()
        .map(|c| {
            let n = c.normal.into_inner();
            let m = c.point.coords.cross(&n);
            na::Vector6::new(n.x, n.y, n.z, m.x, m.y, m.z)
        })
        .collect()
}

/// Bases are orthonormal in the environment frame and every basis twist keeps every contact.
fn check_bases(
    contacts: &[PointContact],
    twist_dim: usize,
    translation_dim: usize,
) -> MotionSpaces {
    let spaces = motion_spaces(contacts).unwrap();
    assert_eq!(spaces.twists.len(), twist_dim);
    assert_eq!(spaces.translations.len(), translation_dim);
    let twists: Vec<_> = spaces.twists.iter().map(|t| t.to_vector()).collect();
    for (i, a) in twists.iter().enumerate() {
        for (j, b) in twists.iter().enumerate() {
            let expected = if i == j { 1.0 } else { 0.0 };
            assert!((a.dot(b) - expected).abs() < 1e-9, "twists {i},{j}");
        }
    }
    for (i, a) in spaces.translations.iter().enumerate() {
        for (j, b) in spaces.translations.iter().enumerate() {
            let expected = if i == j { 1.0 } else { 0.0 };
            assert!((a.dot(b) - expected).abs() < 1e-12, "translations {i},{j}");
        }
    }
    let rows = environment_rows(contacts);
    for t in &twists {
        for row in &rows {
            // |row| ≤ 1 + |p|, |p| ≤ ~100 mm here.
            assert!(row.dot(t).abs() < 1e-9 * row.norm(), "row {row} twist {t}");
        }
        assert!(spaces.is_maintaining_twist(&Twist::new(
            t.fixed_rows::<3>(0).into(),
            t.fixed_rows::<3>(3).into()
        )));
    }
    for v in &spaces.translations {
        assert!(spaces.is_maintaining_translation(v));
    }
    spaces
}

#[test]
fn t_peg_seated_keeps_only_sliding_along_z() {
    let spaces = check_bases(&super::fixtures::t_peg_seated(), 1, 1);
    let z = Vector::z();
    assert!(spaces.is_maintaining_translation(&z));
    assert!(spaces.is_maintaining_translation(&(-3.0 * z)));
    assert!(!spaces.is_maintaining_translation(&Vector::x()));
    assert!(!spaces.is_maintaining_translation(&Vector::y()));
    assert!(!spaces.is_maintaining_translation(&(z + 1e-3 * Vector::y())));
    assert!(spaces.is_maintaining_twist(&Twist::new(z, Vector::zeros())));
    assert!(!spaces.is_maintaining_twist(&Twist::new(Vector::zeros(), Vector::x())));
    assert!(spaces.is_maintaining_translation(&Vector::zeros()));
    assert!(!spaces.is_maintaining_translation(&Vector::new(f64::NAN, 0.0, 0.0)));
}

#[test]
fn face_on_a_raised_table_keeps_planar_motions() {
    // A face at height z = 50 mm, far from the origin in x: the maintaining twists are the
    // planar ones (vx, vy, ωz about any vertical axis).
    let contacts = face(2, 50.0, [200.0, 300.0], [240.0, 340.0], [0.0, 0.0, 1.0]);
    let spaces = check_bases(&contacts, 3, 2);
    // Spinning about the vertical axis through (100, 0, ·): v = −ω × q.
    let omega = Vector::z();
    let q = Vector::new(100.0, 0.0, 0.0);
    assert!(spaces.is_maintaining_twist(&Twist::new(-omega.cross(&q), omega)));
    // Tilting about the x axis through (0, 0, 50): v = −ω × (0, 0, 50) lifts the corners.
    let tilt = Vector::x();
    let tilt_v = -tilt.cross(&Vector::new(0.0, 0.0, 50.0));
    assert!(!spaces.is_maintaining_twist(&Twist::new(tilt_v, tilt)));
    assert!(!spaces.is_maintaining_translation(&Vector::z()));
    assert!(spaces.is_maintaining_translation(&Vector::new(1.0, -2.0, 0.0)));
}

#[test]
fn no_contacts_keep_everything() {
    let spaces = check_bases(&[], 6, 3);
    assert!(spaces.is_maintaining_twist(&Twist::new(Vector::new(1.0, 2.0, 3.0), Vector::x())));
}

#[test]
fn dimensions_match_the_indices() {
    for (name, contacts, _) in reference_sets() {
        let indices = indices_of(&contacts, &[]);
        let spaces = motion_spaces(&contacts).unwrap();
        assert_eq!(
            spaces.translations.len(),
            indices.translation.maintaining,
            "{name}"
        );
        // dim null(A) = 6 − rank A = m_r + m_t.
        assert_eq!(
            spaces.twists.len(),
            indices.rotation.maintaining + indices.translation.maintaining,
            "{name}"
        );
    }
}
