"""A kill between a checkpoint's two files (kill -9 in the middle of a save) leaves the last
good checkpoint loadable: the writer process really dies there (an environment hook makes
it exit abruptly after the tensors, before the JSON)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import torch

from humanise.data import checkpoint
from humanise.errors import UserError

SAVE = """
import sys, torch
from pathlib import Path
from humanise.data import checkpoint
checkpoint.save(Path(sys.argv[1]), {"w": torch.full((3,), float(sys.argv[2]))},
                {"kind": "resume", "step": int(sys.argv[2])})
"""


def _save_in_a_process(stem, value: int, crash: bool) -> int:
    env = {**os.environ}
    if crash:
        env[checkpoint.CRASH_ENV] = "1"
    else:
        env.pop(checkpoint.CRASH_ENV, None)
    return subprocess.run([sys.executable, "-c", SAVE, str(stem), str(value)], env=env,
                          timeout=120).returncode


def test_a_save_killed_between_its_files_leaves_the_previous_one_loadable(tmp_path, caplog):
    stem = tmp_path / "last"
    assert _save_in_a_process(stem, 1, crash=False) == 0
    assert _save_in_a_process(stem, 2, crash=False) == 0
    assert _save_in_a_process(stem, 3, crash=True) == 3  # died after the tensors
    tensors, meta = checkpoint.load(stem, kind="resume")
    assert meta["step"] == 2 and torch.equal(tensors["w"], torch.full((3,), 2.0))
    assert "interrupted save" in caplog.text
    assert _save_in_a_process(stem, 4, crash=False) == 0  # the next save mends the pair
    _, meta = checkpoint.load(stem)
    assert meta["step"] == 4


def test_a_first_save_killed_between_its_files_is_no_checkpoint(tmp_path):
    stem = tmp_path / "model"
    assert _save_in_a_process(stem, 1, crash=True) == 3
    with pytest.raises(UserError, match="missing JSON"):
        checkpoint.load(stem)


def test_a_training_run_killed_in_a_save_resumes(tiny_dataset, tmp_path):
    run = tmp_path / "run"
    command = [sys.executable, "-m", "humanise.cli.main", "train", "--data", str(tiny_dataset),
               "--preset", "tiny", "--no-progress", "--set", "data.checkpoint_every=1",
               "--out", str(run)]
    env = {k: v for k, v in os.environ.items() if k != checkpoint.CRASH_ENV}
    assert subprocess.run([*command, "--max-steps", "2"], env=env, timeout=600,
                          capture_output=True).returncode == 0
    killed = subprocess.run([*command, "--resume"], env={**env, checkpoint.CRASH_ENV: "1"},
                            timeout=600, capture_output=True)
    assert killed.returncode == 3
    _, meta = checkpoint.load(run / "last", kind="resume")  # the last good one
    assert meta["state"]["step"] == 2
