"""Object surfaces: the exposed seat or top, and what rests on an object."""

from __future__ import annotations

import dataclasses

import numpy as np

from humanise.scene.rooms import furniture as kit
from humanise.scene.surfaces import support_height
from humanise.scene.types import Scene
from tests.synth.scenes import room


def _sofa_on_a_platform(normals: bool = True) -> Scene:
    """Cushions to 0.45 m and a backrest over a platform 0.20 m high, whose top (scanned
    densely, as the real sofa's frame is) has more upward points than the cushions' but
    none of it can be seen from above."""
    grey = (120, 120, 120)
    sofa = kit.Furniture("sofa", [
        kit.Part((0.0, -0.05, 0.325), (0.95, 0.38, 0.125), grey),  # the cushions
        kit.Part((0.0, 0.38, 0.55), (1.0, 0.07, 0.35), grey),  # the backrest
    ], seat_height=0.45)
    scene = room([(sofa, (0.0, 0.0), 0.0)], density=2000)
    xy = np.random.default_rng(0).uniform([-0.9, -0.4], [0.9, 0.3], size=(8000, 2))
    hidden = np.c_[xy, np.full(len(xy), 0.2)].astype(np.float32)
    start = len(scene.points)
    objects = list(scene.objects)
    objects[1] = dataclasses.replace(objects[1], point_indices=np.r_[
        objects[1].point_indices, np.arange(start, start + len(hidden))])
    extra = np.tile(np.array([[0.0, 0.0, 1.0]], np.float32), (len(hidden), 1))
    return dataclasses.replace(
        scene, points=np.concatenate([scene.points, hidden]),
        colors=np.concatenate([scene.colors, np.full((len(hidden), 3), 128, np.uint8)]),
        normals=np.concatenate([scene.normals, extra]) if normals else None,
        instance_ids=np.r_[scene.instance_ids, np.full(len(hidden), objects[1].id)],
        semantic_ids=np.r_[scene.semantic_ids, np.full(len(hidden), objects[1].nyu40)],
        objects=objects)


def test_the_seat_is_the_top_one_sees_not_a_covered_surface():
    scene = _sofa_on_a_platform()
    sofa = scene.objects[1]
    up = scene.normals[sofa.point_indices, 2] > 0.9
    z = scene.points[sofa.point_indices][up, 2]
    assert (np.abs(z - 0.2) < 0.01).sum() > (np.abs(z - 0.45) < 0.01).sum() * 0.9
    assert abs(support_height(scene, sofa) - 0.45) < 0.015


def test_without_normals_the_top_surface_still_wins():
    scene = _sofa_on_a_platform(normals=False)
    assert abs(support_height(scene, scene.objects[1]) - 0.45) < 0.015


def test_the_real_living_room_sofa_is_sat_on_at_its_cushions(realdata):
    from humanise.scene import load, normalise

    scene = normalise(load(realdata / "living_room" / "living_room.glb"))
    sofa = next(o for o in scene.objects if o.label == "sofa")
    assert 0.45 < support_height(scene, sofa) < 0.65  # not the frame under the cushions
