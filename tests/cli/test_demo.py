"""``humanise demo`` (quick and --full) and the shipped checkpoint (``humanise.model.shipped``).

The demo runs here at the hidden ``--scale tiny`` (every step shrunk to seconds): the
default quick demo takes about a minute on its own, so the suite checks its wiring, files
and messages at the small scale; the sizes of the real one are ``humanise.demo.SCALES``.
``HUMANISE_DEMO_TEST_SCALE=default`` runs the quick demo's test on the real demo.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from humanise.cli.main import main
from humanise.errors import UserError
from humanise.model import shipped

QUICK_SCALE = os.environ.get("HUMANISE_DEMO_TEST_SCALE", "tiny")
needs_shipped = pytest.mark.skipif(
    not shipped.available(),
    reason=f"no shipped checkpoint in {shipped.FOLDER} (missing {shipped.missing_files()})")


def _one_error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def _check_generated(summary: dict, k: int) -> None:
    from PIL import Image

    from humanise.motion import load_motions

    assert summary["scenes"], summary
    for entry in summary["scenes"]:
        assert entry["sentences"], entry
        for sentence in entry["sentences"]:
            motions = load_motions(Path(sentence["motion"]))
            assert len(motions) == k
            arrays = np.load(sentence["motion"])
            assert str(arrays["text"]) == sentence["text"]
            assert arrays["attention"].ndim == 1
            video = Path(sentence["video"])
            assert video.suffix == ".mp4" and video.stat().st_size > 1000
            with Image.open(sentence["strip"]) as strip:
                assert strip.size[0] > 0 and strip.format == "PNG"


@needs_shipped
def test_quick_demo_writes_every_promised_file(tmp_path, capsys):
    from humanise.demo import SCALES, find_living_room

    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--scale", QUICK_SCALE, "--no-progress"]) == 0
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mode"] == "quick" and summary["checkpoint"] == "shipped"
    _check_generated(summary, SCALES[QUICK_SCALE].k)
    rooms = [entry["name"] for entry in summary["scenes"]]
    assert rooms == (["bedroom", "living_room"] if find_living_room() else ["bedroom"])
    if find_living_room() is None:
        assert "skipped" in printed
    # the evaluation of the shipped model on the test split of the embedded test set
    metrics = json.loads(Path(summary["evaluation"]["metrics"]).read_text())
    assert metrics["cases"] >= 1 and metrics["models"][0]["name"] == shipped.FOLDER.name
    assert "test split" in metrics["cases_source"]
    assert Path(summary["evaluation"]["table"]).stat().st_size > 0
    assert "| model | transl." in printed and f"| {shipped.FOLDER.name} |" in printed
    assert "| test data |" in printed
    # a line per stage, with its time; the last words say how to open the results
    assert "[1/5] load the shipped model" in printed and "done in" in printed
    assert [s["stage"] for s in summary["stages"]][-1].startswith("evaluate")
    first = summary["scenes"][0]["sentences"][0]["motion"]
    assert f"humanise view --scene procedural:1007 --motion {first}" in printed


def test_full_demo_wiring_at_tiny_scale(tmp_path, capsys, monkeypatch):
    from humanise.demo import LIVING_ROOM_ENV, SCALES

    monkeypatch.setenv(LIVING_ROOM_ENV, str(tmp_path / "absent.glb"))  # skipped, saying so
    out = tmp_path / "full"
    args = ["demo", "--out", str(out), "--full", "--scale", "tiny", "--no-progress"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    run = out / "runs" / SCALES["tiny"].preset
    for path in (out / "data" / "manifest.json", out / "data" / "report" / "report.json",
                 out / "runs" / "encoder" / "encoder.json", run / "model.json",
                 run / "recognizer.json", out / "eval" / "metrics.json",
                 out / "eval" / "metrics.md"):
        assert path.is_file() and path.stat().st_size > 0, path
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mode"] == "full" and summary["checkpoint"] == str(run)
    _check_generated(summary, SCALES["tiny"].k)
    assert len(summary["stages"]) == 9 and "[9/9]" in printed
    assert [entry["name"] for entry in summary["scenes"]] == ["bedroom"]
    assert "[9/9] generate and render in the real living room: skipped" in printed
    assert f"| {run.name} |" in printed and "humanise view --scene" in printed

    # a second run resumes: every finished step is skipped, the renders are made again
    assert main(args) == 0
    again = capsys.readouterr().out
    assert again.count("skipped (done before") == 6
    # a folder of one kind of demo refuses another
    assert main(["demo", "--out", str(out), "--scale", "tiny"]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "holds a full demo" in line


@pytest.mark.parametrize("where", ["under_a_file", "a_file"])
def test_unwritable_out_is_one_line_and_exit_2(tmp_path, capsys, where):
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder")
    out = blocker / "demo" if where == "under_a_file" else blocker
    assert main(["demo", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    line = _one_error_line(captured.err)
    assert str(blocker) in line
    assert captured.out == ""  # no stage started
    assert blocker.read_text() == "not a folder"


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root writes into read-only folders: cannot test a refusal")
def test_read_only_out_is_refused_before_any_work(tmp_path):
    from humanise.demo import check_out

    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        with pytest.raises(UserError, match="cannot write"):
            check_out(folder / "demo")
    finally:
        folder.chmod(0o755)


def test_a_folder_that_refuses_writes_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    """A read-only folder as root sees it: the write test fails (here simulated)."""
    import humanise.demo

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(humanise.demo.tempfile, "mkstemp", refuse)
    args = ["demo", "--out", str(tmp_path / "demo"), "--full"]  # --full: no checkpoint read
    assert main(args) == 2
    captured = capsys.readouterr()
    line = _one_error_line(captured.err)
    assert "cannot write into this folder (Permission denied)" in line and captured.out == ""


@needs_shipped
def test_generate_without_checkpoint_uses_the_shipped_one(tmp_path, capsys):
    from humanise.motion import load_motions

    out = tmp_path / "sit.npz"
    assert main(["generate", "--scene", "procedural:14", "--text", "sit on the chair",
                 "-k", "2", "--frames", "20", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["checkpoint"] == str(shipped.FOLDER)
    assert len(load_motions(out)) == 2


def test_shipped_path_error_when_absent(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(shipped, "FOLDER", tmp_path / "none")
    assert not shipped.available()
    with pytest.raises(UserError) as error:
        shipped.path()
    assert str(error.value) == "no shipped checkpoint in this install: pass --checkpoint RUN"
    partial = tmp_path / "partial"  # a folder without all four files is no checkpoint
    partial.mkdir()
    (partial / "model.json").write_text("{}")
    monkeypatch.setattr(shipped, "FOLDER", partial)
    assert shipped.missing_files() == ["model.safetensors", "recognizer.safetensors",
                                       "recognizer.json"]
    with pytest.raises(UserError, match="no shipped checkpoint"):
        shipped.path()
    # the commands that default to it say so in one line, before any work
    assert main(["generate", "--scene", "procedural:14", "--text", "sit on the bed",
                 "--out", str(tmp_path / "g.npz")]) == 2
    assert "pass --checkpoint RUN" in _one_error_line(capsys.readouterr().err)
    assert main(["demo", "--out", str(tmp_path / "demo")]) == 2
    assert "no shipped checkpoint" in _one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "demo").exists() and not (tmp_path / "g.npz").exists()


@needs_shipped
def test_half_precision_weights_load_as_float32(tmp_path, monkeypatch):
    import torch
    from safetensors.torch import load_file, save_file

    from humanise.data.format import checksum
    from humanise.eval.recognizer import Recognizer
    from humanise.model.generator import Generator

    half = tmp_path / "half"
    half.mkdir()
    for stem in ("model", "recognizer"):
        tensors = load_file(str(shipped.FOLDER / f"{stem}.safetensors"))
        save_file({k: v.half() if v.is_floating_point() else v for k, v in tensors.items()},
                  str(half / f"{stem}.safetensors"))
        meta = json.loads((shipped.FOLDER / f"{stem}.json").read_text())
        meta["weights_crc32"] = checksum(half / f"{stem}.safetensors")
        (half / f"{stem}.json").write_text(json.dumps(meta))
    monkeypatch.setattr(shipped, "FOLDER", half)
    generator = Generator.from_checkpoint(shipped.path())
    floats = {p.dtype for p in generator.model.parameters()}
    floats |= {b.dtype for b in generator.model.buffers() if b.is_floating_point()}
    assert floats == {torch.float32}
    recognizer = Recognizer.load(shipped.path())
    assert {p.dtype for p in recognizer.net.state_dict().values()} == {torch.float32}


def test_sentences_name_objects_the_room_has():
    from humanise.demo import sentences_for

    living_room = ["bookshelf", "cabinet", "cabinet", "curtain", "floor", "sofa", "stool",
                   "table", "wall"]
    assert [s.text for s in sentences_for(living_room, 5)] == [
        "sit on the sofa", "walk to the bookshelf", "lie down on the sofa",
        "stand up from the stool", "place something on the table"]
    assert [s.action for s in sentences_for(["floor", "chair"], 4)] == ["sit", "stand_up"]
    assert sentences_for(["floor", "wall"], 4) == []
    assert len(sentences_for(living_room, 2)) == 2
    assert sentences_for(["sofa"], 1)[0].slug == "sit_on_the_sofa"


def test_living_room_is_found_from_the_environment(tmp_path, monkeypatch):
    from humanise.demo import LIVING_ROOM_ENV, find_living_room

    glb = tmp_path / "room.glb"
    monkeypatch.setenv(LIVING_ROOM_ENV, str(glb))
    assert find_living_room() is None  # named but absent: skipped
    shutil.copyfile(__file__, glb)
    assert find_living_room() == glb
