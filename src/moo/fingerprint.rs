//! Fingerprints of decision vectors, for telling duplicates apart cheaply.

use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};

/// Whether two vectors are equal bit for bit.
pub(crate) fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// A 64-bit fingerprint of a decision vector's bit pattern (-0 counts as 0), for duplicate
/// detection without allocating. Two different vectors share a fingerprint with probability
/// about 2^-64; the only effect would be one needless re-mutation.
pub(crate) fn key(x: &[f64]) -> u64 {
    let mut h = 0x9e37_79b9_7f4a_7c15_u64;
    for v in x {
        h = (h.rotate_left(5) ^ (v + 0.0).to_bits()).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    // SplitMix64's finalizer: spreads every input bit over the whole word.
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^ (h >> 31)
}

/// Fingerprints of the decision vectors seen so far in a generation. They are already well
/// mixed, so the set uses them as their own hash.
pub(crate) type KeySet = HashSet<u64, BuildHasherDefault<PassThrough>>;

/// The hasher of [`KeySet`]: passes a fingerprint through unchanged.
#[derive(Default)]
pub(crate) struct PassThrough(u64);

impl Hasher for PassThrough {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8) | u64::from(b);
        }
    }

    fn write_u64(&mut self, word: u64) {
        self.0 = word;
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_vectors_share_a_key_and_neighbours_do_not() {
        assert_eq!(key(&[0.0, 1.0]), key(&[-0.0, 1.0]));
        assert_ne!(key(&[0.0, 1.0]), key(&[1.0, 0.0]));
        assert_ne!(key(&[0.5]), key(&[0.5f64.next_up()]));
        assert!(same_bits(&[1.0, 2.0], &[1.0, 2.0]) && !same_bits(&[1.0], &[1.0, 2.0]));
    }
}
