"""The procedural scene generator: determinism, furniture facts, layout invariants."""

from __future__ import annotations

import numpy as np
import pytest

from humanise.scene import ROOM_TYPES, procedural
from humanise.scene.rooms import SITTABLE
from humanise.scene.rooms.sampling import points_in_polygon
from humanise.scene.surfaces import support_height

SEEDS = range(6)
STRUCTURE = {"floor", "wall", "door", "window"}
SUPPORTED = {"television", "lamp"}  # may stand on other furniture


@pytest.fixture(scope="module")
def rooms():
    return {(t, s): procedural(s, room_type=t) for t in ROOM_TYPES for s in SEEDS}


def test_same_seed_same_scene_bit_for_bit():
    a, b = procedural(42), procedural(42)
    for name in ("points", "colors", "normals", "instance_ids", "semantic_ids"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert [(o.id, o.label, o.yaw) for o in a.objects] == [(o.id, o.label, o.yaw)
                                                          for o in b.objects]
    assert a.meta == b.meta
    c = procedural(43)
    assert c.num_points != a.num_points or not np.array_equal(c.points, a.points)


def test_every_room_has_a_seat_and_distractors(rooms):
    for (room_type, seed), scene in rooms.items():
        labels = [o.label for o in scene.objects if o.label not in STRUCTURE]
        assert any(label in SITTABLE for label in labels), (room_type, seed)
        assert max(labels.count(label) for label in set(labels)) >= 2, (room_type, seed)


def test_room_sizes_and_floor(rooms):
    for (room_type, seed), scene in rooms.items():
        floor = scene.points[scene.semantic_ids == 2]
        assert np.abs(floor[:, 2]).max() < 1e-6
        extent = np.ptp(scene.points[:, :2], axis=0)
        assert ((extent >= 2.9) & (extent <= 8.1)).all(), (room_type, seed, extent)
        assert scene.points[:, 2].min() > -1e-6
        assert scene.meta["room_type"] == room_type


def test_furniture_does_not_overlap(rooms):
    """No object's points fall inside another object's footprint (shrunk by 1 cm), except
    for things standing on others (a television on its stand, a lamp on a nightstand)."""
    for (room_type, seed), scene in rooms.items():
        furniture = [o for o in scene.objects if o.label not in STRUCTURE]
        for a in furniture:
            pa = scene.points[a.point_indices]
            for b in furniture:
                if a is b or a.label in SUPPORTED or b.label in SUPPORTED:
                    continue
                shrunk = b.center[:2] + 0.98 * (b.footprint() - b.center[:2])
                inside = points_in_polygon(pa[:, :2], shrunk)
                assert not inside.any(), (room_type, seed, a.label, b.label)


def test_objects_inside_the_room(rooms):
    for scene in rooms.values():
        polygon = np.array(scene.meta["room_polygon"])
        for obj in scene.objects:
            if obj.label in STRUCTURE:
                continue
            assert points_in_polygon(obj.footprint(), polygon).all()


@pytest.mark.parametrize("label,low,high", [
    ("chair", 0.40, 0.50), ("armchair", 0.38, 0.48), ("sofa", 0.38, 0.47),
    ("toilet", 0.38, 0.46), ("bed", 0.45, 0.65), ("stool", 0.45, 0.75),
    ("table", 0.70, 0.78), ("desk", 0.70, 0.78), ("coffee table", 0.38, 0.50),
])
def test_surface_heights_are_realistic(rooms, label, low, high):
    """Measured from the points (the most populated upward-facing level)."""
    heights = [support_height(scene, o) for scene in rooms.values()
               for o in scene.objects_of(label)]
    if not heights:
        heights = [support_height(s, o) for seed in range(40)
                   for s in [procedural(seed)] for o in s.objects_of(label)]
    assert heights, f"no {label} in the sampled rooms"
    assert all(low <= h <= high for h in heights), (label, heights)


def test_chairs_face_their_table(rooms):
    for t in ("dining room",):
        for seed in SEEDS:
            scene = rooms[(t, seed)]
            tables = scene.objects_of("table")
            for chair in scene.objects_of("chair"):
                table = min(tables, key=lambda o: np.linalg.norm(o.center - chair.center))
                to_table = table.center[:2] - chair.center[:2]
                to_table /= np.linalg.norm(to_table)
                assert chair.front[:2] @ to_table > 0.7


def test_beds_stand_against_a_wall_and_face_the_room(rooms):
    for seed in SEEDS:
        scene = rooms[("bedroom", seed)]
        polygon = np.array(scene.meta["room_polygon"])
        for bed in scene.objects_of("bed"):
            back = bed.center[:2] - bed.front[:2] * bed.size[1] / 2
            distances = [_segment_distance(back, a, b)
                         for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True)]
            assert min(distances) < 0.1
            # one step forward from the foot end is still inside the room
            foot = bed.center[:2] + bed.front[:2] * (bed.size[1] / 2 + 0.3)
            assert points_in_polygon(foot[None], polygon)[0]


def test_labels_are_consistent(rooms):
    for scene in rooms.values():
        for obj in scene.objects:
            assert (scene.instance_ids[obj.point_indices] == obj.id).all()
            assert (scene.semantic_ids[obj.point_indices] == obj.nyu40).all()
        assert (np.bincount(scene.instance_ids)[1:] > 0).all()  # every id used


def _segment_distance(p, a, b):
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    return float(np.linalg.norm(p - (a + t * (b - a))))
