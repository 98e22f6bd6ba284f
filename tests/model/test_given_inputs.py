"""Paper Table A3's baselines: models whose condition also takes the true action and/or
target centre (``model.given``). The config round-trips (old configs default to none), the
given inputs change the condition of a model that takes them and nothing else's, a missing
one is refused, training feeds them, and the Generator asks for them."""

from __future__ import annotations

import dataclasses
import json
import shutil

import numpy as np
import pytest
import torch

from humanise.cli.main import main
from humanise.errors import UserError
from humanise.model.config import ModelConfig, as_dict, from_dict
from humanise.model.generator import Generator
from humanise.model.network import HumaniseCVAE
from humanise.model.run_config import TrainConfig
from humanise.scene import procedural
from humanise.synth.actions import names
from humanise.train import presets
from tests.model.test_cvae import TEXT_WIDTH, random_inputs, tiny


# ------------------------------------------------------------------ config
@pytest.mark.parametrize("given", [(), ("action",), ("target",), ("action", "target")])
def test_given_round_trips_through_json(given):
    config = tiny(given=given)
    values = json.loads(json.dumps(as_dict(config)))
    assert values["given"] == list(given)
    assert from_dict(ModelConfig, values) == config
    assert from_dict(ModelConfig, values).given == given


def test_an_old_config_without_given_defaults_to_none():
    values = presets.get("tiny").to_json()
    del values["model"]["given"]
    config = TrainConfig.from_json(json.loads(json.dumps(values)))
    assert config.model.given == ()
    assert config == presets.get("tiny")


@pytest.mark.parametrize("bad", [("pose",), ("action", "action"), "action", ("action", 1)])
def test_bad_given_values_are_refused(bad):
    with pytest.raises(ValueError, match="model.given"):
        tiny(given=bad)


def test_given_is_set_from_the_command_line():
    config = presets.override(presets.get("tiny"), ['model.given=["target","action"]'])
    assert config.model.given == ("target", "action")
    with pytest.raises(ValueError, match="--set: model.given"):
        presets.override(presets.get("tiny"), ['model.given=["orientation"]'])
    with pytest.raises(ValueError, match="--set: model.given"):
        presets.override(presets.get("tiny"), ["model.given=action"])  # not a list


# ------------------------------------------------------------------ network
def condition_of(model, inputs, **given):
    model.eval()
    with torch.no_grad():
        return model.condition(inputs["scene"], inputs["words"], inputs["word_mask"],
                               inputs["betas"], **given).vector


def test_the_given_action_changes_only_its_own_row_of_the_condition():
    torch.manual_seed(0)
    config = tiny(given=("action",))
    model = HumaniseCVAE(config, TEXT_WIDTH)
    inputs = random_inputs(config)
    a = condition_of(model, inputs, given_action=torch.tensor([0, 1, 2]))
    b = condition_of(model, inputs, given_action=torch.tensor([3, 1, 2]))
    assert not torch.allclose(a[0], b[0], atol=1e-4)
    torch.testing.assert_close(a[1:], b[1:])
    # a given target that this model does not take changes nothing
    c = condition_of(model, inputs, given_action=torch.tensor([0, 1, 2]),
                     given_target=torch.randn(3, 3))
    torch.testing.assert_close(a, c)
    # the one-hot is the only difference: the condition FC sees the actions' columns
    first = model.condition_fc[0]
    assert first.in_features == 2 * config.width + config.num_betas + len(config.actions)


def test_the_given_target_changes_the_condition():
    torch.manual_seed(0)
    config = tiny(given=("target",))
    model = HumaniseCVAE(config, TEXT_WIDTH)
    inputs = random_inputs(config)
    target = torch.randn(3, 3)
    moved = target.clone()
    moved[1] += torch.tensor([0.5, -0.5, 0.0])
    a = condition_of(model, inputs, given_target=target)
    b = condition_of(model, inputs, given_target=moved)
    assert not torch.allclose(a[1], b[1], atol=1e-4)
    torch.testing.assert_close(a[[0, 2]], b[[0, 2]])


def test_a_model_without_given_ignores_the_extra_inputs():
    torch.manual_seed(0)
    config = tiny()
    model = HumaniseCVAE(config, TEXT_WIDTH)
    inputs = random_inputs(config)
    plain = condition_of(model, inputs)
    fed = condition_of(model, inputs, given_action=torch.tensor([3, 0, 1]),
                       given_target=torch.randn(3, 3))
    torch.testing.assert_close(plain, fed)
    assert model.given_target_proj is None
    assert model.condition_fc[0].in_features == 2 * config.width + config.num_betas


@pytest.mark.parametrize("given, kwargs, message", [
    (("action",), {}, "takes the true action"),
    (("target",), {}, "takes the true target centre"),
    (("action", "target"), {"given_action": torch.tensor([0, 1, 2])},
     "takes the true target centre"),
    (("action",), {"given_action": torch.tensor([0, 1, len(names())])},
     rf"in \[0, {len(names())}\)"),
    (("action",), {"given_action": torch.tensor([0, 1])}, "expected shape"),
])
def test_a_missing_or_bad_given_input_is_refused(given, kwargs, message):
    config = tiny(given=given)
    model = HumaniseCVAE(config, TEXT_WIDTH)
    inputs = random_inputs(config)
    with pytest.raises(ValueError, match=message):
        condition_of(model, inputs, **kwargs)


def test_forward_feeds_the_action_and_the_target_centre():
    torch.manual_seed(0)
    config = tiny(given=("action", "target"))
    model = HumaniseCVAE(config, TEXT_WIDTH).eval()
    inputs = random_inputs(config)
    with pytest.raises(ValueError, match="takes the true action"):
        model(**inputs)
    action = torch.tensor([0, 1, 2])
    out = model(**inputs, action=action, sample_posterior=False)
    torch.testing.assert_close(out.condition.vector, condition_of(
        model, inputs, given_action=action, given_target=inputs["target_centre"]))
    other = model(**inputs, action=torch.tensor([3, 1, 2]), sample_posterior=False)
    assert not torch.allclose(out.motion[0], other.motion[0], atol=1e-5)
    torch.testing.assert_close(out.motion[1:], other.motion[1:])


def test_grounded_sampling_with_a_given_target_uses_it_as_the_region():
    torch.manual_seed(0)
    config = tiny(grounded=True, given=("target",))
    model = HumaniseCVAE(config, TEXT_WIDTH).eval()
    inputs = random_inputs(config)
    target = torch.tensor([[0.5, -0.3, 0.4], [-1.0, 0.2, 0.1], [0.0, 0.9, 0.6]])
    region = model.sample(inputs["scene"], inputs["words"], inputs["word_mask"],
                          inputs["betas"], 6, given_target=target).region
    torch.testing.assert_close(region, target)
    plain = HumaniseCVAE(tiny(grounded=True), TEXT_WIDTH).eval()
    sampled = plain.sample(inputs["scene"], inputs["words"], inputs["word_mask"],
                           inputs["betas"], 6, given_target=target)
    torch.testing.assert_close(sampled.region, plain.predicted_region(sampled.condition))


# ------------------------------------------------------------------ training
def test_the_training_loss_feeds_the_batch_action(tiny_dataset):
    """A step through the loop's own loss: the gradient reaches the condition FC's columns
    of the actions in the batch and of the target projection, and only those actions'."""
    from humanise.model.batches import Augment, TrainingData, make_batch
    from humanise.model.text_encoder import TextEncoder, TextFeatureCache
    from humanise.train.loop import _loss, build_model

    config = presets.override(presets.get("tiny"), ['model.given=["action","target"]'])
    data = TrainingData.load(tiny_dataset, "train", config.model, config.seed)
    texts = TextFeatureCache(TextEncoder())
    texts.add(data.texts)
    model = build_model(config, texts.encoder.width, torch.device("cpu"))
    chosen = list(range(min(8, len(data.clips))))
    batch = make_batch(data, chosen, [Augment()] * len(chosen), 1, model.representation,
                       texts, None, torch.device("cpu"))
    terms = _loss(model, model, batch, config, None)
    assert torch.isfinite(terms["loss"])
    terms["loss"].backward()
    width, betas = config.model.width, config.model.num_betas
    grad = model.condition_fc[0].weight.grad
    actions = grad[:, 2 * width + betas:2 * width + betas + len(config.model.actions)]
    present = set(batch.action.tolist())
    for index in range(len(config.model.actions)):
        assert (actions[:, index].abs().sum() > 0) == (index in present)
    assert model.given_target_proj[0].weight.grad.abs().sum() > 0


@pytest.fixture(scope="module")
def given_run(tiny_dataset, tmp_path_factory):
    """A tiny run with the true action and target given, 3 steps by the CLI."""
    run = tmp_path_factory.mktemp("given_run") / "run"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(run), "--preset", "tiny",
                 "--set", 'model.given=["action","target"]', "--no-progress",
                 "--max-steps", "3"]) == 0
    return run


@pytest.fixture(scope="module")
def room():
    return procedural(2, points_per_m2=300)


def test_a_given_run_trains_and_keeps_given(given_run):
    config = TrainConfig.from_json(json.loads((given_run / "config.json").read_text()))
    assert config.model.given == ("action", "target")
    losses = [json.loads(line).get("loss")
              for line in (given_run / "metrics.jsonl").read_text().splitlines()]
    assert any(v is not None for v in losses)
    assert all(np.isfinite(v) for v in losses if v is not None)
    assert Generator.from_checkpoint(given_run).takes == ("action", "target")


@pytest.mark.parametrize("kwargs, message", [
    ({"target_centre": np.zeros(3)}, r"takes the true action as input \(trained with "
                                     r"--preset cpu-gt-action-target\): pass action="),
    ({"action": "sit"}, "takes the true target centre as input"),
    ({"action": "juggle", "target_centre": np.zeros(3)}, "action 'juggle'"),
    ({"action": "sit", "target_centre": np.zeros(2)}, "target_centre: expected 3"),
])
def test_the_generator_asks_for_what_the_model_takes(given_run, room, kwargs, message):
    generator = Generator.from_checkpoint(given_run)
    with pytest.raises(UserError, match=message):
        generator.generate(room, "sit on the stool", k=2, frames=10, **kwargs)


def test_the_generator_feeds_the_given_action_and_target(given_run, room):
    generator = Generator.from_checkpoint(given_run)
    centre = np.array([0.4, -0.3, 0.5])
    sit = generator.generate(room, "sit on the stool", k=2, frames=12, seed=1, action="sit",
                             target_centre=centre)
    walk = generator.generate(room, "sit on the stool", k=2, frames=12, seed=1, action="walk",
                              target_centre=centre)
    assert not np.allclose(sit.motions[0].body_pose, walk.motions[0].body_pose)
    assert sit.motions[0].action == "sit" and walk.motions[0].action == "walk"
    assert sit.meta["given_action"] == "sit" and sit.meta["given_target"]
    np.testing.assert_allclose(sit.target_centre, centre, atol=1e-6)
    elsewhere = generator.generate(room, "sit on the stool", k=2, frames=12, seed=1,
                                   action="sit", target_centre=centre + [1.0, 0.5, 0.0])
    assert not np.allclose(sit.motions[0].body_pose, elsewhere.motions[0].body_pose)


def test_an_old_checkpoint_without_given_loads_and_takes_nothing(given_run, tmp_path, room):
    """A checkpoint of a plain model whose saved config predates ``model.given``."""
    from humanise.data.checkpoint import load, save

    _, meta = load(given_run / "model", kind="model")
    plain = HumaniseCVAE(presets.get("tiny").model, meta["text_encoder"]["width"])
    meta = dict(meta)
    meta["config"] = presets.get("tiny").to_json()
    del meta["config"]["model"]["given"]
    old = tmp_path / "old"
    old.mkdir()
    save(old / "model", {f"model.{k}": v for k, v in plain.state_dict().items()}, meta)
    generator = Generator.from_checkpoint(old)
    assert generator.takes == ()
    out = generator.generate(room, "sit on the stool", k=1, frames=8, action="sit")
    assert out.meta["given_action"] is None  # ignored: this model does not take it
    shutil.rmtree(old)


def test_given_presets_are_listed():
    for base in ("cpu", "paper"):
        reference = presets.get(base)
        for suffix, given in (("gt-action", ("action",)),
                              ("gt-action-target", ("action", "target"))):
            assert presets.get(f"{base}-{suffix}") == dataclasses.replace(
                reference, model=dataclasses.replace(reference.model, given=given))
            assert f"{base}-{suffix}" in presets.names()
