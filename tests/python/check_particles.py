"""Opens a run's particle exports with ASE (extended XYZ, and its LAMMPS
dump reader) and, when it is installed, OVITO, and compares them with the
run's particles.csv scaled by the voxel size of its summary.json.

Usage: check_particles.py RUN_DIR STEM (the --out of
`voxpack export --format xyz,lammps`). Called by tests/suite/units.rs;
prints one `... ok` line per reader.
"""
import csv
import importlib.util
import json
import sys

import ase.io
import numpy as np

run, stem = sys.argv[1:3]
summary = json.load(open(f"{run}/summary.json"))
size = summary["units"]["voxel_size"]
cell = np.array(summary["box"]["size"])
with open(f"{run}/particles.csv") as f:
    rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
centroids = np.array([[float(r[k]) for k in ("cx", "cy", "cz")] for r in rows]) * size
quats = np.array([[float(r[k]) for k in ("qw", "qx", "qy", "qz")] for r in rows])
voxels = np.array([int(r["voxels"]) for r in rows])
names = [summary["scene_species"][0]["name"]]  # the first species, for a name check

atoms = ase.io.read(f"{stem}.xyz", format="extxyz")
assert len(atoms) == len(rows)
assert np.allclose(atoms.get_positions(), centroids), "positions"
assert np.allclose(atoms.cell.lengths(), cell) and np.allclose(atoms.cell.angles(), 90)
assert list(atoms.pbc) == [summary["box"][a] == "periodic" for a in "xy"] + [False]
assert np.array_equal(atoms.arrays["id"], [int(r["id"]) for r in rows])
assert np.array_equal(atoms.arrays["voxels"], voxels)
# OVITO's order: x, y, z, w.
assert np.allclose(atoms.arrays["orientation"], quats[:, [1, 2, 3, 0]])
assert atoms.info["unit"] == summary["units"]["unit"]
assert names[0] in set(atoms.arrays["type_name"])
print(f"ase extxyz ok: {len(atoms)} particles, cell {atoms.cell.lengths()}")

dump = ase.io.read(f"{stem}.lammpstrj", format="lammps-dump-text")
assert len(dump) == len(rows)
# ASE orders the atoms by id (voxpack's id + 1).
assert np.allclose(dump.get_positions(), centroids), "dump positions"
assert np.allclose(dump.cell.lengths(), cell)
print(f"ase lammps-dump ok: {len(dump)} atoms")

if importlib.util.find_spec("ovito") is not None:
    from ovito.io import import_file

    for path in (f"{stem}.xyz", f"{stem}.lammpstrj"):
        data = import_file(path).compute()
        order = np.argsort(np.asarray(data.particles["Particle Identifier"]))
        pos = np.asarray(data.particles.positions)[order]
        ori = np.asarray(data.particles["Orientation"])[order]
        assert np.allclose(pos, centroids), path
        assert np.allclose(ori, quats[:, [1, 2, 3, 0]]), path
    print("ovito ok: positions and orientations of both files")
