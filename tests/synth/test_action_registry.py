"""The action registry: one spec per action, and nothing else to touch. The four actions
that came before it synthesise exactly the dataset they did (the digest was taken at
commit af0156e, before their rules moved onto the registry); an action defined here, in
this test module only, synthesises, gets sentences and is judged by its own test."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re

import numpy as np
import pytest

from humanise.data import open_dataset
from humanise.errors import UserError
from humanise.model.config import ModelConfig
from humanise.motion import load_motion
from humanise.synth.actions import REGISTRY, names, spec
from humanise.synth.actions.walk import Walk
from humanise.synth.config import SynthConfig
from humanise.synth.pipeline import synthesize

OLD_ACTIONS = ("walk", "sit", "stand_up", "lie_down")
# sha256 of `digest` over `SynthConfig("procedural:3", "procedural:1", points_per_m2=400)`
# synthesised by humanise at af0156e (40 samples), before the action registry
BEFORE_THE_REGISTRY = "79709feb3beb5cd2842447ac3047dbce4a43a9fe5cceb260104ee96d657816cf"


def digest(root) -> str:
    """Every record's fields and arrays (rounded to 1e-4: placements are grid points,
    clips deterministic), in dataset order."""
    h = hashlib.sha256()
    for record in open_dataset(root):
        entry = {f.name: getattr(record, f.name) for f in dataclasses.fields(record)
                 if f.name not in ("motion", "T_scene_motion")}
        h.update(json.dumps(entry, sort_keys=True, default=str).encode())
        motion = record.motion
        for array in (record.T_scene_motion, motion.trans, motion.global_orient,
                      motion.body_pose, motion.betas):
            h.update(np.round(np.asarray(array, np.float64), 4).tobytes())
    return h.hexdigest()


def test_the_four_actions_make_the_same_dataset_as_before_the_registry(tmp_path):
    config = SynthConfig(scenes="procedural:3", motions="procedural:1", points_per_m2=400.0,
                         actions=OLD_ACTIONS)
    synthesize(config, tmp_path / "data", workers=1, progress=False)
    assert len(open_dataset(tmp_path / "data")) == 40
    assert digest(tmp_path / "data") == BEFORE_THE_REGISTRY


def test_registry_order_and_lookup():
    assert names()[:4] == OLD_ACTIONS  # class indices of the shipped model and recogniser
    assert spec("stand_up").anchor_frame(30) == 0 and spec("sit").anchor_frame(30) == 29
    assert spec("stand_up").crop(100, 60) == slice(0, 60)
    assert spec("sit").crop(100, 60) == slice(40, 100)
    with pytest.raises(UserError, match="unknown action 'fly'"):
        spec("fly")
    with pytest.raises(UserError, match="unknown action 'fly'"):
        SynthConfig(scenes="procedural:1", motions="procedural:1", actions=("fly",))


class TiptoeTo(Walk):
    """A new action, all of it here: a walk's rules and generator under new verbs."""

    def planner(self):
        from humanise.motion.generators import plan_walk

        def tiptoe(rig, style, fps):
            plan, info = plan_walk(rig, style, fps)
            return plan, {**info, "tiptoe": True}

        return tiptoe


TIPTOE = TiptoeTo("tiptoe_to", ("tiptoe to", "sneak up to"), "none", babel=("tiptoe",),
                  uses_free_run=True, demo_targets=("table",))


def test_an_action_added_in_a_test_module_synthesises(tmp_path, monkeypatch):
    monkeypatch.setitem(REGISTRY, TIPTOE.name, TIPTOE)
    assert names()[-1] == "tiptoe_to" and ModelConfig().actions[-1] == "tiptoe_to"
    config = SynthConfig(scenes="procedural:2", motions="procedural:1", points_per_m2=400.0,
                         actions=("tiptoe_to",))
    summary = synthesize(config, tmp_path / "data", workers=1, progress=False)
    dataset = open_dataset(tmp_path / "data")
    assert len(dataset) == sum(summary["accepted"].values()) >= 4
    for record in dataset:
        assert record.action == "tiptoe_to"
        assert re.search(r"(^|, )(tiptoe to|sneak up to) the ", record.text), record.text
        clip = load_motion(tmp_path / "data" / "motions" / f"{record.source_motion_id}.npz")
        assert clip.source["tiptoe"] is True  # made by its own planner
        assert record.anchor_frame == record.motion.num_frames - 1
    # the evaluation judges it by its spec's success test: its own ground truth succeeds,
    # and fails half a metre further from the target
    from humanise.eval.cases import split_cases
    from humanise.eval.runner import Bodies
    from humanise.eval.success import SuccessTest

    bodies = Bodies()
    splits = {record.split for record in dataset}
    cases = [c for split in sorted(splits)
             for c in split_cases(tmp_path / "data", split, ("tiptoe_to",), 120)]
    for case in cases[:4]:
        assert case.truth is not None
        frame = case.anchor_frame
        pelvis = case.truth.trans[frame] - case.target.center
        away = 0.6 * np.array([*pelvis[:2], 0.0]) / np.linalg.norm(pelvis[:2])
        judged = []
        for shift in (np.zeros(3), away):
            motion = dataclasses.replace(case.truth, trans=case.truth.trans + shift)
            _, joints = bodies.markers_and_joints([motion])
            mesh = bodies.meshes([motion], frame)
            judged.append(SuccessTest(case, bodies.feet)(
                joints[0], motion.global_orient, frame, mesh[0], bodies.faces,
                bodies.around))
        assert judged == [True, False], case.case_id


PLUGIN = '''
from humanise.synth.actions.walk import Walk


class TiptoeTo(Walk):
    def planner(self):
        from humanise.motion.generators import plan_walk

        def tiptoe(rig, style, fps):
            plan, info = plan_walk(rig, style, fps)
            return plan, {**info, "tiptoe": True}

        return tiptoe


def actions():
    return [TiptoeTo("tiptoe_to", ("tiptoe to",), "none", uses_free_run=True)]
'''


def _plugin(site, name="humanise_tiptoe", target="humanise_tiptoe:actions"):
    """An installed plug-in package: its module and a dist-info with the entry point."""
    import sys

    sys.modules.pop(name, None)  # another test's plug-in of the same name
    site.mkdir(exist_ok=True)
    (site / f"{name}.py").write_text(PLUGIN)
    info = site / f"{name}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[humanise.actions]\ntiptoe_to = {target}\n")


def test_a_plugged_in_action_synthesises_in_spawned_workers(tmp_path, monkeypatch):
    """An action from an installed package's entry point is registered in every process:
    two spawned synthesis workers make its samples."""
    from humanise.synth.actions import load_plugins

    _plugin(tmp_path / "site")
    monkeypatch.syspath_prepend(str(tmp_path / "site"))  # spawned workers inherit sys.path
    try:
        assert load_plugins() == ["tiptoe_to"] and names()[-1] == "tiptoe_to"
        config = SynthConfig(scenes="procedural:2", motions="procedural:1",
                             points_per_m2=400.0, actions=("tiptoe_to",))
        summary = synthesize(config, tmp_path / "data", workers=2, progress=False)
        dataset = open_dataset(tmp_path / "data")
        assert len(dataset) == sum(summary["accepted"].values()) >= 4
        assert {record.action for record in dataset} == {"tiptoe_to"}
        clip = load_motion(tmp_path / "data" / "motions"
                           / f"{dataset[0].source_motion_id}.npz")
        assert clip.source["tiptoe"] is True
    finally:
        REGISTRY.pop("tiptoe_to", None)


def test_a_plugin_may_import_the_registry_at_its_top(tmp_path):
    """Plug-ins load on the registry's first use, not while it is imported: a plug-in that
    imports ``register`` and ``names`` from it at its top works in a fresh process."""
    import subprocess
    import sys

    site = tmp_path / "site"
    _plugin(site)
    module = site / "humanise_tiptoe.py"
    module.write_text("from humanise.synth.actions import names, register  # noqa: F401\n"
                      + module.read_text())
    code = ("from humanise.synth.actions import names, spec; "
            "print(names()[-1], spec('tiptoe_to').name)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(site)}, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["tiptoe_to", "tiptoe_to"]


@pytest.mark.parametrize(("target", "message"), [
    ("humanise_tiptoe:nothing", "failed to load: AttributeError"),
    ("humanise_tiptoe:PLUGIN_NAME", "gives no ActionSpec (got str)"),
    ("humanise_tiptoe:walk_again", "takes the name of the built-in action 'walk'"),
])
def test_a_broken_plugin_is_one_line(tmp_path, monkeypatch, target, message):
    from humanise.synth.actions import load_plugins

    _plugin(tmp_path / "site", target=target)
    extra = ("PLUGIN_NAME = 'tiptoe'\n"
             "def walk_again():\n    return [TiptoeTo('walk', ('walk to',), 'none')]\n")
    module = tmp_path / "site" / "humanise_tiptoe.py"
    module.write_text(module.read_text() + extra)
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    try:
        with pytest.raises(UserError, match=re.escape(message)):
            load_plugins()
        assert REGISTRY["walk"].__class__.__name__ == "Walk"
    finally:
        REGISTRY.pop("tiptoe_to", None)
