"""Body regions found from the rest pose: feet, seat and back, on any backend."""

from __future__ import annotations

import numpy as np

from humanise.body.regions import regions
from humanise.body.skeleton import joint_index


def test_regions_lie_where_their_names_say(any_model):
    reg = regions(any_model, "proxy")
    v = reg.rest_vertices
    joints = any_model.rest_joints()[0].detach().double().numpy()
    assert reg.left_foot.any() and reg.right_foot.any()
    assert not (reg.left_foot & reg.right_foot).any()
    # the soles are the lowest points of the body, left foot on the left (+x)
    assert v[reg.feet, 2].min() == v[:, 2].min()
    assert v[reg.left_foot, 0].min() > 0 > v[reg.right_foot, 0].max()
    assert v[reg.feet, 2].max() < joints[joint_index("left_knee"), 2]
    # the seat is behind the hips and below the spine; the back behind the spine
    hip = joints[joint_index("left_hip")]
    assert reg.seat.any() and (v[reg.seat, 1] > hip[1]).all()
    assert v[reg.seat, 2].max() < joints[joint_index("spine1"), 2]
    if reg.back.any():
        assert (v[reg.back, 1] > joints[joint_index("spine3"), 1]).all()
    assert regions(any_model, "proxy") is reg  # cached


def test_anny_regions_are_sizeable(anny_model):
    reg = regions(anny_model, "proxy")
    assert reg.left_foot.sum() > 20 and reg.seat.sum() > 20 and reg.back.sum() > 20
    # a region of the full mesh covers the same body part
    full = regions(anny_model, "full")
    assert np.isclose(full.rest_vertices[full.seat, 2].mean(),
                      reg.rest_vertices[reg.seat, 2].mean(), atol=0.03)
