"""Referring sentences: every relation family on hand-made scenes with known answers, every
sentence over procedural rooms checked by an independent evaluator, templates, Sr3D input."""

from __future__ import annotations

import re
from collections import Counter

import numpy as np
import pytest

from humanise.errors import UserError
from humanise.scene import ROOM_TYPES, procedural
from humanise.scene.labels import LabelMap
from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions import REGISTRY
from humanise.synth.language import (
    Reference,
    describe,
    indefinite,
    is_plural,
    read_sr3d,
    realise,
    relation_candidates,
    sr3d_reference,
    swap_verb,
)
from humanise.synth.relations import SceneRelations, footprint_distances, nameable
from tests.synth import relations_oracle as oracle

ACTION_PHRASES = {name: rules.verbs for name, rules in REGISTRY.items()}
LABELS = LabelMap()


# --- hand-made scenes -----------------------------------------------------------------------

def box(object_id: int, label: str, xy: tuple[float, float], size: tuple[float, float, float],
        yaw: float = 0.0, z: float = 0.0, front: bool = False) -> SceneObject:
    """An object standing at ``z`` with its footprint centred on ``xy``; ``front``: it faces
    its local -y turned by ``yaw``."""
    w, d, h = size
    facing = np.array([np.sin(yaw), -np.cos(yaw), 0.0]) if front else None
    return SceneObject(object_id, label, LABELS.nyu40(label), np.array([*xy, z + h / 2]),
                       np.array(size, dtype=float), yaw, np.zeros(0, np.int64), facing)


def scene(*objects: SceneObject) -> Scene:
    """A Scene whose points are the corners of the boxes."""
    points, ids, placed = [], [], []
    for obj in objects:
        c, s = np.cos(obj.yaw), np.sin(obj.yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        corners = obj.center + (signs * obj.size / 2) @ rot.T
        start = sum(len(p) for p in points)
        points.append(corners)
        ids.append(np.full(8, obj.id))
        placed.append(SceneObject(obj.id, obj.label, obj.nyu40, obj.center, obj.size, obj.yaw,
                                  np.arange(start, start + 8), obj.front))
    all_points = np.concatenate(points).astype(np.float32)
    semantic = np.concatenate([np.full(8, o.nyu40) for o in objects]).astype(np.int16)
    return Scene(all_points, np.full((len(all_points), 3), 128, np.uint8),
                 np.concatenate(ids).astype(np.int32), semantic, placed, scene_id="handmade")


def candidates(sc: Scene, target_id: int) -> set[tuple[str, tuple[int, ...]]]:
    found = set(relation_candidates(sc, target_id))
    for relation, anchors in found:  # the hand-made answers are checked by the oracle too
        assert oracle.check(sc, relation, target_id, anchors) == [], (relation, anchors)
    return found


def relations_of(sc: Scene, target_id: int) -> set[str]:
    return {r for r, _ in candidates(sc, target_id)}


DOOR = (0.9, 0.0, 2.0)  # doors and windows are flat
CHAIR = (0.45, 0.45, 0.9)


# --- horizontal proximity -------------------------------------------------------------------

def test_closest_and_farthest_single_out_by_ratio_and_gap():
    sc = scene(box(1, "door", (0, 0), DOOR), box(2, "chair", (0, 1.2), CHAIR),
               box(3, "chair", (0, 2.7), CHAIR), box(4, "chair", (0, 4.2), CHAIR))
    assert ("closest", (1,)) in candidates(sc, 2)
    assert ("farthest", (1,)) in candidates(sc, 4)
    assert relations_of(sc, 3) & {"closest", "farthest"} == set()


@pytest.mark.parametrize("second", [1.4, 2.6])
def test_closest_rejected_when_not_clearly_closer(second):
    # 1.4: a gap of 0.2 m (< 0.3 m); 2.6 vs 2.2 from a farther first chair: ratio 0.85 (> 0.7)
    first = 1.2 if second == 1.4 else 2.2
    sc = scene(box(1, "door", (0, 0), DOOR), box(2, "chair", (0, first), CHAIR),
               box(3, "chair", (0, second), CHAIR))
    assert "closest" not in relations_of(sc, 2)
    assert "farthest" not in relations_of(sc, 3)


def test_equally_close_chairs_get_no_closest():
    sc = scene(box(1, "door", (0, 0), DOOR), box(2, "chair", (-1.5, 0.5), CHAIR),
               box(3, "chair", (1.5, 0.5), CHAIR))
    assert "closest" not in relations_of(sc, 2) | relations_of(sc, 3)


def test_distances_are_between_footprints_not_centres():
    # the sofa's centre is farther from the lamp than the armchair's, its end much nearer
    sc = scene(box(1, "lamp", (0, 0), (0.3, 0.3, 1.5)),
               box(2, "sofa", (1.35, 0), (2.2, 0.9, 0.8)),
               box(3, "sofa", (-1.3, 0), (0.9, 0.9, 0.8)))
    d = footprint_distances(sc.objects)
    assert d[0, 1] == pytest.approx(0.1) and d[0, 2] == pytest.approx(0.7)
    assert ("closest", (1,)) in candidates(sc, 2)
    assert ("farthest", (1,)) in candidates(sc, 3)


def test_polygon_distance_against_brute_force(rng):
    objects = [box(k + 1, "box", tuple(rng.uniform(-2, 2, 2)),
                   (*rng.uniform(0.1, 1.5, 2), 0.5), float(rng.uniform(-3, 3)))
               for k in range(12)]
    objects.append(box(13, "door", (0.3, -0.2), DOOR, 0.4))  # a flat one
    d = footprint_distances(objects)
    for i, a in enumerate(objects):
        for j, b in enumerate(objects):
            assert d[i, j] == pytest.approx(oracle.distance(a, b), abs=0.01)


def test_anchor_label_must_be_unique():
    sc = scene(box(1, "door", (0, 0), DOOR), box(2, "door", (5, 0), DOOR),
               box(3, "chair", (0, 1.2), CHAIR), box(4, "chair", (0, 3.5), CHAIR))
    assert relations_of(sc, 3) == set()


def test_a_unique_target_is_closest_only_when_near():
    near = scene(box(1, "door", (0, 0), DOOR), box(2, "bed", (0, 1.4), (1.4, 2.0, 0.5)))
    far = scene(box(1, "door", (0, 0), DOOR), box(2, "bed", (0, 2.4), (1.4, 2.0, 0.5)))
    assert ("closest", (1,)) in candidates(near, 2)
    assert "closest" not in relations_of(far, 2)
    texts = {describe(near, 2, "lie_down", np.random.default_rng(s)).text for s in range(60)}
    closest = [t for t in texts if "door" in t]
    assert closest and all(re.search(r" (next to|beside|near) the door$", t) for t in closest)


# --- vertical proximity -----------------------------------------------------------------------

SHELF = (0.8, 0.3, 0.05)


def test_above_and_below_follow_vertical_order_over_overlapping_footprints():
    sc = scene(box(1, "desk", (0, 0), (1.2, 0.6, 0.75)),
               box(2, "desk", (3, 0), (1.2, 0.6, 0.75)),
               box(3, "shelf", (0, 0.1), SHELF, z=1.3),
               box(4, "shelf", (6, 0.1), SHELF, z=1.3))
    assert ("above", (1,)) in candidates(sc, 3)
    assert ("below", (3,)) in candidates(sc, 1)
    assert relations_of(sc, 4) & {"above", "below"} == set()
    assert relations_of(sc, 2) & {"above", "below"} == set()


def test_two_shelves_over_one_desk_are_not_told_apart_by_above():
    sc = scene(box(1, "desk", (0, 0), (1.2, 0.6, 0.75)),
               box(2, "shelf", (-0.2, 0.1), SHELF, z=1.3),
               box(3, "shelf", (0.3, 0.1), SHELF, z=1.8))
    assert "above" not in relations_of(sc, 2) | relations_of(sc, 3)


def test_a_shelf_partly_over_the_desk_still_makes_above_ambiguous():
    # the second shelf overlaps the desk by 0.2 of its area: not "above" (0.3), but within the
    # loose margin (0.1), so "the shelf above the desk" would not single out the first one
    sc = scene(box(1, "desk", (0, 0), (1.2, 0.6, 0.75)),
               box(2, "shelf", (-0.2, 0.1), SHELF, z=1.3),
               box(3, "shelf", (0.84, 0.1), SHELF, z=1.3))
    assert "above" not in relations_of(sc, 2) | relations_of(sc, 3)
    moved = scene(*sc.objects[:2], box(3, "shelf", (1.2, 0.1), SHELF, z=1.3))
    assert ("above", (1,)) in candidates(moved, 2)


def test_above_needs_the_footprints_to_overlap():
    sc = scene(box(1, "desk", (0, 0), (1.2, 0.6, 0.75)),
               box(2, "shelf", (1.5, 0), SHELF, z=1.3), box(3, "shelf", (5, 0), SHELF, z=1.3))
    assert "above" not in relations_of(sc, 2)


# --- support --------------------------------------------------------------------------------

NIGHTSTAND = (0.5, 0.4, 0.55)
LAMP = (0.25, 0.25, 0.45)


def test_on_and_supporting():
    sc = scene(box(1, "nightstand", (0, 0), NIGHTSTAND), box(2, "nightstand", (3, 0), NIGHTSTAND),
               box(3, "lamp", (0, 0), LAMP, z=0.55), box(4, "lamp", (1.5, 1.5), (0.3, 0.3, 1.6)))
    assert ("on", (1,)) in candidates(sc, 3)
    assert ("supporting", (3,)) in candidates(sc, 1)
    assert relations_of(sc, 4) & {"on", "supporting"} == set()
    assert relations_of(sc, 2) & {"on", "supporting"} == set()
    texts = {describe(sc, 1, "walk", np.random.default_rng(s)).text for s in range(80)}
    on_top = {t for t in texts if "lamp" in t}
    assert any(re.search(r"nightstand (with|that has) a lamp on (top|it)", t) for t in on_top)
    lamp_on = {describe(sc, 3, "walk", np.random.default_rng(s)).text for s in range(80)}
    assert any(re.search(r"lamp (that is )?(on|on top of|resting on) a nightstand$", t)
               for t in lamp_on)  # nightstands repeat: "a nightstand"


def test_lamps_on_both_nightstands_are_ambiguous():
    sc = scene(box(1, "nightstand", (0, 0), NIGHTSTAND), box(2, "nightstand", (3, 0), NIGHTSTAND),
               box(3, "lamp", (0, 0), LAMP, z=0.55), box(4, "lamp", (3, 0), LAMP, z=0.55))
    for target in (1, 2, 3, 4):
        assert relations_of(sc, target) & {"on", "supporting", "above", "below"} == set()


def test_support_needs_labels_that_carry_and_can_be_carried():
    # a chair whose box happens to start at the table's top height is not "on" it
    sc = scene(box(1, "table", (0, 0), (1.2, 0.8, 0.75)),
               box(2, "chair", (0, 0), CHAIR, z=0.75), box(3, "chair", (3, 0), CHAIR))
    assert "on" not in relations_of(sc, 2)
    assert "supporting" not in relations_of(sc, 1)


# --- between --------------------------------------------------------------------------------

BED = (1.4, 2.0, 0.5)


def between_scene(second: tuple[float, float]) -> Scene:
    return scene(box(1, "bed", (-2.5, 0), BED), box(2, "door", (2.5, 0), DOOR, np.pi / 2),
                 box(3, "chair", (0, 0.2), CHAIR), box(4, "chair", second, CHAIR))


def test_between_two_anchors():
    sc = between_scene((0, 3.0))
    assert ("between", (1, 2)) in candidates(sc, 3)
    assert "between" not in relations_of(sc, 4)


@pytest.mark.parametrize("second", [(0.6, -0.4), (0, 1.45), (2.75, 0.5)])
def test_between_rejects_a_second_candidate_inside_the_margin(second):
    # in the corridor; just beyond its 1.2 m half-width; just past the door's end of it
    sc = between_scene(second)
    assert "between" not in relations_of(sc, 3)


def test_between_text_names_both_anchors():
    sc = between_scene((0, 3.0))
    seen = set()
    for s in range(100):
        ref = describe(sc, 3, "sit", np.random.default_rng(s))
        if ref.relation == "between":
            assert re.search(r" between the (bed|door) and the (bed|door)$", ref.text)
            labels = [sc.object(i).label for i in ref.anchor_ids]
            assert ref.text.endswith(f"the {labels[0]} and the {labels[1]}")
            seen.add(ref.anchor_ids)
    assert seen == {(1, 2), (2, 1)}  # both orders


# --- allocentric ----------------------------------------------------------------------------

SOFA = (2.0, 0.9, 0.8)


def sofa_scene(turn: float = 0.0, both_left: bool = False) -> Scene:
    """A sofa facing +y (yaw pi) at the origin; its own left is -x. Two lamps, two boxes; the
    whole room turned by ``turn``."""
    rot = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])

    def at(x: float, y: float) -> tuple[float, float]:
        return tuple(rot @ np.array([x, y]))

    right = (-2.0, 0.6) if both_left else (2.0, 0.0)
    return scene(box(1, "sofa", at(0, 0), SOFA, np.pi + turn, front=True),
                 box(2, "lamp", at(-2.0, 0.0), (0.3, 0.3, 1.5)),
                 box(3, "lamp", at(*right), (0.3, 0.3, 1.5)),
                 box(4, "box", at(0.0, 2.0), (0.4, 0.4, 0.4), turn),
                 box(5, "box", at(0.2, -2.0), (0.4, 0.4, 0.4), turn))


@pytest.mark.parametrize("turn", [0.0, 0.7, -2.0])
def test_left_right_front_behind_in_the_anchors_own_frame(turn):
    sc = sofa_scene(turn)
    front = sc.object(1).front
    assert front @ np.array([-np.sin(turn), np.cos(turn), 0]) == pytest.approx(1.0)  # +y turned
    assert ("left", (1,)) in candidates(sc, 2)
    assert ("right", (1,)) in candidates(sc, 3)
    assert ("front", (1,)) in candidates(sc, 4)
    assert ("behind", (1,)) in candidates(sc, 5)
    assert relations_of(sc, 2) & {"right", "front", "behind"} == set()


def test_two_lamps_on_the_same_side_are_ambiguous():
    sc = sofa_scene(both_left=True)
    assert "left" not in relations_of(sc, 2) | relations_of(sc, 3)


def test_no_allocentric_relation_without_a_front():
    sc = scene(box(1, "table", (0, 0), (1.2, 0.8, 0.75)),
               box(2, "lamp", (-2, 0), (0.3, 0.3, 1.5)), box(3, "lamp", (2, 0), (0.3, 0.3, 1.5)))
    assert relations_of(sc, 2) & {"left", "right", "front", "behind"} == set()


def test_looking_at_the_front_mirrors_the_side():
    sc = sofa_scene()
    seen = Counter()
    for s in range(300):
        ref = describe(sc, 2, "walk", np.random.default_rng(s))
        if ref.relation != "left":
            continue
        if ref.text.startswith(("looking at the front of the sofa, ", "facing the front of")):
            assert re.search(r" (on|to) the right of it$", ref.text), ref.text
            seen["viewer"] += 1
        else:
            assert re.search(r"(to the left of the sofa|on the left side of the sofa|"
                             r"on the sofa's left)$", ref.text), ref.text
            seen["own"] += 1
    assert seen["viewer"] and seen["own"]


# --- describe -------------------------------------------------------------------------------

def test_short_form_only_for_a_unique_label():
    sc = scene(box(1, "bed", (0, 0), BED), box(2, "chair", (3, 0), CHAIR),
               box(3, "chair", (-3, 3), CHAIR), box(4, "door", (2.5, 2.0), DOOR),
               box(5, "lamp", (1.0, 0.0), (0.3, 0.3, 1.5)))
    forms = Counter()
    for s in range(200):
        ref = describe(sc, 1, "lie_down", np.random.default_rng(s))
        forms[ref.relation is None] += 1
        if ref.relation is None:
            assert ref.text in {f"{p} the bed" for p in ACTION_PHRASES["lie_down"]}
            assert ref.anchor_ids == ()
        for chair in (2, 3):
            other = describe(sc, chair, "sit", np.random.default_rng(s))
            assert other is None or other.relation is not None
    assert 60 < forms[True] < 140 and forms[False] > 0  # about half and half
    lonely = scene(box(1, "bed", (0, 0), BED))
    assert describe(lonely, 1, "sit", np.random.default_rng(0)).relation is None


def test_repeated_label_without_a_relation_gets_none():
    sc = scene(box(1, "chair", (0, 0), CHAIR), box(2, "chair", (1, 0), CHAIR))
    assert relation_candidates(sc, 1) == []
    assert describe(sc, 1, "sit", np.random.default_rng(0)) is None


def test_unnameable_targets_and_unknown_actions():
    sc = scene(box(1, "wall", (0, 0), (4.0, 0.0, 2.5)), box(2, "chair", (1, 1), CHAIR))
    assert describe(sc, 1, "walk", np.random.default_rng(0)) is None
    assert relation_candidates(sc, 1) == []
    with pytest.raises(UserError, match="unknown action 'jump'"):
        describe(sc, 2, "jump", np.random.default_rng(0))
    assert not any(a[0] == 1 for r, a in relation_candidates(sc, 2))  # walls are no anchors


def test_same_seed_same_sentence_and_variety():
    sc = between_scene((0, 3.0))
    refs = [describe(sc, 3, "sit", np.random.default_rng(7)) for _ in range(3)]
    assert refs[0] == refs[1] == refs[2]
    many = [describe(sc, 3, "sit", np.random.default_rng(s)) for s in range(150)]
    assert len({r.template for r in many}) >= 8
    assert {r.relation for r in many} >= {"between", "closest"}
    phrases = {p for r in many for p in ACTION_PHRASES["sit"] if r.text.startswith(p + " ")}
    assert phrases == set(ACTION_PHRASES["sit"])
    for r in many:
        assert r.text == r.text.lower() and not r.text.endswith(".") and "  " not in r.text


def test_grammar_helpers():
    assert [is_plural(w) for w in ("curtains", "kitchen cabinets", "glass", "mattress", "bed")] \
        == [True, True, False, False, False]
    assert [indefinite(w) for w in ("armchair", "lamp", "end table", "books")] == \
        ["an armchair", "a lamp", "an end table", "books"]
    sc = scene(box(1, "nightstand", (0, 0), NIGHTSTAND), box(2, "nightstand", (3, 0), NIGHTSTAND),
               box(3, "books", (0, 0), (0.3, 0.2, 0.2), z=0.55))
    texts = {describe(sc, 1, "walk", np.random.default_rng(s)).text for s in range(60)}
    assert any("with books on" in t for t in texts) and not any("a books" in t for t in texts)


# --- every sentence over procedural rooms, checked by the oracle ------------------------------

ACT = "|".join(sorted({p for ps in ACTION_PHRASES.values() for p in ps}, key=len, reverse=True))
T = r"(?P<t>[a-z][a-z ]*?)"
THAT = r"(?: that (?:is|are))?"
ART = r"(?:the|an?) "
PARSERS: list[tuple[str, re.Pattern]] = [(rel, re.compile(pattern)) for rel, pattern in [
    ("closest", rf"^(?P<act>{ACT}) the {T}{THAT} (?:closest to|nearest to|next to|beside|near) "
                rf"{ART}(?P<a>.+)$"),
    ("farthest", rf"^(?P<act>{ACT}) the {T}{THAT} (?:farthest from|furthest from|"
                 rf"farthest away from) {ART}(?P<a>.+)$"),
    ("above", rf"^(?P<act>{ACT}) the {T}{THAT} (?:above|over) {ART}(?P<a>.+)$"),
    ("below", rf"^(?P<act>{ACT}) the {T}{THAT} (?:below|under|beneath|underneath) "
              rf"{ART}(?P<a>.+)$"),
    ("between", rf"^(?P<act>{ACT}) the {T}{THAT} (?:in )?between the (?P<a>.+?) and the "
                rf"(?P<b>.+)$"),
    ("side", rf"^(?P<act>{ACT}) the {T}{THAT} (?:to|on) the (?P<side>left|right)(?: side)? of "
             rf"the (?P<a>.+)$"),
    ("side", rf"^(?P<act>{ACT}) the {T} on the (?P<a>.+?)'s? (?P<side>left|right)$"),
    ("side", rf"^(?:looking at|facing) the front of the (?P<a>.+?), (?P<act>{ACT}) the "
             rf"{T}{THAT} (?:on|to) the (?P<mirror>left|right) of (?:it|them)$"),
    ("front", rf"^(?P<act>{ACT}) the {T}{THAT}(?: located)? in front of the (?P<a>.+)$"),
    ("behind", rf"^(?P<act>{ACT}) the {T}{THAT}(?: located)? behind the (?P<a>.+)$"),
    ("on", rf"^(?P<act>{ACT}) the {T}{THAT} (?:on top of|on|resting on) {ART}(?P<a>.+)$"),
    ("supporting", rf"^(?P<act>{ACT}) the {T} (?:with|that (?:has|have)) (?:an? )?(?P<a>.+?) "
                   rf"on (?:top|top of (?:it|them)|it|them)$"),
    ("short", rf"^(?P<act>{ACT}) the (?P<t>.+)$"),
]]


def parse_back(ref: Reference, sc: Scene) -> list[str]:
    """Problems reading the sentence back: its form, action, target and anchor labels."""
    family = {"left": "side", "right": "side", None: "short"}.get(ref.relation, ref.relation)
    anchors = [sc.object(i).label for i in ref.anchor_ids]
    for name, pattern in PARSERS:
        if name != family:
            continue
        m = pattern.match(ref.text)
        if not m or m["t"] != ref.target_label:
            continue
        if m["act"] not in ACTION_PHRASES[ref.action]:
            return [f"action phrase {m['act']!r} is not {ref.action}"]
        named = [m[k] for k in ("a", "b") if k in pattern.groupindex]
        if named != anchors:
            return [f"anchors {named} != {anchors}"]
        side = m.groupdict().get("side")
        mirror = m.groupdict().get("mirror")
        if side and side != ref.relation or mirror and mirror == ref.relation:
            return [f"side word does not say {ref.relation}"]
        return []
    return [f"no {family} form matches"]


def action_targets(sc: Scene) -> list[tuple[int, str]]:
    """Every (nameable object, action it suits) of the room, for every registered action."""
    return [(obj.id, name) for obj in sc.objects if nameable(obj)
            for name, rules in REGISTRY.items() if rules.usable(obj)]


def test_the_app_c_actions_are_said_with_their_relations():
    """The issue's sentences, drawn from the templates over seeds: a cabinet next to the
    bookshelf (another cabinet across the room), a table near the sofa (another table
    across the room), the one window, the one bed."""
    from humanise.scene.rooms import furniture as kit
    from tests.synth.scenes import room

    rng = np.random.default_rng(0)
    window = kit.Furniture("window", [kit.Part((0.0, 0.0, 1.4), (0.5, 0.02, 0.5),
                                               (200, 220, 240))], has_front=False)
    pieces = [(kit.cabinet(rng), (-1.6, 1.8), 0.0), (kit.bookshelf(rng), (-0.6, 1.9), 0.0),
              (kit.cabinet(rng), (1.8, -1.8), np.pi), (kit.sofa(rng), (1.2, 1.6), 0.0),
              (kit.table(rng), (1.2, 0.6), 0.0), (kit.table(rng), (-1.5, -1.5), 0.0),
              (kit.bed(rng), (-1.2, -0.2), np.pi / 2), (window, (0.0, -2.45), 0.0)]
    sc = room(pieces, size=5.0, density=120.0)
    rel = SceneRelations.of(sc)
    ids = {label: [o.id for o in sc.objects_of(label)] for label in
           ("cabinet", "bookshelf", "table", "sofa", "window", "bed")}
    cases = [("open", ids["cabinet"][0], "closest", (ids["bookshelf"][0],),
              "open the cabinet next to the bookshelf"),
             ("place", ids["table"][0], "closest", (ids["sofa"][0],),
              "place something on the table near the sofa"),
             ("turn_to", ids["window"][0], None, (), "turn to the window"),
             ("jump_up", ids["bed"][0], None, (), "jump up in front of the bed")]
    for action, target, relation, anchors, sentence in cases:
        assert REGISTRY[action].usable(sc.object(target))
        said = {realise(rel, target, action, relation, anchors,
                        np.random.default_rng(seed)).text for seed in range(200)}
        assert sentence in said, (sentence, sorted(said)[:5])
        if relation is not None:  # the relation holds and singles the target out
            assert (relation, anchors) in relation_candidates(rel, target)


@pytest.fixture(scope="module")
def rooms() -> list[Scene]:
    return [procedural(seed, room_type=room, points_per_m2=30.0)
            for room in ROOM_TYPES for seed in range(4)]


def test_every_sentence_holds_and_singles_out_its_target(rooms):
    used, nones, total = Counter(), 0, 0
    for sc in rooms:
        rel = SceneRelations.of(sc)
        for target_id, action in action_targets(sc):
            seed = [sc.meta["seed"], target_id, list(REGISTRY).index(action)]
            rng = np.random.default_rng(seed)
            ref = describe(rel, target_id, action, rng)
            total += 1
            cands = relation_candidates(rel, target_id)
            if ref is None:
                nones += 1
                assert not cands and len(sc.objects_of(sc.object(target_id).label)) > 1
                continue
            assert ref == describe(sc, target_id, action, np.random.default_rng(seed))
            problems = oracle.check(sc, ref.relation, ref.target_id, ref.anchor_ids)
            problems += parse_back(ref, sc)
            assert problems == [], (sc.scene_id, ref)
            used[ref.relation] += 1
            assert ref.relation is None or (ref.relation, tuple(sorted(ref.anchor_ids))) in \
                {(r, tuple(sorted(a))) for r, a in cands}
    assert total > 300 and nones < 0.2 * total
    families = {oracle.FAMILY[r] if r else "short" for r in used}
    assert families >= {"short", "horizontal", "between", "allocentric"}


def test_every_candidate_passes_the_oracle_and_reads_back(rooms):
    """Every relation that singles a target out, not only those describe drew, in words too."""
    count = Counter()
    rng = np.random.default_rng(5)
    for sc in rooms:
        rel = SceneRelations.of(sc)
        for obj in sc.objects:
            actions = [a for t, a in action_targets(sc) if t == obj.id]
            for relation, anchors in relation_candidates(rel, obj.id):
                assert oracle.check(sc, relation, obj.id, anchors) == [], \
                    (sc.scene_id, obj.label, relation, anchors)
                ref = realise(rel, obj.id, actions[int(rng.integers(len(actions)))], relation,
                              anchors, rng)
                assert parse_back(ref, sc) == [], ref
                count[relation] += 1
    assert set(count) >= {"closest", "farthest", "between", "left", "right", "front", "on",
                          "supporting", "above", "below"}


def test_the_oracle_catches_wrong_references(rooms):
    """The evaluator is not vacuous: a wrong side, a swapped target or a lookalike fails."""
    caught = Counter()
    swap = {"left": "right", "right": "left", "front": "behind", "behind": "front",
            "closest": "farthest", "farthest": "closest", "above": "below", "below": "above",
            "on": "supporting", "supporting": "on"}
    for sc in rooms:
        rel = SceneRelations.of(sc)
        for obj in sc.objects:
            for relation, anchors in relation_candidates(rel, obj.id):
                if relation in swap:
                    assert oracle.check(sc, swap[relation], obj.id, anchors) != []
                    caught["swapped relation"] += 1
                for other in sc.objects_of(obj.label):
                    if other.id != obj.id:
                        assert oracle.check(sc, relation, other.id, anchors) != []
                        caught["distractor as target"] += 1
    assert caught["swapped relation"] > 100 and caught["distractor as target"] > 100


# --- Sr3D -----------------------------------------------------------------------------------

@pytest.mark.parametrize(("utterance", "action", "expected"), [
    ("find the chair that is closest to the door", "sit",
     "sit on the chair that is closest to the door"),
    ("The chair closest to the door.", "walk", "walk to the chair closest to the door"),
    ("choose the bed that is supporting the pillow", "lie_down",
     "lie down on the bed that is supporting the pillow"),
    ("select the  sofa  that is farthest from the tv", "stand_up",
     "stand up from the sofa that is farthest from the tv"),
    ("pick out the stool under the counter", "sit", "sit on the stool under the counter"),
    ("looking at the front of the couch, choose the armchair that is on the left of it", "sit",
     "looking at the front of the couch, sit on the armchair that is on the left of it"),
    ("facing the front of the bed, pick the nightstand that is on the right of the bed", "walk",
     "facing the front of the bed, walk to the nightstand that is on the right of the bed"),
    ("office chair near the desk", "sit", "sit on the office chair near the desk"),
])
def test_swap_verb(utterance, action, expected):
    assert swap_verb(utterance, action) == expected


def test_swap_verb_with_rng_and_errors():
    texts = {swap_verb("find the chair near the door", "sit", np.random.default_rng(s))
             for s in range(50)}
    assert texts == {f"{p} the chair near the door" for p in ACTION_PHRASES["sit"]}
    with pytest.raises(UserError, match="unknown action"):
        swap_verb("find the chair", "dance")
    with pytest.raises(ValueError):
        swap_verb(" . ", "sit")


SR3D_HEADER = ("scan_id,target_id,distractor_ids,utterance,stimulus_id,coarse_reference_type,"
               "reference_type,instance_type,anchors_types,anchor_ids,tokens,dataset,"
               "mentions_target_class,correct_guess")


def test_read_sr3d(tmp_path):
    path = tmp_path / "sr3d.csv"
    path.write_text(
        SR3D_HEADER + "\n"
        'scene0525_00,8,"[21, 25]",find the office chair that is closest to the door,'
        "scene0525_00-office_chair-3-8-21-25,horizontal,closest,office chair,['door'],[3],"
        "\"['find']\",sr3d,True,True\n"
        'scene0000_00,4,[],the pillow that is on the bed,scene0000_00-pillow-2-4-7,support,'
        "supported-by,,\"['bed']\",[12],[],sr3d,True,True\n"
        'scene0000_00,7,[],the chair behind the desk,,allocentric,back,chair,[],[],[],sr3d,,\n'
    )
    records = read_sr3d(path)
    assert len(records) == 3
    first, second, third = records
    assert (first.scan_id, first.target_id, first.scene_target_id) == ("scene0525_00", 8, 9)
    assert first.distractor_ids == (21, 25) and first.anchor_ids == (3,)
    assert first.anchors_types == ("door",) and first.scene_anchor_ids == (4,)
    assert first.instance_type == "office chair" and first.relation == "closest"
    assert second.instance_type == "pillow"  # from the stimulus id
    assert second.relation == "on" and third.relation == "behind"
    ref = sr3d_reference(first, "sit")
    assert ref.text == "sit on the office chair that is closest to the door"
    assert (ref.target_id, ref.anchor_ids, ref.relation, ref.template) == \
        (9, (4,), "closest", "sr3d:closest")


@pytest.mark.parametrize(("content", "message"), [
    (None, "Sr3D file not found"),
    ("", "empty Sr3D file"),
    ("scan_id,utterance\nscene0000_00,find the chair\n", "missing column(s) target_id"),
    ("scan_id,target_id,utterance\nscene0000_00,three,find the chair\n",
     "line 2: target_id 'three' is not an integer"),
    ("scan_id,target_id,utterance\nscene0000_00,-1,find the chair\n", "negative target_id"),
    ("scan_id,target_id,utterance\nscene0000_00,3,\n", "line 2: empty utterance"),
    ("scan_id,target_id,utterance\n,3,find the chair\n", "line 2: empty scan_id"),
    ("scan_id,target_id,utterance,anchor_ids\ns,3,find the chair,\"[1, 'x']\"\n",
     "malformed anchor_ids"),
    ("scan_id,target_id,utterance,anchors_types\ns,3,find the chair,[1]\n",
     "malformed anchors_types"),
    ("scan_id,target_id,utterance,anchor_ids\ns,3,find the chair,__import__('os')\n",
     "malformed anchor_ids"),
    (b"scan_id,target_id,utterance\ns,3,find the \xff chair\n", "not a UTF-8 text file"),
])
def test_read_sr3d_errors(tmp_path, content, message):
    path = tmp_path / "bad.csv"
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    with pytest.raises(UserError) as info:
        read_sr3d(path)
    text = str(info.value)
    assert message in text and str(path) in text and "\n" not in text


def test_paraphrase_swaps_the_verb_within_its_action_and_labels_for_their_names():
    from humanise.scene.synonyms import names_in_scene
    from humanise.synth.actions import REGISTRY
    from humanise.synth.language import paraphrase

    labels = ["armchair", "coffee table", "sofa", "table"]
    names = names_in_scene(labels)
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(40):
        text = paraphrase("Sit on the armchair closest to the coffee table", "sit", labels, rng)
        lead = next(p for p in REGISTRY["sit"].all_phrases if text.startswith(p + " "))
        seat, _, anchor = text[len(lead) + 1:].removeprefix("the ").partition(
            " closest to the ")
        assert seat in names["armchair"] and anchor in names["coffee table"]
        seen.add(text)
    assert len(seen) > 10  # it varies
    again = np.random.default_rng(0)
    assert paraphrase("sit on the sofa", "sit", labels, again) == paraphrase(
        "sit on the sofa", "sit", labels, np.random.default_rng(0))
    # "table" names two labels here, so the coffee table is never called that
    assert "table" not in names["coffee table"]


def test_a_verb_phrase_is_never_renamed():
    from humanise.synth.language import paraphrase

    class Fixed:  # an rng that always picks "go to bed on" for lie down
        def integers(self, n):
            from humanise.synth.actions import REGISTRY

            phrases = REGISTRY["lie_down"].all_phrases
            return phrases.index("go to bed on") if n == len(phrases) else 0

    assert paraphrase("lie down on the sofa", "lie_down", ["bed", "sofa"], Fixed()
                      ) == "go to bed on the sofa"
