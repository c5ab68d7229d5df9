"""voxpack: pack arbitrarily shaped voxel particles into a box, from Python.

The packer itself is voxpack's Rust library, called in this process (no
subprocess, no files unless asked for). A minimal session::

    import voxpack
    p = voxpack.run("runs/examples/spheres.toml", seed=7)
    print(p.summary["bed"], p.solid.mean())
    pores = p.pores                     # bool [z, y, x], True = void
    labels = p.labels()                 # uint32, particle id + 1

Functions: ``run``, ``load``, ``resume``, ``verify``, ``shape``. Results:
``Packing`` (and ``Shape``, ``Verification``). Errors: ``VoxpackError``
and its subclasses (``SceneError``, ``SettingError``, ``RunFolderError``,
``CorruptFileError``, ``TooLargeError``, ``FileError``).

While a packing runs, the GIL is released (other Python threads go on);
Ctrl-C, or a notebook's interrupt, stops it after the current step: a run
with a folder writes a checkpoint and raises ``KeyboardInterrupt`` naming
the ``voxpack.resume(...)`` call that goes on with it.
"""

import json
import os
import pathlib

import numpy as np

from . import _progress
from . import _voxpack
from ._errors import (
    CorruptFileError,
    FileError,
    RunFolderError,
    SceneError,
    SettingError,
    TooLargeError,
    VoxpackError,
)
from ._packing import Packing

__all__ = [
    "run",
    "load",
    "resume",
    "verify",
    "shape",
    "Packing",
    "Shape",
    "Verification",
    "VoxpackError",
    "SceneError",
    "SettingError",
    "RunFolderError",
    "CorruptFileError",
    "TooLargeError",
    "FileError",
]


def _scene_arg(scene):
    """(kind, text) of a scene given as a path, TOML text or a dict."""
    if isinstance(scene, dict):
        return "json", json.dumps(scene)
    if isinstance(scene, os.PathLike):
        return "path", os.fspath(scene)
    if isinstance(scene, str):
        # A string is a file when one is there, or when it cannot be TOML
        # (no '=' and no line break): then a missing file is the error.
        if os.path.exists(scene) or ("=" not in scene and "\n" not in scene):
            return "path", scene
        return "toml", scene
    raise TypeError(
        f"scene: a path, TOML text or a dict, not {type(scene).__name__}"
    )


def run(scene, out=None, *, seed=None, threads=None, max_steps=None, progress=True):
    """Packs ``scene`` and returns its ``Packing``.

    scene: the path of a scene file (str or ``os.PathLike``), the TOML text
        of a scene, or a dict of the same keys (``{"box": {"nx": 64, ...},
        "species": [{...}]}``). Paths in TOML text or a dict are relative to
        the current folder, in a file to the file's folder.
    out: a run folder, as ``voxpack run SCENE --out DIR``: created if
        missing (refused if it holds another run), checkpointed as the
        scene's ``[checkpoint]`` says, and given every result file
        (``summary.json``, CSV tables, pictures); it can be resumed, loaded
        and verified later. None (the default): the packing runs in memory
        only, with no folder, no checkpoint and no file; an interrupt then
        loses it.
    seed, max_steps: replace the scene's ``seed`` and ``[stop] max_steps``.
    threads: threads of the sweep (default: all cores); the result does
        not depend on it.
    progress: True: a tqdm bar if tqdm is installed, else a line on stderr
        every 10 s; False: nothing; or an object with
        ``update(step, inserted, total, max_steps)`` and ``close()``.

    The same scene and seed give the same box, bit for bit, as the command
    line, on any thread count, in memory or in a folder. A run that stops
    with a full box warns (the command line's exit code 3) and returns.
    Raises ``SceneError`` (a bad scene), ``RunFolderError`` (``out`` not
    usable), ``TooLargeError``, ``SettingError``, ``FileError``, and
    ``KeyboardInterrupt`` when interrupted.
    """
    kind, text = _scene_arg(scene)
    raw = _voxpack.run(
        kind,
        text,
        None if out is None else os.fspath(out),
        seed,
        threads,
        max_steps,
        _progress.reporter(progress),
    )
    return Packing(raw)


def load(run_dir):
    """The ``Packing`` of the run folder ``run_dir`` (the ``out`` of a run,
    finished or stopped at a checkpoint), at its last complete checkpoint.
    Nothing in the folder is changed (a box found ahead of its checkpoint
    is re-drawn in memory, with a warning). Raises ``RunFolderError``,
    ``CorruptFileError`` (a file that fails its checksum)."""
    return Packing(_voxpack.load(os.fspath(run_dir)))


def resume(run_dir, *, threads=None, progress=True):
    """Goes on with the run in ``run_dir`` from its last complete
    checkpoint, to the same result bit for bit as if it had never stopped,
    and returns its ``Packing``; as ``voxpack resume DIR``. A finished run
    whose results are written is only loaded. Interrupts as ``run``."""
    raw = _voxpack.resume(os.fspath(run_dir), threads, _progress.reporter(progress))
    return Packing(raw)


class Verification:
    """What ``verify`` found: ``checks``, a list of ``(ok, message)``, one
    per check, as ``voxpack verify`` prints them; true when all passed."""

    def __init__(self, folder, checks):
        self.folder = folder
        self.checks = checks

    @property
    def passed(self):
        return all(ok for ok, _ in self.checks)

    def __bool__(self):
        return self.passed

    def __str__(self):
        lines = [f"{'ok  ' if ok else 'FAIL'}  {message}" for ok, message in self.checks]
        failed = sum(1 for ok, _ in self.checks if not ok)
        n = len(self.checks)
        lines.append(
            f"{self.folder}: all {n} checks passed"
            if failed == 0
            else f"{self.folder}: {failed} of {n} checks failed"
        )
        return "\n".join(lines)

    def __repr__(self):
        return f"<voxpack.Verification {self.folder}: {'passed' if self.passed else 'FAILED'}>"


def verify(run_dir):
    """Checks the run folder ``run_dir`` without changing it, as
    ``voxpack verify DIR``: every file against the checksums of its state,
    the particles re-drawn and compared with ``box.bits`` bit for bit, no
    two overlapping. Returns a ``Verification`` (false when a check
    failed); raises ``RunFolderError`` when the folder cannot be read at
    all."""
    return Verification(pathlib.Path(run_dir), _voxpack.verify(os.fspath(run_dir)))


class Shape:
    """One shape voxelised and measured (``voxpack.shape``).

    ``voxels``: bool array ``[z, y, x]`` of its bounding box; ``extent``:
    (x, y, z) voxels; ``name``, ``kind``; ``one_piece`` (26-connected);
    and the measures of ``voxpack shape``: ``count`` (voxels),
    ``equivalent_diameter``, ``principal_lengths``, ``elongation``,
    ``flatness``, ``surface_area``, ``sphericity`` (also all in
    ``measures``, a dict).
    """

    def __init__(self, voxels, extent, measures, name, kind, one_piece):
        self.voxels = voxels
        self.extent = extent
        self.measures = measures
        self.name = name
        self.kind = kind
        self.one_piece = one_piece

    def __getattr__(self, key):
        measures = self.__dict__.get("measures", {})
        if key == "count":
            return measures["voxels"]
        if key in measures:
            return measures[key]
        raise AttributeError(key)

    def __repr__(self):
        x, y, z = self.extent
        return (
            f"<voxpack.Shape {self.name} ({self.kind}): {self.count} voxels, "
            f"{x} x {y} x {z}, d_eq {self.equivalent_diameter:.2f}>"
        )


def shape(spec, *, scale=1.0, rotate=None):
    """Voxelises and measures one shape as ``voxpack shape SPEC`` does.

    spec: a dict of species keys (``{"shape": "ellipsoid", "size": [20, 12,
        8]}``), the same keys as inline TOML (``'shape = "sphere", diameter
        = 9'``), or the path of a shape file (``.stl``, ``.npy``,
        ``.nhdr``, ``.nrrd``).
    scale: voxels per mesh unit (``.stl``) or per file voxel.
    rotate: (a, b, c) whole degrees, R = Rx(a)·Ry(b)·Rz(c), as a turned
        particle.

    Returns a ``Shape``. Raises ``SceneError`` for bad keys.
    """
    if isinstance(spec, dict):
        kind, text = "json", json.dumps(spec)
    elif isinstance(spec, os.PathLike) or (
        isinstance(spec, str) and "=" not in spec and "\n" not in spec
    ):
        kind, text = "path", os.fspath(spec)
    elif isinstance(spec, str):
        kind, text = "toml", spec
    else:
        raise TypeError(f"spec: species keys (dict or str) or a path, not {type(spec).__name__}")
    rot = None if rotate is None else tuple(int(a) for a in rotate)
    buf, (extent, measures, name, kind, one_piece) = _voxpack.shape(
        kind, text, float(scale), rot
    )
    ex, ey, ez = extent
    voxels = np.frombuffer(buf, dtype=np.bool_).reshape(ez, ey, ex)
    return Shape(voxels, tuple(extent), json.loads(measures), name, kind, one_piece)
