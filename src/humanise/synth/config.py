"""A synthesis run's settings, as the manifest keeps them (read by the driver and by
every worker)."""

from __future__ import annotations

import dataclasses
import json
from typing import Any

from humanise.errors import UserError
from humanise.synth.placement import AlignConfig


@dataclasses.dataclass(frozen=True)
class SynthConfig:
    scenes: str
    motions: str
    seed: int = 0
    per_pair: int = 1
    body_backend: str = "anny"
    points_per_m2: float = 1000.0  # procedural scenes
    actions: tuple[str, ...] | None = None  # the actions synthesised (None: every one)
    align: AlignConfig = dataclasses.field(default_factory=AlignConfig)

    def __post_init__(self) -> None:
        if self.actions is not None:
            from humanise.synth.actions import spec

            if not self.actions:
                raise UserError("no actions to synthesise")
            for action in self.actions:
                spec(action)  # a one-line error for an unknown one

    def as_dict(self) -> dict[str, Any]:
        """The JSON form the manifest keeps."""
        out = dataclasses.asdict(self)
        out["backend"] = out.pop("body_backend")
        return json.loads(json.dumps(out))  # tuples as lists, as read back

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> SynthConfig:
        values = dict(values)
        if values.get("actions") is not None:
            values["actions"] = tuple(values["actions"])
        align: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v
                                 for k, v in values.pop("align").items()}
        return cls(body_backend=values.pop("backend"), align=AlignConfig(**align), **values)
