//! Bit-counting kernels the tests share, compiled with POPCNT / BMI / LZCNT where the CPU has
//! them, and the read-only bit sequence the tests take.

/// Whether this CPU has POPCNT, BMI1/2 and LZCNT (checked once, cached by std).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_bit_instructions() -> bool {
    std::arch::is_x86_feature_detected!("popcnt")
        && std::arch::is_x86_feature_detected!("bmi1")
        && std::arch::is_x86_feature_detected!("bmi2")
        && std::arch::is_x86_feature_detected!("lzcnt")
}

/// Run `$body` (an expression) compiled with POPCNT / BMI / LZCNT when the CPU has them,
/// else the portable build. The body must only call `#[inline(always)]` helpers for the
/// features to reach them.
macro_rules! with_bit_instructions {
    ($ret:ty, $body:block) => {{
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "popcnt,bmi1,bmi2,lzcnt")]
            fn fast(f: impl FnOnce() -> $ret) -> $ret {
                f()
            }
            if $crate::quality::bits::has_bit_instructions() {
                // SAFETY: the CPU has just been checked to support the enabled features.
                unsafe {
                    fast(
                        #[inline(always)]
                        || $body,
                    )
                }
            } else {
                $body
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            $body
        }
    }};
}
pub(crate) use with_bit_instructions;

/// Ones in `words`.
pub fn popcount(words: &[u64]) -> u64 {
    with_bit_instructions!(u64, { words.iter().map(|w| u64::from(w.count_ones())).sum() })
}

/// Ones in `a & b`, word by word.
pub fn and_popcount(a: &[u64], b: &[u64]) -> u64 {
    with_bit_instructions!(u64, {
        a.iter()
            .zip(b)
            .map(|(x, y)| u64::from((x & y).count_ones()))
            .sum()
    })
}

/// Draw `bits` bits of `src` into words, the layout the battery takes (bit i of the stream is
/// bit i % 64 of word i / 64; bits past `bits` are zero). The caller bounds `bits` (the
/// battery's [`MAX_BITS`](super::battery::MAX_BITS)).
pub fn draw(src: &mut dyn crate::mask::MaskSource, bits: u64) -> crate::error::Result<Vec<u64>> {
    let mut words = vec![0u64; bits.div_ceil(64) as usize];
    let v = bitvec::slice::BitSlice::<u64, bitvec::order::Lsb0>::from_slice_mut(&mut words);
    src.fill(&mut v[..bits as usize])?;
    Ok(words)
}

/// A read-only bit sequence: `len` bits, LSB first in `words`; bits past `len` are zero.
#[derive(Debug, Clone, Copy)]
pub struct Bits<'a> {
    pub words: &'a [u64],
    pub len: u64,
}

impl Bits<'_> {
    /// Bit `i` (i < len).
    #[inline]
    pub fn get(&self, i: u64) -> bool {
        self.words[(i / 64) as usize] >> (i % 64) & 1 == 1
    }
}
