//! The DOF analysis through the public API, as the contact and recognition stages use it.

use apo::dof::{
    analyze, motion_spaces, DofError, DofIndices, PointContact, SingularGroup, Triple, Twist,
};
use apo::geom::{na, Point, Vector};

fn corners(y: f64, x: [f64; 2], n: Vector) -> Vec<PointContact> {
    let mut out = Vec::new();
    for px in x {
        for pz in [-17.5, 17.5] {
            out.push(PointContact {
                point: Point::new(px, y, pz),
                normal: na::Unit::new_normalize(n),
            });
        }
    }
    out
}

/// The recording's T-peg seated in its U-slot, built as `contact` builds it (struct literals).
fn seated() -> Vec<PointContact> {
    let mut contacts = corners(-35.0, [-17.5, 17.5], Vector::y());
    for (x, n) in [(-17.5, Vector::x()), (17.5, -Vector::x())] {
        for y in [-35.0, 35.0] {
            for z in [-17.5, 17.5] {
                contacts.push(PointContact {
                    point: Point::new(x, y, z),
                    normal: na::Unit::new_normalize(n),
                });
            }
        }
    }
    contacts.extend(corners(35.0, [-35.0, -17.5], Vector::y()));
    contacts.extend(corners(35.0, [17.5, 35.0], Vector::y()));
    contacts
}

#[test]
fn seated_t_peg_through_the_public_api() {
    let indices = analyze(&seated(), &[]).expect("analysis");
    assert_eq!(
        Some((indices.translation, indices.rotation)),
        DofIndices::parse_notation("t(1,1,1) r(0,1,2)")
    );
    assert_eq!(indices.translation, Triple::new(1, 1, 1));
    assert_eq!(indices.to_string(), "t(1,1,1) r(0,1,2) restricted(2,3)");
    let json = serde_json::to_string(&indices).expect("serialises");
    assert!(json.contains("\"restricted\":[2,3]"), "{json}");

    let spaces = motion_spaces(&seated()).expect("motion spaces");
    assert!(spaces.is_maintaining_translation(&Vector::z()));
    assert!(!spaces.is_maintaining_translation(&Vector::y()));
    assert!(spaces.is_maintaining_twist(&Twist::new(-2.0 * Vector::z(), Vector::zeros())));
    assert_eq!(spaces.twists.len(), 1);
}

#[test]
fn singular_group_through_the_public_api() {
    let edge = SingularGroup {
        alternatives: vec![
            PointContact::new(Point::new(0.0, 0.0, 0.0), Vector::z()),
            PointContact::new(Point::new(0.0, 0.0, 0.0), Vector::x()),
        ],
    };
    let indices = analyze(&[], &[edge]).expect("analysis");
    assert_eq!(indices.singular, [2, 0]);
    assert_eq!(
        indices.to_string(),
        "t(3,0,0) r(3,0,0) restricted(2,0) singular(2,0)"
    );
}

#[test]
fn bad_input_is_a_diagnostic() {
    let bad = PointContact::new(Point::new(f64::INFINITY, 0.0, 0.0), Vector::z());
    let err = analyze(&[bad], &[]).unwrap_err();
    assert!(matches!(err, DofError::NonFinite { .. }));
    let report = miette::Report::new(err);
    assert!(report.help().is_some());
    assert_eq!(
        "t(1,1,1) r(0,2,2)"
            .parse::<DofIndices>()
            .unwrap_err()
            .reason,
        "a triple must sum to 3"
    );
}
