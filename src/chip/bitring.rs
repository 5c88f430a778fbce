//! Bit queues over `u64` words: the coprocessor's FIFO ring and its look-ahead buffer hold
//! bits at global bit positions; a ring is indexed modulo its length (a power of two of words,
//! `mask` = words − 1), a linear buffer uses `mask = usize::MAX`. Bit k of a queue is bit
//! k mod 64 of word ⌊k/64⌋ (least significant first), as in `.psmask` traces.

#[inline]
pub(super) fn low_mask(len: u32) -> u64 {
    if len >= 64 { u64::MAX } else { (1u64 << len) - 1 }
}

/// Read `len` (1..=64) bits at bit `pos`.
#[inline]
pub(super) fn get_bits(words: &[u64], mask: usize, pos: u64, len: u32) -> u64 {
    let w = (pos / 64) as usize;
    let off = (pos % 64) as u32;
    let mut v = words[w & mask] >> off;
    if off != 0 && off + len > 64 {
        v |= words[(w + 1) & mask] << (64 - off);
    }
    v & low_mask(len)
}

/// Write the low `len` (1..=64) bits of `v` at bit `pos`, leaving other bits unchanged.
#[inline]
fn put_bits(words: &mut [u64], mask: usize, pos: u64, len: u32, v: u64) {
    let w = (pos / 64) as usize;
    let off = (pos % 64) as u32;
    let m = low_mask(len);
    let v = v & m;
    let i = w & mask;
    words[i] = (words[i] & !(m << off)) | (v << off);
    if off != 0 && off + len > 64 {
        let j = (w + 1) & mask;
        let hi = off + len - 64;
        words[j] = (words[j] & !low_mask(hi)) | (v >> (64 - off));
    }
}

/// Copy `n` bits from `src` at `sp` to `dst` at `dp`.
#[inline]
pub(super) fn copy_bits(src: &[u64], smask: usize, sp: u64, dst: &mut [u64], dmask: usize, dp: u64, n: u64) {
    let mut done = 0u64;
    // Fast path: both sides word-aligned.
    if sp.is_multiple_of(64) && dp.is_multiple_of(64) {
        while n - done >= 64 {
            let s = ((sp + done) / 64) as usize & smask;
            let d = ((dp + done) / 64) as usize & dmask;
            dst[d] = src[s];
            done += 64;
        }
    }
    while done < n {
        let len = (n - done).min(64) as u32;
        let v = get_bits(src, smask, sp + done, len);
        put_bits(dst, dmask, dp + done, len, v);
        done += len as u64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// copy_bits between a ring and a linear buffer agrees with a bit-by-bit copy at every
    /// offset and length, across the ring's wrap.
    #[test]
    fn copy_bits_matches_bitwise_copy() {
        let mut x = 0x1234_5678_9abc_def0u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let src: Vec<u64> = (0..8).map(|_| next()).collect();
        let bit = |w: &[u64], mask: usize, k: u64| (w[(k / 64) as usize & mask] >> (k % 64)) & 1;
        for sp in [0u64, 1, 63, 64, 100, 333, 500] {
            for dp in [0u64, 5, 64, 127, 200] {
                for n in [0u64, 1, 7, 63, 64, 65, 130, 200] {
                    let mut dst = vec![0u64; 8];
                    for w in dst.iter_mut() {
                        *w = next();
                    }
                    let before = dst.clone();
                    copy_bits(&src, 7, sp, &mut dst, usize::MAX, dp, n);
                    for k in 0..(dst.len() as u64 * 64) {
                        let want = if k >= dp && k < dp + n {
                            bit(&src, 7, sp + (k - dp))
                        } else {
                            bit(&before, usize::MAX, k)
                        };
                        assert_eq!(bit(&dst, usize::MAX, k), want, "sp {sp} dp {dp} n {n} k {k}");
                    }
                }
            }
        }
    }
}
