"""Opens a run's exports with the readers users use, NumPy and pynrrd, and
checks what they see against the run's own summary.json.

Usage: check_exports.py RUN_DIR PORES_STEM PORES_XYZ_STEM OCCUPANCY_STEM
(the stems of `voxpack export --data pores --format raw,npy`, of
`--data pores --format npy-xyz` and of `--format raw`). Called by
tests/suite/units.rs; prints one `... ok` line per reader.
"""
import json
import sys

import numpy as np
import nrrd

run, pores_stem, xyz_stem, occ_stem = sys.argv[1:5]
summary = json.load(open(f"{run}/summary.json"))
nx, ny, nz = (summary["box"][k] for k in ("nx", "ny", "nz"))
size = summary["units"]["voxel_size"]
unit = summary["units"]["unit"]

# NumPy: (z, y, x) in C order and (x, y, z) in Fortran order, the same data.
zyx = np.load(f"{pores_stem}.npy")
xyz = np.load(f"{xyz_stem}.npy", mmap_mode="r")
assert zyx.dtype == np.bool_ and zyx.shape == (nz, ny, nx), (zyx.dtype, zyx.shape)
assert xyz.dtype == np.bool_ and xyz.shape == (nx, ny, nz), (xyz.dtype, xyz.shape)
assert xyz.flags.f_contiguous
assert np.array_equal(xyz, zyx.transpose(2, 1, 0))
# PoreSpy's convention: True = pore, so the mean is the porosity.
porosity = 1.0 - summary["bed"]["box_fraction"]
assert abs(zyx.mean() - porosity) < 1e-12, (zyx.mean(), porosity)
print(f"numpy ok: pores {zyx.shape} bool, porosity {zyx.mean():.4f}, x-first view equal")

# pynrrd: data[x, y, z], the spacing and the unit of the header.
data, header = nrrd.read(f"{pores_stem}.nhdr")
assert data.shape == (nx, ny, nz) and np.array_equal(data.astype(bool), xyz)
assert np.allclose(header["space directions"], np.eye(3) * size), header["space directions"]
assert list(header["space units"]) == [unit] * 3, header["space units"]
assert np.allclose(header["space origin"], [0.5 * size] * 3), header["space origin"]
occ, _ = nrrd.read(f"{occ_stem}.nhdr")
assert np.array_equal(occ == 0, data == 1)
print(f"pynrrd ok: {data.shape}, spacing {size} {unit}, origin {list(header['space origin'])}")
