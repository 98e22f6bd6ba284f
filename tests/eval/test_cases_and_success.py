"""Cases, success rates, penetration depth and per-action summaries, on closed-form cases
and on the ground truth of a synthesised dataset (which passes the synthesis' own tests,
so it must succeed, and a copy moved away must not)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from humanise.errors import UserError
from humanise.eval.cases import EvalCase, file_cases, split_cases
from humanise.eval.metrics import GoalTarget
from humanise.eval.runner import Bodies, summarise
from humanise.eval.success import SuccessTest
from humanise.motion import measures

ACTIONS = ("walk", "sit", "stand_up", "lie_down")  # the tiny dataset's


@pytest.fixture(scope="module")
def bodies() -> Bodies:
    return Bodies()


@pytest.fixture(scope="module")
def data_cases(tiny_dataset) -> list[EvalCase]:
    cases = []
    for split in ("train", "val", "test"):
        try:
            cases += split_cases(tiny_dataset, split, ACTIONS, max_frames=120)
        except UserError:
            pass
    return cases


def _judge(case: EvalCase, bodies: Bodies, shift: tuple[float, float, float] = (0, 0, 0)):
    assert case.truth is not None
    motion = dataclasses.replace(case.truth, trans=case.truth.trans + np.asarray(shift))
    _, joints = bodies.markers_and_joints([motion])
    mesh = bodies.meshes([motion], case.anchor_frame)
    ok = SuccessTest(case, bodies.feet)(joints[0], motion.global_orient, case.anchor_frame,
                                        mesh[0], bodies.faces, bodies.around)
    goal = GoalTarget(case.scene.points[np.isin(case.scene.instance_ids, case.target_group)])
    return ok, float(goal.distances(mesh, bodies.faces)[0])


def test_ground_truth_succeeds_and_a_moved_copy_fails(data_cases, bodies):
    actions = {c.action for c in data_cases}
    assert actions == set(ACTIONS)
    for case in data_cases[::3]:
        ok, goal = _judge(case, bodies)
        assert ok, (case.case_id, case.text)
        if case.action != "walk":  # resting on the target: touching it (5 cm tolerance)
            assert goal <= 0.05, (case.case_id, goal)
        assert not _judge(case, bodies, (0.0, 0.0, 0.6))[0]  # floating above it
        if case.action == "walk":  # standing in the middle of it: not beside it
            _, joints = bodies.markers_and_joints([case.truth])
            into = case.target.center[:2] - joints[0, case.anchor_frame, 0, :2]
            assert not _judge(case, bodies, (*into, 0.0))[0]
        far_ok, far_goal = _judge(case, bodies, (20.0, 0.0, 0.0))  # 20 m away
        assert not far_ok
        extent = np.linalg.norm(case.target.size) / 2 + 1.0  # the object's and the body's
        assert 20.0 - extent - goal < far_goal <= 20.0 + goal + 1e-9


def test_a_case_draws_the_same_seed_whatever_else_is_evaluated(data_cases):
    seeds = {c.case_id: c.seed(7) for c in data_cases}
    assert {c.case_id: c.seed(7) for c in reversed(data_cases)} == seeds
    assert len(set(seeds.values())) == len(seeds)
    assert data_cases[0].seed(7) != data_cases[0].seed(8)


def test_limit_spreads_over_the_split(tiny_dataset):
    everything = split_cases(tiny_dataset, "train", ACTIONS, max_frames=120)
    three = split_cases(tiny_dataset, "train", ACTIONS, max_frames=120, limit=3)
    ids = [c.case_id for c in everything]
    assert [c.case_id for c in three] == [ids[0], ids[round((len(ids) - 1) / 2)], ids[-1]]


def test_summaries_do_not_depend_on_case_order(data_cases):
    rng = np.random.default_rng(0)
    per_case = {c.case_id: {"goal_distance_m": float(rng.uniform()),
                            "success": float(rng.integers(0, 2))} for c in data_cases}
    features = {c.case_id: rng.normal(size=(3, 4)) for c in data_cases}
    forward = summarise(data_cases, per_case, features)
    backward = summarise(list(reversed(data_cases)), per_case, features)
    for action in forward["per_action"]:
        for key, value in forward["per_action"][action].items():
            assert backward["per_action"][action][key] == pytest.approx(value)
    assert forward["overall"]["goal_distance_m"] == pytest.approx(
        np.mean([v["goal_distance_m"] for v in per_case.values()]))
    walk = [per_case[c.case_id]["success"] for c in data_cases if c.action == "walk"]
    assert forward["per_action"]["walk"]["success"] == pytest.approx(np.mean(walk))


def test_a_body_inside_a_box_penetrates_by_the_known_depth():
    body = trimesh.creation.box(extents=(1.0, 1.0, 1.0)).subdivide().subdivide()
    vertices, faces = np.asarray(body.vertices), np.asarray(body.faces)
    # a slab of object points 4 cm behind the +x face, and points outside the body
    yz = np.stack(np.meshgrid(np.linspace(-0.3, 0.3, 7), np.linspace(-0.3, 0.3, 7)), -1)
    slab = np.column_stack([np.full(49, 0.46), yz.reshape(-1, 2)])
    outside = slab + [0.2, 0.0, 0.0]
    points = np.concatenate([slab, outside])
    inside = measures.points_inside(vertices, faces, points, cKDTree(points))
    assert sorted(inside.index) == list(range(49))
    np.testing.assert_allclose(inside.depth, 0.04, atol=1e-9)
    assert measures.deepest([inside]) == pytest.approx(0.04)
    assert measures.penetration_rate([inside]) == 1.0  # deeper than 2 cm
    counted = np.zeros(len(points), bool)
    counted[49:] = True  # only the outside points count: no penetration
    assert measures.penetration_rate([inside], counted) == 0.0


def test_points_inside_a_real_body_are_those_trimesh_finds(anny_model):
    """The box and vertex-range pruning keeps every scene point inside the body and at
    most 15 cm from its surface: the points trimesh's ray test puts inside, at the signed
    distance's depth."""
    import torch

    from humanise.geometry.triangles import signed_distance

    as_t = lambda x: torch.as_tensor(x, dtype=anny_model.dtype)  # noqa: E731
    pose = np.random.default_rng(2).normal(0.0, 0.2, (1, 21, 3))
    vertices = anny_model.forward(as_t(np.array([[0.0, 0.0, 0.9]])), as_t(np.zeros((1, 3))),
                                  as_t(pose), anny_model.default_betas(1),
                                  lod="proxy").vertices[0].double().numpy()
    faces = anny_model.proxy_faces
    lo, hi = vertices.min(0), vertices.max(0)
    points = np.random.default_rng(3).uniform(lo - 0.3, hi + 0.3, (20000, 3))
    inside = measures.points_inside(vertices, faces, points, cKDTree(points))
    depth = np.abs(signed_distance(points, vertices, faces))
    enclosed = trimesh.Trimesh(vertices, faces, process=False).contains(points)
    expected = np.flatnonzero(enclosed & (depth < measures.INSIDE_RANGE))
    assert len(expected) > 100
    assert sorted(inside.index) == expected.tolist()
    np.testing.assert_allclose(inside.depth[np.argsort(inside.index)], depth[expected])


def _write_cases(path, cases, **extra):
    path.write_text(json.dumps({"format": "humanise.eval_cases", "version": 1,
                                "cases": cases, **extra}))
    return path


def test_cases_file_finds_its_targets(tmp_path, data_cases):
    scene = data_cases[0].scene
    label = data_cases[0].target.label
    same = [o for o in scene.objects if o.label == label]
    entry = {"text": f"sit on the {label}", "action": "sit", "target": label}
    if len(same) > 1:
        entry["target_id"] = same[0].id
    cases = file_cases(_write_cases(tmp_path / "c.json", [entry], frames=45), scene)
    assert len(cases) == 1 and cases[0].target.id == same[0].id
    assert cases[0].frames == 45 and cases[0].truth is None and cases[0].anchor_frame == 44


@pytest.mark.parametrize("entry, message", [
    ({"text": "sit on the moon", "action": "sit", "target": "moon"}, "has no 'moon'"),
    ({"text": "fly to the sofa", "action": "fly", "target": "sofa"}, "unknown action"),
    ({"text": "sit", "action": "sit"}, "needs text, action and target"),
    ({"text": "walk to the wall", "action": "walk", "target": "wall", "frames": 1},
     "frames 1"),
])
def test_bad_cases_are_refused_in_one_line(tmp_path, data_cases, entry, message):
    path = _write_cases(tmp_path / "c.json", [entry])
    with pytest.raises(UserError, match=message) as err:
        file_cases(path, data_cases[0].scene)
    assert "\n" not in str(err.value)


def test_a_label_shared_by_several_objects_needs_an_id(tmp_path, data_cases):
    scene = data_cases[0].scene
    labels = [o.label for o in scene.objects]
    shared = next((lab for lab in labels if labels.count(lab) > 1), None)
    if shared is None:
        pytest.skip("this procedural room has no two objects of one label")
    path = _write_cases(tmp_path / "c.json", [{"text": "x", "action": "walk",
                                               "target": shared}])
    with pytest.raises(UserError, match="add \"target_id\""):
        file_cases(path, scene)


def test_not_a_cases_file(tmp_path, data_cases):
    path = tmp_path / "c.json"
    path.write_text('{"format": "something else"}')
    with pytest.raises(UserError, match="not a cases file"):
        file_cases(path, data_cases[0].scene)
    path.write_text("{")
    with pytest.raises(UserError, match="unreadable"):
        file_cases(path, data_cases[0].scene)


def test_the_living_room_cases_name_its_objects(realdata):
    from pathlib import Path

    from humanise.scene import load

    scene = load(realdata / "living_room" / "living_room.glb")
    cases = file_cases(Path(__file__).parents[2] / "benchmarks/cases/living_room.json", scene)
    assert len(cases) >= 10
    assert {c.action for c in cases} == set(ACTIONS)
    assert {c.target.label for c in cases} >= {"sofa", "table", "stool", "bookshelf"}


def test_the_living_room_app_c_cases_name_objects_their_actions_suit(realdata):
    from pathlib import Path

    from humanise.scene import load
    from humanise.synth.actions import spec

    scene = load(realdata / "living_room" / "living_room.glb")
    cases = file_cases(Path(__file__).parents[2] / "benchmarks/cases/living_room_app_c.json",
                       scene)
    assert {c.action for c in cases} == {"jump_up", "turn_to", "open", "place"}
    assert all(spec(c.action).usable(c.target) for c in cases)
    opened = {c.target.id for c in cases if c.action == "open"}
    assert opened == {o.id for o in scene.objects_of("cabinet")}  # both cabinets


def test_the_living_room_step_cases_pair_every_step_with_itself_alone(realdata):
    from pathlib import Path

    from humanise.scene import load
    from humanise.synth.actions import spec

    scene = load(realdata / "living_room" / "living_room.glb")
    cases = file_cases(Path(__file__).parents[2] / "benchmarks/cases/living_room_steps.json",
                       scene)
    steps = [c for c in cases if c.chain is not None]
    alone = {(c.text, c.action, c.target.id) for c in cases if c.chain is None}
    assert len({c.chain.chain_id for c in steps}) == 6
    assert {(c.text, c.action, c.target.id) for c in steps} == alone
    assert all(spec(c.action).usable(c.target) for c in cases)
    assert all(c.seed(0) == steps[0].seed(0) for c in steps[:2])  # one draw per instruction


@pytest.mark.parametrize("past_edge, outside", [(-0.3, False), (0.0, False), (0.03, False),
                                                 (0.06, True), (0.4, True)])
def test_a_body_beside_its_target_keeps_its_pelvis_out_of_the_footprint(past_edge, outside):
    """The pelvis ``past_edge`` metres in front of a table (negative: inside it); 5 cm
    out is the least (``CLEAR_OF_FOOTPRINT``)."""
    from humanise.scene.rooms import furniture as kit
    from humanise.synth.actions.success import Judged, SuccessScene
    from tests.synth.scenes import room

    scene = room([(kit.table(np.random.default_rng(0)), (0.0, 1.0), 0.0)])
    table = scene.objects[-1]
    judge = SuccessScene(scene, table, [table.id], 0.0, feet=np.zeros(0, dtype=bool))
    joints = np.zeros((1, 22, 3))
    joints[0, 0] = (0.0, table.center[1] - table.size[1] / 2 - past_edge, 0.9)
    sample = Judged(joints, np.zeros((1, 3)), 0, np.zeros((0, 3)), np.zeros((0, 3), int),
                    np.zeros(0))
    assert judge.outside(sample) is outside
