//! The shipped synthetic examples: the files under examples/ are what the generator writes, and
//! the true motions pass through the contact states they are meant to show.

use std::path::Path;

use apo::analysis::Analyzer;
use apo::contact::ContactSettings;
use apo::geom::Polyhedron;
use apo::synth::{synthetic, EXAMPLES};

#[test]
fn the_shipped_example_files_are_the_generators_output() {
    for name in EXAMPLES {
        let dir = std::env::temp_dir().join(format!("apo-synth-{}-{name}", std::process::id()));
        let demo = synthetic(name).expect("example");
        demo.write_scene(&dir, demo.noise, 7).expect("write");
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples")
            .join(name);
        for entry in std::fs::read_dir(&dir).expect("generated files") {
            let file = entry.expect("entry").file_name();
            let generated = std::fs::read_to_string(dir.join(&file)).expect("read");
            let committed = std::fs::read_to_string(shipped.join(&file)).unwrap_or_else(|_| {
                panic!("examples/{name}/{} is missing", file.to_string_lossy())
            });
            assert!(
                generated == committed,
                "examples/{name}/{} differs from `apo example {name}`",
                file.to_string_lossy()
            );
        }
    }
}

/// The indices of the true (noise-free) pose at the given frames (numbered from 1).
fn indices_at(name: &str, frames: &[usize]) -> Vec<String> {
    let demo = synthetic(name).expect("example");
    let held = Polyhedron::from_mesh(&demo.held).expect("held");
    let environment = Polyhedron::from_mesh(&demo.environment).expect("environment");
    let mut analyzer = Analyzer::new(held, environment, ContactSettings::new(demo.tolerance));
    frames
        .iter()
        .map(|&f| {
            let indices = analyzer
                .analyze(&demo.truth[f - 1])
                .expect("analysis")
                .indices;
            let (t, r) = (indices.translation, indices.rotation);
            format!(
                "t({},{},{}) r({},{},{})",
                t.maintaining,
                t.detaching,
                t.constraining,
                r.maintaining,
                r.detaching,
                r.constraining
            )
        })
        .collect()
}

#[test]
fn the_t_slot_motion_lands_slides_drops_and_seats() {
    assert_eq!(
        indices_at("t-slot", &[1, 11, 20, 31, 45, 55]),
        [
            "t(3,0,0) r(3,0,0)", // free
            "t(2,1,0) r(1,2,0)", // stem bottom flat on the tower's top
            "t(2,1,0) r(1,2,0)", // sliding along it
            "t(2,0,1) r(1,0,2)", // in the slot, between its walls
            "t(2,0,1) r(1,0,2)",
            "t(1,1,1) r(0,1,2)", // seated
        ]
    );
}

#[test]
fn the_box_is_set_down_then_pushed_into_a_wall_and_into_the_corner() {
    assert_eq!(
        indices_at("box-corner", &[1, 13, 20, 28, 35, 43, 48]),
        [
            "t(3,0,0) r(3,0,0)", // free
            "t(2,1,0) r(1,2,0)", // on the floor
            "t(2,1,0) r(1,2,0)",
            "t(1,2,0) r(0,3,0)", // floor and wall
            "t(1,2,0) r(0,3,0)",
            "t(0,3,0) r(0,3,0)", // the corner
            "t(0,3,0) r(0,3,0)",
        ]
    );
}

#[test]
fn the_square_peg_is_tilted_slid_dropped_turned_upright_and_pushed_down() {
    assert_eq!(
        indices_at("square-peg", &[1, 15, 21, 27, 33, 36, 43, 48, 60]),
        [
            "t(3,0,0) r(3,0,0)", // free
            "t(2,1,0) r(2,1,0)", // lowest edge on the block's top
            "t(3,0,0) r(3,0,0)", // that edge on the near rim (singular, corners inside the rim edge)
            "t(2,1,0) r(2,1,0)", // trailing face sliding down the near rim
            "t(1,2,0) r(1,2,0)", // two-point: near rim and far bottom edge on the far wall
            "t(1,2,0) r(1,2,0)", // lifting: the rim 1 mm off, within the 2.5 mm tolerance
            "t(2,1,0) r(2,1,0)", // turning about the far bottom edge, the rim left behind
            "t(2,1,0) r(1,2,0)", // upright, leading face flat on the far wall
            "t(1,2,0) r(0,3,0)", // on the floor against the far wall
        ]
    );
}

#[test]
fn the_tight_square_peg_goes_through_the_wide_ones_states_with_a_quarter_millimetre_to_spare() {
    assert_eq!(
        indices_at("tight-square-peg", &[1, 15, 21, 27, 33, 41, 47, 58, 68]),
        [
            "t(3,0,0) r(3,0,0)", // free
            "t(2,1,0) r(2,1,0)", // lowest edge on the block's top
            "t(3,0,0) r(3,0,0)", // that edge on the near rim (singular, corners 0.25 mm inside)
            "t(2,1,0) r(2,1,0)", // trailing face sliding down the near rim
            "t(1,2,0) r(1,2,0)", // two-point: near rim and far bottom edge on the far wall
            "t(2,1,0) r(2,1,0)", // lifted 1.5 mm: the rim 0.2 mm off, outside the 0.1 mm
            "t(2,1,0) r(2,1,0)", // turning about the far bottom edge
            "t(2,1,0) r(1,2,0)", // upright, leading face flat on the far wall, 0.5 mm from the near one
            "t(1,2,0) r(0,3,0)", // on the floor against the far wall
        ]
    );
}
