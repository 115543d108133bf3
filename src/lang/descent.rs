//! The parser proper: recursive descent over the bytes of a program, one function per rule of
//! `grammar/skill.pest`, building the typed AST in the same pass.
//!
//! It follows the grammar's semantics exactly, so that both accept the same texts and give the
//! same spans: ordered choice, greedy repetition, and pest's implicit whitespace — spaces and
//! tabs are skipped at every `~` of a non-atomic rule (so a rule that ends in an optional part
//! that is absent ends after the whitespace before it), and before each further repetition
//! (given back when it fails). When the text does not parse, [`super::parser`] asks the pest
//! grammar for the syntax error, whose expected-sets word the message; the two parsers'
//! agreement is tested (the parser module's tests: the corpus, its prefixes and random edits
//! of it). This one exists because it is several times faster, which an editor re-checking on
//! every keystroke needs.

use super::ast::*;
use super::diagnostic::{codes, Problem};
use super::keywords::is_reserved;
use super::parser::MAX_NESTING;
use super::small_string::SmallString;
use super::units::Unit;

/// Parses `text`; `Err(offset)` is the furthest place a rule failed (the text does not follow
/// the grammar). Literal problems (numbers out of range, too many `not`s) come with the tree.
pub fn parse(text: &str) -> Result<(Program, Vec<Problem>), usize> {
    let mut parser = Descent::new(text);
    match parser.program() {
        Some(program) if !parser.too_deep => {
            parser.arguments.fill();
            parser.operands.into_iter().for_each(Filling::fill);
            Ok((program, parser.problems))
        }
        _ => Err(parser.furthest),
    }
}

/// 10^0 … 10^15, exact in f64.
const POWERS_OF_TEN: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// 10^0 … 10^15 as integers, to shift a mantissa past a fraction's digits.
const WHOLE_POWERS_OF_TEN: [u64; 16] = {
    let mut powers = [1; 16];
    let mut index = 1;
    while index < 16 {
        powers[index] = powers[index - 1] * 10;
        index += 1;
    }
    powers
};

/// `wc = _{ ASCII_ALPHANUMERIC | "_" }` by byte: one load where every name's bytes are read.
const WORD_BYTES: [bool; 256] = {
    let mut table = [false; 256];
    let mut byte = 0;
    while byte < 256 {
        table[byte] = (byte as u8).is_ascii_alphanumeric() || byte == b'_' as usize;
        byte += 1;
    }
    table
};

fn is_wc(byte: u8) -> bool {
    WORD_BYTES[usize::from(byte)]
}

/// Where a rule started: to give the position (and the literal problems found since) back.
#[derive(Clone, Copy)]
struct Mark {
    pos: usize,
    problems: usize,
    depth: usize,
}

struct Descent<'t> {
    text: &'t str,
    bytes: &'t [u8],
    pos: usize,
    furthest: usize,
    problems: Vec<Problem>,
    /// Brackets opened by the rules under way, at most [`MAX_NESTING`].
    depth: usize,
    /// A bracket would have opened level `MAX_NESTING + 1`: the parse fails, and the nesting
    /// pre-scan words the error.
    too_deep: bool,
    /// The arguments of every call parsed, in their order (a failed parse's tree is dropped
    /// unread, so the pools are filled only when the whole text has parsed).
    arguments: Filling<Arg>,
    /// The operands of every `and` and `or` condition, by the nesting level of
    /// [`Descent::logic`] (one level's operands are contiguous: those nested in them are on
    /// the levels below, and a pool refers to none of its own level, so none to itself).
    operands: Vec<Filling<Condition>>,
    /// The number of [`Descent::logic`] rules under way.
    logic_level: usize,
}

/// Collects the lines of a block with their comments, blank lines collapsed.
struct Lines<T> {
    lines: Vec<Line<T>>,
    pending: Vec<Trivia>,
}

impl<T> Lines<T> {
    fn with_capacity(capacity: usize) -> Self {
        Lines {
            lines: Vec::with_capacity(capacity),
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

/// What conditions and predicates share: `and`, `or`, `not` over atoms of their own.
trait Logic: Sized {
    /// Where the operands of one `and` or `or` gather as they are parsed.
    type Gathering;
    /// Gathers `first` and `second`, the first two operands of an `and` or `or` at nesting
    /// `level` of [`Descent::logic`].
    fn begin(parser: &mut Descent, level: usize, first: Self, second: Self) -> Self::Gathering;
    fn gather(parser: &mut Descent, gathering: &mut Self::Gathering, operand: Self);
    fn combine(parser: &Descent, or: bool, gathering: Self::Gathering, span: Span) -> Self;
    fn not(inner: Self, span: Span) -> Self;
    fn atom(parser: &mut Descent) -> Option<Self>;
}

/// Elements gathered for pools, in chunks: each chunk's pool gets its elements when the text
/// has parsed. A chunk is allocated once, at its capacity: growing one vector for them all
/// copied every element again at each doubling.
struct Filling<T> {
    /// The chunk being filled (never past its capacity) and its pool.
    elements: Vec<T>,
    pool: Pool<T>,
    /// The chunks filled before, with their pools.
    full: Vec<(Vec<T>, Pool<T>)>,
}

impl<T> Filling<T> {
    /// The capacity of the first chunk, and the most any chunk after it doubles to.
    const FIRST_CHUNK: usize = 16;
    const LARGEST_CHUNK: usize = 1024;

    fn new() -> Filling<T> {
        Filling {
            elements: Vec::new(),
            pool: Pool::default(),
            full: Vec::new(),
        }
    }
    /// Where the elements of a node start that are pushed next.
    fn start(&self) -> usize {
        self.elements.len()
    }
    /// Adds `element` to those of the node that starts at `start`: a node's elements are
    /// contiguous, so they move along into a new chunk when this one is full.
    fn push(&mut self, start: &mut usize, element: T) {
        if self.elements.len() == self.elements.capacity() {
            let node = self.elements.len() - *start;
            let capacity = (2 * self.elements.capacity())
                .clamp(Self::FIRST_CHUNK, Self::LARGEST_CHUNK)
                .max(2 * (node + 1));
            let mut chunk = Vec::with_capacity(capacity);
            chunk.extend(self.elements.drain(*start..));
            let full = std::mem::replace(&mut self.elements, chunk);
            let pool = std::mem::take(&mut self.pool);
            if full.capacity() > 0 {
                self.full.push((full, pool));
            }
            *start = 0;
        }
        self.elements.push(element);
    }
    /// The elements of the node that starts at `start`.
    fn since(&self, start: usize) -> Pooled<T> {
        Pooled::in_pool(&self.pool, start..self.elements.len())
    }
    /// Makes the pools' ranges readable (those of attempts that failed are never read).
    fn fill(self) {
        let last = (self.elements, self.pool);
        for (elements, pool) in self.full.into_iter().chain([last]) {
            let filled = pool.set(elements);
            debug_assert!(filled.is_ok(), "a pool is filled once");
        }
    }
}

impl Logic for Condition {
    /// The nesting level (whose pools the operands are in) and the position of the first.
    type Gathering = (usize, usize);
    fn begin(parser: &mut Descent, level: usize, first: Self, second: Self) -> (usize, usize) {
        if parser.operands.len() <= level {
            parser.operands.resize_with(level + 1, Filling::new);
        }
        let operands = &mut parser.operands[level];
        let mut start = operands.start();
        operands.push(&mut start, first);
        operands.push(&mut start, second);
        (level, start)
    }
    fn gather(parser: &mut Descent, (level, start): &mut (usize, usize), operand: Self) {
        parser.operands[*level].push(start, operand);
    }
    fn combine(parser: &Descent, or: bool, (level, start): (usize, usize), span: Span) -> Self {
        let operands = parser.operands[level].since(start);
        if or {
            Condition::Or(operands, span)
        } else {
            Condition::And(operands, span)
        }
    }
    fn not(inner: Self, span: Span) -> Self {
        Condition::Not(Box::new(inner), span)
    }
    fn atom(parser: &mut Descent) -> Option<Self> {
        parser.cond_atom()
    }
}

impl Logic for Predicate {
    type Gathering = Vec<Predicate>;
    fn begin(_: &mut Descent, _: usize, first: Self, second: Self) -> Vec<Predicate> {
        vec![first, second]
    }
    fn gather(_: &mut Descent, gathering: &mut Vec<Predicate>, operand: Self) {
        gathering.push(operand);
    }
    fn combine(_: &Descent, or: bool, operands: Vec<Predicate>, span: Span) -> Self {
        if or {
            Predicate::Or(operands, span)
        } else {
            Predicate::And(operands, span)
        }
    }
    fn not(inner: Self, span: Span) -> Self {
        Predicate::Not(Box::new(inner), span)
    }
    fn atom(parser: &mut Descent) -> Option<Self> {
        parser.pred_atom()
    }
}

impl<'t> Descent<'t> {
    fn new(text: &'t str) -> Descent<'t> {
        Descent {
            text,
            bytes: text.as_bytes(),
            pos: 0,
            furthest: 0,
            problems: Vec::new(),
            depth: 0,
            too_deep: false,
            arguments: Filling::new(),
            operands: Vec::new(),
            logic_level: 0,
        }
    }

    // ── primitives ─────────────────────────────────────────────────────────────────────────

    fn mark(&self) -> Mark {
        Mark {
            pos: self.pos,
            problems: self.problems.len(),
            depth: self.depth,
        }
    }

    fn reset(&mut self, mark: Mark) {
        self.furthest = self.furthest.max(self.pos);
        self.pos = mark.pos;
        self.problems.truncate(mark.problems);
        self.depth = mark.depth;
    }

    /// Runs `rule`; on failure gives back what it consumed.
    fn attempt<T>(&mut self, rule: impl FnOnce(&mut Self) -> Option<T>) -> Option<T> {
        let mark = self.mark();
        let result = rule(self);
        if result.is_none() {
            self.reset(mark);
        }
        result
    }

    /// `rule*` inside a non-atomic rule: whitespace before each repetition after the first,
    /// given back when that repetition fails.
    fn repeat(&mut self, mut rule: impl FnMut(&mut Self) -> bool) {
        let mut first = true;
        loop {
            let mark = self.mark();
            if !first {
                self.ws();
            }
            first = false;
            if !rule(self) {
                self.reset(mark);
                return;
            }
        }
    }

    /// The implicit whitespace of `~`.
    fn ws(&mut self) {
        while let Some(b' ' | b'\t') = self.bytes.get(self.pos) {
            self.pos += 1;
        }
    }

    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.pos).copied()
    }

    fn fail<T>(&mut self) -> Option<T> {
        self.failed_here();
        None
    }

    /// Notes that a rule failed here (the furthest place), as a skipped attempt would have.
    fn failed_here(&mut self) {
        self.furthest = self.furthest.max(self.pos);
    }

    fn literal(&mut self, literal: &str) -> Option<()> {
        if self.bytes[self.pos..].starts_with(literal.as_bytes()) {
            self.pos += literal.len();
            Some(())
        } else {
            self.fail()
        }
    }

    fn byte(&mut self, byte: u8) -> Option<()> {
        if self.peek() == Some(byte) {
            self.pos += 1;
            Some(())
        } else {
            self.fail()
        }
    }

    /// An opening bracket, one level deeper; past [`MAX_NESTING`] levels the parse fails (a
    /// parse that succeeds has consumed every bracket, so the pre-scan's levels are these).
    fn open(&mut self, bracket: u8) -> Option<()> {
        if self.peek() == Some(bracket) && self.depth == MAX_NESTING {
            self.too_deep = true;
            return self.fail();
        }
        self.byte(bracket)?;
        self.depth += 1;
        Some(())
    }

    /// A closing bracket, one level up.
    fn close(&mut self, bracket: u8) -> Option<()> {
        self.byte(bracket)?;
        self.depth -= 1;
        Some(())
    }

    /// `kw_WORD = @{ "WORD" ~ !wc }`.
    fn keyword(&mut self, word: &str) -> Option<()> {
        if self.is_keyword(word) {
            self.pos += word.len();
            Some(())
        } else {
            self.fail()
        }
    }

    fn is_keyword(&self, word: &str) -> bool {
        let word = word.as_bytes();
        let end = self.pos + word.len();
        // The first byte alone first: most tests fail at it (a keyword is tested where a name
        // or another keyword may stand).
        self.bytes.get(self.pos) == word.first()
            && self.bytes.get(self.pos..end) == Some(word)
            && !self.bytes.get(end).copied().is_some_and(is_wc)
    }

    fn span_from(&self, start: usize) -> Span {
        Span::new(start, self.pos)
    }

    /// `nl = _{ "\r"? ~ "\n" }`.
    fn nl(&mut self) -> Option<()> {
        let mark = self.mark();
        if self.peek() == Some(b'\r') {
            self.pos += 1;
        }
        self.ws();
        if self.peek() == Some(b'\n') {
            self.pos += 1;
            Some(())
        } else {
            self.reset(mark);
            self.fail()
        }
    }

    /// `line_end = _{ nl | &EOI }`.
    fn line_end(&mut self) -> Option<()> {
        if self.pos == self.bytes.len() {
            return Some(());
        }
        self.nl()
    }

    // ── words, names, literals ─────────────────────────────────────────────────────────────

    /// `comment = @{ "#" ~ (!("\r" | "\n") ~ ANY)* }`.
    fn comment(&mut self) -> Option<Comment> {
        let start = self.pos;
        self.byte(b'#')?;
        let rest = &self.bytes[self.pos..];
        let length = rest
            .iter()
            .position(|b| *b == b'\r' || *b == b'\n')
            .unwrap_or(rest.len());
        self.pos += length;
        // Most comments end in a byte that is no whitespace: nothing to trim, and the text is
        // made from its range as a name is (no copy of variable length).
        let end = match self.bytes[self.pos - 1] {
            b'!'..=b'~' => self.pos,
            _ => start + 1 + self.text[start + 1..self.pos].trim_end().len(),
        };
        Some(Comment {
            text: SmallString::from_range(self.text, start + 1, end),
            span: self.span_from(start),
        })
    }

    /// `word = @{ (ASCII_ALPHA | "_") ~ wc* }`, as a span.
    fn word_span(&mut self) -> Option<Span> {
        let start = self.pos;
        match self.peek() {
            Some(b) if b.is_ascii_alphabetic() || b == b'_' => {}
            _ => return self.fail(),
        }
        let rest = &self.bytes[self.pos + 1..];
        self.pos += 1 + rest.iter().position(|b| !is_wc(*b)).unwrap_or(rest.len());
        Some(self.span_from(start))
    }

    #[inline]
    fn name(&self, span: Span) -> Name {
        Name {
            text: SmallString::from_range(self.text, span.start, span.end),
            span,
        }
    }

    fn word(&mut self) -> Option<Name> {
        let span = self.word_span()?;
        Some(self.name(span))
    }

    /// `ident = @{ !reserved ~ word }`: a word that is not a reserved keyword.
    fn ident(&mut self) -> Option<Name> {
        let start = self.pos;
        let span = self.word_span()?;
        if is_reserved(&self.bytes[span.start..span.end]) {
            self.pos = start;
            return self.fail();
        }
        Some(self.name(span))
    }

    /// `cond_ref = @{ !(("and" | "or" | "not" | "help") ~ !wc) ~ word }`.
    fn cond_ref(&mut self) -> Option<Name> {
        if ["and", "or", "not", "help"]
            .iter()
            .any(|word| self.is_keyword(word))
        {
            return self.fail();
        }
        self.word()
    }

    /// Digits from here: how many, and their value (wrapping; exact up to 19 digits).
    fn digits(&mut self) -> (usize, u64) {
        let mut value: u64 = 0;
        let mut count = 0;
        for byte in &self.bytes[self.pos..] {
            let digit = byte.wrapping_sub(b'0');
            if digit > 9 {
                break;
            }
            value = value.wrapping_mul(10).wrapping_add(u64::from(digit));
            count += 1;
        }
        self.pos += count;
        (count, value)
    }

    /// `number`: `-`? digits, an optional fraction and exponent; its value. Inline in its
    /// callers: a call of it saved and restored registers for some 18 instructions of ~100.
    #[inline(always)]
    fn number(&mut self) -> Option<f64> {
        let start = self.pos;
        let negative = self.peek() == Some(b'-');
        if negative {
            self.pos += 1;
        }
        let (whole, mantissa) = self.digits();
        if whole == 0 {
            self.pos = start;
            return self.fail();
        }
        match self.peek() {
            Some(b'.' | b'e' | b'E') => Some(self.fraction_and_exponent(start, whole, mantissa)),
            // An integer of at most 15 digits converts exactly.
            _ if whole <= 15 => {
                let value = mantissa as i64 as f64;
                Some(if negative { -value } else { value })
            }
            _ => Some(self.long_number(start)),
        }
    }

    /// The rest of [`Descent::number`] from the whole digits, when a `.` or an exponent may
    /// follow them (out of the integers' way).
    fn fraction_and_exponent(&mut self, start: usize, whole: usize, mut mantissa: u64) -> f64 {
        let negative = self.bytes[start] == b'-';
        let mut fraction = 0;
        let before_fraction = self.pos;
        if self.peek() == Some(b'.') {
            self.pos += 1;
            let (count, value) = self.digits();
            if count == 0 {
                self.pos = before_fraction;
            } else {
                fraction = count;
                // Beyond 15 digits the mantissa is not used (`long_number` reads the text).
                mantissa = mantissa
                    .wrapping_mul(WHOLE_POWERS_OF_TEN[count.min(15)])
                    .wrapping_add(value);
            }
        }
        let before_exponent = self.pos;
        let mut exponent = false;
        if let Some(b'e' | b'E') = self.peek() {
            self.pos += 1;
            if let Some(b'+' | b'-') = self.peek() {
                self.pos += 1;
            }
            if self.digits().0 == 0 {
                self.pos = before_exponent;
            } else {
                exponent = true;
            }
        }
        if !exponent && whole + fraction <= 15 {
            // Both operands are exact (below 2^53 and 10^15), so the one rounding of the
            // division gives the correctly rounded value, as `str::parse` does. (Below 2^63 the
            // mantissa converts as a signed integer, in one instruction.)
            let value = mantissa as i64 as f64 / POWERS_OF_TEN[fraction];
            return if negative { -value } else { value };
        }
        self.long_number(start)
    }

    /// The value of the number from `start` to here that [`Descent::number`] cannot convert
    /// exactly by itself (an exponent, or more than 15 digits); out of line, as it is rare.
    #[cold]
    #[inline(never)]
    fn long_number(&mut self, start: usize) -> f64 {
        let span = self.span_from(start);
        let text = &self.text[start..self.pos];
        match text.parse::<f64>() {
            Ok(value) if value.is_finite() => value,
            _ => {
                self.problems.push(
                    Problem::error(
                        codes::LITERAL,
                        format!("the number `{text}` is out of range"),
                    )
                    .at(span, "too large")
                    .help("write a number of at most about 1.8e308 in magnitude"),
                );
                0.0
            }
        }
    }

    /// `integer = @{ ASCII_DIGIT+ }`, a DOF count.
    fn integer(&mut self) -> Option<usize> {
        let start = self.pos;
        if self.digits().0 == 0 {
            return self.fail();
        }
        let text = &self.text[start..self.pos];
        match text.parse::<usize>() {
            Ok(value) => Some(value),
            Err(_) => {
                self.problems.push(
                    Problem::error(
                        codes::LITERAL,
                        format!("the count `{text}` is out of range"),
                    )
                    .at(self.span_from(start), "too large")
                    .help("DOF counts are between 0 and 3"),
                );
                Some(0)
            }
        }
    }

    /// `unit`: the grammar's ordered alternatives, then `!wc`; the bytes that pick the
    /// alternative give the unit (as [`Unit::from_symbol`] reads its symbol).
    fn unit(&mut self) -> Option<Unit> {
        let rest = &self.bytes[self.pos..];
        let (length, unit) = match rest.first() {
            Some(b'N') => {
                if rest[1..].starts_with(b"*m") {
                    (3, Unit::NewtonMetre)
                } else if rest[1..].starts_with("·m".as_bytes()) {
                    (1 + "·m".len(), Unit::NewtonMetre)
                } else if rest[1..].starts_with(b"m") {
                    (2, Unit::NewtonMetre)
                } else {
                    (1, Unit::Newton)
                }
            }
            Some(b'm') => {
                if rest[1..].starts_with(b"m/s") {
                    (4, Unit::MillimetrePerSecond)
                } else if rest[1..].starts_with(b"m") {
                    (2, Unit::Millimetre)
                } else if rest[1..].starts_with(b"s") {
                    (2, Unit::Millisecond)
                } else if rest[1..].starts_with(b"/s") {
                    (3, Unit::MetrePerSecond)
                } else {
                    (1, Unit::Metre)
                }
            }
            _ if rest.starts_with(b"deg") || rest.starts_with(b"rad") => {
                let degrees = rest[0] == b'd';
                match (rest[3..].starts_with(b"/s"), degrees) {
                    (true, true) => (5, Unit::DegreePerSecond),
                    (true, false) => (5, Unit::RadianPerSecond),
                    (false, true) => (3, Unit::Degree),
                    (false, false) => (3, Unit::Radian),
                }
            }
            Some(b's') => (1, Unit::Second),
            _ => return self.fail(),
        };
        if rest.get(length).copied().is_some_and(is_wc) {
            return self.fail();
        }
        self.pos += length;
        Some(unit)
    }

    /// `string = ${ "\"" ~ string_raw ~ "\"" }`, unescaped.
    fn string(&mut self) -> Option<Text> {
        let start = self.pos;
        self.byte(b'"')?;
        let mut value = String::new();
        loop {
            match self.peek() {
                Some(b'"') => break,
                Some(b'\\') => {
                    let escaped = match self.bytes.get(self.pos + 1) {
                        Some(b'"') => '"',
                        Some(b'\\') => '\\',
                        Some(b'n') => '\n',
                        Some(b'r') => '\r',
                        Some(b't') => '\t',
                        _ => break,
                    };
                    value.push(escaped);
                    self.pos += 2;
                }
                Some(b'\r' | b'\n') | None => break,
                Some(_) => {
                    let c = self.text[self.pos..].chars().next()?;
                    value.push(c);
                    self.pos += c.len_utf8();
                }
            }
        }
        if self.byte(b'"').is_none() {
            self.pos = start;
            return None;
        }
        Some(Text {
            value,
            span: self.span_from(start),
        })
    }

    /// `quantity = { number ~ unit? }`.
    fn quantity(&mut self) -> Option<Quantity> {
        let start = self.pos;
        let value = self.number()?;
        self.ws();
        // `unit` consumes nothing when it fails: no attempt to give anything back.
        let unit = self.unit();
        Some(Quantity {
            value,
            unit,
            span: self.span_from(start),
        })
    }

    /// `vector = { "[" ~ number ~ comma ~ number ~ comma ~ number ~ vector_end ~ unit? }`.
    fn vector(&mut self) -> Option<VectorLit> {
        self.attempt(|p| {
            let start = p.pos;
            p.open(b'[')?;
            let mut components = [0.0; 3];
            for (index, component) in components.iter_mut().enumerate() {
                if index > 0 {
                    p.ws();
                    p.byte(b',')?;
                }
                p.ws();
                *component = p.number()?;
            }
            p.ws();
            p.close(b']')?;
            p.ws();
            let unit = p.unit();
            Some(VectorLit {
                components,
                unit,
                span: p.span_from(start),
            })
        })
    }

    // The alternatives of a value start with different bytes (`[`, a digit or `-`, `"`, a
    // letter or `_`), so the first byte picks the one that can match: trying the others first,
    // as the grammar's ordered choice does, would fail on that byte.

    /// `vec_expr = _{ vector | ident }`.
    fn vec_expr(&mut self) -> Option<Expr> {
        match self.peek() {
            Some(b'[') => self.vector().map(Expr::Vector),
            _ => self.ident().map(Expr::Ref),
        }
    }

    /// `scalar = _{ quantity | ident }`.
    fn scalar(&mut self) -> Option<Expr> {
        match self.peek() {
            // A quantity fails only at its number, which gives back what it read.
            Some(b'-' | b'0'..=b'9') => self.quantity().map(Expr::Quantity),
            _ => self.ident().map(Expr::Ref),
        }
    }

    /// `value = _{ vector | quantity | string | ident }`.
    fn value(&mut self) -> Option<Expr> {
        match self.peek() {
            Some(b'"') => self.attempt(Self::string).map(Expr::Text),
            Some(b'[') => self.vector().map(Expr::Vector),
            _ => self.scalar(),
        }
    }

    /// `arrow = { "->" ~ ident }`: the target state.
    fn arrow(&mut self) -> Option<Name> {
        self.attempt(|p| {
            p.literal("->")?;
            p.ws();
            p.ident()
        })
    }

    // ── program ────────────────────────────────────────────────────────────────────────────

    /// `program = { SOI ~ top_line* ~ EOI }`, `top_line = _{ blank | comment_line | top_item }`.
    fn program(&mut self) -> Option<Program> {
        self.ws();
        let items = self.lines(Self::line_end, Self::item, false, 0);
        self.ws();
        if self.pos != self.bytes.len() {
            return self.fail();
        }
        Some(Program { items })
    }

    /// `blank | comment_line | ITEM ~ comment? ~ line_end`, the shape of every line, added to
    /// `lines` where it is parsed (an item moves once, into its line); whether there was one.
    fn line_of<T>(
        &mut self,
        lines: &mut Lines<T>,
        end: impl FnOnce(&mut Self) -> Option<()>,
        item: impl FnOnce(&mut Self) -> Option<T>,
        item_first: bool,
    ) -> bool {
        let blank_or_comment = |p: &mut Self, lines: &mut Lines<T>| {
            if p.attempt(Self::nl).is_some() {
                lines.blank();
                return true;
            }
            let comment = p.attempt(|p| {
                let comment = p.comment()?;
                p.ws();
                p.line_end()?;
                Some(comment)
            });
            comment.map(|comment| lines.comment(comment)).is_some()
        };
        if !item_first && blank_or_comment(self, lines) {
            return true;
        }
        // The line is added where its end is found: the item moves once, into the line.
        let found = self.attempt(|p| {
            let item = item(p)?;
            p.ws();
            // A comment consumes nothing when it fails: no attempt to give anything back.
            let trailing = p.comment();
            p.ws();
            end(p)?;
            lines.line(item, trailing);
            Some(())
        });
        found.is_some() || (item_first && blank_or_comment(self, lines))
    }

    fn item(&mut self) -> Option<Item> {
        match self.peek()? {
            b's' if self.is_keyword("scene") => self.attempt(Self::scene).map(Item::Scene),
            b's' if self.is_keyword("state") => self.attempt(Self::state).map(Item::State),
            b's' if self.is_keyword("skill") => self.attempt(Self::skill).map(Item::Skill),
            b'h' if self.is_keyword("hold") => self.attempt(Self::hold).map(Item::Hold),
            b't' if self.is_keyword("task") => self.attempt(Self::task).map(Item::Task),
            _ => self.fail(),
        }
    }

    fn scene(&mut self) -> Option<SceneDecl> {
        let start = self.pos;
        self.keyword("scene")?;
        self.ws();
        let path = self.string()?;
        Some(SceneDecl {
            path,
            span: self.span_from(start),
        })
    }

    fn hold(&mut self) -> Option<HoldDecl> {
        let start = self.pos;
        self.keyword("hold")?;
        self.ws();
        let held = self.ident()?;
        self.ws();
        self.keyword("in")?;
        self.ws();
        let environment = self.ident()?;
        Some(HoldDecl {
            held,
            environment,
            span: self.span_from(start),
        })
    }

    /// `state_decl = { kw_state ~ ident ~ "=" ~ kw_pose ~ vector ~ rot_part? ~ expect_part? }`.
    fn state(&mut self) -> Option<StateDecl> {
        let start = self.pos;
        self.keyword("state")?;
        self.ws();
        let name = self.ident()?;
        self.ws();
        self.byte(b'=')?;
        self.ws();
        self.keyword("pose")?;
        self.ws();
        let position = self.vector()?;
        self.ws();
        let rotation = self.attempt(|p| {
            p.keyword("rot")?;
            p.ws();
            p.vector()
        });
        self.ws();
        let expect = self.attempt(Self::expect);
        Some(StateDecl {
            name,
            position,
            rotation,
            expect,
            span: self.span_from(start),
        })
    }

    /// `WORD ( integer , integer … )` with `count` integers.
    fn counts<const N: usize>(&mut self, word: &str) -> Option<[usize; N]> {
        self.attempt(|p| {
            p.keyword(word)?;
            p.ws();
            p.open(b'(')?;
            let mut values = [0; N];
            for (index, value) in values.iter_mut().enumerate() {
                p.ws();
                if index > 0 {
                    p.byte(b',')?;
                    p.ws();
                }
                *value = p.integer()?;
            }
            p.ws();
            p.close(b')')?;
            Some(values)
        })
    }

    /// `expect_part = { kw_expect ~ t_triple ~ r_triple ~ restricted_pair? ~ singular_pair? }`.
    fn expect(&mut self) -> Option<ExpectedIndices> {
        let start = self.pos;
        self.keyword("expect")?;
        self.ws();
        let translation = self.counts::<3>("t")?;
        self.ws();
        let rotation = self.counts::<3>("r")?;
        self.ws();
        let restricted = self.counts::<2>("restricted");
        self.ws();
        let singular = self.counts::<2>("singular");
        Some(ExpectedIndices {
            translation,
            rotation,
            restricted,
            singular,
            span: self.span_from(start),
        })
    }

    // ── skills ─────────────────────────────────────────────────────────────────────────────

    /// `skill_decl = { kw_skill ~ ident ~ "(" ~ param_list? ~ ")" ~ skill_header? ~ "{" ~
    /// open_comment? ~ nl ~ stmt_line* ~ block_close }`.
    fn skill(&mut self) -> Option<SkillDecl> {
        let start = self.pos;
        self.keyword("skill")?;
        self.ws();
        let name = self.ident()?;
        self.ws();
        self.open(b'(')?;
        self.ws();
        let params = self.attempt(Self::params).unwrap_or_default();
        self.ws();
        self.close(b')')?;
        self.ws();
        let (header_comment, contracts) = self
            .attempt(Self::skill_header)
            .unwrap_or((None, Block::default()));
        self.ws();
        let (open_comment, body) = self.block_after_brace()?;
        Some(SkillDecl {
            name,
            params,
            header_comment,
            contracts,
            open_comment,
            body,
            span: self.span_from(start),
        })
    }

    /// `param_list = { param ~ ("," ~ param)* }`.
    fn params(&mut self) -> Option<Vec<Param>> {
        let mut params = vec![self.param()?];
        self.ws();
        self.repeat(|p| {
            p.attempt(|p| {
                p.byte(b',')?;
                p.ws();
                p.param()
            })
            .map(|param| params.push(param))
            .is_some()
        });
        Some(params)
    }

    /// `param = { word ~ ":" ~ word ~ ("=" ~ default)? }`.
    fn param(&mut self) -> Option<Param> {
        let start = self.pos;
        let name = self.word()?;
        self.ws();
        self.byte(b':')?;
        self.ws();
        let ty = self.word()?;
        self.ws();
        let default = self.attempt(|p| {
            p.byte(b'=')?;
            p.ws();
            p.default()
        });
        Some(Param {
            name,
            ty,
            default,
            span: self.span_from(start),
        })
    }

    /// `default = { vector | quantity | string | condition }`; a bare name is a reference.
    fn default(&mut self) -> Option<Expr> {
        if let Some(vector) = self.vector() {
            return Some(Expr::Vector(vector));
        }
        if let Some(quantity) = self.attempt(Self::quantity) {
            return Some(Expr::Quantity(quantity));
        }
        if let Some(text) = self.attempt(Self::string) {
            return Some(Expr::Text(text));
        }
        Some(match self.condition()? {
            Condition::Ref(name) => Expr::Ref(name),
            condition => Expr::Condition(Box::new(condition)),
        })
    }

    /// `skill_header = { header_comment? ~ nl ~ contract_line* }`.
    fn skill_header(&mut self) -> Option<(Option<Comment>, Block<Contract>)> {
        let header_comment = self.attempt(Self::comment);
        self.ws();
        self.nl()?;
        self.ws();
        let contracts = self.lines(Self::nl, Self::contract, false, 0);
        Some((header_comment, contracts))
    }

    /// `contract = { (kw_requires | kw_ensures) ~ predicate ~ (kw_help ~ string)? }`.
    fn contract(&mut self) -> Option<Contract> {
        let start = self.pos;
        let kind = if self.keyword("requires").is_some() {
            ContractKind::Requires
        } else {
            self.keyword("ensures")?;
            ContractKind::Ensures
        };
        self.ws();
        let predicate = self.predicate()?;
        self.ws();
        let help = self.attempt(|p| {
            p.keyword("help")?;
            p.ws();
            p.string()
        });
        Some(Contract {
            kind,
            predicate,
            help,
            span: self.span_from(start),
        })
    }

    /// `predicate = { pred_and ~ (kw_or ~ pred_and)* }`.
    fn predicate(&mut self) -> Option<Predicate> {
        self.logic::<_, true>()
    }

    /// `kw_not*`: the start of each `not`, with the limit on their number.
    fn nots(&mut self) -> Vec<usize> {
        let mut nots = Vec::new();
        self.repeat(|p| {
            let start = p.pos;
            p.keyword("not").map(|()| nots.push(start)).is_some()
        });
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
        nots
    }

    /// `pred_atom = _{ "(" ~ predicate ~ ")" | pred_transition | pred_call | pred_ref }`.
    fn pred_atom(&mut self) -> Option<Predicate> {
        // Neither of the other alternatives starts with `(`.
        if self.peek() == Some(b'(') {
            return self.attempt(Self::parenthesized);
        }
        if let Some(transition) = self.attempt(Self::pred_transition) {
            return Some(transition);
        }
        if let Some(call) = self.attempt(Self::pred_call) {
            return Some(call);
        }
        self.cond_ref().map(Predicate::Flag)
    }

    /// `pred_transition = { kw_transition ~ "(" ~ word ~ ":" ~ word ~ "->" ~ word ~ ")" }`.
    fn pred_transition(&mut self) -> Option<Predicate> {
        let start = self.pos;
        self.keyword("transition")?;
        self.ws();
        self.open(b'(')?;
        self.ws();
        let component = self.word()?;
        self.ws();
        self.byte(b':')?;
        self.ws();
        let from = self.word()?;
        self.ws();
        self.literal("->")?;
        self.ws();
        let to = self.word()?;
        self.ws();
        self.close(b')')?;
        Some(Predicate::Transition {
            component,
            from,
            to,
            span: self.span_from(start),
        })
    }

    /// `pred_call = { word ~ "(" ~ (pred_arg ~ ("," ~ pred_arg)*)? ~ ")" }`.
    fn pred_call(&mut self) -> Option<Predicate> {
        let start = self.pos;
        let name = self.word()?;
        self.ws();
        self.open(b'(')?;
        self.ws();
        let mut args = Vec::new();
        if let Some(first) = self.attempt(Self::pred_arg) {
            args.push(first);
            self.ws();
            self.repeat(|p| {
                p.attempt(|p| {
                    p.byte(b',')?;
                    p.ws();
                    p.pred_arg()
                })
                .map(|arg| args.push(arg))
                .is_some()
            });
        }
        self.ws();
        self.close(b')')?;
        Some(Predicate::Call {
            name,
            args,
            span: self.span_from(start),
        })
    }

    /// `pred_arg = _{ vector | quantity | ident }`.
    fn pred_arg(&mut self) -> Option<Expr> {
        match self.peek() {
            Some(b'[') => self.vector().map(Expr::Vector),
            _ => self.scalar(),
        }
    }

    // ── tasks ──────────────────────────────────────────────────────────────────────────────

    /// `LINE*`: the lines of a block, each an item ending in `end`, a blank line or a comment
    /// line (`item_first`: the grammar tries the item before the other two).
    fn lines<T>(
        &mut self,
        end: impl Fn(&mut Self) -> Option<()> + Copy,
        item: impl Fn(&mut Self) -> Option<T> + Copy,
        item_first: bool,
        capacity: usize,
    ) -> Block<T> {
        let mut lines = Lines::with_capacity(capacity);
        self.repeat(|p| p.line_of(&mut lines, end, item, item_first));
        lines.finish()
    }

    /// The line ends from here to the first `}`: no fewer than the lines of the block that
    /// starts here, whose brace closes it (unless a nested one comes first), so that its
    /// line vector is allocated once instead of growing (and copying its lines) by doubling.
    fn line_ends_before_brace(&self) -> usize {
        /// Bytes compared in one step: the compiler turns a lane loop into vector operations.
        const LANES: usize = 32;
        /// Bytes searched for a brace at once (the search's reduction is once per group).
        const GROUP: usize = 8 * LANES;
        let count_until_brace = |bytes: &[u8]| {
            bytes
                .iter()
                .take_while(|byte| **byte != b'}')
                .filter(|byte| **byte == b'\n')
                .count()
        };
        let mut count = 0;
        let mut groups = self.bytes[self.pos..].chunks_exact(GROUP);
        for group in &mut groups {
            let mut newlines = [0u8; LANES];
            let mut braces = [false; LANES];
            for chunk in group.chunks_exact(LANES) {
                let chunk: &[u8; LANES] = chunk.try_into().expect("chunks of LANES bytes");
                for lane in 0..LANES {
                    newlines[lane] += u8::from(chunk[lane] == b'\n');
                    braces[lane] |= chunk[lane] == b'}';
                }
            }
            if braces.contains(&true) {
                return count + count_until_brace(group);
            }
            count += newlines.iter().map(|n| usize::from(*n)).sum::<usize>();
        }
        count + count_until_brace(groups.remainder())
    }

    /// `"{" ~ open_comment? ~ nl ~ LINE* ~ block_close` (tasks, skills, `recover`,
    /// `on error`).
    fn braced<T>(
        &mut self,
        item: impl Fn(&mut Self) -> Option<T> + Copy,
    ) -> Option<(Option<Comment>, Block<T>)> {
        self.open(b'{')?;
        self.ws();
        let open_comment = self.attempt(Self::comment);
        self.ws();
        self.nl()?;
        self.ws();
        let body = self.lines(Self::line_end, item, true, self.line_ends_before_brace());
        self.ws();
        self.close(b'}')?;
        Some((open_comment, body))
    }

    /// A block of statements: skills, `recover`, `on error`.
    fn block_after_brace(&mut self) -> Option<(Option<Comment>, Block<Statement>)> {
        self.braced(Self::statement)
    }

    /// `task_decl = { kw_task ~ ident ~ kw_from ~ ident ~ "{" ~ open_comment? ~ nl ~
    /// task_line* ~ block_close }`.
    fn task(&mut self) -> Option<TaskDecl> {
        let start = self.pos;
        self.keyword("task")?;
        self.ws();
        let name = self.ident()?;
        self.ws();
        self.keyword("from")?;
        self.ws();
        let from = self.ident()?;
        self.ws();
        let (open_comment, body) = self.braced(Self::task_item)?;
        Some(TaskDecl {
            name,
            from,
            open_comment,
            body,
            span: self.span_from(start),
        })
    }

    /// `statement | guard | on_error`.
    fn task_item(&mut self) -> Option<TaskItem> {
        // A statement that fails has consumed nothing (see `statement`).
        if let Some(statement) = self.statement() {
            return Some(TaskItem::Statement(statement));
        }
        if let Some(guard) = self.attempt(Self::guard) {
            return Some(TaskItem::Guard(Box::new(guard)));
        }
        self.attempt(Self::on_error).map(TaskItem::OnError)
    }

    /// `guard = { kw_guard ~ condition ~ guard_arrow ~ (guard_abort | guard_recover) }`.
    fn guard(&mut self) -> Option<Guard> {
        let start = self.pos;
        self.keyword("guard")?;
        self.ws();
        let condition = self.condition()?;
        self.ws();
        self.literal("=>")?;
        self.ws();
        let action = if let Some(message) = self.attempt(|p| {
            p.keyword("abort")?;
            p.ws();
            p.string()
        }) {
            GuardAction::Abort(message)
        } else {
            self.attempt(|p| {
                p.keyword("recover")?;
                p.ws();
                let (open_comment, body) = p.block_after_brace()?;
                Some(GuardAction::Recover { open_comment, body })
            })?
        };
        Some(Guard {
            condition,
            action,
            span: self.span_from(start),
        })
    }

    /// `on_error = { kw_on ~ kw_error ~ "{" ~ open_comment? ~ nl ~ stmt_line* ~ block_close }`.
    fn on_error(&mut self) -> Option<OnError> {
        let start = self.pos;
        self.keyword("on")?;
        self.ws();
        self.keyword("error")?;
        self.ws();
        let (open_comment, body) = self.block_after_brace()?;
        Some(OnError {
            open_comment,
            body,
            span: self.span_from(start),
        })
    }

    /// `statement = _{ call_stmt | motion_stmt | abort_stmt }`.
    fn statement(&mut self) -> Option<Statement> {
        // A call fails only at its name, before it consumes anything: everything after is
        // optional.
        if let Some(call) = self.call() {
            return Some(Statement::Call(call));
        }
        if let Some(motion) = self.attempt(Self::motion) {
            return Some(Statement::Motion(motion));
        }
        self.attempt(|p| {
            let start = p.pos;
            p.keyword("abort")?;
            p.ws();
            let message = p.string()?;
            Some(Statement::Abort(message, p.span_from(start)))
        })
    }

    /// `call_stmt = { ident ~ named_arg* ~ flag? ~ until_clause? ~ arrow? }`.
    fn call(&mut self) -> Option<Call> {
        let start = self.pos;
        let name = self.ident()?;
        self.ws();
        let mut first_arg = self.arguments.start();
        // A failed argument is given back by the repetition's own mark (no attempt of its own).
        self.repeat(|p| {
            p.arg()
                .map(|arg| p.arguments.push(&mut first_arg, arg))
                .is_some()
        });
        let args = self.arguments.since(first_arg);
        self.ws();
        // A word consumes nothing when it fails: no attempt to give anything back.
        let at_until = self.is_keyword("until");
        let flag = if at_until { None } else { self.word() };
        self.ws();
        // Most calls without an `until` are told by their next byte, without an attempt; the
        // keyword found before the flag is not compared again.
        let until = if at_until {
            self.attempt(Self::until_at_keyword)
        } else if self.peek() == Some(b'u') {
            self.attempt(Self::until)
        } else {
            self.failed_here();
            None
        };
        self.ws();
        let target = self.arrow();
        Some(Call {
            name,
            args,
            flag,
            until,
            target,
            span: self.span_from(start),
        })
    }

    /// `named_arg = { !kw_until ~ word ~ value }`; what it consumed is given back by the caller
    /// when it fails.
    fn arg(&mut self) -> Option<Arg> {
        if self.is_keyword("until") {
            return self.fail();
        }
        let start = self.pos;
        let name = self.word()?;
        self.ws();
        let value = self.value()?;
        Some(Arg {
            name,
            value,
            span: self.span_from(start),
        })
    }

    /// `until_clause = { kw_until ~ condition }`.
    fn until(&mut self) -> Option<Condition> {
        self.keyword("until")?;
        self.ws();
        self.condition()
    }

    /// [`Descent::until`] where its keyword is known to start.
    fn until_at_keyword(&mut self) -> Option<Condition> {
        self.pos += "until".len();
        self.ws();
        self.condition()
    }

    /// `motion_stmt = { kw_motion ~ component ~ ("," ~ component)* ~ until_clause? ~
    /// precise_clause? ~ arrow? }`.
    fn motion(&mut self) -> Option<Motion> {
        let start = self.pos;
        self.keyword("motion")?;
        self.ws();
        let mut components = vec![self.component()?];
        self.ws();
        self.repeat(|p| {
            p.attempt(|p| {
                p.byte(b',')?;
                p.ws();
                p.component()
            })
            .map(|component| components.push(component))
            .is_some()
        });
        self.ws();
        let until = self.attempt(Self::until).map(Box::new);
        self.ws();
        let precise = self.attempt(|p| {
            let start = p.pos;
            p.keyword("precise")?;
            p.ws();
            let condition = p.attempt(|p| {
                p.keyword("if")?;
                p.ws();
                p.word()
            });
            Some(Precise {
                condition,
                span: p.span_from(start),
            })
        });
        self.ws();
        let target = self.arrow();
        Some(Motion {
            components,
            until,
            precise,
            target,
            span: self.span_from(start),
        })
    }

    /// `component = _{ c_translate | c_rotate | c_press | c_displace | c_turn }`.
    fn component(&mut self) -> Option<Component> {
        self.attempt(|p| {
            let start = p.pos;
            let keyword = ["translate", "rotate", "press", "displace", "turn"]
                .into_iter()
                .find(|word| p.is_keyword(word));
            let Some(keyword) = keyword else {
                return p.fail();
            };
            p.keyword(keyword)?;
            p.ws();
            let first = p.vec_expr()?;
            p.ws();
            let about = |p: &mut Self| -> Option<Expr> {
                p.keyword("about")?;
                p.ws();
                let centre = p.vec_expr()?;
                p.ws();
                Some(centre)
            };
            let at = |p: &mut Self| -> Option<Expr> {
                p.keyword("at")?;
                p.ws();
                p.scalar()
            };
            Some(match keyword {
                "translate" => {
                    let speed = at(p)?;
                    Component::Translate {
                        dir: first,
                        speed,
                        span: p.span_from(start),
                    }
                }
                "displace" => {
                    let speed = at(p)?;
                    Component::Displace {
                        by: first,
                        speed,
                        span: p.span_from(start),
                    }
                }
                "press" => {
                    p.keyword("with")?;
                    p.ws();
                    let force = p.scalar()?;
                    Component::Press {
                        dir: first,
                        force,
                        span: p.span_from(start),
                    }
                }
                "rotate" => {
                    let centre = about(p)?;
                    let speed = at(p)?;
                    Component::Rotate {
                        axis: first,
                        centre,
                        speed,
                        span: p.span_from(start),
                    }
                }
                _ => {
                    let centre = about(p)?;
                    let speed = at(p)?;
                    Component::Turn {
                        rotation: first,
                        centre,
                        speed,
                        span: p.span_from(start),
                    }
                }
            })
        })
    }

    // ── conditions ─────────────────────────────────────────────────────────────────────────

    /// `condition = { cond_and ~ (kw_or ~ cond_and)* }`.
    fn condition(&mut self) -> Option<Condition> {
        self.logic::<_, true>()
    }

    /// `OPERAND ~ (kw_or ~ OPERAND)*` (`OR`: `condition`, `predicate`) or
    /// `OPERAND ~ (kw_and ~ OPERAND)*` (`cond_and`, `pred_and`); one operand stands alone.
    /// (`OR` is a constant, so that the keyword's compare is one of known length.)
    fn logic<L: Logic, const OR: bool>(&mut self) -> Option<L> {
        let level = self.logic_level;
        self.logic_level += 1;
        let result = self.logic_at::<L, OR>(level);
        self.logic_level = level;
        result
    }

    /// [`Descent::logic`] at nesting `level`, where its operands gather.
    fn logic_at<L: Logic, const OR: bool>(&mut self, level: usize) -> Option<L> {
        let start = self.pos;
        let operand = |p: &mut Self| {
            if OR {
                p.logic::<L, false>()
            } else {
                p.logic_not()
            }
        };
        let first = operand(self)?;
        self.ws();
        let keyword = if OR { "or" } else { "and" };
        // Most conditions have one operand: the repetition's first attempt would fail here.
        if !self.is_keyword(keyword) {
            self.failed_here();
            return Some(first);
        }
        // Gathered with the second operand, when one follows.
        let mut alone = Some(first);
        let mut gathering = None;
        self.repeat(|p| {
            // A failed operand is given back by the repetition's own mark (no attempt of its own).
            let next = p.keyword(keyword).and_then(|()| {
                p.ws();
                operand(p)
            });
            let Some(next) = next else {
                return false;
            };
            if let Some(first) = alone.take() {
                gathering = Some(L::begin(p, level, first, next));
            } else if let Some(gathering) = &mut gathering {
                L::gather(p, gathering, next);
            }
            true
        });
        match gathering {
            Some(gathering) => Some(L::combine(self, OR, gathering, self.span_from(start))),
            None => alone,
        }
    }

    /// `kw_not* ~ ATOM` (`cond_not`, `pred_not`).
    fn logic_not<L: Logic>(&mut self) -> Option<L> {
        // Most operands have no `not`: the atom alone, without the `not`s' vector and loop.
        if !self.is_keyword("not") {
            self.failed_here();
            self.ws();
            return L::atom(self);
        }
        let nots = self.nots();
        self.ws();
        let mut inner = L::atom(self)?;
        let end = self.pos;
        for start in nots.into_iter().rev().take(MAX_NESTING) {
            inner = L::not(inner, Span::new(start, end));
        }
        Some(inner)
    }

    /// `"(" ~ INNER ~ ")"`, the first alternative of `cond_atom` and `pred_atom`.
    fn parenthesized<L: Logic>(&mut self) -> Option<L> {
        self.open(b'(')?;
        self.ws();
        let inner = self.logic::<_, true>()?;
        self.ws();
        self.close(b')')?;
        Some(inner)
    }

    /// `cond_atom = _{ "(" ~ condition ~ ")" | comparison | cond_name }`.
    fn cond_atom(&mut self) -> Option<Condition> {
        // Neither of the other alternatives starts with `(`.
        if self.peek() == Some(b'(') {
            return self.attempt(Self::parenthesized);
        }
        if let Some(comparison) = self.attempt(Self::comparison) {
            return Some(Condition::Compare(comparison));
        }
        self.cond_ref().map(Condition::Ref)
    }

    /// `comparison = { measure ~ cmp_op ~ scalar }`.
    fn comparison(&mut self) -> Option<Comparison> {
        let start = self.pos;
        let measure = self.measure()?;
        self.ws();
        let op = self.compare_op()?;
        self.ws();
        let value = self.scalar()?;
        Some(Comparison {
            measure,
            op,
            value,
            span: self.span_from(start),
        })
    }

    /// `measure = { m_force | m_torque | m_contacts | m_distance | m_angle | m_time }`, the
    /// keyword found by its first letters (only `torque` and `time` share one).
    fn measure(&mut self) -> Option<Measure> {
        let start = self.pos;
        match self.peek() {
            Some(b'f') => {
                self.keyword("force")?;
                let along = self.measured_direction("along");
                Some(Measure::Force {
                    along,
                    span: self.span_from(start),
                })
            }
            Some(b't') if self.is_keyword("torque") => {
                self.keyword("torque")?;
                let about = self.measured_direction("about");
                Some(Measure::Torque {
                    about,
                    span: self.span_from(start),
                })
            }
            first => {
                let (word, measure): (&str, fn(Span) -> Measure) = match first {
                    Some(b't') => ("time", Measure::Time),
                    Some(b'c') => ("contacts", Measure::Contacts),
                    Some(b'd') => ("distance", Measure::Distance),
                    Some(b'a') => ("angle", Measure::Angle),
                    _ => return self.fail(),
                };
                self.keyword(word)?;
                Some(measure(self.span_from(start)))
            }
        }
    }

    /// `(kw_along ~ vec_expr)?` after `force`, `(kw_about ~ vec_expr)?` after `torque`.
    fn measured_direction(&mut self, word: &str) -> Option<Box<Expr>> {
        self.ws();
        // Most measures have no direction: the attempt would fail at the keyword.
        if !self.is_keyword(word) {
            self.failed_here();
            return None;
        }
        self.attempt(|p| {
            p.keyword(word)?;
            p.ws();
            p.vec_expr()
        })
        .map(Box::new)
    }

    /// `cmp_op = @{ "<=" | ">=" | "==" | "!=" | "<" | ">" }`.
    fn compare_op(&mut self) -> Option<CompareOp> {
        let second = self.bytes.get(self.pos + 1).copied();
        let (length, op) = match (self.peek(), second) {
            (Some(b'<'), Some(b'=')) => (2, CompareOp::LessEqual),
            (Some(b'>'), Some(b'=')) => (2, CompareOp::GreaterEqual),
            (Some(b'='), Some(b'=')) => (2, CompareOp::Equal),
            (Some(b'!'), Some(b'=')) => (2, CompareOp::NotEqual),
            (Some(b'<'), _) => (1, CompareOp::Less),
            (Some(b'>'), _) => (1, CompareOp::Greater),
            _ => return self.fail(),
        };
        self.pos += length;
        Some(op)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn number_of(text: &str) -> f64 {
        let mut parser = Descent::new(text);
        let value = parser.number().unwrap();
        assert_eq!(parser.pos, text.len(), "{text}");
        value
    }

    #[test]
    fn units_are_the_ones_their_symbols_name() {
        for symbol in [
            "N", "N*m", "N·m", "Nm", "mm", "m", "deg", "rad", "s", "ms", "mm/s", "m/s", "deg/s",
            "rad/s",
        ] {
            for after in ["", " ", ")"] {
                let text = format!("{symbol}{after}");
                let mut parser = Descent::new(&text);
                assert_eq!(parser.unit(), Unit::from_symbol(symbol), "{text}");
                assert_eq!(parser.pos, symbol.len(), "{text}");
            }
        }
        for text in ["kg", "Nx", "mms", "sec", "degs", "x"] {
            assert_eq!(Descent::new(text).unit(), None, "{text}");
        }
    }

    #[test]
    fn numbers_parse_as_the_standard_library_parses_them() {
        for text in [
            "0",
            "-0",
            "1",
            "134.0",
            "-18.6",
            "0.954",
            "999999999999999",
            "1234567890.12345",
            "0.000000000000001",
            "-47.764",
            "1e3",
            "2.5E-2",
            "12345678901234567890",
            "1e999",
        ] {
            let expected: f64 = text.parse().unwrap();
            let got = number_of(text);
            if expected.is_finite() {
                assert_eq!(got.to_bits(), expected.to_bits(), "{text}");
            }
        }
    }

    proptest! {
        #[test]
        fn decimals_parse_bit_for_bit(whole in 0u64..10_000_000, fraction in "[0-9]{0,9}", negative: bool) {
            let text = format!(
                "{}{whole}{}{fraction}",
                if negative { "-" } else { "" },
                if fraction.is_empty() { "" } else { "." }
            );
            let expected: f64 = text.parse().unwrap();
            prop_assert_eq!(number_of(&text).to_bits(), expected.to_bits(), "{}", text);
        }
    }
}
