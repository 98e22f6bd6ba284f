"""The project's scene format, floor normalisation and down-sampling."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from humanise.errors import UserError
from humanise.geometry.transforms import apply_transform, invert_transform, make_transform
from humanise.scene import downsample, floor_height, load, normalise, procedural, save_scene
from humanise.scene.normalise import FLOOR


@pytest.fixture(scope="module")
def scene():
    return procedural(7, room_type="living room")


def test_round_trip_is_exact(scene, tmp_path):
    path = save_scene(scene, tmp_path / "s.npz")
    back = load(path)
    for name in ("points", "colors", "normals", "instance_ids", "semantic_ids",
                 "T_normalised_original"):
        a, b = getattr(scene, name), getattr(back, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name
    assert back.scene_id == scene.scene_id and back.meta == scene.meta
    for a, b in zip(scene.objects, back.objects, strict=True):
        assert (a.id, a.label, a.nyu40, a.yaw) == (b.id, b.label, b.nyu40, b.yaw)
        assert np.array_equal(a.center, b.center) and np.array_equal(a.size, b.size)
        assert np.array_equal(a.point_indices, b.point_indices)
        assert (a.front is None) == (b.front is None)
        if a.front is not None:
            assert np.array_equal(a.front, b.front)
    assert not list(tmp_path.glob(".*tmp*")), "no temporary file left behind"


def test_bad_scene_files(tmp_path):
    with pytest.raises(UserError, match="not found"):
        load(tmp_path / "missing.npz")
    truncated = tmp_path / "t.npz"
    truncated.write_bytes(b"PK\x03\x04 broken")
    with pytest.raises(UserError, match="cannot read") as error:
        load(truncated)
    assert str(truncated) in str(error.value)
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(3))
    with pytest.raises(UserError, match="missing"):
        load(other)
    with pytest.raises(UserError, match="unknown scene format"):
        (tmp_path / "s.txt").write_text("x")
        load(tmp_path / "s.txt")


def _moved(scene, T, drop_labels=False):
    points = apply_transform(T, scene.points).astype(np.float32)
    normals = (scene.normals @ T[:3, :3].T).astype(np.float32)
    semantic = np.zeros_like(scene.semantic_ids) if drop_labels else scene.semantic_ids
    objects = [replace(o, center=apply_transform(T, o.center)) for o in scene.objects]
    return replace(scene, points=points, normals=normals, semantic_ids=semantic, objects=objects)


@pytest.mark.parametrize("drop_labels", [False, True])
def test_normalise_levels_a_tilted_lifted_floor(scene, drop_labels):
    T_tilt = make_transform(Rotation.from_euler("xy", [4.0, -3.0], degrees=True).as_matrix(),
                            np.array([0.3, -0.2, 0.75]))
    tilted = _moved(scene, T_tilt, drop_labels=drop_labels)
    assert abs(floor_height(tilted) - 0.75) < 0.3
    flat = normalise(tilted)
    floor = flat.points[scene.semantic_ids == FLOOR]
    assert np.abs(floor[:, 2]).max() < 0.005
    # the recorded transform undoes the tilt (up to a turn about z and a shift in xy)
    T = flat.T_normalised_original @ T_tilt
    np.testing.assert_allclose(T[:3, 2], [0, 0, 1], atol=1e-3)
    assert abs(T[2, 3]) < 0.005
    np.testing.assert_allclose(apply_transform(flat.T_normalised_original, tilted.points),
                               flat.points, atol=1e-4)
    np.testing.assert_allclose(invert_transform(invert_transform(T)), T, atol=1e-12)


def test_normalise_refuses_an_empty_scene(scene):
    empty = scene.select(np.zeros(0, dtype=np.int64))
    with pytest.raises(UserError, match="no points"):
        normalise(empty)


@pytest.mark.parametrize("method", ["uniform", "fps"])
def test_downsample_keeps_labels(scene, method):
    small = downsample(scene, 1024, method=method, seed=3)
    assert small.num_points == 1024
    # each kept point is an original point with its original labels
    lookup = {tuple(p): i for i, p in enumerate(scene.points.tolist())}
    original = np.array([lookup[tuple(p)] for p in small.points.tolist()])
    assert np.array_equal(scene.instance_ids[original], small.instance_ids)
    assert np.array_equal(scene.semantic_ids[original], small.semantic_ids)
    for obj in small.objects:
        assert (small.instance_ids[obj.point_indices] == obj.id).all()
    again = downsample(scene, 1024, method=method, seed=3)
    assert np.array_equal(again.points, small.points)


def test_fps_spreads_points_more_evenly_than_uniform(scene):
    from scipy.spatial import cKDTree

    def coverage(sub):  # the largest distance from a scene point to the subset
        return cKDTree(sub.points).query(scene.points[::7])[0].max()

    assert coverage(downsample(scene, 1024, "fps")) < coverage(downsample(scene, 1024))
