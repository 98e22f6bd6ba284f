"""Bad options and unwritable outputs for every command, and output into a closed pipe.

Every numeric option has a type and a range: a value outside it exits 2 with one line
naming the option before any work starts. Every writing command checks its output path
first (an empty one, a folder for a file, a path under a file, a wrong suffix), and a
write that still fails (a folder we may not write into) is one line too.
"""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from humanise.cli.main import main
from tests.robustness.harness import Case, check_all
from tests.robustness.mutate import all_bytes, npz_bytes

BAD_NUMBERS = ("nan", "inf", "-inf", "abc", "", "1e309")


def _option_cases(bases, out: Path) -> list[tuple[list[str], str, tuple[str, ...]]]:
    """(command line before the option, option, values outside its type or range)."""
    scene, motion, bvh = str(bases.scene), str(bases.motion), str(bases.bvh)
    render = ["render", "--scene", scene, "--motion", motion, "--out", str(out / "r.png")]
    return [
        (["scene", "make", "--out", str(out / "s.npz")], "--seed", ("-1", "1.5", "abc", "")),
        (["scene", "make", "--seed", "0", "--out", str(out / "s.npz")], "--points-per-m2",
         BAD_NUMBERS + ("0", "-1", "1e6")),
        (["motion", "make", "--action", "walk", "--out", str(out / "m.npz")], "--seed",
         ("-1", "abc")),
        (["motion", "make", "--out", str(out / "lib")], "--library",
         ("0", "-3", "abc", str(10**9))),
        (["motion", "make", "--action", "sit", "--out", str(out / "m.npz")], "--style",
         ("seat_height_m=nan", "seat_height_m=inf", "no_equals_sign")),
        (["motion", "import", bvh, "--out", str(out / "m.npz")], "--scale",
         BAD_NUMBERS + ("0", "-1", "1e9")),
        (["motion", "info", motion], "--sample-index", ("-1", "abc", "1.5")),
        (render, "--fps", BAD_NUMBERS + ("0", "-1", "1e6")),
        (render, "--strip", ("0", "-1", str(10**6), "abc")),
        (render, "--sample-index", ("-1", "abc")),
        (render, "--frame", ("abc", "1.5", "99999", "-99999")),
        (render, "--size", ("0x0", "1e6x1", "abcx", "99999x99999", "-640x480", "640")),
        (["render", "--motion", motion, "--out", str(out / "r.png")], "--scene",
         ("procedural:-1", "procedural:abc", "procedural:", "")),
        (["view"], "--port", ("99999", "0", "-1", "abc", "65536", "1e3")),
        (["view"], "--scene", ("procedural:-1", "")),
    ]


def test_bad_option_values(bases, tmp_path, capsys):
    out = tmp_path / "out"
    cases = [Case("options", f"{option} {value!r}", [*argv, option, value], option,
                  must_reject=True, outputs=out)
             for argv, option, values in _option_cases(bases, out) for value in values]
    missing, a_file = tmp_path / "no_dataset", bases.scene
    cases += [Case("options", f"data report {what}", ["data", "report", str(path)], str(path),
                   must_reject=True) for what, path in (("missing", missing), ("a file", a_file))]
    check_all(cases, capsys)


def _writing_commands(bases, out: str) -> list[tuple[str, list[str], str]]:
    """(name, command line writing to ``out``, kind of output: file suffix or "folder")."""
    return [
        ("scene make", ["scene", "make", "--seed", "0", "--points-per-m2", "10", "--out", out],
         ".npz"),
        ("scene export npz", ["scene", "export", str(bases.scene), "--format", "npz", "--out",
                              out], ".npz"),
        ("scene export scannet", ["scene", "export", str(bases.scene), "--format", "scannet",
                                  "--out", out], "folder"),
        ("motion make", ["motion", "make", "--action", "walk", "--out", out], ".npz"),
        ("motion make --library", ["motion", "make", "--library", "1", "--action", "walk",
                                   "--out", out], "folder"),
        ("motion import", ["motion", "import", str(bases.bvh), "--out", out], ".npz"),
        ("motion babel", ["motion", "babel", "--labels", str(bases.babel), "--amass",
                          str(bases.amass_root), "--out", out], "folder"),
        ("render", ["render", "--scene", str(bases.scene), "--motion", str(bases.motion),
                    "--size", "32x24", "--out", out], ".png"),
    ]


def _command(bases, name: str, out: str) -> list[str]:
    return next(argv for n, argv, _ in _writing_commands(bases, out) if n == name)


def test_unwritable_outputs(bases, tmp_path, capsys, monkeypatch):
    work = tmp_path / "work"  # the current folder: nothing may land here either
    work.mkdir()
    monkeypatch.chdir(work)
    a_file = tmp_path / "a_file.npz"
    a_file.write_bytes(b"x")
    folder = tmp_path / "a_folder.npz"
    folder.mkdir()
    cases = []
    for name, _, kind in _writing_commands(bases, ""):
        targets = [("an empty --out", "", "--out"),
                   ("a path under a file", str(a_file / "x" / f"out{kind}"), str(a_file))]
        if kind == "folder":
            targets.append(("a file for the folder", str(a_file), str(a_file)))
        else:
            targets += [("a folder for the file", str(folder), str(folder)),
                        ("a wrong suffix", str(tmp_path / "out.txt"), "out.txt")]
        if name not in ("motion make", "motion make --library"):  # a clip takes seconds
            unwritable = "/proc/humanise_robustness" + ("" if kind == "folder" else kind)
            targets.append(("a folder nobody may write into", unwritable, unwritable))
        for what, target, names in targets:
            cases.append(Case("outputs", f"{name}: {what}", _command(bases, name, target),
                              names, must_reject=True, outputs=work))
    check_all(cases, capsys)
    assert not os.path.exists("/proc/humanise_robustness")


def test_read_only_output_folder(bases, tmp_path, capsys, monkeypatch):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    if os.geteuid() == 0:  # root may write anywhere: let the check see what a user would
        access = os.access
        monkeypatch.setattr(os, "access", lambda path, mode: access(path, mode) and (
            Path(path) != locked or not mode & os.W_OK))
    try:
        cases = []
        for name, _, kind in _writing_commands(bases, ""):
            target = str(locked / "out" / ("folder" if kind == "folder" else f"x{kind}"))
            cases.append(Case("outputs", f"{name}: a read-only folder",
                              _command(bases, name, target), str(locked), must_reject=True,
                              outputs=locked))
        check_all(cases, capsys)
    finally:
        locked.chmod(0o700)


def test_attention_weight_mutants(bases, tmp_path, capsys):
    rng = np.random.default_rng(21)
    with np.load(bases.scene) as data:
        count = len(data["points"])
    buffer = io.BytesIO()
    np.save(buffer, np.linspace(0.0, 1.0, count, dtype=np.float32))
    weights = buffer.getvalue()
    huge = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        huge, {"descr": "<f4", "fortran_order": False, "shape": (10**12,)})
    mutants = [*all_bytes(weights, rng, 4, 3), ("header claims 10**12 weights",
                                                 huge.getvalue() + bytes(64)),
               ("an .npz archive", npz_bytes({"w": np.zeros(count)})),
               ("one weight NaN", _npy(np.where(np.arange(count) == 3, np.nan, 1.0))),
               ("weights as text", _npy(np.full(count, "x"))),
               ("one weight short", _npy(np.ones(count - 1)))]
    cases = []
    for k, (what, content) in enumerate(mutants):
        path = tmp_path / f"{k:03d}_weights.npy"
        path.write_bytes(content)
        out = tmp_path / f"out{k}"
        cases.append(Case("attention npy", what,
                          ["render", "--scene", str(bases.scene), "--motion", str(bases.motion),
                           "--size", "32x24", "--out", str(out / "frame.png"), "--attention",
                           str(path)], str(path),
                          must_reject=what.startswith(("truncated", "header", "an .npz", "one",
                                                       "weights")), outputs=out))
    check_all(cases, capsys)


def _npy(value: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, value)
    return buffer.getvalue()


class _ClosedPipe(io.StringIO):
    """A stdout whose reader has gone away (``humanise ... | head``)."""

    def write(self, text: str) -> int:
        raise BrokenPipeError(32, "Broken pipe")

    def flush(self) -> None:
        raise BrokenPipeError(32, "Broken pipe")


def test_a_closed_pipe_ends_quietly_in_process(bases, capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdout", _ClosedPipe())
    status = main(["scene", "info", str(bases.scene)])
    monkeypatch.undo()
    assert status == 1
    assert capsys.readouterr().err == ""


def test_a_closed_pipe_ends_quietly(bases):
    """The real thing: the reader closes the pipe before the command prints."""
    process = subprocess.Popen([sys.executable, "-m", "humanise", "scene", "info",
                                str(bases.scene), "--json"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, env={**os.environ, "HF_HUB_OFFLINE": "1"})
    assert process.stdout is not None and process.stderr is not None
    process.stdout.close()
    err = process.stderr.read().decode()
    assert process.wait(timeout=120) == 1
    assert "Traceback" not in err and "BrokenPipeError" not in err and err == "", err
