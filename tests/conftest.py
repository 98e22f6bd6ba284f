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
