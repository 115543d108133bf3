//! The parser: a nesting pre-scan, the pest grammar (`grammar/skill.pest`) and the builder that
//! turns pest's pairs into the typed [`ast`](super::ast) with spans and comments.

use pest::iterators::Pair;
use pest::Parser as _;

use std::sync::OnceLock;

use super::ast::*;
use super::diagnostic::{codes, Problem, SourceFile};
use super::keywords::{self, Keyword};
use super::suggest::did_you_mean;
use super::units::Unit;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/skill.pest"]
struct SkillGrammar;

/// Deepest allowed nesting of `(`, `[` and `{`. The pre-scan enforces it before pest runs, so
/// that pest's recursive descent can never exhaust the stack.
pub const MAX_NESTING: usize = 64;

/// Parses a program. On a syntax error the first error is returned (pest stops there); literal
/// errors (numbers out of range, bad units) are all collected.
pub fn parse(source: &SourceFile) -> Result<Program, Vec<Problem>> {
    let text = source.text();
    if let Some(problem) = check_nesting(text) {
        return Err(vec![problem.in_file(source)]);
    }
    let mut pairs = match SkillGrammar::parse(Rule::program, text) {
        Ok(pairs) => pairs,
        Err(error) => return Err(vec![syntax_problem(text, &error).in_file(source)]),
    };
    let mut builder = Builder {
        problems: Vec::new(),
    };
    let program = match pairs.next() {
        Some(pair) => builder.program(pair),
        None => Program {
            items: Block::default(),
        },
    };
    if builder.problems.is_empty() {
        Ok(program)
    } else {
        Err(builder
            .problems
            .into_iter()
            .map(|problem| problem.in_file(source))
            .collect())
    }
}

/// Finds the first bracket that opens nesting level `MAX_NESTING + 1`, outside comments and
/// strings.
fn check_nesting(text: &str) -> Option<Problem> {
    let mut depth = 0usize;
    let mut chars = text.char_indices().peekable();
    while let Some((offset, c)) = chars.next() {
        match c {
            '#' => {
                while let Some(&(_, next)) = chars.peek() {
                    if next == '\n' {
                        break;
                    }
                    chars.next();
                }
            }
            '"' => {
                while let Some((_, next)) = chars.next() {
                    match next {
                        '\\' => {
                            chars.next();
                        }
                        '"' | '\n' => break,
                        _ => {}
                    }
                }
            }
            '(' | '[' | '{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(
                        Problem::error(
                            codes::NESTING,
                            format!("nesting deeper than {MAX_NESTING} levels"),
                        )
                        .at(
                            Span::new(offset, offset + 1),
                            format!("level {} opens here", MAX_NESTING + 1),
                        )
                        .help(format!(
                            "at most {MAX_NESTING} nested parentheses, brackets or blocks are \
                             allowed; split the condition or remove redundant parentheses"
                        )),
                    );
                }
            }
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

fn describe(rule: &Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::EOI => "end of file",
        Rule::ident | Rule::word | Rule::cond_ref => "a name",
        Rule::number | Rule::quantity => "a number",
        Rule::integer => "a whole number",
        Rule::unit => "a unit",
        Rule::string => "a string",
        Rule::vector => "a vector `[x, y, z]`",
        Rule::arrow => "`-> state`",
        Rule::comma => "`,`",
        Rule::guard_arrow => "`=> abort \"…\"` or `=> recover {`",
        Rule::block_close => "`}`",
        Rule::vector_end => "`]`",
        Rule::comment | Rule::comment_line => "a comment",
        Rule::blank => "a new line",
        Rule::top_item
        | Rule::scene_decl
        | Rule::hold_decl
        | Rule::state_decl
        | Rule::skill_decl
        | Rule::task_decl => "a declaration (`scene`, `hold`, `state`, `skill` or `task`)",
        Rule::task_item | Rule::guard | Rule::on_error => "a statement",
        Rule::stmt_item | Rule::call_stmt | Rule::motion_stmt | Rule::abort_stmt => "a statement",
        Rule::named_arg | Rule::flag => "an argument",
        Rule::until_clause => "`until`",
        Rule::condition | Rule::cond_and | Rule::cond_not | Rule::comparison | Rule::cond_name => {
            "a condition"
        }
        Rule::measure | Rule::m_force | Rule::m_torque => {
            "a measure (force, torque, contacts, distance, angle, time)"
        }
        Rule::cmp_op => "a comparison (`<`, `<=`, `>`, `>=`, `==`, `!=`)",
        Rule::predicate | Rule::pred_and | Rule::pred_not | Rule::pred_call | Rule::pred_ref => {
            "a predicate"
        }
        Rule::contract_item | Rule::contract => "`requires` or `ensures`",
        Rule::param_list | Rule::param => "a parameter `name: type`",
        Rule::default => "a default value",
        Rule::rot_part => "`rot [rx, ry, rz] deg`",
        Rule::expect_part => "`expect t(m,d,c) r(m,d,c)`",
        Rule::restricted_pair => "`restricted(t,r)`",
        Rule::singular_pair => "`singular(t,r)`",
        Rule::c_translate | Rule::c_rotate | Rule::c_press | Rule::c_displace | Rule::c_turn => {
            "a motion component (translate, rotate, press, displace, turn)"
        }
        Rule::precise_clause => "`precise`",
        Rule::guard_abort | Rule::guard_recover => "`abort \"…\"` or `recover {`",
        Rule::header_comment | Rule::open_comment => "a comment",
        Rule::skill_header => "a new line",
        _ => return keyword_of(*rule).map(|keyword| keyword.expected),
    })
}

/// The help line of a syntax error, from the keyword that starts its line.
fn syntax_help(line: &str, at_end: bool) -> String {
    if at_end {
        return "a block opened with `{` is not closed: add `}` on a line of its own".into();
    }
    let first = line.split_whitespace().next().unwrap_or("");
    let top_level = !line.starts_with([' ', '\t']);
    match first {
        "scene" => "a scene is written `scene \"file.toml\"`".into(),
        "hold" => "the held object is written `hold HELD in ENVIRONMENT`".into(),
        "state" => "a state is written `state NAME = pose [x, y, z] mm rot [rx, ry, rz] deg`, \
                    optionally followed by `expect t(m,d,c) r(m,d,c)`"
            .into(),
        "skill" => "a skill is written `skill NAME(param: type = default, …)`, then `requires` / \
                    `ensures` lines, then `{` on its own line"
            .into(),
        "task" => "a task is written `task NAME from STATE {`, one statement per line, and `}` \
                   on its own line"
            .into(),
        "guard" => "a guard is written `guard CONDITION => abort \"message\"` or \
                    `guard CONDITION => recover {`"
            .into(),
        "requires" | "ensures" => "contracts stand between a skill's header line and its `{`, \
                                   one per line: `requires PREDICATE [help \"…\"]`"
            .into(),
        "motion" => "a motion is written `motion translate DIR at SPEED, press DIR with FORCE \
                     until CONDITION`"
            .into(),
        "on" => "an error handler is written `on error {` with `}` on its own line".into(),
        _ if top_level => match did_you_mean(first, keywords::declarations()) {
            Some(close) => format!("did you mean `{close}`?"),
            None => "a program's lines are `scene`, `hold`, `state`, `skill` and `task` \
                         declarations and comments"
                .into(),
        },
        _ => "a statement is written `SKILL name value … [flag] [until CONDITION] [-> STATE]`, \
              e.g. `make_contact dir [0, 0, -1] speed 10 mm/s -> s1`; see docs/language.md"
            .into(),
    }
}

fn syntax_problem(text: &str, error: &pest::error::Error<Rule>) -> Problem {
    let offset = match error.location {
        pest::error::InputLocation::Pos(pos) => pos,
        pest::error::InputLocation::Span((start, _)) => start,
    }
    .min(text.len());
    // Label the offending token: up to the end of the word, or one character.
    let rest = &text[offset..];
    let token_len = {
        let word: usize = rest
            .char_indices()
            .take_while(|(_, c)| c.is_alphanumeric() || *c == '_')
            .map(|(i, c)| i + c.len_utf8())
            .last()
            .unwrap_or(0);
        if word > 0 {
            word
        } else {
            rest.chars()
                .next()
                .filter(|c| *c != '\n' && *c != '\r')
                .map(char::len_utf8)
                .unwrap_or(0)
        }
    };
    let found = if rest.is_empty() {
        "end of file".to_string()
    } else if rest.starts_with('\n') || rest.starts_with("\r\n") {
        "end of line".to_string()
    } else {
        format!("`{}`", &rest[..token_len])
    };
    let mut expected: Vec<&'static str> = Vec::new();
    if let pest::error::ErrorVariant::ParsingError { positives, .. } = &error.variant {
        for rule in positives {
            if let Some(text) = describe(rule) {
                if !expected.contains(&text) {
                    expected.push(text);
                }
            }
        }
    }
    let message = if expected.is_empty() {
        format!("unexpected {found}")
    } else {
        format!("expected {}, found {found}", join_or(&expected))
    };
    let line_start = text[..offset].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line_end = text[offset..]
        .find('\n')
        .map(|i| offset + i)
        .unwrap_or(text.len());
    Problem::error(codes::SYNTAX, message)
        .at(Span::new(offset, offset + token_len), "here")
        .help(syntax_help(&text[line_start..line_end], rest.is_empty()))
}

fn join_or(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => (*one).to_string(),
        [init @ .., last] => format!("{} or {}", init.join(", "), last),
    }
}

fn span_of(pair: &Pair<Rule>) -> Span {
    let span = pair.as_span();
    Span::new(span.start(), span.end())
}

/// The keyword a grammar rule matches: the rules `kw_WORD` match the word `WORD` of
/// [`keywords::KEYWORDS`] (the parser's tests hold the grammar to the table).
fn keyword_of(rule: Rule) -> Option<&'static Keyword> {
    static BY_RULE: OnceLock<Vec<Option<&'static Keyword>>> = OnceLock::new();
    let table = BY_RULE.get_or_init(|| {
        let size = Rule::all_rules()
            .iter()
            .map(|rule| *rule as usize + 1)
            .max();
        let mut table = vec![None; size.unwrap_or(0)];
        for rule in Rule::all_rules() {
            let name = format!("{rule:?}");
            table[*rule as usize] = name.strip_prefix("kw_").and_then(keywords::lookup);
        }
        table
    });
    table.get(rule as usize).copied().flatten()
}

fn is_keyword(rule: Rule) -> bool {
    keyword_of(rule).is_some()
}

/// The non-keyword children of a pair.
fn children(pair: Pair<'_, Rule>) -> impl Iterator<Item = Pair<'_, Rule>> {
    pair.into_inner()
        .filter(|child| !is_keyword(child.as_rule()))
}

/// Collects the lines of a block with their comments, blank lines collapsed.
struct LineCollector<T> {
    lines: Vec<Line<T>>,
    pending: Vec<Trivia>,
}

impl<T> LineCollector<T> {
    fn new() -> Self {
        LineCollector {
            lines: Vec::new(),
            pending: Vec::new(),
        }
    }
    fn blank(&mut self) {
        let at_block_start = self.lines.is_empty() && self.pending.is_empty();
        if !at_block_start && !matches!(self.pending.last(), Some(Trivia::Blank)) {
            self.pending.push(Trivia::Blank);
        }
    }
    fn comment(&mut self, comment: Comment) {
        self.pending.push(Trivia::Comment(comment));
    }
    fn line(&mut self, item: T, trailing: Option<Comment>) {
        let leading = std::mem::take(&mut self.pending);
        self.lines.push(Line {
            leading,
            item,
            trailing,
        });
    }
    fn finish(mut self) -> Block<T> {
        while matches!(self.pending.last(), Some(Trivia::Blank)) {
            self.pending.pop();
        }
        Block {
            lines: self.lines,
            closing: self.pending,
        }
    }
}

fn comment_of(pair: Pair<Rule>) -> Comment {
    let span = span_of(&pair);
    let text = pair.as_str();
    Comment {
        text: text
            .strip_prefix('#')
            .unwrap_or(text)
            .trim_end()
            .to_string(),
        span,
    }
}

/// The comment inside a `comment_line`, `header_comment` or `open_comment` pair.
fn inner_comment(pair: Pair<Rule>) -> Option<Comment> {
    pair.into_inner()
        .find(|child| child.as_rule() == Rule::comment)
        .map(comment_of)
}

struct Builder {
    problems: Vec<Problem>,
}

impl Builder {
    fn program(&mut self, pair: Pair<Rule>) -> Program {
        let mut lines = LineCollector::new();
        for child in pair.into_inner() {
            match child.as_rule() {
                Rule::blank => lines.blank(),
                Rule::comment_line => {
                    if let Some(comment) = inner_comment(child) {
                        lines.comment(comment);
                    }
                }
                Rule::top_item => {
                    let mut item = None;
                    let mut trailing = None;
                    for part in child.into_inner() {
                        match part.as_rule() {
                            Rule::comment => trailing = Some(comment_of(part)),
                            _ => item = self.item(part),
                        }
                    }
                    if let Some(item) = item {
                        lines.line(item, trailing);
                    }
                }
                _ => {}
            }
        }
        Program {
            items: lines.finish(),
        }
    }

    fn item(&mut self, pair: Pair<Rule>) -> Option<Item> {
        let span = span_of(&pair);
        Some(match pair.as_rule() {
            Rule::scene_decl => {
                let path = children(pair).next().map(|p| self.text(p))?;
                Item::Scene(SceneDecl { path, span })
            }
            Rule::hold_decl => {
                let mut names = children(pair).map(|p| name_of(&p));
                let held = names.next()?;
                let environment = names.next()?;
                Item::Hold(HoldDecl {
                    held,
                    environment,
                    span,
                })
            }
            Rule::state_decl => Item::State(self.state(pair, span)?),
            Rule::skill_decl => Item::Skill(self.skill(pair, span)?),
            Rule::task_decl => Item::Task(self.task(pair, span)?),
            _ => return None,
        })
    }

    fn state(&mut self, pair: Pair<Rule>, span: Span) -> Option<StateDecl> {
        let mut name = None;
        let mut position = None;
        let mut rotation = None;
        let mut expect = None;
        for child in children(pair) {
            match child.as_rule() {
                Rule::ident => name = Some(name_of(&child)),
                Rule::vector => position = Some(self.vector(child)),
                Rule::rot_part => rotation = children(child).next().map(|v| self.vector(v)),
                Rule::expect_part => expect = Some(self.expect(child)),
                _ => {}
            }
        }
        Some(StateDecl {
            name: name?,
            position: position?,
            rotation,
            expect,
            span,
        })
    }

    fn expect(&mut self, pair: Pair<Rule>) -> ExpectedIndices {
        let span = span_of(&pair);
        let mut expected = ExpectedIndices {
            translation: [0; 3],
            rotation: [0; 3],
            restricted: None,
            singular: None,
            span,
        };
        for child in children(pair) {
            let rule = child.as_rule();
            let numbers: Vec<usize> = children(child).map(|n| self.integer(n)).collect();
            match (rule, numbers.as_slice()) {
                (Rule::t_triple, [m, d, c]) => expected.translation = [*m, *d, *c],
                (Rule::r_triple, [m, d, c]) => expected.rotation = [*m, *d, *c],
                (Rule::restricted_pair, [t, r]) => expected.restricted = Some([*t, *r]),
                (Rule::singular_pair, [t, r]) => expected.singular = Some([*t, *r]),
                _ => {}
            }
        }
        expected
    }

    fn skill(&mut self, pair: Pair<Rule>, span: Span) -> Option<SkillDecl> {
        let mut name = None;
        let mut params = Vec::new();
        let mut header_comment = None;
        let mut contracts = Block::default();
        let mut open_comment = None;
        let mut body = LineCollector::new();
        for child in children(pair) {
            match child.as_rule() {
                Rule::ident => name = Some(name_of(&child)),
                Rule::param_list => {
                    params = children(child).filter_map(|p| self.param(p)).collect();
                }
                Rule::skill_header => {
                    let mut lines = LineCollector::new();
                    for part in child.into_inner() {
                        match part.as_rule() {
                            Rule::header_comment => header_comment = inner_comment(part),
                            Rule::blank => lines.blank(),
                            Rule::comment_line => {
                                if let Some(comment) = inner_comment(part) {
                                    lines.comment(comment);
                                }
                            }
                            Rule::contract_item => {
                                let mut contract = None;
                                let mut trailing = None;
                                for piece in part.into_inner() {
                                    match piece.as_rule() {
                                        Rule::contract => contract = self.contract(piece),
                                        Rule::comment => trailing = Some(comment_of(piece)),
                                        _ => {}
                                    }
                                }
                                if let Some(contract) = contract {
                                    lines.line(contract, trailing);
                                }
                            }
                            _ => {}
                        }
                    }
                    contracts = lines.finish();
                }
                Rule::open_comment => open_comment = inner_comment(child),
                _ => self.statement_line(child, &mut body),
            }
        }
        Some(SkillDecl {
            name: name?,
            params,
            header_comment,
            contracts,
            open_comment,
            body: body.finish(),
            span,
        })
    }

    fn param(&mut self, pair: Pair<Rule>) -> Option<Param> {
        let span = span_of(&pair);
        let mut words = Vec::new();
        let mut default = None;
        for child in children(pair) {
            match child.as_rule() {
                Rule::word => words.push(name_of(&child)),
                Rule::default => {
                    let inner = children(child).next()?;
                    default = Some(match inner.as_rule() {
                        Rule::condition => match self.condition(inner) {
                            // A bare name is a reference, not a condition.
                            Condition::Ref(name) => Expr::Ref(name),
                            condition => Expr::Condition(Box::new(condition)),
                        },
                        _ => self.expr(inner),
                    });
                }
                _ => {}
            }
        }
        let mut words = words.into_iter();
        Some(Param {
            name: words.next()?,
            ty: words.next()?,
            default,
            span,
        })
    }

    fn contract(&mut self, pair: Pair<Rule>) -> Option<Contract> {
        let span = span_of(&pair);
        let mut kind = None;
        let mut predicate = None;
        let mut help = None;
        for child in pair.into_inner() {
            match child.as_rule() {
                Rule::kw_requires => kind = Some(ContractKind::Requires),
                Rule::kw_ensures => kind = Some(ContractKind::Ensures),
                Rule::predicate => predicate = Some(self.predicate(child)),
                Rule::string => help = Some(self.text(child)),
                _ => {}
            }
        }
        Some(Contract {
            kind: kind?,
            predicate: predicate?,
            help,
            span,
        })
    }

    fn predicate(&mut self, pair: Pair<Rule>) -> Predicate {
        let span = span_of(&pair);
        match pair.as_rule() {
            Rule::predicate | Rule::pred_and => {
                let is_or = pair.as_rule() == Rule::predicate;
                let mut operands: Vec<Predicate> =
                    children(pair).map(|p| self.predicate(p)).collect();
                if operands.len() == 1 {
                    operands.remove(0)
                } else if is_or {
                    Predicate::Or(operands, span)
                } else {
                    Predicate::And(operands, span)
                }
            }
            Rule::pred_not => {
                let mut nots = Vec::new();
                let mut atom = None;
                for child in pair.into_inner() {
                    if child.as_rule() == Rule::kw_not {
                        nots.push(span_of(&child).start);
                    } else {
                        atom = Some(self.predicate(child));
                    }
                }
                let mut predicate = atom.unwrap_or(Predicate::Flag(Name {
                    text: String::new(),
                    span,
                }));
                self.limit_nots(&nots);
                for start in nots.into_iter().rev().take(MAX_NESTING) {
                    predicate = Predicate::Not(Box::new(predicate), Span::new(start, span.end));
                }
                predicate
            }
            Rule::pred_transition => {
                let mut words = children(pair).map(|p| name_of(&p));
                let empty = || Name {
                    text: String::new(),
                    span,
                };
                Predicate::Transition {
                    component: words.next().unwrap_or_else(empty),
                    from: words.next().unwrap_or_else(empty),
                    to: words.next().unwrap_or_else(empty),
                    span,
                }
            }
            Rule::pred_call => {
                let mut parts = children(pair);
                let name = parts.next().map(|p| name_of(&p)).unwrap_or(Name {
                    text: String::new(),
                    span,
                });
                let args = parts.map(|p| self.expr(p)).collect();
                Predicate::Call { name, args, span }
            }
            _ => Predicate::Flag(name_of(&pair)),
        }
    }

    fn task(&mut self, pair: Pair<Rule>, span: Span) -> Option<TaskDecl> {
        let mut names = Vec::new();
        let mut open_comment = None;
        let mut body = LineCollector::new();
        for child in children(pair) {
            match child.as_rule() {
                Rule::ident => names.push(name_of(&child)),
                Rule::open_comment => open_comment = inner_comment(child),
                Rule::blank => body.blank(),
                Rule::comment_line => {
                    if let Some(comment) = inner_comment(child) {
                        body.comment(comment);
                    }
                }
                Rule::task_item => {
                    let mut item = None;
                    let mut trailing = None;
                    for part in child.into_inner() {
                        match part.as_rule() {
                            Rule::comment => trailing = Some(comment_of(part)),
                            Rule::guard => item = self.guard(part).map(TaskItem::Guard),
                            Rule::on_error => {
                                let span = span_of(&part);
                                let (open_comment, body) = self.statement_block(part);
                                item = Some(TaskItem::OnError(OnError {
                                    open_comment,
                                    body,
                                    span,
                                }));
                            }
                            _ => item = self.statement(part).map(TaskItem::Statement),
                        }
                    }
                    if let Some(item) = item {
                        body.line(item, trailing);
                    }
                }
                _ => {}
            }
        }
        let mut names = names.into_iter();
        Some(TaskDecl {
            name: names.next()?,
            from: names.next()?,
            open_comment,
            body: body.finish(),
            span,
        })
    }

    fn guard(&mut self, pair: Pair<Rule>) -> Option<Guard> {
        let span = span_of(&pair);
        let mut condition = None;
        let mut action = None;
        for child in children(pair) {
            match child.as_rule() {
                Rule::condition => condition = Some(self.condition(child)),
                Rule::guard_abort => {
                    action = children(child)
                        .next()
                        .map(|p| GuardAction::Abort(self.text(p)));
                }
                Rule::guard_recover => {
                    let (open_comment, body) = self.statement_block(child);
                    action = Some(GuardAction::Recover { open_comment, body });
                }
                _ => {}
            }
        }
        Some(Guard {
            condition: condition?,
            action: action?,
            span,
        })
    }

    /// The opening comment and statement lines of an `on error` or `recover` block.
    fn statement_block(&mut self, pair: Pair<Rule>) -> (Option<Comment>, Block<Statement>) {
        let mut open_comment = None;
        let mut body = LineCollector::new();
        for child in children(pair) {
            match child.as_rule() {
                Rule::open_comment => open_comment = inner_comment(child),
                _ => self.statement_line(child, &mut body),
            }
        }
        (open_comment, body.finish())
    }

    fn statement_line(&mut self, pair: Pair<Rule>, lines: &mut LineCollector<Statement>) {
        match pair.as_rule() {
            Rule::blank => lines.blank(),
            Rule::comment_line => {
                if let Some(comment) = inner_comment(pair) {
                    lines.comment(comment);
                }
            }
            Rule::stmt_item => {
                let mut statement = None;
                let mut trailing = None;
                for part in pair.into_inner() {
                    match part.as_rule() {
                        Rule::comment => trailing = Some(comment_of(part)),
                        _ => statement = self.statement(part),
                    }
                }
                if let Some(statement) = statement {
                    lines.line(statement, trailing);
                }
            }
            _ => {}
        }
    }

    fn statement(&mut self, pair: Pair<Rule>) -> Option<Statement> {
        let span = span_of(&pair);
        match pair.as_rule() {
            Rule::abort_stmt => children(pair)
                .next()
                .map(|p| Statement::Abort(self.text(p), span)),
            Rule::call_stmt => {
                let mut name = None;
                let mut args = Vec::new();
                let mut flag = None;
                let mut until = None;
                let mut target = None;
                for child in children(pair) {
                    match child.as_rule() {
                        Rule::ident => name = Some(name_of(&child)),
                        Rule::named_arg => {
                            let arg_span = span_of(&child);
                            let mut parts = children(child);
                            let arg_name = parts.next().map(|p| name_of(&p));
                            let value = parts.next().map(|p| self.expr(p));
                            if let (Some(name), Some(value)) = (arg_name, value) {
                                args.push(Arg {
                                    name,
                                    value,
                                    span: arg_span,
                                });
                            }
                        }
                        Rule::flag => flag = children(child).next().map(|p| name_of(&p)),
                        Rule::until_clause => until = self.until(child),
                        Rule::arrow => target = children(child).next().map(|p| name_of(&p)),
                        _ => {}
                    }
                }
                Some(Statement::Call(Call {
                    name: name?,
                    args,
                    flag,
                    until,
                    target,
                    span,
                }))
            }
            Rule::motion_stmt => {
                let mut components = Vec::new();
                let mut until = None;
                let mut precise = None;
                let mut target = None;
                for child in children(pair) {
                    match child.as_rule() {
                        Rule::until_clause => until = self.until(child),
                        Rule::precise_clause => {
                            let precise_span = span_of(&child);
                            precise = Some(Precise {
                                condition: children(child).next().map(|p| name_of(&p)),
                                span: precise_span,
                            });
                        }
                        Rule::arrow => target = children(child).next().map(|p| name_of(&p)),
                        _ => {
                            if let Some(component) = self.component(child) {
                                components.push(component);
                            }
                        }
                    }
                }
                Some(Statement::Motion(Motion {
                    components,
                    until,
                    precise,
                    target,
                    span,
                }))
            }
            _ => None,
        }
    }

    /// A chain of `not`s nests the tree as deeply as parentheses do, so it has the same limit.
    fn limit_nots(&mut self, nots: &[usize]) {
        if nots.len() > MAX_NESTING {
            let start = nots[MAX_NESTING];
            self.problems.push(
                Problem::error(
                    codes::NESTING,
                    format!("more than {MAX_NESTING} `not`s in a row"),
                )
                .at(Span::new(start, start + 3), "this `not` is one too many")
                .help("`not not x` is `x`: remove the `not`s in pairs"),
            );
        }
    }

    fn until(&mut self, pair: Pair<Rule>) -> Option<Condition> {
        children(pair).next().map(|p| self.condition(p))
    }

    fn component(&mut self, pair: Pair<Rule>) -> Option<Component> {
        let span = span_of(&pair);
        let rule = pair.as_rule();
        let mut values: Vec<Expr> = children(pair).map(|p| self.expr(p)).collect();
        let mut take = || {
            if values.is_empty() {
                None
            } else {
                Some(values.remove(0))
            }
        };
        Some(match rule {
            Rule::c_translate => Component::Translate {
                dir: take()?,
                speed: take()?,
                span,
            },
            Rule::c_rotate => Component::Rotate {
                axis: take()?,
                centre: take()?,
                speed: take()?,
                span,
            },
            Rule::c_press => Component::Press {
                dir: take()?,
                force: take()?,
                span,
            },
            Rule::c_displace => Component::Displace {
                by: take()?,
                speed: take()?,
                span,
            },
            Rule::c_turn => Component::Turn {
                rotation: take()?,
                centre: take()?,
                speed: take()?,
                span,
            },
            _ => return None,
        })
    }

    fn condition(&mut self, pair: Pair<Rule>) -> Condition {
        let span = span_of(&pair);
        match pair.as_rule() {
            Rule::condition | Rule::cond_and => {
                let is_or = pair.as_rule() == Rule::condition;
                // Most conditions have one operand per level: no vector for those.
                let mut operands = children(pair);
                let first = match operands.next() {
                    Some(first) => self.condition(first),
                    None => {
                        return Condition::Ref(Name {
                            text: String::new(),
                            span,
                        })
                    }
                };
                let Some(second) = operands.next() else {
                    return first;
                };
                let mut all = vec![first, self.condition(second)];
                all.extend(operands.map(|p| self.condition(p)));
                if is_or {
                    Condition::Or(all, span)
                } else {
                    Condition::And(all, span)
                }
            }
            Rule::cond_not => {
                let mut nots = Vec::new();
                let mut atom = None;
                for child in pair.into_inner() {
                    if child.as_rule() == Rule::kw_not {
                        nots.push(span_of(&child).start);
                    } else {
                        atom = Some(self.condition(child));
                    }
                }
                let mut condition = atom.unwrap_or(Condition::Ref(Name {
                    text: String::new(),
                    span,
                }));
                self.limit_nots(&nots);
                for start in nots.into_iter().rev().take(MAX_NESTING) {
                    condition = Condition::Not(Box::new(condition), Span::new(start, span.end));
                }
                condition
            }
            Rule::comparison => {
                let mut measure = None;
                let mut op = CompareOp::Greater;
                let mut value = None;
                for child in children(pair) {
                    match child.as_rule() {
                        Rule::measure => measure = children(child).next().map(|m| self.measure(m)),
                        Rule::cmp_op => {
                            op = match child.as_str() {
                                "<" => CompareOp::Less,
                                "<=" => CompareOp::LessEqual,
                                ">=" => CompareOp::GreaterEqual,
                                "==" => CompareOp::Equal,
                                "!=" => CompareOp::NotEqual,
                                _ => CompareOp::Greater,
                            }
                        }
                        _ => value = Some(self.expr(child)),
                    }
                }
                Condition::Compare(Comparison {
                    measure: measure.unwrap_or(Measure::Time(span)),
                    op,
                    value: value.unwrap_or(Expr::Ref(Name {
                        text: String::new(),
                        span,
                    })),
                    span,
                })
            }
            _ => Condition::Ref(name_of(&pair)),
        }
    }

    fn measure(&mut self, pair: Pair<Rule>) -> Measure {
        let span = span_of(&pair);
        match pair.as_rule() {
            Rule::m_force => Measure::Force {
                along: children(pair).next().map(|p| self.expr(p)),
                span,
            },
            Rule::m_torque => Measure::Torque {
                about: children(pair).next().map(|p| self.expr(p)),
                span,
            },
            Rule::m_contacts => Measure::Contacts(span),
            Rule::m_distance => Measure::Distance(span),
            Rule::m_angle => Measure::Angle(span),
            _ => Measure::Time(span),
        }
    }

    fn expr(&mut self, pair: Pair<Rule>) -> Expr {
        match pair.as_rule() {
            Rule::vector => Expr::Vector(self.vector(pair)),
            Rule::quantity => Expr::Quantity(self.quantity(pair)),
            Rule::string => Expr::Text(self.text(pair)),
            Rule::condition => Expr::Condition(Box::new(self.condition(pair))),
            _ => Expr::Ref(name_of(&pair)),
        }
    }

    fn vector(&mut self, pair: Pair<Rule>) -> VectorLit {
        let span = span_of(&pair);
        let mut components = [0.0; 3];
        let mut index = 0;
        let mut unit = None;
        for child in pair.into_inner() {
            match child.as_rule() {
                Rule::number => {
                    if index < 3 {
                        components[index] = self.number(&child);
                    }
                    index += 1;
                }
                Rule::unit => unit = self.unit(&child),
                _ => {}
            }
        }
        VectorLit {
            components,
            unit,
            span,
        }
    }

    fn quantity(&mut self, pair: Pair<Rule>) -> Quantity {
        let span = span_of(&pair);
        let mut value = 0.0;
        let mut unit = None;
        for child in pair.into_inner() {
            match child.as_rule() {
                Rule::number => value = self.number(&child),
                Rule::unit => unit = self.unit(&child),
                _ => {}
            }
        }
        Quantity { value, unit, span }
    }

    fn number(&mut self, pair: &Pair<Rule>) -> f64 {
        match pair.as_str().parse::<f64>() {
            Ok(value) if value.is_finite() => value,
            _ => {
                self.problems.push(
                    Problem::error(
                        codes::LITERAL,
                        format!("the number `{}` is out of range", pair.as_str()),
                    )
                    .at(span_of(pair), "too large")
                    .help("write a number of at most about 1.8e308 in magnitude"),
                );
                0.0
            }
        }
    }

    fn integer(&mut self, pair: Pair<Rule>) -> usize {
        match pair.as_str().parse::<usize>() {
            Ok(value) => value,
            Err(_) => {
                self.problems.push(
                    Problem::error(
                        codes::LITERAL,
                        format!("the count `{}` is out of range", pair.as_str()),
                    )
                    .at(span_of(&pair), "too large")
                    .help("DOF counts are between 0 and 3"),
                );
                0
            }
        }
    }

    fn unit(&mut self, pair: &Pair<Rule>) -> Option<Unit> {
        // The grammar only accepts known spellings, so this always succeeds.
        Unit::from_symbol(pair.as_str())
    }

    fn text(&mut self, pair: Pair<Rule>) -> Text {
        let span = span_of(&pair);
        let raw = pair
            .into_inner()
            .next()
            .map(|p| p.as_str().to_string())
            .unwrap_or_default();
        let mut value = String::with_capacity(raw.len());
        let mut chars = raw.chars();
        while let Some(c) = chars.next() {
            if c == '\\' {
                match chars.next() {
                    Some('n') => value.push('\n'),
                    Some('r') => value.push('\r'),
                    Some('t') => value.push('\t'),
                    Some(other) => value.push(other),
                    None => {}
                }
            } else {
                value.push(c);
            }
        }
        Text { value, span }
    }
}

fn name_of(pair: &Pair<Rule>) -> Name {
    Name {
        text: pair.as_str().to_string(),
        span: span_of(pair),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_ok(text: &str) -> Program {
        match parse(&SourceFile::new("test.skill", text)) {
            Ok(program) => program,
            Err(problems) => panic!("{problems:#?}"),
        }
    }

    #[test]
    fn parses_the_design_sketch() {
        let program = parse_ok(
            "scene \"peg_in_hole.toml\"\n\
             hold peg in hole  # held, environment\n\
             state s0 = pose [134.0, -18.6, 0] mm rot [0, 0, -0.5] deg\n\
             state s1 = pose [1, 2, 3] mm expect t(2,1,0) r(2,1,0) restricted(1,1)\n\
             task insert from s0 {\n\
             \x20 guard force > 30 N => abort \"excess force\"\n\
             \x20 make_contact dir [0.42, -0.91, 0] speed 10 mm/s until force > 5 N -> s1\n\
             \x20 move by [-2, -1, 0] mm precise -> s1\n\
             }\n",
        );
        let states: Vec<_> = program.states().map(|s| s.name.text.as_str()).collect();
        assert_eq!(states, ["s0", "s1"]);
        let task = program.tasks().next().unwrap();
        assert_eq!(task.from.text, "s0");
        let statements: Vec<_> = task.body.items().collect();
        assert_eq!(statements.len(), 3);
        match statements[2] {
            TaskItem::Statement(Statement::Call(call)) => {
                assert_eq!(call.name.text, "move");
                assert_eq!(call.flag.as_ref().unwrap().text, "precise");
                assert_eq!(call.args[0].name.text, "by");
                assert_eq!(call.target.as_ref().unwrap().text, "s1");
            }
            other => panic!("{other:?}"),
        }
        let expect = program.states().nth(1).unwrap().expect.clone().unwrap();
        assert_eq!(expect.translation, [2, 1, 0]);
        assert_eq!(expect.restricted, Some([1, 1]));
        assert_eq!(expect.singular, None);
    }

    /// The grammar's keyword rules are the table's: each `kw_WORD` rule matches its word, every
    /// keyword of the table has its rule, and `ident` refuses exactly the reserved words.
    #[test]
    fn the_grammar_agrees_with_the_keyword_table() {
        let rules: Vec<Rule> = Rule::all_rules()
            .iter()
            .copied()
            .filter(|rule| format!("{rule:?}").starts_with("kw_"))
            .collect();
        for rule in &rules {
            let keyword = keyword_of(*rule)
                .unwrap_or_else(|| panic!("{rule:?} matches no keyword of the table"));
            assert!(
                SkillGrammar::parse(*rule, keyword.word).is_ok(),
                "{rule:?} does not match `{}`",
                keyword.word
            );
        }
        let measures = ["contacts", "distance", "angle", "time"];
        for keyword in keywords::KEYWORDS {
            let has_rule = rules.iter().any(|rule| keyword_of(*rule) == Some(keyword));
            assert!(
                has_rule || measures.contains(&keyword.word),
                "no rule `kw_{}`",
                keyword.word
            );
            let as_name = SkillGrammar::parse(Rule::ident, keyword.word)
                .is_ok_and(|mut pairs| pairs.next().is_some_and(|p| p.as_str() == keyword.word));
            assert_eq!(
                !as_name, keyword.reserved,
                "`{}` reserved in the table: {}, in the grammar: {}",
                keyword.word, keyword.reserved, !as_name
            );
        }
        for (rule, word) in [
            (Rule::m_contacts, "contacts"),
            (Rule::m_distance, "distance"),
            (Rule::m_angle, "angle"),
            (Rule::m_time, "time"),
        ] {
            assert!(SkillGrammar::parse(rule, word).is_ok());
        }
    }

    #[test]
    fn keywords_need_a_word_boundary() {
        // `states1` is not `state s1`.
        assert!(parse(&SourceFile::new("t", "states1 = pose [0, 0, 0] mm\n")).is_err());
        // A state may be named like a keyword prefix.
        parse_ok("state scenery = pose [0, 0, 0] mm\n");
    }

    #[test]
    fn one_flag_after_named_arguments() {
        let program =
            parse_ok("skill s(a: direction) {\n  move by a speed b precise until time > 2 s\n}\n");
        let skill = program.skills().next().unwrap();
        let statement = skill.body.items().next().unwrap();
        match statement {
            Statement::Call(call) => {
                assert_eq!(call.args.len(), 2);
                assert_eq!(call.flag.as_ref().unwrap().text, "precise");
                assert!(call.until.is_some());
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn comments_and_blank_lines_are_kept_collapsed() {
        let program = parse_ok("\n\n# a\n\n\n# b\nscene \"x\"  # trailing  \n\n\n# end\n\n");
        let line = &program.items.lines[0];
        assert_eq!(line.leading.len(), 3);
        assert!(matches!(line.leading[1], Trivia::Blank));
        assert_eq!(line.trailing.as_ref().unwrap().text, " trailing");
        assert_eq!(program.items.closing.len(), 2);
    }

    #[test]
    fn deep_nesting_is_a_diagnostic_not_a_crash() {
        let deep = format!(
            "task t from s {{\n  guard {}force > 1 N{} => abort \"x\"\n}}\n",
            "(".repeat(100_000),
            ")".repeat(100_000)
        );
        let problems = parse(&SourceFile::new("deep.skill", deep)).unwrap_err();
        assert_eq!(problems[0].code, codes::NESTING);
        // 60 levels are fine.
        let ok = format!(
            "task t from s {{\n  guard {}force > 1 N{} => abort \"x\"\n}}\n",
            "(".repeat(60),
            ")".repeat(60)
        );
        parse_ok(&ok);
    }

    #[test]
    fn syntax_errors_name_what_was_expected() {
        let problems =
            parse(&SourceFile::new("t.skill", "state s0 = pose [1, 2] mm\n")).unwrap_err();
        assert_eq!(problems[0].code, codes::SYNTAX);
        assert!(
            problems[0].message.contains("expected"),
            "{}",
            problems[0].message
        );
        assert!(problems[0].help.contains("state NAME = pose"));
    }

    #[test]
    fn out_of_range_numbers_are_literal_errors() {
        let problems = parse(&SourceFile::new(
            "t.skill",
            "state s0 = pose [1e999, 0, 0] mm\n",
        ))
        .unwrap_err();
        assert_eq!(problems[0].code, codes::LITERAL);
    }
}
