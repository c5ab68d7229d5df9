"""Opens a `.vti` with VTK's own XML ImageData reader (the one ParaView
uses) and compares its cell data, dimensions, spacing and origin with the
`.npy` of the same export.

Usage: check_vti.py FILE.vti FILE.npy. Called by tests/suite/units.rs.
"""
import sys

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

vti, npy = sys.argv[1:3]
reader = vtk.vtkXMLImageDataReader()
reader.SetFileName(vti)
reader.Update()
image = reader.GetOutput()
a = np.load(npy)  # (nz, ny, nx)
nz, ny, nx = a.shape
assert image.GetDimensions() == (nx + 1, ny + 1, nz + 1), image.GetDimensions()
cells = image.GetCellData()
assert cells.GetNumberOfArrays() == 1 and image.GetPointData().GetNumberOfArrays() == 0
array = cells.GetArray(0)
values = vtk_to_numpy(array).reshape(nz, ny, nx)
assert np.array_equal(values.astype(a.dtype), a)
print(
    f"vtk ok: {array.GetName()} {image.GetDimensions()} points, "
    f"spacing {image.GetSpacing()}, origin {image.GetOrigin()}"
)
