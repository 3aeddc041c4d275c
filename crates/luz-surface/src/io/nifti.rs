//! NIfTI-1 and NIfTI-2 volumes (`.nii`, `.nii.gz`; single file, `n+1`/`n+2` magic).
//!
//! The NIfTI-1 header is parsed by the `nifti` crate; NIfTI-2 (540-byte header, which that
//! crate does not read) by its fixed layout here. The voxel data is read here, after the
//! memory check, so a header cannot make the reader allocate more than the machine has.
//!
//! What is kept: the voxel values (uint8, int8, uint16, int16, uint32, int32, float32,
//! float64; int8 as int16 and 32-bit integers as float64, exactly), scaled to float64
//! `scl_slope·v + scl_inter` when `scl_slope` is neither 0 nor 1 (or `scl_inter` is not 0);
//! the spacing `|pixdim[1..=3]|`; the origin, the translation of the sform when
//! `sform_code > 0`, else of the qform when `qform_code > 0`, else zero. The orientation
//! itself is not kept (the volume has spacing and origin only): [`read_nifti_orientation`]
//! reports it, axis flips (as in RAS/LPS) are read in the file's voxel order, and an
//! oblique grid (rotation that is not a signed permutation of the axes) is an error naming
//! the transform.

use super::metaimage::{FileType, check_axis_aligned, decode_file_type, file_bytes};
use super::raw::read_exact_len;
use super::voxel::{AnyVolume, ByteOrder};
use crate::error::{Result, SurfaceError};
use glam::DVec3;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// Largest `vox_offset` (bytes from the start of the file to the data; the header
/// extensions lie between): 64 MiB covers any real extension, the bytes must exist.
pub const MAX_NIFTI_VOX_OFFSET: u64 = 64 << 20;

/// Where a NIfTI file's geometry came from and what it says (the volume keeps spacing and
/// origin only; this is the rest).
#[derive(Debug, Clone, PartialEq)]
pub struct NiftiOrientation {
    /// 1 for NIfTI-1, 2 for NIfTI-2.
    pub version: u8,
    /// `qform_code` (0 unknown, 1 scanner, 2 aligned, 3 Talairach, 4 MNI).
    pub qform_code: i32,
    /// `sform_code` (same codes).
    pub sform_code: i32,
    /// The voxel-to-world affine used (rows of a 3×4 matrix): the sform, else the qform,
    /// else the pixdim diagonal.
    pub affine: [[f64; 4]; 3],
    /// Which transform gave `affine`: `"sform"`, `"qform"` or `"pixdim"`.
    pub source: &'static str,
}

struct Nii {
    version: u8,
    header_len: u64,
    order: ByteOrder,
    dim: [i64; 8],
    datatype: i32,
    bitpix: i32,
    pixdim: [f64; 8],
    vox_offset: f64,
    slope: f64,
    inter: f64,
    qform_code: i32,
    sform_code: i32,
    quatern: [f64; 3],
    qoffset: [f64; 3],
    srow: [[f64; 4]; 3],
    magic: [u8; 4],
}

fn bad(what: &str, reason: String) -> SurfaceError {
    SurfaceError::BadHeader {
        what: what.to_string(),
        reason,
    }
}

fn nifti1(buf: &[u8], what: &str) -> Result<Nii> {
    let h = nifti::NiftiHeader::from_reader(buf).map_err(|e| bad(what, e.to_string()))?;
    let mut dim = [0i64; 8];
    for (d, &x) in dim.iter_mut().zip(&h.dim) {
        *d = i64::from(x as i16);
    }
    let order = if h.endianness == nifti::Endianness::Big {
        ByteOrder::Big
    } else {
        ByteOrder::Little
    };
    let f = |x: f32| f64::from(x);
    Ok(Nii {
        version: 1,
        header_len: 348,
        order,
        dim,
        datatype: i32::from(h.datatype),
        bitpix: i32::from(h.bitpix),
        pixdim: h.pixdim.map(f),
        vox_offset: f(h.vox_offset),
        slope: f(h.scl_slope),
        inter: f(h.scl_inter),
        qform_code: i32::from(h.qform_code),
        sform_code: i32::from(h.sform_code),
        quatern: [f(h.quatern_b), f(h.quatern_c), f(h.quatern_d)],
        qoffset: [f(h.quatern_x), f(h.quatern_y), f(h.quatern_z)],
        srow: [h.srow_x.map(f), h.srow_y.map(f), h.srow_z.map(f)],
        magic: h.magic,
    })
}

/// The NIfTI-2 header (540 bytes, fixed layout of nifti2.h).
fn nifti2(b: &[u8; 540], order: ByteOrder) -> Nii {
    let rd = |at: usize, n: usize| -> [u8; 8] {
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(&b[at..at + n]);
        if order == ByteOrder::Big {
            a[..n].reverse();
        }
        a
    };
    let i16_ = |at| {
        let a = rd(at, 2);
        i16::from_le_bytes([a[0], a[1]])
    };
    let i32_ = |at| {
        let a = rd(at, 4);
        i32::from_le_bytes([a[0], a[1], a[2], a[3]])
    };
    let i64_ = |at| i64::from_le_bytes(rd(at, 8));
    let f64_ = |at| f64::from_le_bytes(rd(at, 8));
    let mut dim = [0i64; 8];
    let mut pixdim = [0f64; 8];
    for i in 0..8 {
        dim[i] = i64_(16 + 8 * i);
        pixdim[i] = f64_(104 + 8 * i);
    }
    let row = |at: usize| [f64_(at), f64_(at + 8), f64_(at + 16), f64_(at + 24)];
    Nii {
        version: 2,
        header_len: 540,
        order,
        dim,
        datatype: i32::from(i16_(12)),
        bitpix: i32::from(i16_(14)),
        pixdim,
        vox_offset: i64_(168) as f64,
        slope: f64_(176),
        inter: f64_(184),
        qform_code: i32_(344),
        sform_code: i32_(348),
        quatern: [f64_(352), f64_(360), f64_(368)],
        qoffset: [f64_(376), f64_(384), f64_(392)],
        srow: [row(400), row(432), row(464)],
        magic: [b[4], b[5], b[6], b[7]],
    }
}

fn file_type(code: i32, what: &str) -> Result<FileType> {
    Ok(match code {
        2 => FileType::U8,
        4 => FileType::I16,
        8 => FileType::I32,
        16 => FileType::F32,
        64 => FileType::F64,
        256 => FileType::I8,
        512 => FileType::U16,
        768 => FileType::U32,
        other => {
            return Err(bad(
                what,
                format!(
                    "datatype {other}: supported are 2 (uint8), 4 (int16), 8 (int32), 16 (float32), \
                     64 (float64), 256 (int8), 512 (uint16), 768 (uint32)"
                ),
            ));
        }
    })
}

/// Opens a NIfTI file (gzip-compressed or not) and reads its header.
fn open(path: &Path) -> Result<(Nii, Box<dyn Read>)> {
    luz_io::check_input_file(path)?;
    let what = path.display().to_string();
    let mut file = BufReader::new(luz_io::open(path)?);
    let gz = file
        .fill_buf()
        .map_err(|e| SurfaceError::io(path, e))?
        .starts_with(&[0x1f, 0x8b]);
    let mut r: Box<dyn Read> = if gz {
        Box::new(flate2::read::MultiGzDecoder::new(file))
    } else {
        Box::new(file)
    };
    let mut first = [0u8; 348];
    let n = read_up_to(&mut r, &mut first, path)?;
    if n < 348 {
        return Err(SurfaceError::Truncated {
            what: format!("{what}: NIfTI header"),
            expected: 348,
            found: n as u64,
        });
    }
    let size = i32::from_le_bytes([first[0], first[1], first[2], first[3]]);
    let nii = match size {
        348 => nifti1(&first, &what)?,
        _ if size.swap_bytes() == 348 => nifti1(&first, &what)?,
        540 | 0x1C02_0000 => {
            let mut b = [0u8; 540];
            b[..348].copy_from_slice(&first);
            let m = read_up_to(&mut r, &mut b[348..], path)?;
            if m < 540 - 348 {
                return Err(SurfaceError::Truncated {
                    what: format!("{what}: NIfTI-2 header"),
                    expected: 540,
                    found: (348 + m) as u64,
                });
            }
            let order = if size == 540 {
                ByteOrder::Little
            } else {
                ByteOrder::Big
            };
            nifti2(&b, order)
        }
        other => {
            return Err(bad(
                &what,
                format!("sizeof_hdr {other}: not a NIfTI-1 (348) or NIfTI-2 (540) header"),
            ));
        }
    };
    let magic_ok = match nii.version {
        1 => &nii.magic == b"n+1\0",
        _ => &nii.magic == b"n+2\0",
    };
    if !magic_ok {
        return Err(bad(
            &what,
            format!(
                "magic {:?}: only single-file NIfTI (n+1, n+2) is supported (a .hdr/.img pair is not)",
                String::from_utf8_lossy(&nii.magic).trim_end_matches('\0')
            ),
        ));
    }
    Ok((nii, r))
}

fn read_up_to(r: &mut dyn Read, buf: &mut [u8], path: &Path) -> Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(SurfaceError::io(path, e)),
        }
    }
    Ok(n)
}

/// The voxel-to-world affine and its source (module docs).
fn affine(n: &Nii, what: &str) -> Result<([[f64; 4]; 3], &'static str)> {
    let finite = |m: &[[f64; 4]; 3], field: &str| -> Result<()> {
        if m.iter().flatten().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(bad(
                what,
                format!("{field} {m:?}: every entry must be finite"),
            ))
        }
    };
    if n.sform_code > 0 {
        finite(&n.srow, "sform (srow_x, srow_y, srow_z)")?;
        return Ok((n.srow, "sform"));
    }
    let [dx, dy, dz] = [n.pixdim[1], n.pixdim[2], n.pixdim[3]];
    if n.qform_code > 0 {
        let [b, c, d] = n.quatern;
        let a = (1.0 - (b * b + c * c + d * d)).max(0.0).sqrt();
        let qfac = if n.pixdim[0] < 0.0 { -1.0 } else { 1.0 };
        let r = [
            [
                a * a + b * b - c * c - d * d,
                2.0 * (b * c - a * d),
                2.0 * (b * d + a * c),
            ],
            [
                2.0 * (b * c + a * d),
                a * a + c * c - b * b - d * d,
                2.0 * (c * d - a * b),
            ],
            [
                2.0 * (b * d - a * c),
                2.0 * (c * d + a * b),
                a * a + d * d - c * c - b * b,
            ],
        ];
        let s = [dx.abs(), dy.abs(), dz.abs() * qfac];
        let mut m = [[0.0; 4]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = r[i][j] * s[j];
            }
            m[i][3] = n.qoffset[i];
        }
        finite(&m, "qform (quatern_b, c, d, qoffset_x, y, z)")?;
        return Ok((m, "qform"));
    }
    Ok((
        [
            [dx, 0.0, 0.0, 0.0],
            [0.0, dy, 0.0, 0.0],
            [0.0, 0.0, dz, 0.0],
        ],
        "pixdim",
    ))
}

/// Reads how a NIfTI file places its grid in the world (module docs).
pub fn read_nifti_orientation(path: impl AsRef<Path>) -> Result<NiftiOrientation> {
    let path = path.as_ref();
    let what = path.display().to_string();
    let (n, _) = open(path)?;
    let (affine, source) = affine(&n, &what)?;
    Ok(NiftiOrientation {
        version: n.version,
        qform_code: n.qform_code,
        sform_code: n.sform_code,
        affine,
        source,
    })
}

/// Reads a NIfTI-1 or NIfTI-2 volume (`.nii`, `.nii.gz`); module docs for what is kept.
pub fn read_nifti(path: impl AsRef<Path>) -> Result<AnyVolume> {
    let path = path.as_ref();
    let what = path.display().to_string();
    let (n, mut r) = open(path)?;
    let nd = n.dim[0];
    if !(1..=7).contains(&nd) {
        return Err(bad(&what, format!("dim[0] {nd}: must be 1 to 7")));
    }
    let mut dims = [1usize; 3];
    for i in 1..=nd as usize {
        let d = n.dim[i];
        if d < 1 {
            return Err(bad(&what, format!("dim[{i}] {d}: must be at least 1")));
        }
        if i <= 3 {
            dims[i - 1] = usize::try_from(d)
                .map_err(|_| bad(&what, format!("dim[{i}] {d}: larger than addresses allow")))?;
        } else if d != 1 {
            return Err(bad(
                &what,
                format!("dim[{i}] {d}: only 3-D volumes are supported (no time series or vectors)"),
            ));
        }
    }
    let t = file_type(n.datatype, &what)?;
    // bitpix repeats the datatype's size; a header where they disagree contradicts
    // itself, and which one is right cannot be known (nibabel refuses it too).
    if i64::from(n.bitpix) != 8 * t.size() as i64 {
        return Err(bad(
            &what,
            format!(
                "bitpix {}: datatype {} has {} bits per voxel (the header contradicts itself)",
                n.bitpix,
                n.datatype,
                8 * t.size()
            ),
        ));
    }
    let spacing = DVec3::new(n.pixdim[1].abs(), n.pixdim[2].abs(), n.pixdim[3].abs());
    let spacing = DVec3::new(
        if nd >= 1 { spacing.x } else { 1.0 },
        if nd >= 2 { spacing.y } else { 1.0 },
        if nd >= 3 { spacing.z } else { 1.0 },
    );
    crate::volume::check_spacing(spacing)?;
    let (m, _) = affine(&n, &what)?;
    let mut dir = [0.0; 9];
    for i in 0..3 {
        let norm = (0..3).map(|k| m[k][i] * m[k][i]).sum::<f64>().sqrt();
        for k in 0..3 {
            dir[3 * k + i] = if norm > 0.0 { m[k][i] / norm } else { f64::NAN };
        }
    }
    check_axis_aligned(&dir, "voxel-to-world affine (sform/qform)", &what)?;
    let origin = DVec3::new(m[0][3], m[1][3], m[2][3]);
    crate::volume::check_origin(origin)?;
    if !n.slope.is_finite() || !n.inter.is_finite() {
        return Err(bad(
            &what,
            format!(
                "scl_slope {} / scl_inter {}: must be finite",
                n.slope, n.inter
            ),
        ));
    }
    let scale =
        (n.slope != 0.0 && !(n.slope == 1.0 && n.inter == 0.0)).then_some((n.slope, n.inter));
    if !(n.vox_offset.is_finite() && n.vox_offset >= n.header_len as f64) {
        return Err(bad(
            &what,
            format!(
                "vox_offset {}: must be at least the header size {}",
                n.vox_offset, n.header_len
            ),
        ));
    }
    if n.vox_offset > MAX_NIFTI_VOX_OFFSET as f64 {
        return Err(SurfaceError::OverLimit {
            what,
            field: "vox_offset",
            value: n.vox_offset.to_string(),
            limit: MAX_NIFTI_VOX_OFFSET.to_string(),
            reason: "only header extensions lie before the data",
        });
    }
    let skip = n.vox_offset as u64 - n.header_len;
    let expected = file_bytes(dims, t)?;
    let skipped = std::io::copy(&mut (&mut r).take(skip), &mut std::io::sink())
        .map_err(|e| SurfaceError::io(path, e))?;
    if skipped < skip {
        return Err(SurfaceError::Truncated {
            what: format!("{what}: header extensions (vox_offset {})", n.vox_offset),
            expected: skip,
            found: skipped,
        });
    }
    let bytes = read_exact_len(r, expected, &what, path)?;
    decode_file_type(&bytes, t, dims, n.order, spacing, origin, scale)
}
