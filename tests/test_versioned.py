"""The one reader of versioned JSON documents: format, version, damage, in one line."""

from __future__ import annotations

import json

import pytest

from humanise.errors import UserError
from humanise.versioned import check_versioned, read_versioned, versioned


def test_round_trip(tmp_path):
    path = tmp_path / "doc.json"
    path.write_text(json.dumps(versioned("humanise.thing", 3, {"x": 1})))
    assert read_versioned(path, "humanise.thing", 3, "thing") == {
        "format": "humanise.thing", "version": 3, "x": 1}


@pytest.mark.parametrize(("content", "message"), [
    (None, "no thing here"),
    ("{not json", "unreadable thing"),
    (b"\xff\xfe", "unreadable thing"),
    ("[1, 2]", "not a thing"),
    (json.dumps({"format": "other", "version": 3}), "not a thing"),
    (json.dumps({"format": "humanise.thing", "version": 2}),
     "thing version 2; this humanise reads version 3: make it again"),
])
def test_refusals_name_the_file_in_one_line(tmp_path, content, message):
    path = tmp_path / "doc.json"
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    with pytest.raises(UserError, match=message) as err:
        read_versioned(path, "humanise.thing", 3, "thing", hint="make it again")
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)


def test_check_without_a_file():
    with pytest.raises(UserError, match="not a prepared motion"):
        check_versioned({"format": "x"}, "y", 1, "prepared motion")
    assert check_versioned({"format": "y", "version": 1}, "y", 1, "z") == {
        "format": "y", "version": 1}
