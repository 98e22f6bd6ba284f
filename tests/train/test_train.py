"""Training end to end on the tiny dataset: the loss falls, the run folder holds what the
docs say, a killed run resumes to the same result, two DDP processes stay equal, the
cached-token path equals the encoder, and bad input gets one line."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from humanise.cli.main import main
from humanise.data.checkpoint import load
from humanise.model.batches import Augment, TokenCache, TrainingData, scene_tensors
from humanise.model.network import SceneInput
from humanise.model.run_config import TrainConfig
from humanise.train import presets
from humanise.train.loop import CRASH_ENV, build_model

TINY = ["--preset", "tiny", "--no-progress"]


def rows(run):
    return [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]


@pytest.fixture
def trained(tiny_run):
    return tiny_run


def test_training_lowers_the_loss_and_writes_the_run(trained):
    steps = [r for r in rows(trained) if "loss" in r]
    assert steps[-1]["step"] == 40
    first = np.mean([r["loss"] for r in steps[:3]])
    last = np.mean([r["loss"] for r in steps[-3:]])
    assert last < 0.7 * first
    for term in ("translation", "orientation", "pose", "markers", "kl", "target", "action"):
        assert term in steps[0]
    val = [r for r in rows(trained) if "val_loss" in r]
    # one per epoch (about 11 batches of 4 in an epoch of the tiny dataset)
    assert [r["epoch"] for r in val] == list(range(1, len(val) + 1)) and len(val) >= 3
    config = TrainConfig.from_json(json.loads((trained / "config.json").read_text()))
    assert config == presets.override(presets.get("tiny"), ["optim.max_steps=40",
                                                            "optim.epochs=8"])
    tensors, meta = load(trained / "model", kind="model")
    assert meta["val"]["loss"] == pytest.approx(min(r["val_loss"] for r in val))
    assert meta["state"]["best_step"] in [r["step"] for r in val]
    assert all(t.dtype == torch.float32 for t in tensors.values() if t.is_floating_point())
    assert any((trained / "tb").iterdir())  # TensorBoard event file


def test_a_killed_run_resumes_to_the_same_weights(tiny_dataset, tmp_path):
    env = {**os.environ, "HF_HUB_OFFLINE": "1"}
    command = [sys.executable, "-m", "humanise", "train", "--data", str(tiny_dataset), *TINY,
               "--epochs", "3", "--max-steps", "14"]
    straight, killed = tmp_path / "straight", tmp_path / "killed"
    subprocess.run([*command, "--out", str(straight)], env=env, check=True,
                   capture_output=True)
    crash = subprocess.run([*command, "--out", str(killed)], env={**env, CRASH_ENV: "8"},
                           capture_output=True)
    assert crash.returncode == 3
    resumed_from = load(killed / "last")[1]["state"]["step"]
    assert 0 < resumed_from < 8  # every 5 steps and at each epoch's end
    subprocess.run([*command, "--out", str(killed), "--resume"], env=env, check=True,
                   capture_output=True)
    for name in ("last", "model"):
        a = load_file(straight / f"{name}.safetensors")
        b = load_file(killed / f"{name}.safetensors")
        assert a.keys() == b.keys()
        for key in a:
            torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, msg=key)

    def timeless(run):
        return [{k: v for k, v in r.items() if k != "seconds"} for r in rows(run)]

    assert timeless(straight) == timeless(killed)


def test_two_ddp_processes_keep_equal_replicas(tiny_dataset, tmp_path):
    torchrun = shutil.which("torchrun", path=os.path.dirname(sys.executable))
    assert torchrun is not None
    with socket.socket() as probe:  # a free loopback port for the rendezvous
        probe.bind(("127.0.0.1", 0))
        port = str(probe.getsockname()[1])
    result = subprocess.run(
        [torchrun, "--nproc_per_node", "2", "--master_addr", "127.0.0.1", "--master_port",
         port, "-m", "humanise", "train", "--data", str(tiny_dataset), *TINY,
         "--max-steps", "4", "--out", str(tmp_path / "ddp")],
        env={**os.environ, "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"},
        capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    summaries = [json.loads(line) for line in result.stdout.splitlines()
                 if line.startswith("{")]
    assert len(summaries) == 1  # rank 0 speaks for the world
    assert summaries[0]["world_size"] == 2 and summaries[0]["replicas_equal"]
    assert summaries[0]["rank"] == 0 and summaries[0]["steps"] == 4


def test_cached_tokens_equal_the_encoder_on_rotated_and_shifted_scenes(tiny_dataset):
    config = presets.get("tiny")
    data = TrainingData.load(tiny_dataset, "train", config.model, config.seed)
    model = build_model(config, 384, torch.device("cpu")).eval()
    cache = TokenCache(model.scene_encoder, data.scenes, 8, torch.device("cpu"))
    shift = torch.tensor([0.4, -0.3, 0.0])
    for scene, yaw_bin in ((0, 0), (1, 3)):
        tokens, xyz, index = cache.get(scene, yaw_bin)
        points, features = scene_tensors(data.scenes[scene], yaw_bin, 8, torch.device("cpu"))
        with torch.no_grad():
            direct = model.scene_encoder((points + shift)[None], features[None])
        torch.testing.assert_close(direct.tokens[0], tokens, atol=1e-5, rtol=1e-4)
        torch.testing.assert_close(direct.xyz[0], xyz + shift)
        assert torch.equal(direct.index[0], index)
        instance = torch.as_tensor(data.scenes[scene].instance)[None]
        words = torch.randn(1, 5, 384)
        mask = torch.ones(1, 5, dtype=torch.bool)
        betas = torch.full((1, 6), 0.5)
        with torch.no_grad():
            cached = model.condition(SceneInput(points[None] + shift, features[None], instance,
                                                tokens[None], xyz[None] + shift,
                                                index[None]), words, mask, betas)
            fresh = model.condition(SceneInput(points[None] + shift, features[None],
                                               instance), words, mask, betas)
        torch.testing.assert_close(cached.vector, fresh.vector, atol=1e-5, rtol=1e-4)


def test_a_batch_moves_scene_motion_and_target_together(tiny_dataset):
    from humanise.model.batches import make_batch
    from humanise.model.representation import MotionRepresentation
    from humanise.model.text_encoder import TextEncoder, TextFeatureCache

    config = presets.get("tiny")
    data = TrainingData.load(tiny_dataset, "train", config.model, config.seed)
    rep = MotionRepresentation("rot6d")
    texts = TextFeatureCache(TextEncoder())
    plain = make_batch(data, [0], [Augment()], 4, rep, texts, None, torch.device("cpu"))
    moved = make_batch(data, [0], [Augment(1, (0.5, -0.25))], 4, rep, texts, None,
                       torch.device("cpu"))
    quarter = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    offset = torch.tensor([0.5, -0.25, 0.0])

    def moved_by_hand(x):
        return x @ quarter.T + offset

    torch.testing.assert_close(moved.scene.xyz, moved_by_hand(plain.scene.xyz),
                               atol=1e-5, rtol=0)
    torch.testing.assert_close(moved.motion[..., :3],
                               moved_by_hand(plain.motion[..., :3]), atol=1e-5, rtol=0)
    torch.testing.assert_close(moved.target_centre, moved_by_hand(plain.target_centre),
                               atol=1e-5, rtol=0)
    # the body pose is unchanged; only the global orientation turns
    torch.testing.assert_close(moved.motion[..., 9:], plain.motion[..., 9:])


@pytest.mark.parametrize("extra, message", [
    (["--resume"], "nothing to resume"),
    (["--set", "model.nope=1"], "no such config field"),
    (["--set", "model.actions=[\"juggle\"]"], "train split has no samples"),
    pytest.param(["--device", "cuda"], "no CUDA device",
                 marks=pytest.mark.skipif(torch.cuda.is_available(), reason="CUDA is here")),
])
def test_bad_input_gets_one_line(tiny_dataset, tmp_path, capsys, extra, message):
    status = main(["train", "--data", str(tiny_dataset), "--out", str(tmp_path / "r"), *TINY,
                   "--max-steps", "1", *extra])
    err = capsys.readouterr().err.strip()
    assert status == 2 and message in err and len(err.splitlines()) == 1


def test_a_second_run_into_a_used_folder_is_refused(trained, tiny_dataset, capsys):
    status = main(["train", "--data", str(tiny_dataset), "--out", str(trained), *TINY])
    err = capsys.readouterr().err.strip()
    assert status == 2 and "--resume" in err and len(err.splitlines()) == 1


def test_the_cosine_schedule_decays_to_zero_and_constant_stays():
    from humanise.model.training_steps import SCHEDULES

    assert [SCHEDULES["cosine"](s, 10) for s in (0, 5, 10, 12)] == pytest.approx(
        [1.0, 0.5, 0.0, 0.0])
    assert SCHEDULES[presets.get("tiny").optim.schedule](7, 10) == 1.0
