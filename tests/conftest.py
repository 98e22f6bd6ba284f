"""Shared test set-up: offline, seeded, with the real data in ../shared/realdata when present."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("HF_HUB_OFFLINE", "1")

REPO_ROOT = Path(__file__).resolve().parents[1]
REALDATA = REPO_ROOT.parent / "shared" / "realdata"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


@pytest.fixture
def realdata() -> Path:
    if not REALDATA.is_dir():
        pytest.skip(f"real test data not found at {REALDATA} (a checkout without ../shared)")
    return REALDATA


@pytest.fixture(scope="session")
def anny_model():
    """The default body model, loaded once per test session (its cache is built on first use)."""
    from humanise import body

    return body.load("anny")


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory) -> Path:
    """A small synthesised dataset (4 procedural rooms, 2 fitted clips per action; about
    50 samples over train/val/test, 10 s) for the model, training and generation tests."""
    from humanise.synth.config import SynthConfig
    from humanise.synth.pipeline import synthesize

    out = tmp_path_factory.mktemp("tiny_dataset") / "data"
    synthesize(SynthConfig(scenes="procedural:4", motions="procedural:2", points_per_m2=400.0),
               out, workers=1, progress=False)
    return out


@pytest.fixture(scope="session")
def tiny_run(tiny_dataset, tmp_path_factory) -> Path:
    """A run of the ``tiny`` preset trained for 40 steps on ``tiny_dataset`` by the CLI."""
    from humanise.cli.main import main

    run = tmp_path_factory.mktemp("tiny_run") / "run"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(run), "--preset", "tiny",
                 "--no-progress", "--epochs", "8", "--max-steps", "40"]) == 0
    return run


@pytest.fixture(scope="session")
def continuing_run(tiny_dataset, tmp_path_factory) -> Path:
    """A tiny object-grounded run that continues from a pose (``model.start_state``): the
    start and multi-step tests of generation and evaluation."""
    from humanise.cli.main import main

    run = tmp_path_factory.mktemp("continuing") / "run"
    assert main(["train", "--data", str(tiny_dataset), "--out", str(run), "--preset", "tiny",
                 "--no-progress", "--set", "model.grounded=true", "--set",
                 "model.grounding=objects", "--set", "model.start_state=true",
                 "--max-steps", "8"]) == 0
    return run
