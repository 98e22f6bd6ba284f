"""The collision rule per body part: thin parts collide too; what rests on the target
counts with it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from humanise.body.skeleton import joint_index
from humanise.motion.measures import pose
from humanise.scene.rooms import furniture as kit
from humanise.scene.surfaces import resting_on
from humanise.scene.types import Scene
from humanise.synth.actions import procedural
from humanise.synth.align import AlignConfig, Candidates, collision_excess, evaluate, prepare_scene
from humanise.synth.body_volume import CollisionRule, build_capsules
from humanise.synth.prepared import prepare_motion
from tests.synth.scenes import room


def test_the_core_leaves_two_centimetres_around_every_joint(anny_model):
    capsules = build_capsules(anny_model)
    core = CollisionRule().core(capsules.radius)
    assert core.min() >= 0.02  # so no accepted body has a scene point within 2 cm of a joint
    big = capsules.radius >= 0.05 / 0.3
    np.testing.assert_allclose(core[big], capsules.radius[big] - 0.05)  # thick: 5 cm deep
    thin = ~big
    np.testing.assert_allclose(core[thin], 0.7 * capsules.radius[thin])
    wrist = capsules.bone == joint_index("left_wrist")
    assert wrist.sum() > 3 and capsules.radius[wrist].max() < 0.05  # the hand is covered


def _plate_at_the_wrist(motion, anny_model) -> tuple[np.ndarray, int]:
    """A 1 cm thin board (8 x 8 cm) where the right wrist swings furthest forward, and the
    frame: a hand slicing through a shelf's edge."""
    joints = pose(motion, anny_model, "markers").joints
    wrist = joints[:, joint_index("right_wrist")]
    pelvis = joints[:, 0]
    ahead = np.einsum("ti,ti->t", wrist[:, :2] - pelvis[:, :2],
                      np.gradient(pelvis[:, :2], axis=0))
    frame = int(np.argmax(ahead))
    rng = np.random.default_rng(0)
    local = rng.uniform([-0.04, -0.005, -0.04], [0.04, 0.005, 0.04], size=(400, 3))
    plate = wrist[frame] + local
    others = np.delete(joints[frame], [joint_index(n) for n in ("right_wrist", "right_elbow")],
                       axis=0)
    assert np.linalg.norm(plate[:, None] - others[None], axis=-1).min() > 0.08
    return plate, frame


def test_a_hand_through_a_thin_board_is_a_collision(anny_model):
    motion = procedural("walk", 4, model=anny_model)
    plate, _ = _plate_at_the_wrist(motion, anny_model)
    scene = room([])
    points = np.concatenate([scene.points, plate.astype(np.float32)])
    board = len(scene.objects) + 1
    with_board = Scene(points=points, colors=np.full((len(points), 3), 128, np.uint8),
                       normals=None, instance_ids=np.r_[scene.instance_ids,
                                                        np.full(len(plate), board)],
                       semantic_ids=np.r_[scene.semantic_ids, np.full(len(plate), 39)],
                       objects=scene.objects, scene_id="board")
    ps = prepare_scene(with_board)
    for share, collides in ((0.3, True), (1.0, False)):  # 1.0: the old 5 cm-for-all rule
        config = AlignConfig(limb_depth_share=share)
        pm = prepare_motion(motion, anny_model, rule=config.rule)
        here = Candidates(theta=np.zeros(1), xy=pm.ref_xy[None].astype(float), z=np.zeros(1))
        excess = collision_excess(pm, ps, None, here, np.arange(motion.num_frames),
                                  np.arange(len(pm.capsule_core)))
        assert (excess[0] > 0) == collides
        t = here.transforms(pm)
        pruned = pm.sweeps[0].collides(pm.capsule_axes, ps.tree, t[:, :3, :3], t[:, :3, 3], 0.0)
        assert pruned[0] == collides  # the sweep gives the same answer


def _bed_with_a_pillow():
    bed = kit.bed(np.random.default_rng(1))
    top, hi = bed.seat_height, bed.bounds()[1]
    pillow = kit.Furniture("pillow", [kit.Part((0.0, hi[1] - 0.3, top + 0.06),
                                               (0.3, 0.18, 0.06), (240, 240, 240))],
                           has_front=False)
    return room([(bed, (0.0, 0.0), 0.0), (pillow, (0.0, 0.0), 0.0)]), bed


def test_a_pillow_on_the_bed_counts_with_the_bed(anny_model):
    scene, bed = _bed_with_a_pillow()
    bed_obj, pillow = scene.objects[1], scene.objects[2]
    assert resting_on(scene, bed_obj) == [pillow.id]
    assert resting_on(scene, pillow) == []
    config = AlignConfig()
    motion = procedural("lie_down", 0, model=anny_model, surface_height_m=bed.seat_height)
    pm = prepare_motion(motion, anny_model, rule=config.rule)
    result = evaluate(pm, prepare_scene(scene), bed_obj, config)
    assert result.accepted.any()
    heads = []
    for t in result.candidates.subset(result.accepted).transforms(pm):
        joints = pose(pm.motion.transformed(t, pm.rest_pelvis), anny_model, "markers").joints
        heads.append(joints[-1, joint_index("head")])
    lo = pillow.center[:2] - pillow.size[:2] / 2
    hi = pillow.center[:2] + pillow.size[:2] / 2
    on_pillow = [(h[:2] > lo).all() and (h[:2] < hi).all() for h in heads]
    assert any(on_pillow)  # the head rests on the pillow: no collision with it


@pytest.mark.parametrize("share", [0.3, 0.5])
def test_the_rule_is_recorded_with_the_prepared_clip(anny_model, share):
    config = dataclasses.replace(AlignConfig(), limb_depth_share=share)
    pm = prepare_motion(procedural("sit", 1, model=anny_model), anny_model, rule=config.rule)
    assert pm.rule == config.rule
    with pytest.raises(ValueError, match="prepared under"):
        scene, _ = _bed_with_a_pillow()
        evaluate(pm, prepare_scene(scene), scene.objects[1], AlignConfig(limb_depth_share=0.9))
