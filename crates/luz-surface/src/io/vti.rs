//! VTK ImageData (`.vti`, VTK's XML format, ParaView's default for volumes).
//!
//! Read: `WholeExtent`, `Origin`, `Spacing` and `Direction` (which must be axis-aligned: a
//! diagonal of ±1) of the `ImageData` element; one `Piece` covering the whole extent; the
//! point-data array named by `PointData Scalars=` (else the first), one component, of type
//! Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32 or Float64 (Int8 kept as int16, the
//! 32-bit integers as float64, exactly). Data formats: `ascii`, `binary` (base64 with the
//! UInt32 or UInt64 size header, `header_type`), `appended` (raw or base64
//! `AppendedData`), each optionally compressed by `vtkZLibDataCompressor` (the block
//! header: block count, block size, last block size, compressed sizes). Little- and
//! big-endian files. The origin of the volume is the world position of the first point,
//! `Origin + extent start · Spacing`.

use super::metaimage::{FileType, check_axis_aligned, decode_file_type, file_bytes, numbers};
use super::voxel::{AnyVolume, ByteOrder};
use crate::error::{Result, SurfaceError};
use base64::Engine;
use glam::DVec3;
use quick_xml::events::{BytesStart, Event};
use std::io::Read;
use std::path::Path;

/// Largest `.vti` file read, in bytes (1 TiB; the whole file is held in memory, so the
/// memory check is the tighter bound on most machines).
pub const MAX_VTI_BYTES: u64 = 1 << 40;

/// Largest number of compressed blocks in one array's header (VTK's blocks are 32 KiB of
/// data; 2^32 blocks is 128 TiB).
const MAX_BLOCKS: u64 = 1 << 32;

fn bad(what: &str, reason: String) -> SurfaceError {
    SurfaceError::BadHeader {
        what: what.to_string(),
        reason,
    }
}

#[derive(Default, Clone)]
struct Array {
    t: String,
    name: String,
    components: String,
    format: String,
    offset: Option<String>,
    text: Vec<u8>,
}

struct Doc {
    order: ByteOrder,
    header64: bool,
    compressed: bool,
    extent: Option<[f64; 6]>,
    origin: DVec3,
    spacing: DVec3,
    pieces: usize,
    piece_extent: Option<String>,
    scalars: Option<String>,
    arrays: Vec<Array>,
    cell_arrays: usize,
}

fn attrs(e: &BytesStart<'_>, what: &str) -> Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| bad(what, format!("XML attribute: {err}")))?;
        let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let value = String::from_utf8_lossy(&a.value).into_owned();
        out.push((key, value));
    }
    Ok(out)
}

fn parse_xml(xml: &[u8], what: &str) -> Result<Doc> {
    let mut doc = Doc {
        order: ByteOrder::Little,
        header64: false,
        compressed: false,
        extent: None,
        origin: DVec3::ZERO,
        spacing: DVec3::ONE,
        pieces: 0,
        piece_extent: None,
        scalars: None,
        arrays: Vec::new(),
        cell_arrays: 0,
    };
    let mut reader = quick_xml::Reader::from_reader(xml);
    let mut buf = Vec::new();
    let mut seen_root = false;
    let mut in_point = false;
    let mut in_cell = false;
    let mut current: Option<Array> = None;
    loop {
        let ev = reader
            .read_event_into(&mut buf)
            .map_err(|e| bad(what, format!("XML: {e}")))?;
        let (start, empty) = match &ev {
            Event::Start(e) => (Some(e.clone().into_owned()), false),
            Event::Empty(e) => (Some(e.clone().into_owned()), true),
            _ => (None, false),
        };
        if let Some(e) = start {
            let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
            let a = attrs(&e, what)?;
            let get = |k: &str| a.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone());
            match name.as_str() {
                "VTKFile" => {
                    seen_root = true;
                    if let Some(t) = get("type")
                        && t != "ImageData"
                    {
                        return Err(bad(
                            what,
                            format!("VTKFile type {t:?}: only ImageData is supported"),
                        ));
                    }
                    doc.order = match get("byte_order").as_deref() {
                        None | Some("LittleEndian") => ByteOrder::Little,
                        Some("BigEndian") => ByteOrder::Big,
                        Some(o) => {
                            return Err(bad(
                                what,
                                format!("byte_order {o:?}: expected LittleEndian or BigEndian"),
                            ));
                        }
                    };
                    doc.header64 = match get("header_type").as_deref() {
                        None | Some("UInt32") => false,
                        Some("UInt64") => true,
                        Some(h) => {
                            return Err(bad(
                                what,
                                format!("header_type {h:?}: expected UInt32 or UInt64"),
                            ));
                        }
                    };
                    doc.compressed = match get("compressor").as_deref() {
                        None | Some("") => false,
                        Some("vtkZLibDataCompressor") => true,
                        Some(c) => {
                            return Err(bad(
                                what,
                                format!(
                                    "compressor {c:?}: only vtkZLibDataCompressor is supported \
                                     (save without compression or with zlib)"
                                ),
                            ));
                        }
                    };
                }
                "ImageData" => {
                    let ext = get("WholeExtent")
                        .ok_or_else(|| bad(what, "ImageData without WholeExtent".into()))?;
                    doc.extent = Some(numbers::<6>(&ext, "WholeExtent", what)?);
                    if let Some(o) = get("Origin") {
                        doc.origin = DVec3::from_array(numbers::<3>(&o, "Origin", what)?);
                    }
                    if let Some(s) = get("Spacing") {
                        doc.spacing = DVec3::from_array(numbers::<3>(&s, "Spacing", what)?);
                    }
                    if let Some(d) = get("Direction") {
                        check_axis_aligned(
                            &numbers::<9>(&d, "Direction", what)?,
                            "Direction",
                            what,
                        )?;
                    }
                }
                "Piece" => {
                    doc.pieces += 1;
                    doc.piece_extent = get("Extent");
                }
                "PointData" => {
                    in_point = !empty;
                    doc.scalars = get("Scalars");
                }
                "CellData" => in_cell = !empty,
                "DataArray" if in_point => {
                    let arr = Array {
                        t: get("type").unwrap_or_default(),
                        name: get("Name").unwrap_or_default(),
                        components: get("NumberOfComponents").unwrap_or_else(|| "1".into()),
                        format: get("format").unwrap_or_default(),
                        offset: get("offset"),
                        text: Vec::new(),
                    };
                    if empty {
                        doc.arrays.push(arr);
                    } else {
                        current = Some(arr);
                    }
                }
                "DataArray" if in_cell => doc.cell_arrays += 1,
                "AppendedData" => break,
                _ => {}
            }
            continue;
        }
        match ev {
            Event::Text(t) => {
                if let Some(c) = current.as_mut() {
                    c.text.extend_from_slice(t.as_ref());
                }
            }
            Event::CData(t) => {
                if let Some(c) = current.as_mut() {
                    c.text.extend_from_slice(t.as_ref());
                }
            }
            Event::End(e) => match e.name().as_ref() {
                b"DataArray" => {
                    if let Some(c) = current.take() {
                        doc.arrays.push(c);
                    }
                }
                b"PointData" => in_point = false,
                b"CellData" => in_cell = false,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    if !seen_root {
        return Err(bad(what, "no VTKFile element: not a VTK XML file".into()));
    }
    Ok(doc)
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

fn uint(b: &[u8], header64: bool, order: ByteOrder) -> u64 {
    let n = if header64 { 8 } else { 4 };
    let mut a = [0u8; 8];
    a[..n].copy_from_slice(&b[..n]);
    if order == ByteOrder::Big {
        a[..n].reverse();
    }
    u64::from_le_bytes(a)
}

fn b64(text: &[u8], what: &str) -> Result<Vec<u8>> {
    base64::engine::general_purpose::STANDARD
        .decode(text)
        .map_err(|e| bad(what, format!("base64 data: {e}")))
}

fn b64_chars(bytes: u64) -> u64 {
    bytes.div_ceil(3).saturating_mul(4)
}

fn slice<'a>(s: &'a [u8], from: u64, len: u64, what: &str) -> Result<&'a [u8]> {
    let end = from.saturating_add(len);
    if end > s.len() as u64 {
        return Err(SurfaceError::Truncated {
            what: what.to_string(),
            expected: end,
            found: s.len() as u64,
        });
    }
    Ok(&s[from as usize..end as usize])
}

/// Checks the block header of a zlib-compressed array and gives the compressed sizes.
fn block_sizes(
    header: &[u8],
    hb: usize,
    d: &Doc,
    expected: u64,
    what: &str,
) -> Result<(u64, u64, Vec<u64>)> {
    let nb = uint(header, d.header64, d.order);
    let bs = uint(&header[hb..], d.header64, d.order);
    let last = uint(&header[2 * hb..], d.header64, d.order);
    let total = match nb {
        0 => 0,
        _ => (nb - 1)
            .saturating_mul(bs)
            .saturating_add(if last == 0 { bs } else { last }),
    };
    if total != expected || (last > bs) {
        return Err(SurfaceError::WrongSize {
            what: format!(
                "{what}: compressed array (block header {nb} blocks of {bs}, last {last})"
            ),
            expected,
            found: total,
            at_least: false,
        });
    }
    let sizes = (0..nb as usize)
        .map(|i| uint(&header[(3 + i) * hb..], d.header64, d.order))
        .collect();
    Ok((bs, last, sizes))
}

fn inflate(
    data: &[u8],
    sizes: &[u64],
    bs: u64,
    last: u64,
    expected: u64,
    what: &str,
) -> Result<Vec<u8>> {
    let mut out: Vec<u8> =
        luz_io::try_with_capacity(&format!("{what}: voxel data"), expected as usize)?;
    let mut at = 0u64;
    for (i, &c) in sizes.iter().enumerate() {
        let block = slice(data, at, c, what)?;
        at += c;
        let want = if i + 1 == sizes.len() && last != 0 {
            last
        } else {
            bs
        };
        let before = out.len();
        // One byte more than declared is read, so a block that inflates to more is an
        // error instead of being cut silently; the stream must also fill exactly its
        // declared compressed size.
        let mut z = flate2::read::ZlibDecoder::new(block);
        (&mut z)
            .take(want + 1)
            .read_to_end(&mut out)
            .map_err(|e| bad(what, format!("zlib block {i}: {e}")))?;
        let got = (out.len() - before) as u64;
        if got > want {
            return Err(SurfaceError::WrongSize {
                what: format!("{what}: zlib block {i} (declared block size)"),
                expected: want,
                found: got,
                at_least: true,
            });
        }
        if got < want {
            return Err(SurfaceError::Truncated {
                what: format!("{what}: zlib block {i} (declared block size)"),
                expected: want,
                found: got,
            });
        }
        // The stream has ended here (nothing more to inflate); its bytes must be the
        // compressed size the header declares.
        let mut probe = [0u8; 1];
        let more = z
            .read(&mut probe)
            .map_err(|e| bad(what, format!("zlib block {i}: {e}")))?;
        if more != 0 || z.total_in() != c {
            return Err(bad(
                what,
                format!(
                    "zlib block {i}: the header declares {c} compressed bytes, the zlib stream has {}",
                    z.total_in()
                ),
            ));
        }
    }
    Ok(out)
}

fn max_blocks(nb: u64, what: &str) -> Result<()> {
    if nb > MAX_BLOCKS {
        return Err(SurfaceError::OverLimit {
            what: what.to_string(),
            field: "compressed block count",
            value: nb.to_string(),
            limit: MAX_BLOCKS.to_string(),
            reason: "VTK's blocks hold 32 KiB each; more is not a real file",
        });
    }
    Ok(())
}

/// Decodes raw (appended) array bytes starting at the array's offset.
fn from_raw(s: &[u8], d: &Doc, expected: u64, what: &str) -> Result<Vec<u8>> {
    let hb = if d.header64 { 8 } else { 4 };
    let first = slice(s, 0, hb as u64, what)?;
    if d.compressed {
        let nb = uint(first, d.header64, d.order);
        max_blocks(nb, what)?;
        let h = slice(s, 0, (3 + nb) * hb as u64, what)?;
        let (bs, last, sizes) = block_sizes(h, hb, d, expected, what)?;
        let rest = &s[h.len()..];
        inflate(rest, &sizes, bs, last, expected, what)
    } else {
        let size = uint(first, d.header64, d.order);
        check_size(size, expected, what)?;
        Ok(slice(s, hb as u64, size, what)?.to_vec())
    }
}

fn check_size(size: u64, expected: u64, what: &str) -> Result<()> {
    if size != expected {
        return Err(SurfaceError::WrongSize {
            what: format!("{what}: array size header"),
            expected,
            found: size,
            at_least: false,
        });
    }
    Ok(())
}

/// Decodes base64 array text (whitespace removed) starting at the array.
fn from_base64(t: &[u8], d: &Doc, expected: u64, what: &str) -> Result<Vec<u8>> {
    let hb = if d.header64 { 8 } else { 4 };
    let n = b64_chars(hb as u64);
    let first = b64(slice(t, 0, n, what)?, what)?;
    if first.len() < hb {
        return Err(bad(what, "base64 array header too short".into()));
    }
    if d.compressed {
        let nb = uint(&first, d.header64, d.order);
        max_blocks(nb, what)?;
        let hchars = b64_chars((3 + nb) * hb as u64);
        let header = b64(slice(t, 0, hchars, what)?, what)?;
        if header.len() < (3 + nb as usize) * hb {
            return Err(bad(what, "base64 block header too short".into()));
        }
        let (bs, last, sizes) = block_sizes(&header, hb, d, expected, what)?;
        let c = sizes.iter().fold(0u64, |a, &b| a.saturating_add(b));
        let data = b64(slice(t, hchars, b64_chars(c), what)?, what)?;
        inflate(&data, &sizes, bs, last, expected, what)
    } else {
        let size = uint(&first, d.header64, d.order);
        check_size(size, expected, what)?;
        let chunk = &t[..n as usize];
        let (mut data, skip) = if chunk.contains(&b'=') || hb % 3 == 0 {
            (b64(slice(t, n, b64_chars(size), what)?, what)?, 0)
        } else {
            let all = b64(slice(t, 0, b64_chars(hb as u64 + size), what)?, what)?;
            (all, hb)
        };
        if (data.len() as u64) < skip as u64 + size {
            return Err(SurfaceError::Truncated {
                what: format!("{what}: base64 data"),
                expected: size,
                found: data.len().saturating_sub(skip) as u64,
            });
        }
        data.truncate(skip + size as usize);
        data.drain(..skip);
        Ok(data)
    }
}

fn ascii(text: &[u8], t: FileType, count: usize, what: &str) -> Result<Vec<u8>> {
    let text =
        std::str::from_utf8(text).map_err(|_| bad(what, "ascii data is not UTF-8".into()))?;
    let mut out: Vec<u8> =
        luz_io::try_with_capacity(&format!("{what}: voxel data"), count * t.size())?;
    let mut n = 0usize;
    for tok in text.split_ascii_whitespace() {
        n += 1;
        if n > count {
            break;
        }
        let e = || bad(what, format!("ascii value {tok:?} is not a {t:?}"));
        match t {
            FileType::U8 => out.extend(tok.parse::<u8>().map_err(|_| e())?.to_le_bytes()),
            FileType::I8 => out.extend(tok.parse::<i8>().map_err(|_| e())?.to_le_bytes()),
            FileType::U16 => out.extend(tok.parse::<u16>().map_err(|_| e())?.to_le_bytes()),
            FileType::I16 => out.extend(tok.parse::<i16>().map_err(|_| e())?.to_le_bytes()),
            FileType::U32 => out.extend(tok.parse::<u32>().map_err(|_| e())?.to_le_bytes()),
            FileType::I32 => out.extend(tok.parse::<i32>().map_err(|_| e())?.to_le_bytes()),
            FileType::F32 => out.extend(tok.parse::<f32>().map_err(|_| e())?.to_le_bytes()),
            FileType::F64 => out.extend(tok.parse::<f64>().map_err(|_| e())?.to_le_bytes()),
        }
    }
    if n != count {
        return Err(SurfaceError::WrongSize {
            what: format!("{what}: ascii values"),
            expected: count as u64,
            found: n as u64,
            at_least: n > count,
        });
    }
    Ok(out)
}

/// Reads a VTK ImageData volume (`.vti`); module docs for what is supported.
pub fn read_vti(path: impl AsRef<Path>) -> Result<AnyVolume> {
    let path = path.as_ref();
    luz_io::check_input_file(path)?;
    let what = path.display().to_string();
    let f = luz_io::open(path)?;
    let len = f.metadata().map_err(|e| SurfaceError::io(path, e))?.len();
    if len > MAX_VTI_BYTES {
        return Err(SurfaceError::OverLimit {
            what,
            field: "file size",
            value: len.to_string(),
            limit: MAX_VTI_BYTES.to_string(),
            reason: "the whole file is held in memory",
        });
    }
    super::check_memory_times([len.max(1) as usize, 1, 1], 1, 1)?;
    // Read with the bound, whatever length the file reports (it could grow meanwhile).
    let bytes = luz_io::read_limited(path, MAX_VTI_BYTES)?;
    let (xml, appended) = match find(&bytes, b"<AppendedData") {
        None => (&bytes[..], None),
        Some(p) => {
            let gt = bytes[p..]
                .iter()
                .position(|&b| b == b'>')
                .ok_or_else(|| bad(&what, "unterminated AppendedData tag".into()))?;
            let tag = String::from_utf8_lossy(&bytes[p..p + gt]).into_owned();
            let raw = !tag.contains("encoding=\"base64\"");
            let us = bytes[p + gt..]
                .iter()
                .position(|&b| b == b'_')
                .ok_or_else(|| {
                    bad(
                        &what,
                        "AppendedData without the `_` that starts the data".into(),
                    )
                })?;
            (&bytes[..p + gt + 1], Some((p + gt + us + 1, raw)))
        }
    };
    let d = parse_xml(xml, &what)?;
    let e = d
        .extent
        .ok_or_else(|| bad(&what, "no ImageData element with a WholeExtent".into()))?;
    let mut dims = [0usize; 3];
    for i in 0..3 {
        let (a, b) = (e[2 * i], e[2 * i + 1]);
        if a.fract() != 0.0 || b.fract() != 0.0 || b < a || b - a >= 1e15 {
            return Err(bad(
                &what,
                format!("WholeExtent {e:?}: expected integers x0 x1 y0 y1 z0 z1 with x0 <= x1"),
            ));
        }
        dims[i] = (b - a) as usize + 1;
    }
    if d.pieces != 1 {
        return Err(bad(
            &what,
            format!(
                "{} pieces: only one piece covering the whole extent is supported",
                d.pieces
            ),
        ));
    }
    if let Some(pe) = &d.piece_extent
        && numbers::<6>(pe, "Piece Extent", &what)? != e
    {
        return Err(bad(
            &what,
            format!("Piece Extent {pe:?} differs from WholeExtent {e:?}"),
        ));
    }
    let arr = match &d.scalars {
        Some(s) => d.arrays.iter().find(|a| &a.name == s),
        None => d.arrays.first(),
    }
    .ok_or_else(|| {
        bad(
            &what,
            if d.cell_arrays > 0 {
                "only cell data: point data (one value per voxel) is needed".into()
            } else {
                "no point-data DataArray".into()
            },
        )
    })?;
    let aw = format!("{what}: DataArray {:?}", arr.name);
    if arr.components.trim() != "1" {
        return Err(bad(
            &aw,
            format!(
                "NumberOfComponents {}: only scalars (1) are supported",
                arr.components
            ),
        ));
    }
    let t = match arr.t.as_str() {
        "Int8" | "Char" => FileType::I8,
        "UInt8" | "UnsignedChar" => FileType::U8,
        "Int16" => FileType::I16,
        "UInt16" => FileType::U16,
        "Int32" => FileType::I32,
        "UInt32" => FileType::U32,
        "Float32" => FileType::F32,
        "Float64" => FileType::F64,
        other => {
            return Err(bad(
                &aw,
                format!(
                    "type {other:?}: supported are Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64"
                ),
            ));
        }
    };
    let spacing = d.spacing;
    crate::volume::check_spacing(spacing)?;
    let origin = d.origin + DVec3::new(e[0], e[2], e[4]) * spacing;
    crate::volume::check_origin(origin)?;
    let expected = file_bytes(dims, t)?;
    let count = dims.iter().product::<usize>();
    let strip = |t: &[u8]| -> Vec<u8> {
        t.iter()
            .copied()
            .filter(|b| !b.is_ascii_whitespace())
            .collect()
    };
    let (data, order) = match arr.format.as_str() {
        "ascii" => (ascii(&arr.text, t, count, &aw)?, ByteOrder::Little),
        "binary" => (from_base64(&strip(&arr.text), &d, expected, &aw)?, d.order),
        "appended" => {
            let (start, raw) =
                appended.ok_or_else(|| bad(&aw, "format appended but no AppendedData".into()))?;
            let off: u64 = arr
                .offset
                .as_deref()
                .unwrap_or("0")
                .trim()
                .parse()
                .map_err(|_| {
                    bad(
                        &aw,
                        format!("offset {:?}: expected a non-negative integer", arr.offset),
                    )
                })?;
            let s = slice(&bytes, start as u64, 0, &aw).map(|_| &bytes[start..])?;
            let s = slice(s, off, 0, &aw).map(|_| &s[off as usize..])?;
            let data = if raw {
                from_raw(s, &d, expected, &aw)?
            } else {
                let end = s
                    .iter()
                    .position(|&b| b == b'<' || b.is_ascii_whitespace())
                    .unwrap_or(s.len());
                from_base64(&s[..end], &d, expected, &aw)?
            };
            (data, d.order)
        }
        other => {
            return Err(bad(
                &aw,
                format!("format {other:?}: expected ascii, binary or appended"),
            ));
        }
    };
    decode_file_type(&data, t, dims, order, spacing, origin, None)
}
