//! Maps and sets keyed by names (states, skills, parameters), with a fast hasher: the checker
//! looks names up several times per statement, the names are short and come from the program
//! being checked, so the default hasher's resistance to adversarial keys buys nothing here.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// FNV-1a, 64 bits.
#[derive(Clone, Copy)]
pub struct NameHasher(u64);

impl Default for NameHasher {
    fn default() -> NameHasher {
        NameHasher(0xcbf2_9ce4_8422_2325)
    }
}

impl Hasher for NameHasher {
    fn write(&mut self, bytes: &[u8]) {
        for byte in bytes {
            self.0 = (self.0 ^ u64::from(*byte)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

pub type NameMap<K, V> = HashMap<K, V, BuildHasherDefault<NameHasher>>;
pub type NameSet<K> = HashSet<K, BuildHasherDefault<NameHasher>>;
