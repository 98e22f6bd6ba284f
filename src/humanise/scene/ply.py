"""A small, strict PLY reader and writer (numpy only).

Reads ``ascii``, ``binary_little_endian`` and ``binary_big_endian`` files with a ``vertex``
element (``x, y, z``; optional ``red, green, blue[, alpha]`` uchar; optional ``nx, ny, nz``)
and an optional ``face`` element (a list property ``vertex_indices`` or ``vertex_index``).
Other elements are parsed and ignored. Polygons are triangulated as fans.

Writes the layout of ScanNet's ``*_vh_clean_2.ply``: binary little endian, ``x, y, z``
float32 (then ``nx, ny, nz`` float32 when given), ``red, green, blue, alpha`` uchar, and
faces as ``property list uchar int vertex_indices``.

Every problem with a file (bad header, truncation, wrong properties, bad indices) raises a
``UserError`` that names the file.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from jaxtyping import Float, Int

from humanise.errors import UserError
from humanise.io_utils import atomic_path, check_finite
from humanise.scene.types import check_coordinates

# PLY type names (both spellings) -> numpy type codes without byte order.
_TYPES: dict[str, str] = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_FORMATS = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}
_FACE_LISTS = ("vertex_indices", "vertex_index")


@dataclass(frozen=True)
class PlyMesh:
    """The contents of a PLY file.

    Attributes:
        vertices: ``[V, 3]`` float64 positions.
        colors: ``[V, 3]`` uint8 RGB, or None when the file has no colours.
        normals: ``[V, 3]`` float64 normals as stored, or None.
        faces: ``[F, 3]`` int64 vertex indices of triangles (``[0, 3]`` for a point cloud).
    """

    vertices: Float[np.ndarray, "V 3"]
    colors: Int[np.ndarray, "V 3"] | None
    normals: Float[np.ndarray, "V 3"] | None
    faces: Int[np.ndarray, "F 3"]


@dataclass(frozen=True)
class _Property:
    name: str
    dtype: str  # numpy code of the value (items, for a list)
    count_dtype: str | None = None  # numpy code of a list's count; None for a scalar

    @property
    def is_list(self) -> bool:
        return self.count_dtype is not None


@dataclass(frozen=True)
class _Element:
    name: str
    count: int
    properties: tuple[_Property, ...]


# ---------------------------------------------------------------------------------------------
# reading


def read_ply(path: str | Path) -> PlyMesh:
    """Read a PLY mesh or point cloud; see the module docstring for what is accepted."""
    path = Path(path)
    if not path.is_file():
        raise UserError("PLY file not found", path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise UserError(f"cannot read PLY file ({error.strerror or error})", path) from None
    fmt, elements, body_start = _parse_header(data, path)
    if fmt == "ascii":
        values = _read_ascii(data[body_start:], elements, path)
    else:
        values = _read_binary(data, body_start, _FORMATS[fmt], elements, path)
    return _assemble(elements, values, path)


def _parse_header(data: bytes, path: Path) -> tuple[str, list[_Element], int]:
    """The format, the elements and the byte offset where the body starts."""
    if not re.match(rb"ply\r?\n", data):
        raise UserError("not a PLY file (it does not start with 'ply')", path)
    match = re.search(rb"end_header[ \t]*\r?\n", data)
    if match is None:
        raise UserError("malformed PLY header: no 'end_header' line", path)
    try:
        lines = data[: match.start()].decode("ascii").splitlines()[1:]
    except UnicodeDecodeError:
        raise UserError("malformed PLY header: not ASCII text", path) from None
    fmt = None
    elements: list[tuple[str, int, list[_Property]]] = []
    for line in lines:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            if len(words) != 3 or words[1] not in _FORMATS:
                raise UserError(f"unsupported PLY format line '{line.strip()}'", path)
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise UserError(f"malformed PLY element line '{line.strip()}'", path)
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property":
            if not elements:
                raise UserError("malformed PLY header: a property before any element", path)
            elements[-1][2].append(_parse_property(words, line, path))
        else:
            raise UserError(f"malformed PLY header line '{line.strip()}'", path)
    if fmt is None:
        raise UserError("malformed PLY header: no 'format' line", path)
    return fmt, [_Element(n, c, tuple(p)) for n, c, p in elements], match.end()


def _parse_property(words: list[str], line: str, path: Path) -> _Property:
    def code(name: str) -> str:
        if name not in _TYPES:
            raise UserError(f"unknown PLY property type '{name}' in '{line.strip()}'", path)
        return _TYPES[name]

    if len(words) == 3:
        return _Property(words[2], code(words[1]))
    if len(words) == 5 and words[1] == "list":
        count = code(words[2])
        if count[0] == "f":
            raise UserError(f"PLY list count must be an integer type in '{line.strip()}'", path)
        return _Property(words[4], code(words[3]), count)
    raise UserError(f"malformed PLY property line '{line.strip()}'", path)


# Parsed element data: scalar properties -> [count] arrays, list properties -> [count, k]
# arrays when every row has k items, else a list of 1-d arrays.
_Values = dict[str, dict[str, np.ndarray | list[np.ndarray]]]


def _truncated(element: _Element, rows: int, path: Path) -> UserError:
    plural = {"vertex": "vertices"}.get(element.name, element.name + "s")
    return UserError(f"truncated PLY: expected {element.count} {plural}, file ends after {rows}",
                     path)


def _read_binary(data: bytes, offset: int, order: str, elements: list[_Element],
                 path: Path) -> _Values:
    values: _Values = {}
    for element in elements:
        values[element.name], offset = _read_binary_element(data, offset, order, element, path)
    return values


def _read_binary_element(data: bytes, offset: int, order: str, element: _Element,
                         path: Path) -> tuple[dict, int]:
    """One element's values and the offset after it. Lists whose rows all have the first
    row's lengths (triangle meshes) are read in one vectorised pass."""
    if not element.properties:  # nothing stored per row
        return {}, offset
    lengths = _first_row_list_lengths(data, offset, order, element, path)
    fields: list[tuple] = []
    for prop in element.properties:
        if prop.is_list:
            fields.append((f"{prop.name}#count", order + str(prop.count_dtype)))
            fields.append((prop.name, order + prop.dtype, (lengths[prop.name],)))
        else:
            fields.append((prop.name, order + prop.dtype))
    dtype = np.dtype(fields)
    available = (len(data) - offset) // dtype.itemsize if dtype.itemsize else element.count
    rows = np.frombuffer(data, dtype, count=min(element.count, available), offset=offset)
    uniform = all(np.all(rows[f"{p.name}#count"] == lengths[p.name])
                  for p in element.properties if p.is_list)
    if uniform:
        if len(rows) < element.count:
            raise _truncated(element, len(rows), path)
        out = {p.name: rows[p.name].astype(rows.dtype[p.name].base.newbyteorder("="))
               for p in element.properties}
        return out, offset + element.count * dtype.itemsize
    return _read_binary_rows(data, offset, order, element, path)


def _first_row_list_lengths(data: bytes, offset: int, order: str, element: _Element,
                            path: Path) -> dict[str, int]:
    lengths: dict[str, int] = {}
    if element.count == 0:
        return {p.name: 0 for p in element.properties if p.is_list}
    for prop in element.properties:
        if prop.is_list:
            count_dtype = np.dtype(order + str(prop.count_dtype))
            if offset + count_dtype.itemsize > len(data):
                raise _truncated(element, 0, path)
            lengths[prop.name] = int(np.frombuffer(data, count_dtype, 1, offset)[0])
            if lengths[prop.name] < 0:
                raise UserError(f"malformed PLY: negative list count in {element.name}", path)
            offset += count_dtype.itemsize + lengths[prop.name] * np.dtype(prop.dtype).itemsize
        else:
            offset += np.dtype(prop.dtype).itemsize
    return lengths


def _read_binary_rows(data: bytes, offset: int, order: str, element: _Element,
                      path: Path) -> tuple[dict, int]:
    """The slow path, row by row, for lists of varying length (polygon meshes)."""
    out: dict[str, list] = {p.name: [] for p in element.properties}
    for row in range(element.count):
        for prop in element.properties:
            try:
                if prop.is_list:
                    count_dtype = np.dtype(order + str(prop.count_dtype))
                    n = int(np.frombuffer(data, count_dtype, 1, offset)[0])
                    if n < 0:
                        raise UserError(f"malformed PLY: negative list count in {element.name}",
                                        path)
                    offset += count_dtype.itemsize
                    item = np.dtype(order + prop.dtype)
                    out[prop.name].append(np.frombuffer(data, item, n, offset).astype(prop.dtype))
                    offset += n * item.itemsize
                else:
                    item = np.dtype(order + prop.dtype)
                    out[prop.name].append(np.frombuffer(data, item, 1, offset)[0])
                    offset += item.itemsize
            except ValueError:  # numpy: buffer is smaller than requested size
                raise _truncated(element, row, path) from None
    return {p.name: out[p.name] if p.is_list else np.array(out[p.name], dtype=p.dtype)
            for p in element.properties}, offset


def _read_ascii(body: bytes, elements: list[_Element], path: Path) -> _Values:
    tokens = body.split()
    pos = 0
    values: _Values = {}
    for element in elements:
        values[element.name], pos = _read_ascii_element(tokens, pos, element, path)
    return values


def _read_ascii_element(tokens: list[bytes], pos: int, element: _Element,
                        path: Path) -> tuple[dict, int]:
    """Like ``_read_binary_element``: one vectorised pass when list lengths are uniform."""
    lengths: dict[str, int] = {}
    width = 0
    for prop in element.properties:
        if prop.is_list:
            if element.count and pos + width >= len(tokens):
                raise _truncated(element, 0, path)
            lengths[prop.name] = _ascii_int(tokens[pos + width], path) if element.count else 0
            width += 1 + lengths[prop.name]
        else:
            width += 1
    available = (len(tokens) - pos) // width if width else element.count
    rows = min(element.count, available)
    table = np.array(tokens[pos: pos + rows * width]).reshape(rows, width)
    if not _ascii_uniform(table, element, lengths):
        return _read_ascii_rows(tokens, pos, element, path)
    out: dict = {}
    col = 0
    for prop in element.properties:
        if prop.is_list:
            col += 1  # the count, checked above
            out[prop.name] = _ascii_column(table[:, col: col + lengths[prop.name]], prop.dtype,
                                           path)
            col += lengths[prop.name]
        else:
            out[prop.name] = _ascii_column(table[:, col], prop.dtype, path)
            col += 1
    if rows < element.count:
        raise _truncated(element, rows, path)
    return out, pos + element.count * width


def _ascii_uniform(table: np.ndarray, element: _Element, lengths: dict[str, int]) -> bool:
    """Whether every row's list counts equal the first row's (so the table is aligned)."""
    col = 0
    for prop in element.properties:
        if prop.is_list:
            expected = str(lengths[prop.name]).encode()
            if not np.all(table[:, col] == expected):
                return False
            col += 1 + lengths[prop.name]
        else:
            col += 1
    return True


def _read_ascii_rows(tokens: list[bytes], pos: int, element: _Element,
                     path: Path) -> tuple[dict, int]:
    out: dict[str, list] = {p.name: [] for p in element.properties}
    for row in range(element.count):
        for prop in element.properties:
            n = 1
            if prop.is_list:
                if pos >= len(tokens):
                    raise _truncated(element, row, path)
                n = _ascii_int(tokens[pos], path)
                pos += 1
            if pos + n > len(tokens):
                raise _truncated(element, row, path)
            items = _ascii_column(np.array(tokens[pos: pos + n]), prop.dtype, path)
            out[prop.name].append(items if prop.is_list else items[0])
            pos += n
    return {p.name: out[p.name] if p.is_list else np.array(out[p.name], dtype=p.dtype)
            for p in element.properties}, pos


def _ascii_int(token: bytes, path: Path) -> int:
    try:
        value = int(token)
    except ValueError:
        raise UserError(f"malformed PLY: expected a list count, got '{token[:20]!r}'",
                        path) from None
    if value < 0:
        raise UserError(f"malformed PLY: negative list count {value}", path)
    return value


def _ascii_column(tokens: np.ndarray, code: str, path: Path) -> np.ndarray:
    try:
        if code[0] == "f":
            with np.errstate(over="ignore"):  # 1e39 as float32 is inf, refused later
                return tokens.astype(np.float64).astype(code)
        return tokens.astype(np.int64).astype(code)
    except (ValueError, OverflowError) as error:
        raise UserError(f"malformed PLY: bad number ({error})", path) from None


# ---------------------------------------------------------------------------------------------
# assembling


def _assemble(elements: list[_Element], values: _Values, path: Path) -> PlyMesh:
    by_name = {e.name: e for e in elements}
    if "vertex" not in by_name:
        raise UserError("PLY has no 'vertex' element", path)
    vertex = values["vertex"]
    props = {p.name: p for p in by_name["vertex"].properties}
    missing = [axis for axis in "xyz" if axis not in props]
    if missing:
        raise UserError(f"PLY vertex element lacks {', '.join(missing)}", path)
    for name in props:
        if props[name].is_list and name in ("x", "y", "z", "nx", "ny", "nz", "red", "green",
                                             "blue"):
            raise UserError(f"PLY vertex property '{name}' is a list", path)
    with np.errstate(invalid="ignore"):  # damaged bodies hold signalling NaNs: checked next
        vertices = np.stack([np.asarray(vertex[a], dtype=np.float64) for a in "xyz"], axis=1)
    check_coordinates(vertices, "PLY vertex positions", path)
    colors = None
    if all(c in props for c in ("red", "green", "blue")):
        if any(props[c].dtype != "u1" for c in ("red", "green", "blue")):
            raise UserError("PLY colours must be uchar (red, green, blue)", path)
        colors = np.stack([np.asarray(vertex[c]) for c in ("red", "green", "blue")], 1)
    normals = None
    if all(n in props for n in ("nx", "ny", "nz")):
        with np.errstate(invalid="ignore"):
            normals = np.stack([np.asarray(vertex[n], dtype=np.float64)
                                for n in ("nx", "ny", "nz")], axis=1)
        check_finite(normals, "PLY normals", path)
    faces = np.zeros((0, 3), dtype=np.int64)
    if "face" in by_name:
        faces = _faces(by_name["face"], values["face"], len(vertices), path)
    return PlyMesh(vertices, colors.astype(np.uint8) if colors is not None else None, normals,
                   faces)


def _faces(element: _Element, values: dict, num_vertices: int, path: Path) -> np.ndarray:
    """``[F, 3]`` triangles from the face element (polygons as fans), indices checked."""
    props = {p.name: p for p in element.properties}
    name = next((n for n in _FACE_LISTS if n in props), None)
    if name is None:
        raise UserError("PLY face element has no 'vertex_indices' list property", path)
    if not props[name].is_list:
        raise UserError(f"PLY face property '{name}' is not a list", path)
    if props[name].dtype[0] == "f":
        raise UserError(f"PLY face property '{name}' has non-integer indices", path)
    lists = values[name]
    if element.count == 0:
        return np.zeros((0, 3), np.int64)
    if isinstance(lists, np.ndarray):  # every face has the same number of corners
        if lists.shape[1] < 3:
            raise UserError(f"PLY has faces with {lists.shape[1]} corners", path)
        faces = _fan(lists.astype(np.int64))
    else:
        short = [len(f) for f in lists if len(f) < 3]
        if short:
            raise UserError(f"PLY has faces with {short[0]} corners", path)
        faces = np.concatenate([_fan(np.asarray(f, np.int64)[None]) for f in lists]) \
            if lists else np.zeros((0, 3), np.int64)
    if len(faces) and (faces.min() < 0 or faces.max() >= num_vertices):
        bad = int(faces.max() if faces.max() >= num_vertices else faces.min())
        raise UserError(f"PLY face references vertex {bad} but the file has {num_vertices} "
                        "vertices", path)
    return faces


def _fan(polygons: Int[np.ndarray, "F K"]) -> Int[np.ndarray, "G 3"]:
    """Triangulate ``[F, K]`` convex polygons as fans around their first corner."""
    k = polygons.shape[1]
    if k == 3:
        return polygons
    tris = [polygons[:, [0, i, i + 1]] for i in range(1, k - 1)]
    # keep each polygon's triangles together
    return np.stack(tris, axis=1).reshape(-1, 3)


# ---------------------------------------------------------------------------------------------
# writing


def write_ply(
    path: str | Path,
    vertices: Float[np.ndarray, "V 3"],
    colors: Int[np.ndarray, "V 3"] | None = None,
    faces: Int[np.ndarray, "F 3"] | None = None,
    normals: Float[np.ndarray, "V 3"] | None = None,
) -> Path:
    """Write a binary little-endian PLY in ScanNet's ``*_vh_clean_2.ply`` layout, atomically.

    Vertices (and normals) are stored as float32; colours default to grey 128 and get
    alpha 255; ``faces`` (triangles) may be None for a point cloud (zero faces).
    """
    path = Path(path)
    vertices = np.asarray(vertices)
    n = len(vertices)
    faces = np.zeros((0, 3), np.int64) if faces is None else np.asarray(faces)
    colors = np.full((n, 3), 128, np.uint8) if colors is None else np.asarray(colors)
    if vertices.shape != (n, 3) or colors.shape != (n, 3) or faces.ndim != 2 \
            or faces.shape[1] != 3 or (normals is not None and np.shape(normals) != (n, 3)):
        raise ValueError("write_ply: vertices, colors and normals must be [V, 3], faces [F, 3]")
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if normals is not None:
        fields += [("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4")]
    fields += [("red", "u1"), ("green", "u1"), ("blue", "u1"), ("alpha", "u1")]
    rows = np.empty(n, dtype=np.dtype(fields))
    for i, axis in enumerate("xyz"):
        rows[axis] = vertices[:, i]
        if normals is not None:
            rows["n" + axis] = np.asarray(normals)[:, i]
    for i, channel in enumerate(("red", "green", "blue")):
        rows[channel] = colors[:, i]
    rows["alpha"] = 255
    face_rows = np.empty(len(faces), dtype=np.dtype([("n", "u1"), ("v", "<i4", (3,))]))
    face_rows["n"] = 3
    face_rows["v"] = faces
    header = ["ply", "format binary_little_endian 1.0", "comment written by humanise",
              f"element vertex {n}"]
    header += [f"property {'float' if code == '<f4' else 'uchar'} {name}" for name, code in fields]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices",
               "end_header"]
    with atomic_path(path) as tmp, tmp.open("wb") as handle:
        handle.write(("\n".join(header) + "\n").encode("ascii"))
        handle.write(rows.tobytes())
        handle.write(face_rows.tobytes())
    return path
