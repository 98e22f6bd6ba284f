"""Where the refinement pulls a reaching palm (``HandAction.palm_goals``), on a box
cabinet and a table of known size: every point of a goal passes its action's own success
rule for the palm, and the refinement's distance to the goals is zero inside them and the
straight distance outside."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from humanise.model.refine import Obstacles, RefineTarget, _Boxes
from humanise.scene.rooms import furniture as kit
from humanise.synth.actions import spec
from humanise.synth.actions.base import front_faces
from humanise.synth.actions.footprint import footprint_distance
from humanise.synth.actions.open import SUCCESS_GAP, on_face
from humanise.synth.actions.place import SUCCESS_ABOVE
from tests.synth.scenes import room


def _inside(goal, n: int, rng) -> np.ndarray:
    """``n`` random points inside a goal box, scene frame."""
    local = rng.uniform(goal.lo, goal.hi, size=(n, 3))
    xy = goal.centre + local[:, :1] * goal.axis_x + local[:, 1:2] * goal.axis_y
    return np.column_stack([xy, local[:, 2]])


@pytest.fixture(scope="module")
def furnished():
    rng = np.random.default_rng(0)
    scene = room([(kit.cabinet(rng), (0.0, 1.5), 0.0), (kit.table(rng), (-1.2, -0.5), 0.6)])
    cabinet = next(o for o in scene.objects if o.label == "cabinet")
    table = next(o for o in scene.objects if o.label == "table")
    return scene, Obstacles.of(scene), cabinet, table


def test_a_place_goal_is_over_the_table_top(furnished):
    scene, obstacles, _, table = furnished
    target = RefineTarget.prepare(scene, table, "place", obstacles)
    (goal,) = spec("place").palm_goals(table, target.surface)
    palms = _inside(goal, 500, np.random.default_rng(1))
    distance, _ = footprint_distance(table, palms[:, :2])
    above = palms[:, 2] - target.surface
    assert (distance <= 0).all()
    assert ((above >= SUCCESS_ABOVE[0]) & (above <= SUCCESS_ABOVE[1])).all()
    assert spec("place").palm_goals(table, None) == []  # no top: no goal


def test_an_open_goal_is_on_the_cabinet_front(furnished):
    _, _, cabinet, _ = furnished
    goals = spec("open").palm_goals(cabinet, None)
    faces = front_faces(cabinet)
    assert len(goals) == len(faces) == 1
    palms = _inside(goals[0], 500, np.random.default_rng(2))
    assert on_face(faces[0], palms, SUCCESS_GAP, 0.0).all()


def test_the_palm_gap_is_zero_inside_a_goal_and_the_distance_outside(furnished):
    scene, obstacles, _, table = furnished
    target = RefineTarget.prepare(scene, table, "place", obstacles)
    boxes = _Boxes([target])
    (goal,) = spec("place").palm_goals(table, target.surface)
    inside = _inside(goal, 50, np.random.default_rng(3))
    above = inside.copy()
    above[:, 2] = goal.hi[2] + 0.1  # 10 cm over the goal's top
    palms = torch.as_tensor(np.stack([inside, above]), dtype=torch.float32)[None]  # [1,2,50,3]
    gap = boxes.palm_gap(palms)[0]
    assert float(gap[0].abs().max()) < 1e-6
    assert torch.allclose(gap[1], torch.full((50,), 0.1), atol=1e-5)
