//! Maps and sets keyed by names (states, skills, parameters), with a fast hasher: the checker
//! looks names up several times per statement, the names are short and come from the program
//! being checked, so the default hasher's resistance to adversarial keys buys nothing here.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// A multiply–rotate hash over 8 bytes at a time (the one rustc uses for its own tables): a
/// name of a dozen bytes is two steps, where a byte-at-a-time hash takes twelve.
#[derive(Clone, Copy, Default)]
pub struct NameHasher(u64);

/// An odd constant with well-spread bits: the multiplication mixes each word into the high
/// bits, which the tables' control bytes read.
const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

impl NameHasher {
    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(SEED);
    }
}

/// The first `N` bytes of `bytes` (which has at least `N`).
fn leading<const N: usize>(bytes: &[u8]) -> [u8; N] {
    let mut word = [0; N];
    word.copy_from_slice(&bytes[..N]);
    word
}

impl Hasher for NameHasher {
    fn write(&mut self, bytes: &[u8]) {
        let mut rest = bytes;
        while rest.len() >= 8 {
            self.add(u64::from_le_bytes(leading(rest)));
            rest = &rest[8..];
        }
        if rest.len() >= 4 {
            self.add(u64::from(u32::from_le_bytes(leading(rest))));
            rest = &rest[4..];
        }
        if rest.len() >= 2 {
            self.add(u64::from(u16::from_le_bytes(leading(rest))));
            rest = &rest[2..];
        }
        if let Some(byte) = rest.first() {
            self.add(u64::from(*byte));
        }
    }
    fn write_u8(&mut self, byte: u8) {
        self.add(u64::from(byte));
    }
    fn write_usize(&mut self, value: usize) {
        self.add(value as u64);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

pub type NameMap<K, V> = HashMap<K, V, BuildHasherDefault<NameHasher>>;
pub type NameSet<K> = HashSet<K, BuildHasherDefault<NameHasher>>;
