//! Acceptance on the real recorded peg-in-hole demonstration (../shared/data/apo-viewer/): the
//! models' features and the DOF indices of the scenes the paper's Fig. 19 describes.

use std::path::PathBuf;

use apo::analysis::Scene;
use apo::geom::Polyhedron;

fn data(file: &str) -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer"
    ))
    .join(file)
}

fn model(file: &str) -> Polyhedron {
    let mesh = apo::geom::import::load_mesh(&data(file)).expect("model loads");
    Polyhedron::from_mesh(&mesh).expect("model is a closed solid")
}

fn concave_edges(p: &Polyhedron) -> usize {
    p.edges.iter().filter(|e| !e.convex).count()
}

#[test]
fn the_t_peg_has_16_vertices_10_faces_and_2_concave_edges() {
    let peg = model("peg.step");
    assert_eq!(
        (peg.vertices.len(), peg.faces.len(), concave_edges(&peg)),
        (16, 10, 2)
    );
}

#[test]
fn the_u_block_has_24_vertices_14_faces_and_4_concave_edges() {
    let hole = model("hole.step");
    assert_eq!(
        (hole.vertices.len(), hole.faces.len(), concave_edges(&hole)),
        (24, 14, 4)
    );
}

/// The translational and rotational indices of one scene, analysed with a 3 mm tolerance.
fn indices(scene: &mut Scene, number: usize) -> String {
    let observed = scene
        .frame(number)
        .expect("scene exists")
        .held_in_environment;
    let analysis = scene
        .analyzer
        .analyze(&observed)
        .expect("analysis succeeds");
    let t = analysis.indices.translation;
    let r = analysis.indices.rotation;
    format!(
        "t({},{},{}) r({},{},{})",
        t.maintaining, t.detaching, t.constraining, r.maintaining, r.detaching, r.constraining
    )
}

#[test]
fn scenes_have_the_indices_of_the_papers_figure() {
    let mut scene =
        Scene::load(&data("peg_in_hole.pose.list"), Some(3.0)).expect("recording loads");
    let expected = [
        (5, "t(3,0,0) r(3,0,0)"),
        (15, "t(2,1,0) r(2,1,0)"),
        (21, "t(2,1,0) r(2,1,0)"),
        (25, "t(1,2,0) r(1,2,0)"),
        (35, "t(2,0,1) r(1,0,2)"),
        (40, "t(1,1,1) r(0,1,2)"),
    ];
    let got: Vec<(usize, String)> = expected
        .iter()
        .map(|&(n, _)| (n, indices(&mut scene, n)))
        .collect();
    let want: Vec<(usize, String)> = expected.iter().map(|&(n, s)| (n, s.to_string())).collect();
    assert_eq!(got, want);
}

#[test]
fn corrected_contacts_hold_exactly_and_the_seated_peg_is_upright() {
    let mut scene =
        Scene::load(&data("peg_in_hole.pose.list"), Some(3.0)).expect("recording loads");
    let observed = scene.frame(40).expect("scene 40").held_in_environment;
    let analysis = scene
        .analyzer
        .analyze(&observed)
        .expect("analysis succeeds");
    assert!(analysis
        .contacts
        .contacts
        .iter()
        .all(|c| c.gap.abs() < 3e-3));
    // The observed peg is tilted about 3.5° out of plane; the corrected one stands upright at
    // the bottom of the slot (its frame origin at the hole's, up to the shift along z).
    assert!(observed.rotation.angle().to_degrees() > 2.0);
    assert!(analysis.corrected.rotation.angle() < 1e-6);
    let t = analysis.corrected.translation.vector;
    assert!(t.x.abs() < 1e-6 && t.y.abs() < 1e-6, "{t:?}");
}
