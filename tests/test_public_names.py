"""The documented entry points stay callable once every submodule is imported."""

from __future__ import annotations

import importlib
import pkgutil

import humanise


def test_procedural_functions_are_not_shadowed_by_subpackages():
    for module in pkgutil.walk_packages(humanise.__path__, "humanise."):
        if not module.name.startswith(("humanise.cli", "humanise.viz", "humanise.__main__")):
            importlib.import_module(module.name)
    from humanise import scene
    from humanise.synth import actions

    assert callable(actions.procedural) and callable(scene.procedural)
    assert scene.procedural(0, "office", points_per_m2=200).num_points > 0
