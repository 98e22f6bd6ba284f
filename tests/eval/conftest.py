"""Fixtures of the evaluation tests."""

from __future__ import annotations

import shutil

import pytest

from humanise.cli.main import main


@pytest.fixture(scope="session")
def scored_run(tiny_run, tiny_dataset, tmp_path_factory):
    """A copy of the tiny run with an action recogniser beside its weights."""
    run = tmp_path_factory.mktemp("scored") / "run"
    shutil.copytree(tiny_run, run)
    assert main(["train-recognizer", "--data", str(tiny_dataset), "--out", str(run),
                 "--epochs", "2", "--no-progress"]) == 0
    return run
