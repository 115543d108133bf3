//! `-> state` verification: the contact state reached, recomputed by the contact analysis at the
//! reached pose, against the expected state (its declared pose analysed once).
//!
//! The rule: two contact states are the same when
//! 1. their DOF indices are equal (`t(m,d,c)`, `r(m,d,c)`, restricted and singular counts), and
//! 2. they touch the same *contact planes*: every contact is reduced to the plane it lies in —
//!    its unit normal and the offset `n · p` of its point — and the two sets of planes are equal
//!    (normals within [`PLANE_ANGLE`], offsets within the contact tolerance).
//!
//! Planes rather than feature pairs make the comparison tolerant to the variants of one face
//! contact: an edge lying on a face gives two VF contacts, or a VF and an EE when the edge
//! overhangs the face's boundary (a shift along an extrusion), and all of them lie in the face's
//! plane with its normal. The indices keep what planes alone would merge apart (one corner on a
//! face against an edge on it). A contact of the reached state is *intended* when its plane is
//! one of the expected state's, *unintended* otherwise (recovery removes those).

use crate::contact::{Contact, ContactSet};
use crate::dof::DofIndices;
use crate::geom::Vector;

/// Normals closer than this (rad) are the same plane's.
pub const PLANE_ANGLE: f64 = 0.05;

/// The plane a contact lies in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPlane {
    pub normal: Vector,
    pub offset: f64,
}

impl ContactPlane {
    pub fn of(contact: &Contact) -> ContactPlane {
        ContactPlane {
            normal: contact.normal.into_inner(),
            offset: contact.normal.dot(&contact.point.coords),
        }
    }

    pub fn same(&self, other: &ContactPlane, tolerance: f64) -> bool {
        self.normal.dot(&other.normal) >= PLANE_ANGLE.cos()
            && (self.offset - other.offset).abs() <= tolerance
    }
}

/// What identifies a contact state for verification.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSignature {
    pub indices: DofIndices,
    pub planes: Vec<ContactPlane>,
    pub contacts: ContactSet,
}

impl StateSignature {
    pub fn new(contacts: ContactSet, indices: DofIndices, tolerance: f64) -> StateSignature {
        let mut planes: Vec<ContactPlane> = Vec::new();
        for c in &contacts.contacts {
            let plane = ContactPlane::of(c);
            if !planes.iter().any(|p| p.same(&plane, tolerance)) {
                planes.push(plane);
            }
        }
        StateSignature {
            indices,
            planes,
            contacts,
        }
    }

    /// Whether `self` (reached) is the same contact state as `expected`.
    pub fn matches(&self, expected: &StateSignature, tolerance: f64) -> bool {
        let covered = |a: &[ContactPlane], b: &[ContactPlane]| {
            a.iter().all(|p| b.iter().any(|q| p.same(q, tolerance)))
        };
        if expected.is_singular() {
            return !self.planes.is_empty() && covered(&self.planes, &expected.planes);
        }
        self.indices == expected.indices
            && covered(&self.planes, &expected.planes)
            && covered(&expected.planes, &self.planes)
    }

    /// Whether the state has a singular contact.
    pub fn is_singular(&self) -> bool {
        !self.contacts.groups.is_empty()
    }

    /// The reached contacts split into (intended, unintended) against `expected`.
    pub fn split<'a>(
        &'a self,
        expected: &StateSignature,
        tolerance: f64,
    ) -> (Vec<&'a Contact>, Vec<&'a Contact>) {
        self.contacts.contacts.iter().partition(|c| {
            let plane = ContactPlane::of(c);
            expected.planes.iter().any(|p| p.same(&plane, tolerance))
        })
    }

    /// `t(…) r(…)` and the planes' count, for diagnostics.
    pub fn describe(&self) -> String {
        let planes: Vec<String> = self
            .planes
            .iter()
            .map(|p| {
                format!(
                    "[{:.2}, {:.2}, {:.2}]·x = {:.2}",
                    p.normal.x, p.normal.y, p.normal.z, p.offset
                )
            })
            .collect();
        format!(
            "{} with {} contact{}{}{}",
            self.indices,
            self.contacts.contacts.len(),
            if self.contacts.contacts.len() == 1 {
                ""
            } else {
                "s"
            },
            if planes.is_empty() { "" } else { " on " },
            planes.join(", ")
        )
    }
}
