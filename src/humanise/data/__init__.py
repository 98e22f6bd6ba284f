"""Reading synthesised datasets (``open_dataset``) and checking them (``report``)."""

from humanise.data.dataset import Dataset, open_dataset

__all__ = ["Dataset", "open_dataset"]
