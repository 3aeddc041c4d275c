//! NRRD volumes (teem's "nearly raw raster data"): attached (`.nrrd`) and detached
//! (`.nhdr` + data file) headers, `raw` and `gzip` encodings, uint8/uint16/int16/float/
//! double voxels, 3 dimensions.
//!
//! Geometry: `spacings` or a diagonal `space directions` give the spacing; `space origin`
//! gives the origin (world position of the centre of the first voxel).

use super::raw::{read_exact_len, volume_bytes};
use super::voxel::{AnyVolume, ByteOrder, Voxel, VoxelType, decode_any, encode_volume};
use crate::error::{Result, SurfaceError};
use crate::volume::Volume;
use flate2::read::GzDecoder;
use glam::DVec3;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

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
            }
            _ => {}
        }
    }
    Ok(h)
}

/// Reads an NRRD volume (attached or detached header; raw or gzip data).
pub fn read_nrrd(path: impl AsRef<Path>) -> Result<AnyVolume> {
    let path = path.as_ref();
    let what = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| SurfaceError::io(path, e))?;
    let mut reader = BufReader::new(f);
    // Read header lines by hand so the reader stays positioned at the data.
    let mut header_lines = Vec::new();
    loop {
        let mut raw = Vec::new();
        let n = reader
            .read_until(b'\n', &mut raw)
            .map_err(|e| SurfaceError::io(path, e))?;
        if n == 0 {
            break;
        }
        if header_lines.is_empty() && !raw.starts_with(b"NRRD") {
            header_lines.push(Ok(
                String::from_utf8_lossy(&raw[..raw.len().min(16)]).into_owned()
            ));
            break;
        }
        let line = String::from_utf8_lossy(&raw)
            .trim_end_matches(['\n', '\r'])
            .to_string();
        let end = line.is_empty();
        header_lines.push(Ok(line));
        if end || header_lines.len() > 10_000 {
            break;
        }
    }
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
    let expected = volume_bytes(dims, t)?;
    let (data_path, mut data): (std::path::PathBuf, Box<dyn BufRead>) = match &h.data_file {
        None => (path.to_path_buf(), Box::new(reader)),
        Some(name) => {
            let p = path.parent().unwrap_or(Path::new(".")).join(name);
            let f = std::fs::File::open(&p).map_err(|e| SurfaceError::io(&p, e))?;
            (p, Box::new(BufReader::new(f)))
        }
    };
    let data_what = data_path.display().to_string();
    for _ in 0..h.line_skip {
        let mut skip = Vec::new();
        data.read_until(b'\n', &mut skip)
            .map_err(|e| SurfaceError::io(&data_path, e))?;
    }
    let bytes = match h.encoding {
        NrrdEncoding::Raw => {
            if h.byte_skip == -1 {
                // The data are the last `expected` bytes.
                let mut all = Vec::new();
                data.read_to_end(&mut all)
                    .map_err(|e| SurfaceError::io(&data_path, e))?;
                if (all.len() as u64) < expected {
                    return Err(SurfaceError::Truncated {
                        what: data_what,
                        expected,
                        found: all.len() as u64,
                    });
                }
                all.split_off(all.len() - expected as usize)
            } else {
                std::io::copy(
                    &mut (&mut data).take(h.byte_skip as u64),
                    &mut std::io::sink(),
                )
                .map_err(|e| SurfaceError::io(&data_path, e))?;
                read_exact_len(data, expected, &data_what, &data_path)?
            }
        }
        NrrdEncoding::Gzip => {
            if h.byte_skip < 0 {
                return Err(SurfaceError::BadHeader {
                    what,
                    reason: "byte skip -1 is not allowed with gzip encoding".into(),
                });
            }
            std::io::copy(
                &mut (&mut data).take(h.byte_skip as u64),
                &mut std::io::sink(),
            )
            .map_err(|e| SurfaceError::io(&data_path, e))?;
            read_exact_len(GzDecoder::new(data), expected, &data_what, &data_path)?
        }
    };
    decode_any(&bytes, t, dims, h.order, h.spacing, h.origin)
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
    let raw = encode_volume(v, ByteOrder::Little);
    let payload = match encoding {
        NrrdEncoding::Raw => raw,
        NrrdEncoding::Gzip => {
            let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
            enc.write_all(&raw).map_err(|e| SurfaceError::io(path, e))?;
            enc.finish().map_err(|e| SurfaceError::io(path, e))?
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
        std::fs::write(&data_path, payload).map_err(|e| SurfaceError::io(&data_path, e))?;
        std::fs::write(path, header).map_err(|e| SurfaceError::io(path, e))
    } else {
        header.push('\n');
        let mut bytes = header.into_bytes();
        bytes.extend_from_slice(&payload);
        std::fs::write(path, bytes).map_err(|e| SurfaceError::io(path, e))
    }
}
