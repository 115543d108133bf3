//! An immutable string kept inline when it is short, as names and comments mostly are: parsing
//! a program then allocates nothing per name, and dropping its tree frees nothing per name.

use std::borrow::Borrow;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::ops::Deref;

/// The longest text kept inline (the type is then as large as a `String`).
const INLINE_CAPACITY: usize = 22;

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

    #[inline]
    pub fn as_str(&self) -> &str {
        match &self.0 {
            // SAFETY: the inline bytes are only ever written by `new`, copied whole from a
            // `str`, so they are UTF-8 (validating them on every read cost more than parsing).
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
        assert_eq!(
            std::mem::size_of::<SmallString>(),
            std::mem::size_of::<String>()
        );
    }
}
