"""End-to-end runs of the ``humanise`` command as a user would type it."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from humanise import __version__, body


def run(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "humanise.cli.main", *args], capture_output=True,
                          text=True, env={**os.environ, **(env or {})}, timeout=300)


def test_help_lists_the_commands():
    result = run("--help")
    assert result.returncode == 0
    assert "body" in result.stdout and "HUMANISE_CACHE" in result.stdout


def test_version():
    result = run("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"humanise {__version__}"


def test_body_info_json_matches_the_model(anny_model):
    result = run("body", "info", "--json")
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert info["backend"] == "anny"
    assert info["num_vertices"] == anny_model.num_vertices
    assert info["num_faces"] == len(anny_model.faces)
    assert info["num_joints"] == 22 and info["joint_names"] == list(body.JOINT_NAMES)
    assert info["num_markers"] == len(anny_model.marker_vertex_ids)
    assert info["rest_height_m"] == pytest.approx(body.rest_height(anny_model), abs=1e-3)


def test_smplx_without_model_files_is_one_clear_line(tmp_path):
    result = run("body", "info", "--backend", "smplx", env={"HUMANISE_SMPLX_DIR": str(tmp_path)})
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "SMPLX_NEUTRAL.npz" in lines[0]
    assert "Traceback" not in result.stderr and result.stdout == ""


def test_unknown_option_exits_2():
    result = run("body", "info", "--backend", "nope")
    assert result.returncode == 2 and "invalid choice" in result.stderr
