//! Statement parameters from the corrected demonstration and the state geometry: the motion
//! direction, the rotation axis and centre, and the force and speed defaults; and the
//! demonstrated-motion evidence that decides between a translational and a rotational slide.
//!
//! The demonstrated motion of a transition is the rigid displacement `D` from the source state's
//! representative pose to the target's arrival pose (its first frame; a singular state's own
//! pose). It is measured at the *contact point*: the centroid `c` of the target's arrival
//! contacts, traced back with the held body (`Δ = c − D⁻¹ c`), because that is the point whose
//! motion makes or keeps the contact; and as the rotation vector `θ` of `D`.
//! - direction: `Δ` projected onto the source's maintaining translations (null N), normalised;
//!   for a `depart`, which leaves that space, `Δ` less its components into the source's contacts;
//! - rotation axis: `θ` projected onto the source's maintaining rotation axes (the ω-block of
//!   null A), normalised; its angle is the projection's length;
//! - rotation centre: the screw axis of the source's maintaining twist that rotates about that
//!   axis (the C-space rotation centre of the paper's §5.1.2), at the point nearest the source's
//!   contact centroid; for a turn on contacts (`make_contact_rot`, `slide_rot`) the axis is also
//!   moved across by maintaining translations to pass nearest that centroid.
//! - evidence (classify): `Δ` within the source's maintaining translations and beyond the
//!   target's (the part the target newly restricts), against `θ` within the source's maintaining
//!   axes and beyond the target's, times the rotation length.

use serde::Serialize;

use crate::check::contracts::DIRECTION_TOLERANCE;
use crate::contact::{Contact, ContactSet};
use crate::dof::{motion_spaces, DofError, PointContact};
use crate::geom::{Point, Pose, Vector};

use super::classify::Statement;
use super::RecognizerSettings;

/// The parameters of one statement, in the environment frame and scene units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatementParameters {
    /// Unit translation direction (within the source state's maintaining translations, or for a
    /// `depart` the part of the motion that pushes into none of its contacts), if the
    /// demonstrated motion has a component there.
    pub direction: Option<Vector>,
    /// The demonstrated displacement of the contact point (scene units).
    pub displacement: Vector,
    /// A `depart`'s length: how far the contacts it breaks moved away in the demonstration,
    /// along its direction (scene units).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub departure: Option<f64>,
    /// Unit rotation axis (within the source's maintaining rotation axes), if any.
    pub rotation_axis: Option<Vector>,
    /// The demonstrated rotation about `rotation_axis`, rad.
    pub rotation_angle: f64,
    pub rotation_centre: Option<Point>,
    /// Scene units per second.
    pub speed: f64,
    /// rad/s.
    pub rotation_speed: f64,
    /// The `until` force of the statement, N: the contact force for make-contacts and moves,
    /// the release force for slides and departs.
    pub force_threshold: f64,
    /// The force a slide presses with, N.
    pub press_force: Option<f64>,
    /// The supervising guard, N.
    pub guard_force: f64,
}

/// One end of a transition: a pose and the contacts there.
#[derive(Clone, Copy)]
pub(crate) struct End<'a> {
    pub pose: &'a Pose,
    pub contacts: &'a ContactSet,
}

/// What one transition's geometry gives: the parameters and the classification evidence.
pub(crate) struct Measured {
    pub direction: Option<Vector>,
    /// The demonstrated displacement of the contacts the target no longer has, less its
    /// components into the source's contacts, if it lifts one of them off: a `depart`'s
    /// direction (it leaves the maintaining space) and length.
    pub departing: Option<Vector>,
    pub displacement: Vector,
    pub rotation_axis: Option<Vector>,
    pub rotation_angle: f64,
    pub rotation_centre: Option<Point>,
    /// The same axis moved across by maintaining translations to pass nearest the contacts (it
    /// turns the part the same way up to such a translation): the centre of a turn on contacts
    /// (`make_contact_rot`, `slide_rot`), which the arm turns about a fixed centre.
    pub rotation_centre_at_contacts: Option<Point>,
    /// Newly restricted translation and rotation (rad, not yet scaled by the length).
    pub restricted_translation: f64,
    pub restricted_rotation: f64,
}

fn regular(set: &ContactSet) -> Vec<PointContact> {
    set.regular().map(|c| c.point_contact()).collect()
}

fn centroid(set: &ContactSet) -> Option<Point> {
    let n = set.contacts.len();
    (n > 0).then(|| {
        Point::from(set.contacts.iter().map(|c| c.point.coords).sum::<Vector>() / n as f64)
    })
}

/// Orthonormal basis of the span of `vectors` (Gram–Schmidt, dropping dependent ones).
fn orthonormal(vectors: impl Iterator<Item = Vector>) -> Vec<Vector> {
    let mut basis: Vec<Vector> = Vec::new();
    for v in vectors {
        let mut u = v;
        for _ in 0..2 {
            for b in &basis {
                u -= b * b.dot(&u);
            }
        }
        if u.norm() > 1e-8 {
            basis.push(u.normalize());
        }
    }
    basis
}

/// The part of `v` within the half-spaces `v · n ≥ 0` of the contacts of `normals`, found by
/// cyclic projection, if its direction lifts one of them off as `apo check`'s `detaching`
/// requires.
fn lifting_off(v: &Vector, normals: &[Vector]) -> Option<Vector> {
    let mut away = *v;
    for _ in 0..8 {
        for n in normals {
            let into = away.dot(n);
            if into < 0.0 {
                away -= n * into;
            }
        }
    }
    let length = away.norm();
    if length.is_nan() || length <= 1e-9 * (1.0 + v.norm()) {
        return None;
    }
    let unit = away / length;
    let lifts = normals.iter().any(|n| unit.dot(n) > DIRECTION_TOLERANCE);
    let pushes = normals.iter().any(|n| unit.dot(n) < -1e-9);
    (lifts && !pushes).then_some(away)
}

fn project(v: &Vector, basis: &[Vector]) -> Vector {
    basis.iter().map(|b| b * b.dot(v)).sum()
}

/// Measures a transition from `source` (the source state's representative) to `arrival` (the
/// target's first configuration), with `target` the target state's contacts (all alternatives
/// count as restricting).
pub(crate) fn measure(
    source: End,
    arrival: End,
    target: &ContactSet,
    clearance: f64,
) -> Result<Measured, DofError> {
    let motion = arrival.pose * source.pose.inverse();
    let point = centroid(arrival.contacts)
        .or_else(|| centroid(source.contacts))
        .unwrap_or_else(|| Point::from(arrival.pose.translation.vector));
    let displacement = point - motion.inverse_transform_point(&point);
    let rotation = motion.rotation.scaled_axis();

    let source_contacts = regular(source.contacts);
    let normals: Vec<Vector> = source_contacts
        .iter()
        .map(|c| c.normal.into_inner())
        .collect();
    // A depart is measured where it breaks contact: at the contacts the target no longer has
    // (a part turned off a rim about its other contacts barely moves at those).
    let removed: Vec<&Contact> = source
        .contacts
        .contacts
        .iter()
        .filter(|c| !target.contacts.iter().any(|t| t.pair() == c.pair()))
        .collect();
    let breaking = match removed.len() {
        0 => displacement,
        n => {
            let at = Point::from(removed.iter().map(|c| c.point.coords).sum::<Vector>() / n as f64);
            motion.transform_point(&at) - at
        }
    };
    // At least far enough that every contact it breaks opens by `clearance`: a demonstrator
    // lets go of a contact as soon as it is out of the tolerance, a run must be sure it has.
    let departing = lifting_off(&breaking, &normals).map(|away| {
        let unit = away.normalize();
        let slowest = removed
            .iter()
            .map(|c| unit.dot(&c.normal))
            .filter(|rate| *rate > DIRECTION_TOLERANCE)
            .reduce(f64::min);
        slowest.map_or(away, |rate| unit * away.norm().max(clearance / rate))
    });
    let spaces = motion_spaces(&source_contacts)?;
    let translations = spaces.translations.clone();
    let axes = orthonormal(spaces.twists.iter().map(|t| t.omega));
    let along = project(&displacement, &translations);
    let direction = (along.norm() > 1e-9 * (1.0 + displacement.norm())).then(|| along.normalize());
    let about = project(&rotation, &axes);
    let rotation_axis = (about.norm() > 1e-9).then(|| about.normalize());
    let rotation_centre = rotation_axis.and_then(|axis| {
        // The maintaining twist whose ω is closest to the axis: least squares over the basis.
        let omegas: Vec<Vector> = spaces.twists.iter().map(|t| t.omega).collect();
        let mut gram = crate::geom::na::DMatrix::<f64>::zeros(omegas.len(), omegas.len());
        let mut rhs = crate::geom::na::DVector::<f64>::zeros(omegas.len());
        for (i, a) in omegas.iter().enumerate() {
            rhs[i] = a.dot(&axis);
            for (j, b) in omegas.iter().enumerate() {
                gram[(i, j)] = a.dot(b);
            }
        }
        let alpha = gram.svd(true, true).solve(&rhs, 1e-12).ok()?;
        let (mut v, mut omega) = (Vector::zeros(), Vector::zeros());
        for (i, t) in spaces.twists.iter().enumerate() {
            v += t.v * alpha[i];
            omega += t.omega * alpha[i];
        }
        let length = omega.norm_squared();
        (length > 1e-18).then(|| {
            let on_axis = Point::from(omega.cross(&v) / length);
            let unit = omega.normalize();
            let reference = centroid(source.contacts).unwrap_or(point);
            let along_axis = on_axis + unit * unit.dot(&(reference - on_axis));
            // Across the axis by any maintaining translation t ⊥ ω̂ too (the axis through
            // c + ω̂ × t turns the same way up to t): the centre nearest the contacts.
            let towards_axis = project(&unit, &translations);
            let across = towards_axis.try_normalize(1e-9);
            let shifts = orthonormal(std::iter::once(unit).chain(translations.iter().map(|t| {
                let t = across.map_or(*t, |p| t - p * p.dot(t));
                unit.cross(&t)
            })));
            (
                along_axis,
                on_axis + project(&(reference - on_axis), &shifts),
            )
        })
    });

    let all: Vec<PointContact> = target.contacts.iter().map(|c| c.point_contact()).collect();
    let restricted = motion_spaces(&all)?;
    let free_axes = orthonormal(restricted.twists.iter().map(|t| t.omega));
    let newly_restricted_translation = along - project(&along, &restricted.translations);
    let newly_restricted_rotation = about - project(&about, &free_axes);
    Ok(Measured {
        direction,
        departing,
        displacement,
        rotation_axis,
        rotation_angle: about.norm(),
        rotation_centre: rotation_centre.map(|(along_axis, _)| along_axis),
        rotation_centre_at_contacts: rotation_centre.map(|(_, nearest)| nearest),
        restricted_translation: newly_restricted_translation.norm(),
        restricted_rotation: newly_restricted_rotation.norm(),
    })
}

/// The statement's parameters: the measured geometry plus the settings' speeds and forces.
pub(crate) fn parameters(
    statement: Statement,
    measured: &Measured,
    settings: &RecognizerSettings,
    metres_per_unit: f64,
) -> StatementParameters {
    let slides = matches!(
        statement,
        Statement::Slide | Statement::SlideRot | Statement::Depart
    );
    StatementParameters {
        direction: match statement {
            Statement::Depart => measured
                .departing
                .map(|d| d.normalize())
                .or(measured.direction),
            _ => measured.direction,
        },
        displacement: measured.displacement,
        departure: match statement {
            Statement::Depart => measured.departing.map(|d| d.norm()),
            _ => None,
        },
        rotation_axis: measured.rotation_axis,
        rotation_angle: measured.rotation_angle,
        rotation_centre: match statement {
            Statement::MakeContactRot | Statement::SlideRot => measured.rotation_centre_at_contacts,
            _ => measured.rotation_centre,
        },
        speed: settings.speed_mm_per_s * 1e-3 / metres_per_unit,
        rotation_speed: settings.rotation_speed_deg_per_s.to_radians(),
        force_threshold: if slides {
            settings.release_force
        } else {
            settings.contact_force
        },
        press_force: matches!(statement, Statement::Slide | Statement::SlideRot)
            .then_some(settings.press_force),
        guard_force: settings.guard_force,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactKind, Feature};
    use crate::geom::na;

    #[test]
    fn a_depart_keeps_the_part_of_the_motion_that_pushes_into_no_contact() {
        // The square peg's two-point contact: a far wall (normal +x) and a rim on its tilted
        // face; lifted while pressed a little into the wall.
        let wall = Vector::x();
        let rim = Vector::new(-(30f64.to_radians().cos()), 0.0, 30f64.to_radians().sin());
        let lift = Vector::new(-0.3, 0.0, 3.0);
        let away = lifting_off(&lift, &[wall, rim]).expect("lifts the rim off");
        assert!((away - 3.0 * Vector::z()).norm() < 1e-12, "{away}");
        // Straight into the wall, or along both contacts, lifts nothing off.
        assert_eq!(lifting_off(&-Vector::x(), &[wall, rim]), None);
        assert_eq!(lifting_off(&Vector::y(), &[wall, rim]), None);
    }

    fn contact(
        kind: ContactKind,
        held: Feature,
        env: Feature,
        point: Point,
        normal: Vector,
    ) -> Contact {
        Contact {
            kind,
            held_feature: held,
            env_feature: env,
            point,
            normal: na::Unit::new_normalize(normal),
            gap: 0.0,
            group: None,
        }
    }

    #[test]
    fn a_depart_is_measured_at_the_contacts_it_breaks() {
        // A peg tilted 30° with a corner on the far wall (x = -15) and its side on the near
        // rim (x = 15, z = 0) turns upright 13° about that corner, leaving the rim: the corner
        // barely moves, the rim's contact point moves about 7 mm.
        let corner = Point::new(-15.0, 0.0, -10.4);
        let rim_point = Point::new(15.0, 0.0, 0.0);
        let rim = Vector::new(-(30f64.to_radians().cos()), 0.0, 30f64.to_radians().sin());
        let on_wall = contact(
            ContactKind::VF,
            Feature::Vertex(2),
            Feature::Face(4),
            corner,
            Vector::x(),
        );
        let on_rim = contact(
            ContactKind::EE,
            Feature::Edge(5),
            Feature::Edge(13),
            rim_point,
            rim,
        );
        let source = ContactSet {
            contacts: vec![on_wall.clone(), on_rim],
            groups: vec![],
        };
        let target = ContactSet {
            contacts: vec![on_wall],
            groups: vec![],
        };
        let start = Pose::from_parts(
            na::Translation3::new(-6.4, 0.0, -16.1),
            na::UnitQuaternion::from_scaled_axis(Vector::y() * 30f64.to_radians()),
        );
        let turn = na::UnitQuaternion::from_scaled_axis(Vector::y() * -13f64.to_radians());
        let about_corner = na::Isometry3::from_parts(
            na::Translation3::from(corner.coords - turn * corner.coords),
            turn,
        );
        let arrival = about_corner * start;
        let measured = measure(
            End {
                pose: &start,
                contacts: &source,
            },
            End {
                pose: &arrival,
                contacts: &target,
            },
            &target,
            0.0,
        )
        .expect("the spaces are computed");
        let away = measured.departing.expect("it lifts the rim off");
        // The rim point moves by θ (−10.4, 0, 30); less its push into the wall, straight up.
        let expected = 13f64.to_radians().sin() * 30.0;
        assert!((away.normalize() - Vector::z()).norm() < 0.02, "{away}");
        assert!(
            (away.norm() - expected).abs() < 0.3,
            "{} against {expected}",
            away.norm()
        );
        assert!(
            measured.displacement.norm() < 1.0,
            "the corner barely moves"
        );
    }
}
