//! An immutable string kept inline when it is short, as names and comments mostly are: parsing
//! a program then allocates nothing per name, and dropping its tree frees nothing per name.

use std::borrow::Borrow;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::ops::Deref;

/// The longest text kept inline (the type is then as large as a `String`).
const INLINE_CAPACITY: usize = 22;

/// For each inline length, the masks that keep that many bytes of three little-endian words.
const KEPT_BYTES: [[u64; 3]; INLINE_CAPACITY + 1] = {
    let mut masks = [[0; 3]; INLINE_CAPACITY + 1];
    let mut length = 0;
    while length <= INLINE_CAPACITY {
        let mut word = 0;
        while word < 3 {
            let kept = length.saturating_sub(8 * word);
            masks[length][word] = if kept >= 8 {
                u64::MAX
            } else {
                (1u64 << (8 * kept)) - 1
            };
            word += 1;
        }
        length += 1;
    }
    masks
};

/// A string of any length; up to [`INLINE_CAPACITY`] bytes without a heap allocation.
#[derive(Clone)]
pub struct SmallString(Repr);

#[derive(Clone)]
enum Repr {
    Inline {
        length: u8,
        bytes: [u8; INLINE_CAPACITY],
    },
    Heap(Box<str>),
}

impl SmallString {
    pub fn new(text: &str) -> SmallString {
        if text.len() <= INLINE_CAPACITY {
            let mut bytes = [0; INLINE_CAPACITY];
            bytes[..text.len()].copy_from_slice(text.as_bytes());
            SmallString(Repr::Inline {
                length: text.len() as u8,
                bytes,
            })
        } else {
            SmallString(Repr::Heap(text.into()))
        }
    }

    /// `text[start..end]` (panics as that slice does), read from `text` as three 8-byte words
    /// when 24 bytes follow `start`, the bytes past `end` masked off: a parser's names without
    /// a copy of variable length (which calls `memcpy`).
    #[inline]
    pub fn from_range(text: &str, start: usize, end: usize) -> SmallString {
        let source = text.as_bytes();
        let length = end.wrapping_sub(start);
        // Both ends are within the 24 bytes read, so a char boundary is a byte that does not
        // continue a UTF-8 sequence.
        let is_boundary = |at: usize| (source[at] as i8) >= -0x40;
        let fits = length <= INLINE_CAPACITY
            && source.len() >= 24
            && start <= source.len() - 24
            && is_boundary(start)
            && is_boundary(end);
        if !fits {
            return SmallString::from_slice(text, start, end);
        }
        let window: &[u8; 24] = source[start..start + 24].try_into().expect("24 bytes");
        let mask = &KEPT_BYTES[length];
        let mut words = [0u8; 24];
        for (word, at) in [0, 8, 16].into_iter().enumerate() {
            let read = u64::from_le_bytes(window[at..at + 8].try_into().expect("8 bytes"));
            words[at..at + 8].copy_from_slice(&(read & mask[word]).to_le_bytes());
        }
        let mut bytes = [0; INLINE_CAPACITY];
        bytes.copy_from_slice(&words[..INLINE_CAPACITY]);
        SmallString(Repr::Inline {
            length: length as u8,
            bytes,
        })
    }

    /// [`SmallString::from_range`] near the end of the text or for a long string, out of line.
    #[cold]
    #[inline(never)]
    fn from_slice(text: &str, start: usize, end: usize) -> SmallString {
        SmallString::new(&text[start..end])
    }

    #[inline]
    pub fn as_str(&self) -> &str {
        match &self.0 {
            // SAFETY: the inline bytes are only ever written by `new` and `from_range`, copied
            // whole from a `str` (its slice between two char boundaries), so they are UTF-8
            // (validating them on every read cost more than parsing).
            Repr::Inline { length, bytes } => unsafe {
                std::str::from_utf8_unchecked(&bytes[..*length as usize])
            },
            Repr::Heap(text) => text,
        }
    }
}

impl Default for SmallString {
    fn default() -> SmallString {
        SmallString::new("")
    }
}

impl Deref for SmallString {
    type Target = str;
    #[inline]
    fn deref(&self) -> &str {
        self.as_str()
    }
}

impl AsRef<str> for SmallString {
    fn as_ref(&self) -> &str {
        self.as_str()
    }
}

impl Borrow<str> for SmallString {
    fn borrow(&self) -> &str {
        self.as_str()
    }
}

impl From<&str> for SmallString {
    fn from(text: &str) -> SmallString {
        SmallString::new(text)
    }
}

impl From<String> for SmallString {
    fn from(text: String) -> SmallString {
        SmallString::new(&text)
    }
}

impl From<&SmallString> for String {
    fn from(text: &SmallString) -> String {
        text.as_str().to_string()
    }
}

impl From<SmallString> for String {
    fn from(text: SmallString) -> String {
        text.as_str().to_string()
    }
}

impl fmt::Display for SmallString {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self.as_str(), f)
    }
}

impl fmt::Debug for SmallString {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl PartialEq for SmallString {
    #[inline]
    fn eq(&self, other: &SmallString) -> bool {
        match (&self.0, &other.0) {
            // The bytes past the length are zero in both (`new` writes them so): the whole
            // arrays compare in a few word compares, where a `str` compare calls `memcmp`.
            (
                Repr::Inline { length, bytes },
                Repr::Inline {
                    length: other_length,
                    bytes: other_bytes,
                },
            ) => length == other_length && bytes == other_bytes,
            _ => self.as_str() == other.as_str(),
        }
    }
}

impl Eq for SmallString {}

impl PartialOrd for SmallString {
    fn partial_cmp(&self, other: &SmallString) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for SmallString {
    fn cmp(&self, other: &SmallString) -> std::cmp::Ordering {
        self.as_str().cmp(other.as_str())
    }
}

impl Hash for SmallString {
    /// As the `str` hashes, so that maps keyed by it can be searched with a `&str`.
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.as_str().hash(state)
    }
}

impl PartialEq<str> for SmallString {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<&str> for SmallString {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl PartialEq<String> for SmallString {
    fn eq(&self, other: &String) -> bool {
        self.as_str() == other.as_str()
    }
}

impl PartialEq<SmallString> for str {
    fn eq(&self, other: &SmallString) -> bool {
        self == other.as_str()
    }
}

impl PartialEq<SmallString> for &str {
    fn eq(&self, other: &SmallString) -> bool {
        *self == other.as_str()
    }
}

impl PartialEq<SmallString> for String {
    fn eq(&self, other: &SmallString) -> bool {
        self.as_str() == other.as_str()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_and_long_texts_read_back_as_written() {
        for text in [
            "",
            "dir",
            "make_contact",
            "exactly_twenty_two_b__",
            "twenty_three_bytes_long",
            " a comment that is longer than the inline capacity",
            " ünïcödé",
        ] {
            let small = SmallString::new(text);
            assert_eq!(small.as_str(), text);
            assert_eq!(small, text);
            assert_eq!(format!("{small:?}"), format!("{text:?}"));
            assert_eq!(format!("{small}"), text);
        }
        let text = "a name, ünïcödé, and text enough after it to read whole words";
        for start in 0..=text.len() {
            for end in start..=text.len() {
                if text.is_char_boundary(start) && text.is_char_boundary(end) {
                    let small = SmallString::from_range(text, start, end);
                    assert_eq!(small, SmallString::new(&text[start..end]));
                    assert_eq!(small.as_str(), &text[start..end]);
                }
            }
        }
        assert_eq!(
            std::mem::size_of::<SmallString>(),
            std::mem::size_of::<String>()
        );
    }
}
