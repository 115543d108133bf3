//! DOF contracts: the predicate vocabulary of `requires` / `ensures`, its validation in skill
//! declarations and its evaluation on the facts of a source and a target state.
//!
//! Predicates (directions are normalised; `tol` is [`DIRECTION_TOLERANCE`]):
//! - `maintaining(d)`: every regular contact keeps, `|n · d| ≤ tol`.
//! - `detaching(d)`: translating along `d` is feasible and lifts off some contact (`n · d > tol`).
//! - `blocked(d)`: translating along `d` is infeasible: a regular contact, or every alternative
//!   of a singular group, has `n · d < −tol`.
//! - `rotation_maintaining(a, c)`, `rotation_detaching(a, c)`, `rotation_blocked(a, c)`: the
//!   same for the rotation about axis `a` through point `c`; a contact at `p` moves with
//!   velocity `a × (p − c)` per radian, compared with `tol · max(|p − c|, 1 mm)`.
//! - `singular(translation|rotation|any)`: the state has singular DOFs there.
//! - `transition(component: from -> to)`, in `ensures` only: the indices change so (see
//!   [`transition_holds`]).
//! - a `flag` parameter: true when the call gives it.

use std::collections::HashMap;

use crate::geom::Vector;
use crate::lang::ast::*;
use crate::lang::diagnostic::{codes, Problem};
use crate::lang::small_string::SmallString;

use super::facts::{ContactFact, DofIndices, StateFacts, Triple};
use super::types::{check_value, ParamInfo, Scope, Sink, Type};
use crate::lang::suggest::did_you_mean;

/// Cosine tolerance of "tangent" (≈ 0.6°): directions written with two decimals still count.
pub const DIRECTION_TOLERANCE: f64 = 0.01;

const DIRECTION_PREDICATES: &[&str] = &["maintaining", "detaching", "blocked"];
const ROTATION_PREDICATES: &[&str] = &[
    "rotation_maintaining",
    "rotation_detaching",
    "rotation_blocked",
];
const COMPONENTS: &[&str] = &["translation", "rotation", "any"];
const KINDS: &[&str] = &["maintaining", "detaching", "constraining", "singular"];

fn all_predicates() -> impl Iterator<Item = &'static str> {
    DIRECTION_PREDICATES
        .iter()
        .chain(ROTATION_PREDICATES)
        .chain(["singular", "transition"].iter())
        .copied()
}

/// The DOFs a `singular` or a `transition` reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DofComponent {
    Translation,
    Rotation,
    /// Both (and any word that names neither: validation reports it).
    Any,
}

impl DofComponent {
    pub fn of(word: &str) -> DofComponent {
        match word {
            "translation" => DofComponent::Translation,
            "rotation" => DofComponent::Rotation,
            _ => DofComponent::Any,
        }
    }
}

/// A DOF kind of a `transition`; a word that names none counts as constraining (validation
/// reports it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DofKind {
    Maintaining,
    Detaching,
    Constraining,
    Singular,
}

impl DofKind {
    pub fn of(word: &str) -> DofKind {
        match word {
            "maintaining" => DofKind::Maintaining,
            "detaching" => DofKind::Detaching,
            "singular" => DofKind::Singular,
            _ => DofKind::Constraining,
        }
    }
}

/// What a motion predicate asks of the contacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionTest {
    Maintaining,
    Detaching,
    Blocked,
}

/// A contract's predicate with its names resolved, once per skill, so that evaluating it on
/// every call matches no strings; the words a message quotes are kept.
#[derive(Debug, Clone)]
pub enum Resolved {
    /// `maintaining(dir)` … `rotation_blocked(axis, centre)`. A call of any other name but
    /// `singular` evaluates as a rotation predicate (validation reports the name).
    Motion {
        test: MotionTest,
        rotation: bool,
        args: Vec<Expr>,
    },
    /// `singular(component)`; `named`: the component is written as a name, which is then the
    /// verdict's culprit, as any name argument is.
    Singular {
        component: DofComponent,
        word: SmallString,
        named: bool,
    },
    Transition {
        component: DofComponent,
        from: (DofKind, SmallString),
        to: (DofKind, SmallString),
    },
    Flag(SmallString),
    Not(Box<Resolved>),
    And(Vec<Resolved>),
    Or(Vec<Resolved>),
}

impl Resolved {
    pub fn new(predicate: &Predicate) -> Resolved {
        match predicate {
            Predicate::Call { name, args, .. } if name.text == "singular" => {
                let (word, named) = match args.first() {
                    Some(Expr::Ref(word)) => (word.text.clone(), true),
                    _ => ("any".into(), false),
                };
                Resolved::Singular {
                    component: DofComponent::of(&word),
                    word,
                    named,
                }
            }
            Predicate::Call { name, args, .. } => {
                let rotation = !DIRECTION_PREDICATES.contains(&name.text.as_str());
                let test = match name.text.trim_start_matches("rotation_") {
                    "maintaining" => MotionTest::Maintaining,
                    "detaching" => MotionTest::Detaching,
                    _ => MotionTest::Blocked,
                };
                Resolved::Motion {
                    test,
                    rotation,
                    args: args.clone(),
                }
            }
            Predicate::Transition {
                component,
                from,
                to,
                ..
            } => Resolved::Transition {
                component: DofComponent::of(&component.text),
                from: (DofKind::of(&from.text), from.text.clone()),
                to: (DofKind::of(&to.text), to.text.clone()),
            },
            Predicate::Flag(name) => Resolved::Flag(name.text.clone()),
            Predicate::Not(inner, _) => Resolved::Not(Box::new(Resolved::new(inner))),
            Predicate::And(operands, _) => {
                Resolved::And(operands.iter().map(Resolved::new).collect())
            }
            Predicate::Or(operands, _) => {
                Resolved::Or(operands.iter().map(Resolved::new).collect())
            }
        }
    }
}

/// What a skill's contracts read of a call besides the states' facts: the parameters their
/// motion predicates name (a literal argument is the same in every call) and the flags, each
/// once, in the order the predicates first name them.
#[derive(Debug, Clone, Default)]
pub struct Inputs {
    pub vectors: Vec<Expr>,
    pub flags: Vec<SmallString>,
}

impl Inputs {
    pub fn of(predicates: &[Resolved]) -> Inputs {
        fn collect(predicate: &Resolved, inputs: &mut Inputs) {
            match predicate {
                Resolved::Motion { args, .. } => {
                    for arg in args {
                        let named = |known: &Expr| matches!((known, arg), (Expr::Ref(a), Expr::Ref(b)) if a.text == b.text);
                        if matches!(arg, Expr::Ref(_)) && !inputs.vectors.iter().any(named) {
                            inputs.vectors.push(arg.clone());
                        }
                    }
                }
                Resolved::Flag(name) => {
                    if !inputs.flags.contains(name) {
                        inputs.flags.push(name.clone());
                    }
                }
                Resolved::Not(inner) => collect(inner, inputs),
                Resolved::And(operands) | Resolved::Or(operands) => {
                    operands.iter().for_each(|operand| collect(operand, inputs))
                }
                Resolved::Singular { .. } | Resolved::Transition { .. } => {}
            }
        }
        let mut inputs = Inputs::default();
        predicates
            .iter()
            .for_each(|predicate| collect(predicate, &mut inputs));
        inputs
    }
}

/// Checks a contract's predicate in its skill's scope.
pub fn validate(sink: &mut Sink, scope: Scope, kind: ContractKind, predicate: &Predicate) {
    match predicate {
        Predicate::Call { name, args, span } => {
            let expected: &[Type] = if DIRECTION_PREDICATES.contains(&name.text.as_str()) {
                &[Type::Direction]
            } else if ROTATION_PREDICATES.contains(&name.text.as_str()) {
                &[Type::Direction, Type::Point]
            } else if name.text == "singular" {
                match args.as_slice() {
                    [Expr::Ref(component)] if COMPONENTS.contains(&component.text.as_str()) => {}
                    _ => sink.push(
                        Problem::error(codes::TYPE, "`singular` takes a component")
                            .at(*span, "expected `translation`, `rotation` or `any`")
                            .help("write `singular(translation)`, `singular(rotation)` or `singular(any)`"),
                    ),
                }
                return;
            } else {
                sink.push(
                    Problem::error(codes::NAME, format!("unknown predicate `{}`", name.text))
                        .at(name.span, "not a DOF predicate")
                        .help(match did_you_mean(&name.text, all_predicates()) {
                            Some(close) => format!("did you mean `{close}`?"),
                            None => format!(
                                "the predicates are {}",
                                all_predicates().collect::<Vec<_>>().join(", ")
                            ),
                        }),
                );
                return;
            };
            if args.len() != expected.len() {
                let shape = if expected.len() == 1 {
                    format!("`{}(dir)`", name.text)
                } else {
                    format!("`{}(axis, centre)`", name.text)
                };
                sink.push(
                    Problem::error(
                        codes::ARITY,
                        format!(
                            "`{}` takes {} argument{}, not {}",
                            name.text,
                            expected.len(),
                            if expected.len() == 1 { "" } else { "s" },
                            args.len()
                        ),
                    )
                    .at(*span, "wrong number of arguments")
                    .help(format!("write {shape}")),
                );
                return;
            }
            for (arg, ty) in args.iter().zip(expected) {
                check_value(sink, scope, arg, *ty, &format!("the argument of `{}`", name.text));
            }
        }
        Predicate::Transition {
            component,
            from,
            to,
            span,
        } => {
            if kind == ContractKind::Requires {
                sink.push(
                    Problem::error(codes::TYPE, "`transition` compares the source and the target state")
                        .at(*span, "in a `requires`")
                        .help("a `requires` sees only the source state: move this to an `ensures`"),
                );
            }
            for (word, allowed, what) in [
                (component, COMPONENTS, "component"),
                (from, KINDS, "DOF kind"),
                (to, KINDS, "DOF kind"),
            ] {
                if !allowed.contains(&word.text.as_str()) {
                    sink.push(
                        Problem::error(codes::NAME, format!("unknown {what} `{}`", word.text))
                            .at(word.span, format!("not a {what}"))
                            .help(format!("a {what} is one of {}", allowed.join(", "))),
                    );
                }
            }
            if from.text == to.text {
                sink.push(
                    Problem::error(codes::TYPE, "a transition needs two different DOF kinds")
                        .at(*span, "from and to are the same")
                        .help("write e.g. `transition(translation: maintaining -> detaching)`"),
                );
            }
        }
        Predicate::Flag(name) => match scope.lookup(&name.text) {
            Some(ParamInfo {
                ty: Some(Type::Flag) | None,
                ..
            }) => {}
            Some(param) => sink.push(
                Problem::error(codes::TYPE, format!("`{}` is not a flag", name.text))
                    .at(name.span, format!("`{}` is {}", name.text, param.ty.map_or("unknown", Type::noun)))
                    .help("a bare name in a contract must be a `flag` parameter, e.g. `precise: flag`"),
            ),
            None => sink.push(
                Problem::error(codes::NAME, format!("unknown name `{}`", name.text))
                    .at(name.span, "not a parameter")
                    .help("a bare name in a contract is a `flag` parameter of the skill; a predicate needs arguments, e.g. `maintaining(dir)`"),
            ),
        },
        Predicate::Not(inner, _) => validate(sink, scope, kind, inner),
        Predicate::And(operands, _) | Predicate::Or(operands, _) => {
            for operand in operands {
                validate(sink, scope, kind, operand);
            }
        }
    }
}

/// Resolves a contract's argument expressions to values.
pub trait Values {
    /// A direction (unnormalised, unitless) or a point in millimetres.
    fn vector(&self, expr: &Expr) -> Option<Vector>;
    /// Whether the flag parameter is given.
    fn flag(&self, name: &str) -> bool;
}

/// A named state and its facts.
#[derive(Clone, Copy)]
pub struct NamedFacts<'a> {
    pub name: &'a str,
    pub facts: &'a StateFacts,
}

/// The result of evaluating a predicate, with the reason in words.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict<'p> {
    pub holds: bool,
    pub why: String,
    /// A concrete fix, e.g. a direction that would satisfy the predicate.
    pub suggestion: Option<String>,
    /// The parameter whose value decides the predicate (for the label), as the predicate
    /// names it: borrowed, as most evaluations hold and never read it.
    pub culprit: Option<&'p str>,
    /// The predicate could not be evaluated (an argument has no value): it fails, and so does
    /// its negation.
    pub unresolved: bool,
}

impl<'p> Verdict<'p> {
    fn new(holds: bool, why: impl Into<String>) -> Verdict<'p> {
        Verdict {
            holds,
            why: why.into(),
            suggestion: None,
            culprit: None,
            unresolved: false,
        }
    }

    /// A predicate whose argument `what` has no value: it cannot hold.
    fn unresolved(what: &str, culprit: Option<&'p str>) -> Verdict<'p> {
        let (why, suggestion) = match culprit {
            Some(name) => (
                format!("`{name}` has no value the checker can evaluate, so the contract cannot be checked"),
                format!("the contract needs `{name}` as a {what} written in the call or as a default"),
            ),
            None => (
                format!("the {what} has no value the checker can evaluate, so the contract cannot be checked"),
                format!("give the {what} a literal value"),
            ),
        };
        Verdict {
            holds: false,
            why,
            suggestion: Some(suggestion),
            culprit,
            unresolved: true,
        }
    }
}

/// `format!` only when explaining: the first, boolean pass of a contract builds no text.
macro_rules! why {
    ($explain:expr, $($arg:tt)*) => {
        if $explain { format!($($arg)*) } else { String::new() }
    };
}

/// Formats a number for messages: at most 3 decimals, no trailing zeros.
pub fn num(value: f64) -> String {
    let rounded = (value * 1000.0).round() / 1000.0;
    let rounded = if rounded == 0.0 { 0.0 } else { rounded };
    format!("{rounded}")
}

pub fn vec3(v: &Vector) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

fn culprit_of(expr: &Expr) -> Option<&str> {
    match expr {
        Expr::Ref(name) => Some(name.text.as_str()),
        _ => None,
    }
}

/// Evaluates a predicate: `requires` on the source, `ensures` on the target (and the source for
/// `transition` and for what is new).
pub fn evaluate<'p>(
    predicate: &'p Resolved,
    kind: ContractKind,
    source: NamedFacts,
    target: NamedFacts,
    values: &dyn Values,
    explain: bool,
) -> Verdict<'p> {
    let state = match kind {
        ContractKind::Requires => source,
        ContractKind::Ensures => target,
    };
    match predicate {
        Resolved::Singular {
            component,
            word,
            named,
        } => {
            let mut verdict = singular(state, *component, word, explain);
            verdict.culprit = named.then_some(word.as_str());
            verdict
        }
        Resolved::Motion {
            test,
            rotation,
            args,
        } => {
            let culprit = args.first().and_then(culprit_of);
            let Some(dir) = args.first().and_then(|arg| values.vector(arg)) else {
                return Verdict::unresolved("direction", culprit);
            };
            if dir.norm() <= 1e-12 {
                // Reported as a zero direction already.
                return Verdict::new(true, "the direction is zero");
            }
            let dir = dir.normalize();
            let mut verdict = if *rotation {
                let Some(centre) = args.get(1).and_then(|arg| values.vector(arg)) else {
                    return Verdict::unresolved(
                        "rotation centre",
                        args.get(1).and_then(culprit_of),
                    );
                };
                rotation_predicate(*test, dir, centre, state, source, kind, explain)
            } else {
                translation_predicate(*test, dir, state, source, kind, explain)
            };
            verdict.culprit = verdict.culprit.or(culprit);
            verdict
        }
        Resolved::Transition {
            component,
            from,
            to,
        } => {
            let (holds, why) = transition_holds(
                *component,
                (from.0, &from.1),
                (to.0, &to.1),
                &source.facts.indices,
                &target.facts.indices,
                explain,
            );
            Verdict::new(
                holds,
                why!(
                    explain,
                    "{} → {}: {why}",
                    describe_indices(source),
                    describe_indices(target)
                ),
            )
        }
        Resolved::Flag(name) => {
            let given = values.flag(name);
            Verdict::new(
                given,
                if given {
                    why!(explain, "`{}` is given", name)
                } else {
                    why!(explain, "`{}` is not given", name)
                },
            )
        }
        Resolved::Not(inner) => {
            let inner = evaluate(inner, kind, source, target, values, explain);
            Verdict {
                holds: !inner.holds && !inner.unresolved,
                ..inner
            }
        }
        Resolved::And(operands) => {
            let mut last = Verdict::new(true, "");
            for operand in operands {
                last = evaluate(operand, kind, source, target, values, explain);
                if !last.holds {
                    return last;
                }
            }
            last
        }
        Resolved::Or(operands) => {
            let mut verdicts: Vec<Verdict> = Vec::new();
            for operand in operands {
                let verdict = evaluate(operand, kind, source, target, values, explain);
                if verdict.holds {
                    return verdict;
                }
                verdicts.push(verdict);
            }
            Verdict {
                holds: false,
                why: verdicts
                    .iter()
                    .map(|verdict| verdict.why.as_str())
                    .collect::<Vec<_>>()
                    .join("; "),
                suggestion: verdicts
                    .iter()
                    .find_map(|verdict| verdict.suggestion.clone()),
                culprit: verdicts.iter().find_map(|verdict| verdict.culprit),
                unresolved: verdicts.iter().any(|verdict| verdict.unresolved),
            }
        }
    }
}

pub fn describe_indices(state: NamedFacts) -> String {
    // The indices' Display includes the singular counts when there are any.
    format!("`{}` {}", state.name, state.facts.indices)
}

fn describe_contact(contact: &ContactFact) -> String {
    format!(
        "the contact at {} (normal {})",
        vec3(&contact.point.coords),
        vec3(&contact.normal)
    )
}

fn singular(
    state: NamedFacts,
    component: DofComponent,
    word: &str,
    explain: bool,
) -> Verdict<'static> {
    let [t, r] = state.facts.indices.singular;
    let count = match component {
        DofComponent::Translation => t,
        DofComponent::Rotation => r,
        DofComponent::Any => t + r,
    };
    Verdict::new(
        count > 0,
        why!(explain, "`{}` has {count} singular {word} DOF", state.name),
    )
}

/// `n · motion` of a contact: the rate at which the motion opens (> 0) or closes (< 0) it,
/// and the tolerance of "zero" for that contact. Computed where needed, as it is cheaper than
/// collecting the rates of a predicate into a vector.
type Rate<'r> = &'r dyn Fn(&ContactFact) -> (f64, f64);

/// A motion is feasible when no regular contact closes and every singular group has an
/// alternative that does not close. Returns the first obstacle.
fn obstacle<'a>(contacts: &'a [ContactFact], rate: Rate) -> Option<(&'a ContactFact, f64)> {
    let mut groups: HashMap<usize, Vec<(&ContactFact, f64, f64)>> = HashMap::new();
    for contact in contacts {
        let (rate, tol) = rate(contact);
        match contact.group {
            None if rate < -tol => return Some((contact, rate)),
            None => {}
            Some(group) => groups.entry(group).or_default().push((contact, rate, tol)),
        }
    }
    let mut keys: Vec<usize> = groups.keys().copied().collect();
    keys.sort_unstable();
    for key in keys {
        let alternatives = &groups[&key];
        if alternatives.iter().all(|(_, rate, tol)| *rate < -*tol) {
            return alternatives
                .first()
                .map(|(contact, rate, _)| (*contact, *rate));
        }
    }
    None
}

fn is_new(contact: &ContactFact, source: &StateFacts) -> bool {
    !source
        .contacts
        .iter()
        .any(|old| old.features == contact.features)
}

/// The state a predicate is evaluated on, the source (to tell new contacts) and the clause.
#[derive(Clone, Copy)]
struct Situation<'a> {
    state: NamedFacts<'a>,
    source: NamedFacts<'a>,
    kind: ContractKind,
    /// Whether to spell out why (only when reporting a failure).
    explain: bool,
}

fn motion_verdict(
    test: MotionTest,
    what: &str,
    rate: Rate,
    situation: Situation,
    tangent: Option<Vector>,
    into_new: impl Fn(&ContactFact) -> Option<String>,
) -> Verdict<'static> {
    let Situation {
        state,
        source,
        kind,
        explain,
    } = situation;
    let contacts = &state.facts.contacts;
    match test {
        MotionTest::Maintaining => {
            let breaking = contacts
                .iter()
                .filter(|contact| contact.group.is_none())
                .map(|contact| (contact, rate(contact)))
                .find(|(_, (rate, tol))| rate.abs() > *tol);
            match breaking {
                None => Verdict::new(
                    true,
                    why!(explain, "{what} keeps every contact of `{}`", state.name),
                ),
                Some((contact, (rate, _))) => {
                    let effect = if rate < 0.0 {
                        "presses into"
                    } else {
                        "lifts off"
                    };
                    let mut verdict = Verdict::new(
                        false,
                        why!(
                            explain,
                            "{what} {effect} {} of `{}` (rate {})",
                            describe_contact(contact),
                            state.name,
                            num(rate)
                        ),
                    );
                    verdict.suggestion = tangent.map(|tangent| {
                        why!(
                            explain,
                            "the part tangent to every contact is {}",
                            vec3(&tangent)
                        )
                    });
                    verdict
                }
            }
        }
        MotionTest::Detaching => match obstacle(contacts, rate) {
            Some((contact, rate)) => Verdict::new(
                false,
                why!(
                    explain,
                    "{what} presses into {} of `{}` (rate {})",
                    describe_contact(contact),
                    state.name,
                    num(rate)
                ),
            ),
            None => {
                let lifts = contacts.iter().any(|contact| {
                    let (rate, tol) = rate(contact);
                    rate > tol
                });
                if lifts {
                    Verdict::new(
                        true,
                        why!(explain, "{what} lifts off a contact of `{}`", state.name),
                    )
                } else {
                    let mut verdict = Verdict::new(
                        false,
                        why!(explain, "{what} lifts off no contact of `{}`", state.name),
                    );
                    verdict.suggestion = state.facts.contacts.first().map(|contact| {
                        why!(
                            explain,
                            "moving along {}, the normal of the contact at {}, lifts it off",
                            vec3(&contact.normal),
                            vec3(&contact.point.coords)
                        )
                    });
                    verdict
                }
            }
        },
        MotionTest::Blocked => match obstacle(contacts, rate) {
            Some((contact, rate)) => Verdict::new(
                true,
                why!(
                    explain,
                    "{} of `{}` opposes {what} (rate {})",
                    describe_contact(contact),
                    state.name,
                    num(rate)
                ),
            ),
            None => {
                let new = if kind == ContractKind::Ensures {
                    contacts
                        .iter()
                        .find(|contact| is_new(contact, source.facts))
                } else {
                    None
                };
                let mut verdict = if kind == ContractKind::Ensures && new.is_none() {
                    Verdict::new(
                        false,
                        why!(
                            explain,
                            "`{}` has no contact that `{}` lacks, so nothing stops {what}",
                            state.name,
                            source.name
                        ),
                    )
                } else if let Some(contact) = new {
                    let (rate, _) = rate(contact);
                    Verdict::new(
                        false,
                        why!(
                            explain,
                            "the new {} in `{}` does not oppose {what}: the motion {} it (rate {})",
                            describe_contact(contact).trim_start_matches("the "),
                            state.name,
                            if rate > 0.0 { "leaves" } else { "slides along" },
                            num(rate)
                        ),
                    )
                } else {
                    Verdict::new(
                        false,
                        why!(explain, "no contact of `{}` opposes {what}", state.name),
                    )
                };
                verdict.suggestion = new.and_then(into_new);
                verdict
            }
        },
    }
}

fn translation_predicate(
    test: MotionTest,
    dir: Vector,
    state: NamedFacts,
    source: NamedFacts,
    kind: ContractKind,
    explain: bool,
) -> Verdict<'static> {
    let rate = |contact: &ContactFact| (contact.normal.dot(&dir), DIRECTION_TOLERANCE);
    // The part of `dir` tangent to every regular contact (Gram–Schmidt on the normals), for
    // the suggestion of a failure only.
    let tangent = explain.then(|| tangent_part(dir, state.facts)).flatten();
    motion_verdict(
        test,
        &why!(explain, "moving along {}", vec3(&dir)),
        &rate,
        Situation {
            state,
            source,
            kind,
            explain,
        },
        tangent,
        |contact| {
            Some(why!(
                explain,
                "a direction into it is {}",
                vec3(&(-contact.normal.into_inner()))
            ))
        },
    )
}

/// The part of `dir` tangent to every regular contact of `facts`, normalised, if any.
fn tangent_part(dir: Vector, facts: &StateFacts) -> Option<Vector> {
    let mut basis: Vec<Vector> = Vec::new();
    for contact in facts.contacts.iter().filter(|c| c.group.is_none()) {
        let mut n = contact.normal.into_inner();
        for b in &basis {
            n -= *b * b.dot(&n);
        }
        if n.norm() > 1e-9 {
            basis.push(n.normalize());
        }
    }
    let mut tangent = dir;
    for b in &basis {
        tangent -= *b * b.dot(&tangent);
    }
    (tangent.norm() > 1e-6).then(|| tangent.normalize())
}

fn rotation_predicate(
    test: MotionTest,
    axis: Vector,
    centre: Vector,
    state: NamedFacts,
    source: NamedFacts,
    kind: ContractKind,
    explain: bool,
) -> Verdict<'static> {
    let rate = |contact: &ContactFact| {
        let lever = contact.point.coords - centre;
        let velocity = axis.cross(&lever);
        (
            contact.normal.dot(&velocity),
            DIRECTION_TOLERANCE * lever.norm().max(1.0),
        )
    };
    motion_verdict(
        test,
        &why!(
            explain,
            "rotating about {} through {} mm",
            vec3(&axis),
            vec3(&centre)
        ),
        &rate,
        Situation {
            state,
            source,
            kind,
            explain,
        },
        None,
        |_| Some("reverse the axis to rotate the other way".to_string()),
    )
}

fn triple_of(indices: &DofIndices, component: usize) -> Triple {
    if component == 0 {
        indices.translation
    } else {
        indices.rotation
    }
}

fn count(triple: Triple, kind: DofKind) -> usize {
    match kind {
        DofKind::Maintaining => triple.maintaining,
        DofKind::Detaching => triple.detaching,
        DofKind::Constraining | DofKind::Singular => triple.constraining,
    }
}

/// Whether the indices change as `from -> to` in `component` (translation, rotation or any):
/// - regular kinds `a -> b`: the count of `a` falls and the count of `b` grows;
/// - `maintaining -> singular`: the restricted DOF grows and the target has singular DOFs
///   (singular DOFs are counted as maintaining, so the maintaining count need not fall);
/// - `singular -> b`: the source has singular DOFs and the count of `b` grows;
/// - `a -> singular` for another `a`: the count of `a` falls and the target has singular DOFs.
///
/// The kinds come with their words, for the explanation.
pub fn transition_holds(
    component: DofComponent,
    (from, from_word): (DofKind, &str),
    (to, to_word): (DofKind, &str),
    source: &DofIndices,
    target: &DofIndices,
    explain: bool,
) -> (bool, String) {
    let components: &[(usize, &str)] = match component {
        DofComponent::Translation => &[(0, "translation")],
        DofComponent::Rotation => &[(1, "rotation")],
        DofComponent::Any => &[(0, "translation"), (1, "rotation")],
    };
    let mut reasons = Vec::new();
    for &(index, label) in components {
        let (s, t) = (triple_of(source, index), triple_of(target, index));
        let restricted = (source.restricted[index], target.restricted[index]);
        let singular = (source.singular[index], target.singular[index]);
        let (holds, why) = match (from, to) {
            (DofKind::Maintaining, DofKind::Singular) => (
                restricted.1 > restricted.0 && singular.1 > 0,
                why!(
                    explain,
                    "{label}: restricted {} → {}, singular {} → {}",
                    restricted.0,
                    restricted.1,
                    singular.0,
                    singular.1
                ),
            ),
            (DofKind::Singular, to) => (
                singular.0 > 0 && count(t, to) > count(s, to),
                why!(
                    explain,
                    "{label}: singular {} in the source, {to_word} {} → {}",
                    singular.0,
                    count(s, to),
                    count(t, to)
                ),
            ),
            (from, DofKind::Singular) => (
                count(t, from) < count(s, from) && singular.1 > 0,
                why!(
                    explain,
                    "{label}: {from_word} {} → {}, singular {} → {}",
                    count(s, from),
                    count(t, from),
                    singular.0,
                    singular.1
                ),
            ),
            (from, to) => (
                count(t, from) < count(s, from) && count(t, to) > count(s, to),
                why!(
                    explain,
                    "{label}: {from_word} {} → {}, {to_word} {} → {}",
                    count(s, from),
                    count(t, from),
                    count(s, to),
                    count(t, to)
                ),
            ),
        };
        if holds {
            return (true, why);
        }
        if explain {
            reasons.push(why);
        }
    }
    (false, reasons.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values that resolve nothing: every argument is missing.
    struct Nothing;

    impl Values for Nothing {
        fn vector(&self, _expr: &Expr) -> Option<Vector> {
            None
        }
        fn flag(&self, _name: &str) -> bool {
            false
        }
    }

    #[test]
    fn a_predicate_whose_direction_has_no_value_fails_and_so_does_its_negation() {
        let facts = StateFacts {
            indices: DofIndices::new([3, 0, 0], [3, 0, 0], [0, 0], [0, 0]),
            contacts: Vec::new(),
        };
        let state = NamedFacts {
            name: "free",
            facts: &facts,
        };
        let dir = Name {
            text: "dir".into(),
            span: Span::default(),
        };
        let maintaining = Predicate::Call {
            name: Name {
                text: "maintaining".into(),
                span: Span::default(),
            },
            args: vec![Expr::Ref(dir)],
            span: Span::default(),
        };
        let requires = |predicate: &Predicate| {
            let resolved = Resolved::new(predicate);
            let verdict = evaluate(
                &resolved,
                ContractKind::Requires,
                state,
                state,
                &Nothing,
                true,
            );
            (
                verdict.holds,
                verdict.why,
                verdict.culprit.map(str::to_string),
            )
        };
        let (holds, why, culprit) = requires(&maintaining);
        assert!(!holds);
        assert!(why.contains("`dir`"), "{why}");
        assert_eq!(culprit.as_deref(), Some("dir"));
        let negated = Predicate::Not(Box::new(maintaining), Span::default());
        assert!(!requires(&negated).0);
    }

    #[test]
    fn transitions_follow_the_design_table() {
        let transition_holds = |component, from, to, source, target, explain| {
            super::transition_holds(
                DofComponent::of(component),
                (DofKind::of(from), from),
                (DofKind::of(to), to),
                source,
                target,
                explain,
            )
        };
        let free = DofIndices::new([3, 0, 0], [3, 0, 0], [0, 0], [0, 0]);
        let vertex = DofIndices::new([2, 1, 0], [3, 0, 0], [1, 0], [0, 0]);
        assert!(
            transition_holds(
                "translation",
                "maintaining",
                "detaching",
                &free,
                &vertex,
                true
            )
            .0
        );
        assert!(!transition_holds("rotation", "maintaining", "detaching", &free, &vertex, true).0);
        assert!(transition_holds("any", "detaching", "maintaining", &vertex, &free, true).0);
        // A vertex reaching an edge: singular, restricted translation grows.
        let on_edge = DofIndices::new([2, 1, 0], [3, 0, 0], [2, 0], [1, 0]);
        assert!(
            transition_holds(
                "translation",
                "maintaining",
                "singular",
                &vertex,
                &on_edge,
                true
            )
            .0
        );
        let seated = DofIndices::new([1, 1, 1], [0, 1, 2], [2, 3], [0, 0]);
        assert!(transition_holds("any", "singular", "constraining", &on_edge, &seated, true).0);
        assert!(!transition_holds("any", "singular", "constraining", &vertex, &seated, true).0);
    }
}
