//! The JSON shapes (docs/formats.md) that several outputs share: DOF indices, contacts and poses.

use serde_json::{json, Value};

use crate::contact::ContactSet;
use crate::dof::{DofIndices, Triple};
use crate::geom::Pose;

/// `{"t": [m,d,c], "r": [m,d,c], "restricted": [t_r,r_r], "singular": [s_t,s_r]}`.
pub fn indices(indices: &DofIndices) -> Value {
    let triple = |t: &Triple| [t.maintaining, t.detaching, t.constraining];
    json!({
        "t": triple(&indices.translation),
        "r": triple(&indices.rotation),
        "restricted": indices.restricted,
        "singular": indices.singular,
    })
}

/// The contacts as `[{"kind", "held_feature", "env_feature", "point", "normal", "gap",
/// "group"}]`; numbers rounded to `decimals` places when given, so that reports kept as golden
/// files do not show solver noise.
pub fn contacts(set: &ContactSet, decimals: Option<i32>) -> Value {
    let round = |x: f64| match decimals {
        Some(d) => {
            let scale = 10f64.powi(d);
            let r = (x * scale).round() / scale;
            if r == 0.0 {
                0.0
            } else {
                r
            }
        }
        None => x,
    };
    let rounded = |v: &[f64]| v.iter().map(|&x| round(x)).collect::<Vec<f64>>();
    Value::Array(
        set.contacts
            .iter()
            .map(|c| {
                json!({
                    "kind": c.kind,
                    "held_feature": c.held_feature,
                    "env_feature": c.env_feature,
                    "point": rounded(c.point.coords.as_slice()),
                    "normal": rounded(c.normal.as_slice()),
                    "gap": round(c.gap),
                    "group": c.group,
                })
            })
            .collect(),
    )
}

/// `{"position": [x,y,z], "quaternion": [x,y,z,w]}`.
pub fn pose(pose: &Pose) -> Value {
    let q = pose.rotation.quaternion();
    json!({
        "position": pose.translation.vector.as_slice(),
        "quaternion": [q.i, q.j, q.k, q.w],
    })
}
