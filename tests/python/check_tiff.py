"""Opens a `.tif` stack with tifffile (the reader scikit-image and napari
use, and which reads ImageJ's metadata as Fiji does) and compares its pages,
spacing and unit with the `.npy` of the same export and the run's summary.

Usage: check_tiff.py RUN_DIR FILE.tif FILE.npy. Called by
tests/suite/units.rs; prints `tifffile ok`.
"""
import json
import sys
from fractions import Fraction

import numpy as np
import tifffile

run, tif, npy = sys.argv[1:4]
summary = json.load(open(f"{run}/summary.json"))
size = summary["units"]["voxel_size"]
unit = summary["units"]["unit"]
a = np.load(npy)  # (nz, ny, nx)
with tifffile.TiffFile(tif) as t:
    assert t.is_imagej, "ImageJ's description"
    stack = t.asarray()
    meta = t.imagej_metadata
    page = t.pages[0]
    xres = page.tags["XResolution"].value
    yres = page.tags["YResolution"].value
    assert len(t.pages) == a.shape[0]
assert stack.shape == a.shape, (stack.shape, a.shape)
assert np.array_equal(stack.astype(a.dtype), a)
assert meta["spacing"] == size and meta["slices"] == a.shape[0], meta
assert meta.get("unit", "voxel") == unit, meta
# Pixels per unit, as ImageJ reads them: 1 / voxel size.
assert abs(float(Fraction(*xres)) - 1 / size) < 1e-9 and xres == yres, xres
print(f"tifffile ok: {len(stack)} pages {stack.shape[1:]} {stack.dtype}, spacing {meta['spacing']} {unit}")
