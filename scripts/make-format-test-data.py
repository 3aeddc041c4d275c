#!/usr/bin/env python3
"""Writes the small volumes under tests/data/formats/ that check luz-surface's MetaImage,
VTK ImageData and NIfTI readers against the reference writers.

One known array (20 x 16 x 12 voxels, x fastest) in several voxel types is written as raw
data with a JSON sidecar (the original: "dims", "dtype", "spacing", plus "origin" and the
"writer" that made the format files), and by SimpleITK (.mha, .mhd + .raw/.zraw), VTK
(.vti: ascii, base64 binary, appended raw, zlib) and nibabel (.nii, .nii.gz, NIfTI-2).
The versions of the writers go into tests/data/formats/VERSIONS.txt.

    python3 -m venv venv && venv/bin/pip install SimpleITK vtk nibabel numpy
    venv/bin/python scripts/make-format-test-data.py
"""
import json
import os
import struct
import sys

import nibabel as nib
import numpy as np
import SimpleITK as sitk
import vtk
from vtk.util import numpy_support

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "formats")
NX, NY, NZ = 20, 16, 12
SPACING = (0.5, 0.75, 1.25)
ORIGIN = (-3.0, 2.5, 10.0)


def base():
    """Integer values in [0, 120]: a ball of radius 5 voxels plus a ramp, shape (z, y, x)."""
    z, y, x = np.mgrid[0:NZ, 0:NY, 0:NX]
    r2 = (x - 9.5) ** 2 + (y - 7.5) ** 2 + (z - 5.5) ** 2
    b = np.where(r2 < 25.0, 100, 0) + (x + 2 * y + 3 * z) % 21
    return b.astype(np.int64)


B = base()
ARRAYS = {
    "u8": B.astype(np.uint8),
    "i8": (B - 60).astype(np.int8),
    "u16": (B * 500).astype(np.uint16),
    "i16": (B * 20 - 1000).astype(np.int16),
    "u32": (B * 30_000_000).astype(np.uint32),
    "i32": (B * -10_000_000 + 500_000_000).astype(np.int32),
    "f32": (B * 0.25 - 3.5).astype(np.float32),
    "f64": (B / 7.0).astype(np.float64),
}
# The original's type in the sidecar: luz keeps int8 as int16 and 32-bit integers as float64.
SIDECAR_TYPE = {"u8": "uint8", "i8": "int16", "u16": "uint16", "i16": "int16",
                "u32": "float64", "i32": "float64", "f32": "float32", "f64": "float64"}
NP_OF = {"uint8": np.uint8, "int16": np.int16, "uint16": np.uint16, "float32": np.float32,
         "float64": np.float64}


def original(name, values, writer):
    dtype = SIDECAR_TYPE.get(name, name)
    values = np.asarray(values).astype(NP_OF[dtype])
    values.astype(values.dtype.newbyteorder("<")).tofile(os.path.join(OUT, f"ref_{name}.raw"))
    with open(os.path.join(OUT, f"ref_{name}.json"), "w") as f:
        json.dump({"dims": [NX, NY, NZ], "dtype": dtype, "spacing": list(SPACING),
                   "byte_order": "little", "origin": list(ORIGIN), "writer": writer}, f)
        f.write("\n")


def sitk_image(a):
    img = sitk.GetImageFromArray(a)
    img.SetSpacing(SPACING)
    img.SetOrigin(ORIGIN)
    return img


def metaimage():
    cases = [("i8", "i8.mha", False), ("u8", "u8.mhd", False), ("u16", "u16.mhd", True),
             ("i16", "i16.mha", False), ("i16", "i16_z.mha", True), ("u32", "u32.mha", False),
             ("i32", "i32.mha", True), ("f32", "f32.mha", True), ("f64", "f64.mhd", True)]
    for name, file, compress in cases:
        sitk.WriteImage(sitk_image(ARRAYS[name]), os.path.join(OUT, file), compress)
        back = sitk.GetArrayFromImage(sitk.ReadImage(os.path.join(OUT, file)))
        assert np.array_equal(back, ARRAYS[name]), file


def vti(name, file, mode, compress, header64=False, encode_appended=False):
    a = ARRAYS[name]
    img = vtk.vtkImageData()
    img.SetDimensions(NX, NY, NZ)
    img.SetSpacing(SPACING)
    img.SetOrigin(ORIGIN)
    arr = numpy_support.numpy_to_vtk(a.ravel(), deep=True)
    arr.SetName("values")
    img.GetPointData().SetScalars(arr)
    w = vtk.vtkXMLImageDataWriter()
    w.SetFileName(os.path.join(OUT, file))
    w.SetInputData(img)
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary,
     "appended": w.SetDataModeToAppended}[mode]()
    w.SetEncodeAppendedData(1 if encode_appended else 0)
    if compress:
        w.SetCompressorTypeToZLib()
    else:
        w.SetCompressorTypeToNone()
    if header64:
        w.SetHeaderTypeToUInt64()
    else:
        w.SetHeaderTypeToUInt32()
    assert w.Write() == 1, file
    r = vtk.vtkXMLImageDataReader()
    r.SetFileName(os.path.join(OUT, file))
    r.Update()
    back = numpy_support.vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())
    assert np.array_equal(back, a.ravel()), file


def nifti():
    affine = np.diag([SPACING[0], SPACING[1], SPACING[2], 1.0])
    affine[:3, 3] = ORIGIN
    for name, file, cls in [("i16", "i16.nii", nib.Nifti1Image), ("f32", "f32.nii.gz", nib.Nifti1Image),
                            ("u16", "u16_nifti2.nii", nib.Nifti2Image)]:
        img = cls(ARRAYS[name].transpose(2, 1, 0), affine)
        img.header.set_data_dtype(ARRAYS[name].dtype)
        nib.save(img, os.path.join(OUT, file))
        back = np.asarray(nib.load(os.path.join(OUT, file)).dataobj).transpose(2, 1, 0)
        assert np.array_equal(back, ARRAYS[name]), file
    # Scaled: uint8 stored, scl_slope 0.5 and scl_inter -10 set in the header bytes; the
    # original is what nibabel reads back (float64).
    path = os.path.join(OUT, "u8_scaled.nii")
    img = nib.Nifti1Image(ARRAYS["u8"].transpose(2, 1, 0), affine)
    img.header.set_data_dtype(np.uint8)
    nib.save(img, path)
    with open(path, "r+b") as f:
        f.seek(112)
        f.write(struct.pack("<ff", 0.5, -10.0))
    back = nib.load(path).get_fdata(dtype=np.float64).transpose(2, 1, 0)
    assert np.array_equal(back, ARRAYS["u8"] * 0.5 - 10.0)
    original("u8_scaled", back, f"nibabel {nib.__version__} get_fdata")
    return back


def main():
    os.makedirs(OUT, exist_ok=True)
    SIDECAR_TYPE["u8_scaled"] = "float64"
    writers = f"SimpleITK {sitk.Version.VersionString()}, vtk {vtk.vtkVersion.GetVTKVersion()}, " \
              f"nibabel {nib.__version__}, numpy {np.__version__}"
    for name, a in ARRAYS.items():
        original(name, a, writers)
    metaimage()
    vti("i16", "i16_ascii.vti", "ascii", False)
    vti("u8", "u8_binary.vti", "binary", False)
    vti("f64", "f64_binary_zlib.vti", "binary", True, header64=True)
    vti("f32", "f32_appended.vti", "appended", False)
    vti("u16", "u16_appended_zlib.vti", "appended", True, header64=True)
    vti("i32", "i32_appended_base64.vti", "appended", True, encode_appended=True)
    nifti()
    with open(os.path.join(OUT, "VERSIONS.txt"), "w") as f:
        f.write(f"written by scripts/make-format-test-data.py with {writers}, "
                f"Python {sys.version.split()[0]}\n")


if __name__ == "__main__":
    main()
