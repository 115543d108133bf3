//! What stands at a place of a program (a state, a skill, a task, a call, a literal), which
//! state each task statement starts from, and every place a name is used.

use crate::lang::ast::*;

/// What is at an offset of the text.
#[derive(Debug, Clone, Copy)]
pub enum Symbol<'p> {
    /// A state's name, where it is declared or used.
    State(&'p Name),
    /// A skill's name where it is declared.
    Skill(&'p Name),
    /// A task's name where it is declared.
    Task(&'p Name),
    /// A call: on its skill's name (`on_name`) or elsewhere on the statement. `source` is the
    /// state it starts from, when a task's order says.
    Call {
        call: &'p Call,
        source: Option<&'p Name>,
        on_name: bool,
    },
    Quantity(&'p Quantity),
    Vector(&'p VectorLit),
}

/// What a name names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NameKind {
    State,
    Skill,
    Task,
}

impl<'p> Symbol<'p> {
    /// The name and its kind, for navigation.
    pub fn name(self) -> Option<(NameKind, &'p Name)> {
        match self {
            Symbol::State(name) => Some((NameKind::State, name)),
            Symbol::Skill(name) => Some((NameKind::Skill, name)),
            Symbol::Task(name) => Some((NameKind::Task, name)),
            Symbol::Call {
                call,
                on_name: true,
                ..
            } => Some((NameKind::Skill, &call.name)),
            _ => None,
        }
    }
}

/// Whether `offset` is on `span` (its end included: a cursor just after a word is on it).
fn on(span: Span, offset: usize) -> bool {
    span.start <= offset && offset <= span.end
}

/// The statements of a task's body in order, each with the state it starts from: the task's
/// `from` for the first, the previous statement's `-> state` after that, none after an
/// `abort` or inside a recovery block until its first `-> state` (as the checker replays it).
pub fn task_statements(task: &TaskDecl) -> Vec<(&Statement, Option<&Name>)> {
    let mut out = Vec::new();
    let mut current = Some(&task.from);
    for item in task.body.items() {
        match item {
            TaskItem::Statement(statement) => {
                out.push((statement, current));
                current = match statement {
                    Statement::Abort(..) => None,
                    other => other.target(),
                };
            }
            TaskItem::Guard(guard) => {
                if let GuardAction::Recover { body, .. } = &guard.action {
                    block_statements(body, &mut out);
                }
            }
            TaskItem::OnError(OnError { body, .. }) => block_statements(body, &mut out),
        }
    }
    out
}

fn block_statements<'p>(
    block: &'p Block<Statement>,
    out: &mut Vec<(&'p Statement, Option<&'p Name>)>,
) {
    let mut current = None;
    for statement in block.items() {
        out.push((statement, current));
        current = statement.target();
    }
}

/// Every statement of the program with its source state: the tasks' (see [`task_statements`])
/// and the skills' bodies (no states there).
pub fn all_statements(program: &Program) -> Vec<(&Statement, Option<&Name>)> {
    let mut out = Vec::new();
    for item in program.items() {
        match item {
            Item::Task(task) => out.extend(task_statements(task)),
            Item::Skill(skill) => out.extend(skill.body.items().map(|s| (s, None))),
            _ => {}
        }
    }
    out
}

/// The guards' conditions of every task (they hold literals too).
fn guard_conditions(program: &Program) -> impl Iterator<Item = &Condition> {
    program.tasks().flat_map(|task| {
        task.body.items().filter_map(|item| match item {
            TaskItem::Guard(guard) => Some(&guard.condition),
            _ => None,
        })
    })
}

/// What stands at `offset`.
pub fn symbol_at(program: &Program, offset: usize) -> Option<Symbol<'_>> {
    for item in program.items() {
        let found = match item {
            Item::State(state) if on(state.span, offset) => {
                if on(state.name.span, offset) {
                    return Some(Symbol::State(&state.name));
                }
                [Some(&state.position), state.rotation.as_ref()]
                    .into_iter()
                    .flatten()
                    .find(|vector| on(vector.span, offset))
                    .map(Symbol::Vector)
            }
            Item::Skill(skill) if on(skill.span, offset) => {
                if on(skill.name.span, offset) {
                    return Some(Symbol::Skill(&skill.name));
                }
                skill
                    .params
                    .iter()
                    .filter_map(|param| param.default.as_ref())
                    .find_map(|default| literal_in_expr(default, offset))
            }
            Item::Task(task) if on(task.span, offset) => {
                if on(task.name.span, offset) {
                    return Some(Symbol::Task(&task.name));
                }
                if on(task.from.span, offset) {
                    return Some(Symbol::State(&task.from));
                }
                None
            }
            _ => None,
        };
        if found.is_some() {
            return found;
        }
    }
    if let Some(found) = all_statements(program)
        .into_iter()
        .find(|(statement, _)| on(statement.span(), offset))
        .and_then(|(statement, source)| in_statement(statement, source, offset))
    {
        return Some(found);
    }
    guard_conditions(program).find_map(|condition| literal_in_condition(condition, offset))
}

fn in_statement<'p>(
    statement: &'p Statement,
    source: Option<&'p Name>,
    offset: usize,
) -> Option<Symbol<'p>> {
    if let Some(target) = statement.target().filter(|t| on(t.span, offset)) {
        return Some(Symbol::State(target));
    }
    match statement {
        Statement::Call(call) => {
            let literal = call
                .args
                .iter()
                .find_map(|arg| literal_in_expr(&arg.value, offset))
                .or_else(|| {
                    call.until
                        .as_ref()
                        .and_then(|until| literal_in_condition(until, offset))
                });
            literal.or(Some(Symbol::Call {
                call,
                source,
                on_name: on(call.name.span, offset),
            }))
        }
        Statement::Motion(motion) => motion
            .components
            .iter()
            .find_map(|component| {
                let values: &[&Expr] = match component {
                    Component::Translate { dir, speed, .. } => &[dir, speed],
                    Component::Rotate {
                        axis,
                        centre,
                        speed,
                        ..
                    } => &[axis, centre, speed],
                    Component::Press { dir, force, .. } => &[dir, force],
                    Component::Displace { by, speed, .. } => &[by, speed],
                    Component::Turn {
                        rotation,
                        centre,
                        speed,
                        ..
                    } => &[rotation, centre, speed],
                };
                values
                    .iter()
                    .find_map(|value| literal_in_expr(value, offset))
            })
            .or_else(|| {
                motion
                    .until
                    .as_ref()
                    .and_then(|until| literal_in_condition(until, offset))
            }),
        Statement::Abort(..) => None,
    }
}

fn literal_in_expr(expr: &Expr, offset: usize) -> Option<Symbol<'_>> {
    if !on(expr.span(), offset) {
        return None;
    }
    match expr {
        Expr::Quantity(quantity) => Some(Symbol::Quantity(quantity)),
        Expr::Vector(vector) => Some(Symbol::Vector(vector)),
        Expr::Condition(condition) => literal_in_condition(condition, offset),
        Expr::Text(_) | Expr::Ref(_) => None,
    }
}

fn literal_in_condition(condition: &Condition, offset: usize) -> Option<Symbol<'_>> {
    if !on(condition.span(), offset) {
        return None;
    }
    match condition {
        Condition::Compare(comparison) => {
            let along = match &comparison.measure {
                Measure::Force { along: Some(e), .. } | Measure::Torque { about: Some(e), .. } => {
                    literal_in_expr(e, offset)
                }
                _ => None,
            };
            along.or_else(|| literal_in_expr(&comparison.value, offset))
        }
        Condition::Not(inner, _) => literal_in_condition(inner, offset),
        Condition::And(operands, _) | Condition::Or(operands, _) => operands
            .iter()
            .find_map(|operand| literal_in_condition(operand, offset)),
        Condition::Ref(_) => None,
    }
}

/// Every place `name` is used as a `kind` in the program, its declarations included, in order.
pub fn references<'p>(program: &'p Program, kind: NameKind, name: &str) -> Vec<&'p Name> {
    let mut out: Vec<&Name> = Vec::new();
    match kind {
        NameKind::State => {
            out.extend(program.states().map(|state| &state.name));
            out.extend(program.tasks().map(|task| &task.from));
            out.extend(
                all_statements(program)
                    .into_iter()
                    .filter_map(|(statement, _)| statement.target()),
            );
        }
        NameKind::Skill => {
            out.extend(program.skills().map(|skill| &skill.name));
            out.extend(
                all_statements(program)
                    .into_iter()
                    .filter_map(|(statement, _)| match statement {
                        Statement::Call(call) => Some(&call.name),
                        _ => None,
                    }),
            );
        }
        NameKind::Task => out.extend(program.tasks().map(|task| &task.name)),
    }
    out.retain(|used| used.text == name);
    out.sort_by_key(|used| used.span.start);
    out
}

/// The comment lines just above the top-level item declared at `span`: its documentation.
pub fn doc_comment(program: &Program, span: Span) -> Option<String> {
    let line = program
        .items
        .lines
        .iter()
        .find(|line| item_span(&line.item) == span)?;
    // The comments after the last blank line above the item.
    let mut lines: Vec<&str> = Vec::new();
    for trivia in line.leading.iter().rev() {
        match trivia {
            Trivia::Blank => break,
            Trivia::Comment(comment) => {
                lines.push(comment.text.strip_prefix(' ').unwrap_or(&comment.text))
            }
        }
    }
    lines.reverse();
    (!lines.is_empty()).then(|| lines.join("\n"))
}

pub fn item_span(item: &Item) -> Span {
    match item {
        Item::Scene(decl) => decl.span,
        Item::Hold(decl) => decl.span,
        Item::State(decl) => decl.span,
        Item::Skill(decl) => decl.span,
        Item::Task(decl) => decl.span,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::{parse, SourceFile};

    const TEXT: &str = "scene \"s.toml\"\nhold peg in block\n\
        state free = pose [0, 0, 50] mm\nstate on_top = pose [30, 0, 0] mm\n\n\
        # Pushes down.\n# Twice as hard.\n\
        skill push(dir: direction, force: force = 4 N) {\n  motion translate dir at 2 mm/s\n}\n\
        task t from free {\n  push dir [0, 0, -1] -> on_top\n  on error {\n    push dir [0, 0, 1] -> free\n  }\n  push dir [1, 0, 0] force 3 N\n}\n";

    fn program() -> Program {
        parse(&SourceFile::new("t.skill", TEXT)).unwrap()
    }

    #[test]
    fn statements_know_their_source_state() {
        let program = program();
        let task = program.tasks().next().unwrap();
        let sources: Vec<Option<&str>> = task_statements(task)
            .iter()
            .map(|(_, source)| source.map(|name| name.text.as_str()))
            .collect();
        assert_eq!(sources, [Some("free"), None, Some("on_top")]);
    }

    #[test]
    fn finds_what_is_under_the_cursor() {
        let program = program();
        let at =
            |needle: &str, shift: usize| symbol_at(&program, TEXT.find(needle).unwrap() + shift);
        assert!(
            matches!(at("on_top\n  on", 2), Some(Symbol::State(name)) if name.text == "on_top")
        );
        assert!(matches!(at("3 N", 0), Some(Symbol::Quantity(q)) if q.value == 3.0));
        assert!(matches!(at("4 N", 0), Some(Symbol::Quantity(q)) if q.value == 4.0));
        assert!(matches!(
            at("push dir [0, 0, -1]", 1),
            Some(Symbol::Call { on_name: true, source: Some(source), .. }) if source.text == "free"
        ));
        assert!(matches!(at("skill push", 7), Some(Symbol::Skill(name)) if name.text == "push"));
        assert!(matches!(at("task t", 5), Some(Symbol::Task(name)) if name.text == "t"));
    }

    #[test]
    fn references_include_the_declaration() {
        let program = program();
        let states: Vec<usize> = references(&program, NameKind::State, "free")
            .iter()
            .map(|name| name.span.start)
            .collect();
        assert_eq!(states.len(), 3);
        assert_eq!(references(&program, NameKind::Skill, "push").len(), 4);
        let skill = program.skills().next().unwrap();
        assert_eq!(
            doc_comment(&program, skill.span).as_deref(),
            Some("Pushes down.\nTwice as hard.")
        );
    }
}
