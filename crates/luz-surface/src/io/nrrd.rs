//! NRRD volumes (teem's "nearly raw raster data"): attached (`.nrrd`) and detached
//! (`.nhdr` + data file) headers, `raw` and `gzip` encodings, uint8/uint16/int16/float/
//! double voxels, 3 dimensions.
//!
//! Geometry: `spacings` or a diagonal `space directions` give the spacing; `space origin`
//! gives the origin (world position of the centre of the first voxel).

use super::in_place::VoxelFile;
use super::raw::{read_any, volume_bytes, write_voxels};
use super::voxel::{AnyVolume, ByteOrder, Voxel, VoxelType, decode_any};
use crate::error::{Result, SurfaceError};
use crate::volume::Volume;
use flate2::read::GzDecoder;
use glam::DVec3;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

/// Most header lines read before the blank line that ends an NRRD header (real headers
/// have tens; teem's own writer emits fewer than 40).
pub const MAX_HEADER_LINES: usize = 10_000;
/// Longest header line, in bytes (a line holds one field; the longest, `space
/// directions`, is under 200 bytes).
pub const MAX_HEADER_LINE_BYTES: usize = 64 << 10;
/// Largest `line skip`: the lines skipped are text before the data (a foreign header); a
/// million covers any such text while a file of far fewer lines ends the skip at once.
pub const MAX_LINE_SKIP: usize = 1_000_000;
/// Largest `byte skip` (1 TiB): bytes skipped before the data must exist in the file, so
/// the skip also stops at its end; the bound keeps the arithmetic far from overflow.
pub const MAX_BYTE_SKIP: i64 = 1 << 40;

/// Data encoding of an NRRD file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NrrdEncoding {
    /// Raw bytes.
    #[default]
    Raw,
    /// gzip-compressed bytes.
    Gzip,
}

struct Header {
    t: Option<VoxelType>,
    dims: Option<[usize; 3]>,
    order: ByteOrder,
    encoding: NrrdEncoding,
    data_file: Option<String>,
    spacing: DVec3,
    origin: DVec3,
    line_skip: usize,
    byte_skip: i64,
    /// Which of `spacings` and `space directions` gave the spacing (the format allows
    /// one of them).
    spacing_field: Option<&'static str>,
}

fn parse_vector(s: &str) -> Option<DVec3> {
    let inner = s.trim().strip_prefix('(')?.strip_suffix(')')?;
    let v: Vec<f64> = inner
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .ok()?;
    (v.len() == 3).then(|| DVec3::new(v[0], v[1], v[2]))
}

fn parse_header(
    lines: &mut dyn Iterator<Item = std::io::Result<String>>,
    what: &str,
    path: &Path,
) -> Result<Header> {
    let bad = |reason: String| SurfaceError::BadHeader {
        what: what.to_string(),
        reason,
    };
    let magic = lines
        .next()
        .transpose()
        .map_err(|e| SurfaceError::io(path, e))?
        .unwrap_or_default();
    if !magic.starts_with("NRRD000") {
        return Err(bad(format!(
            "first line {magic:?} is not an NRRD magic (NRRD0001…NRRD0005)"
        )));
    }
    let mut h = Header {
        t: None,
        dims: None,
        order: ByteOrder::Little,
        encoding: NrrdEncoding::Raw,
        data_file: None,
        spacing: DVec3::ONE,
        origin: DVec3::ZERO,
        line_skip: 0,
        byte_skip: 0,
        spacing_field: None,
    };
    for line in lines {
        let line = line.map_err(|e| SurfaceError::io(path, e))?;
        let line = line.trim_end_matches('\r');
        if line.is_empty() {
            break;
        }
        if line.starts_with('#') || line.contains(":=") {
            continue;
        }
        let Some((key, value)) = line.split_once(':') else {
            return Err(bad(format!("line {line:?} is not `field: value`")));
        };
        let value = value.trim();
        match key.trim().to_ascii_lowercase().as_str() {
            "type" => h.t = Some(VoxelType::parse(value)?),
            "dimension" if value != "3" => {
                return Err(bad(format!(
                    "dimension {value}: only 3-dimensional volumes are supported"
                )));
            }
            "sizes" => {
                let s: Vec<usize> = value
                    .split_whitespace()
                    .map(|x| x.parse::<usize>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| {
                        bad(format!(
                            "sizes {value:?}: expected three non-negative integers"
                        ))
                    })?;
                if s.len() != 3 {
                    return Err(bad(format!("sizes {value:?}: expected three sizes")));
                }
                h.dims = Some([s[0], s[1], s[2]]);
            }
            "endian" => h.order = ByteOrder::parse(value)?,
            "encoding" => {
                h.encoding = match value.to_ascii_lowercase().as_str() {
                    "raw" => NrrdEncoding::Raw,
                    "gzip" | "gz" => NrrdEncoding::Gzip,
                    other => {
                        return Err(bad(format!(
                            "encoding {other:?}: only raw and gzip are supported"
                        )));
                    }
                }
            }
            "data file" | "datafile" => {
                if value.starts_with("LIST") || value.contains('%') {
                    return Err(bad(format!(
                        "data file {value:?}: multi-file data is not supported"
                    )));
                }
                h.data_file = Some(value.to_string());
            }
            "spacings" => {
                let s: Vec<f64> = value
                    .split_whitespace()
                    .map(|x| x.parse::<f64>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| bad(format!("spacings {value:?}: expected three numbers")))?;
                if s.len() != 3 {
                    return Err(bad(format!("spacings {value:?}: expected three numbers")));
                }
                one_spacing_field(&mut h, "spacings", &bad)?;
                h.spacing = DVec3::new(s[0], s[1], s[2]);
            }
            "space directions" => {
                let v: Vec<&str> = value.split(')').filter(|s| !s.trim().is_empty()).collect();
                let dirs: Option<Vec<DVec3>> = v
                    .iter()
                    .map(|s| parse_vector(&format!("{})", s.trim())))
                    .collect();
                let dirs = dirs.filter(|d| d.len() == 3).ok_or_else(|| {
                    bad(format!(
                        "space directions {value:?}: expected three (x,y,z) vectors"
                    ))
                })?;
                for (i, d) in dirs.iter().enumerate() {
                    for j in 0..3 {
                        if i != j && d[j].abs() > 1e-9 * d.length() {
                            return Err(bad(format!(
                                "space directions {value:?}: only axis-aligned (diagonal) directions are supported"
                            )));
                        }
                    }
                }
                one_spacing_field(&mut h, "space directions", &bad)?;
                h.spacing = DVec3::new(dirs[0].x.abs(), dirs[1].y.abs(), dirs[2].z.abs());
            }
            "space origin" => {
                h.origin = parse_vector(value)
                    .ok_or_else(|| bad(format!("space origin {value:?}: expected (x,y,z)")))?;
            }
            "line skip" | "lineskip" => {
                h.line_skip = value.parse().map_err(|_| {
                    bad(format!(
                        "line skip {value:?}: expected a non-negative integer"
                    ))
                })?;
                if h.line_skip > MAX_LINE_SKIP {
                    return Err(SurfaceError::OverLimit {
                        what: what.to_string(),
                        field: "line skip",
                        value: value.to_string(),
                        limit: MAX_LINE_SKIP.to_string(),
                        reason: "skipped lines are text before the data; more is not a real file",
                    });
                }
            }
            "byte skip" | "byteskip" => {
                h.byte_skip = value
                    .parse()
                    .map_err(|_| bad(format!("byte skip {value:?}: expected an integer")))?;
                if h.byte_skip < -1 {
                    return Err(bad(format!(
                        "byte skip {value}: must be -1 or non-negative"
                    )));
                }
                if h.byte_skip > MAX_BYTE_SKIP {
                    return Err(SurfaceError::OverLimit {
                        what: what.to_string(),
                        field: "byte skip",
                        value: value.to_string(),
                        limit: MAX_BYTE_SKIP.to_string(),
                        reason: "skipped bytes must exist in the file",
                    });
                }
            }
            _ => {}
        }
    }
    Ok(h)
}

/// Records that `field` gave the spacing; a second spacing field contradicts the first
/// (the NRRD format allows `spacings` or `space directions`, not both; teem refuses both).
fn one_spacing_field(
    h: &mut Header,
    field: &'static str,
    bad: &dyn Fn(String) -> SurfaceError,
) -> Result<()> {
    if let Some(first) = h.spacing_field.replace(field) {
        return Err(bad(format!(
            "{field} and {first} both give the spacing: the format allows one of them"
        )));
    }
    Ok(())
}

/// Reads an NRRD volume (attached or detached header; raw or gzip data).
pub fn read_nrrd(path: impl AsRef<Path>) -> Result<AnyVolume> {
    let path = path.as_ref();
    let what = path.display().to_string();
    let f = luz_io::open(path)?;
    let mut reader = BufReader::new(f);
    let (header_lines, _) = header_lines(&mut reader, &what, path)?;
    let h = parse_header(&mut header_lines.into_iter(), &what, path)?;
    let t = h.t.ok_or_else(|| SurfaceError::BadHeader {
        what: what.clone(),
        reason: "missing `type:` field".into(),
    })?;
    let dims = h.dims.ok_or_else(|| SurfaceError::BadHeader {
        what: what.clone(),
        reason: "missing `sizes:` field".into(),
    })?;
    crate::volume::check_spacing(h.spacing)?;
    crate::volume::check_origin(h.origin)?;
    // `byte skip: -1` keeps the stream's last bytes, then decodes them (two copies).
    let expected = volume_bytes(dims, t, if h.byte_skip == -1 { 2 } else { 1 })?;
    let (data_path, mut data): (std::path::PathBuf, Box<dyn BufRead>) = match &h.data_file {
        None => (path.to_path_buf(), Box::new(reader)),
        Some(name) => {
            let p = path.parent().unwrap_or(Path::new(".")).join(name);
            let f = luz_io::open(&p)?;
            (p, Box::new(BufReader::new(f)))
        }
    };
    let data_what = data_path.display().to_string();
    for done in 0..h.line_skip {
        // Skip one line without keeping it (a line may be long binary text).
        let mut end = false;
        let mut any = false;
        while !end {
            let buf = data
                .fill_buf()
                .map_err(|e| SurfaceError::io(&data_path, e))?;
            if buf.is_empty() {
                break;
            }
            any = true;
            let (used, found) = match buf.iter().position(|&b| b == b'\n') {
                Some(i) => (i + 1, true),
                None => (buf.len(), false),
            };
            data.consume(used);
            end = found;
        }
        let last_line_unterminated = any && done + 1 == h.line_skip;
        if !(end || last_line_unterminated) {
            return Err(SurfaceError::BadHeader {
                what: data_what,
                reason: format!(
                    "line skip {}: the data has only {} line(s)",
                    h.line_skip,
                    done + usize::from(any)
                ),
            });
        }
    }
    let geometry = (h.spacing, h.origin);
    match h.encoding {
        NrrdEncoding::Raw => {
            if h.byte_skip == -1 {
                let bytes = last_bytes(data, expected, &data_what, &data_path)?;
                decode_any(&bytes, t, dims, h.order, h.spacing, h.origin)
            } else {
                skip_bytes(&mut data, h.byte_skip as u64, &data_what, &data_path)?;
                read_any(data, t, dims, h.order, geometry, &data_what, &data_path)
            }
        }
        NrrdEncoding::Gzip => {
            if h.byte_skip < 0 {
                return Err(SurfaceError::BadHeader {
                    what,
                    reason: "byte skip -1 is not allowed with gzip encoding".into(),
                });
            }
            skip_bytes(&mut data, h.byte_skip as u64, &data_what, &data_path)?;
            let gz = GzDecoder::new(data);
            read_any(gz, t, dims, h.order, geometry, &data_what, &data_path)
        }
    }
}

/// The header lines of the NRRD file read by `reader` (from its start), through the blank
/// line that ends them, read by hand so that the reader stays at the data; and the bytes
/// they took.
fn header_lines(
    reader: &mut BufReader<std::fs::File>,
    what: &str,
    path: &Path,
) -> Result<(Vec<std::io::Result<String>>, u64)> {
    let mut header_lines = Vec::new();
    let mut bytes = 0u64;
    loop {
        let mut raw = Vec::new();
        let n = (&mut *reader)
            .take(MAX_HEADER_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut raw)
            .map_err(|e| SurfaceError::io(path, e))?;
        if n == 0 {
            break;
        }
        bytes += n as u64;
        if header_lines.is_empty() && !raw.starts_with(b"NRRD") {
            header_lines.push(Ok(
                String::from_utf8_lossy(&raw[..raw.len().min(16)]).into_owned()
            ));
            break;
        }
        if n > MAX_HEADER_LINE_BYTES {
            return Err(SurfaceError::OverLimit {
                what: what.to_string(),
                field: "header line length",
                value: format!("more than {MAX_HEADER_LINE_BYTES} bytes"),
                limit: format!("{MAX_HEADER_LINE_BYTES} bytes"),
                reason: "a header line holds one field",
            });
        }
        let line = String::from_utf8_lossy(&raw)
            .trim_end_matches(['\n', '\r'])
            .to_string();
        let end = line.is_empty();
        header_lines.push(Ok(line));
        if end {
            break;
        }
        if header_lines.len() > MAX_HEADER_LINES {
            return Err(SurfaceError::OverLimit {
                what: what.to_string(),
                field: "header lines",
                value: format!("more than {MAX_HEADER_LINES}"),
                limit: MAX_HEADER_LINES.to_string(),
                reason: "an NRRD header has tens of lines before the blank line",
            });
        }
    }
    Ok((header_lines, bytes))
}

/// The NRRD file `path` read in place, when its voxels can be: raw encoding and no
/// `line skip`; `None` otherwise (gzip, or lines to skip, read whole by [`read_nrrd`]).
/// The voxels are in the file itself after its header, or in its detached `data file`,
/// after `byte skip` bytes (or at its end for `byte skip: -1`).
pub(crate) fn in_place(path: &Path) -> Result<Option<VoxelFile>> {
    let what = path.display().to_string();
    let mut reader = BufReader::new(luz_io::open(path)?);
    let (lines, header_bytes) = header_lines(&mut reader, &what, path)?;
    let h = parse_header(&mut lines.into_iter(), &what, path)?;
    let (Some(t), Some(dims)) = (h.t, h.dims) else {
        return Ok(None); // read_nrrd names what is missing
    };
    if h.encoding != NrrdEncoding::Raw || h.line_skip > 0 {
        return Ok(None);
    }
    crate::volume::check_spacing(h.spacing)?;
    crate::volume::check_origin(h.origin)?;
    let (data, start) = match &h.data_file {
        None => (path.to_path_buf(), header_bytes),
        Some(name) => (path.parent().unwrap_or(Path::new(".")).join(name), 0),
    };
    let expected = luz_io::bytes_for(&what, &dims, t.size())?;
    let offset = if h.byte_skip == -1 {
        let len = luz_io::open(&data)?
            .metadata()
            .map_err(|e| SurfaceError::io(&data, e))?
            .len();
        len.checked_sub(expected).ok_or(SurfaceError::Truncated {
            what: data.display().to_string(),
            expected,
            found: len,
        })?
    } else {
        start + h.byte_skip as u64
    };
    Ok(Some(VoxelFile {
        path: data,
        offset,
        dims,
        voxel_type: t,
        order: h.order,
        spacing: h.spacing,
        origin: h.origin,
    }))
}

/// Skips `n` bytes; a file that ends first is [`SurfaceError::Truncated`].
fn skip_bytes(data: &mut dyn BufRead, n: u64, what: &str, path: &Path) -> Result<()> {
    let skipped = std::io::copy(&mut data.take(n), &mut std::io::sink())
        .map_err(|e| SurfaceError::io(path, e))?;
    if skipped < n {
        return Err(SurfaceError::Truncated {
            what: format!("{what}: byte skip {n}"),
            expected: n,
            found: skipped,
        });
    }
    Ok(())
}

/// The last `expected` bytes of the stream (`byte skip: -1`), holding at most about twice
/// that in memory whatever the stream's length.
fn last_bytes(mut data: impl Read, expected: u64, what: &str, path: &Path) -> Result<Vec<u8>> {
    let keep = usize::try_from(expected).unwrap_or(usize::MAX);
    let cap = keep.saturating_mul(2).saturating_add(1 << 16);
    let mut all = luz_io::try_with_capacity(&format!("{what}: voxel data"), cap)?;
    let mut block = vec![0u8; 1 << 16];
    loop {
        let n = data
            .read(&mut block)
            .map_err(|e| SurfaceError::io(path, e))?;
        if n == 0 {
            break;
        }
        if all.len() + n > cap {
            let drop = all.len() - keep.min(all.len());
            all.drain(..drop);
        }
        all.extend_from_slice(&block[..n]);
    }
    if (all.len() as u64) < expected {
        return Err(SurfaceError::Truncated {
            what: what.to_string(),
            expected,
            found: all.len() as u64,
        });
    }
    Ok(all.split_off(all.len() - keep))
}

/// Writes an NRRD volume. With `detached`, the header goes to `path` (conventionally
/// `.nhdr`) and the data to `path` with extension `.raw` or `.raw.gz`; otherwise both go
/// to `path` (`.nrrd`). The byte order written is little-endian.
pub fn write_nrrd<T: Voxel>(
    path: impl AsRef<Path>,
    v: &Volume<T>,
    encoding: NrrdEncoding,
    detached: bool,
) -> Result<()> {
    let path = path.as_ref();
    let [nx, ny, nz] = v.dims();
    let s = v.spacing();
    let o = v.origin();
    let mut header = format!(
        "NRRD0004\n# written by luz-surface\ntype: {}\ndimension: 3\nsizes: {nx} {ny} {nz}\n\
         space: right-anterior-superior\nspace directions: ({},0,0) (0,{},0) (0,0,{})\n\
         space origin: ({},{},{})\nkinds: domain domain domain\nendian: little\nencoding: {}\n",
        T::TYPE.nrrd_name(),
        s.x,
        s.y,
        s.z,
        o.x,
        o.y,
        o.z,
        match encoding {
            NrrdEncoding::Raw => "raw",
            NrrdEncoding::Gzip => "gzip",
        }
    );
    let write_payload = |w: &mut luz_io::AtomicFile| -> std::io::Result<()> {
        match encoding {
            NrrdEncoding::Raw => write_voxels(w, v, ByteOrder::Little),
            NrrdEncoding::Gzip => {
                let mut enc = flate2::write::GzEncoder::new(w, flate2::Compression::fast());
                write_voxels(&mut enc, v, ByteOrder::Little)?;
                enc.finish().map(|_| ())
            }
        }
    };
    if detached {
        let data_path = path.with_extension(match encoding {
            NrrdEncoding::Raw => "raw",
            NrrdEncoding::Gzip => "raw.gz",
        });
        let name = data_path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        header.push_str(&format!("data file: {name}\n"));
        // The data first: a header is never left pointing at missing data.
        luz_io::write_with(&data_path, write_payload)?;
        Ok(luz_io::write_bytes(path, header.as_bytes())?)
    } else {
        header.push('\n');
        Ok(luz_io::write_with(path, |w| {
            w.write_all(header.as_bytes())?;
            write_payload(w)
        })?)
    }
}
