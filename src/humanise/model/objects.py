"""Scene objects as the object-grounded model sees them: one row per instance.

``ObjectTable.from_scene`` lists a scene's objects that a sentence can name (every instance
but walls, floors and ceilings) in the model frame (``humanise.model.inputs``): box centre,
size along the box's own axes, yaw of those axes, the direction it faces in the box frame
(when it has a front), its label, and a fixed, seeded sample of its own points in the box
frame (x, y, z relative to the centre, then RGB and height above the floor).

``object_batch`` pads the tables of a batch to its largest and applies each row's yaw and
shift augmentation: centres turn and move, yaws turn, everything in the box frame stays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from jaxtyping import Bool, Float, Int
from torch import Tensor

from humanise.scene.labels import NYU40_IDS, SHELL_LABELS
from humanise.scene.surfaces import support_height
from humanise.scene.types import Scene

STRUCTURE = frozenset(NYU40_IDS[n] for n in ("wall", "floor", "ceiling"))
"""NYU40 classes that are never objects to ground (they are not furniture one acts on)."""


def groundable(obj) -> bool:
    """Whether a sentence's target may be this object: not the room's shell (by class, or
    by a label ``SHELL_LABELS`` names: the real living room's "walls" are NYU40 otherprop),
    with points."""
    return (obj.nyu40 not in STRUCTURE and obj.label.strip().lower() not in SHELL_LABELS
            and len(obj.point_indices) > 0)


UNLABELLED = frozenset({"", "unknown", "object", "unlabelled", "unlabeled"})
"""Labels that name nothing: such an object grounds by its shape and relations alone."""

BOX_FEATURES = 9
"""Per-object box features: size (3), top, bottom and surface height, front in the box
frame (2), has-front flag."""


@dataclass(frozen=True)
class ObjectTable:
    """The groundable objects of one scene, model frame (see the module doc)."""

    ids: Int[np.ndarray, " O"]
    labels: tuple[str, ...]
    centre: Float[np.ndarray, "O 3"]
    size: Float[np.ndarray, "O 3"]
    yaw: Float[np.ndarray, " O"]
    surface: Float[np.ndarray, " O"]
    """Height of its largest exposed upward surface (a seat, a mattress, a table top:
    ``humanise.scene.surfaces.support_height``), else its top."""
    front: Float[np.ndarray, "O 2"]
    """Unit direction the object faces in its box frame; zeros without a front."""
    points: Float[np.ndarray, "O P C"]
    """Its own points: x, y, z in the box frame, then the point features."""

    def __len__(self) -> int:
        return len(self.ids)

    def index(self, object_id: int) -> int:
        """The row of ``object_id``; ``KeyError`` if it is not a groundable object."""
        rows = np.flatnonzero(self.ids == object_id)
        if len(rows) == 0:
            raise KeyError(f"object {object_id} is not among the groundable objects")
        return int(rows[0])

    @classmethod
    def from_scene(cls, scene: Scene, offset: Float[np.ndarray, " 3"], points: int,
                   seed: int, use_color: bool = True) -> ObjectTable:
        """The table of ``scene`` moved by ``-offset`` into the model frame, ``points``
        points per object drawn with ``seed`` (with replacement when it has fewer)."""
        rng = np.random.default_rng(seed)
        rows = [o for o in scene.objects if groundable(o)]
        channels = 3 + (4 if use_color else 1)
        table = np.zeros((len(rows), points, channels), np.float32)
        front = np.zeros((len(rows), 2), np.float32)
        for i, obj in enumerate(rows):
            chosen = obj.point_indices[rng.choice(len(obj.point_indices), points,
                                                  replace=len(obj.point_indices) < points)]
            xyz = scene.points[chosen].astype(np.float64)
            c, s = np.cos(obj.yaw), np.sin(obj.yaw)
            local = xyz - obj.center
            table[i, :, 0] = c * local[:, 0] + s * local[:, 1]
            table[i, :, 1] = -s * local[:, 0] + c * local[:, 1]
            table[i, :, 2] = local[:, 2]
            if use_color:
                table[i, :, 3:6] = scene.colors[chosen] / 255.0
            table[i, :, -1] = xyz[:, 2]
            if obj.front is not None:
                f = np.asarray(obj.front, np.float64)[:2]
                f = np.array([c * f[0] + s * f[1], -s * f[0] + c * f[1]])
                front[i] = f / max(float(np.linalg.norm(f)), 1e-9)
        centre = np.array([o.center for o in rows], np.float64).reshape(-1, 3) - offset
        return cls(
            ids=np.array([o.id for o in rows], np.int64),
            labels=tuple(o.label for o in rows),
            centre=centre.astype(np.float32),
            size=np.array([o.size for o in rows], np.float32).reshape(-1, 3),
            yaw=np.array([o.yaw for o in rows], np.float32),
            surface=np.array([_surface(scene, o) for o in rows], np.float32),
            front=front, points=table)


def _surface(scene: Scene, obj) -> float:
    height = support_height(scene, obj)
    return obj.top_z if height is None else height


@dataclass
class ObjectBatch:
    """Padded object tables of a batch (``mask`` marks real rows), augmented."""

    ids: Int[Tensor, "B O"]
    centre: Float[Tensor, "B O 3"]
    size: Float[Tensor, "B O 3"]
    yaw: Float[Tensor, "B O"]
    surface: Float[Tensor, "B O"]
    front: Float[Tensor, "B O 2"]
    points: Float[Tensor, "B O P C"]
    label_features: Float[Tensor, "B O H"]
    """The frozen text encoder's mean word feature of each label."""
    labelled: Bool[Tensor, "B O"]
    """False where the label is unknown (or dropped in training)."""
    mask: Bool[Tensor, "B O"]

    def to(self, device: torch.device) -> ObjectBatch:
        return ObjectBatch(**{k: v.to(device) for k, v in vars(self).items()})

    def expand(self, k: int) -> ObjectBatch:
        """A batch of one repeated k times (views)."""
        return ObjectBatch(**{k_: v.expand(k, *v.shape[1:]) for k_, v in vars(self).items()})

    def box_features(self) -> Float[Tensor, "B O 9"]:
        top = self.centre[..., 2:3] + self.size[..., 2:3] / 2
        bottom = self.centre[..., 2:3] - self.size[..., 2:3] / 2
        has_front = (self.front.norm(dim=-1, keepdim=True) > 0.5).float()
        return torch.cat([self.size, top, bottom, self.surface[..., None], self.front,
                          has_front], -1)

    def rows(self, index: Int[Tensor, " B"]) -> dict[str, Tensor]:
        """Centre, size, yaw and front of one object per batch row."""
        pick = torch.arange(len(index), device=index.device)
        return {"centre": self.centre[pick, index], "size": self.size[pick, index],
                "yaw": self.yaw[pick, index], "surface": self.surface[pick, index],
                "front": self.front[pick, index]}


def object_batch(tables: list[ObjectTable], yaws: Float[np.ndarray, " B"],
                 shifts: Float[np.ndarray, "B 2"],
                 label_features: dict[str, Tensor]) -> ObjectBatch:
    """Tables padded to the largest (at least one row), each turned by its yaw about the
    model frame's z axis and then shifted; ``label_features``: label -> feature ``[H]``."""
    count = max(1, max((len(t) for t in tables), default=1))
    width = next(iter(label_features.values())).shape[-1] if label_features else 1
    b = len(tables)
    p, c = next(((t.points.shape[1], t.points.shape[2]) for t in tables if len(t)), (1, 4))
    ids = torch.zeros(b, count, dtype=torch.long)
    centre, size = torch.zeros(b, count, 3), torch.ones(b, count, 3)
    yaw, front = torch.zeros(b, count), torch.zeros(b, count, 2)
    surface = torch.zeros(b, count)
    points = torch.zeros(b, count, p, c)
    labels = torch.zeros(b, count, width)
    mask = torch.zeros(b, count, dtype=torch.bool)
    for i, table in enumerate(tables):
        n = len(table)
        if n == 0:
            continue
        cy, sy = np.cos(yaws[i]), np.sin(yaws[i])
        xy = table.centre[:, :2].astype(np.float64)
        turned = np.stack([cy * xy[:, 0] - sy * xy[:, 1], sy * xy[:, 0] + cy * xy[:, 1]], 1)
        centre[i, :n, :2] = torch.as_tensor(turned + shifts[i], dtype=torch.float32)
        centre[i, :n, 2] = torch.as_tensor(table.centre[:, 2])
        ids[i, :n] = torch.as_tensor(table.ids)
        size[i, :n] = torch.as_tensor(table.size)
        yaw[i, :n] = torch.as_tensor(table.yaw + yaws[i], dtype=torch.float32)
        front[i, :n] = torch.as_tensor(table.front)
        surface[i, :n] = torch.as_tensor(table.surface)
        points[i, :n] = torch.as_tensor(table.points)
        labels[i, :n] = torch.stack([label_features[lab] for lab in table.labels])
        mask[i, :n] = True
    labelled = mask.clone()
    for i, table in enumerate(tables):
        labelled[i, :len(table)] = torch.as_tensor([lab not in UNLABELLED
                                                    for lab in table.labels], dtype=torch.bool)
    return ObjectBatch(ids=ids, centre=centre, size=size, yaw=yaw, surface=surface, front=front,
                       points=points, label_features=labels, labelled=labelled, mask=mask)


def label_features(texts, labels: set[str] | list[str]) -> dict[str, Tensor]:
    """label -> the mean of its word features under the frozen text encoder (``texts``: a
    ``TextFeatureCache``), [CLS] and [SEP] included, as sentence embeddings pool."""
    labels = sorted(set(labels))
    if not labels:
        return {}
    words, mask = texts.batch(labels)
    pooled = (words * mask[..., None]).sum(1) / mask.sum(1, keepdim=True).clamp(min=1)
    return dict(zip(labels, pooled, strict=True))
