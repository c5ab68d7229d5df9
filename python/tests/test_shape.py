"""voxpack.shape measures one shape as `voxpack shape` does."""

import numpy as np
import pytest

import voxpack


def test_a_sphere_of_diameter_16_has_2176_voxels():
    s = voxpack.shape({"shape": "sphere", "diameter": 16})
    assert s.count == 2176 == int(s.voxels.sum())
    assert s.extent == (16, 16, 16) and s.voxels.shape == (16, 16, 16)
    assert s.one_piece and abs(s.sphericity - 1) < 0.1
    inline = voxpack.shape('shape = "sphere", diameter = 16')
    assert np.array_equal(inline.voxels, s.voxels)


def test_the_axis_order_is_z_y_x():
    s = voxpack.shape({"shape": "cuboid", "size": [8, 4, 2]})
    assert s.extent == (8, 4, 2) and s.voxels.shape == (2, 4, 8)
    turned = voxpack.shape({"shape": "cuboid", "size": [8, 4, 2]}, rotate=(0, 0, 90))
    assert turned.extent == (4, 8, 2)


def test_a_key_that_does_not_belong_is_a_scene_error():
    with pytest.raises(voxpack.SceneError, match="length"):
        voxpack.shape({"shape": "sphere", "diameter": 6, "length": 3})


def test_a_shape_file_round_trips(tmp_path):
    a = np.zeros((3, 4, 5), dtype=np.uint8)
    a[1, 1:3, 1:4] = 1
    np.save(tmp_path / "grain.npy", a)
    s = voxpack.shape(tmp_path / "grain.npy")
    assert s.count == 6 and s.voxels.shape == (1, 2, 3)
