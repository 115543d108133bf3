//! Every span of a syntax tree, visited in place: to compare two trees by structure and text
//! alone ([`without_spans`]); and a call compared so without a copy ([`same_call`]).

use super::ast::*;

/// A part of the syntax tree whose spans can be visited.
pub trait Spans {
    /// Calls `visit` on every span in this part of the tree.
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span));
}

/// A copy of `tree` with every span set to `0..0`, so that `==` compares structure and text:
/// `without_spans(&parse(format(tree))) == without_spans(&tree)`.
pub fn without_spans<T: Spans + Clone>(tree: &T) -> T {
    let mut copy = tree.clone();
    copy.each_span(&mut |span| *span = Span::default());
    copy
}

/// Whether two calls are the same but for their spans (numbers compared bit for bit), as
/// `without_spans(a) == without_spans(b)` says, without copying them: the checker skips a call
/// that repeats one it found clean. The values come first, as calls of a skill differ mostly
/// in them.
pub fn same_call(a: &Call, b: &Call) -> bool {
    a.args.len() == b.args.len()
        && a.args
            .iter()
            .zip(&b.args)
            .all(|(a, b)| same_expr(&a.value, &b.value) && a.name.text == b.name.text)
        && same_option(&a.target, &b.target, |a, b| a.text == b.text)
        && same_option(&a.flag, &b.flag, |a, b| a.text == b.text)
        && same_option(&a.until, &b.until, same_condition)
        && a.name.text == b.name.text
}

/// A number that is the same for calls that are [`same_call`] (from the lengths of their
/// names and their numbers' bits), and most often differs for calls that are not: comparing
/// it first makes a search among remembered calls one word compare per call.
pub fn call_fingerprint(call: &Call) -> u64 {
    /// An odd constant with well-spread bits (the checker's name hash uses it too).
    const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;
    let mut hash = 0u64;
    let mut add = |word: u64| hash = (hash.rotate_left(5) ^ word).wrapping_mul(SEED);
    add(call.name.text.len() as u64);
    for arg in &call.args {
        add(arg.name.text.len() as u64);
        match &arg.value {
            Expr::Vector(vector) => vector.components.iter().for_each(|c| add(c.to_bits())),
            Expr::Quantity(quantity) => add(quantity.value.to_bits()),
            _ => {}
        }
    }
    add(call
        .target
        .as_ref()
        .map_or(0, |target| target.text.len() as u64 + 1));
    hash
}

#[inline]
fn same_option<T>(a: &Option<T>, b: &Option<T>, same: impl Fn(&T, &T) -> bool) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => same(a, b),
        (None, None) => true,
        _ => false,
    }
}

fn same_numbers(a: &[f64; 3], b: &[f64; 3]) -> bool {
    a.map(f64::to_bits) == b.map(f64::to_bits)
}

#[inline]
fn same_expr(a: &Expr, b: &Expr) -> bool {
    match (a, b) {
        (Expr::Vector(a), Expr::Vector(b)) => {
            same_numbers(&a.components, &b.components) && a.unit == b.unit
        }
        (Expr::Quantity(a), Expr::Quantity(b)) => {
            a.value.to_bits() == b.value.to_bits() && a.unit == b.unit
        }
        (Expr::Text(a), Expr::Text(b)) => a.value == b.value,
        (Expr::Ref(a), Expr::Ref(b)) => a.text == b.text,
        (Expr::Condition(a), Expr::Condition(b)) => same_condition(a, b),
        _ => false,
    }
}

fn same_condition(a: &Condition, b: &Condition) -> bool {
    match (a, b) {
        (Condition::Compare(a), Condition::Compare(b)) => {
            a.op == b.op && same_expr(&a.value, &b.value) && same_measure(&a.measure, &b.measure)
        }
        (Condition::Ref(a), Condition::Ref(b)) => a.text == b.text,
        (Condition::Not(a, _), Condition::Not(b, _)) => same_condition(a, b),
        (Condition::And(a, _), Condition::And(b, _))
        | (Condition::Or(a, _), Condition::Or(b, _)) => {
            a.len() == b.len() && a.iter().zip(b).all(|(a, b)| same_condition(a, b))
        }
        _ => false,
    }
}

#[inline]
fn same_measure(a: &Measure, b: &Measure) -> bool {
    let same_direction =
        |a: &Option<Box<Expr>>, b: &Option<Box<Expr>>| same_option(a, b, |a, b| same_expr(a, b));
    match (a, b) {
        (Measure::Force { along: a, .. }, Measure::Force { along: b, .. }) => same_direction(a, b),
        (Measure::Torque { about: a, .. }, Measure::Torque { about: b, .. }) => {
            same_direction(a, b)
        }
        (Measure::Contacts(_), Measure::Contacts(_))
        | (Measure::Distance(_), Measure::Distance(_))
        | (Measure::Angle(_), Measure::Angle(_))
        | (Measure::Time(_), Measure::Time(_)) => true,
        _ => false,
    }
}

impl Spans for Span {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        visit(self);
    }
}

impl<T: Spans> Spans for Option<T> {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        if let Some(inner) = self {
            inner.each_span(visit);
        }
    }
}

impl<T: Spans> Spans for Vec<T> {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        for inner in self {
            inner.each_span(visit);
        }
    }
}

impl<T: Spans> Spans for Box<T> {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        (**self).each_span(visit);
    }
}

/// Implements [`Spans`] for a struct by visiting the listed fields.
macro_rules! struct_spans {
    ($($ty:ident $(<$param:ident>)? { $($field:ident),* })*) => {$(
        impl$(<$param: Spans>)? Spans for $ty$(<$param>)? {
            fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
                $(self.$field.each_span(visit);)*
            }
        }
    )*};
}

struct_spans! {
    Comment { span }
    Line<T> { leading, item, trailing }
    Block<T> { lines, closing }
    Name { span }
    Text { span }
    Quantity { span }
    VectorLit { span }
    Program { items }
    SceneDecl { path, span }
    HoldDecl { held, environment, span }
    StateDecl { name, position, rotation, expect, span }
    ExpectedIndices { span }
    SkillDecl { name, params, header_comment, contracts, open_comment, body, span }
    Param { name, ty, default, span }
    Contract { predicate, help, span }
    TaskDecl { name, from, open_comment, body, span }
    Guard { condition, action, span }
    OnError { open_comment, body, span }
    Call { name, args, flag, until, target, span }
    Arg { name, value, span }
    Motion { components, until, precise, target, span }
    Precise { condition, span }
    Comparison { measure, value, span }
}

impl Spans for Trivia {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        match self {
            Trivia::Blank => {}
            Trivia::Comment(comment) => comment.each_span(visit),
        }
    }
}

impl Spans for Item {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        match self {
            Item::Scene(decl) => decl.each_span(visit),
            Item::Hold(decl) => decl.each_span(visit),
            Item::State(decl) => decl.each_span(visit),
            Item::Skill(decl) => decl.each_span(visit),
            Item::Task(decl) => decl.each_span(visit),
        }
    }
}

impl Spans for Predicate {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        match self {
            Predicate::Call { name, args, span } => {
                name.each_span(visit);
                args.each_span(visit);
                visit(span);
            }
            Predicate::Transition {
                component,
                from,
                to,
                span,
            } => {
                component.each_span(visit);
                from.each_span(visit);
                to.each_span(visit);
                visit(span);
            }
            Predicate::Flag(name) => name.each_span(visit),
            Predicate::Not(inner, span) => {
                inner.each_span(visit);
                visit(span);
            }
            Predicate::And(operands, span) | Predicate::Or(operands, span) => {
                operands.each_span(visit);
                visit(span);
            }
        }
    }
}

impl Spans for TaskItem {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        match self {
            TaskItem::Guard(guard) => guard.each_span(visit),
            TaskItem::OnError(handler) => handler.each_span(visit),
            TaskItem::Statement(statement) => statement.each_span(visit),
        }
    }
}

impl Spans for GuardAction {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        match self {
            GuardAction::Abort(message) => message.each_span(visit),
            GuardAction::Recover { open_comment, body } => {
                open_comment.each_span(visit);
                body.each_span(visit);
            }
        }
    }
}

impl Spans for Statement {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        match self {
            Statement::Call(call) => call.each_span(visit),
            Statement::Motion(motion) => motion.each_span(visit),
            Statement::Abort(message, span) => {
                message.each_span(visit);
                visit(span);
            }
        }
    }
}

impl Spans for Component {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        match self {
            Component::Translate { dir, speed, span } => {
                dir.each_span(visit);
                speed.each_span(visit);
                visit(span);
            }
            Component::Rotate {
                axis,
                centre,
                speed,
                span,
            } => {
                axis.each_span(visit);
                centre.each_span(visit);
                speed.each_span(visit);
                visit(span);
            }
            Component::Press { dir, force, span } => {
                dir.each_span(visit);
                force.each_span(visit);
                visit(span);
            }
            Component::Displace { by, speed, span } => {
                by.each_span(visit);
                speed.each_span(visit);
                visit(span);
            }
            Component::Turn {
                rotation,
                centre,
                speed,
                span,
            } => {
                rotation.each_span(visit);
                centre.each_span(visit);
                speed.each_span(visit);
                visit(span);
            }
        }
    }
}

impl Spans for Expr {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        match self {
            Expr::Vector(vector) => vector.each_span(visit),
            Expr::Quantity(quantity) => quantity.each_span(visit),
            Expr::Text(text) => text.each_span(visit),
            Expr::Ref(name) => name.each_span(visit),
            Expr::Condition(condition) => condition.each_span(visit),
        }
    }
}

impl Spans for Condition {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        match self {
            Condition::Compare(comparison) => comparison.each_span(visit),
            Condition::Ref(name) => name.each_span(visit),
            Condition::Not(inner, span) => {
                inner.each_span(visit);
                visit(span);
            }
            Condition::And(operands, span) | Condition::Or(operands, span) => {
                operands.each_span(visit);
                visit(span);
            }
        }
    }
}

impl Spans for Measure {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        match self {
            Measure::Force {
                along: vector,
                span,
            }
            | Measure::Torque {
                about: vector,
                span,
            } => {
                vector.each_span(visit);
                visit(span);
            }
            Measure::Contacts(span)
            | Measure::Distance(span)
            | Measure::Angle(span)
            | Measure::Time(span) => visit(span),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::{parse, SourceFile};

    fn parse_ok(text: &str) -> Program {
        parse(&SourceFile::new("t.skill", text)).unwrap()
    }

    #[test]
    fn trees_differ_by_spans_until_they_are_removed() {
        let tight = parse_ok("state s = pose [1, 2, 3] mm\n");
        let loose = parse_ok("state  s  =  pose [1,2,3] mm\n");
        assert_ne!(tight, loose);
        assert_eq!(without_spans(&tight), without_spans(&loose));
    }

    #[test]
    fn calls_are_the_same_when_they_are_equal_without_spans() {
        let calls = [
            "make_contact dir [0, 0, -1] speed 5 mm/s",
            "make_contact  dir [0,0,-1]  speed 5 mm/s",
            "make_contact dir [0, 0, -1] speed 6 mm/s",
            "make_contact dir [0, 0, -1] speed 5 mm/s -> on_top",
            "make_contact dir [0, 0, -1] speed 5 mm/s -> free",
            "make_contact dir [0, 0, -1] speed 5 mm/s until force > 5 N and time < 10 s",
            "make_contact dir [0, 0, -1] speed 5 mm/s until force > 5 N and time < 9 s",
            "make_contact dir [0, 0, -1] speed 5 mm/s until force > 5 N or time < 10 s",
            "make_contact dir [0, 0, -1] speed 5 mm/s until force along [0, 0, 1] > 5 N",
            "make_contact dir [0, 0, -1] speed 5 mm/s until torque about [0, 0, 1] > 5 N*m",
            "make_contact dir [0, 0, -1] speed 5 mm/s until not contacts > 1",
            "make_contact dir [0, 0, -1] speed 5 mm/s until distance > 1 mm",
            "make_contact dir [0, 0, -1] speed 5 mm/s until angle > 1 deg",
            "make_contact dir [0, 0, -1] speed 5 mm/s until (time < 10 s)",
            "make_contact dir [0, 0, -1] speed 5 mm/s until done",
            "make_contact dir [0, 0, -1] speed 5 mm/s precise",
            "make_contact dir [0, 0, -1] speed -0 mm/s",
            "make_contact dir [0, 0, -1] speed 0 mm/s",
            "make_contact speed 5 mm/s dir [0, 0, -1]",
            "make_contact dir [0, 0, -1] speed 5",
            "make_contact dir d speed 5 mm/s",
            "make_contact dir \"d\" speed 5 mm/s",
            "depart dir [0, 0, -1] speed 5 mm/s",
        ];
        let parsed: Vec<Call> = calls
            .iter()
            .map(|call| {
                let program = parse_ok(&format!("task t from s {{\n  {call}\n}}\n"));
                let item = program.tasks().next().unwrap().body.items().next().cloned();
                match item {
                    Some(TaskItem::Statement(Statement::Call(call))) => call,
                    other => panic!("not a call: {other:?}"),
                }
            })
            .collect();
        for (a, text_a) in parsed.iter().zip(calls) {
            for (b, text_b) in parsed.iter().zip(calls) {
                if same_call(a, b) {
                    assert_eq!(
                        call_fingerprint(a),
                        call_fingerprint(b),
                        "{text_a} / {text_b}"
                    );
                }
                assert_eq!(
                    same_call(a, b),
                    without_spans(a) == without_spans(b)
                        && !(text_a.contains("-0 ") ^ text_b.contains("-0 ")),
                    "{text_a} / {text_b}"
                );
            }
        }
    }
}
