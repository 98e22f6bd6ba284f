"""Browsing a dataset's samples: filters by action and split, next and previous.

The viewer reads a dataset through ``DatasetLike``: a sequence of ``Record``s
(``humanise.data.dataset``) and a ``scene(scene_id)`` method, which is what
``humanise.data.open_dataset(folder)`` returns. ``DatasetBrowser`` holds no GUI, so its
logic is tested without a browser.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING, Protocol, runtime_checkable

from humanise.scene.types import Scene

if TYPE_CHECKING:
    from humanise.data.dataset import Record

__all__ = ["ALL", "DatasetBrowser", "DatasetLike"]

ALL = "all"  # the filter value that keeps every action or split


@runtime_checkable
class DatasetLike(Protocol):
    """A dataset as the viewer reads it."""

    def __len__(self) -> int: ...

    def __getitem__(self, index: int) -> Record: ...

    def scene(self, scene_id: str) -> Scene: ...


class DatasetBrowser:
    """A cursor over the samples of a dataset that pass the current filters.

    The split and action of every record are read once, when the browser is made. ``next``
    and ``previous`` wrap around; changing a filter keeps the current sample when it still
    passes, else moves to the first one that does.
    """

    def __init__(self, dataset: DatasetLike) -> None:
        self.dataset = dataset
        self._meta: list[tuple[str, str, str]] = []
        # humanise.data datasets list their records without reading any motion
        listing = getattr(dataset, "metadata", None)
        records = listing() if callable(listing) else (dataset[i] for i in range(len(dataset)))
        for record in records:
            self._meta.append((str(record.sample_id), str(record.split),
                               str(record.action)))
        self.action = ALL
        self.split = ALL
        self._indices: list[int] = list(range(len(self._meta)))
        self._position = 0

    def fresh(self) -> DatasetBrowser:
        """A new cursor over the same dataset (at its first sample, no filters), sharing
        the records' listing: one per browser tab."""
        other = copy.copy(self)
        other.action = other.split = ALL
        other._indices = list(range(len(self._meta)))
        other._position = 0
        return other

    @property
    def actions(self) -> list[str]:
        return sorted({action for _, _, action in self._meta})

    @property
    def splits(self) -> list[str]:
        return sorted({split for _, split, _ in self._meta})

    @property
    def sample_ids(self) -> list[str]:
        """Ids of every sample, in dataset order (filters ignored)."""
        return [m[0] for m in self._meta]

    @property
    def indices(self) -> list[int]:
        """Dataset indices of the samples that pass the filters, in dataset order."""
        return list(self._indices)

    def __len__(self) -> int:
        return len(self._indices)

    @property
    def position(self) -> int:
        """Place of the current sample among the filtered ones (0 when there are none)."""
        return self._position

    @property
    def index(self) -> int | None:
        """Dataset index of the current sample, or None when no sample passes."""
        return self._indices[self._position] if self._indices else None

    @property
    def sample_id(self) -> str | None:
        index = self.index
        return None if index is None else self._meta[index][0]

    def current(self) -> Record | None:
        index = self.index
        return None if index is None else self.dataset[index]

    def set_filter(self, action: str | None = None, split: str | None = None) -> None:
        """Keep only samples of ``action`` and ``split`` (``"all"`` or None: any)."""
        keep = self.index
        self.action = action or ALL
        self.split = split or ALL
        self._indices = [i for i, (_, s, a) in enumerate(self._meta)
                         if self.action in (ALL, a) and self.split in (ALL, s)]
        self._position = self._indices.index(keep) if keep in self._indices else 0

    def next(self) -> Record | None:
        if self._indices:
            self._position = (self._position + 1) % len(self._indices)
        return self.current()

    def previous(self) -> Record | None:
        if self._indices:
            self._position = (self._position - 1) % len(self._indices)
        return self.current()

    def goto(self, sample_id: str) -> Record:
        """Move to the sample ``sample_id``, clearing the filters if they hide it."""
        ids = self.sample_ids
        if sample_id not in ids:
            raise KeyError(sample_id)
        index = ids.index(sample_id)
        if index not in self._indices:
            self.set_filter(ALL, ALL)
        self._position = self._indices.index(index)
        record = self.current()
        assert record is not None
        return record
