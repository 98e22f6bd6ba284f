"""Optional extras: a command whose extra is missing stops with one line naming it (the
absence is simulated by pointing the extra at a module that does not exist; CI's
``make check-wheel`` checks a real core install)."""

from __future__ import annotations

import pytest

from humanise import extras
from humanise.cli.main import main
from humanise.errors import UserError


@pytest.fixture
def without(monkeypatch):
    def take_away(extra: str) -> None:
        monkeypatch.setitem(extras.EXTRAS, extra, ("humanise_no_such_module",))

    return take_away


def test_every_extra_is_installed_here_and_named_in_pyproject():
    import tomllib
    from pathlib import Path

    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    declared = project["project"]["optional-dependencies"]
    assert set(extras.EXTRAS) <= set(declared)
    assert all(extras.available(extra) for extra in extras.EXTRAS)


def test_require_names_the_extra(without):
    without("report")
    with pytest.raises(UserError, match=r"needs the 'report' extra .*pip install "
                                        r"'humanise\[report\]'"):
        extras.require("report", "the plots")


@pytest.mark.parametrize("extra, argv", [
    ("viewer", ["view", "--scene", "procedural:1"]),
    ("render", ["render", "--scene", "procedural:1", "--motion", "m.npz", "--out", "m.mp4"]),
    ("ray", ["synth", "--scenes", "procedural:2", "--motions", "procedural:1", "--backend",
             "ray", "--out", "ds"]),
])
def test_a_command_without_its_extra_says_which_to_install(without, extra, argv, tmp_path,
                                                           monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    without(extra)
    status = main(argv)
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1, err
    assert f"pip install 'humanise[{extra}]'" in err
