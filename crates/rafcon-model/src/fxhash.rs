//! A fast, non-cryptographic hasher (the Firefox/rustc "Fx" hash) for tables keyed by state and port ids:
//! a container's children, the engine's per-container tables. They are looked up several times per state
//! activation, where SipHash's cost showed in profiles.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

#[derive(Default, Clone, Copy)]
pub struct FxHasher {
    hash: u64,
}

const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

impl FxHasher {
    #[inline]
    fn add(&mut self, word: u64) {
        self.hash = (self.hash.rotate_left(5) ^ word).wrapping_mul(SEED);
    }
}

impl Hasher for FxHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            let mut w = [0u8; 8];
            w.copy_from_slice(c);
            self.add(u64::from_le_bytes(w));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut w = [0u8; 8];
            w[..rest.len()].copy_from_slice(rest);
            self.add(u64::from_le_bytes(w));
        }
    }

    #[inline]
    fn write_u8(&mut self, i: u8) {
        self.add(i as u64);
    }

    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.add(i);
    }

    #[inline]
    fn write_i64(&mut self, i: i64) {
        self.add(i as u64);
    }

    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }

    #[inline]
    fn finish(&self) -> u64 {
        // The multiply of `add` only carries low bits upwards: ids that differ in their last letters (the
        // high bytes of a word) would share the low bits hash tables index by, and collide by the thousand.
        // A final mix spreads the high bits down.
        let h = self.hash ^ (self.hash >> 32);
        let h = h.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        h ^ (h >> 29)
    }
}

pub type FxBuildHasher = BuildHasherDefault<FxHasher>;
pub type FxHashMap<K, V> = HashMap<K, V, FxBuildHasher>;

#[cfg(test)]
mod tests {
    use super::*;
    use std::hash::BuildHasher;

    #[test]
    fn ids_differing_only_in_their_last_letter_spread_over_the_low_bits() {
        // Generated ids count up in their last letters, like the bench workloads' AAAAAB, AAAAAC, …
        let build = FxBuildHasher::default();
        let mut buckets = std::collections::HashSet::new();
        let letter = |n: u32| char::from(b'A' + (n % 26) as u8);
        for i in 0..26 * 26 * 26 {
            let id = format!("AAA{}{}{}", letter(i / 676), letter(i / 26), letter(i));
            buckets.insert(build.hash_one(id.as_str()) & 4095);
        }
        // Random hashes would hit about 4040 of the 4096 buckets.
        assert!(buckets.len() > 3900, "17,576 distinct ids hit only {} of 4096 buckets", buckets.len());
    }
}
