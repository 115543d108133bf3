//! The language's keywords, in one table: what the grammar's keyword rules match (a unit test
//! of the parser holds `grammar/skill.pest` to this table), which of them cannot be names,
//! how a syntax error names each when it is expected, and where completion offers it.

/// Where a keyword stands, for completion and documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// Starts a top-level declaration (`scene`, `state`, …).
    Declaration,
    /// Inside a declaration's line (`in`, `pose`, `rot`, `expect`, the index names).
    DeclarationPart,
    /// Between a skill's header and its body (`requires`, `ensures`, `help`).
    Contract,
    /// Starts a line of a task or a block (`guard`, `on`, `motion`, `abort`).
    Statement,
    /// Inside a statement (`until`, `precise`, motion components, …).
    StatementPart,
    /// A measure of a condition (`force`, `contacts`, …).
    Measure,
    /// Combines conditions or predicates (`and`, `or`, `not`).
    Operator,
}

/// One keyword.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Keyword {
    pub word: &'static str,
    pub place: Place,
    /// Whether the word can never be a name (the grammar's `reserved` rule).
    pub reserved: bool,
    /// How a syntax error that expects this keyword names it.
    pub expected: &'static str,
}

const fn keyword(
    word: &'static str,
    place: Place,
    reserved: bool,
    expected: &'static str,
) -> Keyword {
    Keyword {
        word,
        place,
        reserved,
        expected,
    }
}

use std::sync::OnceLock;

use Place::*;

/// Every keyword of the language.
pub const KEYWORDS: &[Keyword] = &[
    keyword("scene", Declaration, true, "`scene`"),
    keyword("hold", Declaration, true, "`hold`"),
    keyword("state", Declaration, true, "`state`"),
    keyword("skill", Declaration, true, "`skill`"),
    keyword("task", Declaration, true, "`task`"),
    keyword("in", DeclarationPart, true, "`in`"),
    keyword("pose", DeclarationPart, true, "`pose`"),
    keyword("rot", DeclarationPart, true, "`rot [rx, ry, rz] deg`"),
    keyword(
        "expect",
        DeclarationPart,
        true,
        "`expect t(m,d,c) r(m,d,c)`",
    ),
    keyword("from", DeclarationPart, true, "`from`"),
    keyword("t", DeclarationPart, false, "`t`"),
    keyword("r", DeclarationPart, false, "`r`"),
    keyword("restricted", DeclarationPart, false, "`restricted`"),
    keyword("singular", DeclarationPart, false, "`singular`"),
    keyword("requires", Contract, true, "`requires`"),
    keyword("ensures", Contract, true, "`ensures`"),
    keyword("help", Contract, true, "`help \"…\"`"),
    keyword("transition", Contract, false, "`transition`"),
    keyword("guard", Statement, true, "`guard`"),
    keyword("on", Statement, true, "`on`"),
    keyword("error", StatementPart, false, "`error`"),
    keyword("motion", Statement, true, "`motion`"),
    keyword("abort", Statement, true, "`abort`"),
    keyword("recover", StatementPart, true, "`recover`"),
    keyword("until", StatementPart, true, "`until`"),
    keyword("precise", StatementPart, true, "`precise`"),
    keyword("if", StatementPart, false, "`if`"),
    keyword("translate", StatementPart, false, "`translate`"),
    keyword("rotate", StatementPart, false, "`rotate`"),
    keyword("press", StatementPart, false, "`press`"),
    keyword("displace", StatementPart, false, "`displace`"),
    keyword("turn", StatementPart, false, "`turn`"),
    keyword("at", StatementPart, false, "`at`"),
    keyword("with", StatementPart, false, "`with`"),
    keyword("about", StatementPart, false, "`about`"),
    keyword("along", StatementPart, false, "`along`"),
    keyword("force", Measure, false, "`force`"),
    keyword("torque", Measure, false, "`torque`"),
    keyword("contacts", Measure, false, "`contacts`"),
    keyword("distance", Measure, false, "`distance`"),
    keyword("angle", Measure, false, "`angle`"),
    keyword("time", Measure, false, "`time`"),
    keyword("and", Operator, true, "`and`"),
    keyword("or", Operator, true, "`or`"),
    keyword("not", Operator, true, "`not`"),
];

/// The keyword spelt `word`, if it is one.
pub fn lookup(word: &str) -> Option<&'static Keyword> {
    KEYWORDS.iter().find(|keyword| keyword.word == word)
}

/// For each first letter, a bit per length (below 32) of the reserved words that start with
/// it: most names are not of such a length, which one test tells without the index below.
const RESERVED_LENGTHS: [u32; 26] = {
    let mut lengths = [0u32; 26];
    let mut index = 0;
    while index < KEYWORDS.len() {
        let word = KEYWORDS[index].word.as_bytes();
        if KEYWORDS[index].reserved {
            assert!(word.len() < 32 && word[0].is_ascii_lowercase());
            lengths[(word[0] - b'a') as usize] |= 1 << word.len();
        }
        index += 1;
    }
    lengths
};

/// Whether `word` can never be a name (a state, skill, task or parameter). The parser asks
/// this of every name, so the reserved words are indexed by their first letter (and, before
/// that, their lengths by it).
#[inline]
pub fn is_reserved(word: &[u8]) -> bool {
    let length_reserved = match word.first() {
        Some(first @ b'a'..=b'z') => {
            let lengths = RESERVED_LENGTHS[usize::from(first - b'a')];
            word.len() < 32 && lengths & (1 << word.len()) != 0
        }
        _ => false,
    };
    length_reserved && is_reserved_word(word)
}

/// [`is_reserved`] for a word of a reserved word's first letter and length.
fn is_reserved_word(word: &[u8]) -> bool {
    static BY_LETTER: OnceLock<[Vec<&'static str>; 26]> = OnceLock::new();
    let index = BY_LETTER.get_or_init(|| {
        let mut index: [Vec<&'static str>; 26] = Default::default();
        for keyword in KEYWORDS.iter().filter(|keyword| keyword.reserved) {
            index[usize::from(keyword.word.as_bytes()[0] - b'a')].push(keyword.word);
        }
        index
    });
    match word.first() {
        Some(first @ b'a'..=b'z') => index[usize::from(first - b'a')]
            .iter()
            .any(|reserved| reserved.as_bytes() == word),
        _ => false,
    }
}

/// The keywords that stand in `places`, in table order.
pub fn words_in(places: &'static [Place]) -> impl Iterator<Item = &'static str> {
    KEYWORDS
        .iter()
        .filter(move |keyword| places.contains(&keyword.place))
        .map(|keyword| keyword.word)
}

/// The words that start a top-level declaration.
pub fn declarations() -> impl Iterator<Item = &'static str> {
    words_in(&[Declaration])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_unique() {
        for (i, keyword) in KEYWORDS.iter().enumerate() {
            assert!(
                KEYWORDS[i + 1..].iter().all(|k| k.word != keyword.word),
                "`{}` twice",
                keyword.word
            );
        }
        for keyword in KEYWORDS {
            assert_eq!(
                is_reserved(keyword.word.as_bytes()),
                keyword.reserved,
                "{}",
                keyword.word
            );
        }
        assert!(!is_reserved(b"states") && !is_reserved(b"Scene") && !is_reserved(b""));
        assert_eq!(
            declarations().collect::<Vec<_>>(),
            ["scene", "hold", "state", "skill", "task"]
        );
    }
}
