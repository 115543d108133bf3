//! The parser never panics and never overflows the stack: random bytes, mutated valid programs
//! and pathological nesting all end in a program or in diagnostics.

mod common;

use apo::check::{check_source, SceneInfo};
use apo::lang::{format_program, parse, SourceFile, MAX_NESTING};
use proptest::prelude::*;

const VALID: &str = include_str!("programs/ok/robustness_seed.skill");

/// Parses, and when that succeeds formats, re-parses and checks: nothing may panic.
fn exercise(text: &str) {
    let source = SourceFile::new("fuzz.skill", text);
    let scene = SceneInfo {
        path: "scene.toml".into(),
        held: "peg".into(),
        environment: "hole".into(),
        objects: vec!["hole".into(), "peg".into()],
    };
    let mut world = common::world();
    let checked = check_source(&source, Some(&scene), Some(&mut world));
    let _ = checked.render();
    match parse(&source) {
        Ok(program) => {
            let formatted = format_program(&program);
            let again = parse(&SourceFile::new("fuzz.skill", formatted.as_str()));
            assert!(
                again.is_ok(),
                "formatted output does not parse:\n{formatted}"
            );
        }
        Err(problems) => {
            assert!(!problems.is_empty());
            // Rendering a diagnostic must not panic either (spans inside the text).
            let rendered = apo::lang::Report { problems }.render();
            assert!(rendered.contains("error"));
        }
    }
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, String),
    Duplicate(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let piece = prop_oneof![
        Just("(".to_string()),
        Just(")".to_string()),
        Just("{".to_string()),
        Just("}\n".to_string()),
        Just("[".to_string()),
        Just("\n".to_string()),
        Just("#".to_string()),
        Just("\"".to_string()),
        Just(" -> ".to_string()),
        Just(" until ".to_string()),
        Just(" not ".to_string()),
        Just("1e999".to_string()),
        Just("N·m".to_string()),
        "[ -~]{1,6}",
        any::<String>(),
    ];
    prop_oneof![
        (any::<usize>(), 1usize..20).prop_map(|(at, len)| Mutation::Delete(at, len)),
        (any::<usize>(), piece).prop_map(|(at, text)| Mutation::Insert(at, text)),
        (any::<usize>(), 1usize..40).prop_map(|(at, len)| Mutation::Duplicate(at, len)),
    ]
}

fn char_boundary(text: &str, at: usize) -> usize {
    let mut at = at % (text.len() + 1);
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn apply(text: &str, mutation: &Mutation) -> String {
    let mut out = text.to_string();
    match mutation {
        Mutation::Delete(at, len) => {
            let start = char_boundary(&out, *at);
            let end = char_boundary(&out, (start + len).min(out.len()));
            out.replace_range(start..end.max(start), "");
        }
        Mutation::Insert(at, piece) => {
            let at = char_boundary(&out, *at);
            out.insert_str(at, piece);
        }
        Mutation::Duplicate(at, len) => {
            let start = char_boundary(&out, *at);
            let end = char_boundary(&out, (start + len).min(out.len())).max(start);
            let copy = out[start..end].to_string();
            out.insert_str(end, &copy);
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        exercise(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn random_program_like_text_never_panics(text in "[a-z_\\[\\](){}#\"0-9.,=<>!+*/ \n-]{0,300}") {
        exercise(&text);
    }

    #[test]
    fn mutated_valid_programs_never_panic(mutations in prop::collection::vec(mutation(), 1..6)) {
        let mut text = VALID.to_string();
        for mutation in &mutations {
            text = apply(&text, mutation);
        }
        exercise(&text);
    }
}

#[test]
fn the_seed_program_is_valid() {
    parse(&SourceFile::new("seed.skill", VALID)).unwrap();
}

/// Runs `f` on a thread with a deliberately small stack, so that a recursion that depends on
/// the input's depth would overflow it.
fn on_small_stack(f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new()
        .stack_size(512 * 1024)
        .spawn(f)
        .unwrap()
        .join()
        .unwrap();
}

#[test]
fn hundred_thousand_open_parentheses_are_a_nesting_diagnostic() {
    on_small_stack(|| {
        for open in ["(", "[", "{"] {
            let text = format!(
                "task t from s {{\n  guard {}force > 1 N => abort \"x\"\n}}\n",
                open.repeat(100_000)
            );
            let problems = parse(&SourceFile::new("deep.skill", text)).unwrap_err();
            assert_eq!(problems.len(), 1);
            assert_eq!(problems[0].code, "apo::parse::nesting");
            assert!(problems[0].help.contains(&MAX_NESTING.to_string()));
        }
    });
}

#[test]
fn nesting_at_the_limit_parses_on_a_small_stack() {
    on_small_stack(|| {
        // The task block is one level, so MAX_NESTING - 1 parentheses reach the limit exactly.
        let depth = MAX_NESTING - 1;
        let text = format!(
            "task t from s {{\n  guard {}force > 1 N{} => abort \"x\"\n}}\n",
            "(".repeat(depth),
            ")".repeat(depth)
        );
        let program = parse(&SourceFile::new("limit.skill", text.as_str())).unwrap();
        let formatted = format_program(&program);
        parse(&SourceFile::new("limit.skill", formatted)).unwrap();
        let over = format!(
            "task t from s {{\n  guard {}force > 1 N{} => abort \"x\"\n}}\n",
            "(".repeat(depth + 1),
            ")".repeat(depth + 1)
        );
        assert!(parse(&SourceFile::new("over.skill", over)).is_err());
    });
}

#[test]
fn long_chains_of_not_are_limited_too() {
    on_small_stack(|| {
        let text = format!(
            "task t from s {{\n  guard {}force > 1 N => abort \"x\"\n}}\n",
            "not ".repeat(100_000)
        );
        let problems = parse(&SourceFile::new("nots.skill", text)).unwrap_err();
        assert_eq!(problems[0].code, "apo::parse::nesting");
        let text = format!(
            "skill k()\n  requires {}maintaining([1, 0, 0])\n{{\n}}\n",
            "not ".repeat(100_000)
        );
        let problems = parse(&SourceFile::new("nots.skill", text)).unwrap_err();
        assert_eq!(problems[0].code, "apo::parse::nesting");
    });
}

#[test]
fn long_flat_programs_are_fine() {
    on_small_stack(|| {
        let mut text = String::from("task t from s {\n");
        for _ in 0..20_000 {
            text.push_str("  make_contact dir [0, 0, -1] until force > 1 N and time < 2 s -> s\n");
        }
        text.push_str("}\n");
        let program = parse(&SourceFile::new("long.skill", text)).unwrap();
        assert_eq!(program.tasks().next().unwrap().body.lines.len(), 20_000);
    });
}
