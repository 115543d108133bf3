//! Statement expansion: a task statement becomes the list of primitives it runs. Calls of stdlib
//! and program skills are expanded recursively with their arguments bound (a missing argument
//! takes its parameter's default, evaluated in the callee's bindings), and every value is
//! converted to base units (mm, rad, s, N, N·m, mm/s, rad/s).

use std::collections::HashMap;

use super::ExecError;
use crate::check::SkillInfo;
use crate::geom::{Point, Vector};
use crate::lang::ast::{self, CompareOp, Component, Condition, Expr, Statement};

/// A bound value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A vector in base units (unitless for a direction, not yet normalised).
    Vector(Vector),
    /// A scalar in base units.
    Scalar(f64),
    Text(String),
    Condition(Cond),
    Flag(bool),
}

/// What a bound condition measures (docs/language.md, Conditions).
#[derive(Debug, Clone, PartialEq)]
pub enum Measure {
    /// The contact force's magnitude, or the push `−f · d` along the unit `d`.
    Force(Option<Vector>),
    /// The contact torque's magnitude, or the push `−τ · a` about the unit `a`.
    Torque(Option<Vector>),
    Contacts,
    Distance,
    Angle,
    Time,
}

/// A condition with every name resolved and every value in base units.
#[derive(Debug, Clone, PartialEq)]
pub enum Cond {
    Compare(Measure, CompareOp, f64),
    Not(Box<Cond>),
    And(Vec<Cond>),
    Or(Vec<Cond>),
}

/// What the arm reports, as conditions see it.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub force: Vector,
    pub torque: Vector,
    pub contacts: usize,
    pub distance: f64,
    pub angle: f64,
    pub time: f64,
}

impl Cond {
    pub fn holds(&self, sample: &Sample) -> bool {
        match self {
            Cond::Compare(measure, op, value) => {
                let x = match measure {
                    Measure::Force(None) => sample.force.norm(),
                    Measure::Force(Some(d)) => -sample.force.dot(d),
                    Measure::Torque(None) => sample.torque.norm(),
                    Measure::Torque(Some(a)) => -sample.torque.dot(a),
                    Measure::Contacts => sample.contacts as f64,
                    Measure::Distance => sample.distance,
                    Measure::Angle => sample.angle,
                    Measure::Time => sample.time,
                };
                match op {
                    CompareOp::Less => x < *value,
                    CompareOp::LessEqual => x <= *value,
                    CompareOp::Greater => x > *value,
                    CompareOp::GreaterEqual => x >= *value,
                    CompareOp::Equal => x == *value,
                    CompareOp::NotEqual => x != *value,
                }
            }
            Cond::Not(inner) => !inner.holds(sample),
            Cond::And(all) => all.iter().all(|c| c.holds(sample)),
            Cond::Or(any) => any.iter().any(|c| c.holds(sample)),
        }
    }

    /// The thresholds of the comparisons that end the motion when a force or torque *rises*
    /// above them (not under a `not`): a motion with one makes contact.
    pub fn rising_force_thresholds(&self) -> Vec<f64> {
        match self {
            Cond::Compare(
                Measure::Force(_) | Measure::Torque(_),
                CompareOp::Greater | CompareOp::GreaterEqual,
                value,
            ) => vec![*value],
            Cond::Compare(..) | Cond::Not(_) => Vec::new(),
            Cond::And(all) | Cond::Or(all) => {
                all.iter().flat_map(Cond::rising_force_thresholds).collect()
            }
        }
    }

    /// The thresholds below which a force along `direction` (or its magnitude) must fall to end
    /// the motion: the `release` of a slide.
    pub fn falling_force_thresholds(&self) -> Vec<f64> {
        match self {
            Cond::Compare(Measure::Force(_), CompareOp::Less | CompareOp::LessEqual, value) => {
                vec![*value]
            }
            Cond::Compare(..) | Cond::Not(_) => Vec::new(),
            Cond::And(all) | Cond::Or(all) => all
                .iter()
                .flat_map(Cond::falling_force_thresholds)
                .collect(),
        }
    }

    /// Whether any comparison counts contacts (so that the interpreter must know them).
    pub fn needs_contacts(&self) -> bool {
        match self {
            Cond::Compare(measure, ..) => *measure == Measure::Contacts,
            Cond::Not(inner) => inner.needs_contacts(),
            Cond::And(all) | Cond::Or(all) => all.iter().any(Cond::needs_contacts),
        }
    }
}

/// The translational set-point of a motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Linear {
    /// Velocity `speed` (mm/s) along the unit `dir`.
    Velocity { dir: Vector, speed: f64 },
    /// Move by `by` (mm) at `speed`.
    Displace { by: Vector, speed: f64 },
}

/// The rotational set-point of a motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Angular {
    /// Angular velocity `speed` (rad/s) about the unit `axis` through `centre`.
    Velocity {
        axis: Vector,
        centre: Point,
        speed: f64,
    },
    /// Turn by the rotation vector `rotation` (rad) about `centre` at `speed`.
    Turn {
        rotation: Vector,
        centre: Point,
        speed: f64,
    },
}

/// A bound `motion`.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundMotion {
    pub linear: Option<Linear>,
    /// Force (N) along the unit direction.
    pub press: Option<(Vector, f64)>,
    pub angular: Option<Angular>,
    pub until: Option<Cond>,
    pub precise: bool,
    /// What the interpreter leaves compliant (no statement writes it).
    pub compliance: Compliance,
}

impl BoundMotion {
    /// Whether it has a position set-point (a displacement or a turn).
    pub fn is_positional(&self) -> bool {
        matches!(self.linear, Some(Linear::Displace { .. }))
            || matches!(self.angular, Some(Angular::Turn { .. }))
    }
}

/// Axes the interpreter makes force-controlled at zero, so that the contacts decide there.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Compliance {
    /// The rotation (settling a part onto its contacts).
    pub rotation: bool,
    /// The translation across both the motion and its press (keeping contacts while moving
    /// along them).
    pub across: bool,
}

/// One thing the interpreter executes.
#[derive(Debug, Clone, PartialEq)]
pub enum Primitive {
    Motion(BoundMotion),
    Abort(String),
}

/// The skills a program can call: the stdlib's and its own.
pub struct Skills<'a> {
    by_name: HashMap<&'a str, &'a SkillInfo>,
}

impl<'a> Skills<'a> {
    pub fn new(skills: impl IntoIterator<Item = &'a SkillInfo>) -> Skills<'a> {
        Skills {
            by_name: skills.into_iter().map(|s| (s.name.as_str(), s)).collect(),
        }
    }

    /// The primitives of a task statement (task scope: literal values only).
    pub fn expand(&self, statement: &Statement) -> Result<Vec<Primitive>, ExecError> {
        let mut out = Vec::new();
        self.expand_into(statement, &HashMap::new(), 0, &mut out)?;
        Ok(out)
    }

    fn expand_into(
        &self,
        statement: &Statement,
        env: &HashMap<String, Value>,
        depth: usize,
        out: &mut Vec<Primitive>,
    ) -> Result<(), ExecError> {
        // The checker rejects recursion; this only guards against an unchecked program.
        if depth > 64 {
            return Err(internal("skill calls nest more than 64 deep"));
        }
        match statement {
            Statement::Abort(text, _) => out.push(Primitive::Abort(text.value.clone())),
            Statement::Motion(motion) => out.push(Primitive::Motion(bind_motion(motion, env)?)),
            Statement::Call(call) => {
                let skill = self
                    .by_name
                    .get(call.name.text.as_str())
                    .ok_or_else(|| internal(format!("unknown skill `{}`", call.name.text)))?;
                let callee = bind_call(skill, call, env)?;
                for line in &skill.decl.body.lines {
                    self.expand_into(&line.item, &callee, depth + 1, out)?;
                }
            }
        }
        Ok(())
    }
}

fn internal(message: impl Into<String>) -> ExecError {
    ExecError::Binding {
        message: message.into(),
    }
}

/// The callee's bindings: given arguments, the flag, `until`, then defaults (which may refer to
/// other parameters, in any order).
fn bind_call(
    skill: &SkillInfo,
    call: &ast::Call,
    caller: &HashMap<String, Value>,
) -> Result<HashMap<String, Value>, ExecError> {
    let mut env: HashMap<String, Value> = HashMap::new();
    for arg in &call.args {
        env.insert(arg.name.text.to_string(), eval(&arg.value, caller)?);
    }
    for param in &skill.params {
        if param.ty == Some(crate::check::types::Type::Flag) {
            let given = call.flag.as_ref().is_some_and(|f| f.text == param.name);
            env.insert(param.name.clone(), Value::Flag(given));
        }
    }
    if let Some(until) = &call.until {
        env.insert(
            "until".to_string(),
            Value::Condition(bind_condition(until, caller)?),
        );
    }
    loop {
        let mut progress = false;
        let mut missing = Vec::new();
        for param in &skill.params {
            if env.contains_key(&param.name) {
                continue;
            }
            match &param.default {
                Some(default) => match eval(default, &env) {
                    Ok(value) => {
                        env.insert(param.name.clone(), value);
                        progress = true;
                    }
                    Err(_) => missing.push(param.name.clone()),
                },
                None => missing.push(param.name.clone()),
            }
        }
        if missing.is_empty() {
            return Ok(env);
        }
        if !progress {
            return Err(internal(format!(
                "`{}` is called without {}",
                skill.name,
                missing.join(", ")
            )));
        }
    }
}

fn vector_of(literal: &ast::VectorLit) -> Vector {
    let convert = |x: f64| literal.unit.map_or(x, |unit| unit.to_base(x));
    Vector::new(
        convert(literal.components[0]),
        convert(literal.components[1]),
        convert(literal.components[2]),
    )
}

fn eval(expr: &Expr, env: &HashMap<String, Value>) -> Result<Value, ExecError> {
    Ok(match expr {
        Expr::Vector(literal) => Value::Vector(vector_of(literal)),
        Expr::Quantity(q) => Value::Scalar(q.unit.map_or(q.value, |unit| unit.to_base(q.value))),
        Expr::Text(text) => Value::Text(text.value.clone()),
        Expr::Ref(name) => env
            .get(name.text.as_str())
            .cloned()
            .ok_or_else(|| internal(format!("`{}` is not bound", name.text)))?,
        Expr::Condition(condition) => Value::Condition(bind_condition(condition, env)?),
    })
}

fn vector(expr: &Expr, env: &HashMap<String, Value>) -> Result<Vector, ExecError> {
    match eval(expr, env)? {
        Value::Vector(v) => Ok(v),
        other => Err(internal(format!("expected a vector, got {other:?}"))),
    }
}

fn unit_vector(expr: &Expr, env: &HashMap<String, Value>) -> Result<Vector, ExecError> {
    vector(expr, env)?
        .try_normalize(1e-12)
        .ok_or_else(|| internal("a zero direction"))
}

fn scalar(expr: &Expr, env: &HashMap<String, Value>) -> Result<f64, ExecError> {
    match eval(expr, env)? {
        Value::Scalar(x) => Ok(x),
        other => Err(internal(format!("expected a number, got {other:?}"))),
    }
}

pub(crate) fn bind_condition(
    condition: &Condition,
    env: &HashMap<String, Value>,
) -> Result<Cond, ExecError> {
    Ok(match condition {
        Condition::Compare(comparison) => {
            let measure = match &comparison.measure {
                ast::Measure::Force { along, .. } => {
                    Measure::Force(along.as_ref().map(|d| unit_vector(d, env)).transpose()?)
                }
                ast::Measure::Torque { about, .. } => {
                    Measure::Torque(about.as_ref().map(|a| unit_vector(a, env)).transpose()?)
                }
                ast::Measure::Contacts(_) => Measure::Contacts,
                ast::Measure::Distance(_) => Measure::Distance,
                ast::Measure::Angle(_) => Measure::Angle,
                ast::Measure::Time(_) => Measure::Time,
            };
            Cond::Compare(measure, comparison.op, scalar(&comparison.value, env)?)
        }
        Condition::Ref(name) => match env.get(name.text.as_str()) {
            Some(Value::Condition(c)) => c.clone(),
            _ => {
                return Err(internal(format!(
                    "`{}` is not a bound condition",
                    name.text
                )))
            }
        },
        Condition::Not(inner, _) => Cond::Not(Box::new(bind_condition(inner, env)?)),
        Condition::And(all, _) => Cond::And(
            all.iter()
                .map(|c| bind_condition(c, env))
                .collect::<Result<_, _>>()?,
        ),
        Condition::Or(any, _) => Cond::Or(
            any.iter()
                .map(|c| bind_condition(c, env))
                .collect::<Result<_, _>>()?,
        ),
    })
}

fn bind_motion(
    motion: &ast::Motion,
    env: &HashMap<String, Value>,
) -> Result<BoundMotion, ExecError> {
    let mut bound = BoundMotion {
        linear: None,
        press: None,
        angular: None,
        until: motion
            .until
            .as_ref()
            .map(|c| bind_condition(c, env))
            .transpose()?,
        compliance: Compliance::default(),
        precise: match &motion.precise {
            None => false,
            Some(ast::Precise {
                condition: None, ..
            }) => true,
            Some(ast::Precise {
                condition: Some(flag),
                ..
            }) => matches!(env.get(flag.text.as_str()), Some(Value::Flag(true))),
        },
    };
    for component in &motion.components {
        match component {
            Component::Translate { dir, speed, .. } => {
                bound.linear = Some(Linear::Velocity {
                    dir: unit_vector(dir, env)?,
                    speed: scalar(speed, env)?,
                })
            }
            Component::Displace { by, speed, .. } => {
                bound.linear = Some(Linear::Displace {
                    by: vector(by, env)?,
                    speed: scalar(speed, env)?,
                })
            }
            Component::Press { dir, force, .. } => {
                bound.press = Some((unit_vector(dir, env)?, scalar(force, env)?))
            }
            Component::Rotate {
                axis,
                centre,
                speed,
                ..
            } => {
                bound.angular = Some(Angular::Velocity {
                    axis: unit_vector(axis, env)?,
                    centre: Point::from(vector(centre, env)?),
                    speed: scalar(speed, env)?,
                })
            }
            Component::Turn {
                rotation,
                centre,
                speed,
                ..
            } => {
                bound.angular = Some(Angular::Turn {
                    rotation: vector(rotation, env)?,
                    centre: Point::from(vector(centre, env)?),
                    speed: scalar(speed, env)?,
                })
            }
        }
    }
    Ok(bound)
}
