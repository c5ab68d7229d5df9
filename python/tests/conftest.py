"""Shared fixtures of the Python package's tests: a small scene, the
command line's binary (to compare with), and helpers to read a run
folder's box the way NumPy users would."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

# Two species, one of them turning, in a box with a wall: small enough to
# pack in well under a second, and every array has something to show.
SMALL_SCENE = """\
seed = 3
[box]
nx = 28
ny = 24
nz = 40
x = "wall"
[insertion]
per_event = 2
every = 3
[stop]
max_steps = 1500
[[species]]
name = "ball"
shape = "sphere"
diameter = 6
count = 30
[[species]]
name = "brick"
shape = "cuboid"
size = [7, 3, 4]
count = 20
[species.rotation]
step = 30
initial = "random"
"""


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL_SCENE)
    return path


def cli_binary():
    """The command line built by ``cargo build``/``cargo test`` (or named
    by VOXPACK_CLI)."""
    named = os.environ.get("VOXPACK_CLI")
    path = pathlib.Path(named) if named else ROOT / "target" / "debug" / "voxpack"
    if not path.is_file():
        pytest.skip(f"no voxpack binary at {path}: run `cargo build` first or set VOXPACK_CLI")
    return path


@pytest.fixture
def cli():
    binary = cli_binary()

    def run(*args, check=True):
        return subprocess.run(
            [str(binary), *map(str, args)], capture_output=True, text=True, check=check
        )

    return run


def box_bits(folder, shape_xyz):
    """The solid voxels of ``folder/box.bits`` as bool [z, y, x]: u64 words,
    rows of x padded to whole words, bit x % 64 of word x // 64."""
    nx, ny, nz = shape_xyz
    wpr = (nx + 63) // 64
    words = np.fromfile(folder / "box.bits", dtype="<u8").reshape(nz, ny, wpr)
    bits = np.unpackbits(words.view(np.uint8), axis=-1, bitorder="little")
    return bits[..., :nx].astype(bool)
