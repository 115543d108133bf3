//! The textual notation of indices, `t(2,1,0) r(1,2,0) restricted(1,2) singular(0,0)`, as printed
//! by `Display for DofIndices`, read back.

use std::str::FromStr;

use super::{DofIndices, Triple};

/// The text is not in the indices notation.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, miette::Diagnostic)]
#[error("not DOF indices: `{text}` ({reason})")]
#[diagnostic(
    code(apo::dof::notation),
    help("write `t(m,d,c) r(m,d,c)` with each triple summing to 3, optionally followed by `restricted(t,r)` and `singular(t,r)`")
)]
pub struct ParseIndicesError {
    pub text: String,
    pub reason: &'static str,
}

/// A cursor over the text with all whitespace removed.
struct Cursor<'a> {
    rest: &'a str,
}

impl<'a> Cursor<'a> {
    fn eat(&mut self, prefix: &str) -> bool {
        match self.rest.strip_prefix(prefix) {
            Some(rest) => {
                self.rest = rest;
                true
            }
            None => false,
        }
    }

    fn number(&mut self) -> Option<usize> {
        let digits = self.rest.bytes().take_while(u8::is_ascii_digit).count();
        let (head, rest) = self.rest.split_at(digits);
        self.rest = rest;
        head.parse().ok()
    }

    /// `NAME(a,b,...)` with `N` numbers, if the text continues with `NAME(`.
    fn group<const N: usize>(&mut self, name: &str) -> Result<Option<[usize; N]>, &'static str> {
        if !self.eat(name) {
            return Ok(None);
        }
        if !self.eat("(") {
            return Err("expected `(`");
        }
        let mut out = [0; N];
        for (i, slot) in out.iter_mut().enumerate() {
            if i > 0 && !self.eat(",") {
                return Err("expected `,`");
            }
            *slot = self.number().ok_or("expected a count")?;
        }
        if !self.eat(")") {
            return Err("expected `)`");
        }
        Ok(Some(out))
    }
}

fn triple([maintaining, detaching, constraining]: [usize; 3]) -> Result<Triple, &'static str> {
    let counts = [maintaining, detaching, constraining];
    if counts.iter().any(|&n| n > 3) || counts.iter().sum::<usize>() != 3 {
        return Err("a triple must sum to 3");
    }
    Ok(Triple::new(maintaining, detaching, constraining))
}

fn parse(text: &str) -> Result<DofIndices, &'static str> {
    let compact: String = text.chars().filter(|c| !c.is_whitespace()).collect();
    let mut cursor = Cursor { rest: &compact };
    // `restricted` also starts with `r`, so the rotation triple is matched as `r(`.
    let translation = triple(cursor.group::<3>("t")?.ok_or("expected `t(`")?)?;
    if !cursor.rest.starts_with("r(") {
        return Err("expected `r(`");
    }
    let rotation = triple(cursor.group::<3>("r")?.ok_or("expected `r(`")?)?;
    let restricted = cursor.group::<2>("restricted")?.unwrap_or([
        translation.detaching + translation.constraining,
        rotation.detaching + rotation.constraining,
    ]);
    let singular = cursor.group::<2>("singular")?.unwrap_or([0, 0]);
    if !cursor.rest.is_empty() {
        return Err("unexpected text after the indices");
    }
    Ok(DofIndices {
        translation,
        rotation,
        restricted,
        singular,
    })
}

impl DofIndices {
    /// Indices from `[m, d, c]` per component, `[t_r, r_r]` and `[s_t, s_r]`.
    pub fn new(
        translation: [usize; 3],
        rotation: [usize; 3],
        restricted: [usize; 2],
        singular: [usize; 2],
    ) -> DofIndices {
        let triple = |[m, d, c]: [usize; 3]| Triple::new(m, d, c);
        DofIndices {
            translation: triple(translation),
            rotation: triple(rotation),
            restricted,
            singular,
        }
    }

    /// The translation and rotation triples of `t(m,d,c) r(m,d,c)` (any `restricted(..)` and
    /// `singular(..)` after them are checked and ignored); `None` if the text is not that.
    pub fn parse_notation(text: &str) -> Option<(Triple, Triple)> {
        parse(text).ok().map(|i| (i.translation, i.rotation))
    }
}

/// Reads the `Display` form. Without `restricted(..)` it is the no-singular value
/// `(d_t + c_t, d_r + c_r)`; without `singular(..)` it is `(0,0)`.
impl FromStr for DofIndices {
    type Err = ParseIndicesError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        parse(text).map_err(|reason| ParseIndicesError {
            text: text.to_owned(),
            reason,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_and_parse_round_trip() {
        let indices = DofIndices {
            translation: Triple::new(2, 1, 0),
            rotation: Triple::new(1, 2, 0),
            restricted: [3, 2],
            singular: [2, 0],
        };
        let text = indices.to_string();
        assert_eq!(text, "t(2,1,0) r(1,2,0) restricted(3,2) singular(2,0)");
        assert_eq!(text.parse::<DofIndices>().unwrap(), indices);
        let plain = DofIndices {
            singular: [0, 0],
            restricted: [1, 2],
            ..indices
        };
        assert_eq!(plain.to_string(), "t(2,1,0) r(1,2,0) restricted(1,2)");
        assert_eq!("t(2,1,0) r(1,2,0)".parse::<DofIndices>().unwrap(), plain);
    }

    #[test]
    fn parse_notation_reads_the_triples() {
        assert_eq!(
            DofIndices::parse_notation(" t( 1, 0 ,2 )  r(0,0,3) "),
            Some((Triple::new(1, 0, 2), Triple::new(0, 0, 3)))
        );
        assert_eq!(
            DofIndices::parse_notation("t(1,0,2) r(0,0,3) restricted(2,3)"),
            Some((Triple::new(1, 0, 2), Triple::new(0, 0, 3)))
        );
    }

    #[test]
    fn malformed_notation_is_rejected_with_a_reason() {
        for (text, reason) in [
            ("t(1,1,0) r(0,0,3)", "a triple must sum to 3"),
            ("t(1,0,2)", "expected `r(`"),
            ("t(1,0,2) restricted(2,3)", "expected `r(`"),
            ("r(0,0,3) t(1,0,2)", "expected `t(`"),
            ("t(1,0 2) r(0,0,3)", "expected `,`"),
            (
                "t(1,0,2) r(0,0,3) extra",
                "unexpected text after the indices",
            ),
            ("t(1,x,2) r(0,0,3)", "expected a count"),
            (
                "t(18446744073709551615,2,2) r(0,0,3)",
                "a triple must sum to 3",
            ),
        ] {
            let err = text.parse::<DofIndices>().unwrap_err();
            assert_eq!(err.reason, reason, "{text}");
            assert_eq!(DofIndices::parse_notation(text), None);
        }
    }
}
