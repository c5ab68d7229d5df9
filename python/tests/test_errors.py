"""Errors are the package's exceptions, with the command line's line."""

import pytest

import voxpack
from conftest import SMALL_SCENE


def test_a_bad_scene_key_is_a_scene_error_with_the_command_lines_message(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL_SCENE.replace("diameter = 6", "diameter = -6"))
    with pytest.raises(voxpack.SceneError) as e:
        voxpack.run(bad, progress=False)
    assert isinstance(e.value, ValueError) and isinstance(e.value, voxpack.VoxpackError)
    line = cli("run", bad, "--out", tmp_path / "out", check=False).stderr.strip()
    assert line == f"error: {e.value}"
    assert e.value.key is not None


def test_a_syntax_error_names_the_line():
    with pytest.raises(voxpack.SceneError) as e:
        voxpack.run(SMALL_SCENE.replace("[box]", "[box]\ncolour = 3"), progress=False)
    msg = str(e.value)
    assert "line 3" in msg and "colour" in msg and "\n" not in msg


def test_a_dict_with_an_unknown_key_is_a_scene_error():
    with pytest.raises(voxpack.SceneError, match="<scene dict>"):
        voxpack.run({"box": {"nx": 8, "ny": 8, "nz": 8}, "specis": []}, progress=False)


def test_a_missing_scene_file_is_a_file_error(tmp_path):
    with pytest.raises(voxpack.FileError) as e:
        voxpack.run(tmp_path / "none.toml", progress=False)
    assert isinstance(e.value, OSError)
    assert str(tmp_path / "none.toml") in str(e.value)


def test_threads_out_of_range_are_setting_errors():
    for threads, limit in [(0, "at least 1"), (5000, "at most 1024")]:
        with pytest.raises(voxpack.SettingError, match=f"threads: {threads}; {limit}"):
            voxpack.run(SMALL_SCENE, threads=threads, progress=False)


def test_a_folder_holding_a_run_is_refused_with_the_python_hint(tmp_path):
    out = tmp_path / "run"
    voxpack.run(SMALL_SCENE, out, max_steps=20, progress=False)
    with pytest.raises(voxpack.RunFolderError) as e:
        voxpack.run(SMALL_SCENE, out, progress=False)
    assert str(e.value) == (
        f"output folder {out}: already holds a run (summary.json); choose another out= or remove it "
        f"(to go on with it: voxpack.resume('{out}'))"
    )
    assert e.value.path == str(out)


def test_load_of_something_that_is_no_run_folder(tmp_path):
    with pytest.raises(voxpack.RunFolderError, match="is not a folder"):
        voxpack.load(tmp_path / "missing")
    with pytest.raises(voxpack.CorruptFileError, match="state.json: missing"):
        voxpack.load(tmp_path)


def test_a_scene_of_the_wrong_type_is_a_type_error():
    with pytest.raises(TypeError):
        voxpack.run(42)
