//! Skills: the embedded stdlib, the registry of callable skills, and the checks of skill
//! declarations, calls, motions and statements (names, arity, types, units).

use std::cell::{Cell, RefCell};
use std::sync::OnceLock;

use crate::lang::ast::*;
use crate::lang::diagnostic::{codes, Problem, SourceFile};
use crate::lang::parse;
use crate::lang::small_string::SmallString;
use crate::lang::units::Dimension;

use super::contracts;
use super::names::{NameMap, NameSet};
use super::repeats::CleanConditions;
use super::types::{
    check_condition, check_positive, check_value, ParamInfo, Scope, Sink, Type, TYPE_NAMES,
};
use crate::lang::suggest::did_you_mean;

/// The stdlib sources, embedded so that the binary works anywhere.
pub const STDLIB_SOURCES: &[(&str, &str)] = &[
    (
        "stdlib/make_contact.skill",
        include_str!("../../stdlib/make_contact.skill"),
    ),
    (
        "stdlib/make_contact_rot.skill",
        include_str!("../../stdlib/make_contact_rot.skill"),
    ),
    (
        "stdlib/slide.skill",
        include_str!("../../stdlib/slide.skill"),
    ),
    (
        "stdlib/slide_rot.skill",
        include_str!("../../stdlib/slide_rot.skill"),
    ),
    ("stdlib/move.skill", include_str!("../../stdlib/move.skill")),
    (
        "stdlib/depart.skill",
        include_str!("../../stdlib/depart.skill"),
    ),
];

/// A callable skill: its declaration, parameters and file.
#[derive(Debug, Clone)]
pub struct SkillInfo {
    pub name: String,
    pub params: Vec<ParamInfo>,
    /// The position in `params` of the parameter `until` (the call's `until` condition).
    pub until: Option<usize>,
    /// The positions in `params` of the parameters a call must give: no default, no flag.
    pub required: Vec<usize>,
    pub decl: SkillDecl,
    /// The predicates of `decl.contracts`, in their order, resolved for evaluation.
    pub predicates: Vec<contracts::Resolved>,
    /// What those predicates read of a call (the key of a clean replay's contracts).
    pub contract_inputs: contracts::Inputs,
    pub file: SourceFile,
    pub stdlib: bool,
}

impl SkillInfo {
    pub fn new(decl: &SkillDecl, file: &SourceFile, stdlib: bool) -> SkillInfo {
        let predicates: Vec<contracts::Resolved> = decl
            .contracts
            .items()
            .map(|contract| contracts::Resolved::new(&contract.predicate))
            .collect();
        let params: Vec<ParamInfo> = decl
            .params
            .iter()
            .map(|param| ParamInfo {
                name: param.name.text.to_string(),
                ty: Type::from_name(&param.ty.text),
                default: param.default.clone(),
                span: param.span,
            })
            .collect();
        SkillInfo {
            name: decl.name.text.to_string(),
            until: params.iter().position(|param| param.name == "until"),
            required: (0..params.len())
                .filter(|&position| {
                    params[position].default.is_none() && params[position].ty != Some(Type::Flag)
                })
                .collect(),
            params,
            decl: decl.clone(),
            contract_inputs: contracts::Inputs::of(&predicates),
            predicates,
            file: file.clone(),
            stdlib,
        }
    }
    pub fn param(&self, name: &str) -> Option<&ParamInfo> {
        self.params.iter().find(|param| param.name == name)
    }
    /// The position of the parameter `name` in `params`.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|param| param.name == name)
    }
    pub fn scope(&self) -> Scope<'_> {
        Scope::Skill {
            skill: &self.name,
            params: &self.params,
        }
    }
}

/// The parsed and checked stdlib (once per process).
pub struct Stdlib {
    pub skills: Vec<SkillInfo>,
    /// Problems of the stdlib itself (none in a correct build; tests assert it).
    pub problems: Vec<Problem>,
}

pub fn stdlib() -> &'static Stdlib {
    static STDLIB: OnceLock<Stdlib> = OnceLock::new();
    STDLIB.get_or_init(|| {
        let mut skills = Vec::new();
        let mut problems = Vec::new();
        for (name, text) in STDLIB_SOURCES {
            let file = SourceFile::new(name, *text);
            match parse(&file) {
                Ok(program) => skills.extend(
                    program
                        .skills()
                        .map(|decl| SkillInfo::new(decl, &file, true)),
                ),
                Err(errors) => problems.extend(errors),
            }
        }
        let registry = Registry::new(skills.iter());
        for skill in &skills {
            let mut sink = Sink {
                file: &skill.file,
                problems: &mut problems,
            };
            check_skill_decl(&mut sink, skill, &registry);
        }
        Stdlib { skills, problems }
    })
}

/// The skills a program can call, by name.
pub struct Registry<'a> {
    /// Each name's position in `names` and `skills`.
    by_name: NameMap<&'a str, usize>,
    /// As written in the skills' declarations: compared in a few word compares, not `memcmp`.
    names: Vec<&'a SmallString>,
    /// The skills of `names`, in its order.
    skills: Vec<&'a SkillInfo>,
    /// The latest two skills found (their positions in `skills`), newest first: a task's calls
    /// take turns among a few skills, found here by a compare of their names instead of a hash.
    recent: Cell<[Option<usize>; 2]>,
}

impl<'a> Registry<'a> {
    pub fn new(skills: impl Iterator<Item = &'a SkillInfo>) -> Registry<'a> {
        let mut by_name = NameMap::default();
        let mut names = Vec::new();
        let mut found = Vec::new();
        for skill in skills {
            match by_name.get(skill.name.as_str()) {
                // A later skill of the same name is the one called.
                Some(&position) => found[position] = skill,
                None => {
                    by_name.insert(skill.name.as_str(), names.len());
                    names.push(&skill.decl.name.text);
                    found.push(skill);
                }
            }
        }
        Registry {
            skills: found,
            by_name,
            names,
            recent: Cell::new([None, None]),
        }
    }
    /// The skills' names, in their order.
    pub fn names(&self) -> impl Iterator<Item = &'a str> + '_ {
        self.names.iter().map(|name| name.as_str())
    }
    /// Inline: the replay looks every call's skill up, mostly in the two compares below.
    #[inline]
    pub fn get(&self, name: &SmallString) -> Option<&'a SkillInfo> {
        let [newest, older] = self.recent.get();
        // Plain tests, not `Option::filter`, which was not inlined (a call each).
        if let Some(position) = newest {
            if self.names[position] == name {
                return Some(self.skills[position]);
            }
        }
        if let Some(position) = older {
            if self.names[position] == name {
                self.recent.set([older, newest]);
                return Some(self.skills[position]);
            }
        }
        let position = *self.by_name.get(name.as_str())?;
        self.recent.set([Some(position), newest]);
        Some(self.skills[position])
    }
}

/// A set of parameter positions: a bit per parameter, in a word for the first 64 (any skill
/// a person writes) and in a vector past them.
#[derive(Default)]
struct ParamSet {
    first: u64,
    more: Vec<usize>,
}

impl ParamSet {
    fn insert(&mut self, position: usize) {
        match u32::try_from(position)
            .ok()
            .and_then(|p| 1u64.checked_shl(p))
        {
            Some(bit) => self.first |= bit,
            None => self.more.push(position),
        }
    }
    fn contains(&self, position: usize) -> bool {
        match u32::try_from(position)
            .ok()
            .and_then(|p| 1u64.checked_shl(p))
        {
            Some(bit) => self.first & bit != 0,
            None => self.more.contains(&position),
        }
    }
}

/// What a statement may refer to besides its scope.
pub struct StatementContext<'a> {
    pub registry: &'a Registry<'a>,
    /// The program's state names (`None` in a skill body, where `-> state` is not allowed).
    pub states: Option<&'a StateNames>,
}

/// The program's state names, and the latest two found: a task's statements go back and forth
/// between a few states, found again by a compare of their names instead of a hash.
pub struct StateNames {
    names: NameSet<String>,
    recent: RefCell<[Option<SmallString>; 2]>,
}

impl StateNames {
    pub fn new(names: NameSet<String>) -> StateNames {
        StateNames {
            names,
            recent: RefCell::new([None, None]),
        }
    }

    pub fn contains(&self, name: &SmallString) -> bool {
        let mut recent = self.recent.borrow_mut();
        if recent.iter().flatten().any(|known| known == name) {
            return true;
        }
        let known = self.names.contains(name.as_str());
        if known {
            *recent = [Some(name.clone()), recent[0].take()];
        }
        known
    }

    pub fn iter(&self) -> impl Iterator<Item = &str> {
        self.names.iter().map(String::as_str)
    }
}

/// Checks a skill declaration: parameters, defaults, contracts and body.
pub fn check_skill_decl(sink: &mut Sink, skill: &SkillInfo, registry: &Registry) {
    let decl = &skill.decl;
    let mut seen = NameSet::default();
    for param in &decl.params {
        if !seen.insert(param.name.text.as_str()) {
            sink.push(
                Problem::error(
                    codes::DUPLICATE,
                    format!("the parameter `{}` is declared twice", param.name.text),
                )
                .at(param.name.span, "declared again here")
                .help("rename or remove one of the two parameters"),
            );
        }
        let Some(ty) = Type::from_name(&param.ty.text) else {
            sink.push(
                Problem::error(codes::TYPE, format!("unknown type `{}`", param.ty.text))
                    .at(param.ty.span, "not a type")
                    .help(
                        match did_you_mean(&param.ty.text, TYPE_NAMES.iter().copied()) {
                            Some(close) => format!("did you mean `{close}`?"),
                            None => format!("the types are {}", TYPE_NAMES.join(", ")),
                        },
                    ),
            );
            continue;
        };
        if param.name.text == "until" && ty != Type::Condition {
            sink.push(
                Problem::error(codes::TYPE, "the parameter `until` must be a condition")
                    .at(param.ty.span, "not `condition`")
                    .help("write `until: condition = force > threshold`"),
            );
        }
        if let Some(default) = &param.default {
            if ty == Type::Flag {
                sink.push(
                    Problem::error(codes::TYPE, "a flag has no default")
                        .at(default.span(), "remove this")
                        .help(format!(
                            "a flag is false unless the call writes `{}`",
                            param.name.text
                        )),
                );
            } else {
                let role = format_args!("the default of `{}`", param.name.text);
                if check_value(sink, skill.scope(), default, ty, &role) {
                    check_positive(sink, default, ty, &role);
                }
            }
        }
    }
    for contract in decl.contracts.items() {
        contracts::validate(sink, skill.scope(), contract.kind, &contract.predicate);
    }
    let context = StatementContext {
        registry,
        states: None,
    };
    check_block(sink, skill.scope(), &context, &decl.body);
}

pub fn check_block(
    sink: &mut Sink,
    scope: Scope,
    context: &StatementContext,
    block: &Block<Statement>,
) {
    for statement in block.items() {
        check_statement(sink, scope, context, statement);
    }
}

pub fn check_statement(
    sink: &mut Sink,
    scope: Scope,
    context: &StatementContext,
    statement: &Statement,
) {
    match statement {
        Statement::Call(call) => {
            check_call(sink, scope, context, call, None);
        }
        Statement::Motion(motion) => check_motion(sink, scope, context, motion),
        Statement::Abort(..) => {}
    }
}

fn check_target(sink: &mut Sink, context: &StatementContext, target: &Option<Name>) {
    let Some(target) = target else { return };
    match context.states {
        None => sink.push(
            Problem::error(codes::PROGRAM, "a skill body cannot expect a state")
                .at(target.span, "`-> state` belongs in a task")
                .help("states are the program's; remove `-> state` here and write it on the call in the task"),
        ),
        Some(states) if !states.contains(&target.text) => sink.push(unknown_state(target, states)),
        Some(_) => {}
    }
}

pub fn unknown_state(name: &Name, states: &StateNames) -> Problem {
    let mut names: Vec<&str> = states.iter().collect();
    names.sort_unstable();
    Problem::error(codes::NAME, format!("unknown state `{}`", name.text))
        .at(name.span, "no state of this name")
        .help(match did_you_mean(&name.text, names.iter().copied()) {
            Some(close) => format!("did you mean `{close}`?"),
            None if names.is_empty() => {
                format!(
                    "declare it: `state {} = pose [x, y, z] mm rot [rx, ry, rz] deg`",
                    name.text
                )
            }
            None => format!(
                "the states are {}; or declare `state {} = pose [x, y, z] mm`",
                names.join(", "),
                name.text
            ),
        })
}

/// Checks a call; returns the called skill when it exists. `clean_untils` (in a task, whose
/// conditions' check reads nothing but the condition) skips an `until` written as one found
/// clean, and remembers one found clean.
pub fn check_call<'a>(
    sink: &mut Sink,
    scope: Scope,
    context: &StatementContext<'a>,
    call: &Call,
    clean_untils: Option<&mut CleanConditions>,
) -> Option<&'a SkillInfo> {
    check_target(sink, context, &call.target);
    let Some(skill) = context.registry.get(&call.name.text) else {
        sink.push(
            Problem::error(codes::NAME, format!("unknown skill `{}`", call.name.text))
                .at(call.name.span, "no skill of this name")
                .help(
                    match did_you_mean(&call.name.text, context.registry.names()) {
                        Some(close) => format!("did you mean `{close}`?"),
                        None => format!(
                            "the skills are {}; or define `skill {}(…)`",
                            context.registry.names().collect::<Vec<_>>().join(", "),
                            call.name.text
                        ),
                    },
                ),
        );
        return None;
    };
    let param_names = || skill.params.iter().map(|param| param.name.as_str());
    // Which parameters the arguments give, by index: each argument's name is matched once.
    let mut given = ParamSet::default();
    for (index, arg) in call.args.iter().enumerate() {
        let position = skill.param_index(&arg.name.text);
        let duplicate = match position {
            Some(position) => given.contains(position),
            // A call gives a handful of arguments: searching them linearly beats a set.
            None => call.args[..index]
                .iter()
                .any(|earlier| earlier.name.text == arg.name.text),
        };
        if duplicate {
            sink.push(
                Problem::error(
                    codes::DUPLICATE,
                    format!("the argument `{}` is given twice", arg.name.text),
                )
                .at(arg.name.span, "given again here")
                .help("remove one of the two"),
            );
            continue;
        }
        let Some(position) = position else {
            sink.push(no_such_parameter(skill, &arg.name, param_names()));
            continue;
        };
        given.insert(position);
        let param = &skill.params[position];
        match param.ty {
            Some(Type::Flag) => sink.push(
                Problem::error(
                    codes::TYPE,
                    format!("`{}` is a flag and takes no value", arg.name.text),
                )
                .at(arg.value.span(), "remove this value")
                .help(format!(
                    "write `{}` alone, after the other arguments",
                    arg.name.text
                )),
            ),
            Some(ty) => {
                let role = format_args!("the argument `{}` of `{}`", arg.name.text, skill.name);
                if check_value(sink, scope, &arg.value, ty, &role) {
                    check_positive(sink, &arg.value, ty, &role);
                }
            }
            None => {}
        }
    }
    // The flag, when it names a flag (or untyped) parameter.
    let mut given_flag = None;
    if let Some(flag) = &call.flag {
        match skill.param(&flag.text) {
            Some(ParamInfo {
                ty: Some(Type::Flag) | None,
                ..
            }) => {
                given_flag = Some(flag.text.as_str());
            }
            Some(param) => {
                let ty = param.ty.unwrap_or(Type::Flag);
                sink.push(
                    Problem::error(codes::ARITY, format!("`{}` needs a value", flag.text))
                        .at(flag.span, format!("{} is expected after this", ty.noun()))
                        .help(format!("write `{} {}`", flag.text, ty.example())),
                );
            }
            None => sink.push(no_such_parameter(skill, flag, param_names())),
        }
    }
    let mut given_until = false;
    if let Some(until) = &call.until {
        match skill.until.map(|position| &skill.params[position]) {
            Some(ParamInfo {
                ty: Some(Type::Condition),
                ..
            }) => {
                given_until = true;
                match clean_untils {
                    Some(clean) if clean.contains(until) => {}
                    Some(clean) => {
                        let before = sink.problems.len();
                        check_condition(sink, scope, until);
                        if sink.problems.len() == before {
                            clean.insert(until);
                        }
                    }
                    None => check_condition(sink, scope, until),
                }
            }
            _ => sink.push(
                Problem::error(
                    codes::ARITY,
                    format!("`{}` takes no `until` condition", skill.name),
                )
                .at(until.span(), "not a parameter of this skill")
                .help(format!(
                    "remove the `until …`, or give `{}` a parameter `until: condition`",
                    skill.name
                )),
            ),
        }
    }
    for &position in &skill.required {
        let param = &skill.params[position];
        let given = given.contains(position)
            || given_flag == Some(param.name.as_str())
            || (given_until && param.name == "until");
        if !given {
            let ty = param.ty.unwrap_or(Type::Direction);
            sink.push(
                Problem::error(
                    codes::ARITY,
                    format!("`{}` needs the argument `{}`", skill.name, param.name),
                )
                .at(call.name.span, format!("`{}` is missing", param.name))
                .help(format!(
                    "add `{} {}` ({})",
                    param.name,
                    ty.example(),
                    ty.noun()
                )),
            );
        }
    }
    Some(skill)
}

fn no_such_parameter<'a>(
    skill: &SkillInfo,
    name: &Name,
    names: impl Iterator<Item = &'a str> + Clone,
) -> Problem {
    Problem::error(
        codes::NAME,
        format!("`{}` has no parameter `{}`", skill.name, name.text),
    )
    .at(name.span, "unknown argument")
    .help(match did_you_mean(&name.text, names.clone()) {
        Some(close) => format!("did you mean `{close}`?"),
        None => format!(
            "the parameters of `{}` are {}",
            skill.name,
            names.collect::<Vec<_>>().join(", ")
        ),
    })
}

/// A literal unitless vector, normalised.
fn literal_direction(expr: &Expr) -> Option<crate::geom::Vector> {
    match expr {
        Expr::Vector(vector) if vector.unit.is_none() => {
            let [x, y, z] = vector.components;
            let v = crate::geom::Vector::new(x, y, z);
            (v.norm() > 1e-12).then(|| v.normalize())
        }
        _ => None,
    }
}

pub fn check_motion(sink: &mut Sink, scope: Scope, context: &StatementContext, motion: &Motion) {
    let velocity = Type::Scalar(Dimension::Velocity);
    let angular = Type::Scalar(Dimension::AngularVelocity);
    let mut translational: Vec<Span> = Vec::new();
    let mut rotational: Vec<Span> = Vec::new();
    let mut moving: Vec<(Span, crate::geom::Vector)> = Vec::new();
    let mut pressing: Vec<(Span, crate::geom::Vector)> = Vec::new();
    for component in &motion.components {
        let mut value = |expr: &Expr, ty: Type, role: &'static str| {
            if check_value(sink, scope, expr, ty, &role) {
                check_positive(sink, expr, ty, &role);
            }
        };
        match component {
            Component::Translate { dir, speed, span } => {
                value(dir, Type::Direction, "the direction of `translate`");
                value(speed, velocity, "the speed of `translate`");
                translational.push(*span);
                if let Some(d) = literal_direction(dir) {
                    moving.push((*span, d));
                }
            }
            Component::Displace { by, speed, span } => {
                value(by, Type::Displacement, "the displacement of `displace`");
                value(speed, velocity, "the speed of `displace`");
                translational.push(*span);
            }
            Component::Press { dir, force, span } => {
                value(dir, Type::Direction, "the direction of `press`");
                value(
                    force,
                    Type::Scalar(Dimension::Force),
                    "the force of `press`",
                );
                if let Some(d) = literal_direction(dir) {
                    pressing.push((*span, d));
                }
            }
            Component::Rotate {
                axis,
                centre,
                speed,
                span,
            } => {
                value(axis, Type::Direction, "the axis of `rotate`");
                value(centre, Type::Point, "the centre of `rotate`");
                value(speed, angular, "the angular speed of `rotate`");
                rotational.push(*span);
            }
            Component::Turn {
                rotation,
                centre,
                speed,
                span,
            } => {
                value(rotation, Type::Rotation, "the rotation of `turn`");
                value(centre, Type::Point, "the centre of `turn`");
                value(speed, angular, "the angular speed of `turn`");
                rotational.push(*span);
            }
        }
    }
    for (spans, what) in [
        (&translational, "translational"),
        (&rotational, "rotational"),
    ] {
        if spans.len() > 1 {
            sink.push(
                Problem::error(codes::MOTION, format!("a motion has one {what} set-point"))
                    .at(spans[1], format!("a second {what} component"))
                    .also(spans[0], "the first")
                    .help("combine them into one vector, or write two `motion` lines"),
            );
        }
    }
    for (press_span, press) in &pressing {
        for (move_span, velocity) in &moving {
            if press.dot(velocity).abs() > contracts::DIRECTION_TOLERANCE {
                sink.push(
                    Problem::error(
                        codes::MOTION,
                        "a direction cannot be both velocity- and force-controlled",
                    )
                    .at(*press_span, "this force set-point")
                    .also(*move_span, "is not perpendicular to this velocity")
                    .help("per task-frame axis a motion sets either a velocity or a force: make the press direction perpendicular to the translation"),
                );
            }
        }
    }
    if let Some(until) = &motion.until {
        check_condition(sink, scope, until);
    }
    if let Some(Precise {
        condition: Some(flag),
        ..
    }) = &motion.precise
    {
        check_value(
            sink,
            scope,
            &Expr::Ref(flag.clone()),
            Type::Flag,
            &"the condition of `precise if`",
        );
    }
    check_target(sink, context, &motion.target);
}

/// Reports skills that call themselves, directly or through others (they never finish).
pub fn check_recursion(sink: &mut Sink, skills: &[&SkillInfo]) {
    let local: NameMap<&str, &SkillInfo> = skills
        .iter()
        .map(|skill| (skill.name.as_str(), *skill))
        .collect();
    for skill in skills {
        // Depth-first search from the skill's calls, looking for the skill again.
        let mut stack: Vec<(&str, Span)> = calls_of(skill)
            .map(|call| (call.name.text.as_str(), call.name.span))
            .collect();
        let mut visited = NameSet::default();
        while let Some((name, first_span)) = stack.pop() {
            if name == skill.name {
                sink.push(
                    Problem::error(
                        codes::PROGRAM,
                        format!("the skill `{}` calls itself", skill.name),
                    )
                    .at(first_span, "this call leads back to the skill")
                    .help("a skill is a fixed sequence of motions; unroll the repetition"),
                );
                break;
            }
            if !visited.insert(name) {
                continue;
            }
            if let Some(callee) = local.get(name) {
                stack.extend(calls_of(callee).map(|call| (call.name.text.as_str(), first_span)));
            }
        }
    }
}

fn calls_of(skill: &SkillInfo) -> impl Iterator<Item = &Call> {
    skill
        .decl
        .body
        .items()
        .filter_map(|statement| match statement {
            Statement::Call(call) => Some(call),
            _ => None,
        })
}
