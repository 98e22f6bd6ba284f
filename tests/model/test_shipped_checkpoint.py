"""The checkpoint shipped in the package: it loads, and its generations for a fixed seed
match a recorded fingerprint, so a code change that silently breaks the shipped model
fails here. After replacing the checkpoint on purpose, record a new fingerprint:
``python tests/model/test_shipped_checkpoint.py``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

FINGERPRINT = Path(__file__).with_name("shipped_fingerprint.json")
CASE = {"scene": "procedural:1007", "text": "sit on the bed", "k": 3, "frames": 40, "seed": 11}
FRAMES = (0, 20, 39)


def fingerprint() -> dict:
    from humanise.model import shipped
    from humanise.model.generator import Generator
    from humanise.scene.specs import load_scene_spec

    generator = Generator.from_checkpoint(shipped.path())
    result = generator.generate(load_scene_spec(CASE["scene"]), CASE["text"], k=CASE["k"],
                                frames=CASE["frames"], seed=CASE["seed"])
    return {**CASE, "action": result.action,
            "target_centre": np.round(result.target_centre, 4).tolist(),
            "trans": [np.round(m.trans[list(FRAMES)], 4).tolist() for m in result.motions],
            "global_orient": [np.round(m.global_orient[-1], 4).tolist()
                              for m in result.motions]}


def test_the_shipped_checkpoint_generates_its_fingerprint():
    from humanise.model import shipped

    if not shipped.available():
        pytest.skip(f"no shipped checkpoint in this checkout ({shipped.FOLDER})")
    recorded = json.loads(FINGERPRINT.read_text())
    got = fingerprint()
    assert got["action"] == recorded["action"]
    for key in ("target_centre", "trans", "global_orient"):
        np.testing.assert_allclose(got[key], recorded[key], atol=2e-3, err_msg=key)


def test_the_shipped_checkpoint_is_small_and_in_half_precision():
    from humanise.model import shipped

    if not shipped.available():
        pytest.skip(f"no shipped checkpoint in this checkout ({shipped.FOLDER})")
    folder = shipped.path()
    assert sum(f.stat().st_size for f in folder.iterdir()) < 20 * 2**20
    for stem in ("model", "recognizer"):
        meta = json.loads((folder / f"{stem}.json").read_text())
        assert meta["shipped"]["dtype"] == "float16"


if __name__ == "__main__":
    FINGERPRINT.write_text(json.dumps(fingerprint(), indent=1) + "\n")
    print(f"wrote {FINGERPRINT}")
