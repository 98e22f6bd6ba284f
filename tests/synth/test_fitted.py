"""Procedural clips fitted to their targets: the embedded default's yield and cleanliness."""

from __future__ import annotations

import dataclasses
import json
from collections import defaultdict

import numpy as np
import pytest
from scipy.spatial import cKDTree

from humanise.data import open_dataset
from humanise.errors import UserError
from humanise.motion.measures import pose
from humanise.scene.normalise import FLOOR
from humanise.scene.rooms import furniture as kit
from humanise.scene.surfaces import resting_on
from humanise.synth.actions import names, procedural
from humanise.synth.align import AlignConfig, evaluate, prepare_scene
from humanise.synth.config import SynthConfig
from humanise.synth.fitted import POOL, Fit, clip_seed, plan_scene
from humanise.synth.pipeline import synthesize
from humanise.synth.prepared import prepare_motion
from tests.synth.scenes import room


def _seat(label: str, height: float, size: tuple[float, float]) -> kit.Furniture:
    half = (size[0] / 2, size[1] / 2, height / 2)
    return kit.Furniture(label, [kit.Part((0.0, 0.0, height / 2), half, (120, 90, 60))],
                         seat_height=height, has_front=label != "bed")


@pytest.mark.parametrize("action,label,height,size", [
    ("sit", "stool", 0.36, (0.45, 0.45)), ("sit", "stool", 0.50, (0.45, 0.45)),
    ("sit", "stool", 0.64, (0.45, 0.45)), ("lie_down", "bed", 0.32, (1.0, 2.05)),
    ("lie_down", "bed", 0.50, (1.0, 2.05)), ("lie_down", "bed", 0.68, (1.0, 2.05))])
def test_fitted_clips_rest_on_seats_and_beds_of_any_height(anny_model, action, label, height,
                                                           size):
    scene = dataclasses.replace(room([(_seat(label, height, size), (0.0, 0.0), 0.0)]),
                                scene_id="fit")
    plan = plan_scene(scene, seed=0, per_action=1, actions=(action,))
    assert plan.usable[action] == plan.fitted[action] == 1
    clip = plan.clips[0]
    _, _, bin_, variant, seed = clip.origin.split(":")
    fitted = Fit(action, bin_)
    assert abs(next(iter(fitted.style().values())) - height) <= 0.011  # the bin holds it
    assert int(seed) == clip_seed(0, fitted, int(variant))
    config = AlignConfig()
    pm = prepare_motion(procedural(action, int(seed), model=anny_model, **fitted.style()),
                        anny_model, rule=config.rule)
    result = evaluate(pm, prepare_scene(scene), scene.objects[clip.targets[0] - 1], config)
    assert result.accepted.any(), result.reasons
    t = result.candidates.subset(result.accepted).transforms(pm)[0]
    low = pose(pm.motion.transformed(t, pm.rest_pelvis), anny_model, "proxy").vertices[
        pm.anchor][pm.patch, 2].min()
    assert abs(low - height) <= config.seat_contact  # on the seat, not above or in it


def test_every_usable_target_gets_a_clip_and_no_two_targets_share_one():
    from humanise.scene import ROOM_TYPES
    from humanise.scene import procedural as make_room

    for seed, room_type in enumerate(ROOM_TYPES):
        scene = dataclasses.replace(make_room(seed, room_type), scene_id=f"r{seed}")
        plan = plan_scene(scene, seed=7, per_action=3)
        aimed = {(c.origin.split(":")[1], t) for c in plan.clips for t in c.targets}
        for action, count in plan.fitted.items():
            assert len({t for a, t in aimed if a == action}) == count  # each target aimed at
        # two targets share a clip only when their bin has more targets than variants
        per_bin: defaultdict[str, set[int]] = defaultdict(set)
        for c in plan.clips:
            per_bin[c.origin.rsplit(":", 2)[0]].update(c.targets)
        assert all(len(c.targets) == 1 or len(per_bin[c.origin.rsplit(":", 2)[0]]) > POOL
                   for c in plan.clips)
        again = plan_scene(scene, seed=7, per_action=3)
        assert again == plan  # seeded


@pytest.fixture(scope="module", params=[0, 3, 7])
def embedded(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("embedded") / f"seed{request.param}"
    config = SynthConfig(scenes="procedural:5", motions="procedural:1", seed=request.param,
                         points_per_m2=600.0)
    synthesize(config, out, workers=1, progress=False)
    return open_dataset(out)


def test_most_usable_targets_give_a_sample_and_every_action_is_there(embedded):
    from collections import Counter

    from humanise.data.report import dataset_yield, pair_stats

    yields = dataset_yield(embedded.manifest, pair_stats(embedded))
    assert yields["all"]["share_of_fitted"] >= 0.6, yields
    counts = Counter(r.action for r in embedded.metadata())
    # (with N = 1 every walk target still gets a clip: the action balance comes with larger
    # N, see benchmarks/synthesis.py)
    assert set(counts) == set(names())


def test_no_joint_comes_within_2_cm_of_another_object(embedded, anny_model):
    """Checked with a k-d tree of its own over the scene points, not with the capsules."""
    worst = np.inf
    for record in embedded:
        scene = embedded.scene(record.scene_id)
        target = scene.object(record.target_object_id)
        group = [target.id, *resting_on(scene, target)]
        others = (scene.semantic_ids != FLOOR) & ~np.isin(scene.instance_ids, group)
        joints = pose(record.motion, anny_model, "markers").joints
        worst = min(worst, float(cKDTree(scene.points[others]).query(
            joints.reshape(-1, 3))[0].min()))
    assert worst >= 0.02


def test_a_dataset_of_another_version_is_refused_in_one_line(embedded, tmp_path):
    import shutil

    copy = tmp_path / "old"
    shutil.copytree(embedded.root / "scenes", copy / "scenes")
    manifest = {**embedded.manifest, "version": 1}
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(UserError, match="version 1.*reads version 2") as err:
        open_dataset(copy)
    assert "\n" not in str(err.value)
