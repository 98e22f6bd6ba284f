"""Alignment of the App. C actions on hand-built rooms with known answers: a box cabinet
opened from its front, a table a hand puts something on, an object turned to and jumped
in front of. Each rule accepts the right placement and refuses the same placement with
the hand 10 cm off (or the body turned 20 degrees away)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from humanise.body.skeleton import hand_points
from humanise.motion.measures import pose
from humanise.scene.rooms import furniture as kit
from humanise.scene.surfaces import support_height
from humanise.synth.actions import procedural, spec
from humanise.synth.actions.base import front_faces
from humanise.synth.actions.footprint import angle_diff, footprint_distance, heading
from humanise.synth.actions.open import handle_height
from humanise.synth.align import AlignConfig, evaluate, prepare_scene
from humanise.synth.placement import Candidates
from humanise.synth.prepared import prepare_motion
from tests.synth.scenes import room

CONFIG = AlignConfig()


def cabinet_room():
    cabinet = kit.cabinet(np.random.default_rng(1))  # a box, its front towards -y
    scene = room([(cabinet, (0.0, 1.5), 0.0)])
    return scene, scene.objects[1]


def table_room():
    scene = room([(kit.table(np.random.default_rng(2)), (0.0, 0.0), 0.3)])
    return scene, scene.objects[1]


def accepted(pm, result):
    """The accepted candidates and the placed clips."""
    good = result.candidates.subset(result.accepted)
    return good, [pm.motion.transformed(t, pm.rest_pelvis) for t in good.transforms(pm)]


def palms_at_anchor(motion, pm, model) -> np.ndarray:
    return hand_points(pose(motion, model, "markers").joints[pm.anchor])


@pytest.fixture(scope="module")
def opening(anny_model):
    scene, cabinet = cabinet_room()
    motion = procedural("open", 3, model=anny_model, opening="hinged",
                        handle_height_m=handle_height(cabinet))
    pm, ps = prepare_motion(motion, anny_model), prepare_scene(scene)
    return scene, cabinet, pm, ps, evaluate(pm, ps, cabinet, CONFIG)


def test_open_puts_a_palm_on_the_cabinet_front(opening, anny_model):
    scene, cabinet, pm, ps, result = opening
    assert result.accepted.sum() >= 3
    (face,) = front_faces(cabinet)
    assert np.allclose(face.normal, [0.0, -1.0], atol=1e-9)  # its front, not a side
    good, motions = accepted(pm, result)
    for motion in motions[:5]:
        palms = palms_at_anchor(motion, pm, anny_model)
        out, along, z = face.local(palms).T
        touching = (np.abs(out) <= 0.04) & (np.abs(along) <= face.half_width) & (
            z > face.bottom) & (z < face.top)
        assert touching.any(), (out, along, z)
        assert abs(z[touching][0] - handle_height(cabinet)) < 0.02  # at the handle
    headings = good.theta + pm.ref_angle
    assert (angle_diff(headings, np.pi / 2) <= np.radians(15.0)).all()  # facing the front


def test_open_refuses_a_hand_10_cm_off_the_front(opening):
    scene, cabinet, pm, ps, result = opening
    good = result.candidates.subset(result.accepted)
    rules = spec("open")
    assert rules.contact(pm, ps, cabinet, good, CONFIG)[0].all()
    back = dataclasses.replace(good, xy=good.xy + np.array([0.0, -0.10]))  # 10 cm back
    assert not rules.contact(pm, ps, cabinet, back, CONFIG)[0].any()


def test_open_needs_a_front_of_the_handle_height(anny_model):
    scene, cabinet = cabinet_room()
    top = float(cabinet.center[2] + cabinet.size[2] / 2)
    assert top + 0.10 <= 1.1  # a handle 10 cm above its top is one the generator makes
    motion = procedural("open", 3, model=anny_model, opening="hinged",
                        handle_height_m=top + 0.10)
    result = evaluate(prepare_motion(motion, anny_model), prepare_scene(scene), cabinet,
                      CONFIG)
    assert not result.accepted.any()


@pytest.fixture(scope="module")
def placing(anny_model):
    scene, table = table_room()
    height = support_height(scene, table)
    motion = procedural("place", 4, model=anny_model, surface_height_m=height)
    pm, ps = prepare_motion(motion, anny_model), prepare_scene(scene)
    return scene, table, height, pm, ps, evaluate(pm, ps, table, CONFIG)


def test_place_puts_a_palm_just_above_the_table_top(placing, anny_model):
    scene, table, height, pm, ps, result = placing
    assert 0.70 <= height <= 0.78 and result.accepted.sum() >= 3
    _, motions = accepted(pm, result)
    for motion in motions[:5]:
        palms = palms_at_anchor(motion, pm, anny_model)
        over = footprint_distance(table, palms[:, :2])[0] == 0.0
        above = palms[:, 2] - height
        assert (over & (above >= 0.0) & (above <= 0.05)).any(), (over, above)


def test_place_refuses_a_hand_10_cm_off_the_top(placing, anny_model):
    scene, table, height, pm, ps, result = placing
    good = result.candidates.subset(result.accepted)
    rules = spec("place")
    assert rules.contact(pm, ps, table, good, CONFIG)[0].all()
    raised = dataclasses.replace(good, z=good.z + 0.10)  # the whole clip 10 cm up
    assert not rules.contact(pm, ps, table, raised, CONFIG)[0].any()
    # and a clip made for a top 10 cm higher finds no placement at all
    high = procedural("place", 4, model=anny_model, surface_height_m=height + 0.10)
    result = evaluate(prepare_motion(high, anny_model), ps, table, CONFIG)
    assert not result.accepted.any() and result.reasons["no contact"] > 0


@pytest.mark.parametrize("action", ["turn_to", "jump_up"])
def test_turn_to_and_jump_up_end_facing_the_target(action, anny_model):
    scene, cabinet = cabinet_room()
    pm, ps = prepare_motion(procedural(action, 2, model=anny_model), anny_model), \
        prepare_scene(scene)
    result = evaluate(pm, ps, cabinet, CONFIG)
    assert result.accepted.sum() >= 3
    good, motions = accepted(pm, result)
    for motion in motions[:5]:
        pelvis = motion.trans[-1]  # the translation moves with the pelvis
        _, nearest = footprint_distance(cabinet, pelvis[None, :2])
        towards = np.arctan2(*(nearest[0] - pelvis[:2])[::-1])
        assert angle_diff(heading(motion.global_orient[-1]), towards) <= np.radians(16.0)
    # the same places, the body turned 20 degrees away from the target: refused
    _, nearest = footprint_distance(cabinet, good.xy)
    towards = np.arctan2(nearest[:, 1] - good.xy[:, 1], nearest[:, 0] - good.xy[:, 0])
    turned = Candidates(towards + np.radians(20.0) - pm.ref_angle, good.xy, good.z)
    assert not spec(action).contact(pm, ps, cabinet, turned, CONFIG)[1].any()
