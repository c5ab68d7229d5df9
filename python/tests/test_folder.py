"""A run folder from Python: load, verify, resume, and the folder's locks
and checksums."""

import numpy as np
import pytest

import voxpack
from conftest import SMALL_SCENE


@pytest.fixture
def run_dir(tmp_path):
    out = tmp_path / "run"
    voxpack.run(SMALL_SCENE, out, progress=False)
    return out


def test_load_gives_the_packing_that_run_returned(run_dir):
    again = voxpack.run(SMALL_SCENE, progress=False)
    p = voxpack.load(run_dir)
    assert p.folder == run_dir
    assert np.array_equal(p.solid, again.solid)
    assert p.step == again.step and p.stop == again.stop
    assert p.summary["steps"] == p.step
    # Loading changes nothing, and several loads go together.
    q = voxpack.load(str(run_dir))
    assert np.array_equal(q.labels(), p.labels())


def test_verify_passes_a_good_folder_and_fails_a_damaged_box(run_dir):
    report = voxpack.verify(run_dir)
    assert report and report.passed and len(report.checks) > 3
    assert "all" in str(report) and "passed" in str(report)
    bits = bytearray((run_dir / "box.bits").read_bytes())
    bits[len(bits) // 2] ^= 0xFF
    (run_dir / "box.bits").write_bytes(bytes(bits))
    report = voxpack.verify(run_dir)
    assert not report
    assert any(not ok for ok, _ in report.checks)


def test_a_changed_scene_copy_is_refused_by_load(run_dir):
    scene = run_dir / "scene.toml"
    scene.write_text(scene.read_text().replace("seed = 3", "seed = 4"))
    with pytest.raises(voxpack.CorruptFileError) as e:
        voxpack.load(run_dir)
    assert "scene.toml: changed since the run wrote it" in str(e.value)
    assert isinstance(e.value, voxpack.RunFolderError)


def test_resume_of_a_finished_run_only_loads_it(run_dir):
    before = (run_dir / "box.bits").read_bytes()
    p = voxpack.resume(run_dir, progress=False)
    assert p.stop is not None
    assert (run_dir / "box.bits").read_bytes() == before
