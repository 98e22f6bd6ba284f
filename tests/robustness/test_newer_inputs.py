"""The newer inputs in the corpus: evaluation cases files, export inputs and checkpoint
folders with a missing, foreign or mismatched file. Every mutant exits 0 or 2, and 2 is one
line naming the file (or folder) with nothing written."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from humanise.model import shipped
from humanise.scene import load_scene
from tests.robustness.harness import Case, check_all
from tests.robustness.mutate import all_bytes, field_mutants, npz_bytes, read_arrays
from tests.robustness.test_motion_corpus import MOTION_OPTIONAL, _motion_field_must_fail

needs_shipped = pytest.mark.skipif(not shipped.available(),
                                   reason="no shipped checkpoint in this checkout")


# ------------------------------------------------------------------------ export inputs
def test_export_input_mutants(bases, tmp_path, capsys):
    rng = np.random.default_rng(5)
    arrays = read_arrays(bases.motion)
    cases = []
    mutants = [(what, content, what.startswith("truncated"))
               for what, content in all_bytes(bases.motion.read_bytes(), rng, 4, 4)]
    mutants += list(field_mutants(arrays, MOTION_OPTIONAL, _motion_field_must_fail))
    for k, (what, content, reject) in enumerate(mutants):
        path = tmp_path / f"{k:03d}_motion.npz"
        path.write_bytes(content)
        out = tmp_path / f"out{k}"
        suffix = (".bvh", ".glb")[k % 2]
        cases.append(Case("export input", what, ["export", str(path), "--out",
                                                  str(out / f"m{suffix}")],
                          str(path), must_reject=reject, outputs=out))
    for what, extra in (("sample 5 of 1", ["--sample", "5"]),
                        ("a .txt output", ["--format", "bvh"])):
        out = tmp_path / f"out_{len(cases)}"
        target = out / ("m.txt" if what == "a .txt output" else "m.bvh")
        cases.append(Case("export input", what, ["export", str(bases.motion), "--out",
                                                  str(target), *extra],
                          str(target if what == "a .txt output" else bases.motion),
                          must_reject=True, outputs=out))
    check_all(cases, capsys)


# ------------------------------------------------------------------------- cases files
def _base_cases(scene_path: Path) -> dict:
    scene = load_scene(scene_path)
    labels = sorted({o.label for o in scene.objects if o.label not in ("wall", "floor")})
    counts = {label: sum(o.label == label for o in scene.objects) for label in labels}
    unique = [label for label in labels if counts[label] == 1]
    return {"format": "humanise.eval_cases", "version": 1, "frames": 30,
            "cases": [{"text": f"walk to the {unique[0]}", "action": "walk",
                       "target": unique[0]}]}


def _case_mutants(base: dict) -> list[tuple[str, object]]:
    case = base["cases"][0]
    return [
        ("version 2", {**base, "version": 2}),
        ("another format", {**base, "format": "humanise.dataset"}),
        ("no cases", {k: v for k, v in base.items() if k != "cases"}),
        ("cases empty", {**base, "cases": []}),
        ("cases a dict", {**base, "cases": case}),
        ("a case a string", {**base, "cases": ["walk to the desk"]}),
        ("a case without text", {**base, "cases": [{k: v for k, v in case.items()
                                                    if k != "text"}]}),
        ("text a number", {**base, "cases": [{**case, "text": 7}]}),
        ("an unknown action", {**base, "cases": [{**case, "action": "dance"}]}),
        ("a target the scene lacks", {**base, "cases": [{**case, "target": "piano"}]}),
        ("target_id of another object", {**base, "cases": [{**case, "target_id": 99999}]}),
        ("frames 0", {**base, "cases": [{**case, "frames": 0}]}),
        ("frames 1e9", {**base, "frames": 10**9}),
        ("frames a string", {**base, "frames": "30"}),
        ("frames 2.5", {**base, "cases": [{**case, "frames": 2.5}]}),
        ("a list", [base]),
        ("null", None),
    ]


@needs_shipped
def test_cases_file_mutants(bases, tmp_path, capsys):
    base = _base_cases(bases.scene)
    text = json.dumps(base)
    rng = np.random.default_rng(9)
    inputs: list[tuple[str, bytes, bool]] = [
        (what, json.dumps(doc).encode(), True) for what, doc in _case_mutants(base)]
    inputs += [(what, content, True) for what, content in all_bytes(text.encode(), rng, 4, 0)
               if what != "junk appended"]
    inputs += [("not UTF-8", text.encode().replace(b"walk to", b"walk \xff to"), True),
               ("a folder", b"", True)]
    cases = []
    for k, (what, content, reject) in enumerate(inputs):
        path = tmp_path / f"{k:03d}_cases.json"
        if what == "a folder":
            path.mkdir()
        else:
            path.write_bytes(content)
        out = tmp_path / f"out{k}"
        cases.append(Case("cases file", what, [
            "eval", "--checkpoint", str(shipped.FOLDER), "--cases", str(path), "--scene",
            str(bases.scene), "--samples", "1", "--apd-samples", "1",
            "--plausibility-samples", "1", "--no-progress", "--out", str(out / "e.json")],
            str(path), must_reject=reject, outputs=out))
    check_all(cases, capsys)


# -------------------------------------------------------------------- checkpoint folders
def _checkpoint_mutants(folder: Path) -> list[tuple[str, dict[str, bytes | None]]]:
    """(what, {file name: new bytes, or None to remove it})."""
    weights = (folder / "model.safetensors").read_bytes()
    meta = json.loads((folder / "model.json").read_text())
    narrow = json.loads(json.dumps(meta))
    narrow["config"]["model"]["width"] = 7
    middle = len(weights) // 2
    flipped = weights[:middle] + bytes([weights[middle] ^ 1]) + weights[middle + 1:]
    return [
        ("no model.json", {"model.json": None}),
        ("no model.safetensors", {"model.safetensors": None}),
        ("model.json truncated", {"model.json": json.dumps(meta).encode()[:200]}),
        ("model.json of the recogniser", {"model.json": (folder / "recognizer.json")
                                          .read_bytes()}),
        ("the weights of the recogniser", {"model.safetensors": (
            folder / "recognizer.safetensors").read_bytes()}),
        ("a bit flipped in the weights", {"model.safetensors": flipped}),
        ("the weights cut in half", {"model.safetensors": weights[:middle]}),
        ("model.width 7", {"model.json": json.dumps(narrow).encode()}),
        ("model.json version 9", {"model.json": json.dumps({**meta, "version": 9}).encode()}),
        ("model.json not an object", {"model.json": b"[1, 2]"}),
    ]


@needs_shipped
def test_checkpoint_folder_mutants(bases, tmp_path, capsys):
    cases = []
    for k, (what, changes) in enumerate(_checkpoint_mutants(shipped.FOLDER)):
        folder = tmp_path / f"run{k:02d}"
        shutil.copytree(shipped.FOLDER, folder)
        for name, content in changes.items():
            if content is None:
                (folder / name).unlink()
            else:
                (folder / name).write_bytes(content)
        out = tmp_path / f"out{k}"
        cases.append(Case("checkpoint folder", what, [
            "generate", "--checkpoint", str(folder), "--scene", str(bases.scene), "--text",
            "walk to the desk", "-k", "1", "--frames", "20", "--anyway",
            "--out", str(out / "g.npz")], str(folder), must_reject=True, outputs=out))
    check_all(cases, capsys)


def test_intact_inputs_pass(bases, tmp_path, capsys):
    """The bases the mutants start from are accepted (so a refusal above is the mutant's)."""
    out = tmp_path / "intact"
    cases = [Case("export input", "intact", ["export", str(bases.motion), "--out",
                                               str(out / "m.glb")], str(bases.motion),
                  outputs=out)]
    check_all(cases, capsys)
    assert (out / "m.glb").is_file()
    assert npz_bytes(read_arrays(bases.motion))  # the field mutants' base reads back
