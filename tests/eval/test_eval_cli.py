"""``humanise eval`` end to end on a tiny run and dataset: the JSON, the Table 2 Markdown,
the data row, the baselines' refusals and bad input."""

from __future__ import annotations

import json
import shutil

import pytest

from humanise.cli.main import main
from humanise.eval.table import COLUMNS


def _eval(*args: str) -> int:
    return main(["eval", "--no-progress", "--samples", "2", "--apd-samples", "3",
                 "--plausibility-samples", "1", *args])


def test_eval_writes_table_2_for_two_runs(scored_run, tiny_dataset, tmp_path, capsys):
    out = tmp_path / "table.json"
    assert _eval("--checkpoint", str(scored_run), str(scored_run), "--data",
                 str(tiny_dataset), "--split", "test", "--out", str(out)) == 0
    printed = capsys.readouterr().out
    report = json.loads(out.read_text())
    table = out.with_suffix(".md").read_text()
    assert table in printed
    from humanise.data import open_dataset

    test_ids = [m.sample_id for m in open_dataset(tiny_dataset).metadata()
                if m.split == "test"]
    assert report["cases"] == len(test_ids) > 0
    assert [m["name"] for m in report["models"]] == ["run", "run-2"]
    first, second = report["models"]
    assert set(first["per_case"]) == set(test_ids)
    # the same run and seed give the same figures row for row
    assert first["overall"] == pytest.approx(second["overall"])
    overall = first["overall"]
    for key, *_ in COLUMNS:
        if key not in ("fid", "grounding_correct"):  # grounding: object-grounded runs only
            assert key in overall, key
    assert "grounding_correct" not in overall  # the tiny run grounds on tokens
    assert first["fid"] is not None and first["fid"] >= 0
    assert 0 <= overall["success"] <= 1 and overall["goal_distance_m"] >= 0
    assert overall["apd_m"] > 0  # a prior's samples differ
    assert overall["mpjpe_mm"] > 0 and overall["mpvpe_mm"] > 0
    # the test data row: the data passes its own tests and rests on its targets; placing
    # something is the exception: standing at a table, synthesis' capsules let a leg graze
    # a chair that the success test's mesh finds inside the body (docs/metrics.md)
    data = report["data"]["overall"]
    per_action = report["data"]["per_action"]
    for action, figures in per_action.items():
        if action != "place":
            assert figures["success"] == 1.0, action
            assert figures["nontarget_penetration_rate"] == 0.0, action
    assert data["success"] >= 0.8
    assert "apd_m" not in data
    lines = [line for line in table.splitlines() if line.startswith("| ")]
    assert lines[0].startswith("| model | transl.")
    assert [line.split(" | ")[0] for line in lines[1:4]] == ["| run", "| run-2",
                                                             "| test data"]
    assert "## sit" in table and "## walk" in table


def test_workers_give_the_serial_figures(scored_run, tiny_dataset, tmp_path):
    """Two spawned workers share the cases out; each case's figures are the serial ones
    (the seed is the case's, whoever computes it)."""
    serial, pooled = tmp_path / "serial.json", tmp_path / "pooled.json"
    for out, workers in ((serial, "1"), (pooled, "2")):
        # without refinement: its optimisation runs on one torch thread in a worker and
        # two here, and its float sums differ in the last bits (docs/metrics.md)
        assert _eval("--checkpoint", str(scored_run), "--data", str(tiny_dataset),
                     "--workers", workers, "--no-refine", "--out", str(out)) == 0
    one, two = (json.loads(p.read_text()) for p in (serial, pooled))
    assert two["options"]["workers"] == 2
    for a, b in ((one["models"][0], two["models"][0]), (one["data"], two["data"])):
        assert list(a["per_case"]) == list(b["per_case"])  # the cases' order is kept
        for case_id, figures in a["per_case"].items():
            assert b["per_case"][case_id] == pytest.approx(figures, rel=1e-5, abs=1e-6)
        assert b["overall"] == pytest.approx(a["overall"], rel=1e-5, abs=1e-6)


def test_cases_file_in_an_unseen_scene(scored_run, tiny_dataset, tmp_path):
    from humanise.data import open_dataset

    dataset = open_dataset(tiny_dataset)
    record = dataset.metadata()[0]
    scene = dataset.scene(record.scene_id)
    target = scene.object(record.target_object_id)
    cases = tmp_path / "cases.json"
    cases.write_text(json.dumps({
        "format": "humanise.eval_cases", "version": 1, "frames": 30,
        "cases": [{"text": f"walk to the {target.label}", "action": "walk",
                   "target": target.label, "target_id": target.id}]}))
    out = tmp_path / "room.json"
    assert _eval("--checkpoint", str(scored_run), "--cases", str(cases), "--scene",
                 str(tiny_dataset / "scenes" / f"{record.scene_id}.npz"),
                 "--out", str(out)) == 0
    report = json.loads(out.read_text())
    assert report["cases"] == 1 and report["data"] is None
    row = report["models"][0]
    assert row["fid"] is None and "mpjpe_mm" not in row["overall"]
    assert set(row["per_action"]) == {"walk"}


def _one_line_exit_2(capsys, code: int, *words: str) -> None:
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    for word in words:
        assert word in err, err


def test_a_run_without_a_recogniser_is_refused(tiny_run, tiny_dataset, tmp_path, capsys):
    out = tmp_path / "x.json"
    code = _eval("--checkpoint", str(tiny_run), "--data", str(tiny_dataset), "--out",
                 str(out))
    _one_line_exit_2(capsys, code, "no recogniser", "train-recognizer")
    assert not out.exists() and not out.with_suffix(".md").exists()


def test_an_empty_split_is_refused(scored_run, tiny_dataset, tmp_path, capsys):
    data = tmp_path / "data"
    shutil.copytree(tiny_dataset, data)
    manifest = json.loads((data / "manifest.json").read_text())
    manifest["splits"] = {scene: "train" for scene in manifest["splits"]}
    (data / "manifest.json").write_text(json.dumps(manifest))
    out = tmp_path / "x.json"
    code = _eval("--checkpoint", str(scored_run), "--data", str(data), "--out", str(out))
    _one_line_exit_2(capsys, code, "'test' split has no samples")
    assert not out.exists()


def test_baselines_need_runs_that_take_the_truth(scored_run, tiny_dataset, tmp_path, capsys):
    out = tmp_path / "x.json"
    code = _eval("--checkpoint", str(scored_run), "--data", str(tiny_dataset), "--baseline",
                 "gt-action", "--out", str(out))
    _one_line_exit_2(capsys, code, "does not take the true action", "cpu-gt-action")
    code = _eval("--checkpoint", str(scored_run), "--data", str(tiny_dataset), "--baseline",
                 "gt-action-target", "--out", str(out))
    _one_line_exit_2(capsys, code, "cpu-gt-action-target")


def test_cases_and_data_together_are_refused(scored_run, tiny_dataset, tmp_path, capsys):
    cases = tmp_path / "c.json"
    cases.write_text("{}")
    code = _eval("--checkpoint", str(scored_run), "--data", str(tiny_dataset), "--cases",
                 str(cases), "--out", str(tmp_path / "x.json"))
    _one_line_exit_2(capsys, code, "not both")


def test_export_ships_a_run_in_half_precision(scored_run, tiny_dataset, tmp_path):
    import numpy as np

    from humanise.data import open_dataset
    from humanise.eval.recognizer import Recognizer
    from humanise.model.generator import Generator
    from humanise.model.shipped import export

    out = export(scored_run, scored_run, tmp_path / "shipped")
    meta = json.loads((out / "model.json").read_text())
    assert meta["shipped"]["dtype"] == "float16" and meta["kind"] == "model"
    size = (out / "model.safetensors").stat().st_size
    assert size < 0.6 * (scored_run / "model.safetensors").stat().st_size
    dataset = open_dataset(tiny_dataset)
    scene = dataset.scene(dataset.metadata()[0].scene_id)
    # the decoders compared, whatever the room holds
    full = Generator.from_checkpoint(scored_run).generate(scene, "sit on the bed", k=2,
                                                          frames=20, seed=3, anyway=True,
                                                          refine=False)
    half = Generator.from_checkpoint(out).generate(scene, "sit on the bed", k=2, frames=20,
                                                   seed=3, anyway=True, refine=False)
    for a, b in zip(full.motions, half.motions, strict=True):
        assert np.abs(a.trans - b.trans).max() < 0.02  # float16 weights: millimetres
    clips = [full.motions[0]]
    np.testing.assert_allclose(Recognizer.load(out).embed(clips),
                               Recognizer.load(scored_run).embed(clips), atol=0.05)


def test_a_multi_step_case_is_judged_step_by_step(continuing_run, scored_run, tmp_path):
    """Each step is a case of its own on its frames of the joined motion; the later step
    reports the pelvis step at its join, as the joined motion has it."""
    import numpy as np

    from humanise.eval.cases import file_cases
    from humanise.model.generator import Generator
    from humanise.model.steps import generate_steps
    from humanise.scene.specs import load_scene_spec

    cases = tmp_path / "cases.json"
    steps = [{"text": "walk to the door", "action": "walk", "target": "door"},
             {"text": "sit on the stool", "action": "sit", "target": "stool"}]
    cases.write_text(json.dumps({
        "format": "humanise.eval_cases", "version": 1, "frames": 24,
        "cases": [{"steps": steps}, {"text": "sit on the stool", "action": "sit",
                                     "target": "stool"}]}))
    out = tmp_path / "steps.json"
    assert _eval("--checkpoint", str(continuing_run), "--recognizer", str(scored_run),
                 "--cases", str(cases), "--scene", "procedural:2", "--out", str(out)) == 0
    row = json.loads(out.read_text())["models"][0]
    ids = list(row["per_case"])
    assert len(ids) == 3 and ids[0].endswith("#0") and ids[1].endswith("#1")
    assert set(row["per_step"]) == {"1", "2"}
    assert "join_pelvis_step_m" not in row["per_case"][ids[0]]
    assert "join_pelvis_step_m" not in row["per_case"][ids[2]]
    # the join figure is the joined motion's own
    scene = load_scene_spec("procedural:2")
    second = file_cases(cases, scene)[1]
    whole = generate_steps(Generator.from_checkpoint(continuing_run), scene,
                           second.chain.instruction, k=3, frames=24, seed=second.seed(0),
                           anyway=True)
    assert [s.text for s in whole.steps] == ["walk to the door", "sit on the stool"]
    join = max(np.linalg.norm(np.diff(m.trans[22:25], axis=0), axis=-1).max()
               for m in whole.motions[:2])
    assert row["per_case"][ids[1]]["join_pelvis_step_m"] == pytest.approx(join, abs=1e-6)


@pytest.mark.parametrize(("steps", "message"), [
    ([{"text": "walk to the door", "action": "walk", "target": "door"}],
     "case 1: steps must list two or more steps"),
    ([{"text": "walk to the door, then sit on the stool", "action": "walk",
       "target": "door"}, {"text": "sit on the stool", "action": "sit", "target": "stool"}],
     "case 1, step 1: 'walk to the door, then sit on the stool' holds several steps"),
    ([{"text": "walk to the door", "action": "walk", "target": "door"},
      {"text": "sit on the piano", "action": "sit", "target": "piano"}],
     "case 1, step 2: the scene has no 'piano'"),
])
def test_a_bad_multi_step_case_is_one_line(continuing_run, scored_run, tmp_path, capsys,
                                           steps, message):
    cases = tmp_path / "cases.json"
    cases.write_text(json.dumps({"format": "humanise.eval_cases", "version": 1,
                                 "cases": [{"steps": steps}]}))
    out = tmp_path / "x.json"
    code = _eval("--checkpoint", str(continuing_run), "--recognizer", str(scored_run),
                 "--cases", str(cases), "--scene", "procedural:2", "--out", str(out))
    _one_line_exit_2(capsys, code, message)
    assert not out.exists()
