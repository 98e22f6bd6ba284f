"""The grounding stage (``humanise.train.stages``) end to end on the tiny dataset: from a
trained object-grounded run, only the relation scorer trains and every other weight comes
out bit for bit as the init had it; a stage it cannot run gets one line."""

from __future__ import annotations

import json

import pytest
from safetensors.torch import load_file

from humanise.cli.main import main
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
