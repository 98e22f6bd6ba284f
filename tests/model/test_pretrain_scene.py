"""Scene-encoder pre-training (``humanise pretrain-scene``) on the tiny dataset."""

from __future__ import annotations

import dataclasses
import json
import math
import sys

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from humanise.cli import pretrain
from humanise.cli.main import _OneLineErrorParser
from humanise.data import open_dataset
from humanise.errors import UserError
from humanise.model.scene_encoder import build_scene_encoder
from humanise.model.scene_points import sample_scene_points
from humanise.train import presets
from humanise.train.pretrain_scene import (
    SceneSegmenter,
    confusion_matrix,
    load_pretrained,
    pretrain_scene,
    scene_batch,
    segmentation_loss,
    segmentation_scores,
    yaw_rotate,
)

TINY = presets.get("tiny").model.scene


@pytest.fixture(autouse=True)
def _single_thread():
    """One thread: the 2 cores are shared and OpenMP threads slow small ops badly."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def pretrained(tiny_dataset, tmp_path_factory):
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    out = tmp_path_factory.mktemp("pretrained") / "enc"
    summary = pretrain_scene(tiny_dataset, out, TINY, epochs=3, lr=3e-3, batch_size=2,
                             seed=5, device="cpu", command="humanise pretrain-scene ...")
    torch.set_num_threads(threads)
    return out, summary


def test_pretraining_writes_the_encoder_and_its_description(pretrained, tiny_dataset):
    out, summary = pretrained
    splits = open_dataset(tiny_dataset).splits
    train_scenes = sum(split == "train" for split in splits.values())
    steps = 3 * math.ceil(train_scenes / 2)
    assert summary["steps"] == steps and summary["epochs"] == 3
    meta = json.loads((out / "encoder.json").read_text())
    assert meta["format"] == "humanise.scene_encoder" and meta["version"] == 1
    assert meta["scene"]["planes"] == list(TINY.planes) and meta["seed"] == 5
    assert meta["command"] == "humanise pretrain-scene ..."
    epochs = meta["metrics"]["epochs"]
    assert [e["epoch"] for e in epochs] == [0, 1, 2] and meta["metrics"]["steps"] == steps
    for record in epochs:
        assert 0.0 <= record["val_accuracy"] <= 1.0 and 0.0 <= record["val_miou"] <= 1.0
        assert np.isfinite(record["train_loss"])
    assert summary["val_miou"] == epochs[-1]["val_miou"]
    state = load_file(str(out / "encoder.safetensors"))
    expected = build_scene_encoder(TINY).state_dict()
    assert set(state) == set(expected)  # the encoder alone, no head
    assert all(v.dtype == torch.float32 for k, v in state.items()
               if expected[k].is_floating_point())
    lines = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [line["step"] for line in lines if line["event"] == "step"] == list(
        range(1, steps + 1))
    assert [line for line in lines if line["event"] == "epoch"] == [
        {"event": "epoch", **e} for e in epochs]
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary left


def test_pretraining_is_reproducible(pretrained, tiny_dataset, tmp_path):
    out, _ = pretrained
    again = tmp_path / "again"
    pretrain_scene(tiny_dataset, again, TINY, epochs=3, lr=3e-3, batch_size=2, seed=5)
    first = json.loads((out / "encoder.json").read_text())
    second = json.loads((again / "encoder.json").read_text())
    assert first["sha256"] == second["sha256"] and first["metrics"] == second["metrics"]


def test_overfitting_one_batch_lowers_the_loss(tiny_dataset):
    dataset = open_dataset(tiny_dataset)
    scenes = [dataset.scene(s) for s in sorted(dataset.splits)[:2]]
    batch = scene_batch([sample_scene_points(s, TINY.num_points, seed=0) for s in scenes],
                        torch.device("cpu"))
    torch.manual_seed(0)
    model = SceneSegmenter(TINY)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-2)
    losses = []
    for _ in range(30):
        loss = segmentation_loss(model(batch["xyz"], batch["features"]), batch["labels"])
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(float(loss.detach()))
    assert losses[0] > math.log(10)  # about uniform over 41 classes at the start
    assert np.mean(losses[-5:]) < 0.5 * losses[0], losses


def test_load_pretrained_round_trips_into_a_fresh_encoder(pretrained, rng):
    out, _ = pretrained
    state = load_pretrained(out, TINY)
    stored = load_file(str(out / "encoder.safetensors"))
    assert set(state) == set(stored) and all(torch.equal(state[k], stored[k]) for k in state)
    torch.manual_seed(1)
    fresh = build_scene_encoder(TINY)
    before = {k: v.clone() for k, v in fresh.state_dict().items()}
    fresh.load_state_dict(state)  # strict
    assert all(torch.equal(fresh.state_dict()[k], stored[k]) for k in stored)
    assert any(not torch.equal(before[k], stored[k]) for k in stored)
    # configs that differ outside the architecture load, with the folder or a file in it
    tuned = dataclasses.replace(TINY, freeze=False, lr_scale=0.5, pretrained=str(out))
    assert set(load_pretrained(out / "encoder.json", tuned)) == set(state)


def test_load_pretrained_refuses_another_architecture_or_damage(pretrained, tmp_path):
    out, _ = pretrained
    for change, field in [({"planes": (16, 24, 48)}, "planes"), ({"kind": "pointnet2"}, "kind"),
                          ({"use_color": False}, "use_color"), ({"num_points": 512},
                                                                "num_points")]:
        with pytest.raises(UserError, match=field) as error:
            load_pretrained(out, dataclasses.replace(TINY, **change))
        assert "encoder.json" in str(error.value) and "\n" not in str(error.value)
    with pytest.raises(UserError, match="encoder.json"):
        load_pretrained(tmp_path, TINY)
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    (damaged / "encoder.json").write_text((out / "encoder.json").read_text())
    data = bytearray((out / "encoder.safetensors").read_bytes())
    data[-1] ^= 0xFF
    (damaged / "encoder.safetensors").write_bytes(bytes(data))
    with pytest.raises(UserError, match="checksum"):
        load_pretrained(damaged, TINY)
    meta = json.loads((out / "encoder.json").read_text())
    (damaged / "encoder.json").write_text(json.dumps({**meta, "version": 99}))
    with pytest.raises(UserError, match="version 99"):
        load_pretrained(damaged, TINY)


def test_metrics_and_augmentation_are_what_they_say(rng):
    labels = torch.tensor([[1, 1, 2, 2, 0, 3]])
    pred = torch.tensor([[1, 2, 2, 2, 5, 1]])
    scores = segmentation_scores(confusion_matrix(pred, labels))
    # labelled points 5, correct 3; IoU 1: 1/3, 2: 2/3, 3: 0 (class 3 present, missed)
    assert scores["accuracy"] == pytest.approx(3 / 5)
    assert scores["miou"] == pytest.approx((1 / 3 + 2 / 3 + 0) / 3)
    assert segmentation_scores(confusion_matrix(pred, torch.zeros_like(labels))) == {
        "accuracy": None, "miou": None}
    logits = torch.randn(1, 6, 41, requires_grad=True)
    unlabelled = segmentation_loss(logits, torch.zeros(1, 6, dtype=torch.long))
    assert unlabelled.requires_grad and float(unlabelled.detach()) == 0.0
    xyz = rng.uniform(size=(50, 3)).astype(np.float32)
    turned = yaw_rotate(xyz, 1.1)
    np.testing.assert_allclose(turned[:, 2], xyz[:, 2])
    np.testing.assert_allclose(turned[:, :2].mean(0), xyz[:, :2].mean(0), atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(turned[:1] - turned, axis=1),
                               np.linalg.norm(xyz[:1] - xyz, axis=1), atol=1e-5)


def run_cli(argv: list[str], capsys) -> tuple[int, str, str]:
    """The command as ``humanise.cli.main`` runs it: one-line argument errors, a
    ``UserError`` as one line and status 2."""
    parser = _OneLineErrorParser(prog="humanise")
    pretrain.register(parser.add_subparsers(dest="command"))
    try:
        args = parser.parse_args(argv)
        status = int(args.handler(args) or 0)
    except SystemExit as exit_:
        status = int(exit_.code or 0)
    except UserError as error:
        print(f"humanise: error: {error}", file=sys.stderr)
        status = error.exit_code
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_cli_bad_input_is_one_line(tmp_path, capsys):
    status, _, err = run_cli(["pretrain-scene", "--data", str(tmp_path / "none"), "--out",
                              str(tmp_path / "enc")], capsys)
    assert status == 2 and len(err.strip().splitlines()) == 1 and "none" in err
    assert "folder not found" in err
    status, _, err = run_cli(["pretrain-scene", "--data", str(tmp_path), "--out",
                              str(tmp_path / "enc")], capsys)
    assert status == 2 and len(err.strip().splitlines()) == 1 and "manifest" in err
    status, _, err = run_cli(["pretrain-scene", "--data", str(tmp_path), "--out",
                              str(tmp_path / "enc"), "--preset", "huge"], capsys)
    assert status == 2 and len(err.strip().splitlines()) == 1 and "huge" in err
    assert not (tmp_path / "enc").exists()


def test_cli_help_and_a_short_run(tiny_dataset, tmp_path, capsys):
    status, out, _ = run_cli(["pretrain-scene", "--help"], capsys)
    assert status == 0 and "--max-steps" in out and "paper" in out and "encoder.json" in out
    enc = tmp_path / "enc"
    status, out, err = run_cli(["pretrain-scene", "--data", str(tiny_dataset), "--out",
                                str(enc), "--preset", "tiny", "--max-steps", "1",
                                "--device", "cpu", "--seed", "3"], capsys)
    assert status == 0, err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["steps"] == 1 and summary["epochs"] == 1
    meta = json.loads((enc / "encoder.json").read_text())
    assert meta["seed"] == 3 and "--max-steps 1" in meta["command"]
    assert load_pretrained(enc, TINY)


def test_training_starts_from_the_pretrained_encoder_frozen_or_at_a_tenth_of_the_rate(
        pretrained):
    from humanise.train.loop import _optimizer, build_model

    out = pretrained[0]
    stored = load_pretrained(out, TINY)
    frozen = presets.override(presets.get("tiny"), [f"model.scene.pretrained={out}"])
    model = build_model(frozen, 384, torch.device("cpu"))
    for name, value in model.scene_encoder.state_dict().items():
        assert torch.equal(value, stored[name]), name
    assert not any(p.requires_grad for p in model.scene_encoder.parameters())
    assert len(_optimizer(model, frozen).param_groups) == 1
    tuned = presets.override(frozen, ["model.scene.freeze=false", "optim.lr=0.002"])
    model = build_model(tuned, 384, torch.device("cpu"))
    groups = _optimizer(model, tuned).param_groups
    assert [g["lr"] for g in groups] == pytest.approx([0.002, 0.0002])
    encoder = {id(p) for p in model.scene_encoder.parameters()}
    assert {id(p) for p in groups[1]["params"]} == encoder
