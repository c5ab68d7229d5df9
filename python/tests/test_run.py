"""voxpack.run and the arrays of a Packing: in memory and in a folder, the
same bits as the command line, and arrays that agree with each other."""

import json

import numpy as np
import pytest

import voxpack
from conftest import SMALL_SCENE, box_bits


@pytest.fixture(scope="module")
def packed():
    return voxpack.run(SMALL_SCENE, progress=False)


def test_a_packing_in_memory_has_its_particles_and_no_folder(packed):
    assert packed.folder is None
    assert packed.stop in ("settled", "max_steps")
    assert packed.shape == (40, 24, 28)
    assert packed.shape_xyz == (28, 24, 40)
    assert packed.voxel_size == 1.0
    parts = packed.particles
    ids = np.asarray(parts["id"])
    assert list(ids) == list(range(50))
    assert int(np.asarray(parts["voxels"]).sum()) == int(packed.solid.sum())


def test_solid_pores_labels_and_species_agree(packed):
    solid = packed.solid
    assert solid.dtype == np.bool_ and solid.flags.c_contiguous
    assert np.array_equal(packed.pores, ~solid)
    labels = packed.labels()
    assert labels.dtype == np.uint32
    assert np.array_equal(labels > 0, solid)
    # Every particle's voxels carry its label, as many as it has.
    counts = np.bincount(labels.ravel(), minlength=51)[1:]
    assert np.array_equal(counts, np.asarray(packed.particles["voxels"]))
    species = packed.species()
    assert set(np.unique(species)) == {0, 1, 2}
    assert np.array_equal(species > 0, solid)
    # The x-first view is the same voxels.
    xyz = packed.solid_xyz
    assert xyz.shape == (28, 24, 40)
    z, y, x = np.argwhere(solid)[0]
    assert xyz[x, y, z] and np.array_equal(xyz.transpose(), solid)
    # Each array is its own: changing one leaves the next untouched.
    solid[...] = False
    assert packed.solid.any()


def test_the_summary_in_memory_is_measured_like_the_folders(packed, tmp_path):
    s = packed.summary
    assert s["particles"]["inserted"] == 50
    assert s["backing"] == "memory"
    folder = voxpack.run(SMALL_SCENE, tmp_path / "run", progress=False)
    on_disk = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert folder.summary == on_disk
    for key in ("bed", "surface", "contacts", "steps", "particles"):
        assert s[key] == on_disk[key], key


def test_the_box_is_the_command_lines_bit_for_bit(cli, scene_file, tmp_path):
    cli("run", scene_file, "--out", tmp_path / "cli", "--seed", 11, "--quiet")
    p = voxpack.run(scene_file, tmp_path / "py", seed=11, threads=1, progress=False)
    cli_bits = (tmp_path / "cli" / "box.bits").read_bytes()
    assert (tmp_path / "py" / "box.bits").read_bytes() == cli_bits
    assert (tmp_path / "py" / "particles.bin").read_bytes() == (
        tmp_path / "cli" / "particles.bin"
    ).read_bytes()
    assert np.array_equal(p.solid, box_bits(tmp_path / "cli", p.shape_xyz))
    # In memory, on two threads, from a dict: the same box.
    scene = {
        "seed": 11,
        "box": {"nx": 28, "ny": 24, "nz": 40, "x": "wall"},
        "insertion": {"per_event": 2, "every": 3},
        "stop": {"max_steps": 1500},
        "species": [
            {"name": "ball", "shape": "sphere", "diameter": 6, "count": 30},
            {
                "name": "brick",
                "shape": "cuboid",
                "size": [7, 3, 4],
                "count": 20,
                "rotation": {"step": 30, "initial": "random"},
            },
        ],
    }
    q = voxpack.run(scene, threads=2, progress=False)
    assert np.array_equal(q.solid, p.solid)
    # particles.csv and the particle table say the same.
    rows = np.genfromtxt(tmp_path / "cli" / "particles.csv", delimiter=",", names=True, dtype=None,
                         encoding="utf-8")
    parts = q.particles
    assert np.array_equal(np.asarray(parts["voxels"]), rows["voxels"])
    cx = np.asarray(parts["cx"]) if "cx" in parts else parts["centroid"][:, 0]
    assert np.allclose(cx, rows["cx"])


def test_seed_and_max_steps_replace_the_scenes():
    a = voxpack.run(SMALL_SCENE, seed=1, max_steps=40, progress=False)
    b = voxpack.run(SMALL_SCENE, seed=2, max_steps=40, progress=False)
    assert a.step == 40 and a.stop == "max_steps"
    assert not np.array_equal(a.solid, b.solid)


def test_progress_goes_to_the_reporter_given():
    class Reporter:
        def __init__(self):
            self.updates, self.closed = [], False

        def update(self, step, inserted, total, max_steps):
            self.updates.append((step, inserted, total, max_steps))

        def close(self):
            self.closed = True

    r = Reporter()
    voxpack.run(SMALL_SCENE, progress=r)
    assert r.closed
    # The first update comes after 0.1 s, which a fast machine may beat.
    for step, inserted, total, max_steps in r.updates:
        assert 0 < step <= max_steps == 1500 and 0 <= inserted <= total == 50


def test_progress_with_true_works_with_or_without_tqdm(capsys):
    p = voxpack.run(SMALL_SCENE, max_steps=30, progress=True)
    assert p.step == 30


def test_fixed_voxels_are_solid_and_marked_in_labels_and_species():
    scene = {
        "seed": 4,
        "box": {"nx": 24, "ny": 24, "nz": 30},
        "stop": {"max_steps": 400},
        "container": {"shape": "cylinder", "diameter": 20},
        "species": [{"shape": "sphere", "diameter": 5, "count": 15}],
    }
    p = voxpack.run(scene, progress=False)
    labels, species, solid = p.labels(), p.species(), p.solid
    fixed = labels == np.iinfo(np.uint32).max
    assert fixed.any() and np.array_equal(fixed, species == 255)
    # Outside the cylinder every column is fixed from floor to top.
    assert fixed[:, 0, 0].all() and not fixed[:, 12, 12].any()
    particle_voxels = int(np.asarray(p.particles["voxels"]).sum())
    assert int(solid.sum()) == particle_voxels + int(fixed.sum())
    assert not (p.pores & fixed).any()


def test_with_pandas_the_particles_are_a_dataframe_of_particles_csvs_columns(packed):
    pytest.importorskip("pandas")
    df = packed.particles
    assert list(df.columns) == (
        "id species name x y z cx cy cz qw qx qy qz voxels".split()
    )
    assert int(df["voxels"].sum()) == int(packed.solid.sum())
