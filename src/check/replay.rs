//! The replay over the program: each call's arguments bound to its skill's parameters, the
//! effective `until` condition compared with the task's guards, statements that can never run,
//! and the DOF replay (docs/language.md) (contracts evaluated on the source and target states).

use std::borrow::Borrow;
use std::rc::Rc;

use crate::geom::{na, Pose, Vector};
use crate::lang::ast::*;
use crate::lang::diagnostic::{codes, Problem};
use crate::lang::format::{format_condition, format_predicate};
use crate::lang::small_string::SmallString;
use crate::lang::units::Dimension;

use super::contracts::{self, describe_indices, num, NamedFacts, Values};
use super::facts::{StateFacts, StateGeometry};
use super::names::NameMap;
use super::repeats::{names_parameter, CleanConditions, Repeats};
use super::skills::{Registry, SkillInfo};
use super::types::{is_magnitude, Sink};

/// How deep references may chain (`until` → default → parameter …) before giving up.
const MAX_RESOLVE: usize = 16;

/// A call's arguments bound to its skill's parameters.
pub struct Binding<'a> {
    pub skill: &'a SkillInfo,
    pub call: &'a Call,
}

/// An expression and whether it is written in the call (so that a label can point at it).
#[derive(Clone, Copy)]
struct Resolved<'a> {
    expr: &'a Expr,
    in_call: bool,
}

impl<'a> Binding<'a> {
    /// The value of the parameter `param`: the call's argument, or the skill's default. (A
    /// name of the program, a `SmallString`, compares in a few word compares, not `memcmp`.)
    fn value_of<P>(&self, param: &P) -> Option<Resolved<'a>>
    where
        P: ?Sized + Borrow<str>,
        SmallString: PartialEq<P>,
    {
        if let Some(arg) = self.call.args.iter().find(|arg| arg.name.text == *param) {
            return Some(Resolved {
                expr: &arg.value,
                in_call: true,
            });
        }
        self.skill
            .param(param.borrow())?
            .default
            .as_ref()
            .map(|expr| Resolved {
                expr,
                in_call: false,
            })
    }

    /// Follows parameter references to a literal.
    fn resolve(&self, mut current: Resolved<'a>) -> Option<Resolved<'a>> {
        for _ in 0..MAX_RESOLVE {
            match current.expr {
                Expr::Ref(name) => current = self.value_of(&name.text)?,
                _ => return Some(current),
            }
        }
        None
    }

    fn resolve_expr(&self, expr: &'a Expr, in_call: bool) -> Option<Resolved<'a>> {
        self.resolve(Resolved { expr, in_call })
    }

    /// The `until` condition in effect: the call's, or the skill's default.
    fn until(&self) -> Option<(&'a Condition, bool)> {
        if let Some(until) = &self.call.until {
            return Some((until, true));
        }
        // No argument is named `until` (the word starts the clause): the default is in effect.
        let default = self.skill.params[self.skill.until?].default.as_ref()?;
        let resolved = self.resolve_expr(default, false)?;
        match resolved.expr {
            Expr::Condition(condition) => Some((condition, resolved.in_call)),
            _ => None,
        }
    }

    /// The span of the argument for `param` when the call writes it.
    fn arg_span(&self, param: &str) -> Option<Span> {
        self.call
            .args
            .iter()
            .find(|arg| arg.name.text == param)
            .map(|arg| arg.span)
    }

    /// A condition reference resolved to the condition it names.
    fn condition_of(&self, name: &Name, in_call: bool) -> Option<(&'a Condition, bool)> {
        let value = if in_call {
            None
        } else {
            self.value_of(&name.text)
        }?;
        let resolved = self.resolve(value)?;
        match resolved.expr {
            Expr::Condition(condition) => Some((condition, resolved.in_call)),
            _ => None,
        }
    }
}

fn vector_value(expr: &Expr) -> Option<Vector> {
    match expr {
        Expr::Vector(vector) => {
            let [x, y, z] = vector.components;
            let convert = |value: f64| vector.unit.map_or(value, |unit| unit.to_base(value));
            Some(Vector::new(convert(x), convert(y), convert(z)))
        }
        _ => None,
    }
}

impl Values for Binding<'_> {
    fn vector(&self, expr: &Expr) -> Option<Vector> {
        // Contract arguments live in the skill's declaration.
        let resolved = match expr {
            Expr::Ref(name) => self.resolve(self.value_of(&name.text)?)?,
            other => Resolved {
                expr: other,
                in_call: false,
            },
        };
        vector_value(resolved.expr)
    }
    fn flag(&self, name: &str) -> bool {
        self.call
            .flag
            .as_ref()
            .is_some_and(|flag| flag.text == name)
    }
}

/// A limit a guard puts on a measure: the task aborts above it.
struct GuardLimit {
    dimension: Dimension,
    limit: f64,
    text: String,
    span: Span,
}

/// The force and torque magnitudes the task's guards abort at.
fn guard_limits(task: &TaskDecl) -> Vec<GuardLimit> {
    fn collect(condition: &Condition, out: &mut Vec<GuardLimit>) {
        match condition {
            Condition::Or(operands, _) => operands.iter().for_each(|c| collect(c, out)),
            Condition::Compare(comparison)
                if is_magnitude(&comparison.measure)
                    && matches!(comparison.op, CompareOp::Greater | CompareOp::GreaterEqual) =>
            {
                let dimension = match comparison.measure {
                    Measure::Force { .. } => Dimension::Force,
                    Measure::Torque { .. } => Dimension::Torque,
                    _ => return,
                };
                if let Expr::Quantity(Quantity {
                    value,
                    unit: Some(unit),
                    ..
                }) = &comparison.value
                {
                    if unit.dimension() == dimension {
                        out.push(GuardLimit {
                            dimension,
                            limit: unit.to_base(*value),
                            text: format_condition(condition),
                            span: comparison.span,
                        });
                    }
                }
            }
            _ => {}
        }
    }
    let mut limits = Vec::new();
    for item in task.body.items() {
        if let TaskItem::Guard(guard) = item {
            collect(&guard.condition, &mut limits);
        }
    }
    limits
}

/// A threshold of an `until` condition that the motion must reach.
struct Reach {
    dimension: Dimension,
    text: String,
    span: Option<Span>,
}

/// The force or torque threshold that every way of satisfying `condition` has to exceed,
/// if it is at or above a guard limit (so the guard always fires first).
fn blocked_by_guard(
    condition: &Condition,
    in_call: bool,
    binding: Option<&Binding>,
    limits: &[GuardLimit],
    depth: usize,
) -> Option<(Reach, usize)> {
    if depth > MAX_RESOLVE {
        return None;
    }
    match condition {
        Condition::Compare(comparison) => {
            if !matches!(comparison.op, CompareOp::Greater | CompareOp::GreaterEqual) {
                return None;
            }
            let dimension = match comparison.measure {
                Measure::Force { .. } => Dimension::Force,
                Measure::Torque { .. } => Dimension::Torque,
                _ => return None,
            };
            let resolved = match binding {
                Some(binding) => binding.resolve_expr(&comparison.value, in_call)?,
                None => Resolved {
                    expr: &comparison.value,
                    in_call,
                },
            };
            let Expr::Quantity(Quantity {
                value,
                unit: Some(unit),
                span,
            }) = resolved.expr
            else {
                return None;
            };
            if unit.dimension() != dimension {
                return None;
            }
            let value = unit.to_base(*value);
            let (index, _) = limits
                .iter()
                .enumerate()
                .filter(|(_, limit)| limit.dimension == dimension && value >= limit.limit)
                .min_by(|a, b| a.1.limit.total_cmp(&b.1.limit))?;
            Some((
                Reach {
                    dimension,
                    text: format!("{} {}", num(value), dimension.base_symbol()),
                    span: resolved.in_call.then_some(*span),
                },
                index,
            ))
        }
        Condition::And(operands, _) => operands
            .iter()
            .find_map(|c| blocked_by_guard(c, in_call, binding, limits, depth + 1)),
        Condition::Or(operands, _) => {
            let all: Vec<_> = operands
                .iter()
                .map(|c| blocked_by_guard(c, in_call, binding, limits, depth + 1))
                .collect();
            if all.iter().all(Option::is_some) {
                all.into_iter().next().flatten()
            } else {
                None
            }
        }
        Condition::Not(..) => None,
        Condition::Ref(name) => {
            let (inner, inner_in_call) = binding?.condition_of(name, in_call)?;
            blocked_by_guard(inner, inner_in_call, binding, limits, depth + 1)
        }
    }
}

/// Bounds per measure, to find conjunctions that can never hold.
#[derive(Clone, Copy)]
struct Interval {
    low: f64,
    low_open: bool,
    high: f64,
    high_open: bool,
}

impl Interval {
    /// From `floor` (a magnitude's zero, or minus infinity) to infinity.
    fn above(floor: f64) -> Interval {
        Interval {
            low: floor,
            low_open: false,
            high: f64::INFINITY,
            high_open: false,
        }
    }

    /// Narrows the interval to the values that satisfy `op value` too.
    fn narrow(&mut self, op: CompareOp, value: f64) {
        match op {
            CompareOp::Greater => self.raise(value, true),
            CompareOp::GreaterEqual => self.raise(value, false),
            CompareOp::Less => self.lower(value, true),
            CompareOp::LessEqual => self.lower(value, false),
            CompareOp::Equal => {
                self.raise(value, false);
                self.lower(value, false);
            }
            CompareOp::NotEqual => {}
        }
    }

    fn raise(&mut self, low: f64, open: bool) {
        if low > self.low || (low == self.low && open) {
            self.low = low;
            self.low_open = open;
        }
    }

    fn lower(&mut self, high: f64, open: bool) {
        if high < self.high || (high == self.high && open) {
            self.high = high;
            self.high_open = open;
        }
    }

    fn is_empty(&self) -> bool {
        self.low > self.high || (self.low == self.high && (self.low_open || self.high_open))
    }
}

/// A measure's keyword and, for a force along or a torque about a direction, that direction.
type BoundKey = (&'static str, Option<[u64; 3]>);

/// Whether `condition` can never hold: a magnitude below zero, or bounds on one measure that
/// exclude each other.
fn never_holds(
    condition: &Condition,
    in_call: bool,
    binding: Option<&Binding>,
    depth: usize,
) -> bool {
    if depth > MAX_RESOLVE {
        return false;
    }
    match condition {
        Condition::Or(operands, _) => operands
            .iter()
            .all(|c| never_holds(c, in_call, binding, depth + 1)),
        Condition::Not(..) => false,
        Condition::Ref(name) => match binding.and_then(|b| b.condition_of(name, in_call)) {
            Some((inner, inner_in_call)) => never_holds(inner, inner_in_call, binding, depth + 1),
            None => false,
        },
        // A lone comparison bounds one measure: its interval alone, without gathering bounds.
        Condition::Compare(comparison) => {
            bound_of(comparison, in_call, binding).is_some_and(|(_, floor, value)| {
                let mut interval = Interval::above(floor);
                interval.narrow(comparison.op, value);
                interval.is_empty()
            })
        }
        Condition::And(..) => {
            let mut nested_never = false;
            for_each_conjunct(condition, &mut |c| {
                nested_never = nested_never
                    || (!matches!(c, Condition::Compare(_))
                        && never_holds(c, in_call, binding, depth + 1));
            });
            if nested_never {
                return true;
            }
            let mut bounds = Bounds::default();
            for_each_conjunct(condition, &mut |operand| {
                let Condition::Compare(comparison) = operand else {
                    return;
                };
                if let Some((key, floor, value)) = bound_of(comparison, in_call, binding) {
                    bounds.of(key, floor).narrow(comparison.op, value);
                }
            });
            bounds.any_empty()
        }
    }
}

/// What `comparison` bounds (its measure's key and floor) and the value it compares with, in
/// base units; `None` when the value or the direction is no literal.
fn bound_of(
    comparison: &Comparison,
    in_call: bool,
    binding: Option<&Binding>,
) -> Option<(BoundKey, f64, f64)> {
    let resolved = match binding {
        Some(binding) => binding.resolve_expr(&comparison.value, in_call)?,
        None => Resolved {
            expr: &comparison.value,
            in_call,
        },
    };
    let Expr::Quantity(quantity) = resolved.expr else {
        return None;
    };
    let value = quantity
        .unit
        .map_or(quantity.value, |unit| unit.to_base(quantity.value));
    // The direction's bits: equal exactly when the printed vectors are equal (values are
    // finite).
    let direction = match &comparison.measure {
        Measure::Force { along: Some(e), .. } | Measure::Torque { about: Some(e), .. } => {
            let v = vector_value(e)?;
            Some([v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
        }
        _ => None,
    };
    let floor = if is_magnitude(&comparison.measure) {
        0.0
    } else {
        f64::NEG_INFINITY
    };
    Some(((comparison.measure.keyword(), direction), floor, value))
}

/// Calls `visit` on each operand of the `and`s at the top of `condition`, in order (on the
/// condition itself when it is no `and`).
fn for_each_conjunct<'c>(condition: &'c Condition, visit: &mut dyn FnMut(&'c Condition)) {
    match condition {
        Condition::And(operands, _) => operands.iter().for_each(|c| for_each_conjunct(c, visit)),
        other => visit(other),
    }
}

/// How many measures' bounds [`Bounds`] keeps without allocating: a condition has few.
const INLINE_BOUNDS: usize = 4;

/// The bounds of a conjunction per measure (and its direction), searched linearly.
#[derive(Default)]
struct Bounds {
    inline: [Option<(BoundKey, Interval)>; INLINE_BOUNDS],
    more: Vec<(BoundKey, Interval)>,
}

impl Bounds {
    /// The interval of `key`, from `floor` to infinity when it is new.
    fn of(&mut self, key: BoundKey, floor: f64) -> &mut Interval {
        let fresh = Interval::above(floor);
        let index = self
            .inline
            .iter()
            .position(|slot| slot.as_ref().is_none_or(|(k, _)| *k == key));
        if let Some(index) = index {
            return &mut self.inline[index].get_or_insert((key, fresh)).1;
        }
        let index = match self.more.iter().position(|(k, _)| *k == key) {
            Some(index) => index,
            None => {
                self.more.push((key, fresh));
                self.more.len() - 1
            }
        };
        &mut self.more[index].1
    }

    fn any_empty(&self) -> bool {
        self.inline
            .iter()
            .flatten()
            .chain(&self.more)
            .any(|(_, interval)| interval.is_empty())
    }
}

/// The checks that need a call bound to its skill, for every statement of the program's tasks.
pub struct Replay<'a, 's, 'g> {
    pub sink: Sink<'s>,
    pub registry: &'a Registry<'a>,
    pub states: NameMap<&'a str, &'a StateDecl>,
    /// `None` when no geometry is available: the DOF replay is skipped.
    pub geometry: Option<&'g mut dyn StateGeometry>,
    /// Check the `requires` contracts of a call without `-> target` on its source state (the
    /// REPL's ad-hoc statements); `apo check` checks contracts only between two states.
    pub requires_without_target: bool,
    facts: NameMap<String, Option<Rc<StateFacts>>>,
    /// The last two states looked up, newest first: a statement's source is the previous
    /// statement's target, so most lookups find their state here without hashing its name.
    recent: [Option<RecentFacts<'a>>; 2],
    /// The latest contract checks that found no problem, at most [`REMEMBERED_CONTRACTS`]
    /// (the oldest replaced first, at `oldest_clean`): a call whose contracts read the same
    /// is not evaluated again.
    clean_contracts: Vec<ContractsKey<'a>>,
    oldest_clean: usize,
    /// The `until` conditions written in the current task's statements, naming no parameter,
    /// that the guards do not block and that can hold: their checks read nothing else.
    clean_untils: CleanConditions<'s>,
}

/// How many clean contract checks the replay remembers: a task's calls of a few skills
/// between a few states, with a few directions.
const REMEMBERED_CONTRACTS: usize = 16;

/// How many values of a call a contract check is remembered by, at most (a skill's contracts
/// read one or two; a skill whose contracts read more is checked every time).
const KEYED_VALUES: usize = 4;

/// All that a call's contracts read: its skill, its states (whose facts are the replay's,
/// by name, compared as written: in a few word compares), the values of the parameters
/// [`contracts::Inputs`] lists (their bits) and its flags (a bit each).
struct ContractsKey<'a> {
    skill: *const SkillInfo,
    source: &'a SmallString,
    target: Option<&'a SmallString>,
    /// The first `keyed` are the values read (the skill's: the same skill, the same number).
    vectors: [Option<[u64; 3]>; KEYED_VALUES],
    keyed: usize,
    flags: u64,
}

impl PartialEq for ContractsKey<'_> {
    /// The values read compared one by one (all the slots at once were a call of a loop).
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        self.skill == other.skill
            && self.source == other.source
            && self.target == other.target
            && self.flags == other.flags
            && self.keyed == other.keyed
            && (0..self.keyed.min(KEYED_VALUES))
                .all(|slot| self.vectors[slot] == other.vectors[slot])
    }
}

impl<'a> ContractsKey<'a> {
    fn of(
        binding: &Binding<'a>,
        source: &'a SmallString,
        target: Option<&'a SmallString>,
    ) -> Option<Self> {
        let inputs = &binding.skill.contract_inputs;
        if inputs.vectors.len() > KEYED_VALUES || inputs.flags.len() > 64 {
            return None;
        }
        let mut vectors = [None; KEYED_VALUES];
        for (slot, expr) in vectors.iter_mut().zip(&inputs.vectors) {
            *slot = binding
                .vector(expr)
                .map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]);
        }
        let mut flags = 0;
        for (bit, flag) in inputs.flags.iter().enumerate() {
            if binding.flag(flag) {
                flags |= 1 << bit;
            }
        }
        Some(ContractsKey {
            skill: binding.skill,
            source,
            target,
            vectors,
            keyed: inputs.vectors.len(),
            flags,
        })
    }
}

/// A state's name and its facts (`None`: the state cannot be analysed).
type RecentFacts<'a> = (&'a str, Option<Rc<StateFacts>>);

impl<'a, 's, 'g> Replay<'a, 's, 'g> {
    pub fn new(
        sink: Sink<'s>,
        registry: &'a Registry<'a>,
        states: NameMap<&'a str, &'a StateDecl>,
        geometry: Option<&'g mut dyn StateGeometry>,
    ) -> Replay<'a, 's, 'g> {
        let text = sink.file.text();
        Replay {
            sink,
            registry,
            states,
            geometry,
            requires_without_target: false,
            facts: NameMap::default(),
            recent: [None, None],
            clean_contracts: Vec::new(),
            oldest_clean: 0,
            clean_untils: CleanConditions::new(text),
        }
    }

    /// The facts of a state, analysed once; a failure is reported once, at the state.
    fn facts(&mut self, name: &'a str) -> Option<Rc<StateFacts>> {
        match &self.recent {
            [Some((recent, facts)), _] if *recent == name => return facts.clone(),
            [_, Some((recent, facts))] if *recent == name => {
                let facts = facts.clone();
                self.recent.swap(0, 1);
                return facts;
            }
            _ => {}
        }
        let facts = match self.facts.get(name) {
            Some(known) => known.clone(),
            None => {
                let computed = self.compute_facts(name);
                self.facts.insert(name.to_string(), computed.clone());
                computed
            }
        };
        self.recent = [Some((name, facts.clone())), self.recent[0].take()];
        facts
    }

    fn compute_facts(&mut self, name: &str) -> Option<Rc<StateFacts>> {
        let state = *self.states.get(name)?;
        let pose = state_pose(state)?;
        let geometry = self.geometry.as_mut()?;
        match geometry.analyze(&pose) {
            Ok(facts) => Some(Rc::new(facts)),
            Err(failure) => {
                self.sink.push(
                    Problem::error(
                        codes::GEOMETRY,
                        format!("the state `{name}` cannot be analysed: {failure}"),
                    )
                    .at(state.position.span, "at this pose")
                    .help("check the pose against the scene: the held object must touch the environment within the scene's tolerance, or be free"),
                );
                None
            }
        }
    }

    /// Compares every `expect` with the recomputed indices.
    pub fn check_expectations(&mut self, states: &[&'a StateDecl]) {
        if self.geometry.is_none() {
            return;
        }
        for state in states {
            let Some(expect) = &state.expect else {
                continue;
            };
            let Some(facts) = self.facts(&state.name.text) else {
                continue;
            };
            let indices = facts.indices;
            let t = indices.translation;
            let r = indices.rotation;
            let matches = expect.translation == [t.maintaining, t.detaching, t.constraining]
                && expect.rotation == [r.maintaining, r.detaching, r.constraining]
                && expect
                    .restricted
                    .is_none_or(|restricted| restricted == indices.restricted)
                && expect
                    .singular
                    .is_none_or(|singular| singular == indices.singular);
            if !matches {
                let mut actual = format!(
                    "t({},{},{}) r({},{},{})",
                    t.maintaining,
                    t.detaching,
                    t.constraining,
                    r.maintaining,
                    r.detaching,
                    r.constraining
                );
                if expect.restricted.is_some() {
                    actual.push_str(&format!(
                        " restricted({},{})",
                        indices.restricted[0], indices.restricted[1]
                    ));
                }
                if expect.singular.is_some() {
                    actual.push_str(&format!(
                        " singular({},{})",
                        indices.singular[0], indices.singular[1]
                    ));
                }
                self.sink.push(
                    Problem::error(
                        codes::INDICES,
                        format!(
                            "the state `{}` has the indices {actual}, not the expected ones",
                            state.name.text
                        ),
                    )
                    .at(expect.span, format!("the scene geometry gives {actual}"))
                    .help(format!(
                        "write `expect {actual}` if the pose is right, or correct the pose"
                    )),
                );
            }
        }
    }

    /// Replays one task: guard thresholds, unreachable statements and contracts. A repeat of
    /// a call (`repeats`) from the same source state as a replay of it that found no problem
    /// is not replayed: it reads the same skill, values, facts and guards.
    pub fn task(&mut self, task: &'a TaskDecl, repeats: &Repeats) {
        let limits = guard_limits(task);
        // Their checks read the task's guards.
        self.clean_untils = CleanConditions::new(self.sink.file.text());
        let mut current: Option<&'a Name> = Some(&task.from);
        let mut dead: Option<(Span, &'static str)> = None;
        let mut reported_dead = false;
        // Per statement: the source state of its latest replay that found no problem.
        let mut clean_from: Vec<Option<Option<&'a str>>> = Vec::with_capacity(repeats.statements());
        for item in task.body.items() {
            match item {
                TaskItem::Guard(guard) => {
                    if let GuardAction::Recover { body, .. } = &guard.action {
                        self.block(body, &limits);
                    }
                }
                TaskItem::OnError(handler) => self.block(&handler.body, &limits),
                TaskItem::Statement(statement) => {
                    if let Some((cause, why)) = dead {
                        if !reported_dead {
                            self.report_unreachable(statement.span(), cause, why);
                            reported_dead = true;
                        }
                    }
                    let index = clean_from.len();
                    let first = repeats.earlier(index).unwrap_or(index);
                    let source = current.map(|name| name.text.as_str());
                    clean_from.push(None);
                    let never = if clean_from[first] == Some(source) {
                        None
                    } else {
                        let before = self.sink.problems.len();
                        let never = self.statement(statement, current, &limits);
                        if never.is_none() && self.sink.problems.len() == before {
                            clean_from[first] = Some(source);
                        }
                        never
                    };
                    if dead.is_none() {
                        dead = never;
                    }
                    current = match statement {
                        Statement::Abort(..) => None,
                        other => other.target(),
                    };
                }
            }
        }
    }

    /// A recovery block: its first statement starts from an unknown state.
    fn block(&mut self, block: &'a Block<Statement>, limits: &[GuardLimit]) {
        let mut current: Option<&'a Name> = None;
        let mut dead: Option<(Span, &'static str)> = None;
        for statement in block.items() {
            if let Some((cause, why)) = dead.take() {
                self.report_unreachable(statement.span(), cause, why);
                break;
            }
            dead = self.statement(statement, current, limits);
            current = statement.target();
        }
    }

    /// Checks a statement; returns why it never completes, if it never does.
    fn statement(
        &mut self,
        statement: &'a Statement,
        source: Option<&'a Name>,
        limits: &[GuardLimit],
    ) -> Option<(Span, &'static str)> {
        match statement {
            Statement::Abort(_, span) => Some((*span, "`abort` ends the task here")),
            Statement::Motion(motion) => {
                let until = motion.until.as_ref()?;
                self.until_never_holds(until, true, None, limits, motion.span)
                    .then_some((until.span(), "this `until` condition can never hold"))
            }
            Statement::Call(call) => {
                let skill = self.registry.get(&call.name.text)?;
                let binding = Binding { skill, call };
                let mut never = None;
                if let Some((until, in_call)) = binding.until() {
                    if self.until_never_holds(until, in_call, Some(&binding), limits, call.span) {
                        let span = if in_call {
                            until.span()
                        } else {
                            call.name.span
                        };
                        never = Some((span, "this `until` condition can never hold"));
                    }
                }
                match (source, call.target.as_ref()) {
                    (Some(source), Some(target)) => self.contracts(&binding, source, Some(target)),
                    (Some(source), None) if self.requires_without_target => {
                        self.contracts(&binding, source, None)
                    }
                    _ => {}
                }
                never
            }
        }
    }

    /// Checks an `until` condition against the guards (a threshold they block); whether it
    /// can never hold. One written in the statement (`in_call`) as one found clean in this
    /// task is not checked again: naming no parameter, it reads nothing but itself and the
    /// guards.
    fn until_never_holds(
        &mut self,
        until: &Condition,
        in_call: bool,
        binding: Option<&Binding>,
        limits: &[GuardLimit],
        statement: Span,
    ) -> bool {
        if in_call && self.clean_untils.contains(until) {
            return false;
        }
        let never = never_holds(until, in_call, binding, 0);
        match blocked_by_guard(until, in_call, binding, limits, 0) {
            Some((reach, index)) => self.report_blocked(&reach, &limits[index], binding, statement),
            None if in_call && !never && !names_parameter(until) => self.clean_untils.insert(until),
            None => {}
        }
        never
    }

    fn report_unreachable(&mut self, span: Span, cause: Span, why: &str) {
        self.sink.push(
            Problem::warning(codes::UNREACHABLE, "this statement is never reached")
                .at(span, "never runs")
                .also(cause, why)
                .help("remove the statements after it, or fix the statement before"),
        );
    }

    /// An `until` threshold at or above the guard `limit`, in the statement at `statement`.
    fn report_blocked(
        &mut self,
        reach: &Reach,
        limit: &GuardLimit,
        binding: Option<&Binding>,
        statement: Span,
    ) {
        let what = match reach.dimension {
            Dimension::Torque => "torque",
            _ => "force",
        };
        let mut problem = Problem::error(
            codes::THRESHOLD,
            format!(
                "the `until` threshold {} is not below the task's guard `{}`",
                reach.text, limit.text
            ),
        );
        problem = match reach.span {
            Some(span) => problem.at(span, format!("the motion waits for this {what}")),
            None => problem.at(
                binding.map_or(statement, |b| b.call.name.span),
                format!("its default threshold is {}", reach.text),
            ),
        };
        self.sink.push(
            problem
                .also(limit.span, "the guard aborts the task first")
                .help(format!(
                    "lower the threshold below {} {}, or raise the guard",
                    num(limit.limit),
                    limit.dimension.base_symbol()
                )),
        );
    }

    /// Evaluates the contracts of a call between its source and target states; without a
    /// target only the `requires` contracts (on the source state).
    fn contracts(&mut self, binding: &Binding<'a>, source: &'a Name, target: Option<&'a Name>) {
        if self.geometry.is_none() || binding.skill.decl.contracts.lines.is_empty() {
            return;
        }
        let key = ContractsKey::of(binding, &source.text, target.map(|t| &t.text));
        if key
            .as_ref()
            .is_some_and(|key| self.clean_contracts.contains(key))
        {
            return;
        }
        let Some(source_facts) = self.facts(&source.text) else {
            return;
        };
        let target_facts = match target {
            Some(target) => match self.facts(&target.text) {
                Some(facts) => facts,
                None => return,
            },
            None => source_facts.clone(),
        };
        let source_named = NamedFacts {
            name: &source.text,
            facts: &source_facts,
        };
        let target_named = NamedFacts {
            name: target.map_or(source.text.as_str(), |t| t.text.as_str()),
            facts: &target_facts,
        };
        // A parameter without a value fails every contract that reads it; one report says so.
        let mut reported_unresolved = false;
        let before = self.sink.problems.len();
        let skill = binding.skill;
        for (contract, predicate) in skill.decl.contracts.items().zip(&skill.predicates) {
            if target.is_none() && contract.kind == ContractKind::Ensures {
                continue;
            }
            let holds = contracts::evaluate(
                predicate,
                contract.kind,
                source_named,
                target_named,
                binding,
                false,
            )
            .holds;
            if holds {
                continue;
            }
            let verdict = contracts::evaluate(
                predicate,
                contract.kind,
                source_named,
                target_named,
                binding,
                true,
            );
            if verdict.unresolved {
                if reported_unresolved {
                    continue;
                }
                reported_unresolved = true;
            }
            let keyword = match contract.kind {
                ContractKind::Requires => "requires",
                ContractKind::Ensures => "ensures",
            };
            let call = binding.call;
            let span = verdict
                .culprit
                .and_then(|param| binding.arg_span(param))
                .unwrap_or(call.name.span);
            let mut help = contract
                .help
                .as_ref()
                .map(|help| help.value.clone())
                .unwrap_or_else(|| {
                    format!("change the call so that `{keyword}` holds, or fix the states")
                });
            if let Some(suggestion) = &verdict.suggestion {
                help.push_str(&format!(" ({suggestion})"));
            }
            let state_label = match contract.kind {
                ContractKind::Requires => (
                    source.span,
                    format!("source {}", describe_indices(source_named)),
                ),
                ContractKind::Ensures => (
                    target.map_or(source.span, |t| t.span),
                    format!("target {}", describe_indices(target_named)),
                ),
            };
            let states = match target {
                Some(target) => format!("from `{}` to `{}`", source.text, target.text),
                None => format!("from `{}`", source.text),
            };
            let mut problem = Problem::error(
                codes::CONTRACT,
                format!(
                    "`{}` {states} breaks `{keyword} {}`",
                    call.name.text,
                    format_predicate(&contract.predicate)
                ),
            )
            .at(span, verdict.why);
            problem = problem.also(state_label.0, state_label.1);
            self.sink.push(problem.help(help));
        }
        if let Some(key) = key.filter(|_| self.sink.problems.len() == before) {
            if self.clean_contracts.len() < REMEMBERED_CONTRACTS {
                self.clean_contracts.push(key);
            } else {
                self.clean_contracts[self.oldest_clean] = key;
                self.oldest_clean = (self.oldest_clean + 1) % REMEMBERED_CONTRACTS;
            }
        }
    }
}

/// The pose of a state: position in millimetres, rotation vector in radians.
pub fn state_pose(state: &StateDecl) -> Option<Pose> {
    let position = vector_value(&Expr::Vector(state.position.clone()))?;
    if state.position.unit.map(|unit| unit.dimension()) != Some(Dimension::Length) {
        return None;
    }
    let rotation = match &state.rotation {
        Some(rotation) => {
            if rotation.unit.map(|unit| unit.dimension()) != Some(Dimension::Angle) {
                return None;
            }
            vector_value(&Expr::Vector(rotation.clone()))?
        }
        None => Vector::zeros(),
    };
    Some(Pose::from_parts(
        na::Translation3::from(position),
        na::UnitQuaternion::from_scaled_axis(rotation),
    ))
}
