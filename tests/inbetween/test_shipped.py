"""The in-betweening nets shipped in the package: they load, are small, and their motion
for a fixed request matches a recorded fingerprint (a code change that silently breaks
them fails here). After replacing them on purpose:
``PYTHONPATH=. python tests/inbetween/test_shipped.py``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

FINGERPRINT = Path(__file__).with_name("shipped_fingerprint.json")
FRAMES = (0, 15, 30, 44)


def fingerprint() -> dict:
    from humanise import body
    from humanise.inbetween import Inbetweener
    from humanise.model.continuation import StartState
    from tests.inbetween.standing_scenes import body_at, standing_room

    model = body.load("anny")
    start = StartState.from_motions([body_at(model, -2.0, 2.0)], 0)
    end = StartState.from_motions([body_at(model, 1.5, -2.0)], 0)
    result = Inbetweener.from_checkpoint().inbetween(standing_room(), start, end, frames=45,
                                                     k=2, seed=7)
    return {"trans": [np.round(m.trans[list(FRAMES)], 4).tolist() for m in result.motions],
            "global_orient": [np.round(m.global_orient[22], 4).tolist()
                              for m in result.motions]}


def _skip_without_shipped():
    from humanise.inbetween import shipped

    if not shipped.available():
        pytest.skip(f"no shipped in-betweening nets in this checkout ({shipped.FOLDER})")


def test_the_shipped_nets_generate_their_fingerprint():
    _skip_without_shipped()
    recorded = json.loads(FINGERPRINT.read_text())
    got = fingerprint()
    for key in ("trans", "global_orient"):
        np.testing.assert_allclose(got[key], recorded[key], atol=2e-3, err_msg=key)


def test_the_shipped_weights_are_small_and_in_half_precision():
    from humanise.inbetween import shipped
    from humanise.model import shipped as main_model

    _skip_without_shipped()
    meta = json.loads((shipped.FOLDER / "model.json").read_text())
    assert meta["shipped"]["dtype"] == "float16" and meta["kind"] == "inbetween"
    size = sum(f.stat().st_size for f in shipped.FOLDER.iterdir())
    assert size < 4 * 2**20
    if main_model.available():  # every shipped weight together: at most 25 MB
        size += sum(f.stat().st_size for f in main_model.path().iterdir())
        assert size <= 25 * 2**20


if __name__ == "__main__":
    FINGERPRINT.write_text(json.dumps(fingerprint(), indent=1) + "\n")
    print(f"wrote {FINGERPRINT}")
