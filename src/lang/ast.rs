//! The typed syntax tree of a skill program, with byte spans into the source text.
//!
//! Comments and blank lines are part of the tree (as [`Trivia`] before a line and a trailing
//! comment after it) so that the formatter keeps them. Spans compare like any other field;
//! [`super::spans::without_spans`] removes them to compare trees by structure and text.

use std::fmt;
use std::ops::{Deref, Range};
use std::sync::{Arc, OnceLock};

use super::small_string::SmallString;
use super::units::Unit;

/// A byte range `start..end` in the source text.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }
    pub fn len(&self) -> usize {
        self.end.saturating_sub(self.start)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl From<Span> for miette::SourceSpan {
    fn from(span: Span) -> miette::SourceSpan {
        (span.start, span.len()).into()
    }
}

/// A `#` comment; `text` is everything after the `#` up to the end of the line, trailing
/// whitespace removed.
#[derive(Debug, Clone, PartialEq)]
pub struct Comment {
    pub text: SmallString,
    pub span: Span,
}

/// What precedes an item on lines of its own.
#[derive(Debug, Clone, PartialEq)]
pub enum Trivia {
    /// One or more empty lines (kept as one).
    Blank,
    Comment(Comment),
}

/// One item on its line, with the comment lines before it and a trailing comment.
#[derive(Debug, Clone, PartialEq)]
pub struct Line<T> {
    pub leading: Vec<Trivia>,
    pub item: T,
    pub trailing: Option<Comment>,
}

/// The lines of a block (or of the whole program), plus the trivia after the last line.
#[derive(Debug, Clone, PartialEq)]
pub struct Block<T> {
    pub lines: Vec<Line<T>>,
    pub closing: Vec<Trivia>,
}

impl<T> Default for Block<T> {
    fn default() -> Self {
        Block {
            lines: Vec::new(),
            closing: Vec::new(),
        }
    }
}

impl<T> Block<T> {
    pub fn items(&self) -> impl Iterator<Item = &T> {
        self.lines.iter().map(|line| &line.item)
    }
}

/// A name as written, with its span.
#[derive(Debug, Clone, PartialEq)]
pub struct Name {
    pub text: SmallString,
    pub span: Span,
}

/// A string literal (unescaped value).
#[derive(Debug, Clone, PartialEq)]
pub struct Text {
    pub value: String,
    pub span: Span,
}

/// A number with an optional unit, e.g. `10 mm/s` or `2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    pub value: f64,
    pub unit: Option<Unit>,
    pub span: Span,
}

/// A 3-vector with an optional unit, e.g. `[0.42, -0.91, 0]` or `[1, 2, 3] mm`.
#[derive(Debug, Clone, PartialEq)]
pub struct VectorLit {
    pub components: [f64; 3],
    pub unit: Option<Unit>,
    pub span: Span,
}

/// A whole program: its top-level lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    pub items: Block<Item>,
}

impl Program {
    pub fn items(&self) -> impl Iterator<Item = &Item> {
        self.items.items()
    }
    pub fn states(&self) -> impl Iterator<Item = &StateDecl> {
        self.items().filter_map(|item| match item {
            Item::State(state) => Some(state),
            _ => None,
        })
    }
    pub fn skills(&self) -> impl Iterator<Item = &SkillDecl> {
        self.items().filter_map(|item| match item {
            Item::Skill(skill) => Some(skill),
            _ => None,
        })
    }
    pub fn tasks(&self) -> impl Iterator<Item = &TaskDecl> {
        self.items().filter_map(|item| match item {
            Item::Task(task) => Some(task),
            _ => None,
        })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    Scene(SceneDecl),
    Hold(HoldDecl),
    State(StateDecl),
    Skill(SkillDecl),
    Task(TaskDecl),
}

/// `scene "file.toml"`: the scene file, relative to the program file.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneDecl {
    pub path: Text,
    pub span: Span,
}

/// `hold peg in hole`: the held object and the environment object.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldDecl {
    pub held: Name,
    pub environment: Name,
    pub span: Span,
}

/// `state s1 = pose [x, y, z] mm rot [rx, ry, rz] deg expect t(2,1,0) r(3,0,0)`.
///
/// `rot` is a rotation vector (axis times angle) of the held frame in the environment frame.
#[derive(Debug, Clone, PartialEq)]
pub struct StateDecl {
    pub name: Name,
    pub position: VectorLit,
    pub rotation: Option<VectorLit>,
    pub expect: Option<ExpectedIndices>,
    pub span: Span,
}

/// Asserted DOF indices of a state, compared by the checker with the recomputed ones.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpectedIndices {
    /// Translation (maintaining, detaching, constraining).
    pub translation: [usize; 3],
    /// Rotation (maintaining, detaching, constraining).
    pub rotation: [usize; 3],
    pub restricted: Option<[usize; 2]>,
    pub singular: Option<[usize; 2]>,
    pub span: Span,
}

/// `skill name(params) requires … ensures … { body }`.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillDecl {
    pub name: Name,
    pub params: Vec<Param>,
    /// Comment after the `)` of the header line.
    pub header_comment: Option<Comment>,
    pub contracts: Block<Contract>,
    /// Comment after the opening `{`.
    pub open_comment: Option<Comment>,
    pub body: Block<Statement>,
    pub span: Span,
}

/// `name: type = default`.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    pub name: Name,
    pub ty: Name,
    pub default: Option<Expr>,
    pub span: Span,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContractKind {
    /// Checked on the source state.
    Requires,
    /// Checked on the target state (and the transition from the source).
    Ensures,
}

/// `requires PREDICATE [help "…"]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Contract {
    pub kind: ContractKind,
    pub predicate: Predicate,
    pub help: Option<Text>,
    pub span: Span,
}

/// A DOF predicate of a contract.
#[derive(Debug, Clone, PartialEq)]
pub enum Predicate {
    /// `maintaining(dir)`, `rotation_blocked(axis, about)`, `singular(translation)`, …
    Call {
        name: Name,
        args: Vec<Expr>,
        span: Span,
    },
    /// `transition(translation: maintaining -> detaching)`.
    Transition {
        component: Name,
        from: Name,
        to: Name,
        span: Span,
    },
    /// A flag parameter: true when the call gives it.
    Flag(Name),
    Not(Box<Predicate>, Span),
    And(Vec<Predicate>, Span),
    Or(Vec<Predicate>, Span),
}

impl Predicate {
    pub fn span(&self) -> Span {
        match self {
            Predicate::Call { span, .. } | Predicate::Transition { span, .. } => *span,
            Predicate::Flag(name) => name.span,
            Predicate::Not(_, span) | Predicate::And(_, span) | Predicate::Or(_, span) => *span,
        }
    }
}

/// `task name from state { … }`.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskDecl {
    pub name: Name,
    pub from: Name,
    pub open_comment: Option<Comment>,
    pub body: Block<TaskItem>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum TaskItem {
    /// Boxed: a guard is large and rare, and every line of a task is as large as its largest item.
    Guard(Box<Guard>),
    OnError(OnError),
    Statement(Statement),
}

/// `guard CONDITION => abort "message"` or `guard CONDITION => recover { … }`.
#[derive(Debug, Clone, PartialEq)]
pub struct Guard {
    pub condition: Condition,
    pub action: GuardAction,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum GuardAction {
    Abort(Text),
    Recover {
        open_comment: Option<Comment>,
        body: Block<Statement>,
    },
}

/// `on error { … }`: runs when a `-> state` expectation of the task fails.
#[derive(Debug, Clone, PartialEq)]
pub struct OnError {
    pub open_comment: Option<Comment>,
    pub body: Block<Statement>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Statement {
    Call(Call),
    Motion(Motion),
    /// `abort "message"`.
    Abort(Text, Span),
}

impl Statement {
    pub fn span(&self) -> Span {
        match self {
            Statement::Call(call) => call.span,
            Statement::Motion(motion) => motion.span,
            Statement::Abort(_, span) => *span,
        }
    }
    /// The `-> state` expectation, if any.
    pub fn target(&self) -> Option<&Name> {
        match self {
            Statement::Call(call) => call.target.as_ref(),
            Statement::Motion(motion) => motion.target.as_ref(),
            Statement::Abort(..) => None,
        }
    }
}

/// A skill call: `make_contact dir [0, 0, -1] speed 10 mm/s until force > 5 N -> s1`.
///
/// Named arguments come first, then at most one flag (`precise`), the `until` condition and
/// the expected target state.
#[derive(Debug, Clone, PartialEq)]
pub struct Call {
    pub name: Name,
    pub args: Arguments,
    pub flag: Option<Name>,
    /// Inline: the parser adds a task's line where it is parsed, so the statement moves little,
    /// and a box would be an allocation (and a free) per call with a condition.
    pub until: Option<Condition>,
    pub target: Option<Name>,
    pub span: Span,
}

/// Elements of a node (a call's arguments, an `and`'s or `or`'s operands) as a range of a pool
/// that holds those of every such node of one parse: a node allocates (and frees) nothing for
/// them, where a vector each cost an allocation and a free.
pub struct Pooled<T> {
    /// Filled once, by the parser, when the whole text has parsed; `None` when empty.
    pool: Option<Arc<OnceLock<Vec<T>>>>,
    start: u32,
    end: u32,
}

/// The pool that [`Pooled`] ranges of one parse refer to, filled when the text has parsed.
pub type Pool<T> = Arc<OnceLock<Vec<T>>>;

/// The arguments of a call.
pub type Arguments = Pooled<Arg>;

/// The operands of an `and` or an `or` (at least two).
pub type Operands = Pooled<Condition>;

impl<T> Pooled<T> {
    /// `range` of the elements that `pool` will hold when it is filled.
    pub fn in_pool(pool: &Pool<T>, range: Range<usize>) -> Pooled<T> {
        if range.is_empty() {
            return Pooled::default();
        }
        let narrow = |at: usize| u32::try_from(at).expect("fewer than 2^32 nodes in a text");
        Pooled {
            pool: Some(Arc::clone(pool)),
            start: narrow(range.start),
            end: narrow(range.end),
        }
    }

    fn owned_pool(&mut self) -> Option<&mut Vec<T>> {
        self.pool
            .as_mut()
            .and_then(Arc::get_mut)
            .and_then(OnceLock::get_mut)
    }
}

impl<T: Clone> Pooled<T> {
    /// The elements, to change them in place (copied into a pool of their own first, unless
    /// they are the whole of one that nothing else shares).
    pub fn make_mut(&mut self) -> &mut [T] {
        let (start, end) = (self.start, self.end as usize);
        let sole = start == 0 && self.owned_pool().is_some_and(|all| all.len() == end);
        if !sole {
            *self = Pooled::from(self.to_vec());
        }
        self.owned_pool().map_or(&mut [], |all| &mut all[..])
    }
}

impl<T> Default for Pooled<T> {
    fn default() -> Pooled<T> {
        Pooled {
            pool: None,
            start: 0,
            end: 0,
        }
    }
}

impl<T> Clone for Pooled<T> {
    fn clone(&self) -> Pooled<T> {
        Pooled {
            pool: self.pool.clone(),
            start: self.start,
            end: self.end,
        }
    }
}

impl<T> From<Vec<T>> for Pooled<T> {
    fn from(elements: Vec<T>) -> Pooled<T> {
        let pool = Arc::new(OnceLock::new());
        let pooled = Pooled::in_pool(&pool, 0..elements.len());
        if pool.set(elements).is_err() {
            unreachable!("a new pool is empty");
        }
        pooled
    }
}

impl<T> Deref for Pooled<T> {
    type Target = [T];
    /// Inline: the checker reads every call's arguments, some several times.
    #[inline]
    fn deref(&self) -> &[T] {
        match self.pool.as_deref().and_then(OnceLock::get) {
            Some(all) => &all[self.start as usize..self.end as usize],
            None => &[],
        }
    }
}

impl<'a, T> IntoIterator for &'a Pooled<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<T: PartialEq> PartialEq for Pooled<T> {
    fn eq(&self, other: &Pooled<T>) -> bool {
        **self == **other
    }
}

impl<T: fmt::Debug> fmt::Debug for Pooled<T> {
    fn fmt(&self, formatter: &mut fmt::Formatter) -> fmt::Result {
        formatter.debug_list().entries(self.iter()).finish()
    }
}

/// `name value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Arg {
    pub name: Name,
    pub value: Expr,
    pub span: Span,
}

/// The primitive hybrid motion: `motion translate dir at speed, press n with 3 N until …`.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    pub components: Vec<Component>,
    /// Boxed: a condition is large, and the statement moves through the parser's attempts.
    pub until: Option<Box<Condition>>,
    pub precise: Option<Precise>,
    pub target: Option<Name>,
    pub span: Span,
}

/// `precise` or `precise if FLAG`.
#[derive(Debug, Clone, PartialEq)]
pub struct Precise {
    pub condition: Option<Name>,
    pub span: Span,
}

/// One set-point of a hybrid motion.
#[derive(Debug, Clone, PartialEq)]
pub enum Component {
    /// `translate DIR at VELOCITY`: velocity control along a direction.
    Translate { dir: Expr, speed: Expr, span: Span },
    /// `rotate AXIS about CENTRE at ANGULAR_VELOCITY`.
    Rotate {
        axis: Expr,
        centre: Expr,
        speed: Expr,
        span: Span,
    },
    /// `press DIR with FORCE`: force control along a direction.
    Press { dir: Expr, force: Expr, span: Span },
    /// `displace DISPLACEMENT at VELOCITY`: position control by a displacement.
    Displace { by: Expr, speed: Expr, span: Span },
    /// `turn ROTATION about CENTRE at ANGULAR_VELOCITY`: position control by a rotation vector.
    Turn {
        rotation: Expr,
        centre: Expr,
        speed: Expr,
        span: Span,
    },
}

impl Component {
    pub fn span(&self) -> Span {
        match self {
            Component::Translate { span, .. }
            | Component::Rotate { span, .. }
            | Component::Press { span, .. }
            | Component::Displace { span, .. }
            | Component::Turn { span, .. } => *span,
        }
    }
}

/// A value: an argument, a default, a threshold or a predicate argument.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Vector(VectorLit),
    Quantity(Quantity),
    Text(Text),
    /// A parameter of the enclosing skill.
    Ref(Name),
    /// A condition (only as the default of a `condition` parameter).
    Condition(Box<Condition>),
}

impl Expr {
    pub fn span(&self) -> Span {
        match self {
            Expr::Vector(vector) => vector.span,
            Expr::Quantity(quantity) => quantity.span,
            Expr::Text(text) => text.span,
            Expr::Ref(name) => name.span,
            Expr::Condition(condition) => condition.span(),
        }
    }
}

/// An `until` or `guard` condition.
#[derive(Debug, Clone, PartialEq)]
pub enum Condition {
    Compare(Comparison),
    /// A `condition` parameter of the enclosing skill.
    Ref(Name),
    Not(Box<Condition>, Span),
    /// At least two operands.
    And(Operands, Span),
    /// At least two operands.
    Or(Operands, Span),
}

impl Condition {
    pub fn span(&self) -> Span {
        match self {
            Condition::Compare(comparison) => comparison.span,
            Condition::Ref(name) => name.span,
            Condition::Not(_, span) | Condition::And(_, span) | Condition::Or(_, span) => *span,
        }
    }
}

/// `MEASURE OP VALUE`, e.g. `force along dir > threshold`.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub measure: Measure,
    pub op: CompareOp,
    pub value: Expr,
    pub span: Span,
}

/// What a condition measures (see docs/language.md for the sign conventions).
#[derive(Debug, Clone, PartialEq)]
pub enum Measure {
    /// The force magnitude, or its component along a direction (boxed, as it is rare: a
    /// comparison then moves inline, in a few registers, through the parser).
    Force {
        along: Option<Box<Expr>>,
        span: Span,
    },
    /// The torque magnitude, or its component about an axis (boxed, as `along`).
    Torque {
        about: Option<Box<Expr>>,
        span: Span,
    },
    /// The number of contacts.
    Contacts(Span),
    /// The distance travelled since the motion started.
    Distance(Span),
    /// The angle turned since the motion started.
    Angle(Span),
    /// The time since the motion started.
    Time(Span),
}

impl Measure {
    pub fn span(&self) -> Span {
        match self {
            Measure::Force { span, .. } | Measure::Torque { span, .. } => *span,
            Measure::Contacts(span)
            | Measure::Distance(span)
            | Measure::Angle(span)
            | Measure::Time(span) => *span,
        }
    }
    pub fn keyword(&self) -> &'static str {
        match self {
            Measure::Force { .. } => "force",
            Measure::Torque { .. } => "torque",
            Measure::Contacts(_) => "contacts",
            Measure::Distance(_) => "distance",
            Measure::Angle(_) => "angle",
            Measure::Time(_) => "time",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CompareOp {
    Less,
    LessEqual,
    Greater,
    GreaterEqual,
    Equal,
    NotEqual,
}

impl CompareOp {
    pub fn symbol(self) -> &'static str {
        match self {
            CompareOp::Less => "<",
            CompareOp::LessEqual => "<=",
            CompareOp::Greater => ">",
            CompareOp::GreaterEqual => ">=",
            CompareOp::Equal => "==",
            CompareOp::NotEqual => "!=",
        }
    }
}
