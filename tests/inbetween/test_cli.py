"""In-betweening end to end: train-inbetween, inbetween and eval-inbetween through the CLI
on the tiny dataset, the given ends kept, bad input refused in one line."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import torch

from humanise.cli.main import main
from humanise.data.dataset import open_dataset
from humanise.data.format import scene_path
from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.inbetween.crops import ClipBank
from humanise.inbetween.frames import heading
from humanise.inbetween.inbetweener import Inbetweener
from humanise.model.continuation import StartState
from humanise.motion.io import load_motions, save_motion
from humanise.scene import save_scene
from tests.inbetween.standing_scenes import body_at, standing_room


@pytest.fixture(scope="session")
def inbetween_run(tiny_dataset, tmp_path_factory):
    run = tmp_path_factory.mktemp("inbetween") / "run"
    assert main(["train-inbetween", "--data", str(tiny_dataset), "--out", str(run),
                 "--preset", "tiny", "--steps", "6", "--train-splits", "train", "test"]) == 0
    return run


@pytest.fixture(scope="session")
def walk(tiny_dataset, tmp_path_factory):
    """A walk of the tiny dataset saved as a motion file, and its scene's file."""
    dataset = open_dataset(tiny_dataset)
    record = next(r for r in dataset if r.action == "walk" and r.num_frames >= 40)
    path = tmp_path_factory.mktemp("walk") / "walk.npz"
    save_motion(record.motion, path)
    return path, scene_path(tiny_dataset, record.scene_id), record


def test_training_writes_a_run_and_resumes_it(inbetween_run, tiny_dataset, capsys):
    meta = json.loads((inbetween_run / "model.json").read_text())
    assert meta["kind"] == "inbetween" and meta["config"]["train_splits"] == ["train", "test"]
    # the tiny preset's sizes, its batch, and the step budget given on the command line
    assert meta["config"]["model"]["hidden"] == 32 and meta["config"]["batch"] == 8
    assert meta["config"]["steps"] == 6
    rows = [json.loads(line) for line in (inbetween_run / "metrics.jsonl").read_text()
            .splitlines()]
    assert rows[-1]["step"] == 6 and all(math.isfinite(r["loss"]) for r in rows)
    assert main(["train-inbetween", "--data", str(tiny_dataset), "--out", str(inbetween_run),
                 "--steps", "6"]) == 2
    assert "--resume" in capsys.readouterr().err
    last = json.loads((inbetween_run / "last.json").read_text())
    assert last["state"]["step"] == 6


def test_a_resumed_run_continues_from_its_last_step(tiny_dataset, tmp_path):
    run = tmp_path / "run"
    assert main(["train-inbetween", "--data", str(tiny_dataset), "--out", str(run),
                 "--preset", "tiny", "--steps", "4"]) == 0
    config = json.loads((run / "config.json").read_text())
    config["steps"] = 8  # as if the first call had been killed at step 4 of 8
    (run / "config.json").write_text(json.dumps(config))
    assert main(["train-inbetween", "--data", str(tiny_dataset), "--out", str(run),
                 "--resume"]) == 0
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows][-1] == 8
    assert json.loads((run / "last.json").read_text())["state"]["step"] == 8


def test_the_presets_make_their_nets():
    from humanise.inbetween.network import InbetweenNet
    from humanise.inbetween.train import PRESETS

    sizes = {name: sum(p.numel() for p in InbetweenNet(preset.model).parameters())
             for name, preset in PRESETS.items()}
    assert sizes["tiny"] < sizes["cpu"] < sizes["paper"]
    assert 1.0e6 < sizes["cpu"] < 1.3e6  # the shipped nets: 1.15 M parameters


def test_the_motion_begins_at_the_start_and_ends_at_the_end(inbetween_run, walk, tmp_path,
                                                            capsys):
    path, scene, record = walk
    out = tmp_path / "between.npz"
    assert main(["inbetween", "--checkpoint", str(inbetween_run), "--scene", str(scene),
                 "--start", f"{path}:0", "--end", f"{path}:39", "--frames", "30", "-k", "3",
                 "--seed", "4", "--out", str(out)]) == 0
    motions = load_motions(out)
    assert len(motions) == 3 and all(m.num_frames == 30 for m in motions)
    given = record.motion
    for m in motions:
        assert np.linalg.norm(m.trans[0] - given.trans[0]) < 0.02  # target: 2 cm
        assert np.linalg.norm(m.trans[-1] - given.trans[39]) < 0.10  # target: 10 cm
        made = axis_angle_to_matrix(torch.as_tensor(m.global_orient[[-1]]))
        true = axis_angle_to_matrix(torch.as_tensor(given.global_orient[[39]]))
        turn = float(torch.remainder(heading(made) - heading(true) + math.pi, 2 * math.pi)
                     - math.pi)
        assert abs(math.degrees(turn)) < 15.0
        assert np.allclose(m.body_pose[0], given.body_pose[0], atol=1e-3)
    again = tmp_path / "again.npz"
    assert main(["inbetween", "--checkpoint", str(inbetween_run), "--scene", str(scene),
                 "--start", f"{path}:0", "--end", f"{path}:39", "--frames", "30", "-k", "3",
                 "--seed", "4", "--out", str(again)]) == 0
    assert np.array_equal(load_motions(again)[2].trans, motions[2].trans)  # seeded


def test_the_api_and_the_evaluation_decode_the_same_motion(inbetween_run, tiny_dataset):
    bank = ClipBank.open(tiny_dataset, ("train",), progress=False)
    clip_index, first = bank.fixed(30, seed=0)[0]
    clip = bank.clips[clip_index]
    inbetweener = Inbetweener.from_checkpoint(inbetween_run)
    request, truth = bank.crops([(clip_index, first)], 30)
    with torch.no_grad():
        pelvis, _, _ = inbetweener.net.decode(request, *inbetweener.net.codes(1))
    dataset = open_dataset(tiny_dataset)
    motion = next(r for r in dataset if r.sample_id == clip.sample_id).motion
    states = [StartState.from_motions([motion], frame) for frame in (first, first + 29)]
    made = inbetweener.inbetween(bank.scene(clip.scene_id), *states, frames=30, mean=True,
                                 avoid=False)
    rest = clip.rest_joints[0]
    world = made.motions[0].trans + rest - truth.origin[0].numpy()
    c, s = math.cos(float(truth.yaw[0])), math.sin(float(truth.yaw[0]))
    local = np.c_[c * world[:, 0] + s * world[:, 1], -s * world[:, 0] + c * world[:, 1],
                  world[:, 2]]
    assert np.allclose(local, pelvis[0].numpy(), atol=1e-4)


def test_the_evaluation_writes_table_3s_columns(inbetween_run, tiny_dataset, tmp_path):
    rows = {}
    for name in (str(inbetween_run), "interpolation"):
        out = tmp_path / f"{len(rows)}.json"
        assert main(["eval-inbetween", "--checkpoint", name, "--data", str(tiny_dataset),
                     "--frames", "30", "--limit", "4", "--out", str(out)]) == 0
        rows[name] = json.loads(out.read_text())
    for report in rows.values():
        means = report["means"]
        assert report["windows"] == 4
        for column in ("translation_cm", "orientation_deg", "pose_deg", "mpjpe_mm",
                       "mpvpe_mm", "nontarget_penetration_rate", "foot_skating_ratio"):
            assert math.isfinite(means[column]) and means[column] >= 0
        assert report["worst"]["start_error_cm"] < 1e-3 and report["worst"]["end_error_cm"] < 0.1
    # the straight line misses a clip that does not go straight: it has an error
    assert rows["interpolation"]["means"]["mpjpe_mm"] > 1.0


def _shifted(record, tmp_path, name, shift):
    moved = dataclasses.replace(record.motion, trans=record.motion.trans + np.asarray(shift,
                                                                                    np.float32))
    path = tmp_path / f"{name}.npz"
    save_motion(moved, path)
    return path


@pytest.mark.parametrize("case, message", [
    ("empty", "has no frames"),
    ("range", "frame 500 is out of range"),
    ("outside", "stands outside the room"),
])
def test_bad_input_is_one_line(inbetween_run, walk, tmp_path, capsys, case, message):
    path, scene_file, record = walk
    if case == "empty":
        end = str(tmp_path / "empty.npz")
        save_motion(record.motion.slice(0, 0), end)
    elif case == "range":
        end = f"{path}:500"
    else:
        end = str(_shifted(record, tmp_path, "far", [30.0, 0.0, 0.0]))
    out = tmp_path / "out.npz"
    code = main(["inbetween", "--checkpoint", str(inbetween_run), "--scene", str(scene_file),
                 "--start", f"{path}:0", "--end", end, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_an_end_inside_the_furniture_is_refused_unless_anyway(inbetween_run, anny_model,
                                                                tmp_path, capsys):
    room = tmp_path / "room.npz"
    save_scene(standing_room(), room)
    start, end = tmp_path / "start.npz", tmp_path / "end.npz"
    save_motion(body_at(anny_model, -2.0, 2.0), start)
    save_motion(body_at(anny_model, 0.0, 0.0), end)  # standing in the bed
    out = tmp_path / "out.npz"
    args = ["inbetween", "--checkpoint", str(inbetween_run), "--scene", str(room), "--start",
            str(start), "--end", str(end), "--frames", "20", "--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "end.npz" in err[0] and "inside the bed" in err[0], err
    assert not out.exists()
    assert main([*args, "--anyway"]) == 0
    assert load_motions(out)[0].num_frames == 20
