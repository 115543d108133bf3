//! Code emission: a recognised demonstration as a skill program in canonical form, one state
//! declaration per contact state (with a comment: frames, contacts, indices) and one sub-skill
//! statement per transition.

use std::fmt::Write as _;

use super::{Recognition, State, Statement, Transition};
use crate::contact::ContactSet;
use crate::geom::{na, Point, Pose, Vector};
use crate::lang::{format_source, Report};

/// What the program text needs beyond the recognition.
#[derive(Debug, Clone)]
pub struct ProgramContext<'a> {
    /// The scene reference as the program writes it (relative to the program's directory).
    pub scene: &'a str,
    pub held: &'a str,
    pub environment: &'a str,
    /// Millimetres per scene unit: programs are written in millimetres.
    pub millimetres_per_unit: f64,
    /// The tolerance the demonstration was compiled with, for the header.
    pub tolerance: f64,
    pub unit: &'a str,
}

/// The program of `recognition`, formatted canonically. An error means the emitted text does
/// not parse, which is a bug in the emitter.
pub fn program(recognition: &Recognition, context: &ProgramContext) -> Result<String, Report> {
    let mm = context.millimetres_per_unit;
    let mut text = String::new();
    let statements = recognition
        .transitions
        .iter()
        .filter(|t| t.statement != Statement::PassThrough)
        .count();
    let _ = writeln!(
        text,
        "# Compiled by `apo compile` from the demonstration below ({} frames, contact tolerance\n\
         # {} {}): {} contact states, {} statements. Poses are the corrected demonstration's, in\n\
         # the {}'s frame.",
        recognition.frames,
        context.tolerance,
        context.unit,
        recognition.states.len(),
        statements,
        context.environment
    );
    let _ = writeln!(text, "scene {:?}", context.scene);
    let _ = writeln!(text, "hold {} in {}\n", context.held, context.environment);
    let approach = recognition
        .transitions
        .first()
        .filter(|_| recognition.starts_at_approach);
    for state in &recognition.states {
        let _ = writeln!(text, "# {}", describe(state));
        if let Some(first) = approach.filter(|t| t.from == state.id) {
            let _ = writeln!(
                text,
                "# the start: in {}'s orientation, back along the first make_contact's direction",
                name(first.to)
            );
        }
        let _ = writeln!(
            text,
            "state {} = {} expect {}",
            name(state.id),
            pose_literal(&state.pose, mm),
            notation(state)
        );
    }
    let Some(first) = recognition.states.first() else {
        return format_source("compiled program", &text);
    };
    let guard = recognition
        .transitions
        .first()
        .map_or(30.0, |t| t.parameters.guard_force);
    let _ = writeln!(text, "\ntask demonstrated from {} {{", name(first.id));
    let _ = writeln!(
        text,
        "  guard force > {} N => abort \"excess force\"",
        number(guard)
    );
    for transition in &recognition.transitions {
        if transition.statement == Statement::PassThrough {
            continue;
        }
        let (Some(from), Some(to)) = (
            recognition.states.iter().find(|s| s.id == transition.from),
            recognition.states.iter().find(|s| s.id == transition.to),
        ) else {
            continue;
        };
        let _ = writeln!(text, "  {}", statement(transition, from, to, mm));
    }
    text.push_str("}\n");
    format_source("compiled program", &text)
}

fn name(id: usize) -> String {
    format!("s{id}")
}

impl State {
    /// Its frames, contacts and indices in one line, as the program's comment above it says.
    pub fn describe(&self) -> String {
        describe(self)
    }
}

fn describe(state: &State) -> String {
    let when = match state.frames {
        Some([a, b]) if a == b => format!("frame {a}"),
        Some([a, b]) => format!("frames {a}-{b}"),
        None => "inserted (a singular state no frame shows)".to_string(),
    };
    let contacts = &state.contacts;
    let what = if contacts.contacts.is_empty() {
        "no contact".to_string()
    } else {
        let mut pairs: Vec<String> = contacts
            .regular()
            .map(|c| super::pair_name(&c.pair()))
            .collect();
        pairs.extend(
            contacts
                .groups
                .iter()
                .map(|g| format!("singular {:?} {}-{}", g.kind, g.held_feature, g.env_feature)),
        );
        format!(
            "{} contacts ({})",
            contacts.contacts.len(),
            pairs.join(", ")
        )
    };
    format!("{when}: {what}; {}", state.indices)
}

fn notation(state: &State) -> String {
    let (t, r) = (state.indices.translation, state.indices.rotation);
    format!(
        "t({},{},{}) r({},{},{})",
        t.maintaining, t.detaching, t.constraining, r.maintaining, r.detaching, r.constraining
    )
}

/// Rounded as the program text writes numbers: to thousandths (µm and m°).
fn rounded(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Degrees: a state's rotation vector shorter than this is written as none.
const NO_ROTATION_DEGREES: f64 = 5e-4;

/// Rounds for the program text, printing integers without a fraction.
fn number(x: f64) -> String {
    let rounded = rounded(x);
    let rounded = if rounded == 0.0 { 0.0 } else { rounded };
    format!("{rounded}")
}

fn vector(v: &Vector) -> String {
    format!("[{}, {}, {}]", number(v.x), number(v.y), number(v.z))
}

fn unit_vector(v: &Vector) -> String {
    let n = v.try_normalize(1e-12).unwrap_or_else(Vector::zeros);
    vector(&n)
}

/// The pose a program declares for `pose` (scene units of `mm` millimetres): rounded as
/// [`pose_literal`] writes it, and read back as the checker reads it.
pub(crate) fn as_written(pose: &Pose, mm: f64) -> Pose {
    let position = (pose.translation.vector * mm).map(rounded) / mm;
    let degrees = pose.rotation.scaled_axis() * (180.0 / std::f64::consts::PI);
    let rotation = if degrees.norm() < NO_ROTATION_DEGREES {
        Vector::zeros()
    } else {
        degrees.map(rounded) * (std::f64::consts::PI / 180.0)
    };
    Pose::from_parts(
        na::Translation3::from(position),
        na::UnitQuaternion::from_scaled_axis(rotation),
    )
}

fn pose_literal(pose: &Pose, mm: f64) -> String {
    let position = pose.translation.vector * mm;
    let rotation = pose.rotation.scaled_axis() * (180.0 / std::f64::consts::PI);
    if rotation.norm() < NO_ROTATION_DEGREES {
        format!("pose {} mm", vector(&position))
    } else {
        format!(
            "pose {} mm rot {} deg",
            vector(&position),
            vector(&rotation)
        )
    }
}

/// The mean normal of a state's regular contacts (from the environment towards the held body).
fn mean_normal(contacts: &ContactSet) -> Option<Vector> {
    contacts
        .regular()
        .map(|c| c.normal.into_inner())
        .sum::<Vector>()
        .try_normalize(1e-9)
}

fn centroid(contacts: &ContactSet) -> Option<Point> {
    let n = contacts.contacts.len();
    (n > 0).then(|| {
        Point::from(
            contacts
                .contacts
                .iter()
                .map(|c| c.point.coords)
                .sum::<Vector>()
                / n as f64,
        )
    })
}

fn statement(transition: &Transition, from: &State, to: &State, mm: f64) -> String {
    let p = &transition.parameters;
    let target = name(to.id);
    let speed = number(p.speed * mm);
    let degrees_per_second = number(p.rotation_speed.to_degrees());
    let direction = p
        .direction
        .or_else(|| p.displacement.try_normalize(1e-12))
        .unwrap_or_else(Vector::zeros);
    match transition.statement {
        Statement::MakeContact => {
            let mut text = format!(
                "make_contact dir {} speed {speed} mm/s threshold {} N",
                unit_vector(&direction),
                number(p.force_threshold)
            );
            // A target turned against the source: the statement turns the part itself, about
            // its contacts, before it approaches.
            let turn = (to.pose.rotation * from.pose.rotation.inverse()).scaled_axis();
            if turn.norm() > MAKE_CONTACT_TURN {
                let centre = centroid(&from.contacts)
                    .unwrap_or_else(|| Point::from(from.pose.translation.vector));
                let _ = write!(
                    text,
                    " turn {} deg about {} mm",
                    vector(&(turn * (180.0 / std::f64::consts::PI))),
                    vector(&(centre.coords * mm))
                );
            }
            let _ = write!(text, " -> {target}");
            text
        }
        Statement::MakeContactRot => format!(
            "make_contact_rot axis {} about {} mm speed {degrees_per_second} deg/s threshold {} N -> {target}",
            unit_vector(&p.rotation_axis.unwrap_or_else(Vector::z)),
            vector(&(rotation_centre(p.rotation_centre, from).coords * mm)),
            number(p.force_threshold)
        ),
        Statement::Slide => {
            let against = -mean_normal(&from.contacts).unwrap_or_else(Vector::zeros);
            format!(
                "slide dir {} against {} press {} N speed {speed} mm/s release {} N -> {target}",
                unit_vector(&direction),
                unit_vector(&against),
                number(p.press_force.unwrap_or(3.0)),
                number(p.force_threshold)
            )
        }
        Statement::SlideRot => format!(
            "slide_rot axis {} about {} mm against {} press {} N speed {degrees_per_second} deg/s -> {target}",
            unit_vector(&signed_axis(p.rotation_axis, p.rotation_angle)),
            vector(&(rotation_centre(p.rotation_centre, from).coords * mm)),
            unit_vector(&-mean_normal(&from.contacts).unwrap_or_else(Vector::zeros)),
            number(p.press_force.unwrap_or(2.0))
        ),
        Statement::Move | Statement::MovePrecise => {
            let centre = rotation_centre(p.rotation_centre, from);
            let (by, turn) = displacement_between(&from.pose, &to.pose, &centre);
            let mut text = format!("move by {} mm", vector(&(by * mm)));
            if turn.norm() > 1e-5 {
                let _ = write!(
                    text,
                    " turn {} deg about {} mm",
                    vector(&(turn * (180.0 / std::f64::consts::PI))),
                    vector(&(centre.coords * mm))
                );
            }
            let _ = write!(text, " speed {speed} mm/s");
            if transition.statement == Statement::MovePrecise {
                text.push_str(" precise");
            }
            let _ = write!(text, " -> {target}");
            text
        }
        Statement::Depart => format!(
            "depart dir {} by {} mm speed {speed} mm/s -> {target}",
            unit_vector(&direction),
            number((p.departure.unwrap_or(p.displacement.norm()) * mm).max(1.0))
        ),
        Statement::PassThrough => String::new(),
    }
}

/// rad: a `make_contact` whose target is turned more than this against its source turns the part
/// itself; less is left to the wrist's compliance and settling.
const MAKE_CONTACT_TURN: f64 = 0.035;

fn signed_axis(axis: Option<Vector>, angle: f64) -> Vector {
    let axis = axis.unwrap_or_else(Vector::z);
    if angle < 0.0 {
        -axis
    } else {
        axis
    }
}

fn rotation_centre(centre: Option<Point>, from: &State) -> Point {
    centre
        .or_else(|| centroid(&from.contacts))
        .unwrap_or_else(|| Point::from(from.pose.translation.vector))
}

/// The displacement and rotation vector that take `from` to `to` when the rotation is about
/// `centre`: x ↦ centre + R (x − centre) + by.
fn displacement_between(from: &Pose, to: &Pose, centre: &Point) -> (Vector, Vector) {
    let rotation: na::UnitQuaternion<f64> = to.rotation * from.rotation.inverse();
    let by = to.translation.vector
        - centre.coords
        - rotation * (from.translation.vector - centre.coords);
    (by, rotation.scaled_axis())
}
