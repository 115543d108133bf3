//! Parsing a program: the nesting pre-scan, the parser proper ([`descent`](super::descent),
//! which builds the typed [`ast`](super::ast) with spans and comments), and the pest grammar
//! (`grammar/skill.pest`), which words the syntax errors and is the reference the parser
//! follows.

use pest::Parser as _;

use std::sync::OnceLock;

use super::ast::*;
use super::descent;
use super::diagnostic::{codes, Problem, SourceFile};
use super::keywords::{self, Keyword};
use super::suggest::did_you_mean;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/skill.pest"]
struct SkillGrammar;

/// Deepest allowed nesting of `(`, `[` and `{`. The descent stops there and the pre-scan
/// enforces it before pest runs, so that neither recursion can exhaust the stack.
pub const MAX_NESTING: usize = 64;

/// Parses a program with [`descent`](super::descent), the parser proper. When it fails, the
/// nesting pre-scan or else the pest grammar words the one error (a parse stops there);
/// literal errors (numbers out of range, too many `not`s) are all collected.
pub fn parse(source: &SourceFile) -> Result<Program, Vec<Problem>> {
    let text = source.text();
    // The descent stops at the nesting limit itself, so a text it parses needs no pre-scan.
    let problems = match descent::parse(text) {
        Ok((program, problems)) if problems.is_empty() => return Ok(program),
        Ok((_, problems)) => problems,
        Err(furthest) => vec![match check_nesting(text) {
            Some(problem) => problem,
            None => match SkillGrammar::parse(Rule::program, text) {
                Err(error) => syntax_problem(text, &error),
                // The two parsers accept the same texts (tests/lang_parsers.rs); should they ever
                // disagree, the text is still rejected, at the furthest place the parse reached.
                Ok(_) => unexpected(text, furthest, Vec::new()),
            },
        }],
    };
    Err(problems
        .into_iter()
        .map(|problem| problem.in_file(source))
        .collect())
}

/// Finds the first bracket that opens nesting level `MAX_NESTING + 1`, outside comments and
/// strings.
fn check_nesting(text: &str) -> Option<Problem> {
    // Bytes: every character that matters is ASCII, and no byte of a multi-byte UTF-8
    // character is.
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() {
                    match bytes[i] {
                        b'\\' => i += 1,
                        b'"' | b'\n' => break,
                        _ => {}
                    }
                    i += 1;
                }
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(
                        Problem::error(
                            codes::NESTING,
                            format!("nesting deeper than {MAX_NESTING} levels"),
                        )
                        .at(
                            Span::new(i, i + 1),
                            format!("level {} opens here", MAX_NESTING + 1),
                        )
                        .help(format!(
                            "at most {MAX_NESTING} nested parentheses, brackets or blocks are \
                             allowed; split the condition or remove redundant parentheses"
                        )),
                    );
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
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
    unexpected(text, offset, expected)
}

/// The syntax error at `offset`, naming what was `expected` there.
fn unexpected(text: &str, offset: usize, expected: Vec<&'static str>) -> Problem {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Every program of the repository: examples, stdlib, test programs (broken ones too).
    fn corpus() -> Vec<String> {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut texts = Vec::new();
        for dir in [
            "examples",
            "stdlib",
            "tests/programs/ok",
            "tests/programs/broken",
            "tests/exec_programs",
        ] {
            let mut paths: Vec<_> = std::fs::read_dir(root.join(dir))
                .unwrap()
                .map(|entry| entry.unwrap().path())
                .filter(|path| path.extension().is_some_and(|e| e == "skill"))
                .collect();
            paths.sort();
            texts.extend(
                paths
                    .iter()
                    .map(|path| std::fs::read_to_string(path).unwrap()),
            );
        }
        assert!(texts.len() > 50, "{} programs", texts.len());
        texts
    }

    /// Whether the parser and the pest grammar agree on `text`.
    fn agree(text: &str) -> Result<(), String> {
        if check_nesting(text).is_some() {
            return Ok(());
        }
        let ours = descent::parse(text).is_ok();
        let grammar = SkillGrammar::parse(Rule::program, text).is_ok();
        if ours == grammar {
            Ok(())
        } else {
            Err(format!("parser: {ours}, grammar: {grammar}, on {text:?}"))
        }
    }

    #[test]
    fn both_parsers_accept_the_corpus_and_its_prefixes_alike() {
        for text in corpus() {
            agree(&text).unwrap();
            let cuts: Vec<usize> = (0..text.len())
                .filter(|i| text.is_char_boundary(*i))
                .step_by(7)
                .collect();
            for cut in cuts {
                agree(&text[..cut]).unwrap();
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

        /// Random edits of the corpus (deletions, insertions of the language's characters):
        /// the parser accepts exactly what the grammar accepts.
        #[test]
        fn both_parsers_accept_edited_programs_alike(
            which in 0usize..1000,
            edits in prop::collection::vec(
                (0.0..1.0f64, 0usize..6, "[ a-z_0-9\\[\\],.\n\t{}()>=<#\"*/·-]{0,6}"),
                1..6,
            ),
        ) {
            let corpus = corpus();
            let mut text = corpus[which % corpus.len()].clone();
            for (at, delete, insert) in edits {
                let mut start = ((text.len() as f64) * at) as usize;
                while !text.is_char_boundary(start) {
                    start -= 1;
                }
                let mut end = (start + delete).min(text.len());
                while !text.is_char_boundary(end) {
                    end += 1;
                }
                text.replace_range(start..end, &insert);
            }
            prop_assert!(agree(&text).is_ok(), "{}", agree(&text).unwrap_err());
        }
    }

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
    fn a_vector_one_level_past_the_limit_is_the_nesting_diagnostic() {
        // The task block and 63 parentheses reach the limit; the vector's `[` opens level 65.
        let depth = MAX_NESTING - 1;
        let text = format!(
            "task t from s {{\n  guard {}force along [0, 0, 1] > 1 N{} => abort \"x\"\n}}\n",
            "(".repeat(depth),
            ")".repeat(depth)
        );
        let problems = parse(&SourceFile::new("deep.skill", text)).unwrap_err();
        assert_eq!(problems.len(), 1);
        assert_eq!(problems[0].code, codes::NESTING);
        let at_limit = format!(
            "task t from s {{\n  guard {}force along [0, 0, 1] > 1 N{} => abort \"x\"\n}}\n",
            "(".repeat(depth - 1),
            ")".repeat(depth - 1)
        );
        parse_ok(&at_limit);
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
