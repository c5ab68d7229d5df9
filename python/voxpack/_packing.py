"""``Packing``: a packed box and its particles, as NumPy arrays.

Axis order: every volume is indexed ``a[z, y, x]`` (C order, x fastest),
the order of the box in memory and of ``voxpack export --format npy``, so
``a[z]`` is a horizontal layer and z = 0 the floor. The ``*_xyz`` views
index ``a[x, y, z]``: the same array transposed, no copy (its strides are
Fortran order's).

What each volume costs: the box is kept as one bit per voxel, so every
volume is made anew at each call, unpacked or re-drawn from the particle
table straight into memory that NumPy then owns, without a second copy:
one byte per voxel for ``solid``, ``pores`` and ``species()``, four for
``labels()`` (a 512^3 box: 128 MiB, or 512 MiB for labels). Memory is
checked first (``TooLargeError`` beyond 80 % of what is available).
Keep the array you use rather than asking again.
"""

import json
import pathlib

import numpy as np


class Packing:
    """A packing: the result of ``voxpack.run``, ``voxpack.resume`` or
    ``voxpack.load``. It holds the box (in memory, or mapped from the run
    folder's ``box.bits`` for a box over 1 GiB, whose folder is then
    locked for as long as this object lives) and its particles."""

    def __init__(self, raw):
        self._raw = raw
        self._summary = None

    def __repr__(self):
        nx, ny, nz = self.shape_xyz
        inserted, total = self._raw.counts()
        where = self.folder if self.folder is not None else "in memory"
        return (
            f"<voxpack.Packing {nx} x {ny} x {nz} voxels, {inserted} of {total} particles, "
            f"step {self.step} ({self.stop or 'not finished'}), {where}>"
        )

    # -- facts -----------------------------------------------------------

    @property
    def shape(self):
        """(nz, ny, nx): the shape of every volume."""
        nx, ny, nz = self._raw.dims()
        return (nz, ny, nx)

    @property
    def shape_xyz(self):
        """(nx, ny, nz): the box's size along x, y, z."""
        return tuple(self._raw.dims())

    @property
    def folder(self):
        """The run folder (a ``pathlib.Path``), or None for a packing made
        in memory (``out=None``)."""
        folder = self._raw.folder()
        return None if folder is None else pathlib.Path(folder)

    @property
    def step(self):
        """Time steps done."""
        return self._raw.step()

    @property
    def stop(self):
        """Why the run ended: ``"settled"``, ``"max_steps"`` or
        ``"box_full"``; None for a run loaded at a checkpoint before its
        end."""
        stop = self._raw.stop()
        return None if stop is None else stop[0]

    @property
    def voxel_size(self):
        """The length of one voxel: the scene's ``[box] voxel_size``, or 1.0
        when the scene gives none (every length is then in voxels)."""
        return self._raw.voxel_size()

    @property
    def scene(self):
        """The scene as TOML text (for a run folder, its ``scene.toml``)."""
        return self._raw.scene_toml()

    # -- volumes ---------------------------------------------------------

    @property
    def solid(self):
        """Bool array ``[z, y, x]``: True where a particle or a fixed voxel
        (container, base) is. A new array at each access (one byte per
        voxel, one pass over the box)."""
        return self._volume(self._raw.occupancy(False), np.bool_)

    @property
    def pores(self):
        """Bool array ``[z, y, x]``: True where the box is void, PoreSpy's
        convention (``porespy.metrics.porosity(p.pores)``). A new array at
        each access, as ``solid``; the same as ``~p.solid`` without the
        second array."""
        return self._volume(self._raw.occupancy(True), np.bool_)

    @property
    def solid_xyz(self):
        """``solid`` indexed ``[x, y, z]`` (a transposed view of a new
        array; ``np.ascontiguousarray`` makes a C-ordered copy)."""
        return self.solid.transpose()

    @property
    def pores_xyz(self):
        """``pores`` indexed ``[x, y, z]`` (a transposed view)."""
        return self.pores.transpose()

    def labels(self):
        """uint32 array ``[z, y, x]``: the id + 1 of the particle owning
        each voxel (the ``id`` of ``particles``), 0 void, 2^32 - 1 a fixed
        voxel; as ``voxpack export --data labels``. Re-drawn from the
        particle table: four bytes per voxel, a pass over every particle's
        voxels."""
        return self._volume(self._raw.labels(), np.uint32)

    def species(self):
        """uint8 array ``[z, y, x]``: the species (index in the scene's
        ``[[species]]`` list) + 1 of the owner of each voxel, 0 void, 255 a
        fixed voxel; as ``voxpack export --data species``. Re-drawn as
        ``labels()``, one byte per voxel."""
        return self._volume(self._raw.species(), np.uint8)

    def _volume(self, buffer, dtype):
        # frombuffer views the bytearray: no copy; the array keeps it alive.
        return np.frombuffer(buffer, dtype=dtype).reshape(self.shape)

    # -- tables ----------------------------------------------------------

    @property
    def particles(self):
        """The particles, by id, as ``particles.csv`` lists them: a pandas
        DataFrame when pandas is installed, else a dict of NumPy arrays:
        ``id`` (uint32), ``species`` (uint16, the index of the species, or
        of its size class, in ``summary["species"]``), ``name``,
        ``anchor`` (int32, n x 3: the low corner of the particle's bounding
        box), ``centroid`` (float64, n x 3: of its voxels, wrapped into a
        periodic box), ``quaternion`` (float64, n x 4: w, x, y, z, body to
        box), ``voxels`` (uint64). The DataFrame has one column per
        component (``x, y, z, cx, cy, cz, qw, qx, qy, qz``). Made at each
        access (about 100 bytes per particle)."""
        cols = self._raw.particles()
        names = np.array(cols["names"], dtype=object)
        table = {
            "id": np.frombuffer(cols["id"], dtype=np.uint32),
            "species": np.frombuffer(cols["species"], dtype=np.uint16),
        }
        table["name"] = names[table["species"].astype(np.intp)]
        table["anchor"] = np.frombuffer(cols["anchor"], dtype=np.int32).reshape(-1, 3)
        table["centroid"] = np.frombuffer(cols["centroid"], dtype=np.float64).reshape(-1, 3)
        table["quaternion"] = np.frombuffer(cols["quaternion"], dtype=np.float64).reshape(-1, 4)
        table["voxels"] = np.frombuffer(cols["voxels"], dtype=np.uint64)
        try:
            import pandas as pd
        except ImportError:
            return table
        flat = {"id": table["id"], "species": table["species"], "name": table["name"]}
        for i, axis in enumerate("xyz"):
            flat[axis] = table["anchor"][:, i]
        for i, axis in enumerate("xyz"):
            flat["c" + axis] = table["centroid"][:, i]
        for i, part in enumerate("wxyz"):
            flat["q" + part] = table["quaternion"][:, i]
        flat["voxels"] = table["voxels"]
        return pd.DataFrame(flat)

    @property
    def summary(self):
        """The run's ``summary.json`` as a dict: the folder's file for a
        finished run, else measured now as ``voxpack stats`` would (for a
        packing in memory, or a run loaded at a checkpoint). Measured once
        and kept."""
        if self._summary is None:
            self._summary = json.loads(self._raw.summary_json())
        return self._summary
