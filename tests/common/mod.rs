//! A hand-written contact world for the checker tests: a 10 mm square peg and a block with a
//! 10 mm square blind hole at the origin (top face z = 0, hole bottom z = -20). Facts are
//! written out per pose, as the contact analysis would give them (docs/dof.md's reference rows).
#![allow(dead_code)]

use apo::check::{
    ContactFact, ContactKind, DofIndices, FactTable, GeometryFailure, GeometrySource, SceneInfo,
    StateFacts, StateGeometry,
};
use apo::geom::{na, Point, Pose, Vector};

pub fn pose(x: f64, y: f64, z: f64, rx_deg: f64, ry_deg: f64, rz_deg: f64) -> Pose {
    Pose::from_parts(
        na::Translation3::new(x, y, z),
        na::UnitQuaternion::from_scaled_axis(Vector::new(
            rx_deg.to_radians(),
            ry_deg.to_radians(),
            rz_deg.to_radians(),
        )),
    )
}

pub fn indices(
    t: [usize; 3],
    r: [usize; 3],
    restricted: [usize; 2],
    singular: [usize; 2],
) -> DofIndices {
    DofIndices::new(t, r, restricted, singular)
}

pub fn contact(
    held: &str,
    env: &str,
    p: [f64; 3],
    n: [f64; 3],
    group: Option<usize>,
) -> ContactFact {
    ContactFact {
        point: Point::new(p[0], p[1], p[2]),
        normal: na::Unit::new_normalize(Vector::new(n[0], n[1], n[2])),
        group,
        features: (held.to_string(), env.to_string()),
        kind: ContactKind::VF,
        gap: 0.0,
    }
}

/// Free above the block: `state free = pose [0, 0, 50] mm`.
pub fn free() -> StateFacts {
    StateFacts {
        indices: indices([3, 0, 0], [3, 0, 0], [0, 0], [0, 0]),
        contacts: vec![],
    }
}

/// The peg's bottom face on the block's top, beside the hole: `pose [30, 0, 0] mm`.
pub fn on_top() -> StateFacts {
    let z = [0.0, 0.0, 1.0];
    StateFacts {
        indices: indices([2, 1, 0], [1, 2, 0], [1, 2], [0, 0]),
        contacts: vec![
            contact("v1", "top", [25.0, -5.0, 0.0], z, None),
            contact("v2", "top", [25.0, 5.0, 0.0], z, None),
            contact("v3", "top", [35.0, -5.0, 0.0], z, None),
            contact("v4", "top", [35.0, 5.0, 0.0], z, None),
        ],
    }
}

/// Tilted 20° about y, resting on its edge x = 25: `pose [30, 0, 2] mm rot [0, 20, 0] deg`.
pub fn edge_on_top() -> StateFacts {
    let z = [0.0, 0.0, 1.0];
    StateFacts {
        indices: indices([2, 1, 0], [2, 1, 0], [1, 1], [0, 0]),
        contacts: vec![
            contact("v1", "top", [25.0, -5.0, 0.0], z, None),
            contact("v2", "top", [25.0, 5.0, 0.0], z, None),
        ],
    }
}

/// Slid to the rim: the peg's edge x = 5 on the hole's edge x = 5 (singular):
/// `pose [10, 0, 0] mm`.
pub fn at_rim() -> StateFacts {
    let z = [0.0, 0.0, 1.0];
    StateFacts {
        indices: indices([2, 1, 0], [1, 2, 0], [2, 2], [1, 0]),
        contacts: vec![
            contact("v3", "top", [15.0, -5.0, 0.0], z, None),
            contact("v4", "top", [15.0, 5.0, 0.0], z, None),
            contact("v1", "rim", [5.0, -5.0, 0.0], z, Some(0)),
            contact("v1", "wall", [5.0, -5.0, 0.0], [-1.0, 0.0, 0.0], Some(0)),
            contact("v2", "rim", [5.0, 5.0, 0.0], z, Some(1)),
            contact("v2", "wall", [5.0, 5.0, 0.0], [-1.0, 0.0, 0.0], Some(1)),
        ],
    }
}

/// In the hole, touching all four walls: `pose [0, 0, -5] mm` (a square peg in a hole).
pub fn in_hole() -> StateFacts {
    StateFacts {
        indices: indices([1, 0, 2], [0, 0, 3], [2, 3], [0, 0]),
        contacts: vec![
            contact("f1", "wall+x", [5.0, 0.0, -5.0], [-1.0, 0.0, 0.0], None),
            contact("f2", "wall-x", [-5.0, 0.0, -5.0], [1.0, 0.0, 0.0], None),
            contact("f3", "wall+y", [0.0, 5.0, -5.0], [0.0, -1.0, 0.0], None),
            contact("f4", "wall-y", [0.0, -5.0, -5.0], [0.0, 1.0, 0.0], None),
        ],
    }
}

/// At the bottom of the blind hole: `pose [0, 0, -20] mm`.
pub fn seated() -> StateFacts {
    let mut contacts = in_hole().contacts;
    contacts.push(contact(
        "bottom",
        "floor",
        [0.0, 0.0, -20.0],
        [0.0, 0.0, 1.0],
        None,
    ));
    StateFacts {
        indices: indices([0, 1, 2], [0, 0, 3], [3, 3], [0, 0]),
        contacts,
    }
}

pub fn world() -> FactTable {
    FactTable::new()
        .with(pose(0.0, 0.0, 50.0, 0.0, 0.0, 0.0), free())
        .with(pose(30.0, 0.0, 0.0, 0.0, 0.0, 0.0), on_top())
        .with(pose(30.0, 0.0, 2.0, 0.0, 20.0, 0.0), edge_on_top())
        .with(pose(10.0, 0.0, 0.0, 0.0, 0.0, 0.0), at_rim())
        .with(pose(0.0, 0.0, -5.0, 0.0, 0.0, 0.0), in_hole())
        .with(pose(0.0, 0.0, -20.0, 0.0, 0.0, 0.0), seated())
}

/// Opens [`world`] for any scene.
pub struct WorldSource;

impl GeometrySource for WorldSource {
    fn open(&mut self, _scene: &SceneInfo) -> Result<Box<dyn StateGeometry>, GeometryFailure> {
        Ok(Box::new(world()))
    }
}
