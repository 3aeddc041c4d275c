//! Headers that contradict themselves or their data are errors naming the field, and
//! every reader refuses what is not a regular file (a FIFO, a device) at once, for every
//! format: NRRD (attached and detached), raw with its sidecar, MetaImage (.mha, .mhd and
//! its data file), VTI, NIfTI, DICOM files and series directories. A generated case
//! (proptest) lies about sizes in every way within a range: only the truth reads.

use luz_surface::io::{read_dicom_file, read_dicom_series};
use luz_surface::{AnyVolume, SurfaceError, read_volume};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn formats(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/formats")
        .join(name)
}

fn dicom(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/dicom")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir()
        .join(format!("luz-surface-headers-{}", std::process::id()))
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn err_text(r: Result<AnyVolume, SurfaceError>) -> String {
    match r {
        Ok(v) => panic!("expected an error, read {:?}", v.dims()),
        Err(e) => e.to_string(),
    }
}

/// `text` with `from` replaced by `to` (which must occur).
fn replaced(bytes: &[u8], from: &str, to: &str) -> Vec<u8> {
    let at = bytes
        .windows(from.len())
        .position(|w| w == from.as_bytes())
        .unwrap_or_else(|| panic!("{from:?} not found"));
    let mut out = bytes[..at].to_vec();
    out.extend_from_slice(to.as_bytes());
    out.extend_from_slice(&bytes[at + from.len()..]);
    out
}

// ---- NIfTI -------------------------------------------------------------------------

#[test]
fn nifti_bitpix_that_contradicts_the_datatype_is_named() {
    // NIfTI-1: bitpix at byte 72 (int16, datatype 4 has 16 bits).
    let mut b = std::fs::read(formats("i16.nii")).unwrap();
    b[72..74].copy_from_slice(&8i16.to_le_bytes());
    let f = tmp("bitpix1").join("b.nii");
    std::fs::write(&f, &b).unwrap();
    let e = err_text(read_volume(&f));
    assert!(e.contains("bitpix 8") && e.contains("16 bits"), "{e}");
    // NIfTI-2: bitpix at byte 14.
    let mut b = std::fs::read(formats("u16_nifti2.nii")).unwrap();
    b[14..16].copy_from_slice(&32i16.to_le_bytes());
    let f = tmp("bitpix2").join("b.nii");
    std::fs::write(&f, &b).unwrap();
    let e = err_text(read_volume(&f));
    assert!(e.contains("bitpix 32"), "{e}");
}

// ---- VTI ---------------------------------------------------------------------------

/// A 2×2×2 UInt8 VTI whose appended raw data is one zlib block of `payload`, declared as
/// a block of `declared` bytes and `compressed` compressed bytes (`None`: the true size),
/// followed by `trailing` bytes.
fn vti_with_block(
    payload: &[u8],
    declared: u32,
    compressed: Option<u32>,
    trailing: &[u8],
) -> PathBuf {
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    z.write_all(payload).unwrap();
    let mut stream = z.finish().unwrap();
    let c = compressed.unwrap_or(stream.len() as u32);
    stream.extend_from_slice(trailing);
    let mut data = Vec::new();
    for v in [1u32, declared, declared, c] {
        data.extend_from_slice(&v.to_le_bytes());
    }
    data.extend_from_slice(&stream);
    let mut f = br#"<?xml version="1.0"?>
<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" header_type="UInt32" compressor="vtkZLibDataCompressor">
  <ImageData WholeExtent="0 1 0 1 0 1" Origin="0 0 0" Spacing="1 1 1">
    <Piece Extent="0 1 0 1 0 1">
      <PointData Scalars="v">
        <DataArray type="UInt8" Name="v" format="appended" offset="0"/>
      </PointData>
    </Piece>
  </ImageData>
  <AppendedData encoding="raw">
   _"#
    .to_vec();
    f.extend_from_slice(&data);
    f.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
    // One directory per call: tests run in parallel and build equal files.
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let p = tmp(&format!("vti-{n}")).join("v.vti");
    std::fs::write(&p, &f).unwrap();
    p
}

#[test]
fn vti_zlib_block_of_the_declared_size_reads() {
    let v = read_volume(vti_with_block(&[0, 1, 2, 3, 4, 5, 6, 7], 8, None, b"")).unwrap();
    assert_eq!(v.value_at(1, 1, 1), Some(7.0));
}

#[test]
fn vti_zlib_block_longer_than_declared_is_an_error() {
    // 16 bytes inflate from a block declared as 8 (the volume needs 8): not cut silently.
    let e = err_text(read_volume(vti_with_block(&[9; 16], 8, None, b"")));
    assert!(
        e.contains("zlib block 0") && e.contains("declared block size"),
        "{e}"
    );
}

#[test]
fn vti_zlib_block_shorter_than_declared_is_an_error() {
    let e = err_text(read_volume(vti_with_block(&[9; 4], 8, None, b"")));
    assert!(e.contains("zlib block 0") && e.contains("truncated"), "{e}");
}

#[test]
fn vti_compressed_size_that_is_not_the_stream_is_an_error() {
    // The header declares 3 bytes more than the zlib stream has.
    let len = {
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&[1; 8]).unwrap();
        z.finish().unwrap().len() as u32
    };
    let e = err_text(read_volume(vti_with_block(
        &[1; 8],
        8,
        Some(len + 3),
        b"abc",
    )));
    assert!(
        e.contains(&format!("declares {} compressed bytes", len + 3)),
        "{e}"
    );
}

// ---- MetaImage ---------------------------------------------------------------------

#[test]
fn metaimage_compressed_data_size_must_be_the_stream() {
    let b = std::fs::read(formats("i16_z.mha")).unwrap();
    let d = tmp("mha-csize");
    // One byte more than the stream: the data ends first.
    let f = d.join("more.mha");
    std::fs::write(
        &f,
        replaced(&b, "CompressedDataSize = 1010", "CompressedDataSize = 1011"),
    )
    .unwrap();
    let e = err_text(read_volume(&f));
    assert!(e.contains("CompressedDataSize 1011"), "{e}");
    // Fewer bytes than the stream: the stream is cut.
    let f = d.join("less.mha");
    std::fs::write(
        &f,
        replaced(&b, "CompressedDataSize = 1010", "CompressedDataSize = 900"),
    )
    .unwrap();
    assert!(read_volume(&f).is_err());
    // The true size reads.
    assert!(read_volume(formats("i16_z.mha")).is_ok());
}

#[test]
fn metaimage_per_axis_fields_must_match_dim_size() {
    let b = std::fs::read(formats("i16.mha")).unwrap();
    let f = tmp("mha-axes").join("s.mha");
    std::fs::write(
        &f,
        replaced(
            &b,
            "ElementSpacing = 0.5 0.75 1.25",
            "ElementSpacing = 0.5 0.75",
        ),
    )
    .unwrap();
    let e = err_text(read_volume(&f));
    assert!(
        e.contains("ElementSpacing has 2 numbers but DimSize has 3"),
        "{e}"
    );
}

#[test]
fn metaimage_channels_other_than_one_are_refused() {
    let b = std::fs::read(formats("i16.mha")).unwrap();
    let f = tmp("mha-channels").join("c.mha");
    std::fs::write(
        &f,
        replaced(
            &b,
            "ElementType",
            "ElementNumberOfChannels = 3\nElementType",
        ),
    )
    .unwrap();
    let e = err_text(read_volume(&f));
    assert!(e.contains("ElementNumberOfChannels 3"), "{e}");
}

// ---- NRRD --------------------------------------------------------------------------

#[test]
fn nrrd_sizes_that_do_not_match_the_data_are_errors() {
    let v = luz_surface::Volume::new(ndarray::Array3::from_elem((2, 2, 2), 7u8)).unwrap();
    let d = tmp("nrrd-sizes");
    let f = d.join("v.nrrd");
    luz_surface::io::write_nrrd(&f, &v, luz_surface::io::NrrdEncoding::Raw, false).unwrap();
    let b = std::fs::read(&f).unwrap();
    let short = d.join("short.nrrd");
    std::fs::write(&short, replaced(&b, "sizes: 2 2 2", "sizes: 2 2 1")).unwrap();
    let e = err_text(read_volume(&short));
    assert!(
        e.contains("wrong size") && e.contains("expected 4 bytes"),
        "{e}"
    );
    let long = d.join("long.nrrd");
    std::fs::write(&long, replaced(&b, "sizes: 2 2 2", "sizes: 2 2 3")).unwrap();
    let e = err_text(read_volume(&long));
    assert!(e.contains("truncated"), "{e}");
}

#[test]
fn nrrd_spacings_and_space_directions_together_are_an_error() {
    let f = tmp("nrrd-spacing").join("both.nrrd");
    let mut b = b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1 1 1\nspacings: 1 1 1\n\
space directions: (2,0,0) (0,2,0) (0,0,2)\nencoding: raw\n\n"
        .to_vec();
    b.push(5);
    std::fs::write(&f, &b).unwrap();
    let e = err_text(read_volume(&f));
    assert!(
        e.contains("space directions and spacings both give the spacing"),
        "{e}"
    );
}

// ---- DICOM -------------------------------------------------------------------------

/// `bytes` with the value of the explicit-VR element `tag` (group, element, VR) replaced
/// by `value` of the same length.
fn with_value(mut bytes: Vec<u8>, tag: [u8; 6], value: &[u8]) -> Vec<u8> {
    let at = bytes.windows(6).position(|w| w == tag).unwrap() + 8;
    bytes[at..at + value.len()].copy_from_slice(value);
    bytes
}

#[test]
fn dicom_rescale_slope_zero_is_an_error_naming_the_tag() {
    let bytes = std::fs::read(dicom("series/IM0000.dcm")).unwrap();
    let bytes = with_value(bytes, [0x28, 0x00, 0x53, 0x10, b'D', b'S'], b"0.0 ");
    let f = tmp("slope0").join("s.dcm");
    std::fs::write(&f, &bytes).unwrap();
    let e = err_text(read_dicom_file(&f));
    assert!(e.contains("Rescale Slope (0028,1053) = 0"), "{e}");
    let e = err_text(read_dicom_series(f.parent().unwrap()));
    assert!(e.contains("Rescale Slope (0028,1053) = 0"), "{e}");
}

#[test]
fn dicom_number_of_frames_zero_is_an_error_naming_the_tag() {
    let bytes = std::fs::read(dicom("multiframe.dcm")).unwrap();
    let bytes = with_value(bytes, [0x28, 0x00, 0x08, 0x00, b'I', b'S'], b"0 ");
    let f = tmp("frames0").join("m.dcm");
    std::fs::write(&f, &bytes).unwrap();
    let e = err_text(read_dicom_file(&f));
    assert!(e.contains("Number of Frames (0028,0008) = 0"), "{e}");
}

#[test]
fn dicom_pixel_data_longer_than_rows_and_columns_say_is_an_error() {
    // Rows 6 of a slice holding 12 rows: the pixel data is twice what the header says.
    let bytes = std::fs::read(dicom("series/IM0000.dcm")).unwrap();
    let bytes = with_value(
        bytes,
        [0x28, 0x00, 0x10, 0x00, b'U', b'S'],
        &6u16.to_le_bytes(),
    );
    let f = tmp("rows6").join("s.dcm");
    std::fs::write(&f, &bytes).unwrap();
    let e = err_text(read_dicom_file(&f));
    assert!(
        e.contains("Pixel Data (7FE0,0010)") && e.contains("wrong size"),
        "{e}"
    );
}

// ---- Non-regular files -------------------------------------------------------------

/// A FIFO at `path`, or `false` where `mkfifo` is not available.
fn mkfifo(path: &Path) -> bool {
    std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn every_reader_refuses_a_fifo_at_once_naming_it() {
    let d = tmp("fifos");
    if !mkfifo(&d.join("probe")) {
        eprintln!("mkfifo unavailable: skipped");
        return;
    }
    let t = Instant::now();
    // The volume file itself, in every format.
    for name in [
        "v.nrrd", "v.nhdr", "v.mha", "v.mhd", "v.vti", "v.nii", "v.nii.gz", "v.dcm", "v.raw",
    ] {
        let p = d.join(name);
        assert!(mkfifo(&p));
        if name == "v.raw" {
            std::fs::write(d.join("v.json"), br#"{"dims":[2,2,2],"dtype":"uint8"}"#).unwrap();
        }
        let e = err_text(read_volume(&p));
        assert!(e.contains(name) && e.contains("named pipe"), "{name}: {e}");
    }
    // The data file of a detached header, and the sidecar of a raw file.
    assert!(mkfifo(&d.join("data.raw")));
    std::fs::write(
        d.join("det.nhdr"),
        "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: data.raw\n\n",
    )
    .unwrap();
    std::fs::write(
        d.join("det.mhd"),
        "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = data.raw\n",
    )
    .unwrap();
    for name in ["det.nhdr", "det.mhd"] {
        let e = err_text(read_volume(d.join(name)));
        assert!(
            e.contains("data.raw") && e.contains("named pipe"),
            "{name}: {e}"
        );
    }
    std::fs::write(d.join("s.raw"), [0u8; 8]).unwrap();
    assert!(mkfifo(&d.join("s.json")));
    let e = err_text(read_volume(d.join("s.raw")));
    assert!(e.contains("s.json") && e.contains("named pipe"), "{e}");
    // A series directory skips the FIFO like any entry that is not DICOM.
    let series = tmp("fifo-series");
    assert!(mkfifo(&series.join("slice.dcm")));
    std::fs::copy(dicom("series/IM0000.dcm"), series.join("a.dcm")).unwrap();
    assert_eq!(read_dicom_series(&series).unwrap().dims(), [16, 12, 1]);
    assert!(t.elapsed() < Duration::from_secs(5), "nothing blocked");
}

#[cfg(unix)]
#[test]
fn devices_are_refused_not_read_forever() {
    if !Path::new("/dev/zero").exists() {
        return;
    }
    let d = tmp("devices");
    for name in ["z.nrrd", "z.mha", "z.vti", "z.nii", "z.dcm", "z.raw"] {
        let link = d.join(name);
        std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
        let e = err_text(read_volume(&link));
        assert!(e.contains("character device"), "{name}: {e}");
    }
    let e = err_text(read_volume("/dev/zero"));
    assert!(e.contains("/dev/zero is a character device"), "{e}");
}

// ---- Generated lying headers -------------------------------------------------------

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 24, ..Default::default() })]

    /// A size a header declares that is not the data's is refused, whatever the lie; the
    /// truth reads.
    #[test]
    fn declared_sizes_that_lie_are_refused(
        payload in 1usize..40,
        bitpix in -64i16..130,
        csize in 990u64..1030,
    ) {
        // VTI: one zlib block of `payload` bytes for a volume (and block) of 8.
        let r = read_volume(vti_with_block(&vec![3; payload], 8, None, b""));
        proptest::prop_assert_eq!(r.is_ok(), payload == 8);
        // NIfTI-1 int16: bitpix must be 16.
        let mut b = std::fs::read(formats("i16.nii")).unwrap();
        b[72..74].copy_from_slice(&bitpix.to_le_bytes());
        let f = tmp(&format!("gen-bitpix-{bitpix}")).join("b.nii");
        std::fs::write(&f, &b).unwrap();
        proptest::prop_assert_eq!(read_volume(&f).is_ok(), bitpix == 16);
        // MetaImage: CompressedDataSize must be the stream's 1010 bytes.
        let b = std::fs::read(formats("i16_z.mha")).unwrap();
        let f = tmp(&format!("gen-csize-{csize}")).join("c.mha");
        let line = format!("CompressedDataSize = {csize}");
        std::fs::write(&f, replaced(&b, "CompressedDataSize = 1010", &line)).unwrap();
        proptest::prop_assert_eq!(read_volume(&f).is_ok(), csize == 1010);
    }
}
