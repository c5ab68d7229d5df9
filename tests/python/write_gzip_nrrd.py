"""Writes a voxel map as pynrrd saves it by default (gzip encoding,
NRRD0005, data[x, y, z], space directions and units, like 3D Slicer's
segmentations), and prints its solid voxel count.

Usage: write_gzip_nrrd.py OUT.nrrd. Called by tests/suite/shapes.rs.
"""
import sys

import nrrd
import numpy as np

i = np.indices((14, 15, 16)).astype(float) + 0.5
ball = ((i[0] - 7) ** 2 + (i[1] - 7.5) ** 2 / 1.2 + (i[2] - 8) ** 2 < 30).astype(np.uint8)
ball[7, 3:12, 8] = 2  # any nonzero value is solid
nrrd.write(
    sys.argv[1],
    ball,
    header={"space directions": np.eye(3) * 0.5, "space units": ["mm"] * 3},
)
header = nrrd.read_header(sys.argv[1])
assert header["encoding"] == "gzip", header["encoding"]
print(int((ball != 0).sum()))
