//! Fixed weights summed over pairs of voxel runs, sixteen pairs at a time.
//!
//! A kernel at a voxel corner k reads, for every row of its pairs, a *plus* run of voxels
//! going up in memory from `p0` and its mirror, a *minus* run going down from `m0`
//! (voxel `k + d` and voxel `k − 1 − d`, crate::kernel). With `s = (f₊ − lo) + (f₋ − lo)`
//! and `d = f₊ − f₋` for each pair, output `o` is `Σ w_o · s` for the first `EVEN` outputs
//! and `Σ w_o · d` for the rest.
//!
//! **Lanes.** Each row is cut into chunks of eight pairs, and consecutive chunks are
//! paired into groups of [`LANES`] = 16 lanes (rows are short: a blob of radius 10 has
//! rows of 7 pairs on average, so sixteen-pair chunks would leave most lanes empty). The
//! weights of a group are stored output by output, sixteen `f32` each, zero in unused
//! lanes. Each lane keeps its own `f32` sum per output, added with one fused multiply-add
//! per pair, and the sixteen lane sums are added at the end, in `f64` and in lane order.
//! The three levels of [`SimdLevel`] do exactly these operations — AVX-512 one group per
//! register, AVX2 the groups' first and second chunks in two passes, scalar one lane at a
//! time — so their sums are bit-identical, and `LUZ_SIMD` changes only the speed.
//!
//! **Precision.** Values enter as `f32` after subtracting the field's background `lo`
//! (so a field like 10000 + ε keeps its ε), and each lane adds a few dozen products: the
//! sums carry a relative error near 10⁻⁶, far below what a vertex position (10⁻⁴ voxel) or a
//! normal (10⁻³ degree) can show.

use crate::kernel::Row;
use crate::simd::SimdLevel;

/// Pairs per chunk, the lanes of one AVX-512 register of `f32`.
pub(crate) const LANES: usize = 16;

/// A voxel value the lanes can load: `f32` gray levels or `u8` (0/1) indicators.
pub(crate) trait LaneValue: Copy + Send + Sync {
    /// The value as `f32` (exact for both types).
    fn to_f32(self) -> f32;

    /// Sixteen values from `ptr`, lane i from `ptr + i`, zero where `mask` bit i is clear;
    /// lanes with a clear bit are not read.
    ///
    /// # Safety
    /// The CPU has AVX-512 F, BW and VL, and `ptr + i` is readable for every set bit i.
    #[cfg(target_arch = "x86_64")]
    unsafe fn load16(ptr: *const Self, mask: u16) -> std::arch::x86_64::__m512;

    /// Eight values from `ptr`, lane i from `ptr + i` for `from ≤ i < to`, zero elsewhere;
    /// other lanes are not read.
    ///
    /// # Safety
    /// The CPU has AVX2, and `ptr + i` is readable for `from ≤ i < to`.
    #[cfg(target_arch = "x86_64")]
    unsafe fn load8(ptr: *const Self, from: usize, to: usize) -> std::arch::x86_64::__m256;
}

impl LaneValue for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn load16(ptr: *const f32, mask: u16) -> std::arch::x86_64::__m512 {
        // SAFETY: masked-off lanes are not read; the caller vouches for the others.
        unsafe { std::arch::x86_64::_mm512_maskz_loadu_ps(mask, ptr) }
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn load8(ptr: *const f32, from: usize, to: usize) -> std::arch::x86_64::__m256 {
        use std::arch::x86_64::{_mm256_maskload_ps, _mm256_setr_epi32};
        let lane = |i: i32| {
            if (from as i32..to as i32).contains(&i) {
                -1
            } else {
                0
            }
        };
        // SAFETY: the caller's CPU has AVX2; masked-off lanes are not read, and the caller
        // vouches for the others.
        unsafe {
            let mask = _mm256_setr_epi32(
                lane(0),
                lane(1),
                lane(2),
                lane(3),
                lane(4),
                lane(5),
                lane(6),
                lane(7),
            );
            _mm256_maskload_ps(ptr, mask)
        }
    }
}

impl LaneValue for u8 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self)
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn load16(ptr: *const u8, mask: u16) -> std::arch::x86_64::__m512 {
        use std::arch::x86_64::{_mm_maskz_loadu_epi8, _mm512_cvtepi32_ps, _mm512_cvtepu8_epi32};
        // SAFETY: the caller's CPU has AVX-512 BW and VL; masked-off lanes are not read,
        // and the caller vouches for the others.
        unsafe {
            let bytes = _mm_maskz_loadu_epi8(mask, ptr.cast());
            _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(bytes))
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn load8(ptr: *const u8, from: usize, to: usize) -> std::arch::x86_64::__m256 {
        use std::arch::x86_64::{_mm_loadl_epi64, _mm256_cvtepi32_ps, _mm256_cvtepu8_epi32};
        let mut bytes = [0u8; 16];
        for (i, b) in bytes.iter_mut().enumerate().take(to).skip(from) {
            // SAFETY: the caller vouches for lanes from..to.
            *b = unsafe { *ptr.wrapping_add(i) };
        }
        // SAFETY: the caller's CPU has AVX2; `bytes` holds sixteen bytes and the load
        // reads the first eight.
        unsafe {
            let v = _mm_loadl_epi64(bytes.as_ptr().cast());
            _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(v))
        }
    }
}

/// The rows' offsets in one volume and the extremes of their runs ([`LaneKernel::runs`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Runs {
    offsets: Vec<isize>,
    /// The smallest offset.
    first: isize,
    /// The largest offset + row length (one past the last plus voxel).
    end: isize,
}

/// Eight pairs of one row, at most: pairs `t0 .. t0 + valid` of row `row`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Chunk {
    row: usize,
    t0: usize,
    valid: usize,
}

/// `N` outputs over the pairs of a kernel's rows (module docs).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LaneKernel<const N: usize, const EVEN: usize> {
    /// Row lengths (for the bounds check).
    lengths: Vec<usize>,
    /// The chunks in order; chunks `2g` and `2g + 1` fill lanes 0–7 and 8–15 of group g
    /// (an odd count ends with an empty chunk).
    chunks: Vec<Chunk>,
    /// Per group, output by output, sixteen weights (zero in unused lanes).
    weights: Vec<f32>,
}

/// Pairs per chunk: half a group of [`LANES`].
const HALF: usize = LANES / 2;

impl<const N: usize, const EVEN: usize> LaneKernel<N, EVEN> {
    /// The kernel of `rows`, pair `j` (row.start + t) weighted by `weight(j)`; the first
    /// `EVEN` outputs multiply the pair sum, the others the pair difference.
    pub(crate) fn new(rows: &[Row], weight: impl Fn(usize) -> [f64; N]) -> Self {
        let mut chunks = Vec::new();
        for (r, row) in rows.iter().enumerate() {
            for t0 in (0..row.len).step_by(HALF) {
                chunks.push(Chunk {
                    row: r,
                    t0,
                    valid: (row.len - t0).min(HALF),
                });
            }
        }
        if chunks.len() % 2 == 1 {
            chunks.push(Chunk {
                row: 0,
                t0: 0,
                valid: 0,
            });
        }
        let mut weights = vec![0.0f32; chunks.len() / 2 * N * LANES];
        for (c, chunk) in chunks.iter().enumerate() {
            let (group, half) = (c / 2, c % 2);
            for t in 0..chunk.valid {
                let w = weight(rows[chunk.row].start + chunk.t0 + t);
                for (o, wo) in w.iter().enumerate() {
                    weights[group * N * LANES + o * LANES + half * HALF + t] = *wo as f32;
                }
            }
        }
        LaneKernel {
            lengths: rows.iter().map(|r| r.len).collect(),
            chunks,
            weights,
        }
    }

    /// The rows' linear `offsets` in one volume (row r's plus run at corner k starts at
    /// `k + offsets[r]`, its minus run ends at `k − 1 − offsets[r]`), with the extremes of
    /// all runs, so that checking a corner's runs costs four comparisons instead of a pass
    /// over the rows. Panics unless there is one offset per row.
    pub(crate) fn runs(&self, offsets: Vec<isize>) -> Runs {
        assert_eq!(offsets.len(), self.lengths.len(), "one offset per row");
        let ends = || {
            offsets
                .iter()
                .zip(&self.lengths)
                .map(|(&o, &n)| o + n as isize)
        };
        Runs {
            first: offsets.iter().copied().min().unwrap_or(0),
            end: ends().max().unwrap_or(0),
            offsets,
        }
    }

    /// The `N` sums at one corner: row r's plus run starts at `data[plus + offsets[r]]`
    /// going up, its minus run at `data[minus − offsets[r]]` going down (`runs`). Panics
    /// unless every run lies inside `data` ([`Self::runs_inside`]).
    pub(crate) fn sums<T: LaneValue>(
        &self,
        level: SimdLevel,
        data: &[T],
        lo: f32,
        plus: isize,
        minus: isize,
        runs: &Runs,
    ) -> [f64; N] {
        assert!(Self::runs_inside(data.len(), plus, minus, runs));
        let offsets = &runs.offsets[..];
        let lanes = match level {
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx512 => {
                // SAFETY: `level` comes from `SimdLevel`, which offers AVX-512 only where
                // the CPU has it; the runs lie inside `data` (asserted above).
                unsafe { self.lanes_avx512(data, lo, plus, minus, offsets) }
            }
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx2 => {
                // SAFETY: as above, for AVX2 and FMA.
                unsafe { self.lanes_avx2(data, lo, plus, minus, offsets) }
            }
            _ => self.lanes_scalar(data, lo, plus, minus, offsets),
        };
        reduce(&lanes)
    }

    /// Whether every plus and minus run lies inside `0..len`: the plus runs span
    /// `plus + first .. plus + end`, the minus runs `minus + 1 − end ..= minus − first`.
    pub(crate) fn runs_inside(len: usize, plus: isize, minus: isize, runs: &Runs) -> bool {
        let len = len as isize;
        plus + runs.first >= 0
            && plus + runs.end <= len
            && minus + 1 - runs.end >= 0
            && minus - runs.first < len
    }

    /// Where chunk `c`'s plus run starts and its minus run ends (the highest voxel).
    #[inline(always)]
    fn ends(&self, c: &Chunk, plus: isize, minus: isize, offsets: &[isize]) -> (isize, isize) {
        let off = offsets[c.row] + c.t0 as isize;
        (plus + off, minus - off)
    }

    /// The lane sums, one lane at a time.
    fn lanes_scalar<T: LaneValue>(
        &self,
        data: &[T],
        lo: f32,
        plus: isize,
        minus: isize,
        offsets: &[isize],
    ) -> [[f32; LANES]; N] {
        let mut acc = [[0.0f32; LANES]; N];
        for (g, pair) in self.chunks.chunks_exact(2).enumerate() {
            let w = &self.weights[g * N * LANES..][..N * LANES];
            for lane in 0..LANES {
                let c = &pair[lane / HALF];
                let t = lane % HALF;
                let (fp, fm) = if t < c.valid {
                    let (p0, m0) = self.ends(c, plus, minus, offsets);
                    let t = t as isize;
                    (
                        data[(p0 + t) as usize].to_f32() - lo,
                        data[(m0 - t) as usize].to_f32() - lo,
                    )
                } else {
                    (0.0, 0.0)
                };
                let (s, d) = (fp + fm, fp - fm);
                for (o, acc) in acc.iter_mut().enumerate() {
                    let x = if o < EVEN { s } else { d };
                    acc[lane] = w[o * LANES + lane].mul_add(x, acc[lane]);
                }
            }
        }
        acc
    }

    /// The lane sums, one group of two chunks per AVX-512 register.
    ///
    /// # Safety
    /// The CPU has AVX-512 F, BW and VL; every run lies inside `data`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512bw,avx512vl")]
    unsafe fn lanes_avx512<T: LaneValue>(
        &self,
        data: &[T],
        lo: f32,
        plus: isize,
        minus: isize,
        offsets: &[isize],
    ) -> [[f32; LANES]; N] {
        use std::arch::x86_64::{
            __m256, __m512, _mm256_castps_pd, _mm256_permutevar8x32_ps, _mm256_setr_epi32,
            _mm512_add_ps, _mm512_castpd_ps, _mm512_castps_pd, _mm512_castps256_ps512,
            _mm512_castps512_ps256, _mm512_fmadd_ps, _mm512_insertf64x4, _mm512_loadu_ps,
            _mm512_maskz_sub_ps, _mm512_set1_ps, _mm512_setzero_ps, _mm512_storeu_ps,
            _mm512_sub_ps,
        };
        let base = data.as_ptr();
        let lo = _mm512_set1_ps(lo);
        let reverse = _mm256_setr_epi32(7, 6, 5, 4, 3, 2, 1, 0);
        let join = |a: __m256, b: __m256| -> __m512 {
            _mm512_castpd_ps(_mm512_insertf64x4::<1>(
                _mm512_castps_pd(_mm512_castps256_ps512(a)),
                _mm256_castps_pd(b),
            ))
        };
        // Chunk c's plus lanes and its minus lanes (reversed), zero past `valid`.
        let load = |c: &Chunk| -> (__m256, __m256) {
            let (p0, m0) = self.ends(c, plus, minus, offsets);
            let up = ((1u32 << c.valid) - 1) as u16;
            let down = (up << (HALF - c.valid)) & 0xff;
            // SAFETY: lane t < valid reads data[p0 + t] and data[m0 − t], inside `data`
            // by the caller's contract; other lanes are masked off and their addresses,
            // formed with wrapping arithmetic, are never read.
            unsafe {
                let fp = _mm512_castps512_ps256(T::load16(base.wrapping_offset(p0), up));
                let fm = _mm512_castps512_ps256(T::load16(base.wrapping_offset(m0 - 7), down));
                (fp, _mm256_permutevar8x32_ps(fm, reverse))
            }
        };
        let mut acc: [__m512; N] = [_mm512_setzero_ps(); N];
        for (g, pair) in self.chunks.chunks_exact(2).enumerate() {
            let ((pa, ma), (pb, mb)) = (load(&pair[0]), load(&pair[1]));
            let mask =
                (((1u32 << pair[0].valid) - 1) | (((1u32 << pair[1].valid) - 1) << HALF)) as u16;
            let fp = _mm512_maskz_sub_ps(mask, join(pa, pb), lo);
            let fm = _mm512_maskz_sub_ps(mask, join(ma, mb), lo);
            let (s, d) = (_mm512_add_ps(fp, fm), _mm512_sub_ps(fp, fm));
            let w = self.weights[g * N * LANES..][..N * LANES].as_ptr();
            for (o, acc) in acc.iter_mut().enumerate() {
                let x = if o < EVEN { s } else { d };
                // SAFETY: the group holds N × 16 weights; this reads the o-th sixteen.
                *acc = _mm512_fmadd_ps(unsafe { _mm512_loadu_ps(w.add(o * LANES)) }, x, *acc);
            }
        }
        let mut out = [[0.0f32; LANES]; N];
        for (o, acc) in acc.iter().enumerate() {
            // SAFETY: each row of `out` holds sixteen f32.
            unsafe { _mm512_storeu_ps(out[o].as_mut_ptr(), *acc) };
        }
        out
    }

    /// The lane sums in AVX2 registers: the first chunk of every group in one pass, the
    /// second in another.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA; every run lies inside `data`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn lanes_avx2<T: LaneValue>(
        &self,
        data: &[T],
        lo: f32,
        plus: isize,
        minus: isize,
        offsets: &[isize],
    ) -> [[f32; LANES]; N] {
        use std::arch::x86_64::{
            __m256, _mm256_add_ps, _mm256_and_ps, _mm256_castsi256_ps, _mm256_cmpgt_epi32,
            _mm256_fmadd_ps, _mm256_loadu_ps, _mm256_permutevar8x32_ps, _mm256_set1_epi32,
            _mm256_set1_ps, _mm256_setr_epi32, _mm256_setzero_ps, _mm256_storeu_ps, _mm256_sub_ps,
        };
        let base = data.as_ptr();
        let lo = _mm256_set1_ps(lo);
        let reverse = _mm256_setr_epi32(7, 6, 5, 4, 3, 2, 1, 0);
        let lane_index = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let mut out = [[0.0f32; LANES]; N];
        for half in 0..2 {
            let mut acc: [__m256; N] = [_mm256_setzero_ps(); N];
            for (g, pair) in self.chunks.chunks_exact(2).enumerate() {
                let c = &pair[half];
                let (p0, m0) = self.ends(c, plus, minus, offsets);
                let keep = _mm256_castsi256_ps(_mm256_cmpgt_epi32(
                    _mm256_set1_epi32(c.valid as i32),
                    lane_index,
                ));
                // SAFETY: lane t < valid reads data[p0 + t] and, reversed, data[m0 − t]:
                // inside `data` by the caller's contract. Other lanes are not read.
                let (fp, fm) = unsafe {
                    (
                        T::load8(base.wrapping_offset(p0), 0, c.valid),
                        T::load8(base.wrapping_offset(m0 - 7), HALF - c.valid, HALF),
                    )
                };
                let fm = _mm256_permutevar8x32_ps(fm, reverse);
                let fp = _mm256_and_ps(_mm256_sub_ps(fp, lo), keep);
                let fm = _mm256_and_ps(_mm256_sub_ps(fm, lo), keep);
                let (s, d) = (_mm256_add_ps(fp, fm), _mm256_sub_ps(fp, fm));
                let w = self.weights[g * N * LANES..][..N * LANES].as_ptr();
                for (o, acc) in acc.iter_mut().enumerate() {
                    let x = if o < EVEN { s } else { d };
                    // SAFETY: the group holds N × 16 weights; this reads eight of the
                    // o-th sixteen.
                    let wo = unsafe { _mm256_loadu_ps(w.add(o * LANES + HALF * half)) };
                    *acc = _mm256_fmadd_ps(wo, x, *acc);
                }
            }
            for (o, acc) in acc.iter().enumerate() {
                // SAFETY: writes lanes 8·half..8·half + 8 of the sixteen of `out[o]`.
                unsafe { _mm256_storeu_ps(out[o].as_mut_ptr().add(HALF * half), *acc) };
            }
        }
        out
    }
}

/// The sum of each output's sixteen lanes, in `f64` and in lane order.
fn reduce<const N: usize>(lanes: &[[f32; LANES]; N]) -> [f64; N] {
    lanes.map(|l| l.iter().map(|&x| f64::from(x)).sum())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Rows of the given lengths over a flat array, with arbitrary weights.
    fn kernel(lengths: &[usize]) -> (LaneKernel<3, 1>, Vec<Row>) {
        let mut rows = Vec::new();
        let mut start = 0;
        for (i, &len) in lengths.iter().enumerate() {
            rows.push(Row {
                dy: i as i32,
                dz: 0,
                x0: 0,
                len,
                start,
            });
            start += len;
        }
        let k = LaneKernel::new(&rows, |j| {
            let x = j as f64;
            [1.0 / (1.0 + x), (0.3 * x).sin(), 0.01 * x - 0.2]
        });
        (k, rows)
    }

    proptest! {
        #[test]
        fn every_level_gives_the_same_bits_and_the_plain_sums(
            lengths in proptest::collection::vec(1usize..40, 1..6),
            values in proptest::collection::vec(-3.0f32..3.0, 800),
            lo in -1.0f32..1.0,
        ) {
            let (k, rows) = kernel(&lengths);
            let data: Vec<f32> = values;
            let bytes: Vec<u8> = data.iter().map(|v| u8::from(*v > 0.0)).collect();
            // Plus runs from 400 upwards, minus runs from 399 downwards, rows 40 apart.
            let runs = k.runs((0..rows.len()).map(|i| 40 * i as isize).collect());
            let (plus, minus) = (400isize, 399isize);
            prop_assert!(LaneKernel::<3, 1>::runs_inside(data.len(), plus, minus, &runs));
            let reference = k.sums(SimdLevel::Scalar, &data, lo, plus, minus, &runs);
            let ref_bytes = k.sums(SimdLevel::Scalar, &bytes, 0.0, plus, minus, &runs);
            for level in SimdLevel::available() {
                let s = k.sums(level, &data, lo, plus, minus, &runs);
                prop_assert_eq!(s.map(f64::to_bits), reference.map(f64::to_bits), "{:?}", level);
                let b = k.sums(level, &bytes, 0.0, plus, minus, &runs);
                prop_assert_eq!(b.map(f64::to_bits), ref_bytes.map(f64::to_bits), "{:?}", level);
            }
            // Against the plain double-precision sums.
            let mut plain = [0.0f64; 3];
            for (r, row) in rows.iter().enumerate() {
                for t in 0..row.len {
                    let j = row.start + t;
                    let (p, m) = (400 + 40 * r + t, 399 - 40 * r - t);
                    let (fp, fm) = (f64::from(data[p]) - f64::from(lo), f64::from(data[m]) - f64::from(lo));
                    let x = j as f64;
                    let w = [1.0 / (1.0 + x), (0.3 * x).sin(), 0.01 * x - 0.2];
                    plain[0] += w[0] * (fp + fm);
                    plain[1] += w[1] * (fp - fm);
                    plain[2] += w[2] * (fp - fm);
                }
            }
            for o in 0..3 {
                prop_assert!((reference[o] - plain[o]).abs() < 1e-4 * (1.0 + plain[o].abs()), "{} {}", reference[o], plain[o]);
            }
        }
    }

    #[test]
    fn runs_outside_the_data_are_found() {
        let (k, _) = kernel(&[5, 17]);
        let runs = k.runs(vec![0, 3]);
        let inside = |len, plus, minus| LaneKernel::<3, 1>::runs_inside(len, plus, minus, &runs);
        assert!(inside(40, 20, 19));
        assert!(!inside(39, 20, 19)); // the plus run of 17 at offset 3 ends at 40
        assert!(!inside(40, 20, 18)); // the minus run of 17 at offset 3 starts below 0
        assert!(!inside(40, -1, 30)); // the plus run at offset 0 starts below 0
        assert!(inside(40, 20, 39));
        assert!(!inside(40, 20, 40)); // the minus run at offset 0 ends past the data
        // The plain per-row rule agrees on every corner of a small array.
        for plus in -2..45 {
            for minus in -2..45 {
                let rows = [(0isize, 5isize), (3, 17)];
                let plain = rows.iter().all(|&(o, n)| {
                    plus + o >= 0 && plus + o + n <= 40 && minus - o < 40 && minus - o + 1 - n >= 0
                });
                assert_eq!(inside(40, plus, minus), plain, "{plus} {minus}");
            }
        }
    }
}
