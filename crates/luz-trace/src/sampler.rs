//! A small, seeded, reproducible random number generator (PCG32, O'Neill 2014).

/// PCG32 (XSH-RR); each pixel gets its own stream derived from the seed and the pixel
/// index, so images do not depend on thread scheduling.
#[derive(Debug, Clone)]
pub struct Sampler {
    state: u64,
    inc: u64,
}

impl Sampler {
    /// A generator for `seed` and stream `stream` (e.g. the pixel index).
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut s = Sampler {
            state: 0,
            inc: (splitmix(stream ^ 0x9e37_79b9_7f4a_7c15) << 1) | 1,
        };
        s.next_u32();
        s.state = s.state.wrapping_add(splitmix(seed));
        s.next_u32();
        s
    }

    /// The next 32 random bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(MULTIPLIER).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// A uniform float in `[0, 1)`.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * UNIT
    }

    /// The next `n ≤ 8` two-dimensional samples into lanes `0..n` of `a` and `b`: lane
    /// `i` holds what the `i`-th call of [`Sampler::next_2d`] returns, bit for bit, and the
    /// generator ends where those calls leave it (what the other lanes hold is not
    /// specified). With AVX2 the sixteen states are taken at once from the current one by
    /// PCG's jump-ahead (F. B. Brown, "Random number generation with arbitrary strides",
    /// 1994): the state `k` steps on is `aᵏ·s + (1 + a + … + aᵏ⁻¹)·c`, four 64-bit
    /// products to a register.
    ///
    /// # Panics
    /// If `n > 8`.
    #[inline]
    pub(crate) fn fill_2d(&mut self, a: &mut [f32; 8], b: &mut [f32; 8], n: usize) {
        assert!(n <= 8, "at most eight samples");
        #[cfg(target_arch = "x86_64")]
        if crate::accel::simd::avx2() {
            // SAFETY: the CPU has AVX2.
            unsafe { self.fill_2d_avx2(a, b) };
            let (an, gn) = JUMP[2 * n];
            self.state = an
                .wrapping_mul(self.state)
                .wrapping_add(gn.wrapping_mul(self.inc));
            return;
        }
        for i in 0..n {
            (a[i], b[i]) = self.next_2d();
        }
    }

    /// Eight samples' draws from the current state (not stepped) in AVX2 lanes:
    /// [`Sampler::fill_2d`].
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_2d_avx2(&self, a: &mut [f32; 8], b: &mut [f32; 8]) {
        use std::arch::x86_64::*;
        // SAFETY: AVX2 is enabled; unaligned loads of 4-word tables and
        // 8-float stores into the output arrays.
        // SAFETY: AVX2 is enabled; unaligned loads of 4-word tables and 8-float stores into the output arrays.
        unsafe {
            let (s, c) = (
                _mm256_set1_epi64x(self.state as i64),
                _mm256_set1_epi64x(self.inc as i64),
            );
            // x·y modulo 2⁶⁴ in each 64-bit lane, from 32-bit halves.
            let mul = |x: __m256i, y: __m256i| {
                let (x_hi, y_hi) = (_mm256_srli_epi64::<32>(x), _mm256_srli_epi64::<32>(y));
                let cross = _mm256_add_epi64(_mm256_mul_epu32(x_hi, y), _mm256_mul_epu32(x, y_hi));
                _mm256_add_epi64(_mm256_mul_epu32(x, y), _mm256_slli_epi64::<32>(cross))
            };
            // The states of draws 0, 2, 4, 6 by their jumps from `s`; each later register
            // `k` draws on from one before it, `aᵏ·x + (1 + … + aᵏ⁻¹)·c` with one product
            // per lane (five products instead of eight).
            let even = {
                let ld = |f: fn(usize) -> u64| {
                    _mm256_setr_epi64x(f(0) as i64, f(2) as i64, f(4) as i64, f(6) as i64)
                };
                _mm256_add_epi64(mul(s, ld(|k| JUMP[k].0)), mul(c, ld(|k| JUMP[k].1)))
            };
            let on = |x: __m256i, k: usize| {
                let (ak, gk) = JUMP[k];
                _mm256_add_epi64(
                    mul(x, _mm256_set1_epi64x(ak as i64)),
                    _mm256_set1_epi64x(gk.wrapping_mul(self.inc) as i64),
                )
            };
            let (even_hi, odd) = (on(even, 8), on(even, 1));
            let odd_hi = on(even_hi, 1);
            // A state's output's top 24 bits (PCG32 XSH-RR).
            let draws = |old: __m256i| {
                let low = _mm256_set1_epi64x(0xffff_ffff);
                let x = _mm256_and_si256(
                    _mm256_srli_epi64::<27>(_mm256_xor_si256(_mm256_srli_epi64::<18>(old), old)),
                    low,
                );
                let rot = _mm256_srli_epi64::<59>(old);
                let turned = _mm256_or_si256(
                    _mm256_srlv_epi64(x, rot),
                    _mm256_sllv_epi64(x, _mm256_sub_epi64(_mm256_set1_epi64x(32), rot)),
                );
                _mm256_srli_epi64::<8>(_mm256_and_si256(turned, low))
            };
            // Two registers of four 64-bit words into eight floats in order.
            let floats = |lo: __m256i, hi: __m256i| {
                let packed = _mm256_shuffle_ps::<0b10_00_10_00>(
                    _mm256_castsi256_ps(lo),
                    _mm256_castsi256_ps(hi),
                );
                let ordered =
                    _mm256_permute4x64_epi64::<0b11_01_10_00>(_mm256_castps_si256(packed));
                _mm256_mul_ps(_mm256_cvtepi32_ps(ordered), _mm256_set1_ps(UNIT))
            };
            let first = floats(draws(even), draws(even_hi));
            let second = floats(draws(odd), draws(odd_hi));
            _mm256_storeu_ps(a.as_mut_ptr(), first);
            _mm256_storeu_ps(b.as_mut_ptr(), second);
        }
    }

    /// Two uniform floats in `[0, 1)`.
    pub fn next_2d(&mut self) -> (f32, f32) {
        (self.next_f32(), self.next_f32())
    }
}

/// The weight of the lowest of 24 random bits in a float of `[0, 1)`: 2⁻²⁴.
const UNIT: f32 = 1.0 / 16_777_216.0;

/// PCG32's multiplier `a` (O'Neill 2014).
const MULTIPLIER: u64 = 6_364_136_223_846_793_005;

/// `JUMP[k] = (aᵏ, 1 + a + … + aᵏ⁻¹)` modulo 2⁶⁴, `k ≤ 16`: the state `k` steps after `s`
/// with increment `c` is `aᵏ·s + (1 + a + … + aᵏ⁻¹)·c` ([`Sampler::fill_2d`]).
const JUMP: [(u64, u64); 17] = {
    let mut table = [(1u64, 0u64); 17];
    let mut k = 1;
    while k < table.len() {
        let (a, g) = table[k - 1];
        table[k] = (
            a.wrapping_mul(MULTIPLIER),
            g.wrapping_mul(MULTIPLIER).wrapping_add(1),
        );
        k += 1;
    }
    table
};

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_and_stream_repeat() {
        let mut a = Sampler::new(7, 42);
        let mut b = Sampler::new(7, 42);
        for _ in 0..100 {
            assert_eq!(a.next_u32(), b.next_u32());
        }
    }

    #[test]
    fn different_streams_differ() {
        let mut a = Sampler::new(7, 1);
        let mut b = Sampler::new(7, 2);
        let same = (0..64).filter(|_| a.next_u32() == b.next_u32()).count();
        assert!(same < 4);
    }

    proptest::proptest! {
        /// Samples drawn eight at a time ([`Sampler::fill_2d`], by jump-ahead where the
        /// CPU has AVX2) are those of one draw after another, bit for bit, and leave the
        /// generator where the draws would, for runs of 0 to 8 samples.
        #[test]
        fn samples_drawn_at_once_are_the_samples_drawn_one_by_one(
            seed in proptest::prelude::any::<u64>(),
            stream in proptest::prelude::any::<u64>(),
            runs in proptest::collection::vec(0usize..=8, 1..5),
        ) {
            let (mut at_once, mut one_by_one) = (Sampler::new(seed, stream), Sampler::new(seed, stream));
            for n in runs {
                let (mut a, mut b) = ([0.0f32; 8], [0.0f32; 8]);
                at_once.fill_2d(&mut a, &mut b, n);
                for i in 0..n {
                    let (x, y) = one_by_one.next_2d();
                    proptest::prop_assert_eq!((a[i].to_bits(), b[i].to_bits()), (x.to_bits(), y.to_bits()));
                }
            }
            proptest::prop_assert_eq!(at_once.next_u32(), one_by_one.next_u32());
        }
    }

    #[test]
    fn uniform_mean_and_range() {
        let mut s = Sampler::new(1, 0);
        let n = 100_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let x = s.next_f32();
            assert!((0.0..1.0).contains(&x));
            sum += x as f64;
        }
        assert!((sum / n as f64 - 0.5).abs() < 0.005);
    }
}
