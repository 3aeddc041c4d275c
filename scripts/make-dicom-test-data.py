#!/usr/bin/env python3
"""Writes the DICOM test data of luz-surface under tests/data/dicom/ with pydicom.

Run once from the repository root: `python3 scripts/make-dicom-test-data.py`.
Needs pydicom and numpy (pip install pydicom numpy); the versions used are written to
tests/data/dicom/VERSIONS.txt. The output is deterministic (fixed UIDs and seed).

Writes:
  series/        8 axial CT-like slices, 16 x 12 int16, Rescale Slope 1, Intercept -1024,
                 Pixel Spacing 0.7 mm, slices 1.5 mm apart; file names shuffled so that
                 sorting by name gives the wrong order.
  series.raw     the same volume in Hounsfield units (int16, x fastest, slices in
  series.json    increasing z) with its JSON sidecar: the reference for the reader.
  multiframe.dcm the same volume as one Enhanced CT multi-frame file.
  mixed_series/  3 slices of one series and 1 of another (other Series Instance UID).
  mixed_size/    3 slices of 16 x 12 and 1 of 16 x 10 (Rows differ).
  uneven/        4 slices at z = 0, 1.5, 3.0, 5.0 mm (uneven spacing).
  missing_tag/   2 slices, one without Image Position (Patient).
  CT_small.dcm   a real CT slice from pydicom's bundled test files (see README.md).
"""
import os
import shutil
import sys

import numpy as np
import pydicom
from pydicom.data import get_testdata_file
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.sequence import Sequence
from pydicom.uid import ExplicitVRLittleEndian

OUT = os.path.join("tests", "data", "dicom")
NX, NY, NZ = 16, 12, 8
PIXEL = 0.7
DZ = 1.5
ROOT = "1.2.826.0.1.3680043.8.498.7"  # pydicom's UID root; fixed suffixes keep output stable
CT_IMAGE = "1.2.840.10008.5.1.4.1.1.2"
ENHANCED_CT = "1.2.840.10008.5.1.4.1.1.2.1"


def volume_hu():
    """A CT-like volume in HU: air, a soft-tissue ellipsoid and a bone ball, plus noise."""
    rng = np.random.default_rng(19)
    z, y, x = np.mgrid[0:NZ, 0:NY, 0:NX].astype(float)
    hu = np.full((NZ, NY, NX), -1000.0)
    body = ((x - 7.5) / 7) ** 2 + ((y - 5.5) / 5) ** 2 + ((z - 3.5) / 4.5) ** 2 <= 1
    hu[body] = 40
    bone = ((x - 8) / 3.2) ** 2 + ((y - 6) / 2.6) ** 2 + ((z - 4) / 2.2) ** 2 <= 1
    hu[bone] = 700
    hu += rng.integers(-20, 21, size=hu.shape)
    return hu.astype(np.int16)


def base(series_uid, k):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CT_IMAGE
    meta.MediaStorageSOPInstanceUID = f"{series_uid}.{k + 1}"
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    meta.ImplementationClassUID = f"{ROOT}.1"
    ds = Dataset()
    ds.file_meta = meta
    ds.SOPClassUID = CT_IMAGE
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.StudyInstanceUID = f"{ROOT}.2"
    ds.SeriesInstanceUID = series_uid
    ds.FrameOfReferenceUID = f"{ROOT}.3"
    ds.Modality = "CT"
    ds.PatientName = "Phantom^Luz"
    ds.PatientID = "LUZ-0001"
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.BitsAllocated = 16
    ds.BitsStored = 16
    ds.HighBit = 15
    ds.PixelRepresentation = 1
    ds.RescaleSlope = 1
    ds.RescaleIntercept = -1024
    ds.RescaleType = "HU"
    return ds


def write_slice(path, hu_slice, z, series_uid, k, with_position=True):
    ds = base(series_uid, k)
    ds.InstanceNumber = k + 1
    ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
    if with_position:
        ds.ImagePositionPatient = [-5.25, -3.85, z]
    ds.SliceLocation = z
    ds.SliceThickness = DZ
    ds.PixelSpacing = [PIXEL, PIXEL]
    ds.Rows, ds.Columns = hu_slice.shape
    ds.PixelData = (hu_slice.astype(np.int32) + 1024).astype("<i2").tobytes()
    ds.save_as(path, enforce_file_format=True)


def fresh(d):
    p = os.path.join(OUT, d)
    shutil.rmtree(p, ignore_errors=True)
    os.makedirs(p)
    return p


def main():
    os.makedirs(OUT, exist_ok=True)
    hu = volume_hu()
    z0 = -20.0
    # series: slice k at z0 + k*DZ; names from a fixed shuffle, not in slice order
    d = fresh("series")
    names = [f"IM{n:04d}.dcm" for n in (5, 2, 7, 0, 3, 6, 1, 4)]
    assert sorted(names) != names
    for k in range(NZ):
        write_slice(os.path.join(d, names[k]), hu[k], z0 + k * DZ, f"{ROOT}.10", k)
    hu.astype("<i2").tofile(os.path.join(OUT, "series.raw"))
    with open(os.path.join(OUT, "series.json"), "w") as f:
        f.write(
            '{\n "dims": [%d, %d, %d],\n "dtype": "int16",\n "spacing": [%g, %g, %g],\n'
            ' "byte_order": "little",\n "spacing_known": true,\n'
            ' "note": "the volume of series/ (and multiframe.dcm) in HU, slices in increasing z"\n}\n'
            % (NX, NY, NZ, PIXEL, PIXEL, DZ)
        )
    # multi-frame Enhanced CT file of the same volume
    ds = base(f"{ROOT}.11", 0)
    ds.file_meta.MediaStorageSOPClassUID = ENHANCED_CT
    ds.SOPClassUID = ENHANCED_CT
    del ds.RescaleSlope, ds.RescaleIntercept, ds.RescaleType
    ds.NumberOfFrames = NZ
    ds.Rows, ds.Columns = NY, NX
    shared = Dataset()
    pm = Dataset()
    pm.PixelSpacing = [PIXEL, PIXEL]
    pm.SliceThickness = DZ
    pm.SpacingBetweenSlices = DZ
    shared.PixelMeasuresSequence = Sequence([pm])
    po = Dataset()
    po.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
    shared.PlaneOrientationSequence = Sequence([po])
    pvt = Dataset()
    pvt.RescaleSlope = 1
    pvt.RescaleIntercept = -1024
    pvt.RescaleType = "HU"
    shared.PixelValueTransformationSequence = Sequence([pvt])
    ds.SharedFunctionalGroupsSequence = Sequence([shared])
    frames = []
    for k in range(NZ):
        fg = Dataset()
        pp = Dataset()
        pp.ImagePositionPatient = [-5.25, -3.85, z0 + k * DZ]
        fg.PlanePositionSequence = Sequence([pp])
        frames.append(fg)
    ds.PerFrameFunctionalGroupsSequence = Sequence(frames)
    ds.PixelData = (hu.astype(np.int32) + 1024).astype("<i2").tobytes()
    ds.save_as(os.path.join(OUT, "multiframe.dcm"), enforce_file_format=True)
    # mixed series: the last slice from another series
    d = fresh("mixed_series")
    for k in range(4):
        uid = f"{ROOT}.10" if k < 3 else f"{ROOT}.12"
        write_slice(os.path.join(d, f"s{k}.dcm"), hu[k], z0 + k * DZ, uid, k)
    # mixed size: the last slice has 10 rows
    d = fresh("mixed_size")
    for k in range(4):
        s = hu[k] if k < 3 else hu[k][:10]
        write_slice(os.path.join(d, f"s{k}.dcm"), s, z0 + k * DZ, f"{ROOT}.10", k)
    # uneven spacing
    d = fresh("uneven")
    for k, z in enumerate([0.0, 1.5, 3.0, 5.0]):
        write_slice(os.path.join(d, f"s{k}.dcm"), hu[k], z, f"{ROOT}.10", k)
    # a missing tag
    d = fresh("missing_tag")
    for k in range(2):
        write_slice(os.path.join(d, f"s{k}.dcm"), hu[k], z0 + k * DZ, f"{ROOT}.10", k, k == 0)
    # a real file from pydicom's test data
    shutil.copy(get_testdata_file("CT_small.dcm"), os.path.join(OUT, "CT_small.dcm"))
    with open(os.path.join(OUT, "VERSIONS.txt"), "w") as f:
        f.write(
            f"pydicom {pydicom.__version__}\nnumpy {np.__version__}\n"
            f"python {sys.version.split()[0]}\n"
        )


if __name__ == "__main__":
    main()
