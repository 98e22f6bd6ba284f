"""``humanise scene`` end to end."""

from __future__ import annotations

import json

import numpy as np

from humanise.scene import load
from tests.cli.test_cli import run


def test_make_then_info(tmp_path):
    out = tmp_path / "room.npz"
    result = run("scene", "make", "--seed", "5", "--room-type", "office", "--out", str(out))
    assert result.returncode == 0, result.stderr
    info = run("scene", "info", str(out), "--json")
    assert info.returncode == 0, info.stderr
    summary = json.loads(info.stdout)
    scene = load(out)
    assert summary["num_points"] == scene.num_points
    assert abs(summary["floor_z"]) < 1e-6
    assert summary["bounds"][0][2] >= -1e-6 and summary["bounds"][1][2] > 2.4
    assert [o["id"] for o in summary["objects"]] == [o.id for o in scene.objects]
    assert {"id", "label", "nyu40", "center", "size", "yaw"} <= set(summary["objects"][0])
    assert sum(o["label"] == "desk" for o in summary["objects"]) >= 1


def test_make_is_deterministic(tmp_path):
    for name in ("a", "b"):
        assert run("scene", "make", "--seed", "9", "--out", str(tmp_path / f"{name}.npz")
                   ).returncode == 0
    a, b = load(tmp_path / "a.npz"), load(tmp_path / "b.npz")
    assert np.array_equal(a.points, b.points) and np.array_equal(a.colors, b.colors)


def test_missing_and_malformed_inputs_exit_2(tmp_path):
    result = run("scene", "info", str(tmp_path / "nope.npz"))
    assert result.returncode == 2 and "not found" in result.stderr
    assert "Traceback" not in result.stderr
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"garbage")
    result = run("scene", "info", str(bad), "--json")
    assert result.returncode == 2 and str(bad) in result.stderr and result.stdout == ""
    result = run("scene", "make", "--seed", "1", "--room-type", "kitchen", "--out",
                 str(tmp_path / "k.npz"))
    assert result.returncode == 2 and not (tmp_path / "k.npz").exists()
