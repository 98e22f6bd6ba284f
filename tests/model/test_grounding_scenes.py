"""The shipped model's grounding in hand-built rooms whose answer is known: two identical
stools and "the stool closest to the bookshelf" (both ways round), a synonym, an
unlabelled instance named by its relation, and a sentence that names nothing."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from humanise.errors import UserError
from humanise.scene.rooms import furniture as kit
from tests.synth.scenes import room


@pytest.fixture(scope="module")
def generator():
    from humanise.model import shipped
    from humanise.model.generator import Generator

    if not shipped.available():
        pytest.skip(f"no shipped checkpoint in this checkout ({shipped.FOLDER})")
    chosen = Generator.from_checkpoint()
    if not chosen.model.grounds_objects:
        pytest.skip("the shipped model does not ground on objects")
    return chosen


def two_stools(shelf_side: float):
    """Two identical stools at x = -1.2 and x = +1.2, a bookshelf beside one (the side
    of ``shelf_side``) and a sofa against the far wall."""
    stool = kit.stool(np.random.default_rng(0))
    pieces = [(stool, (-1.2, 0.0), 0.0), (stool, (1.2, 0.0), 0.0),
              (kit.bookshelf(np.random.default_rng(1)), (2.0 * shelf_side, 0.9), np.pi),
              (kit.sofa(np.random.default_rng(2)), (0.0, -1.9), 0.0)]
    return room(pieces, density=1200.0)


def chosen_id(generator, scene, text: str) -> int:
    result = generator.generate(scene, text, k=2, frames=30, seed=0, refine=False)
    assert result.target_object is not None
    assert abs(sum(result.object_probabilities.values()) - 1.0) < 1e-4
    return result.target_object.id


@pytest.mark.parametrize("shelf_side", [-1.0, 1.0])
@pytest.mark.parametrize("relation", ["closest to", "farthest from"])
def test_the_stool_closest_to_the_bookshelf(generator, shelf_side, relation):
    scene = two_stools(shelf_side)
    stools = sorted((o for o in scene.objects if o.label == "stool"),
                    key=lambda o: abs(o.center[0] - 2.0 * shelf_side))
    named = stools[0] if relation == "closest to" else stools[-1]
    assert chosen_id(generator, scene, f"sit on the stool {relation} the bookshelf") == named.id


def test_a_synonym_grounds(generator):
    scene = two_stools(1.0)
    sofa = next(o for o in scene.objects if o.label == "sofa")
    assert chosen_id(generator, scene, "take a seat on the couch") == sofa.id
    bookshelf = next(o for o in scene.objects if o.label == "bookshelf")
    assert chosen_id(generator, scene, "walk over to the bookcase") == bookshelf.id


def test_an_unlabelled_instance_grounds_by_its_relation(generator):
    scene = two_stools(1.0)
    stools = sorted((o for o in scene.objects if o.label == "stool"),
                    key=lambda o: o.center[0])
    # the stool beside the bookshelf has lost its label; the sentence names it by relation
    objects = [dataclasses.replace(o, label="unknown") if o.id == stools[1].id else o
               for o in scene.objects]
    unlabelled = dataclasses.replace(scene, objects=objects)
    assert chosen_id(generator, unlabelled,
                     "sit on the stool closest to the bookshelf") == stools[1].id


def test_a_sentence_naming_nothing_is_refused_unless_asked(generator):
    scene = two_stools(1.0)
    for text in ("fly to the moon", "sit on the piano"):
        with pytest.raises(UserError, match="names nothing"):
            generator.generate(scene, text, k=1, frames=10)
    anyway = generator.generate(scene, "sit on the piano", k=1, frames=10, anyway=True,
                                refine=False)
    assert len(anyway.motions) == 1


REAL_NAMES = {"painted wooden stool": "stool", "wooden bookshelf worn": "bookshelf"}


def real_two_stools(shelf_side: float):
    """The real living room's shell and assets in a layout no model trained on: two of its
    stools, its bookshelf beside one of them, its sofa; asset names made plain labels."""
    from tests.viz.layouts import living_room_layout

    scene = living_room_layout(
        [("painted_wooden_stool_1k.gltf", (-1.5, 0.5), 0.0),
         ("painted_wooden_stool_1k.gltf", (1.5, 0.5), 0.0),
         ("wooden_bookshelf_worn_1k.gltf", (2.4 * shelf_side, 1.6), np.pi),
         ("sofa_03_1k.gltf", (0.0, -2.2), 0.0)], "living_room_two_stools")
    objects = [dataclasses.replace(o, label=REAL_NAMES.get(o.label, o.label))
               for o in scene.objects]
    return dataclasses.replace(scene, objects=objects)


@pytest.mark.parametrize("shelf_side", [-1.0, 1.0])
@pytest.mark.parametrize("relation", ["closest to", "farthest from"])
def test_the_real_room_stool_closest_to_the_bookshelf(generator, realdata, shelf_side,
                                                      relation):
    scene = real_two_stools(shelf_side)
    stools = sorted((o for o in scene.objects if o.label == "stool"),
                    key=lambda o: abs(o.center[0] - 2.4 * shelf_side))
    assert len(stools) == 2
    named = stools[0] if relation == "closest to" else stools[-1]
    assert chosen_id(generator, scene, f"sit on the stool {relation} the bookshelf") == named.id
