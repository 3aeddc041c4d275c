//! Label maps: integer volumes whose voxels name the structure they belong to (0 is the
//! background), as segmentation tools write them. Each label is its own binary object, so
//! its surface is tracked from its own indicator; where two labels touch, the shared
//! boundary is meshed once by each, with opposite orientations, on the same voxel faces.

use crate::error::{Result, SurfaceError};
use crate::io::AnyVolume;
use crate::volume::{BinaryVolume, Volume};
use std::collections::BTreeMap;

/// Most distinct labels a label map may hold.
pub const MAX_LABELS: usize = 65_536;

/// One label of a label map and its voxel count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Label {
    /// The label value.
    pub value: i64,
    /// Number of voxels with that value.
    pub voxels: usize,
}

/// The labels of `volume` other than 0, in increasing order with their voxel counts.
/// Fails unless every voxel is an integer (float volumes qualify when all their values
/// are whole numbers) and there are at most [`MAX_LABELS`] of them.
pub fn labels(volume: &AnyVolume) -> Result<Vec<Label>> {
    let mut counts: BTreeMap<i64, usize> = BTreeMap::new();
    let mut bad: Option<f64> = None;
    let mut add = |v: f64| {
        if v.fract() != 0.0 || !v.is_finite() || v.abs() > 9.0e15 {
            bad.get_or_insert(v);
        } else if v != 0.0 {
            *counts.entry(v as i64).or_insert(0) += 1;
        }
    };
    match volume {
        AnyVolume::U8(v) => v.as_slice().iter().for_each(|&x| add(f64::from(x))),
        AnyVolume::U16(v) => v.as_slice().iter().for_each(|&x| add(f64::from(x))),
        AnyVolume::I16(v) => v.as_slice().iter().for_each(|&x| add(f64::from(x))),
        AnyVolume::F32(v) => v.as_slice().iter().for_each(|&x| add(f64::from(x))),
        AnyVolume::F64(v) => v.as_slice().iter().for_each(|&x| add(x)),
    }
    if let Some(v) = bad {
        return Err(SurfaceError::BadParameter {
            name: "label map",
            value: v.to_string(),
            rule: "a label map holds whole numbers only (this voxel is not one)",
        });
    }
    if counts.len() > MAX_LABELS {
        return Err(SurfaceError::BadParameter {
            name: "label map",
            value: format!("{} labels", counts.len()),
            rule: "a label map may hold at most 65536 distinct labels",
        });
    }
    Ok(counts
        .into_iter()
        .map(|(value, voxels)| Label { value, voxels })
        .collect())
}

/// The indicator of label `value`: object iff the voxel equals it. Fails if no voxel does
/// (naming the labels the volume has, up to a few).
pub fn label_mask(volume: &AnyVolume, value: i64) -> Result<BinaryVolume> {
    let target = value as f64;
    let mask: BinaryVolume = match volume {
        AnyVolume::U8(v) => equal(v, target),
        AnyVolume::U16(v) => equal(v, target),
        AnyVolume::I16(v) => equal(v, target),
        AnyVolume::F32(v) => equal(v, target),
        AnyVolume::F64(v) => equal(v, target),
    };
    if mask.count() == 0 {
        let present = labels(volume)?;
        let list: Vec<String> = present
            .iter()
            .take(12)
            .map(|l| l.value.to_string())
            .collect();
        return Err(SurfaceError::NoLabel {
            label: value,
            present: if present.len() > 12 {
                format!("{}, … ({} labels)", list.join(", "), present.len())
            } else {
                list.join(", ")
            },
        });
    }
    Ok(mask)
}

/// The union of all labels: object iff the voxel's label is not 0 (what the background of
/// a label map is the complement of).
pub fn label_union(volume: &AnyVolume) -> Result<BinaryVolume> {
    Ok(match volume {
        AnyVolume::U8(v) => v.map(|&x| x != 0),
        AnyVolume::U16(v) => v.map(|&x| x != 0),
        AnyVolume::I16(v) => v.map(|&x| x != 0),
        AnyVolume::F32(v) => v.map(|&x| x != 0.0),
        AnyVolume::F64(v) => v.map(|&x| x != 0.0),
    })
}

fn equal<T: Copy + Into<f64> + Sync>(v: &Volume<T>, target: f64) -> BinaryVolume {
    v.map(|&x| x.into() == target)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array3;

    #[test]
    fn labels_are_listed_with_their_counts_and_masks_select_one() {
        let data = Array3::from_shape_vec((1, 2, 3), vec![0u8, 2, 2, 5, 0, 2]).unwrap();
        let v = AnyVolume::U8(Volume::new(data).unwrap());
        let l = labels(&v).unwrap();
        assert_eq!(
            l,
            vec![
                Label {
                    value: 2,
                    voxels: 3
                },
                Label {
                    value: 5,
                    voxels: 1
                }
            ]
        );
        assert_eq!(label_mask(&v, 5).unwrap().count(), 1);
        let e = label_mask(&v, 7).unwrap_err().to_string();
        assert!(e.contains("7") && e.contains("2, 5"), "{e}");
    }

    #[test]
    fn fractional_values_are_not_labels() {
        let data = Array3::from_shape_vec((1, 1, 2), vec![1.0f32, 1.5]).unwrap();
        let e = labels(&AnyVolume::F32(Volume::new(data).unwrap()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("1.5") && e.contains("whole numbers"), "{e}");
    }
}
