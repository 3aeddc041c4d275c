//! DICOM volumes, read with dicom-rs (`dicom-object` parses, `dicom-pixeldata` decodes):
//! a directory of single-frame slices (a series) or one multi-frame file.
//!
//! * Slices are sorted by Image Position (Patient) (0020,0032) projected on the slice
//!   normal n = row × column of Image Orientation (Patient) (0020,0037), never by file
//!   name. Their gaps along n must agree within [`SLICE_GAP_TOLERANCE`].
//! * Every slice must share Series Instance UID (0020,000E), Rows (0028,0010), Columns
//!   (0028,0011), Pixel Spacing (0028,0030) and orientation; a difference is an error naming
//!   the file and the tag.
//! * Voxels are stored value × Rescale Slope (0028,1053) + Rescale Intercept (0028,1052)
//!   (Hounsfield units for CT) as an f32 volume; slope 1 and intercept 0 when absent.
//! * Geometry: x runs along a row (Columns voxels), y down the columns (Rows voxels), z
//!   along n. Spacing is (column spacing, row spacing, slice gap) from Pixel Spacing and
//!   the positions; the origin is the first slice's Image Position (Patient). The volume
//!   keeps no direction matrix: for oblique orientations the axes are the image's own.
//! * Multi-frame files: frame positions from the Per-frame Functional Groups' Plane
//!   Position, spacing, orientation and rescale from the Shared Functional Groups (or the
//!   top level); without per-frame positions, frames are Spacing Between Slices (0018,0088)
//!   (else Slice Thickness (0018,0050)) apart.
//!
//! Only uncompressed (native) pixel data of one sample per pixel, 8 or 16 bits, is read.

use super::voxel::AnyVolume;
use crate::error::{Result, SurfaceError};
use crate::volume::Volume;
use dicom_object::file::ReadPreamble;
use dicom_object::mem::InMemElement;
use dicom_object::{DefaultDicomObject, InMemDicomObject, OpenFileOptions, Tag};
use dicom_pixeldata::{ConvertOptions, ModalityLutOption, PixelDecoder};
use glam::DVec3;
use ndarray::Array3;
use std::path::{Path, PathBuf};

/// Most files of a series directory (a whole-body CT has a few thousand slices).
pub const MAX_DICOM_FILES: usize = 100_000;
/// Largest slice, in rows or columns (the biggest detectors and whole-slide tiles are
/// under this).
pub const MAX_DICOM_ROWS: u32 = 16_384;
/// Slice gaps may differ from the first gap by this fraction of it (plus 1 µm); more is
/// uneven spacing.
pub const SLICE_GAP_TOLERANCE: f64 = 0.01;

const SERIES_INSTANCE_UID: (Tag, &str) = (Tag(0x0020, 0x000E), "Series Instance UID (0020,000E)");
const ROWS: (Tag, &str) = (Tag(0x0028, 0x0010), "Rows (0028,0010)");
const COLUMNS: (Tag, &str) = (Tag(0x0028, 0x0011), "Columns (0028,0011)");
const PIXEL_SPACING: (Tag, &str) = (Tag(0x0028, 0x0030), "Pixel Spacing (0028,0030)");
const IMAGE_POSITION: (Tag, &str) = (Tag(0x0020, 0x0032), "Image Position (Patient) (0020,0032)");
const IMAGE_ORIENTATION: (Tag, &str) = (
    Tag(0x0020, 0x0037),
    "Image Orientation (Patient) (0020,0037)",
);
const RESCALE_INTERCEPT: (Tag, &str) = (Tag(0x0028, 0x1052), "Rescale Intercept (0028,1052)");
const RESCALE_SLOPE: (Tag, &str) = (Tag(0x0028, 0x1053), "Rescale Slope (0028,1053)");
const NUMBER_OF_FRAMES: (Tag, &str) = (Tag(0x0028, 0x0008), "Number of Frames (0028,0008)");
const SAMPLES_PER_PIXEL: (Tag, &str) = (Tag(0x0028, 0x0002), "Samples per Pixel (0028,0002)");
const BITS_ALLOCATED: (Tag, &str) = (Tag(0x0028, 0x0100), "Bits Allocated (0028,0100)");
const SLICE_THICKNESS: (Tag, &str) = (Tag(0x0018, 0x0050), "Slice Thickness (0018,0050)");
const SPACING_BETWEEN_SLICES: (Tag, &str) =
    (Tag(0x0018, 0x0088), "Spacing Between Slices (0018,0088)");
const PIXEL_DATA: (Tag, &str) = (Tag(0x7FE0, 0x0010), "Pixel Data (7FE0,0010)");
const SHARED_GROUPS: Tag = Tag(0x5200, 0x9229);
const PER_FRAME_GROUPS: Tag = Tag(0x5200, 0x9230);
const PLANE_POSITION_SEQUENCE: Tag = Tag(0x0020, 0x9113);

type Named = (Tag, &'static str);

fn bad(path: &Path, reason: String) -> SurfaceError {
    SurfaceError::BadHeader {
        what: path.display().to_string(),
        reason,
    }
}

fn missing(path: &Path, tag: Named) -> SurfaceError {
    bad(path, format!("missing tag {}", tag.1))
}

/// The element `tag` at the top level or inside the first item of a Shared Functional
/// Groups macro (where Enhanced multi-frame objects keep spacing, orientation, rescale).
fn find(obj: &InMemDicomObject, tag: Tag) -> Option<&InMemElement> {
    if let Ok(Some(e)) = obj.element_opt(tag) {
        return Some(e);
    }
    let shared = obj.element_opt(SHARED_GROUPS).ok().flatten()?;
    let group = shared.items()?.first()?;
    group.iter().find_map(|macro_el| {
        macro_el
            .items()?
            .first()
            .and_then(|item| item.element_opt(tag).ok().flatten())
    })
}

fn floats(obj: &InMemDicomObject, path: &Path, tag: Named, n: usize) -> Result<Option<Vec<f64>>> {
    let Some(e) = find(obj, tag.0) else {
        return Ok(None);
    };
    let v = e
        .to_multi_float64()
        .map_err(|err| bad(path, format!("tag {}: {err}", tag.1)))?;
    if v.len() != n || v.iter().any(|x| !x.is_finite()) {
        return Err(bad(
            path,
            format!("tag {} = {v:?}: expected {n} finite numbers", tag.1),
        ));
    }
    Ok(Some(v))
}

fn required_floats(obj: &InMemDicomObject, path: &Path, tag: Named, n: usize) -> Result<Vec<f64>> {
    floats(obj, path, tag, n)?.ok_or_else(|| missing(path, tag))
}

fn uint(obj: &InMemDicomObject, path: &Path, tag: Named) -> Result<Option<u32>> {
    let Some(e) = find(obj, tag.0) else {
        return Ok(None);
    };
    e.to_int::<u32>()
        .map(Some)
        .map_err(|err| bad(path, format!("tag {}: {err}", tag.1)))
}

/// What one file says about its geometry (read without its pixel data).
#[derive(Debug, Clone)]
struct Header {
    path: PathBuf,
    series: String,
    rows: u32,
    columns: u32,
    frames: u32,
    pixel_spacing: [f64; 2],
    row_dir: DVec3,
    col_dir: DVec3,
    /// One position per frame, when known.
    positions: Option<Vec<DVec3>>,
    /// Frame gap stated by the file (multi-frame files without per-frame positions).
    stated_gap: Option<f64>,
}

/// The file at `path` through luz-io (a FIFO or a device is refused without blocking),
/// buffered, for dicom-rs to parse from its 128-byte preamble on.
fn source(path: &Path) -> Result<std::io::BufReader<std::fs::File>> {
    Ok(std::io::BufReader::new(luz_io::open(path)?))
}

fn open_header(path: &Path) -> Result<DefaultDicomObject> {
    OpenFileOptions::new()
        .read_until(PIXEL_DATA.0)
        .read_preamble(ReadPreamble::Always)
        .from_reader(source(path)?)
        .map_err(|e| bad(path, format!("not a readable DICOM file: {e}")))
}

fn header(path: &Path) -> Result<Header> {
    let obj = open_header(path)?;
    let series = match obj.element_opt(SERIES_INSTANCE_UID.0) {
        Ok(Some(e)) => e
            .to_str()
            .map_err(|err| bad(path, format!("tag {}: {err}", SERIES_INSTANCE_UID.1)))?
            .trim_end_matches(['\0', ' '])
            .to_string(),
        _ => return Err(missing(path, SERIES_INSTANCE_UID)),
    };
    let rows = uint(&obj, path, ROWS)?.ok_or_else(|| missing(path, ROWS))?;
    let columns = uint(&obj, path, COLUMNS)?.ok_or_else(|| missing(path, COLUMNS))?;
    for (v, tag) in [(rows, ROWS), (columns, COLUMNS)] {
        if v == 0 || v > MAX_DICOM_ROWS {
            return Err(SurfaceError::OverLimit {
                what: path.display().to_string(),
                field: tag.1,
                value: v.to_string(),
                limit: format!("1..={MAX_DICOM_ROWS}"),
                reason: "a slice has at least one and at most 16384 rows and columns",
            });
        }
    }
    let frames = match uint(&obj, path, NUMBER_OF_FRAMES) {
        Ok(f) => f.unwrap_or(1),
        // Number of Frames is an IS; some writers leave it blank for single frames.
        Err(_)
            if find(&obj, NUMBER_OF_FRAMES.0).is_some_and(|e| {
                e.to_str()
                    .is_ok_and(|s| s.trim_matches(['\0', ' ']).is_empty())
            }) =>
        {
            1
        }
        Err(e) => return Err(e),
    };
    if frames == 0 {
        return Err(bad(path, format!("tag {} = 0", NUMBER_OF_FRAMES.1)));
    }
    let ps = required_floats(&obj, path, PIXEL_SPACING, 2)?;
    if ps.iter().any(|&s| s <= 0.0) {
        return Err(bad(
            path,
            format!("tag {} = {ps:?}: spacings must be > 0", PIXEL_SPACING.1),
        ));
    }
    let o = required_floats(&obj, path, IMAGE_ORIENTATION, 6)?;
    let row_dir = DVec3::new(o[0], o[1], o[2]);
    let col_dir = DVec3::new(o[3], o[4], o[5]);
    let n = row_dir.cross(col_dir);
    if (row_dir.length() - 1.0).abs() > 1e-3
        || (col_dir.length() - 1.0).abs() > 1e-3
        || row_dir.dot(col_dir).abs() > 1e-3
    {
        return Err(bad(
            path,
            format!(
                "tag {} = {o:?}: the row and column directions must be orthonormal",
                IMAGE_ORIENTATION.1
            ),
        ));
    }
    debug_assert!(n.is_finite());
    let positions = if frames == 1 {
        let p = required_floats(&obj, path, IMAGE_POSITION, 3)?;
        Some(vec![DVec3::new(p[0], p[1], p[2])])
    } else {
        frame_positions(&obj, path, frames)?
    };
    let stated_gap = match floats(&obj, path, SPACING_BETWEEN_SLICES, 1)? {
        Some(g) => Some(g[0]),
        None => floats(&obj, path, SLICE_THICKNESS, 1)?.map(|g| g[0]),
    };
    Ok(Header {
        path: path.to_path_buf(),
        series,
        rows,
        columns,
        frames,
        pixel_spacing: [ps[0], ps[1]],
        row_dir,
        col_dir,
        positions,
        stated_gap,
    })
}

/// Per-frame positions of a multi-frame object (Per-frame Functional Groups → Plane
/// Position Sequence → Image Position (Patient)), or `None` when it has none.
fn frame_positions(obj: &InMemDicomObject, path: &Path, frames: u32) -> Result<Option<Vec<DVec3>>> {
    let Some(per_frame) = obj.element_opt(PER_FRAME_GROUPS).ok().flatten() else {
        return Ok(None);
    };
    let items = per_frame.items().unwrap_or(&[]);
    if items.len() != frames as usize {
        return Err(bad(
            path,
            format!(
                "Per-frame Functional Groups Sequence (5200,9230) has {} items for {} = {frames}",
                items.len(),
                NUMBER_OF_FRAMES.1
            ),
        ));
    }
    let mut out = luz_io::try_with_capacity("DICOM frame positions", items.len())?;
    for (k, item) in items.iter().enumerate() {
        let p = item
            .element_opt(PLANE_POSITION_SEQUENCE)
            .ok()
            .flatten()
            .and_then(|e| e.items()?.first())
            .and_then(|pp| pp.element_opt(IMAGE_POSITION.0).ok().flatten())
            .ok_or_else(|| {
                bad(
                    path,
                    format!(
                        "frame {k}: missing tag {} in Plane Position Sequence (0020,9113)",
                        IMAGE_POSITION.1
                    ),
                )
            })?
            .to_multi_float64()
            .ok()
            .filter(|v| v.len() == 3 && v.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                bad(
                    path,
                    format!(
                        "frame {k}: tag {} is not 3 finite numbers",
                        IMAGE_POSITION.1
                    ),
                )
            })?;
        out.push(DVec3::new(p[0], p[1], p[2]));
    }
    Ok(Some(out))
}

/// The even gap between sorted slice offsets along the normal (their mean), or an error
/// naming the first gap that differs from the first one by more than the tolerance (and
/// the two slices around it).
fn even_gap(offsets: &[f64], what: impl Fn(usize) -> String) -> std::result::Result<f64, String> {
    let gaps: Vec<f64> = offsets.windows(2).map(|w| w[1] - w[0]).collect();
    let first = gaps[0];
    if first.is_nan() || first <= 1e-6 {
        return Err(format!(
            "slices {} and {} lie at the same position along the slice normal (tag {})",
            what(0),
            what(1),
            IMAGE_POSITION.1
        ));
    }
    let tol = SLICE_GAP_TOLERANCE * first + 1e-3;
    for (k, g) in gaps.iter().enumerate() {
        if (g - first).abs() > tol {
            return Err(format!(
                "uneven slice spacing: {} is {g} mm from {} but the first gap is {first} mm \
                 (tolerance {tol} mm; tag {})",
                what(k + 1),
                what(k),
                IMAGE_POSITION.1
            ));
        }
    }
    Ok((offsets[offsets.len() - 1] - offsets[0]) / gaps.len() as f64)
}

fn check_same(first: &Header, h: &Header) -> Result<()> {
    let differ = |tag: &str, a: String, b: String| {
        bad(
            &h.path,
            format!(
                "mixed series: tag {tag} is {b} here but {a} in {}",
                first.path.display()
            ),
        )
    };
    if h.series != first.series {
        return Err(differ(
            SERIES_INSTANCE_UID.1,
            first.series.clone(),
            h.series.clone(),
        ));
    }
    if h.rows != first.rows {
        return Err(differ(ROWS.1, first.rows.to_string(), h.rows.to_string()));
    }
    if h.columns != first.columns {
        return Err(differ(
            COLUMNS.1,
            first.columns.to_string(),
            h.columns.to_string(),
        ));
    }
    let close = |a: DVec3, b: DVec3| (a - b).abs().max_element() <= 1e-4;
    if !close(h.row_dir, first.row_dir) || !close(h.col_dir, first.col_dir) {
        return Err(differ(
            IMAGE_ORIENTATION.1,
            format!("{:?} {:?}", first.row_dir, first.col_dir),
            format!("{:?} {:?}", h.row_dir, h.col_dir),
        ));
    }
    let ps_close = h
        .pixel_spacing
        .iter()
        .zip(first.pixel_spacing)
        .all(|(a, b)| (a - b).abs() <= 1e-6 * b.max(1.0));
    if !ps_close {
        return Err(differ(
            PIXEL_SPACING.1,
            format!("{:?}", first.pixel_spacing),
            format!("{:?}", h.pixel_spacing),
        ));
    }
    Ok(())
}

/// Checks the pixel data element before handing it to the decoder (so that a corrupt
/// length or layout is an error, not a panic), then decodes all frames to f32 with the
/// rescale applied. Nothing of the volume's size is allocated before the pixel data is
/// known to hold it (a header that lies about its size costs no memory).
fn decode_frames(path: &Path, h: &Header) -> Result<Vec<f32>> {
    let obj = OpenFileOptions::new()
        .read_preamble(ReadPreamble::Always)
        .from_reader(source(path)?)
        .map_err(|e| bad(path, format!("not a readable DICOM file: {e}")))?;
    let spp = uint(&obj, path, SAMPLES_PER_PIXEL)?.unwrap_or(1);
    if spp != 1 {
        return Err(bad(
            path,
            format!(
                "tag {} = {spp}: only one sample per pixel (grey images) is supported",
                SAMPLES_PER_PIXEL.1
            ),
        ));
    }
    let bits = uint(&obj, path, BITS_ALLOCATED)?.ok_or_else(|| missing(path, BITS_ALLOCATED))?;
    if bits != 8 && bits != 16 {
        return Err(bad(
            path,
            format!(
                "tag {} = {bits}: only 8 and 16 bits are supported",
                BITS_ALLOCATED.1
            ),
        ));
    }
    // Header values must agree between the two reads (the file could change in between).
    let (rows, cols) = (
        uint(&obj, path, ROWS)?.unwrap_or(0),
        uint(&obj, path, COLUMNS)?.unwrap_or(0),
    );
    if rows != h.rows || cols != h.columns {
        return Err(bad(
            path,
            format!("tags {} and {} changed while reading", ROWS.1, COLUMNS.1),
        ));
    }
    let pixels = obj
        .element_opt(PIXEL_DATA.0)
        .ok()
        .flatten()
        .ok_or_else(|| missing(path, PIXEL_DATA))?;
    let needed = h.rows as u64 * h.columns as u64 * h.frames as u64 * (bits as u64 / 8);
    match pixels.value().to_bytes() {
        // DICOM pads a value of odd length with one byte; anything longer means Rows,
        // Columns, Number of Frames or Bits Allocated do not describe the pixel data.
        Ok(bytes) if (bytes.len() as u64) > needed + needed % 2 => {
            return Err(SurfaceError::WrongSize {
                what: format!(
                    "{}: {} ({} × {} × {} frames of {bits}-bit pixels)",
                    path.display(),
                    PIXEL_DATA.1,
                    h.rows,
                    h.columns,
                    h.frames
                ),
                expected: needed,
                found: bytes.len() as u64,
                at_least: false,
            });
        }
        Ok(bytes) if (bytes.len() as u64) >= needed => {}
        Ok(bytes) => {
            return Err(SurfaceError::Truncated {
                what: format!("{}: {}", path.display(), PIXEL_DATA.1),
                expected: needed,
                found: bytes.len() as u64,
            });
        }
        Err(_) => {
            return Err(bad(
                path,
                format!(
                    "tag {}: encapsulated (compressed) pixel data is not supported",
                    PIXEL_DATA.1
                ),
            ));
        }
    }
    let slope = floats(&obj, path, RESCALE_SLOPE, 1)?.map_or(1.0, |v| v[0]);
    if slope == 0.0 {
        // Every voxel would be the intercept: the header contradicts its own pixel data.
        return Err(bad(
            path,
            format!(
                "tag {} = 0: a zero slope maps every stored value to the intercept",
                RESCALE_SLOPE.1
            ),
        ));
    }
    let intercept = floats(&obj, path, RESCALE_INTERCEPT, 1)?.map_or(0.0, |v| v[0]);
    let decoded = obj
        .decode_pixel_data()
        .map_err(|e| bad(path, format!("tag {}: {e}", PIXEL_DATA.1)))?;
    let stored: Vec<f64> = decoded
        .to_vec_with_options(&ConvertOptions::new().with_modality_lut(ModalityLutOption::None))
        .map_err(|e| bad(path, format!("tag {}: {e}", PIXEL_DATA.1)))?;
    let n = (h.rows as usize) * (h.columns as usize) * (h.frames as usize);
    if stored.len() < n {
        return Err(SurfaceError::Truncated {
            what: format!("{}: {}", path.display(), PIXEL_DATA.1),
            expected: n as u64,
            found: stored.len() as u64,
        });
    }
    let mut out = luz_io::try_with_capacity("DICOM voxels", n)?;
    out.extend(stored[..n].iter().map(|&s| (s * slope + intercept) as f32));
    Ok(out)
}

fn assemble(h: &Header, values: Vec<f32>, nz: usize, gap: f64, origin: DVec3) -> Result<AnyVolume> {
    let dims = [h.columns as usize, h.rows as usize, nz];
    let data = Array3::from_shape_vec((nz, dims[1], dims[0]), values).map_err(|e| {
        SurfaceError::BadDims {
            dims,
            rule: e.to_string(),
        }
    })?;
    let spacing = DVec3::new(h.pixel_spacing[1], h.pixel_spacing[0], gap);
    Ok(AnyVolume::F32(Volume::with_geometry(
        data, spacing, origin,
    )?))
}

/// Whether `path` is a DICOM Part-10 file: the marker `DICM` after the 128-byte preamble.
/// Anything but a regular file (a FIFO, a socket, a device) is refused by luz-io without
/// blocking, so it is skipped like any other non-DICOM entry.
fn has_dicom_marker(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 132];
    luz_io::open(path).is_ok_and(|mut f| f.read_exact(&mut head).is_ok()) && &head[128..] == b"DICM"
}

/// Reads a DICOM series: every DICOM Part-10 file (marker `DICM` at byte 128) of directory
/// `dir` is a slice; other files, hidden files and `DICOMDIR` are skipped, as 3D Slicer
/// and ITK do. Module docs give the rules.
pub fn read_dicom_series(dir: impl AsRef<Path>) -> Result<AnyVolume> {
    let dir = dir.as_ref();
    let entries = std::fs::read_dir(dir).map_err(|e| SurfaceError::io(dir, e))?;
    let mut files = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| SurfaceError::io(dir, e))?;
        let path = entry.path();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        // DICOMDIR indexes and hidden files are not slices.
        if name.starts_with('.')
            || name.eq_ignore_ascii_case("DICOMDIR")
            || !path.is_file()
            || !has_dicom_marker(&path)
        {
            continue;
        }
        if files.len() == MAX_DICOM_FILES {
            return Err(SurfaceError::OverLimit {
                what: dir.display().to_string(),
                field: "number of files",
                value: format!("more than {MAX_DICOM_FILES}"),
                limit: MAX_DICOM_FILES.to_string(),
                reason: "a series directory holds one file per slice; whole-body CTs have a few thousand",
            });
        }
        files.push(path);
    }
    files.sort(); // deterministic error messages; the slice order comes from positions
    if files.is_empty() {
        return Err(bad(
            dir,
            "is a directory holding no DICOM file (no file with the DICM marker at byte 128)"
                .into(),
        ));
    }
    let mut headers: Vec<Header> = luz_io::try_with_capacity("DICOM headers", files.len())?;
    for f in &files {
        let h = header(f)?;
        if h.frames != 1 {
            return Err(bad(
                &h.path,
                format!(
                    "tag {} = {}: a series directory holds single-frame slices (read a multi-frame file on its own)",
                    NUMBER_OF_FRAMES.1, h.frames
                ),
            ));
        }
        if let Some(first) = headers.first() {
            check_same(first, &h)?;
        }
        headers.push(h);
    }
    let first = headers[0].clone();
    let nz = headers.len();
    crate::io::check_memory_times([first.columns as usize, first.rows as usize, nz], 4, 2)?;
    let normal = first.row_dir.cross(first.col_dir);
    let pos = |h: &Header| h.positions.as_ref().map_or(DVec3::ZERO, |p| p[0]);
    headers.sort_by(|a, b| pos(a).dot(normal).total_cmp(&pos(b).dot(normal)));
    let gap = if nz == 1 {
        first.stated_gap.filter(|g| *g > 0.0).unwrap_or(1.0)
    } else {
        let offsets: Vec<f64> = headers.iter().map(|h| pos(h).dot(normal)).collect();
        even_gap(&offsets, |k| headers[k].path.display().to_string())
            .map_err(|reason| bad(dir, reason))?
    };
    let mut values = Vec::new();
    for h in &headers {
        let slice = decode_frames(&h.path, h)?;
        luz_io::try_reserve(&mut values, slice.len(), "DICOM voxels")?;
        values.extend_from_slice(&slice);
    }
    assemble(&first, values, nz, gap, pos(&headers[0]))
}

/// Reads one DICOM file: a single slice or a multi-frame volume. Module docs give the
/// rules.
pub fn read_dicom_file(path: impl AsRef<Path>) -> Result<AnyVolume> {
    let path = path.as_ref();
    let h = header(path)?;
    let nz = h.frames as usize;
    crate::io::check_memory_times([h.columns as usize, h.rows as usize, nz], 4, 3)?;
    let normal = h.row_dir.cross(h.col_dir);
    let (gap, origin, order) = match &h.positions {
        Some(p) if p.len() > 1 => {
            let mut order: Vec<usize> = (0..p.len()).collect();
            order.sort_by(|&a, &b| p[a].dot(normal).total_cmp(&p[b].dot(normal)));
            let offsets: Vec<f64> = order.iter().map(|&k| p[k].dot(normal)).collect();
            let gap = even_gap(&offsets, |k| format!("frame {}", order[k]))
                .map_err(|reason| bad(path, reason))?;
            (gap, p[order[0]], order)
        }
        p => {
            let gap = match h.stated_gap {
                Some(g) if g > 0.0 => g,
                _ if nz == 1 => 1.0,
                _ => {
                    return Err(bad(
                        path,
                        format!(
                            "a multi-frame file needs per-frame positions, {} or {} (none is given or > 0)",
                            SPACING_BETWEEN_SLICES.1, SLICE_THICKNESS.1
                        ),
                    ));
                }
            };
            let origin = p.as_ref().map_or(DVec3::ZERO, |p| p[0]);
            (gap, origin, (0..nz).collect())
        }
    };
    let raw = decode_frames(path, &h)?;
    let frame = h.columns as usize * h.rows as usize;
    let mut values = luz_io::try_with_capacity("DICOM voxels", raw.len())?;
    for &k in &order {
        values.extend_from_slice(&raw[k * frame..(k + 1) * frame]);
    }
    assemble(&h, values, nz, gap, origin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn even_gap_accepts_equal_gaps_and_names_the_uneven_one() {
        let name = |k: usize| format!("s{k}");
        assert!((even_gap(&[0.0, 1.5, 3.0, 4.5], name).unwrap() - 1.5).abs() < 1e-12);
        let e = even_gap(&[0.0, 1.5, 3.0, 5.0], name).unwrap_err();
        assert!(
            e.contains("uneven") && e.contains("s3") && e.contains("s2"),
            "{e}"
        );
        let e = even_gap(&[0.0, 0.0], name).unwrap_err();
        assert!(e.contains("same position"), "{e}");
    }

    #[test]
    fn sorting_projects_on_the_normal_of_a_coronal_orientation() {
        // Coronal: rows along +x, columns along -z, so the normal is +y; z is constant.
        let (r, c) = (DVec3::X, DVec3::NEG_Z);
        let n = r.cross(c);
        assert_eq!(n, DVec3::Y);
        let mut p = [
            DVec3::new(0.0, 3.0, 9.0),
            DVec3::new(0.0, -3.0, 9.0),
            DVec3::new(0.0, 0.0, 9.0),
        ];
        p.sort_by(|a, b| a.dot(n).total_cmp(&b.dot(n)));
        assert_eq!(p.map(|q| q.y), [-3.0, 0.0, 3.0]);
    }
}
