"""The route's avoidance on the closed-form room: a straight line through the bed goes
round it, the ends stay put, a clear route stays as it was."""

from __future__ import annotations

import numpy as np
import pytest

from humanise.inbetween import Inbetweener
from humanise.inbetween.network import InbetweenConfig, InbetweenNet
from humanise.model.continuation import StartState
from tests.inbetween.standing_scenes import body_at, standing_room


@pytest.fixture(scope="module")
def straight():
    """Untrained nets: RouteNet's route is the straight line (their residuals are zero)."""
    return Inbetweener(InbetweenNet(InbetweenConfig()), {})


def route(inbetweener, a, b, avoid):
    model = inbetweener.body
    start = StartState.from_motions([body_at(model, *a)], 0)
    end = StartState.from_motions([body_at(model, *b)], 0)
    result = inbetweener.inbetween(standing_room(), start, end, frames=60, avoid=avoid)
    return result.motions[0].trans, result.meta


def inside_bed(trans, margin=0.0):
    half = 0.6 + margin  # the bed: 1.2 m square at the origin
    return (np.abs(trans[:, 0]) < half) & (np.abs(trans[:, 1]) < half)


def test_a_route_through_the_bed_goes_round_it(straight):
    through, _ = route(straight, (0.05, -2.2), (0.05, 2.2), avoid=False)
    assert inside_bed(through).sum() > 10
    around, meta = route(straight, (0.05, -2.2), (0.05, 2.2), avoid=True)
    assert not inside_bed(around, margin=0.2).any()
    assert np.allclose(around[[0, -1]], through[[0, -1]], atol=1e-5)
    assert np.linalg.norm(np.diff(around, axis=0), axis=-1).max() < 0.15  # no jumps
    assert meta["avoid"]["short_of_clearance_m_after"] < meta["avoid"][
        "short_of_clearance_m_before"]


def test_a_clear_route_stays_nearly_as_it_was(straight):
    plain, _ = route(straight, (-2.0, -2.5), (2.0, -2.5), avoid=False)
    moved, _ = route(straight, (-2.0, -2.5), (2.0, -2.5), avoid=True)
    assert np.abs(moved - plain).max() < 0.05
