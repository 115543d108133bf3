//! Every span of a syntax tree, visited in place: to compare two trees by structure and text
//! alone ([`without_spans`]).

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

impl<T: Spans + Clone> Spans for Pooled<T> {
    fn each_span(&mut self, visit: &mut dyn FnMut(&mut Span)) {
        for arg in self.make_mut() {
            arg.each_span(visit);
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
}
