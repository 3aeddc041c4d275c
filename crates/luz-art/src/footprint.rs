//! A footprint table of the blob's X-ray transform p(s) (theory §2), tabulated in s² so the
//! projector needs no square root or Bessel evaluation per blob.

use crate::error::ArtError;
use luz_blob::Blob;

/// Intervals of the f32 table of the projector kernels ([`PixelFootprint`]): 4096 pairs of
/// 8 bytes (32 KB, first-level cache); its error, measured at construction
/// ([`Footprint::pixel_error`]), is about 5e-7 of p(0), the f32 rounding of the weights.
pub const PAIR_INTERVALS: usize = 4096;

/// Slots of the f32 table: the 4096 pairs and the zero pair, padded with zero pairs to a
/// power of two so that the kernels' index, masked by `PAIR_SLOTS − 1` (which changes
/// nothing: it is at most 4096), needs no bounds check. Only the first 4097 slots are ever
/// read, so the cache footprint stays 32 KB.
const PAIR_SLOTS: usize = 2 * PAIR_INTERVALS;

/// Largest number of table intervals.
pub const MAX_INTERVALS: usize = 1 << 22;

/// p(s) = (a/I_m(α)) √(2π/α) w^(m+½) I_(m+½)(αw) tabulated at equal steps of s² over
/// [0, a²] and interpolated linearly; the largest interpolation error, measured against
/// [`Blob::xray`] at the midpoints and quarter points of every interval at construction,
/// is [`Footprint::max_error`] (about 1e-7 of p(0) for 4096 intervals with the SMAN blob).
#[derive(Debug, Clone)]
pub struct Footprint {
    a2: f64,
    inv_h: f64,
    values: Vec<f64>,
    /// (p at the interval's start, slope per interval) in f32, one pair per interval and
    /// a final (0, 0) pair for s² ≥ a², padded with (0, 0) to [`PAIR_SLOTS`]: the
    /// projector kernels' table.
    pairs: Box<[[f32; 2]; PAIR_SLOTS]>,
    max_error: f64,
    pixel_error: f64,
    peak: f64,
}

impl Footprint {
    /// The table of `blob`'s X-ray transform with `intervals` (2..=2²²) pieces.
    pub fn new(blob: &Blob, intervals: usize) -> Result<Self, ArtError> {
        if !(2..=MAX_INTERVALS).contains(&intervals) {
            return Err(ArtError::BadParameter {
                name: "footprint intervals",
                value: intervals.to_string(),
                rule: "must be in 2..=4194304",
            });
        }
        let a2 = blob.a() * blob.a();
        let h = a2 / intervals as f64;
        let mut values: Vec<f64> = (0..=intervals)
            .map(|i| blob.xray((i as f64 * h).min(a2).sqrt()))
            .collect();
        // p(a) = 0 exactly: the blob has compact support.
        values[intervals] = 0.0;
        values.push(0.0);
        let pair_h = a2 / PAIR_INTERVALS as f64;
        let node = |i: usize| {
            if i >= PAIR_INTERVALS {
                0.0
            } else {
                blob.xray((i as f64 * pair_h).sqrt())
            }
        };
        let mut pairs = Box::new([[0.0f32; 2]; PAIR_SLOTS]);
        for (i, pair) in pairs.iter_mut().enumerate().take(PAIR_INTERVALS + 1) {
            let (v0, v1) = (node(i), node(i + 1));
            *pair = [v0 as f32, (v1 - v0) as f32];
        }
        let mut table = Footprint {
            a2,
            inv_h: 1.0 / h,
            values,
            pairs,
            max_error: 0.0,
            pixel_error: 0.0,
            peak: blob.xray(0.0),
        };
        let mut err = 0.0f64;
        for i in 0..intervals {
            for f in [0.25, 0.5, 0.75] {
                let s2 = (i as f64 + f) * h;
                err = err.max((table.value_s2(s2) - blob.xray(s2.sqrt())).abs());
            }
        }
        table.max_error = err;
        let fp = table.in_pixels(1.0);
        let mut err = 0.0f64;
        for i in 0..PAIR_INTERVALS {
            for f in [0.25, 0.5, 0.75] {
                let s2 = (i as f64 + f) * pair_h;
                err = err.max((f64::from(fp.weight(s2 as f32)) - blob.xray(s2.sqrt())).abs());
            }
        }
        table.pixel_error = err;
        Ok(table)
    }

    /// p at squared distance `s2` from the blob centre (0 for s2 ≥ a²).
    #[inline]
    pub fn value_s2(&self, s2: f64) -> f64 {
        if s2.is_nan() || s2 >= self.a2 {
            return 0.0;
        }
        let t = s2 * self.inv_h;
        let i = t as usize;
        let f = t - i as f64;
        let v0 = self.values[i];
        v0 + f * (self.values[i + 1] - v0)
    }

    /// The table for detector coordinates: weights as a function of the squared distance
    /// in pixels of edge `pixel`, in f32 (see [`PixelFootprint`]).
    pub fn in_pixels(&self, pixel: f64) -> PixelFootprint<'_> {
        PixelFootprint {
            pairs: &self.pairs,
            scale: (pixel * pixel * PAIR_INTERVALS as f64 / self.a2) as f32,
            limit: PAIR_INTERVALS as f32,
            radius: self.a2.sqrt() / pixel,
        }
    }

    /// The largest absolute error of the f32 kernel table ([`Footprint::in_pixels`])
    /// against [`Blob::xray`], measured at construction at three points of every interval.
    pub fn pixel_error(&self) -> f64 {
        self.pixel_error
    }

    /// The largest absolute interpolation error measured at construction.
    pub fn max_error(&self) -> f64 {
        self.max_error
    }

    /// p(0), the line integral through the centre.
    pub fn peak(&self) -> f64 {
        self.peak
    }
}

/// 1.5·2²³: adding it to |x| < 2²² leaves round(x) in the low mantissa bits.
const MAGIC: f32 = 12_582_912.0;

/// The footprint table seen from a detector: p as a function of d² = du² + dv², the
/// squared distance in pixels between a blob's projected centre and a pixel centre, in
/// f32. One lookup is a multiply, a clamp, a truncation, one load of a (value, slope) pair
/// and a multiply-add; d² at or beyond the radius, and NaN, give exactly 0, so the
/// kernels may evaluate every candidate without a branch.
#[derive(Debug, Clone, Copy)]
pub struct PixelFootprint<'a> {
    pairs: &'a [[f32; 2]; PAIR_SLOTS],
    scale: f32,
    limit: f32,
    radius: f64,
}

impl PixelFootprint<'_> {
    /// p at squared pixel distance `d2` (0 at or beyond the radius).
    #[inline(always)]
    pub fn weight(&self, d2: f32) -> f32 {
        // One `minss`: a NaN comparison is false, so NaN maps to the zero pair.
        let t = d2 * self.scale;
        let t = if t < self.limit { t } else { self.limit };
        // Interval index without a saturating float-to-int conversion: adding 1.5·2²³
        // rounds t − ½ to the nearest integer n ∈ [0, limit] in the low mantissa bits
        // (ties to even give n = t − 1 and f = 1, the same point of the same line).
        let m = (t - 0.5) + MAGIC;
        let i = (m.to_bits() - MAGIC.to_bits()) as usize;
        let f = t - (m - MAGIC);
        let [v0, slope] = self.pairs[i & (PAIR_SLOTS - 1)];
        // A plain multiply-add: `mul_add` would call a software fma on targets without it.
        v0 + f * slope
    }

    /// The blob radius a in pixels.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}
