"""File input and output shared by the readers and writers.

Writes are atomic: a crash never leaves a half-written file that a later run trusts, and a
file that cannot be written is a ``UserError`` naming it. Reads of ``.npy`` files and
``.npz`` archives never unpickle and check every array's size from its header before
allocating it; ``Fields`` and ``check_finite`` check types, shapes, finiteness and ranges
so that readers report a bad field in one line instead of failing later in the numerics.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
import zipfile
import zlib
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import IO

import numpy as np

from humanise.errors import UserError, WriteError

MAX_ARRAY_BYTES = 1 << 30  # no file the tools read needs a larger array; larger is damage
_NPY_MAGIC = b"\x93NUMPY"
# what zipfile, zlib and numpy raise on damaged archives (checked by the fuzz tests)
_ARCHIVE_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError,
                   NotImplementedError, RuntimeError)


# ---------------------------------------------------------------------------------------------
# writing


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    The temporary file keeps the target's suffix, so writers that pick a format from the
    suffix (``np.savez`` adds ``.npz``, image writers) behave as for the final name. An
    ``OSError`` (a read-only folder, a full disk) becomes a ``WriteError`` naming ``path``,
    the cause and what to do; the temporary file is removed.
    """
    path = Path(path)
    tmp: Path | None = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}",
                                        dir=path.parent)
        os.close(fd)
        tmp = Path(tmp_name)
        yield tmp
        # mkstemp makes the file private (0600): give it what a plain open would (umask)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as error:
        raise WriteError.of(error, path) from None
    finally:
        if tmp is not None and tmp.exists():
            with contextlib.suppress(OSError):
                tmp.unlink()


def check_writable_folder(path: str | Path) -> None:
    """``UserError`` unless ``path`` is, or can become, a folder we may write into (nothing
    is made: the writers make the missing folders)."""
    path = Path(path)
    if not str(path):
        raise UserError("expected a folder to write into", path)
    if path.exists() and not path.is_dir():
        raise UserError("is a file, expected a folder", path)
    check_writable_under(path, path)


def check_writable_under(start: Path, shown: Path) -> None:
    """The nearest existing folder at or above ``start`` must be a writable folder; errors
    name ``shown`` (what the user asked to write)."""
    folder = start.absolute()
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise UserError(f"cannot write under {folder}: it is a file, not a folder", shown)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UserError(f"cannot write into {folder}: permission denied", shown)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


# ---------------------------------------------------------------------------------------------
# reading .npy arrays and .npz archives


def read_npz(path: str | Path, what: str = "file", *, keys: tuple[str, ...] | None = None,
             skip_pickled: bool = False) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz`` archive (only ``keys`` when given), read without pickle.

    Each array's header is read first and its size checked against the archive member and
    ``MAX_ARRAY_BYTES``, so a damaged header cannot make us allocate gigabytes. Arrays of
    Python objects are an error, or left out with ``skip_pickled`` (AMASS files carry some).

    Raises:
        UserError: a missing file, one that is not an ``.npz`` archive (a ``.npy`` array
            under that name, an empty file), a damaged archive or array.
    """
    path = Path(path)
    _check_is_archive(path, what)
    try:
        with zipfile.ZipFile(path) as archive:
            members = {name[:-4]: name for name in archive.namelist() if name.endswith(".npy")}
            wanted = members if keys is None else {k: members[k] for k in keys if k in members}
            arrays = {}
            for key, name in wanted.items():
                with archive.open(name) as member:
                    size = archive.getinfo(name).file_size
                    if not _header_fits(member, size, f"array {key!r}", path, skip_pickled):
                        continue
                with archive.open(name) as member:
                    arrays[key] = np.lib.format.read_array(member, allow_pickle=False)
            return arrays
    except _ARCHIVE_ERRORS as error:
        raise UserError(f"cannot read {what}: damaged .npz archive ({_reason(error)})",
                        path) from None


def read_npy(path: str | Path, what: str = "file") -> np.ndarray:
    """The array of a ``.npy`` file, read without pickle after the checks of ``read_npz``."""
    path = Path(path)
    _check_file(path, what)
    try:
        with path.open("rb") as handle:
            _header_fits(handle, path.stat().st_size, "the array", path, skip_pickled=False)
            handle.seek(0)
            return np.lib.format.read_array(handle, allow_pickle=False)
    except _ARCHIVE_ERRORS as error:
        raise UserError(f"cannot read {what}: not a readable .npy file ({_reason(error)})",
                        path) from None


def _check_file(path: Path, what: str) -> None:
    if not path.is_file():
        raise UserError("no such file" if not path.exists() else f"expected a {what}, found "
                        "a folder", path)


def _check_is_archive(path: Path, what: str) -> None:
    _check_file(path, what)
    try:
        with path.open("rb") as handle:
            start = handle.read(len(_NPY_MAGIC))
    except OSError as error:
        raise UserError(f"cannot read {what} ({error.strerror or error})", path) from None
    if start == _NPY_MAGIC:
        raise UserError(f"cannot read {what}: a single .npy array, not an .npz archive", path)
    if not zipfile.is_zipfile(path):
        raise UserError(f"cannot read {what}: not an .npz archive"
                        + (" (the file is empty)" if not start else ""), path)


def _header_fits(handle: IO[bytes], size: int, label: str, path: Path,
                 skip_pickled: bool) -> bool:
    """Check the ``.npy`` header at the start of ``handle`` (``size`` bytes in all) before
    the array is allocated: False for a pickled array to skip, else True or ``UserError``."""
    version = np.lib.format.read_magic(handle)
    if version == (1, 0):
        shape, _, dtype = np.lib.format.read_array_header_1_0(handle)
    elif version == (2, 0):
        shape, _, dtype = np.lib.format.read_array_header_2_0(handle)
    else:
        raise UserError(f"{label}: unsupported .npy version {version}", path)
    if dtype.hasobject:
        if skip_pickled:
            return False
        raise UserError(f"{label} holds pickled Python objects, which are not read", path)
    nbytes = math.prod(shape) * dtype.itemsize
    if nbytes > MAX_ARRAY_BYTES:
        raise UserError(f"{label} claims shape {shape} ({nbytes:.3g} bytes), over the "
                        f"{MAX_ARRAY_BYTES >> 20} MiB limit", path)
    stored = size - handle.tell()
    if stored < nbytes:
        raise UserError(f"{label} claims shape {shape} but holds only {stored} of {nbytes} "
                        "bytes", path)
    return True


def _reason(error: BaseException) -> str:
    """An exception as a short phrase for a one-line message."""
    text = " ".join(str(error).split())[:160]
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


# ---------------------------------------------------------------------------------------------
# checking values and fields


def check_finite(values: np.ndarray, what: str, path: Path | str | None,
                 limit: float = math.inf) -> None:
    """``UserError`` unless every one of ``values`` is finite and within ``±limit``."""
    values = np.asarray(values)
    if not np.isfinite(values).all():
        raise UserError(f"{what} hold non-finite values (NaN or infinity)", path)
    if values.size and np.abs(values).max() > limit:
        raise UserError(f"{what} reach {np.abs(values).max():.3g}, beyond the limit of "
                        f"{limit:g}", path)


_KINDS = {"number": "iuf", "integer": "iu", "text": "U"}
Shape = tuple[int | str, ...]  # an int fixes a dimension, a name binds it across fields


class Fields:
    """The arrays of one file, checked field by field as a format declares them.

    Named dimensions (``"N"``, ``"K"``) bind on first use, so later fields must agree
    (``colors`` has as many rows as ``points``). Every failed check is a ``UserError``
    naming the file and the field.
    """

    def __init__(self, arrays: Mapping[str, np.ndarray], path: Path, format_name: str):
        self.arrays = arrays
        self.path = path
        self.format_name = format_name
        self.dims: dict[str, int] = {}

    def require(self, keys: tuple[str, ...]) -> None:
        missing = [k for k in keys if k not in self.arrays]
        if missing:
            raise UserError(f"not a {self.format_name} file: missing {', '.join(missing)}",
                            self.path)

    def has(self, key: str) -> bool:
        return key in self.arrays

    def array(self, key: str, shape: Shape | None, kind: str = "number", *,
              low: float = -math.inf, high: float = math.inf,
              allow_nan: bool = False) -> np.ndarray:
        """Field ``key``, of ``shape`` (None: any) and ``kind`` (number, integer, text);
        numbers must be finite (NaN too with ``allow_nan``) and within ``[low, high]``."""
        value = self.arrays[key]
        if value.dtype.kind not in _KINDS[kind]:
            raise self.error(key, f"has dtype {value.dtype}, expected {kind}s")
        if shape is not None:
            self._check_shape(key, value, shape)
        if kind != "text" and value.size:
            self._check_values(key, value, low, high, allow_nan)
        return value

    def scalar(self, key: str, kind: str = "number", *, low: float = -math.inf,
               high: float = math.inf) -> np.ndarray:
        return self.array(key, (), kind, low=low, high=high)

    def text(self, key: str, default: str = "") -> str:
        return str(self.scalar(key, "text")) if key in self.arrays else default

    def dim(self, name: str) -> int:
        return self.dims[name]

    def error(self, key: str, problem: str) -> UserError:
        return UserError(f"field {key!r} {problem}", self.path)

    def _check_shape(self, key: str, value: np.ndarray, shape: Shape) -> None:
        expected = "[" + ", ".join(str(d) for d in shape) + "]"
        if value.ndim != len(shape):
            raise self.error(key, f"has shape {list(value.shape)}, expected {expected}")
        for size, want in zip(value.shape, shape, strict=True):
            if isinstance(want, str):
                bound = self.dims.setdefault(want, size)
                if size != bound:
                    raise self.error(key, f"has shape {list(value.shape)}, expected "
                                          f"{expected} with {want} = {bound}")
            elif size != want:
                raise self.error(key, f"has shape {list(value.shape)}, expected {expected}")

    def _check_values(self, key: str, value: np.ndarray, low: float, high: float,
                      allow_nan: bool) -> None:
        numbers = value[~np.isnan(value)] if allow_nan and value.dtype.kind == "f" else value
        if numbers.dtype.kind == "f" and not np.isfinite(numbers).all():
            raise self.error(key, "holds non-finite values (NaN or infinity)")
        if numbers.size and (numbers.min() < low or numbers.max() > high):
            raise self.error(key, f"holds values outside [{low:g}, {high:g}] "
                                  f"(from {numbers.min():g} to {numbers.max():g})")


def write_npz(path: str | Path, arrays: dict[str, np.ndarray], level: int = 1) -> None:
    """Write ``arrays`` as an ``.npz`` archive (what ``np.load`` and ``read_npz`` read),
    atomically, deflated at zlib ``level``: level 1 is about four times faster than
    ``np.savez_compressed``'s 6, for files a few percent larger."""
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED,
                                                   compresslevel=level) as archive:
        for name, value in arrays.items():
            with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)
