//! The formatter's contract: parse → format → parse is the identity on the AST (spans aside),
//! and formatting is idempotent. Property test over generated programs, plus fixed examples.

use apo::lang::ast::*;
use apo::lang::spans::without_spans;
use apo::lang::units::Unit;
use apo::lang::{format_program, format_source, parse, SourceFile};
use proptest::prelude::*;

/// Words the grammar gives a meaning somewhere, and unit symbols: names avoid them so that a
/// generated tree always has a program text (users get a syntax or name error instead).
const TAKEN: &[&str] = &[
    "scene",
    "hold",
    "in",
    "state",
    "pose",
    "rot",
    "expect",
    "task",
    "from",
    "skill",
    "requires",
    "ensures",
    "guard",
    "abort",
    "recover",
    "on",
    "motion",
    "until",
    "and",
    "or",
    "not",
    "precise",
    "help",
    "error",
    "if",
    "translate",
    "rotate",
    "press",
    "displace",
    "turn",
    "at",
    "with",
    "about",
    "along",
    "t",
    "r",
    "restricted",
    "singular",
    "transition",
    "force",
    "torque",
    "contacts",
    "distance",
    "angle",
    "time",
    "N",
    "Nm",
    "mm",
    "m",
    "ms",
    "deg",
    "rad",
    "s",
];

fn span() -> Span {
    Span::default()
}

fn name() -> impl Strategy<Value = Name> {
    "[a-z_][a-z0-9_]{0,7}"
        .prop_filter("not a keyword", |text| !TAKEN.contains(&text.as_str()))
        .prop_map(|text| Name {
            text: text.into(),
            span: span(),
        })
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![-1000i32..1000i32, any::<i32>(),]
        .prop_map(f64::from)
        .boxed()
        .prop_union(
            any::<f64>()
                .prop_filter("finite", |value| value.is_finite())
                .boxed(),
        )
        .or((-100.0f64..100.0).boxed())
}

fn unit() -> impl Strategy<Value = Option<Unit>> {
    prop::option::of(prop::sample::select(Unit::ALL.to_vec()))
}

fn vector() -> impl Strategy<Value = VectorLit> {
    (number(), number(), number(), unit()).prop_map(|(x, y, z, unit)| VectorLit {
        components: [x, y, z],
        unit,
        span: span(),
    })
}

fn quantity() -> impl Strategy<Value = Quantity> {
    (number(), unit()).prop_map(|(value, unit)| Quantity {
        value,
        unit,
        span: span(),
    })
}

fn text() -> impl Strategy<Value = Text> {
    any::<String>().prop_map(|value| Text {
        value,
        span: span(),
    })
}

fn comment() -> impl Strategy<Value = Comment> {
    "[^\r\n]{0,20}".prop_map(|text| Comment {
        text: text.trim_end().into(),
        span: span(),
    })
}

fn trivia() -> impl Strategy<Value = Vec<Trivia>> {
    prop::collection::vec(
        prop_oneof![Just(Trivia::Blank), comment().prop_map(Trivia::Comment)],
        0..3,
    )
}

fn line<T: std::fmt::Debug + Clone>(
    item: impl Strategy<Value = T>,
) -> impl Strategy<Value = Line<T>> {
    (trivia(), item, prop::option::of(comment())).prop_map(|(leading, item, trailing)| Line {
        leading,
        item,
        trailing,
    })
}

/// Applies the parser's blank-line rules: none at the start or end of a block, none doubled.
fn normalise_trivia(trivia: Vec<Trivia>, seen_any: &mut bool) -> Vec<Trivia> {
    let mut out: Vec<Trivia> = Vec::new();
    for entry in trivia {
        match entry {
            Trivia::Blank if !*seen_any || matches!(out.last(), Some(Trivia::Blank)) => {}
            entry => {
                *seen_any = true;
                out.push(entry);
            }
        }
    }
    out
}

fn normalise_block<T>(mut block: Block<T>) -> Block<T> {
    let mut seen_any = false;
    for line in &mut block.lines {
        line.leading = normalise_trivia(std::mem::take(&mut line.leading), &mut seen_any);
        seen_any = true;
    }
    block.closing = normalise_trivia(std::mem::take(&mut block.closing), &mut seen_any);
    while matches!(block.closing.last(), Some(Trivia::Blank)) {
        block.closing.pop();
    }
    block
}

fn block<T: std::fmt::Debug + Clone>(
    item: impl Strategy<Value = T>,
    size: usize,
) -> impl Strategy<Value = Block<T>> {
    (prop::collection::vec(line(item), 0..size), trivia())
        .prop_map(|(lines, closing)| normalise_block(Block { lines, closing }))
}

fn vec_expr() -> BoxedStrategy<Expr> {
    prop_oneof![vector().prop_map(Expr::Vector), name().prop_map(Expr::Ref)].boxed()
}

fn scalar_expr() -> BoxedStrategy<Expr> {
    prop_oneof![
        quantity().prop_map(Expr::Quantity),
        name().prop_map(Expr::Ref)
    ]
    .boxed()
}

fn value_expr() -> BoxedStrategy<Expr> {
    prop_oneof![
        vector().prop_map(Expr::Vector),
        quantity().prop_map(Expr::Quantity),
        text().prop_map(Expr::Text),
        name().prop_map(Expr::Ref),
    ]
    .boxed()
}

fn measure() -> impl Strategy<Value = Measure> {
    prop_oneof![
        prop::option::of(vec_expr()).prop_map(|along| Measure::Force {
            along: along.map(Box::new),
            span: span()
        }),
        prop::option::of(vec_expr()).prop_map(|about| Measure::Torque {
            about: about.map(Box::new),
            span: span()
        }),
        Just(Measure::Contacts(span())),
        Just(Measure::Distance(span())),
        Just(Measure::Angle(span())),
        Just(Measure::Time(span())),
    ]
}

fn op() -> impl Strategy<Value = CompareOp> {
    prop::sample::select(vec![
        CompareOp::Less,
        CompareOp::LessEqual,
        CompareOp::Greater,
        CompareOp::GreaterEqual,
        CompareOp::Equal,
        CompareOp::NotEqual,
    ])
}

fn condition() -> BoxedStrategy<Condition> {
    let leaf = prop_oneof![
        (measure(), op(), scalar_expr()).prop_map(|(measure, op, value)| {
            Condition::Compare(Comparison {
                measure,
                op,
                value,
                span: span(),
            })
        }),
        name().prop_map(Condition::Ref),
    ];
    leaf.prop_recursive(4, 24, 3, |inner| {
        prop_oneof![
            inner
                .clone()
                .prop_map(|c| Condition::Not(Box::new(c), span())),
            prop::collection::vec(inner.clone(), 2..4)
                .prop_map(|cs| Condition::And(cs.into(), span())),
            prop::collection::vec(inner, 2..4).prop_map(|cs| Condition::Or(cs.into(), span())),
        ]
    })
    .boxed()
}

fn predicate() -> BoxedStrategy<Predicate> {
    let pred_arg = prop_oneof![
        vector().prop_map(Expr::Vector),
        quantity().prop_map(Expr::Quantity),
        name().prop_map(Expr::Ref),
    ];
    let leaf = prop_oneof![
        (name(), prop::collection::vec(pred_arg, 0..3)).prop_map(|(name, args)| Predicate::Call {
            name,
            args,
            span: span()
        }),
        (name(), name(), name()).prop_map(|(component, from, to)| Predicate::Transition {
            component,
            from,
            to,
            span: span()
        }),
        name().prop_map(Predicate::Flag),
    ];
    leaf.prop_recursive(3, 12, 3, |inner| {
        prop_oneof![
            inner
                .clone()
                .prop_map(|p| Predicate::Not(Box::new(p), span())),
            prop::collection::vec(inner.clone(), 2..4).prop_map(|ps| Predicate::And(ps, span())),
            prop::collection::vec(inner, 2..4).prop_map(|ps| Predicate::Or(ps, span())),
        ]
    })
    .boxed()
}

fn component() -> impl Strategy<Value = Component> {
    prop_oneof![
        (vec_expr(), scalar_expr()).prop_map(|(dir, speed)| Component::Translate {
            dir,
            speed,
            span: span()
        }),
        (vec_expr(), vec_expr(), scalar_expr()).prop_map(|(axis, centre, speed)| {
            Component::Rotate {
                axis,
                centre,
                speed,
                span: span(),
            }
        }),
        (vec_expr(), scalar_expr()).prop_map(|(dir, force)| Component::Press {
            dir,
            force,
            span: span()
        }),
        (vec_expr(), scalar_expr()).prop_map(|(by, speed)| Component::Displace {
            by,
            speed,
            span: span()
        }),
        (vec_expr(), vec_expr(), scalar_expr()).prop_map(|(rotation, centre, speed)| {
            Component::Turn {
                rotation,
                centre,
                speed,
                span: span(),
            }
        }),
    ]
}

fn statement() -> BoxedStrategy<Statement> {
    let arg = (name(), value_expr()).prop_map(|(name, value)| Arg {
        name,
        value,
        span: span(),
    });
    prop_oneof![
        (
            name(),
            prop::collection::vec(arg, 0..4),
            prop::option::of(name()),
            prop::option::of(condition()),
            prop::option::of(name()),
        )
            .prop_map(|(name, args, flag, until, target)| Statement::Call(Call {
                name,
                args: args.into(),
                flag,
                until,
                target,
                span: span()
            })),
        (
            prop::collection::vec(component(), 1..3),
            prop::option::of(condition()),
            prop::option::of(prop::option::of(name())),
            prop::option::of(name()),
        )
            .prop_map(
                |(components, until, precise, target)| Statement::Motion(Motion {
                    components,
                    until: until.map(Box::new),
                    precise: precise.map(|condition| Precise {
                        condition,
                        span: span()
                    }),
                    target,
                    span: span()
                })
            ),
        text().prop_map(|message| Statement::Abort(message, span())),
    ]
    .boxed()
}

fn task_item() -> impl Strategy<Value = TaskItem> {
    prop_oneof![
        4 => statement().prop_map(TaskItem::Statement),
        1 => (condition(), text()).prop_map(|(condition, message)| TaskItem::Guard(Box::new(Guard {
            condition,
            action: GuardAction::Abort(message),
            span: span()
        }))),
        1 => (condition(), prop::option::of(comment()), block(statement(), 3)).prop_map(
            |(condition, open_comment, body)| TaskItem::Guard(Box::new(Guard {
                condition,
                action: GuardAction::Recover { open_comment, body },
                span: span()
            }))
        ),
        1 => (prop::option::of(comment()), block(statement(), 3)).prop_map(|(open_comment, body)| {
            TaskItem::OnError(OnError { open_comment, body, span: span() })
        }),
    ]
}

fn param() -> impl Strategy<Value = Param> {
    let default = prop_oneof![
        vector().prop_map(Expr::Vector),
        quantity().prop_map(Expr::Quantity),
        text().prop_map(Expr::Text),
        name().prop_map(Expr::Ref),
        condition()
            .prop_filter("a bare name is a reference", |c| !matches!(
                c,
                Condition::Ref(_)
            ))
            .prop_map(|c| Expr::Condition(Box::new(c))),
    ];
    (name(), name(), prop::option::of(default)).prop_map(|(name, ty, default)| Param {
        name,
        ty,
        default,
        span: span(),
    })
}

fn contract() -> impl Strategy<Value = Contract> {
    (any::<bool>(), predicate(), prop::option::of(text())).prop_map(
        |(requires, predicate, help)| Contract {
            kind: if requires {
                ContractKind::Requires
            } else {
                ContractKind::Ensures
            },
            predicate,
            help,
            span: span(),
        },
    )
}

fn expect() -> impl Strategy<Value = ExpectedIndices> {
    (
        any::<[u8; 3]>(),
        any::<[u8; 3]>(),
        prop::option::of(any::<[u8; 2]>()),
        prop::option::of(any::<[u8; 2]>()),
    )
        .prop_map(|(t, r, restricted, singular)| ExpectedIndices {
            translation: t.map(usize::from),
            rotation: r.map(usize::from),
            restricted: restricted.map(|p| p.map(usize::from)),
            singular: singular.map(|p| p.map(usize::from)),
            span: span(),
        })
}

fn item() -> impl Strategy<Value = Item> {
    prop_oneof![
        text().prop_map(|path| Item::Scene(SceneDecl { path, span: span() })),
        (name(), name()).prop_map(|(held, environment)| Item::Hold(HoldDecl {
            held,
            environment,
            span: span()
        })),
        (
            name(),
            vector(),
            prop::option::of(vector()),
            prop::option::of(expect())
        )
            .prop_map(|(name, position, rotation, expect)| Item::State(StateDecl {
                name,
                position,
                rotation,
                expect,
                span: span()
            })),
        (
            name(),
            prop::collection::vec(param(), 0..4),
            prop::option::of(comment()),
            block(contract(), 3),
            prop::option::of(comment()),
            block(statement(), 4),
        )
            .prop_map(
                |(name, params, header_comment, contracts, open_comment, body)| {
                    Item::Skill(SkillDecl {
                        name,
                        params,
                        header_comment,
                        contracts,
                        open_comment,
                        body,
                        span: span(),
                    })
                }
            ),
        (
            name(),
            name(),
            prop::option::of(comment()),
            block(task_item(), 5)
        )
            .prop_map(|(name, from, open_comment, body)| Item::Task(TaskDecl {
                name,
                from,
                open_comment,
                body,
                span: span()
            })),
    ]
}

fn program() -> impl Strategy<Value = Program> {
    block(item(), 6).prop_map(|items| Program { items })
}

fn reparse(text: &str) -> Program {
    match parse(&SourceFile::new("generated.skill", text)) {
        Ok(program) => program,
        Err(problems) => panic!(
            "formatted program does not parse:\n{text}\n{}",
            apo::lang::Report { problems }.render()
        ),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn parse_of_format_is_identity(program in program()) {
        let text = format_program(&program);
        if std::env::var("SHOW_GENERATED").is_ok() { eprintln!("-----\n{text}"); }
        let parsed = reparse(&text);
        prop_assert_eq!(without_spans(&parsed), without_spans(&program), "text:\n{}", text);
        // And formatting is idempotent.
        prop_assert_eq!(format_program(&parsed), text);
    }
}

#[test]
fn formats_a_hand_written_program_canonically() {
    let messy = "scene   \"peg.toml\"\nhold peg in   hole #frame\n\n\n\
        state s0=pose[134.0,-18.6,0]mm rot[0,0,-0.5]deg\n\
        state s1 = pose [1,2,3] mm expect t( 2, 1, 0 ) r(3,0,0)\n\
        # the task\n\
        task insert from s0{\n\
        \tguard force>30 N=>abort \"excess force\"\n\
        make_contact dir [0.42,-0.91,0] speed 10mm/s until force>5N and (time<3 s or contacts>=1)->s1\n\
        \n\n\
        on error {   # retry\n\
        depart dir[0,0,1] by 5 mm->s0\n\
        }\n\
        }\n";
    let formatted = format_source("messy.skill", messy).unwrap();
    insta::assert_snapshot!(formatted, @r###"
    scene "peg.toml"
    hold peg in hole  #frame

    state s0 = pose [134, -18.6, 0] mm rot [0, 0, -0.5] deg
    state s1 = pose [1, 2, 3] mm expect t(2,1,0) r(3,0,0)
    # the task
    task insert from s0 {
      guard force > 30 N => abort "excess force"
      make_contact dir [0.42, -0.91, 0] speed 10 mm/s until force > 5 N and (time < 3 s or contacts >= 1) -> s1

      on error {  # retry
        depart dir [0, 0, 1] by 5 mm -> s0
      }
    }
    "###);
    assert_eq!(format_source("again.skill", &formatted).unwrap(), formatted);
}

#[test]
fn torque_spellings_format_as_one() {
    let text = "task t from s {\n  guard torque > 1 Nm or torque > 2 N·m or torque > 3 N*m => abort \"x\"\n}\n";
    let formatted = format_source("t.skill", text).unwrap();
    assert!(
        formatted.contains("torque > 1 N*m or torque > 2 N*m or torque > 3 N*m"),
        "{formatted}"
    );
}
