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
//!
//! <n1·n2·n3 little-endian f64 values>
//! ```
//!
//! The array's fastest axis is m₁, then m₂, then the layer k₃ (see [`crate::grid`]): value
//! number `(l·n₂ + m₂)·n₁ + m₁` is the coefficient of lattice index
//! `(k₁⁰ + p + 2m₁, k₂⁰ + p + 2m₂, k₃⁰ + l)` with `p = (k₃⁰ + l) mod 2`, at world position
//! `spacing · k`.

use crate::error::ArtError;
use crate::grid::BccGrid;
use glam::{DVec3, IVec3};
use luz_blob::{Blob, BlobExpansion};
use std::io::{BufRead, Write};
use std::path::Path;

/// Coefficients c_j of a blob expansion `v(x) = Σ c_j b(|x − p_j|)` (SPEC §4, §5) on every
/// point of a [`BccGrid`].
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficients {
    grid: BccGrid,
    blob: Blob,
    values: Vec<f64>,
}

impl Coefficients {
    /// All-zero coefficients.
    pub fn zeros(grid: BccGrid, blob: Blob) -> Self {
        Coefficients {
            grid,
            blob,
            values: vec![0.0; grid.len()],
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
        Ok(Coefficients { grid, blob, values })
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
    /// (SPEC §4: only blobs within a of V contribute), with far fewer stored coefficients.
    pub fn to_expansion_near(&self, points: &[DVec3]) -> Result<BlobExpansion, ArtError> {
        let keep = self.grid.within_any(points, self.blob.a());
        let items = keep
            .iter()
            .enumerate()
            .filter(|(i, k)| **k && self.values[*i] != 0.0)
            .map(|(i, _)| (self.grid.key(i), self.values[i]));
        Ok(BlobExpansion::new(self.grid.lattice(), self.blob, items)?)
    }

    /// Writes the coefficient file (format in the module docs).
    pub fn write(&self, path: &Path) -> Result<(), ArtError> {
        let err = |e: std::io::Error| ArtError::File {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let file = std::fs::File::create(path).map_err(err)?;
        let mut w = std::io::BufWriter::new(file);
        self.write_to(&mut w).map_err(err)?;
        w.flush().map_err(err)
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
        writeln!(w)?;
        let mut bytes = Vec::with_capacity(self.values.len() * 8);
        for v in &self.values {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        w.write_all(&bytes)
    }

    /// Reads a coefficient file written by [`Self::write`].
    pub fn read(path: &Path) -> Result<Self, ArtError> {
        let file = std::fs::File::open(path).map_err(|e| ArtError::File {
            path: path.display().to_string(),
            message: e.to_string(),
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
        loop {
            line.clear();
            let n = r.read_line(&mut line).map_err(|e| bad(e.to_string()))?;
            if n == 0 {
                return Err(bad(
                    "the header ends before the blank line that precedes the data".into(),
                ));
            }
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
        let whole = |v: f64| v.fract() == 0.0 && v.abs() < 1e9;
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
        let blob = Blob::new(blob[0] as u32, blob[1], blob[2])?;
        let grid = BccGrid::new(
            spacing[0],
            IVec3::new(lo[0] as i32, lo[1] as i32, lo[2] as i32),
            [sizes[0] as usize, sizes[1] as usize, sizes[2] as usize],
        )?;
        let mut bytes = vec![0u8; grid.len() * 8];
        r.read_exact(&mut bytes).map_err(|e| {
            bad(format!(
                "the data should hold {} doubles ({} bytes): {e}",
                grid.len(),
                grid.len() * 8
            ))
        })?;
        let values = bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("chunks of 8 bytes")))
            .collect();
        Coefficients::from_values(grid, blob, values)
    }
}
