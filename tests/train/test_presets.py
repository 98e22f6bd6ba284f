"""Presets: the paper's sizes, the ablations differ from their base in one thing, every
preset round-trips through JSON, and --set / --show-config work."""

from __future__ import annotations

import dataclasses
import json

import pytest

from humanise.cli.main import main
from humanise.model.run_config import TrainConfig
from humanise.train import presets


def test_the_paper_preset_has_the_paper_sizes():
    config = presets.get("paper")
    scene = config.model.scene
    assert (scene.num_points, scene.blocks, scene.planes, scene.strides, scene.neighbours) == (
        32768, (2, 3, 4, 6, 3), (32, 64, 128, 256, 512), (1, 4, 4, 4, 4), (8, 16, 16, 16, 16))
    assert (scene.num_tokens, scene.width) == (128, 512)
    assert (config.model.latent, config.model.gru_hidden, config.model.decoder_layers) == (
        256, 256, 2)
    assert (config.optim.batch_size, config.optim.lr, config.optim.epochs) == (24, 1e-4, 150)
    assert config.model.motion.representation == "paper"
    loss = config.loss
    assert (loss.translation, loss.orientation, loss.pose, loss.markers, loss.kl, loss.target,
            loss.action) == (1, 1, 10, 10, 0.1, 0.1, 0.5)


@pytest.mark.parametrize("name", presets.names())
def test_every_preset_round_trips_through_json(name):
    config = presets.get(name)
    assert TrainConfig.from_json(json.loads(json.dumps(config.to_json()))) == config


@pytest.mark.parametrize("base", ["cpu", "paper"])
def test_each_ablation_changes_one_thing(base):
    reference = presets.get(base)
    expected = {
        "no-orientation-loss": dataclasses.replace(
            reference, loss=dataclasses.replace(reference.loss, orientation=0.0)),
        "no-action-loss": dataclasses.replace(
            reference, model=dataclasses.replace(reference.model, action_head=False)),
        "no-aux-heads": dataclasses.replace(reference, model=dataclasses.replace(
            reference.model, action_head=False, target_head=False)),
        "concat-fusion": dataclasses.replace(
            reference, model=dataclasses.replace(reference.model, fusion="concat")),
        "pointnet2": dataclasses.replace(reference, model=dataclasses.replace(
            reference.model, scene=dataclasses.replace(reference.model.scene,
                                                       kind="pointnet2"))),
    }
    for suffix, config in expected.items():
        assert presets.get(f"{base}-{suffix}") == config


def test_grounded_is_cpu_with_the_grounded_decoder():
    cpu = presets.get("cpu")
    assert presets.get("grounded") == dataclasses.replace(
        cpu, model=dataclasses.replace(cpu.model, grounded=True))


def test_set_and_show_config(tmp_path, capsys):
    assert main(["train", "--data", str(tmp_path), "--out", str(tmp_path / "r"), "--preset",
                 "tiny", "--set", "model.width=48", "--set", "model.scene.freeze=false",
                 "--set", 'model.actions=["sit","walk"]', "--seed", "4", "--show-config"]) == 0
    shown = TrainConfig.from_json(json.loads(capsys.readouterr().out))
    assert shown.model.width == 48 and not shown.model.scene.freeze
    assert shown.model.actions == ("sit", "walk") and shown.seed == 4
    with pytest.raises(ValueError, match="no such config section"):
        presets.override(presets.get("tiny"), ["nowhere.width=1"])
    with pytest.raises(ValueError, match="expected key=value"):
        presets.override(presets.get("tiny"), ["model.width"])
