//! The formatter: prints a program in its one canonical layout.
//!
//! Two spaces per block level, one item per line, `{` at the end of the opening line and `}` on
//! a line of its own, one space around binary operators, two spaces before a trailing comment,
//! numbers in Rust's shortest round-trip form, units in their canonical spelling, compound
//! operands of `and`/`or`/`not` in parentheses. Comments and (collapsed) blank lines are kept.

use std::fmt::Write as _;

use super::ast::*;

const INDENT: &str = "  ";

/// Prints `program` in canonical form.
pub fn format_program(program: &Program) -> String {
    let mut out = Printer {
        out: String::new(),
        depth: 0,
    };
    out.block(&program.items, |printer, item| printer.item(item));
    out.out
}

fn printed(print: impl FnOnce(&mut Printer)) -> String {
    let mut printer = Printer {
        out: String::new(),
        depth: 0,
    };
    print(&mut printer);
    printer.out
}

/// Prints a condition as the formatter would.
pub fn format_condition(condition: &Condition) -> String {
    printed(|printer| printer.condition(condition, false))
}

/// Prints a contract predicate as the formatter would.
pub fn format_predicate(predicate: &Predicate) -> String {
    printed(|printer| printer.predicate(predicate, false))
}

/// Prints a contract line (`requires …` / `ensures … help "…"`) as the formatter would.
pub fn format_contract(contract: &Contract) -> String {
    printed(|printer| printer.contract(contract))
}

/// Prints a skill's header, `skill NAME(param: type = default, …)`.
pub fn format_signature(skill: &SkillDecl) -> String {
    printed(|printer| printer.signature(skill))
}

struct Printer {
    out: String,
    depth: usize,
}

impl Printer {
    fn indent(&mut self) {
        for _ in 0..self.depth {
            self.out.push_str(INDENT);
        }
    }

    fn trivia(&mut self, trivia: &[Trivia]) {
        for entry in trivia {
            match entry {
                Trivia::Blank => self.out.push('\n'),
                Trivia::Comment(comment) => {
                    self.indent();
                    self.out.push('#');
                    self.out.push_str(&comment.text);
                    self.out.push('\n');
                }
            }
        }
    }

    fn end_line(&mut self, trailing: &Option<Comment>) {
        if let Some(comment) = trailing {
            self.out.push_str("  #");
            self.out.push_str(&comment.text);
        }
        self.out.push('\n');
    }

    fn block<T>(&mut self, block: &Block<T>, mut print: impl FnMut(&mut Printer, &T)) {
        for line in &block.lines {
            self.trivia(&line.leading);
            self.indent();
            print(self, &line.item);
            self.end_line(&line.trailing);
        }
        self.trivia(&block.closing);
    }

    /// `{`, the opening comment, the indented lines and the closing `}` (the caller ends the
    /// `}` line).
    fn braces<T>(
        &mut self,
        open_comment: &Option<Comment>,
        block: &Block<T>,
        print: impl FnMut(&mut Printer, &T),
    ) {
        self.out.push('{');
        self.end_line(open_comment);
        self.depth += 1;
        self.block(block, print);
        self.depth -= 1;
        self.indent();
        self.out.push('}');
    }

    fn item(&mut self, item: &Item) {
        match item {
            Item::Scene(scene) => {
                self.out.push_str("scene ");
                self.text(&scene.path);
            }
            Item::Hold(hold) => {
                let _ = write!(
                    self.out,
                    "hold {} in {}",
                    hold.held.text, hold.environment.text
                );
            }
            Item::State(state) => self.state(state),
            Item::Skill(skill) => self.skill(skill),
            Item::Task(task) => {
                let _ = write!(self.out, "task {} from {} ", task.name.text, task.from.text);
                self.braces(&task.open_comment, &task.body, |printer, item| {
                    printer.task_item(item)
                });
            }
        }
    }

    fn state(&mut self, state: &StateDecl) {
        let _ = write!(self.out, "state {} = pose ", state.name.text);
        self.vector(&state.position);
        if let Some(rotation) = &state.rotation {
            self.out.push_str(" rot ");
            self.vector(rotation);
        }
        if let Some(expect) = &state.expect {
            let [tm, td, tc] = expect.translation;
            let [rm, rd, rc] = expect.rotation;
            let _ = write!(self.out, " expect t({tm},{td},{tc}) r({rm},{rd},{rc})");
            if let Some([t, r]) = expect.restricted {
                let _ = write!(self.out, " restricted({t},{r})");
            }
            if let Some([t, r]) = expect.singular {
                let _ = write!(self.out, " singular({t},{r})");
            }
        }
    }

    fn skill(&mut self, skill: &SkillDecl) {
        self.signature(skill);
        let has_header = skill.header_comment.is_some()
            || !skill.contracts.lines.is_empty()
            || !skill.contracts.closing.is_empty();
        if has_header {
            self.end_line(&skill.header_comment);
            self.depth += 1;
            self.block(&skill.contracts, |printer, contract| {
                printer.contract(contract)
            });
            self.depth -= 1;
            self.indent();
        } else {
            self.out.push(' ');
        }
        self.braces(&skill.open_comment, &skill.body, |printer, statement| {
            printer.statement(statement)
        });
    }

    fn signature(&mut self, skill: &SkillDecl) {
        let _ = write!(self.out, "skill {}(", skill.name.text);
        for (index, param) in skill.params.iter().enumerate() {
            if index > 0 {
                self.out.push_str(", ");
            }
            let _ = write!(self.out, "{}: {}", param.name.text, param.ty.text);
            if let Some(default) = &param.default {
                self.out.push_str(" = ");
                self.expr(default);
            }
        }
        self.out.push(')');
    }

    fn contract(&mut self, contract: &Contract) {
        self.out.push_str(match contract.kind {
            ContractKind::Requires => "requires ",
            ContractKind::Ensures => "ensures ",
        });
        self.predicate(&contract.predicate, false);
        if let Some(help) = &contract.help {
            self.out.push_str(" help ");
            self.text(help);
        }
    }

    fn predicate(&mut self, predicate: &Predicate, operand: bool) {
        match predicate {
            Predicate::Call { name, args, .. } => {
                self.out.push_str(&name.text);
                self.out.push('(');
                for (index, arg) in args.iter().enumerate() {
                    if index > 0 {
                        self.out.push_str(", ");
                    }
                    self.expr(arg);
                }
                self.out.push(')');
            }
            Predicate::Transition {
                component,
                from,
                to,
                ..
            } => {
                let _ = write!(
                    self.out,
                    "transition({}: {} -> {})",
                    component.text, from.text, to.text
                );
            }
            Predicate::Flag(name) => self.out.push_str(&name.text),
            Predicate::Not(inner, _) => {
                self.out.push_str("not ");
                self.predicate(inner, true);
            }
            Predicate::And(operands, _) | Predicate::Or(operands, _) => {
                let word = if matches!(predicate, Predicate::And(..)) {
                    " and "
                } else {
                    " or "
                };
                if operand {
                    self.out.push('(');
                }
                for (index, inner) in operands.iter().enumerate() {
                    if index > 0 {
                        self.out.push_str(word);
                    }
                    self.predicate(inner, true);
                }
                if operand {
                    self.out.push(')');
                }
            }
        }
    }

    fn task_item(&mut self, item: &TaskItem) {
        match item {
            TaskItem::Guard(guard) => {
                self.out.push_str("guard ");
                self.condition(&guard.condition, false);
                self.out.push_str(" => ");
                match &guard.action {
                    GuardAction::Abort(message) => {
                        self.out.push_str("abort ");
                        self.text(message);
                    }
                    GuardAction::Recover { open_comment, body } => {
                        self.out.push_str("recover ");
                        self.braces(open_comment, body, |printer, statement| {
                            printer.statement(statement)
                        });
                    }
                }
            }
            TaskItem::OnError(handler) => {
                self.out.push_str("on error ");
                self.braces(
                    &handler.open_comment,
                    &handler.body,
                    |printer, statement| printer.statement(statement),
                );
            }
            TaskItem::Statement(statement) => self.statement(statement),
        }
    }

    fn statement(&mut self, statement: &Statement) {
        match statement {
            Statement::Abort(message, _) => {
                self.out.push_str("abort ");
                self.text(message);
            }
            Statement::Call(call) => {
                self.out.push_str(&call.name.text);
                for arg in &call.args {
                    self.out.push(' ');
                    self.out.push_str(&arg.name.text);
                    self.out.push(' ');
                    self.expr(&arg.value);
                }
                if let Some(flag) = &call.flag {
                    self.out.push(' ');
                    self.out.push_str(&flag.text);
                }
                self.until_and_target(call.until.as_ref(), &call.target);
            }
            Statement::Motion(motion) => {
                self.out.push_str("motion ");
                for (index, component) in motion.components.iter().enumerate() {
                    if index > 0 {
                        self.out.push_str(", ");
                    }
                    self.component(component);
                }
                if let Some(until) = &motion.until {
                    self.out.push_str(" until ");
                    self.condition(until, false);
                }
                if let Some(precise) = &motion.precise {
                    self.out.push_str(" precise");
                    if let Some(flag) = &precise.condition {
                        self.out.push_str(" if ");
                        self.out.push_str(&flag.text);
                    }
                }
                self.until_and_target(None, &motion.target);
            }
        }
    }

    fn until_and_target(&mut self, until: Option<&Condition>, target: &Option<Name>) {
        if let Some(until) = until {
            self.out.push_str(" until ");
            self.condition(until, false);
        }
        if let Some(target) = target {
            self.out.push_str(" -> ");
            self.out.push_str(&target.text);
        }
    }

    fn component(&mut self, component: &Component) {
        match component {
            Component::Translate { dir, speed, .. } => {
                self.out.push_str("translate ");
                self.expr(dir);
                self.out.push_str(" at ");
                self.expr(speed);
            }
            Component::Rotate {
                axis,
                centre,
                speed,
                ..
            } => {
                self.out.push_str("rotate ");
                self.expr(axis);
                self.out.push_str(" about ");
                self.expr(centre);
                self.out.push_str(" at ");
                self.expr(speed);
            }
            Component::Press { dir, force, .. } => {
                self.out.push_str("press ");
                self.expr(dir);
                self.out.push_str(" with ");
                self.expr(force);
            }
            Component::Displace { by, speed, .. } => {
                self.out.push_str("displace ");
                self.expr(by);
                self.out.push_str(" at ");
                self.expr(speed);
            }
            Component::Turn {
                rotation,
                centre,
                speed,
                ..
            } => {
                self.out.push_str("turn ");
                self.expr(rotation);
                self.out.push_str(" about ");
                self.expr(centre);
                self.out.push_str(" at ");
                self.expr(speed);
            }
        }
    }

    /// `operand`: the condition is an operand of `and`/`or`/`not`, so a compound one needs
    /// parentheses.
    fn condition(&mut self, condition: &Condition, operand: bool) {
        match condition {
            Condition::Compare(comparison) => {
                self.out.push_str(comparison.measure.keyword());
                match &comparison.measure {
                    Measure::Force {
                        along: Some(dir), ..
                    } => {
                        self.out.push_str(" along ");
                        self.expr(dir);
                    }
                    Measure::Torque {
                        about: Some(axis), ..
                    } => {
                        self.out.push_str(" about ");
                        self.expr(axis);
                    }
                    _ => {}
                }
                self.out.push(' ');
                self.out.push_str(comparison.op.symbol());
                self.out.push(' ');
                self.expr(&comparison.value);
            }
            Condition::Ref(name) => self.out.push_str(&name.text),
            Condition::Not(inner, _) => {
                self.out.push_str("not ");
                self.condition(inner, true);
            }
            Condition::And(operands, _) | Condition::Or(operands, _) => {
                let word = if matches!(condition, Condition::And(..)) {
                    " and "
                } else {
                    " or "
                };
                if operand {
                    self.out.push('(');
                }
                for (index, inner) in operands.iter().enumerate() {
                    if index > 0 {
                        self.out.push_str(word);
                    }
                    self.condition(inner, true);
                }
                if operand {
                    self.out.push(')');
                }
            }
        }
    }

    fn expr(&mut self, expr: &Expr) {
        match expr {
            Expr::Vector(vector) => self.vector(vector),
            Expr::Quantity(quantity) => {
                let _ = write!(self.out, "{}", quantity.value);
                if let Some(unit) = quantity.unit {
                    self.out.push(' ');
                    self.out.push_str(unit.symbol());
                }
            }
            Expr::Text(text) => self.text(text),
            Expr::Ref(name) => self.out.push_str(&name.text),
            Expr::Condition(condition) => self.condition(condition, false),
        }
    }

    fn vector(&mut self, vector: &VectorLit) {
        let [x, y, z] = vector.components;
        let _ = write!(self.out, "[{x}, {y}, {z}]");
        if let Some(unit) = vector.unit {
            self.out.push(' ');
            self.out.push_str(unit.symbol());
        }
    }

    fn text(&mut self, text: &Text) {
        self.out.push('"');
        for c in text.value.chars() {
            match c {
                '"' => self.out.push_str("\\\""),
                '\\' => self.out.push_str("\\\\"),
                '\n' => self.out.push_str("\\n"),
                '\r' => self.out.push_str("\\r"),
                '\t' => self.out.push_str("\\t"),
                c => self.out.push(c),
            }
        }
        self.out.push('"');
    }
}
