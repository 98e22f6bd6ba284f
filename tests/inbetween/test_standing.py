"""The start/end check on a closed-form room: inside a bed or a cabinet, off the floor,
refused; beside them, under a table top and lying on the bed, passed."""

from __future__ import annotations

import pytest
import torch

from humanise.inbetween.standing import StandingPlace
from tests.inbetween.standing_scenes import body_at, standing_room


@pytest.fixture(scope="module")
def place():
    return StandingPlace(standing_room())


def joints(model, motion):
    with torch.no_grad():
        out = model.forward(*(torch.as_tensor(getattr(motion, n), dtype=model.dtype)
                              for n in ("trans", "global_orient", "body_pose")),
                            torch.as_tensor(motion.betas[None], dtype=model.dtype),
                            lod="markers")
    return out.joints[0].double().numpy()


@pytest.mark.parametrize("where, expected", [
    ((0.0, 0.0), "feet are inside the bed"),
    ((-3.0, 0.0), "inside the cabinet"),
    ((20.0, 0.0), "outside the room"),
    ((1.0, 0.0), None),  # beside the bed, 40 cm from its side
    ((3.0, 0.0), None),  # under the table's top: feet may be under a table
    ((-2.0, 2.0), None),  # on the bare floor
])
def test_standing_bodies(anny_model, place, where, expected):
    problem = place.problem(joints(anny_model, body_at(anny_model, *where)))
    if expected is None:
        assert problem is None
    else:
        assert problem is not None and expected in problem


def test_a_body_lying_on_the_bed_stands_there(anny_model, place):
    body = joints(anny_model, body_at(anny_model, 0.0, 0.0, lying_on=0.45))
    assert body[15, 2] - body[0, 2] < 0.2  # the head is level with the pelvis: lying
    assert body[:, 2].min() > 0.4  # on the bed, not in it
    assert place.problem(body) is None
