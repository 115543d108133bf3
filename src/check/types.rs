//! Types and units: what each parameter, argument, motion component and condition expects,
//! and the diagnostics for a mismatch (with a help line showing a correct value).

use std::fmt::Display;

use crate::lang::ast::*;
use crate::lang::diagnostic::{codes, Problem, SourceFile};
use crate::lang::units::Dimension;

use crate::lang::suggest::did_you_mean;

/// The type of a skill parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    /// A unitless non-zero 3-vector (normalised before use).
    Direction,
    /// A length vector: a relative displacement.
    Displacement,
    /// A length vector: a point of the environment frame (e.g. a rotation centre).
    Point,
    /// An angle vector: a rotation vector (axis times angle).
    Rotation,
    Scalar(Dimension),
    /// A unitless number (a count).
    Number,
    Condition,
    /// A bare word given or not (e.g. `precise`).
    Flag,
    Text,
}

pub const TYPE_NAMES: &[&str] = &[
    "direction",
    "displacement",
    "point",
    "rotation",
    "length",
    "angle",
    "force",
    "torque",
    "time",
    "velocity",
    "angular_velocity",
    "number",
    "condition",
    "flag",
    "text",
];

impl Type {
    pub fn from_name(name: &str) -> Option<Type> {
        Some(match name {
            "direction" => Type::Direction,
            "displacement" => Type::Displacement,
            "point" => Type::Point,
            "rotation" => Type::Rotation,
            "length" => Type::Scalar(Dimension::Length),
            "angle" => Type::Scalar(Dimension::Angle),
            "force" => Type::Scalar(Dimension::Force),
            "torque" => Type::Scalar(Dimension::Torque),
            "time" => Type::Scalar(Dimension::Time),
            "velocity" => Type::Scalar(Dimension::Velocity),
            "angular_velocity" => Type::Scalar(Dimension::AngularVelocity),
            "number" => Type::Number,
            "condition" => Type::Condition,
            "flag" => Type::Flag,
            "text" => Type::Text,
            _ => return None,
        })
    }

    /// The noun for messages.
    pub fn noun(self) -> &'static str {
        match self {
            Type::Direction => "a direction",
            Type::Displacement => "a displacement",
            Type::Point => "a point",
            Type::Rotation => "a rotation vector",
            Type::Scalar(dimension) => dimension.noun(),
            Type::Number => "a number",
            Type::Condition => "a condition",
            Type::Flag => "a flag",
            Type::Text => "a text",
        }
    }

    /// An example value, for help lines.
    pub fn example(self) -> &'static str {
        match self {
            Type::Direction => "[0, 0, -1]",
            Type::Displacement => "[-2, -1, 0] mm",
            Type::Point => "[0, 0, 0] mm",
            Type::Rotation => "[0, 0, 5] deg",
            Type::Scalar(dimension) => dimension.example(),
            Type::Number => "2",
            Type::Condition => "force > 5 N",
            Type::Flag => "precise",
            Type::Text => "\"message\"",
        }
    }

    /// Whether a value of type `given` may be passed where `self` is expected.
    pub fn accepts(self, given: Type) -> bool {
        self == given
            || matches!(
                (self, given),
                (Type::Displacement, Type::Point) | (Type::Point, Type::Displacement)
            )
    }
}

/// A parameter as the checker knows it.
#[derive(Debug, Clone)]
pub struct ParamInfo {
    pub name: String,
    /// `None` when the type name is unknown (already reported).
    pub ty: Option<Type>,
    pub default: Option<Expr>,
    pub span: Span,
}

/// Where names in an expression are looked up.
#[derive(Debug, Clone, Copy)]
pub enum Scope<'a> {
    /// A task: values are literals, no names.
    Task,
    /// A skill body, default or contract: the skill's parameters.
    Skill {
        skill: &'a str,
        params: &'a [ParamInfo],
    },
}

impl<'a> Scope<'a> {
    pub fn lookup(&self, name: &str) -> Option<&'a ParamInfo> {
        match self {
            Scope::Task => None,
            Scope::Skill { params, .. } => params.iter().find(|param| param.name == name),
        }
    }
}

/// Collects problems for one source file.
pub struct Sink<'a> {
    pub file: &'a SourceFile,
    pub problems: &'a mut Vec<Problem>,
}

impl Sink<'_> {
    pub fn push(&mut self, problem: Problem) {
        self.problems.push(problem.in_file(self.file));
    }
}

/// Tolerance below which a direction counts as zero.
const ZERO_DIRECTION: f64 = 1e-12;

/// The type a literal has on its own, or why it has none.
fn literal_type(expr: &Expr) -> Option<Type> {
    match expr {
        Expr::Vector(vector) => match vector.unit.map(|unit| unit.dimension()) {
            None => Some(Type::Direction),
            Some(Dimension::Length) => Some(Type::Displacement),
            Some(Dimension::Angle) => Some(Type::Rotation),
            Some(_) => None,
        },
        Expr::Quantity(quantity) => Some(match quantity.unit {
            None => Type::Number,
            Some(unit) => Type::Scalar(unit.dimension()),
        }),
        Expr::Text(_) => Some(Type::Text),
        Expr::Condition(_) => Some(Type::Condition),
        Expr::Ref(_) => None,
    }
}

fn describe_literal(expr: &Expr) -> String {
    match expr {
        Expr::Vector(vector) => match vector.unit {
            None => "a unitless vector (a direction)".to_string(),
            Some(unit) => format!("a vector in {unit}, {}", unit.dimension().noun()),
        },
        Expr::Quantity(quantity) => match quantity.unit {
            None => "a plain number".to_string(),
            Some(unit) => unit.dimension().noun().to_string(),
        },
        Expr::Text(_) => "a text".to_string(),
        Expr::Condition(_) => "a condition".to_string(),
        Expr::Ref(name) => format!("`{}`", name.text),
    }
}

/// The help line for a value that should have type `expected`.
fn unit_help(expected: Type) -> String {
    match expected {
        Type::Scalar(dimension) => format!(
            "{} needs {}, e.g. `{}`",
            dimension.noun(),
            dimension.units(),
            dimension.example()
        ),
        Type::Direction => "a direction is a unitless vector, e.g. `[0, 0, -1]`".to_string(),
        Type::Displacement | Type::Point => format!(
            "{} is a vector with a length unit (mm or m), e.g. `{}`",
            expected.noun(),
            expected.example()
        ),
        Type::Rotation => {
            "a rotation vector has an angle unit (deg or rad), e.g. `[0, 0, 5] deg`".to_string()
        }
        Type::Number => "a count is a plain number without a unit, e.g. `2`".to_string(),
        _ => format!("write {}, e.g. `{}`", expected.noun(), expected.example()),
    }
}

/// Checks that `expr` is a value of type `expected`; `role` names it in messages ("the
/// argument `speed` of `make_contact`"). Returns whether it is.
pub fn check_value(
    sink: &mut Sink,
    scope: Scope,
    expr: &Expr,
    expected: Type,
    role: &dyn Display,
) -> bool {
    if let Expr::Ref(name) = expr {
        return check_ref(sink, scope, name, expected, role);
    }
    if let Expr::Condition(condition) = expr {
        if expected == Type::Condition {
            check_condition(sink, scope, condition);
            return true;
        }
    }
    let given = literal_type(expr);
    if given.is_some_and(|given| expected.accepts(given)) {
        if expected == Type::Direction {
            return check_direction(sink, expr, role);
        }
        return true;
    }
    report_wrong_literal(sink, expr, expected, role);
    false
}

/// A literal of another type or unit than `expected`; out of line, so that the check of a
/// right one (nearly every value) is short.
#[cold]
#[inline(never)]
fn report_wrong_literal(sink: &mut Sink, expr: &Expr, expected: Type, role: &dyn Display) {
    // A vector where a vector is expected, or a quantity where a quantity is: the unit is wrong.
    let both_vectors = matches!(expr, Expr::Vector(_))
        && matches!(
            expected,
            Type::Direction | Type::Displacement | Type::Point | Type::Rotation
        );
    let both_scalars =
        matches!(expr, Expr::Quantity(_)) && matches!(expected, Type::Scalar(_) | Type::Number);
    let (code, what) = if both_vectors || both_scalars {
        (codes::UNIT, "has the wrong unit")
    } else {
        (codes::TYPE, "has the wrong type")
    };
    let missing_unit = match expr {
        Expr::Quantity(quantity) => quantity.unit.is_none(),
        Expr::Vector(vector) => vector.unit.is_none(),
        _ => false,
    };
    let label = if missing_unit && code == codes::UNIT {
        format!("this has no unit, but {} is expected", expected.noun())
    } else {
        format!(
            "this is {}, but {} is expected",
            describe_literal(expr),
            expected.noun()
        )
    };
    sink.push(
        Problem::error(code, format!("{role} {what}"))
            .at(expr.span(), label)
            .help(unit_help(expected)),
    );
}

fn check_ref(
    sink: &mut Sink,
    scope: Scope,
    name: &Name,
    expected: Type,
    role: &dyn Display,
) -> bool {
    match (scope, scope.lookup(&name.text)) {
        (Scope::Task, _) => {
            sink.push(
                Problem::error(codes::NAME, format!("unknown name `{}`", name.text))
                    .at(name.span, "not a value")
                    .help(format!(
                        "{role} needs a literal value in a task, e.g. `{}`; names refer to \
                         skill parameters only",
                        expected.example()
                    )),
            );
            false
        }
        (Scope::Skill { skill, params }, None) => {
            let names: Vec<&str> = params.iter().map(|param| param.name.as_str()).collect();
            sink.push(
                Problem::error(codes::NAME, format!("unknown name `{}`", name.text))
                    .at(name.span, format!("not a parameter of `{skill}`"))
                    .help(match did_you_mean(&name.text, names.iter().copied()) {
                        Some(close) => format!("did you mean `{close}`?"),
                        None if names.is_empty() => format!("`{skill}` has no parameters"),
                        None => format!("the parameters of `{skill}` are {}", names.join(", ")),
                    }),
            );
            false
        }
        (Scope::Skill { .. }, Some(param)) => match param.ty {
            None => true,
            Some(ty) if expected.accepts(ty) => true,
            Some(ty) => {
                sink.push(
                    Problem::error(codes::TYPE, format!("{role} has the wrong type"))
                        .at(
                            name.span,
                            format!(
                                "`{}` is {}, but {} is expected",
                                name.text,
                                ty.noun(),
                                expected.noun()
                            ),
                        )
                        .help(format!(
                            "pass {}, e.g. `{}`, or a parameter of that type",
                            expected.noun(),
                            expected.example()
                        )),
                );
                false
            }
        },
    }
}

/// Whether a literal vector is too short to be a direction.
fn is_zero_direction([x, y, z]: [f64; 3]) -> bool {
    (x * x + y * y + z * z).sqrt() <= ZERO_DIRECTION
}

/// What the checks read of a literal number: whether it is above zero (a speed's, a
/// threshold's) and whether it is whole (a contact count's).
fn number_class(value: f64) -> (bool, bool) {
    (value <= 0.0, value.fract() != 0.0)
}

/// Whether the checks read the same of the quantities `a` and `b`: their units and the classes
/// of their numbers ([`number_class`]; wholeness only without a unit, as a count is written).
fn same_quantity(a: &Quantity, b: &Quantity) -> bool {
    if a.unit != b.unit {
        return false;
    }
    // Equal numbers are alike without a class: most a task repeats.
    if a.value == b.value {
        return true;
    }
    if a.unit.is_some() {
        // A quantity with a unit is never a count: its sign is all that is read of it.
        return (a.value <= 0.0) == (b.value <= 0.0);
    }
    number_class(a.value) == number_class(b.value)
}

/// Whether the checks of a task's values ([`check_value`], [`check_positive`]) find the same
/// of `a` as of `b`: literals of one kind and unit whose numbers are alike in what
/// [`number_class`] and [`is_zero_direction`] read, or the same name. Spans are not compared:
/// the two are alike only as far as a check that finds nothing goes.
pub fn same_task_value(a: &Expr, b: &Expr) -> bool {
    match (a, b) {
        (Expr::Vector(a), Expr::Vector(b)) => {
            a.unit == b.unit
                && (a.components == b.components
                    || is_zero_direction(a.components) == is_zero_direction(b.components))
        }
        (Expr::Quantity(a), Expr::Quantity(b)) => same_quantity(a, b),
        // A task's check reads a text's kind, not its words.
        (Expr::Text(_), Expr::Text(_)) => true,
        (Expr::Ref(a), Expr::Ref(b)) => a.text == b.text,
        (Expr::Condition(a), Expr::Condition(b)) => same_task_condition(a, b),
        _ => false,
    }
}

/// Whether [`check_condition`] in a task finds the same of `a` as of `b`: the same measures,
/// nesting and names, with values alike as for [`same_task_value`] (the comparison's operator
/// is not read).
pub fn same_task_condition(a: &Condition, b: &Condition) -> bool {
    match (a, b) {
        (Condition::Compare(a), Condition::Compare(b)) => {
            let same_direction = |a: &Option<Box<Expr>>, b: &Option<Box<Expr>>| match (a, b) {
                (None, None) => true,
                (Some(a), Some(b)) => same_task_value(a, b),
                _ => false,
            };
            let same_measure = match (&a.measure, &b.measure) {
                (Measure::Force { along: a, .. }, Measure::Force { along: b, .. }) => {
                    same_direction(a, b)
                }
                (Measure::Torque { about: a, .. }, Measure::Torque { about: b, .. }) => {
                    same_direction(a, b)
                }
                (a, b) => {
                    std::mem::discriminant(a) == std::mem::discriminant(b)
                        && !matches!(a, Measure::Force { .. } | Measure::Torque { .. })
                }
            };
            same_measure && same_task_value(&a.value, &b.value)
        }
        (Condition::Ref(a), Condition::Ref(b)) => a.text == b.text,
        (Condition::Not(a, _), Condition::Not(b, _)) => same_task_condition(a, b),
        (Condition::And(a, _), Condition::And(b, _))
        | (Condition::Or(a, _), Condition::Or(b, _)) => {
            a.len() == b.len()
                && a.iter()
                    .zip(b.iter())
                    .all(|(a, b)| same_task_condition(a, b))
        }
        _ => false,
    }
}

/// A literal direction must not be zero.
fn check_direction(sink: &mut Sink, expr: &Expr, role: &dyn Display) -> bool {
    if let Expr::Vector(vector) = expr {
        if is_zero_direction(vector.components) {
            sink.push(
                Problem::error(codes::DIRECTION, format!("{role} is a zero direction"))
                    .at(vector.span, "this vector has no direction")
                    .help("a direction needs a non-zero component, e.g. `[0, 0, -1]`"),
            );
            return false;
        }
    }
    true
}

/// The type a measure is compared with.
fn measure_type(measure: &Measure) -> Type {
    match measure {
        Measure::Force { .. } => Type::Scalar(Dimension::Force),
        Measure::Torque { .. } => Type::Scalar(Dimension::Torque),
        Measure::Contacts(_) => Type::Number,
        Measure::Distance(_) => Type::Scalar(Dimension::Length),
        Measure::Angle(_) => Type::Scalar(Dimension::Angle),
        Measure::Time(_) => Type::Scalar(Dimension::Time),
    }
}

/// Whether the measure is a magnitude (never negative).
pub fn is_magnitude(measure: &Measure) -> bool {
    !matches!(
        measure,
        Measure::Force { along: Some(_), .. } | Measure::Torque { about: Some(_), .. }
    )
}

/// Checks every comparison of a condition: units, directions, positive thresholds, names.
pub fn check_condition(sink: &mut Sink, scope: Scope, condition: &Condition) {
    match condition {
        Condition::Compare(comparison) => {
            let keyword = comparison.measure.keyword();
            match &comparison.measure {
                Measure::Force {
                    along: Some(dir), ..
                } => {
                    check_value(
                        sink,
                        scope,
                        dir,
                        Type::Direction,
                        &"the direction of `force along`",
                    );
                }
                Measure::Torque {
                    about: Some(axis), ..
                } => {
                    check_value(
                        sink,
                        scope,
                        axis,
                        Type::Direction,
                        &"the axis of `torque about`",
                    );
                }
                _ => {}
            }
            let expected = measure_type(&comparison.measure);
            let role = format_args!("the threshold of `{keyword}`");
            if let Expr::Quantity(quantity) = &comparison.value {
                if !check_value(sink, scope, &comparison.value, expected, &role) {
                    return;
                }
                let (not_positive, fractional) = number_class(quantity.value);
                if is_magnitude(&comparison.measure) && not_positive {
                    sink.push(
                        Problem::error(
                            codes::THRESHOLD,
                            format!("the threshold of `{keyword}` must be positive"),
                        )
                        .at(quantity.span, "not above zero")
                        .help(format!(
                            "`{keyword}` is a magnitude, never negative: compare it with a \
                             positive value, e.g. `{keyword} > {}`",
                            expected.example()
                        )),
                    );
                } else if expected == Type::Number && fractional {
                    sink.push(
                        Problem::error(codes::TYPE, "a contact count is a whole number")
                            .at(quantity.span, "not a whole number")
                            .help("compare `contacts` with a whole number, e.g. `contacts >= 2`"),
                    );
                }
            } else {
                check_value(sink, scope, &comparison.value, expected, &role);
            }
        }
        Condition::Ref(name) => {
            check_value(
                sink,
                scope,
                &Expr::Ref(name.clone()),
                Type::Condition,
                &"the condition",
            );
        }
        Condition::Not(inner, _) => check_condition(sink, scope, inner),
        Condition::And(operands, _) | Condition::Or(operands, _) => {
            for operand in operands {
                check_condition(sink, scope, operand);
            }
        }
    }
}

/// Checks a literal positive quantity (speeds, forces, lengths a skill takes).
pub fn check_positive(sink: &mut Sink, expr: &Expr, ty: Type, role: &dyn Display) {
    if let (Expr::Quantity(quantity), Type::Scalar(dimension)) = (expr, ty) {
        if number_class(quantity.value).0 {
            sink.push(
                Problem::error(codes::THRESHOLD, format!("{role} must be positive"))
                    .at(quantity.span, "not above zero")
                    .help(format!(
                        "give {} above zero, e.g. `{}`",
                        dimension.noun(),
                        dimension.example()
                    )),
            );
        }
    }
}
