//! Blob expansions v(x) = Σ_j c_j b(|x − p_j|) over lattice points p_j with sparse
//! coefficients (theory §4: GMAN and SMAN are both the gradient of such an expansion).

use crate::blob::Blob;
use crate::error::BlobError;
use crate::lattice::Lattice;
use crate::table::BlobTable;
use glam::{DVec3, IVec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A radially symmetric kernel given by its value and (∂b/∂r)/r as functions of r².
trait Radial: Sync {
    fn value_r2(&self, r2: f64) -> f64;
    fn derivative_over_r(&self, r2: f64) -> f64;
}

impl Radial for Blob {
    #[inline]
    fn value_r2(&self, r2: f64) -> f64 {
        Blob::value_r2(self, r2)
    }
    #[inline]
    fn derivative_over_r(&self, r2: f64) -> f64 {
        Blob::derivative_over_r(self, r2)
    }
}

impl Radial for BlobTable {
    #[inline]
    fn value_r2(&self, r2: f64) -> f64 {
        BlobTable::value_r2(self, r2)
    }
    #[inline]
    fn derivative_over_r(&self, r2: f64) -> f64 {
        BlobTable::derivative_over_r(self, r2)
    }
}

/// A small multiplicative hasher for lattice indices (three i32 values).
#[derive(Default, Clone, Copy)]
struct IndexHasher(u64);

impl Hasher for IndexHasher {
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    #[inline]
    fn write_i32(&mut self, i: i32) {
        self.write_u64(u64::from(i as u32));
    }
    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

type IndexMap = HashMap<IVec3, f64, BuildHasherDefault<IndexHasher>>;

/// Largest dense block (entries) used for coefficient look-ups.
const MAX_DENSE: usize = 1 << 25;

/// Coefficients laid out densely over their bounding box of indices (zeros included), used
/// for look-ups when the box is at most 16 times the number of non-zero coefficients.
#[derive(Debug, Clone)]
struct DenseBlock {
    min: IVec3,
    dims: IVec3,
    data: Vec<f64>,
}

impl DenseBlock {
    fn build(map: &IndexMap) -> Option<Self> {
        let mut keys = map.keys();
        let first = *keys.next()?;
        let (mut lo, mut hi) = (first, first);
        for k in keys {
            lo = lo.min(*k);
            hi = hi.max(*k);
        }
        let dims = hi - lo + IVec3::ONE;
        let volume = (dims.x as usize)
            .checked_mul(dims.y as usize)?
            .checked_mul(dims.z as usize)?;
        if volume > MAX_DENSE || volume > 16 * map.len() {
            return None;
        }
        let mut data = vec![0.0; volume];
        for (k, c) in map {
            let d = *k - lo;
            data[(d.x + dims.x * (d.y + dims.y * d.z)) as usize] = *c;
        }
        Some(DenseBlock {
            min: lo,
            dims,
            data,
        })
    }

    #[inline]
    fn get(&self, k: IVec3) -> f64 {
        let d = k - self.min;
        if d.x < 0
            || d.y < 0
            || d.z < 0
            || d.x >= self.dims.x
            || d.y >= self.dims.y
            || d.z >= self.dims.z
        {
            return 0.0;
        }
        self.data[(d.x + self.dims.x * (d.y + self.dims.y * d.z)) as usize]
    }
}

/// `v(x) = Σ_j c_j b(|x − p_j|)` over the points p_j of a [`Lattice`], storing only the
/// non-zero coefficients, keyed by lattice index. When the non-zero coefficients fill at
/// least 1/16 of their bounding box of indices (and the box has at most 2²⁵ entries), a
/// dense copy over that box serves the look-ups, which is several times faster than
/// hashing.
///
/// Evaluation visits only the lattice points within the blob radius of x
/// ([`Lattice::for_each_within`]). [`Self::with_table`] switches evaluation to a
/// [`BlobTable`] (a few ns per blob instead of a Bessel evaluation).
///
/// ```
/// use luz_blob::{Blob, BlobExpansion, Lattice};
/// use glam::{DVec3, IVec3};
/// let lattice = Lattice::cubic(1.0).unwrap();
/// let blob = Blob::new(2, 10.4, 2.0).unwrap();
/// let v = BlobExpansion::new(lattice, blob, [(IVec3::ZERO, 2.0)]).unwrap();
/// assert_eq!(v.value(DVec3::ZERO), 2.0);
/// assert!(v.gradient(DVec3::new(0.5, 0.0, 0.0)).x < 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct BlobExpansion {
    lattice: Lattice,
    blob: Blob,
    coefficients: IndexMap,
    dense: Option<DenseBlock>,
    table: Option<BlobTable>,
}

impl BlobExpansion {
    /// An expansion with the given coefficients (index, value). Zero coefficients are
    /// dropped; a repeated index adds up. Every index must be a point of `lattice` and every
    /// value finite.
    pub fn new(
        lattice: Lattice,
        blob: Blob,
        coefficients: impl IntoIterator<Item = (IVec3, f64)>,
    ) -> Result<Self, BlobError> {
        let mut map = IndexMap::default();
        for (k, c) in coefficients {
            lattice.check(k)?;
            if !c.is_finite() {
                return Err(BlobError::Coefficient {
                    x: k.x,
                    y: k.y,
                    z: k.z,
                    value: c,
                });
            }
            if c != 0.0 {
                *map.entry(k).or_insert(0.0) += c;
            }
        }
        map.retain(|_, c| *c != 0.0);
        Ok(BlobExpansion {
            lattice,
            blob,
            dense: DenseBlock::build(&map),
            coefficients: map,
            table: None,
        })
    }

    /// Evaluates through a [`BlobTable`] of `intervals` pieces from now on.
    pub fn with_table(mut self, intervals: usize) -> Result<Self, BlobError> {
        self.table = Some(BlobTable::new(&self.blob, intervals)?);
        Ok(self)
    }

    /// The lattice of blob centres.
    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    /// The blob.
    pub fn blob(&self) -> &Blob {
        &self.blob
    }

    /// The table in use, if any.
    pub fn table(&self) -> Option<&BlobTable> {
        self.table.as_ref()
    }

    /// Number of non-zero coefficients.
    pub fn len(&self) -> usize {
        self.coefficients.len()
    }

    /// Whether every coefficient is zero.
    pub fn is_empty(&self) -> bool {
        self.coefficients.is_empty()
    }

    /// Coefficient at lattice index `k` (zero when absent).
    pub fn coefficient(&self, k: IVec3) -> f64 {
        self.coefficients.get(&k).copied().unwrap_or(0.0)
    }

    /// Coefficient look-up for evaluation: the dense block when there is one.
    #[inline]
    fn lookup(&self, k: IVec3) -> f64 {
        match &self.dense {
            Some(d) => d.get(k),
            None => self.coefficients.get(&k).copied().unwrap_or(0.0),
        }
    }

    /// The non-zero coefficients, in no particular order.
    pub fn coefficients(&self) -> impl Iterator<Item = (IVec3, f64)> + '_ {
        self.coefficients.iter().map(|(k, c)| (*k, *c))
    }

    fn eval<K: Radial>(&self, kernel: &K, x: DVec3) -> (f64, DVec3) {
        let mut v = 0.0;
        let mut g = DVec3::ZERO;
        self.lattice.for_each_within(x, self.blob.a(), |k, p| {
            let c = self.lookup(k);
            if c != 0.0 {
                let d = x - p;
                let r2 = d.length_squared();
                v += c * kernel.value_r2(r2);
                g += d * (c * kernel.derivative_over_r(r2));
            }
        });
        (v, g)
    }

    fn eval_gradient<K: Radial>(&self, kernel: &K, x: DVec3) -> DVec3 {
        let mut g = DVec3::ZERO;
        self.lattice.for_each_within(x, self.blob.a(), |k, p| {
            let c = self.lookup(k);
            if c != 0.0 {
                let d = x - p;
                g += d * (c * kernel.derivative_over_r(d.length_squared()));
            }
        });
        g
    }

    fn eval_value<K: Radial>(&self, kernel: &K, x: DVec3) -> f64 {
        let mut v = 0.0;
        self.lattice.for_each_within(x, self.blob.a(), |k, p| {
            let c = self.lookup(k);
            if c != 0.0 {
                v += c * kernel.value_r2((x - p).length_squared());
            }
        });
        v
    }

    /// v(x).
    pub fn value(&self, x: DVec3) -> f64 {
        match &self.table {
            Some(t) => self.eval_value(t, x),
            None => self.eval_value(&self.blob, x),
        }
    }

    /// ∇v(x) = Σ_j c_j ∂b/∂r(|x−p_j|) (x−p_j)/|x−p_j|.
    pub fn gradient(&self, x: DVec3) -> DVec3 {
        match &self.table {
            Some(t) => self.eval_gradient(t, x),
            None => self.eval_gradient(&self.blob, x),
        }
    }

    /// (v(x), ∇v(x)) in one pass.
    pub fn value_and_gradient(&self, x: DVec3) -> (f64, DVec3) {
        match &self.table {
            Some(t) => self.eval(t, x),
            None => self.eval(&self.blob, x),
        }
    }

    /// v at many points, in parallel.
    pub fn values(&self, points: &[DVec3]) -> Vec<f64> {
        points.par_iter().map(|&x| self.value(x)).collect()
    }

    /// ∇v at many points, in parallel.
    pub fn gradients(&self, points: &[DVec3]) -> Vec<DVec3> {
        points.par_iter().map(|&x| self.gradient(x)).collect()
    }

    /// v sampled on the cubic grid `origin + step·(i, j, k)`, `0 ≤ i < dims[0]` etc., in
    /// parallel; returned with i varying fastest (index `i + dims[0]·(j + dims[1]·k)`).
    pub fn sample_cubic(
        &self,
        origin: DVec3,
        step: f64,
        dims: [usize; 3],
    ) -> Result<Vec<f64>, BlobError> {
        crate::error::positive("step", step)?;
        let total = dims[0]
            .checked_mul(dims[1])
            .and_then(|n| n.checked_mul(dims[2]));
        let total = match total {
            Some(n) if n > 0 && n <= 1 << 32 => n,
            _ => return Err(BlobError::Dimensions(dims)),
        };
        let mut out = vec![0.0; total];
        let row = dims[0];
        out.par_chunks_mut(row).enumerate().for_each(|(r, chunk)| {
            let j = r % dims[1];
            let k = r / dims[1];
            for (i, v) in chunk.iter_mut().enumerate() {
                let x = origin + step * DVec3::new(i as f64, j as f64, k as f64);
                *v = self.value(x);
            }
        });
        Ok(out)
    }
}
