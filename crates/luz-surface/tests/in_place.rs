//! Volumes read in place (`VoxelFile`): every region equals the same region of the whole
//! volume read by `read_volume`, in every voxel type and byte order, with the geometry of
//! the region; files that contradict their sidecar and regions outside are errors.

use glam::DVec3;
use luz_surface::{ByteOrder, SurfaceError, Volume, VoxelFile, read_volume};
use ndarray::Array3;
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("luz-in-place-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A (13, 11, 7) (x, y, z) volume of distinct values of `T`.
fn values<T: Copy>(f: impl Fn(usize) -> T) -> Array3<T> {
    Array3::from_shape_fn((7, 11, 13), |(z, y, x)| f((z * 11 + y) * 13 + x))
}

fn write<T: luz_surface::Voxel>(
    dir: &std::path::Path,
    data: Array3<T>,
    order: ByteOrder,
) -> PathBuf {
    let path = dir.join(format!("v-{}-{order:?}.raw", T::TYPE.name()));
    let v = Volume::with_geometry(data, DVec3::new(0.5, 1.0, 2.0), DVec3::ZERO).unwrap();
    luz_surface::write_raw_with_sidecar(&path, &v, order).unwrap();
    path
}

fn same_region(path: &std::path::Path) {
    let file = VoxelFile::open(path)
        .unwrap()
        .expect("a raw file is read in place");
    let whole = read_volume(path).unwrap();
    assert_eq!(file.dims(), whole.dims());
    assert_eq!(file.spacing(), whole.spacing());
    for (lo, hi) in [
        ([0, 0, 0], [13, 11, 7]),
        ([3, 2, 1], [9, 11, 5]),
        ([12, 10, 6], [13, 11, 7]),
    ] {
        let part = file.read_region(lo, hi).unwrap();
        assert_eq!(part.dims(), [0, 1, 2].map(|a| hi[a] - lo[a]));
        let want = whole.spacing() * DVec3::new(lo[0] as f64, lo[1] as f64, lo[2] as f64);
        assert_eq!(part.origin(), whole.origin() + want);
        for z in lo[2]..hi[2] {
            for y in lo[1]..hi[1] {
                for x in lo[0]..hi[0] {
                    let got =
                        part.value_at((x - lo[0]) as i64, (y - lo[1]) as i64, (z - lo[2]) as i64);
                    assert_eq!(
                        got,
                        whole.value_at(x as i64, y as i64, z as i64),
                        "{x} {y} {z}"
                    );
                }
            }
        }
    }
    assert_eq!(file.finite_range().unwrap(), whole.min_max());
}

#[test]
fn regions_read_in_place_equal_the_whole_volumes() {
    let dir = scratch("regions");
    for order in [ByteOrder::Little, ByteOrder::Big] {
        same_region(&write(&dir, values(|i| (i % 251) as u8), order));
        same_region(&write(&dir, values(|i| i as u16 * 7), order));
        same_region(&write(&dir, values(|i| i as i16 - 500), order));
        same_region(&write(&dir, values(|i| i as f32 * 0.25 - 3.0), order));
        same_region(&write(&dir, values(|i| i as f64 * -1.5), order));
    }
    // A float volume with NaN and infinities: the finite range skips them.
    let mut data = values(|i| i as f32);
    data[[0, 0, 0]] = f32::NAN;
    data[[1, 1, 1]] = f32::INFINITY;
    let path = write(&dir, data, ByteOrder::Little);
    let file = VoxelFile::open(&path).unwrap().unwrap();
    assert_eq!(
        file.finite_range().unwrap(),
        (1.0, (13 * 11 * 7 - 1) as f64)
    );
}

#[test]
fn files_that_contradict_their_sidecar_and_bad_regions_are_errors() {
    let dir = scratch("errors");
    let path = write(&dir, values(|i| i as u16), ByteOrder::Little);
    let file = VoxelFile::open(&path).unwrap().unwrap();
    for (lo, hi) in [
        ([0, 0, 0], [14, 11, 7]),
        ([5, 0, 0], [5, 11, 7]),
        ([0, 0, 6], [13, 11, 8]),
    ] {
        let e = file.read_region(lo, hi).unwrap_err();
        assert!(e.to_string().contains("outside the volume"), "{e}");
    }
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 1]).unwrap();
    assert!(matches!(
        VoxelFile::open(&path),
        Err(SurfaceError::Truncated { .. })
    ));
    std::fs::write(&path, [&bytes[..], &[0u8, 0]].concat()).unwrap();
    assert!(matches!(
        VoxelFile::open(&path),
        Err(SurfaceError::WrongSize { .. })
    ));
    // Formats read whole are not read in place.
    for name in ["a.mha", "a.vti", "a.nii", "a.nii.gz", "a.dcm"] {
        assert_eq!(VoxelFile::open(dir.join(name)).unwrap(), None, "{name}");
    }
    assert_eq!(VoxelFile::open(&dir).unwrap(), None);
    // A raw file without a sidecar is the reader's error.
    let lone = dir.join("lone.raw");
    std::fs::write(&lone, [0u8; 8]).unwrap();
    assert!(VoxelFile::open(&lone).is_err());
}

#[test]
fn nrrd_files_with_raw_encoding_are_read_in_place() {
    use luz_surface::{NrrdEncoding, write_nrrd};
    let dir = scratch("nrrd");
    let v = Volume::with_geometry(
        values(|i| i as u16 * 3),
        DVec3::new(0.5, 1.0, 2.0),
        DVec3::new(-4.0, 5.0, 6.5),
    )
    .unwrap();
    for (name, detached) in [("a.nrrd", false), ("b.nhdr", true)] {
        let path = dir.join(name);
        write_nrrd(&path, &v, NrrdEncoding::Raw, detached).unwrap();
        same_region(&path);
        assert_eq!(
            VoxelFile::open(&path).unwrap().unwrap().origin(),
            v.origin()
        );
    }
    // gzip is read whole.
    let gz = dir.join("c.nrrd");
    write_nrrd(&gz, &v, NrrdEncoding::Gzip, false).unwrap();
    assert_eq!(VoxelFile::open(&gz).unwrap(), None);
    // A detached header with a byte skip, and one with `byte skip: -1` (the data at the
    // end of its file).
    let mut data = vec![7u8; 100];
    for x in v.data().iter() {
        data.extend(x.to_le_bytes());
    }
    std::fs::write(dir.join("skip.raw"), &data).unwrap();
    for (name, skip) in [("d.nhdr", "100"), ("e.nhdr", "-1")] {
        let header = format!(
            "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 13 11 7\nspacings: 0.5 1 2\n\
             encoding: raw\nendian: little\nbyte skip: {skip}\ndata file: skip.raw\n\n"
        );
        std::fs::write(dir.join(name), header).unwrap();
        same_region(&dir.join(name));
    }
    // Data shorter or longer than the header says.
    std::fs::write(dir.join("skip.raw"), &data[..data.len() - 2]).unwrap();
    assert!(VoxelFile::open(dir.join("d.nhdr")).is_err());
    std::fs::write(dir.join("skip.raw"), [&data[..], &[1u8]].concat()).unwrap();
    assert!(matches!(
        VoxelFile::open(dir.join("d.nhdr")),
        Err(SurfaceError::WrongSize { .. })
    ));
}
