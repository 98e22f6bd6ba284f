"""Optional extras: parts of humanise that need packages the core install leaves out.

The core (``pip install humanise``) generates, synthesises, trains and evaluates; the
viewer, video renders, the dataset report's plots, Ray and TensorBoard logs come with
``pip install 'humanise[viewer]'`` (and ``render``, ``report``, ``ray``, ``train``, or
``all``). A command that needs a missing extra stops with one line naming it.
"""

from __future__ import annotations

import importlib.util

from humanise.errors import UserError

EXTRAS: dict[str, tuple[str, ...]] = {
    "viewer": ("viser",),
    "render": ("imageio", "imageio_ffmpeg"),
    "report": ("matplotlib",),
    "ray": ("ray",),
    "train": ("tensorboard",),
}
"""Each extra and the modules it installs."""


def missing(extra: str) -> list[str]:
    """The modules of ``extra`` that this environment lacks."""
    return [m for m in EXTRAS[extra] if importlib.util.find_spec(m) is None]


def available(extra: str) -> bool:
    return not missing(extra)


def require(extra: str, what: str) -> None:
    """``UserError`` (one line, naming the extra to install) unless ``extra`` is here."""
    lacking = missing(extra)
    if lacking:
        raise UserError(f"{what} needs the {extra!r} extra ({', '.join(lacking)} is not "
                        f"installed): pip install 'humanise[{extra}]'")
