"""The multi-step splitter (``humanise.synth.instructions``): generated instructions come
apart into the steps they were joined from; one-step sentences, relations with "and" and
phrases that hold "and" stay whole; an empty step is one line."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from humanise.errors import UserError
from humanise.synth.actions import REGISTRY
from humanise.synth.instructions import split_instruction

LABELS = ("table", "sofa", "bed", "cabinet", "bookshelf", "coffee table", "window", "stool")
RELATIONS = ("", " near the {a}", " closest to the {a}", " between the {a} and the {b}",
             " farthest from the {a}", " on the left of the {a}")
SEPARATORS = (", then ", " then ", " and then ", ", and then ", " after that ", ", after that ",
              "; ", " and ")
PHRASES = sorted(p for spec in REGISTRY.values() for p in spec.all_phrases)


@st.composite
def steps(draw):
    phrase = draw(st.sampled_from(PHRASES))
    target, a, b = (draw(st.sampled_from(LABELS)) for _ in range(3))
    relation = draw(st.sampled_from(RELATIONS)).format(a=a, b=b)
    return f"{phrase} the {target}{relation}"


@settings(max_examples=300, deadline=None)
@given(st.lists(steps(), min_size=1, max_size=4), st.data())
def test_joined_steps_come_apart(parts, data):
    text = parts[0]
    for part in parts[1:]:
        text += data.draw(st.sampled_from(SEPARATORS)) + part
    assert split_instruction(text) == parts


@settings(max_examples=200, deadline=None)
@given(steps())
def test_one_step_is_unchanged(step):
    assert split_instruction(step) == [step]
    assert split_instruction(f"  {step}. ") == [step]


@pytest.mark.parametrize(("text", "expected"), [
    ("walk to the table, then sit on the sofa", ["walk to the table", "sit on the sofa"]),
    ("Walk to the table. Then sit on the sofa.", ["Walk to the table", "sit on the sofa"]),
    ("sit on the chair between the table and the bed",
     ["sit on the chair between the table and the bed"]),
    ("turn and look at the window", ["turn and look at the window"]),
    ("jump up and down in front of the bed and then lie down on it",
     ["jump up and down in front of the bed", "lie down on it"]),
    ("go over to the door, open the cabinet", ["go over to the door", "open the cabinet"]),
])
def test_examples(text, expected):
    assert split_instruction(text) == expected


@pytest.mark.parametrize(("text", "message"), [
    ("walk to the table, then", "step 2 of 2 in 'walk to the table, then' is empty"),
    ("; sit on the bed", "step 1 of 2"),
    ("walk to the table; ; sit on the bed", "step 2 of 3"),
    ("   ", "the instruction is empty"),
])
def test_an_empty_step_is_one_line(text, message):
    with pytest.raises(UserError, match=message.replace("(", r"\(")):
        split_instruction(text)
