"""The synthesis run: dataset format, determinism over workers and backends, Ray retries,
resume after a kill, bad inputs, the QA report, the real CMU walk in the real living room."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from humanise.data import open_dataset
from humanise.data.report import report
from humanise.errors import UserError
from humanise.motion import Motion, load_motion, save_motion
from humanise.synth.actions import names
from humanise.synth.align import AlignConfig, evaluate, prepare_scene
from humanise.synth.config import SynthConfig
from humanise.synth.pipeline import synthesize
from humanise.synth.prepared import prepare_motion
from humanise.synth.shard import CRASH_ENV
from humanise.synth.targets import usable

CONFIG = SynthConfig(scenes="procedural:3", motions="procedural:1", points_per_m2=400.0)
KEYS = {"sample_id", "split", "scene_id", "action", "text", "target_object_id", "target_label",
        "anchor_object_ids", "relation", "T_scene_motion", "anchor_frame", "source_motion_id",
        "motion"}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("synth") / "ref"
    summary = synthesize(CONFIG, out, workers=1, progress=False)
    return out, summary


def first_pair(out, scene_id: str, action: str) -> str:
    """``<scene>/<motion>`` of the scene's first pair of ``action`` in the manifest."""
    pairs = json.loads((out / "manifest.json").read_text())["pairs"][scene_id]
    return f"{scene_id}/{next(m for m in pairs if m.startswith(action))}"


def same_dataset(a, b) -> None:
    da, db = open_dataset(a), open_dataset(b)
    assert len(da) == len(db) > 0
    for x, y in zip(da, db, strict=True):
        assert _entry(x) == _entry(y)
        np.testing.assert_array_equal(x.T_scene_motion, y.T_scene_motion)
        np.testing.assert_array_equal(x.motion.body_pose, y.motion.body_pose)
        np.testing.assert_array_equal(x.motion.trans, y.motion.trans)


def _entry(record) -> dict:
    """A record's fields but its arrays (the sample and its split)."""
    return {f.name: getattr(record, f.name) for f in dataclasses.fields(record)
            if f.name not in ("motion", "T_scene_motion")}


def test_records_have_the_documented_keys_and_scene_splits(reference):
    out, summary = reference
    dataset = open_dataset(out)
    assert len(dataset) == sum(summary["accepted"].values()) >= 8
    splits = dataset.manifest["splits"]
    assert sorted(set(splits.values())) == ["test", "train", "val"]  # 3 scenes: one each
    for record in dataset:
        assert {f.name for f in dataclasses.fields(record)} >= KEYS
        assert isinstance(record.motion, Motion)
        assert record.split == splits[record.scene_id]
        assert record.action in names()
        assert record.target_label in record.text
        scene = dataset.scene(record.scene_id)
        assert scene.object(record.target_object_id).label == record.target_label
        # the record's motion is the source clip moved by T_scene_motion
        source = load_motion(out / "motions" / f"{record.source_motion_id}.npz")
        from humanise import body
        from humanise.motion.measures import rest_pelvis

        moved = source.transformed(record.T_scene_motion,
                                   rest_pelvis(body.load("anny"), source.betas))
        np.testing.assert_allclose(moved.trans, record.motion.trans, atol=1e-5)
    assert set(dataset.manifest["config"]) >= {"seed", "per_pair", "align", "scenes"}


def test_identical_for_worker_counts_and_ray_even_after_a_worker_dies(reference, tmp_path):
    out, _ = reference
    local = tmp_path / "local2"
    synthesize(CONFIG, local, workers=2, progress=False)
    same_dataset(out, local)
    # Ray: a worker dies on one pair (a hard exit); the task is retried and nothing is lost
    marker = tmp_path / "crashed"
    os.environ[CRASH_ENV] = f"{first_pair(out, 'proc0001', 'sit')}:{marker}"
    try:
        synthesize(CONFIG, tmp_path / "ray", workers=2, backend="ray", progress=False)
    finally:
        del os.environ[CRASH_ENV]
    assert marker.exists()
    same_dataset(out, tmp_path / "ray")


def test_a_killed_run_resumes_with_nothing_lost_or_duplicated(reference, tmp_path):
    out, _ = reference
    target = tmp_path / "killed"
    args = [sys.executable, "-m", "humanise.cli.main", "synth", "--scenes", "procedural:3",
            "--motions", "procedural:1", "--points-per-m2", "400", "--out", str(target)]
    env = {**os.environ, CRASH_ENV: f"{first_pair(out, 'proc0002', 'walk')}:{tmp_path / 'marker'}"}
    first = subprocess.run(args, env=env, capture_output=True, text=True, timeout=600)
    assert first.returncode == 17  # died mid-run
    done = list((target / "shards").rglob("*.npz"))
    assert 0 < len(done) < len(list((out / "shards").rglob("*.npz")))
    assert not list(target.rglob("*.tmp*"))  # nothing half-written
    second = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert second.returncode == 0, second.stderr
    same_dataset(out, target)


def test_a_worker_redoes_a_pair_from_numpy_files_alone(reference, tmp_path):
    out, _ = reference
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    shard = next(p for p in sorted((copy / "shards").rglob("*.npz"))
                 if "sit" in p.name or "lie" in p.name)  # a pair with exempt body parts
    shard.unlink()
    manifest = json.loads((copy / "manifest.json").read_text())
    config = manifest["config"]
    targets = manifest["pairs"][shard.parent.name][shard.stem]
    code = ("import json, sys; from pathlib import Path; "
            "from humanise.synth.shard import run_pair; "
            "from humanise.synth.config import SynthConfig; "
            f"run_pair(Path({str(copy)!r}), {shard.parent.name!r}, {shard.stem!r}, "
            f"SynthConfig.from_dict(json.loads({json.dumps(config)!r})), "
            f"{targets!r}); "
            "print(sorted(m for m in ('torch', 'anny', 'warp') if m in sys.modules))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"  # no body model in the worker
    same_dataset(out, copy)


def test_prepared_motions_round_trip(reference, tmp_path):
    from humanise import body
    from humanise.scene import load_scene
    from humanise.synth.prepared import load_prepared, save_prepared

    out, _ = reference
    sit_id = first_pair(out, "proc0000", "sit").split("/")[1]
    motion = load_motion(out / "motions" / f"{sit_id}.npz")
    fresh = prepare_motion(motion, body.load("anny"))
    save_prepared(fresh, tmp_path / "p.npz")
    loaded = load_prepared(tmp_path / "p.npz", motion)
    scene = load_scene(out / "scenes" / "proc0000.npz")
    ps = prepare_scene(scene)
    target = next(o for o in scene.objects if usable(o, "sit"))
    a, b = evaluate(fresh, ps, target, AlignConfig()), evaluate(loaded, ps, target, AlignConfig())
    assert len(a.accepted) > 0
    np.testing.assert_array_equal(a.accepted, b.accepted)
    assert a.reasons == b.reasons
    with pytest.raises(UserError, match="prepared motion"):
        load_prepared(tmp_path / "p.npz", motion.slice(0, 20))
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(UserError, match="bad.npz"):
        load_prepared(tmp_path / "bad.npz", motion)


def test_bad_inputs_are_counted_not_fatal(reference, tmp_path):
    out, _ = reference
    motions = tmp_path / "motions"
    motions.mkdir()
    ids = {a: first_pair(out, "proc0000", a).split("/")[1] for a in ("sit", "walk")}
    shutil.copy(out / "motions" / f"{ids['sit']}.npz", motions / "good.npz")
    (motions / "corrupt.npz").write_bytes(b"not a zip file")
    unlabelled = load_motion(out / "motions" / f"{ids['walk']}.npz")
    unlabelled.action = None
    save_motion(unlabelled, motions / "unlabelled.npz")
    save_motion(load_motion(out / "motions" / f"{ids['walk']}.npz").slice(0, 20),
                motions / "short.npz")
    config = SynthConfig(scenes="procedural:1", motions=str(motions), points_per_m2=400.0)
    synthesize(config, tmp_path / "ds", progress=False)
    bad = {b["id"]: b["reason"] for b in open_dataset(tmp_path / "ds").manifest["bad_inputs"]}
    assert set(bad) == {"corrupt", "unlabelled", "short"}
    assert ".npz" in bad["corrupt"] and "action" in bad["unlabelled"]
    assert "too short" in bad["short"]
    with pytest.raises(UserError, match="another config"):
        synthesize(SynthConfig(scenes="procedural:1", motions=str(motions), seed=5,
                               points_per_m2=400.0), tmp_path / "ds", progress=False)


def test_report_counts_and_quality(reference, anny_model):
    out, summary = reference
    result = report(out, anny_model, progress=False)
    assert result["samples"] == len(open_dataset(out))
    assert sum(result["counts"]["action"].values()) == result["samples"]
    assert sum(result["counts"]["split"].values()) == result["samples"]
    assert result["reject_reasons"] == {k: v for k, v in summary["reasons"].items() if v} or (
        set(result["reject_reasons"]) <= set(summary["reasons"]))
    for key in ("collision_distance_m", "penetration_rate", "foot_skating_m", "floor_contact",
                "target_distance_m"):
        stats = result["quality"][key]
        assert np.isfinite(stats["mean"]) and stats["mean"] >= 0
    assert result["quality"]["foot_skating_m"]["max"] < 0.03
    assert result["quality"]["target_distance_m"]["median"] < 0.6
    for name in result["plots"]:
        assert (out / "report" / name).stat().st_size > 5000
    assert json.loads((out / "report" / "report.json").read_text())["samples"] == len(
        open_dataset(out))


def test_real_cmu_walk_in_the_real_living_room(realdata, anny_model):
    from humanise.motion.bvh import import_bvh
    from humanise.scene import load, normalise
    from humanise.synth.align import collision_excess

    config = AlignConfig()
    walk = import_bvh(realdata / "cmu" / "131_02.bvh", anny_model, action="walk")
    scene = normalise(load(realdata / "living_room" / "living_room.glb"))
    ps, pm = prepare_scene(scene), prepare_motion(walk, anny_model)
    for target in (o for o in scene.objects if usable(o, "walk")):
        result = evaluate(pm, ps, target, config)
        if result.accepted.any():
            break
    assert result.accepted.any()
    accepted = result.candidates.subset(result.accepted)
    excess = collision_excess(pm, ps, None, accepted, np.arange(walk.num_frames),
                              np.arange(len(pm.capsule_radius)))
    assert excess.max() <= 0.0  # the whole 10 s walk, every capsule


def test_tasks_cover_every_pair_once_one_scene_each_big_ones_first():
    from humanise.synth.pipeline import tasks

    jobs = [(f"s{s}", f"m{m}") for s in range(16) for m in range(32)]
    groups = tasks(jobs, workers=2, smallest=4)
    assert [(s, m) for s, ms in groups for m in ms] == jobs  # each once, in order
    assert groups[0][1] == [f"m{m}" for m in range(32)]  # a whole scene to start with
    assert all(len(ms) <= 4 for _, ms in groups[-5:])  # small ones to even out the end
    assert len(groups) < len(jobs) / 8  # a scene is prepared a few times at most
    assert all(len(ms) == 1 for _, ms in tasks(jobs, workers=1, smallest=1))


def test_procedural_seed_ranges_name_rooms_a_model_never_saw():
    from humanise.errors import UserError
    from humanise.synth.sources import scene_items

    items = scene_items("procedural:1000-1002")
    assert [i.id for i in items] == ["proc1000", "proc1001", "proc1002"]
    assert items[0].origin == "procedural:1000:bedroom"
    assert [i.id for i in scene_items("procedural:2")] == ["proc0000", "proc0001"]
    with pytest.raises(UserError, match="before the first"):
        scene_items("procedural:5-3")
