"""Property tests of the readers: for any input, a reader returns data that keeps its
promises (finite, in range, consistent shapes) or raises ``UserError`` naming the file.

Inputs are drawn by Hypothesis around valid files (numbers that may be NaN, infinite or
huge, indices that may be out of range, bytes cut or flipped), with bounded examples so
the module runs in seconds.
"""

from __future__ import annotations

import base64
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from humanise.errors import UserError
from humanise.motion.bvh import map_joints, read_bvh
from humanise.motion.io import load_motions, save_motion
from humanise.motion.types import MAX_FPS, MIN_FPS, Motion
from humanise.scene.gltf import load_gltf
from humanise.scene.io import load_scene, save_scene
from humanise.scene.ply import read_ply
from humanise.scene.types import MAX_COORDINATE, Scene, SceneObject
from tests.motion.bvh_fixture import standing_frames, write_bvh

pytestmark = pytest.mark.filterwarnings("error")  # a warning would print in the CLI too
FAST = settings(max_examples=40, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])
# floats a damaged file can hold, biased towards the ones readers forget
NUMBERS = st.one_of(st.floats(-10.0, 10.0), st.sampled_from(
    [math.nan, math.inf, -math.inf, 1e300, -1e38, 0.0, 5e-324]))


def _mutated(data: bytes, cut: int | None, flip: int | None) -> bytes:
    if cut is not None:
        data = data[: cut % (len(data) + 1)]
    if flip is not None and data:
        buffer = bytearray(data)
        buffer[flip % len(buffer)] ^= 1 << (flip % 8)
        data = bytes(buffer)
    return data


CUTS = st.one_of(st.none(), st.integers(0, 10**6))


def _names_the_file(error: UserError, path: Path) -> None:
    assert error.path == path and "\n" not in str(error), str(error)


@pytest.fixture(scope="module")
def scratch():
    with tempfile.TemporaryDirectory() as folder:
        yield Path(folder)


# ---------------------------------------------------------------------------------------------
# BVH


@FAST
@given(frame_time=NUMBERS, offset=NUMBERS, value=NUMBERS, frames=st.integers(-3, 4),
       cut=CUTS, flip=CUTS)
def test_read_bvh_keeps_its_promises(scratch, frame_time, offset, value, frames, cut, flip):
    path = scratch / "clip.bvh"
    write_bvh(path, standing_frames(3), style="max", frame_time=1 / 60, header_frames=3)
    text = path.read_text()
    text = text.replace("Frame Time: 0.0166667", f"Frame Time: {frame_time}")
    text = text.replace("Frames: 3", f"Frames: {frames}", 1)
    text = text.replace("OFFSET 9.0 -8.0 0.0", f"OFFSET {offset} -8.0 0.0", 1)
    text = text.replace("88.00000", str(value), 1)
    path.write_bytes(_mutated(text.encode(), cut, flip))
    try:
        clip = read_bvh(path)
    except UserError as error:
        _names_the_file(error, path)
        return
    assert np.isfinite(clip.offsets).all() and np.isfinite(clip.values).all()
    assert MIN_FPS <= clip.fps <= MAX_FPS
    assert clip.values.shape == (clip.values.shape[0], sum(len(c) for c in clip.channels))
    assert all(-1 <= p < len(clip.names) for p in clip.parents)
    try:
        joint_map = map_joints(clip, path)
    except UserError as error:
        _names_the_file(error, path)
        return
    assert all(-1 <= k < len(clip.names) for k in joint_map)


# ---------------------------------------------------------------------------------------------
# PLY


def _ply_bytes(vertices: np.ndarray, faces: np.ndarray, fmt: str, colors: bool) -> bytes:
    """A PLY of ``vertices`` (float32) and triangles in ``fmt``, written by hand (not by
    the reader's own writer) so that the header and body can say anything."""
    header = ["ply", f"format {fmt} 1.0", f"element vertex {len(vertices)}",
              "property float x", "property float y", "property float z"]
    header += ["property uchar red", "property uchar green", "property uchar blue"] * colors
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices",
               "end_header"]
    text = ("\n".join(header) + "\n").encode()
    if fmt == "ascii":
        rows = [" ".join([repr(float(v)) for v in xyz] + ["7 8 9"] * colors) for xyz in vertices]
        rows += [" ".join(["3"] + [str(int(i)) for i in face]) for face in faces]
        return text + ("\n".join(rows) + "\n").encode()
    order = "<" if fmt == "binary_little_endian" else ">"
    fields = [("xyz", f"{order}f4", 3)] + [("rgb", "u1", 3)] * colors
    body = np.zeros(len(vertices), np.dtype(fields))
    with np.errstate(over="ignore", invalid="ignore"):
        body["xyz"] = vertices
    face_rows = np.zeros(len(faces), np.dtype([("n", "u1"), ("v", f"{order}i4", 3)]))
    face_rows["n"], face_rows["v"] = 3, faces
    return text + body.tobytes() + face_rows.tobytes()


@FAST
@given(vertices=hnp.arrays(np.float64, st.tuples(st.integers(0, 6), st.just(3)),
                           elements=NUMBERS),
       faces=hnp.arrays(np.int64, st.tuples(st.integers(0, 4), st.just(3)),
                        elements=st.integers(-2, 8)),
       fmt=st.sampled_from(["ascii", "binary_little_endian", "binary_big_endian"]),
       colors=st.booleans(), cut=CUTS, flip=CUTS)
def test_read_ply_keeps_its_promises(scratch, vertices, faces, fmt, colors, cut, flip):
    path = scratch / "mesh.ply"
    path.write_bytes(_mutated(_ply_bytes(vertices, faces, fmt, colors), cut, flip))
    try:
        mesh = read_ply(path)
    except UserError as error:
        _names_the_file(error, path)
        return
    count = len(mesh.vertices)
    assert mesh.vertices.shape == (count, 3) and np.isfinite(mesh.vertices).all()
    assert np.abs(mesh.vertices).max(initial=0.0) <= MAX_COORDINATE
    assert mesh.colors is None or (mesh.colors.shape == (count, 3)
                                   and mesh.colors.dtype == np.uint8)
    assert mesh.faces.ndim == 2 and mesh.faces.shape[1] == 3
    assert ((mesh.faces >= 0) & (mesh.faces < count)).all()


# ---------------------------------------------------------------------------------------------
# glTF


def _gltf(positions: np.ndarray, indices: np.ndarray, scale: list[float],
          translation: list[float], name: str) -> dict:
    """A one-node glTF document with its buffer embedded as a data URI."""
    with np.errstate(over="ignore", invalid="ignore"):
        position_bytes = positions.astype("<f4").tobytes()
    index_bytes = indices.astype("<u4").tobytes()
    data = position_bytes + index_bytes
    return {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": name, "scale": scale, "translation": translation}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3"},
            {"bufferView": 1, "componentType": 5125, "count": len(indices), "type": "SCALAR"}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(position_bytes)},
                        {"buffer": 0, "byteOffset": len(position_bytes),
                         "byteLength": len(index_bytes)}],
        "buffers": [{"byteLength": len(data), "uri": "data:application/octet-stream;base64,"
                     + base64.b64encode(data).decode()}],
    }


@settings(max_examples=30, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(positions=hnp.arrays(np.float64, st.tuples(st.integers(3, 6), st.just(3)),
                            elements=st.one_of(st.floats(-2.0, 2.0), NUMBERS)),
       indices=hnp.arrays(np.int64, st.sampled_from([(3,), (6,)]), elements=st.integers(0, 7)),
       scale=st.lists(st.one_of(st.floats(0.1, 3.0), NUMBERS), min_size=3, max_size=3),
       translation=st.lists(st.one_of(st.floats(-3.0, 3.0), NUMBERS), min_size=3, max_size=3),
       name=st.sampled_from(["floor", "chair_2", "table.001", ""]), cut=CUTS)
def test_load_gltf_keeps_its_promises(scratch, positions, indices, scale, translation, name,
                                      cut):
    path = scratch / "scene.gltf"
    document = json.dumps(_gltf(positions, indices, scale, translation, name)).encode()
    path.write_bytes(document if cut is None else document[: cut % (len(document) + 1)])
    try:
        scene = load_gltf(path, points_per_m2=200)
    except UserError as error:
        _names_the_file(error, path)
        return
    _check_scene(scene)


def _check_scene(scene: Scene) -> None:
    n = scene.num_points
    assert n > 0 and scene.points.shape == (n, 3) and np.isfinite(scene.points).all()
    assert np.abs(scene.points).max() <= MAX_COORDINATE
    assert scene.colors.shape == (n, 3) and scene.instance_ids.shape == (n,)
    assert scene.normals is None or np.isfinite(scene.normals).all()
    for obj in scene.objects:
        assert np.isfinite(obj.center).all() and np.isfinite(obj.size).all()
        assert math.isfinite(obj.yaw) and (obj.point_indices < n).all()


# ---------------------------------------------------------------------------------------------
# .npz scenes and motions


def _small_scene() -> Scene:
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 2, (40, 3)).astype(np.float32)
    instance_ids = np.repeat(np.array([1, 2], np.int32), 20)
    objects = [SceneObject(id=k, label=label, nyu40=nyu40, center=np.ones(3), size=np.ones(3),
                           yaw=0.3, point_indices=np.flatnonzero(instance_ids == k),
                           front=np.array([0.0, -1.0, 0.0]) if k == 2 else None)
               for k, label, nyu40 in ((1, "floor", 2), (2, "chair", 5))]
    return Scene(points=points, colors=np.full((40, 3), 90, np.uint8), instance_ids=instance_ids,
                 semantic_ids=np.where(instance_ids == 1, 2, 5).astype(np.int16),
                 objects=objects, normals=np.tile([0.0, 0.0, 1.0], (40, 1)).astype(np.float32))


ANY_ARRAY = hnp.arrays(
    dtype=st.sampled_from([np.float32, np.float64, np.int16, np.int64, np.uint8, np.bool_,
                           np.dtype("<U3")]),
    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=5))


def _damaged(path: Path, replaced: dict, cut, flip) -> Path:
    """The archive at ``path`` with arrays ``replaced``, then cut and bit-flipped."""
    if replaced:
        with np.load(path) as data:
            arrays = {**{k: data[k] for k in data.files}, **replaced}
        np.savez(path, **arrays)
    path.write_bytes(_mutated(path.read_bytes(), cut, flip))
    return path


@FAST
@given(replaced=st.dictionaries(st.sampled_from(
    ["format_version", "points", "colors", "instance_ids", "semantic_ids", "object_ids",
     "object_labels", "object_nyu40", "object_centers", "object_sizes", "object_yaws",
     "object_fronts", "normals", "meta_json", "T_normalised_original"]), ANY_ARRAY,
    max_size=2), cut=CUTS, flip=CUTS)
def test_load_scene_keeps_its_promises(scratch, replaced, cut, flip):
    path = _damaged(save_scene(_small_scene(), scratch / "scene.npz"), replaced, cut, flip)
    try:
        scene = load_scene(path)
    except UserError as error:
        _names_the_file(error, path)
        return
    _check_scene(scene)
    assert scene.colors.dtype == np.uint8 and len({o.id for o in scene.objects}) == len(
        scene.objects)


def _small_motion() -> Motion:
    rng = np.random.default_rng(0)
    return Motion(fps=30.0, trans=rng.normal(size=(5, 3)), global_orient=np.zeros((5, 3)),
                  body_pose=rng.normal(scale=0.1, size=(5, 21, 3)), betas=np.full(6, 0.5),
                  action="walk", source={"seed": 1})


@FAST
@given(replaced=st.dictionaries(st.sampled_from(
    ["format", "format_version", "fps", "trans", "global_orient", "body_pose", "betas",
     "body_backend", "action", "source_json", "num_samples"]), ANY_ARRAY, max_size=2),
    cut=CUTS, flip=CUTS)
def test_load_motions_keeps_its_promises(scratch, replaced, cut, flip):
    path = _damaged(save_motion(_small_motion(), scratch / "motion.npz"), replaced, cut,
                    flip)
    try:
        motions = load_motions(path)
    except UserError as error:
        _names_the_file(error, path)
        return
    for motion in motions:
        assert motion.is_finite() and MIN_FPS <= motion.fps <= MAX_FPS
        assert motion.num_frames > 0 and motion.betas.ndim == 1
        assert isinstance(motion.source, dict)
