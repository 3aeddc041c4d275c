//! Blob coefficients on a [`BccGrid`], conversion to a [`BlobExpansion`], and the
//! coefficient file format (NRRD with luz keys; docs/art.md).
//!
//! # File format
//!
//! A coefficient file is a standard NRRD file (readable by any NRRD reader as a 3D array
//! of doubles) whose header carries the lattice and the blob as `key:=value` lines:
//!
//! ```text
//! NRRD0004
//! # luz blob coefficients on a bcc lattice
//! type: double
//! dimension: 3
//! sizes: n1 n2 n3
//! endian: little
//! encoding: raw
//! luz_lattice:=bcc
//! luz_spacing:=0.7071067811865476
//! luz_first_index:=k1 k2 k3
//! luz_blob:=m alpha a
//! luz_extent:=x0 y0 z0 x1 y1 z1
//! luz_fitted_to:=nx ny nz
//! luz_fitted_source:=voxels of ball.nrrd
//!
//! <n1·n2·n3 little-endian f64 values>
//! ```
//!
//! `luz_extent` is the box of the lattice points (voxel coordinates, written for readers
//! and checked against the lattice on reading); `luz_fitted_to` the voxel dimensions of
//! the volume the coefficients were fitted to and `luz_fitted_source` what they were
//! fitted from (both written when [`Coefficients::fitted_to`] is known). Files without
//! these lines (older files) still read; [`Coefficients::grid_mismatch`] then compares
//! the lattice's extent with the surface's volume.
//!
//! # Limits
//!
//! Every count and size of the header is bounded so that neither reading nor using a file
//! can explode: the blob radius is at most [`MAX_BLOB_RADIUS_SPACINGS`] lattice spacings
//! (the work per vertex grows with its cube), the taper at most [`MAX_BLOB_ALPHA`], the
//! spacing at most [`MAX_SPACING`], the first index at most [`MAX_FIRST_INDEX`] in
//! magnitude, the point count at most [`crate::grid::MAX_BLOBS`] and within the available
//! memory, and the header at most [`MAX_HEADER_LINES`] lines of [`MAX_HEADER_LINE_BYTES`].
//!
//! The array's fastest axis is m₁, then m₂, then the layer k₃ (see [`crate::grid`]): value
//! number `(l·n₂ + m₂)·n₁ + m₁` is the coefficient of lattice index
//! `(k₁⁰ + p + 2m₁, k₂⁰ + p + 2m₂, k₃⁰ + l)` with `p = (k₃⁰ + l) mod 2`, at world position
//! `spacing · k`.

use crate::error::ArtError;
use crate::grid::BccGrid;
use glam::{DVec3, IVec3};
use luz_blob::{Blob, BlobExpansion};
use std::io::{BufRead, Read, Write};
use std::path::Path;

/// Largest blob radius of a coefficient file, in lattice spacings. The thesis's SMAN blob
/// has a = 2.40 on a spacing of 1/√2, i.e. 3.4 spacings; the blobs within a of a vertex
/// grow as (a / spacing)³, so 8 spacings (about 540 blobs a vertex, 12 times the thesis's)
/// keeps the work bounded whatever the file says.
pub const MAX_BLOB_RADIUS_SPACINGS: f64 = 8.0;
/// Largest blob taper α of a coefficient file. The thesis uses 13.3633; past a few
/// hundred the blob is a spike narrower than any lattice and useless as a basis.
pub const MAX_BLOB_ALPHA: f64 = 1000.0;
/// Largest lattice spacing (voxel units) of a coefficient file: far above any volume's
/// voxel, and small enough that every lattice position stays finite.
pub const MAX_SPACING: f64 = 1e6;
/// Largest magnitude of `luz_first_index` (2²⁸): lattice indices stay far from the `i32`
/// range with any grid size up to the point limit.
pub const MAX_FIRST_INDEX: f64 = (1u32 << 28) as f64;
/// Most header lines of a coefficient file (it writes 14).
pub const MAX_HEADER_LINES: usize = 1000;
/// Longest header line of a coefficient file, in bytes.
pub const MAX_HEADER_LINE_BYTES: usize = 4096;

/// What a set of coefficients was fitted to: the voxel dimensions of the volume and a
/// short description of the source (e.g. "voxels of ball.nrrd", "projections").
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FitRecord {
    /// Voxel dimensions (x, y, z) of the volume the coefficients were fitted to.
    pub dims: [usize; 3],
    /// What they were fitted from (one line of text; may be empty).
    pub source: String,
}

/// How a surface's volume disagrees with the grid the coefficients belong to (see
/// [`Coefficients::grid_mismatch`]); its `Display` is a warning for the user.
#[derive(Debug, Clone, PartialEq)]
pub enum GridMismatch {
    /// The recorded fit dimensions differ from the surface's volume.
    Dims {
        /// Recorded dimensions and source.
        fitted: FitRecord,
        /// The surface's volume dimensions.
        volume: [usize; 3],
    },
    /// No fit is recorded (an older file) and the lattice does not cover the volume.
    Extent {
        /// Lattice box (voxel coordinates).
        lattice: (DVec3, DVec3),
        /// The volume's dimensions.
        volume: [usize; 3],
    },
}

impl std::fmt::Display for GridMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GridMismatch::Dims { fitted, volume } => write!(
                f,
                "the coefficients were fitted to a {}×{}×{} volume{}, but the surface's volume is {}×{}×{}: normals from them will be wrong",
                fitted.dims[0],
                fitted.dims[1],
                fitted.dims[2],
                if fitted.source.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", fitted.source)
                },
                volume[0],
                volume[1],
                volume[2]
            ),
            GridMismatch::Extent { lattice, volume } => write!(
                f,
                "the coefficient lattice covers {:?} … {:?} (voxel coordinates), which does not contain the surface's {}×{}×{} volume",
                lattice.0.to_array(),
                lattice.1.to_array(),
                volume[0],
                volume[1],
                volume[2]
            ),
        }
    }
}

/// Coefficients c_j of a blob expansion `v(x) = Σ c_j b(|x − p_j|)` (theory §4, §5) on every
/// point of a [`BccGrid`].
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficients {
    grid: BccGrid,
    blob: Blob,
    values: Vec<f64>,
    fitted: Option<FitRecord>,
}

impl Coefficients {
    /// All-zero coefficients.
    pub fn zeros(grid: BccGrid, blob: Blob) -> Self {
        Coefficients {
            grid,
            blob,
            values: vec![0.0; grid.len()],
            fitted: None,
        }
    }

    /// Coefficients from values in dense-index order (one per grid point, all finite).
    pub fn from_values(grid: BccGrid, blob: Blob, values: Vec<f64>) -> Result<Self, ArtError> {
        if values.len() != grid.len() {
            return Err(ArtError::Length {
                what: "coefficient array",
                dims: grid.dims(),
                expected: grid.len(),
                found: values.len(),
            });
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(ArtError::NonFinite {
                what: "coefficient",
                index: i,
                value: values[i],
            });
        }
        Ok(Coefficients {
            grid,
            blob,
            values,
            fitted: None,
        })
    }

    /// What the coefficients were fitted to, if known (written to and read from files).
    pub fn fitted_to(&self) -> Option<&FitRecord> {
        self.fitted.as_ref()
    }

    /// Records what the coefficients were fitted to (call it before [`Self::write`]).
    /// A newline in `source` is replaced by a space (the header holds one line).
    pub fn set_fitted_to(&mut self, mut record: FitRecord) {
        record.source = record.source.replace(['\n', '\r'], " ");
        self.fitted = Some(record);
    }

    /// The coefficients with a fit record ([`Self::set_fitted_to`]).
    pub fn with_fitted_to(mut self, record: FitRecord) -> Self {
        self.set_fitted_to(record);
        self
    }

    /// The box (min, max corner) of the lattice points, in the voxel coordinates of the
    /// volume they were fitted to: the expansion's support, where SMAN may be evaluated.
    pub fn extent(&self) -> (DVec3, DVec3) {
        let lo = self.grid.lo();
        let [n1, n2, n3] = self.grid.dims();
        let h = self.grid.spacing();
        // Layers of odd k₃ are offset by one index in x and y (see the module docs).
        let has_even = n3 > 1 || lo.z.rem_euclid(2) == 0;
        let has_odd = n3 > 1 || lo.z.rem_euclid(2) == 1;
        let first = i32::from(!has_even);
        let last = i32::from(has_odd);
        let min = IVec3::new(lo.x + first, lo.y + first, lo.z);
        let hi = IVec3::new(
            lo.x + last + 2 * (n1 as i32 - 1),
            lo.y + last + 2 * (n2 as i32 - 1),
            lo.z + n3 as i32 - 1,
        );
        (min.as_dvec3() * h, hi.as_dvec3() * h)
    }

    /// Whether a surface whose volume has voxel dimensions `volume` disagrees with the
    /// grid these coefficients belong to: the recorded fit dimensions differ, or (no fit
    /// recorded) the lattice does not cover the volume's box [−0.5, n − 0.5]³. `None`
    /// when they agree. The tool prints the mismatch as a warning.
    pub fn grid_mismatch(&self, volume: [usize; 3]) -> Option<GridMismatch> {
        match &self.fitted {
            Some(f) if f.dims != volume => Some(GridMismatch::Dims {
                fitted: f.clone(),
                volume,
            }),
            Some(_) => None,
            None => {
                let (lo, hi) = self.extent();
                let vmax = DVec3::new(volume[0] as f64, volume[1] as f64, volume[2] as f64)
                    - DVec3::splat(0.5);
                let covers = lo.cmple(DVec3::splat(-0.5)).all() && hi.cmpge(vmax).all();
                (!covers).then_some(GridMismatch::Extent {
                    lattice: (lo, hi),
                    volume,
                })
            }
        }
    }

    /// The grid.
    pub fn grid(&self) -> &BccGrid {
        &self.grid
    }

    /// The blob.
    pub fn blob(&self) -> &Blob {
        &self.blob
    }

    /// The values in dense-index order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Mutable values in dense-index order.
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// v(x), summing the blobs within a of x.
    pub fn value(&self, x: DVec3) -> f64 {
        let mut v = 0.0;
        self.grid.for_each_within(x, self.blob.a(), |i, r2| {
            v += self.values[i] * self.blob.value_r2(r2);
        });
        v
    }

    /// ∇v(x), summing the blobs within a of x.
    pub fn gradient(&self, x: DVec3) -> DVec3 {
        let mut g = DVec3::ZERO;
        self.grid.for_each_within(x, self.blob.a(), |i, r2| {
            let d = x - self.grid.point(i);
            g += d * (self.values[i] * self.blob.derivative_over_r(r2));
        });
        g
    }

    /// The whole expansion as a [`BlobExpansion`] (zero coefficients dropped).
    pub fn to_expansion(&self) -> Result<BlobExpansion, ArtError> {
        let items = self
            .values
            .iter()
            .enumerate()
            .filter(|(_, c)| **c != 0.0)
            .map(|(i, c)| (self.grid.key(i), *c));
        Ok(BlobExpansion::new(self.grid.lattice(), self.blob, items)?)
    }

    /// The expansion restricted to the blobs within the blob radius a of at least one of
    /// `points`: it has the same value and gradient as the whole expansion at those points
    /// (theory §4: only blobs within a of V contribute), with far fewer stored coefficients.
    pub fn to_expansion_near(&self, points: &[DVec3]) -> Result<BlobExpansion, ArtError> {
        let keep = self.grid.within_any(points, self.blob.a());
        let items = keep
            .iter()
            .enumerate()
            .filter(|(i, k)| **k && self.values[*i] != 0.0)
            .map(|(i, _)| (self.grid.key(i), self.values[i]));
        Ok(BlobExpansion::new(self.grid.lattice(), self.blob, items)?)
    }

    /// Writes the coefficient file (format in the module docs), atomically
    /// ([`luz_io::AtomicFile`]: complete or not at all; a previous file survives a failed
    /// write).
    pub fn write(&self, path: &Path) -> Result<(), ArtError> {
        luz_io::write_with(path, |w| self.write_to(w)).map_err(|e| ArtError::File {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Writes the coefficient file to any writer.
    pub fn write_to(&self, w: &mut impl Write) -> std::io::Result<()> {
        let [n1, n2, n3] = self.grid.dims();
        let lo = self.grid.lo();
        writeln!(w, "NRRD0004")?;
        writeln!(w, "# luz blob coefficients on a bcc lattice")?;
        writeln!(w, "type: double")?;
        writeln!(w, "dimension: 3")?;
        writeln!(w, "sizes: {n1} {n2} {n3}")?;
        writeln!(w, "endian: little")?;
        writeln!(w, "encoding: raw")?;
        writeln!(w, "luz_lattice:=bcc")?;
        writeln!(w, "luz_spacing:={}", self.grid.spacing())?;
        writeln!(w, "luz_first_index:={} {} {}", lo.x, lo.y, lo.z)?;
        writeln!(
            w,
            "luz_blob:={} {} {}",
            self.blob.m(),
            self.blob.alpha(),
            self.blob.a()
        )?;
        let (e0, e1) = self.extent();
        writeln!(
            w,
            "luz_extent:={} {} {} {} {} {}",
            e0.x, e0.y, e0.z, e1.x, e1.y, e1.z
        )?;
        if let Some(f) = &self.fitted {
            writeln!(
                w,
                "luz_fitted_to:={} {} {}",
                f.dims[0], f.dims[1], f.dims[2]
            )?;
            writeln!(w, "luz_fitted_source:={}", f.source)?;
        }
        writeln!(w)?;
        let mut bytes = Vec::with_capacity(1 << 16);
        for chunk in self.values.chunks(1 << 13) {
            bytes.clear();
            for v in chunk {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
            w.write_all(&bytes)?;
        }
        Ok(())
    }

    /// Reads a coefficient file written by [`Self::write`].
    pub fn read(path: &Path) -> Result<Self, ArtError> {
        let file = luz_io::open(path).map_err(|e| ArtError::File {
            path: path.display().to_string(),
            message: match e {
                luz_io::IoError::Io { source, .. } => source.to_string(),
                luz_io::IoError::IsDirectory { .. } => "is a directory, expected a file".into(),
                other => other.to_string(),
            },
        })?;
        Self::read_from(&mut std::io::BufReader::new(file)).map_err(|e| match e {
            ArtError::File { message, .. } => ArtError::File {
                path: path.display().to_string(),
                message,
            },
            other => other,
        })
    }

    /// Reads a coefficient file from any buffered reader.
    pub fn read_from(r: &mut impl BufRead) -> Result<Self, ArtError> {
        let bad = |message: String| ArtError::File {
            path: "<stream>".into(),
            message,
        };
        let mut line = String::new();
        let mut header = std::collections::HashMap::new();
        let mut first = true;
        let mut lines = 0usize;
        loop {
            line.clear();
            let mut raw = Vec::new();
            let n = (&mut *r)
                .take(MAX_HEADER_LINE_BYTES as u64 + 1)
                .read_until(b'\n', &mut raw)
                .map_err(|e| bad(e.to_string()))?;
            if n == 0 {
                return Err(bad(
                    "the header ends before the blank line that precedes the data".into(),
                ));
            }
            if n > MAX_HEADER_LINE_BYTES {
                return Err(bad(format!(
                    "a header line is longer than the limit of {MAX_HEADER_LINE_BYTES} bytes"
                )));
            }
            lines += 1;
            if lines > MAX_HEADER_LINES {
                return Err(bad(format!(
                    "the header has more than the limit of {MAX_HEADER_LINES} lines"
                )));
            }
            line.push_str(&String::from_utf8_lossy(&raw));
            let l = line.trim_end_matches(['\n', '\r']);
            if first {
                if !l.starts_with("NRRD000") {
                    return Err(bad(format!(
                        "first line is '{l}', expected a NRRD magic line like NRRD0004"
                    )));
                }
                first = false;
                continue;
            }
            if l.is_empty() {
                break;
            }
            if l.starts_with('#') {
                continue;
            }
            if let Some((k, v)) = l.split_once(":=").or_else(|| l.split_once(": ")) {
                header.insert(k.trim().to_string(), v.trim().to_string());
            } else {
                return Err(bad(format!(
                    "header line '{l}' is neither 'field: value' nor 'key:=value'"
                )));
            }
        }
        let get = |k: &str| {
            header
                .get(k)
                .ok_or_else(|| bad(format!("the header has no '{k}' line")))
        };
        let expect = |k: &str, want: &str| -> Result<(), ArtError> {
            let v = get(k)?;
            if v == want {
                Ok(())
            } else {
                Err(bad(format!("'{k}' is '{v}', expected '{want}'")))
            }
        };
        expect("type", "double")?;
        expect("dimension", "3")?;
        expect("endian", "little")?;
        expect("encoding", "raw")?;
        expect("luz_lattice", "bcc")?;
        let numbers = |k: &str| -> Result<Vec<f64>, ArtError> {
            get(k)?
                .split_whitespace()
                .map(|t| {
                    t.parse::<f64>()
                        .map_err(|_| bad(format!("'{k}' has the non-number '{t}'")))
                })
                .collect()
        };
        let sizes = numbers("sizes")?;
        let lo = numbers("luz_first_index")?;
        let blob = numbers("luz_blob")?;
        let spacing = numbers("luz_spacing")?;
        let whole = |v: f64| v.fract() == 0.0 && v.abs() <= MAX_FIRST_INDEX;
        if sizes.len() != 3 || !sizes.iter().all(|&s| whole(s) && s >= 1.0) {
            return Err(bad(format!(
                "'sizes' is {sizes:?}, expected three positive integers"
            )));
        }
        if lo.len() != 3 || !lo.iter().all(|&v| whole(v)) {
            return Err(bad(format!(
                "'luz_first_index' is {lo:?}, expected three integers"
            )));
        }
        if blob.len() != 3 || !whole(blob[0]) || blob[0] < 0.0 {
            return Err(bad(format!(
                "'luz_blob' is {blob:?}, expected 'm alpha a' with integer m >= 0"
            )));
        }
        if spacing.len() != 1 {
            return Err(bad(format!(
                "'luz_spacing' is {spacing:?}, expected one number"
            )));
        }
        let h = spacing[0];
        if !(h.is_finite() && h > 0.0 && h <= MAX_SPACING) {
            return Err(bad(format!(
                "'luz_spacing' is {h}, expected a number in (0, {MAX_SPACING}]"
            )));
        }
        let (alpha, a) = (blob[1], blob[2]);
        if !(alpha.is_finite() && alpha > 0.0 && alpha <= MAX_BLOB_ALPHA) {
            return Err(bad(format!(
                "'luz_blob' taper alpha = {alpha} is outside (0, {MAX_BLOB_ALPHA}] (the limit keeps the blob a usable basis)"
            )));
        }
        if !(a.is_finite() && a > 0.0 && a <= MAX_BLOB_RADIUS_SPACINGS * h) {
            return Err(bad(format!(
                "'luz_blob' radius a = {a} is outside (0, {}] = {MAX_BLOB_RADIUS_SPACINGS} lattice spacings of {h} (the work per vertex grows with (a / spacing)^3)",
                MAX_BLOB_RADIUS_SPACINGS * h
            )));
        }
        // m is a whole number of at most 2^28 here; Blob::new bounds it further.
        let blob = Blob::new(blob[0] as u32, alpha, a)?;
        let grid = BccGrid::new(
            h,
            IVec3::new(lo[0] as i32, lo[1] as i32, lo[2] as i32),
            [sizes[0] as usize, sizes[1] as usize, sizes[2] as usize],
        )?;
        let fitted = match (header.get("luz_fitted_to"), header.get("luz_fitted_source")) {
            (None, _) => None,
            (Some(d), source) => {
                let dims: Vec<usize> = d
                    .split_whitespace()
                    .map(|t| t.parse::<usize>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad(format!("'luz_fitted_to' is '{d}', expected 'nx ny nz'")))?;
                if dims.len() != 3 {
                    return Err(bad(format!(
                        "'luz_fitted_to' is '{d}', expected 'nx ny nz'"
                    )));
                }
                Some(FitRecord {
                    dims: [dims[0], dims[1], dims[2]],
                    source: source.cloned().unwrap_or_default(),
                })
            }
        };
        let len = grid.len();
        let what = format!("coefficient data of {len} doubles");
        let mut values: Vec<f64> =
            luz_io::try_with_capacity(&what, len).map_err(|e| bad(e.to_string()))?;
        let mut block = vec![0u8; 1 << 16];
        while values.len() < len {
            let want = ((len - values.len()) * 8).min(block.len());
            r.read_exact(&mut block[..want]).map_err(|e| {
                bad(format!(
                    "the data should hold {len} doubles ({} bytes), found {} bytes: {e}",
                    len * 8,
                    values.len() * 8
                ))
            })?;
            values.extend(
                block[..want]
                    .chunks_exact(8)
                    .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]])),
            );
        }
        let mut c = Coefficients::from_values(grid, blob, values)?;
        if let Some(e) = header.get("luz_extent") {
            let v = numbers("luz_extent")?;
            let (e0, e1) = c.extent();
            let want = [e0.x, e0.y, e0.z, e1.x, e1.y, e1.z];
            let agrees = v.len() == 6
                && v.iter()
                    .zip(want)
                    .all(|(a, b)| (a - b).abs() <= 1e-9 * (1.0 + b.abs()));
            if !agrees {
                return Err(bad(format!(
                    "'luz_extent' is '{e}' but the lattice (sizes, first index, spacing) spans {want:?}"
                )));
            }
        }
        c.fitted = fitted;
        Ok(c)
    }
}
