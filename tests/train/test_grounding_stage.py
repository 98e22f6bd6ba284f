"""The grounding stage (``humanise.train.stages``) end to end on the tiny dataset: from a
trained object-grounded run, only the relation scorer trains and every other weight comes
out bit for bit as the init had it; a stage it cannot run gets one line."""

from __future__ import annotations

import json

import pytest
from safetensors.torch import load_file

from humanise.cli.main import main
from humanise.errors import UserError
from humanise.train.stages import TRAINED_IN_GROUNDING

TINY = ["--preset", "tiny", "--no-progress"]
OBJECTS = ["--set", "model.grounded=true", "--set", "model.grounding=objects"]
STAGE = ["--set", "model.relations=true", "--set", "stage=grounding"]


@pytest.fixture(scope="module")
def objects_run(tiny_dataset, tmp_path_factory):
    run = tmp_path_factory.mktemp("objects_run") / "run"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(run), *TINY, *OBJECTS,
                 "--max-steps", "6"]) == 0
    return run


def test_only_the_relation_scorer_trains(objects_run, tiny_dataset, tmp_path):
    out = tmp_path / "stage"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(out), *TINY, *OBJECTS,
                 *STAGE, "--set", f"init={objects_run}", "--set", "optim.lr=0.01",
                 "--max-steps", "8"]) == 0
    before = load_file(str(objects_run / "model.safetensors"))
    after = load_file(str(out / "last.safetensors"))
    scorer = {k for k in after if k.startswith("model." + TRAINED_IN_GROUNDING)}
    assert scorer and set(after) >= set(before)
    for name, tensor in before.items():
        assert after[name].equal(tensor), f"{name} changed in the grounding stage"
    out_layer = sorted(k for k in scorer if k.startswith(
        "model.object_grounder.relations.relation_out") and k.endswith("weight"))[-1]
    assert after[out_layer].abs().max() > 0  # it starts at zero: it trained
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    steps = [r for r in rows if "loss" in r]
    assert {"object_grounding", "object_category", "object_accuracy"} <= set(steps[0])
    assert "translation" not in steps[0]  # no motion terms: the decoder does not run
    assert any("val_object_accuracy" in r for r in rows)


@pytest.mark.parametrize(("extra", "message"), [
    (STAGE, "starts from a trained object-grounded model: --set init=RUN"),
    (["--set", "stage=motions"], "stage = 'motions': expected one of all, grounding"),
    (["--set", "model.relations=true", "--set", "stage=grounding", "--set",
      "init={plain}"], "init: its model differs from this run's in model.grounded, "
                       "model.grounding"),
])
def test_a_stage_it_cannot_run_gets_one_line(extra, message, tiny_run, tiny_dataset,
                                            tmp_path, capsys):
    extra = [e.format(plain=tiny_run) for e in extra]
    flags = OBJECTS if "stage=motions" not in extra else []
    code = main(["train", "--data", str(tiny_dataset), "--out", str(tmp_path / "r"), *TINY,
                 *flags, *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0]
    assert not (tmp_path / "r").exists()


def test_a_model_taught_more_actions_keeps_what_it_knew(tiny_dataset, tmp_path):
    """An init that knew the four first actions starts a model of all of them: every
    weight as the init had it, the action head's rows for the new actions added."""
    import dataclasses

    import torch

    from humanise.model.network import HumaniseCVAE
    from humanise.model.run_config import TrainConfig
    from humanise.synth.actions import names
    from humanise.train.stages import check_init, start_from_init

    four = tmp_path / "four"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(four), *TINY,
                 "--set", 'model.actions=["walk", "sit", "stand_up", "lie_down"]',
                 "--max-steps", "3"]) == 0
    meta = json.loads((four / "model.json").read_text())
    config = TrainConfig.from_json(meta["config"])
    assert config.model.actions == ("walk", "sit", "stand_up", "lie_down")
    grown = dataclasses.replace(config, init=str(four),
                                model=dataclasses.replace(config.model, actions=names()))
    check_init(grown)
    torch.manual_seed(0)
    model = HumaniseCVAE(grown.model, meta["text_encoder"]["width"])
    start_from_init(model, grown)
    before = {k[6:]: v for k, v in load_file(str(four / "model.safetensors")).items()}
    after = model.state_dict()
    grew = [k for k in before if after[k].shape != before[k].shape]
    assert grew and all(k.startswith("action_head.") for k in grew)
    for key, tensor in before.items():
        kept = after[key][:len(tensor)] if tensor.dim() else after[key]
        assert kept.equal(tensor.to(after[key].dtype)), key
    assert all(after[k].shape[0] == len(names()) for k in grew)
    # an init whose actions are not this run's first ones is refused in one line
    other = dataclasses.replace(grown, model=dataclasses.replace(
        grown.model, actions=("sit", "walk", *names()[2:])))
    with pytest.raises(UserError, match="are not the first of this run's"):
        check_init(other)


def test_an_init_without_the_start_slot_or_length_codes_starts_a_model_with_them(tiny_run):
    """The start-state slot starts fresh and the time codes change meaning; every weight
    the init has is kept."""
    import dataclasses

    import torch

    from humanise.model.network import HumaniseCVAE
    from humanise.model.run_config import TrainConfig
    from humanise.train.stages import check_init, start_from_init

    meta = json.loads((tiny_run / "model.json").read_text())
    config = TrainConfig.from_json(meta["config"])
    assert not config.model.start_state
    motion = dataclasses.replace(config.model.motion,
                                 length_codes=not config.model.motion.length_codes)
    grown = dataclasses.replace(config, init=str(tiny_run), model=dataclasses.replace(
        config.model, start_state=True, motion=motion))
    check_init(grown)
    model = HumaniseCVAE(grown.model, meta["text_encoder"]["width"])
    start_from_init(model, grown)
    before = {k[6:]: v for k, v in load_file(str(tiny_run / "model.safetensors")).items()}
    after = model.state_dict()
    assert {k for k in after if k not in before} == {
        k for k in after if k.startswith(("start_proj.", "no_start"))} != set()
    for key, tensor in before.items():
        assert after[key].equal(tensor.to(after[key].dtype)), key
    assert torch.count_nonzero(after["no_start"]) == 0  # fresh
