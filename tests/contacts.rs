//! Contact detection on code-made polyhedra: kinds, features, normals, gaps, pruning and
//! singular groups.

use apo::contact::{detect, ContactKind, ContactSettings, SingularKind};
use apo::geom::{na, shapes, Polyhedron, Pose};

fn cube() -> Polyhedron {
    Polyhedron::from_mesh(&shapes::cuboid([-1.0; 3], [1.0; 3])).expect("cube")
}

fn table() -> Polyhedron {
    Polyhedron::from_mesh(&shapes::cuboid([-5.0, -5.0, -1.0], [5.0, 5.0, 0.0])).expect("table")
}

fn kinds(set: &apo::contact::ContactSet) -> Vec<ContactKind> {
    let mut k: Vec<_> = set.contacts.iter().map(|c| c.kind).collect();
    k.sort_unstable();
    k
}

#[test]
fn cube_resting_on_a_table_touches_at_its_four_bottom_corners() {
    let set = detect(
        &cube(),
        &table(),
        &Pose::translation(0.0, 0.0, 1.0),
        &ContactSettings::new(0.1),
    );
    assert_eq!(kinds(&set), vec![ContactKind::VF; 4]);
    for c in &set.contacts {
        assert!((c.normal.into_inner() - na::Vector3::z()).norm() < 1e-12);
        assert!(c.gap.abs() < 1e-12);
        assert!((c.point.z).abs() < 1e-12 && c.point.x.abs() == 1.0 && c.point.y.abs() == 1.0);
        assert_eq!(c.group, None);
    }
    assert!(set.groups.is_empty());
}

#[test]
fn gaps_within_the_tolerance_count_and_beyond_do_not() {
    let settings = ContactSettings::new(0.1);
    let near = detect(
        &cube(),
        &table(),
        &Pose::translation(0.0, 0.0, 1.05),
        &settings,
    );
    assert_eq!(near.contacts.len(), 4);
    assert!(near.contacts.iter().all(|c| (c.gap - 0.05).abs() < 1e-12));
    let sunk = detect(
        &cube(),
        &table(),
        &Pose::translation(0.0, 0.0, 0.95),
        &settings,
    );
    assert!(sunk.contacts.iter().all(|c| (c.gap + 0.05).abs() < 1e-12));
    let far = detect(
        &cube(),
        &table(),
        &Pose::translation(0.0, 0.0, 1.2),
        &settings,
    );
    assert!(far.contacts.is_empty());
}

#[test]
fn a_small_cube_on_a_big_one_seen_from_below_gives_face_vertex_contacts() {
    // The big cube is held, upside down on top of the small one: the small one's top corners
    // lie inside the big cube's bottom face.
    let big = Polyhedron::from_mesh(&shapes::cuboid([-3.0; 3], [3.0; 3])).expect("big");
    let set = detect(
        &big,
        &cube(),
        &Pose::translation(0.0, 0.0, 4.0),
        &ContactSettings::new(0.1),
    );
    assert_eq!(kinds(&set), vec![ContactKind::FV; 4]);
    assert!(set.contacts.iter().all(|c| c.normal.z > 0.999_999));
}

#[test]
fn crossing_edges_give_an_edge_edge_contact() {
    // A cube turned 45° about x lies with an edge along x across the top edge (along y) of a
    // block whose top is at z = 0 and that ends at x = 0.
    let block =
        Polyhedron::from_mesh(&shapes::cuboid([-5.0, -5.0, -1.0], [0.0, 5.0, 0.0])).expect("block");
    let pose = Pose::from_parts(
        na::Translation3::new(0.0, 0.0, 2f64.sqrt()),
        na::UnitQuaternion::from_axis_angle(&na::Vector3::x_axis(), 45f64.to_radians()),
    );
    let set = detect(&cube(), &block, &pose, &ContactSettings::new(0.01));
    // One end of the cube's bottom edge is on the block's top face, its middle crosses the
    // block's edge.
    assert_eq!(kinds(&set), vec![ContactKind::VF, ContactKind::EE]);
    let ee = set
        .contacts
        .iter()
        .find(|c| c.kind == ContactKind::EE)
        .expect("EE");
    assert!((ee.point - na::Point3::new(0.0, 0.0, 0.0)).norm() < 1e-9);
    assert!((ee.normal.into_inner() - na::Vector3::z()).norm() < 1e-9);
}

#[test]
fn a_vertex_whose_edge_points_into_the_face_is_pruned() {
    // A cube turned 30° about y with its lowest edge on the table: that edge's two vertices.
    let lift = 30f64.to_radians().cos() + 30f64.to_radians().sin();
    let tilted = |z: f64| {
        Pose::from_parts(
            na::Translation3::new(0.0, 0.0, z),
            na::UnitQuaternion::from_axis_angle(&na::Vector3::y_axis(), 30f64.to_radians()),
        )
    };
    let set = detect(
        &cube(),
        &table(),
        &tilted(lift),
        &ContactSettings::new(0.01),
    );
    assert_eq!(kinds(&set), vec![ContactKind::VF; 2]);
    // Sunk 1.2 into the table: the lowest edge is beyond the tolerance of 0.6, and the vertices
    // within it (0.2 below and 0.53 above the top) each have an edge running down into the
    // table, so none of them is a contact.
    let set = detect(
        &cube(),
        &table(),
        &tilted(lift - 1.2),
        &ContactSettings::new(0.6),
    );
    assert!(set.contacts.is_empty(), "{set:?}");
}

#[test]
fn a_cube_flush_on_a_block_of_the_same_size_is_not_singular() {
    let block =
        Polyhedron::from_mesh(&shapes::cuboid([-1.0, -1.0, -2.0], [1.0, 1.0, 0.0])).expect("block");
    let set = detect(
        &cube(),
        &block,
        &Pose::translation(0.0, 0.0, 1.0),
        &ContactSettings::new(0.01),
    );
    assert!(set.groups.is_empty(), "{:?}", set.groups);
    assert!(set.contacts.iter().all(|c| c.normal.z > 0.999_999));
    assert!(!set.contacts.is_empty());
}

#[test]
fn a_vertex_on_a_convex_edge_is_a_singular_group() {
    // The cube turned so that a corner points down, that corner on the table's edge.
    let rotation = na::UnitQuaternion::rotation_between(
        &na::Vector3::new(-1.0, -1.0, -1.0),
        &na::Vector3::new(0.0, 0.0, -1.0),
    )
    .expect("rotation");
    let pose = Pose::from_parts(na::Translation3::new(5.0, 0.0, 3f64.sqrt()), rotation);
    let set = detect(&cube(), &table(), &pose, &ContactSettings::new(0.01));
    assert_eq!(set.groups.len(), 1, "{set:?}");
    assert_eq!(set.groups[0].kind, SingularKind::VertexEdge);
    // Alternatives: the top face, and the planes through the table's edge and each held edge
    // at the corner that separate the bodies.
    let alternatives: Vec<_> = set.alternatives(0).collect();
    assert!(alternatives.len() >= 2);
    assert!(alternatives.iter().any(|c| c.normal.z > 0.999_999));
    assert!(alternatives.iter().any(|c| c.normal.z < 0.99));
    assert!(
        alternatives.iter().all(|c| c.normal.y.abs() < 1e-9),
        "normals ⊥ the edge"
    );
    assert_eq!(set.regular().count(), 0);
}

#[test]
fn a_corner_on_a_corner_is_a_vertex_vertex_group() {
    let rotation = na::UnitQuaternion::rotation_between(
        &na::Vector3::new(-1.0, -1.0, -1.0),
        &na::Vector3::new(0.0, 0.0, -1.0),
    )
    .expect("rotation");
    let pose = Pose::from_parts(na::Translation3::new(5.0, 5.0, 3f64.sqrt()), rotation);
    let set = detect(&cube(), &table(), &pose, &ContactSettings::new(0.01));
    assert_eq!(set.groups.len(), 1, "{set:?}");
    assert_eq!(set.groups[0].kind, SingularKind::VertexVertex);
}

#[test]
fn a_tilted_peg_bottom_on_the_rim_of_a_zero_clearance_hole_touches_at_both_rim_corners() {
    // A 20 mm square hole in a block (top z = 0); a 20 mm square peg tilted 20° about y lies
    // with its bottom face on the hole's rim edge x = 10, its side faces flush with the hole's
    // walls y = ±10. The rim's corners sit on the bottom face's boundary, and the rim edges
    // along x at y = ±10 run along the peg's side faces: they touch, they do not penetrate.
    let w = [-40.0, -10.0, 10.0, 40.0];
    let block = Polyhedron::from_mesh(&shapes::rectilinear(
        &w,
        &w,
        &[-30.0, -20.0, 0.0],
        |i, j, k| k == 0 || !(i == 1 && j == 1),
    ))
    .expect("block");
    let peg = Polyhedron::from_mesh(&shapes::cuboid([-10.0, -10.0, 0.0], [10.0, 10.0, 40.0]))
        .expect("peg");
    let tilt = -20f64.to_radians();
    let rotation = na::UnitQuaternion::from_axis_angle(&na::Vector3::y_axis(), tilt);
    // The rim at peg frame x = 5 on the bottom face.
    let pose = Pose::from_parts(
        na::Translation3::new(10.0 - 5.0 * tilt.cos(), 0.0, 5.0 * tilt.sin()),
        rotation,
    );
    let set = detect(&peg, &block, &pose, &ContactSettings::new(0.5));
    let bottom_normal = -(rotation * na::Vector3::z());
    let on_rim: Vec<_> = set
        .regular()
        .filter(|c| c.kind == ContactKind::FV && c.normal.dot(&-bottom_normal) > 0.999_999)
        .map(|c| [c.point.x, c.point.y, c.point.z])
        .collect();
    assert_eq!(on_rim.len(), 2, "{set:?}");
    for p in &on_rim {
        assert!(
            (p[0] - 10.0).abs() < 1e-9 && (p[1].abs() - 10.0).abs() < 1e-9 && p[2].abs() < 1e-9
        );
    }
    assert!(set.groups.is_empty(), "{:?}", set.groups);
}

#[test]
fn a_corner_on_a_holes_rim_corner_is_a_singular_group_of_the_saddle() {
    // A 20.5 mm square hole (rim corners at x, y = ±10.25, z = 0: each a saddle, where two
    // convex rim edges meet the concave edge between two walls); a 20 mm square peg tilted 8°
    // about y with its lowest edge on the rim edge x = 10.25, moved 0.25 mm in y so that its
    // corner lies on the rim corner (10.25, 10.25, 0).
    let w = [-40.0, -10.25, 10.25, 40.0];
    let block = Polyhedron::from_mesh(&shapes::rectilinear(
        &w,
        &w,
        &[-40.0, -30.0, 0.0],
        |i, j, k| k == 0 || !(i == 1 && j == 1),
    ))
    .expect("block");
    let peg = Polyhedron::from_mesh(&shapes::cuboid([-10.0, -10.0, 0.0], [10.0, 10.0, 40.0]))
        .expect("peg");
    let tilt = 8f64.to_radians();
    let pose = Pose::from_parts(
        na::Translation3::new(10.25 - 10.0 * tilt.cos(), 0.25, 10.0 * tilt.sin()),
        na::UnitQuaternion::from_axis_angle(&na::Vector3::y_axis(), tilt),
    );
    let set = detect(&peg, &block, &pose, &ContactSettings::new(0.5));
    let at_corner: Vec<_> = set
        .groups
        .iter()
        .enumerate()
        .filter(|(_, g)| (g.point - na::Point3::new(10.25, 10.25, 0.0)).norm() < 0.06)
        .collect();
    assert_eq!(at_corner.len(), 1, "{:?}", set.groups);
    let (group, corner) = at_corner[0];
    assert_eq!(corner.kind, SingularKind::VertexVertex);
    // Its alternatives: the block's top face, and the planes through the corner's held edges
    // and the two convex rim edges; none through the concave wall edge, none into a wall.
    let alternatives: Vec<_> = set.alternatives(group).collect();
    assert!(alternatives.len() >= 2, "{alternatives:?}");
    assert!(
        alternatives.iter().any(|c| c.normal.z > 0.999_999),
        "{alternatives:?}"
    );
    assert!(
        alternatives.iter().any(|c| c.kind == ContactKind::EE),
        "{alternatives:?}"
    );
    assert!(
        alternatives.iter().all(|c| c.normal.z > -1e-9),
        "{alternatives:?}"
    );
    // The other end of the lowest edge, 0.5 mm from the other rim corner, is a vertex on the
    // rim edge: singular too.
    assert!(
        set.groups
            .iter()
            .any(|g| g.kind == SingularKind::VertexEdge),
        "{:?}",
        set.groups
    );
}

#[test]
fn a_pairs_geometry_at_a_pose_is_the_detected_one_on_the_real_recording() {
    // Pose correction evaluates only a pair's own features at each step; detection places the
    // whole held body. Both must give the same numbers, to the last bit.
    let recording = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/apo-viewer/peg_in_hole.pose.list");
    let scene = apo::analysis::Scene::load(&recording, Some(3.5)).expect("recording loads");
    let (held, environment) = (scene.analyzer.held(), scene.analyzer.environment());
    let mut kinds_seen = std::collections::BTreeSet::new();
    for frame in &scene.demonstration.frames {
        let pose = frame.held_in_environment;
        for c in detect(held, environment, &pose, scene.analyzer.settings()).contacts {
            let at = apo::contact::evaluate(held, environment, &pose, c.pair()).expect("geometry");
            assert_eq!((at.point, at.normal, at.gap), (c.point, c.normal, c.gap));
            kinds_seen.insert(c.kind);
        }
    }
    assert_eq!(kinds_seen.len(), 3, "VF, FV and EE all occur");
}
