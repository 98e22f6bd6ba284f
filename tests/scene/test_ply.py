"""The PLY reader and writer: exact round trips, byte orders, and clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from humanise.errors import UserError
from humanise.scene.ply import read_ply, write_ply


def _cloud(rng: np.random.Generator, n: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """float32-representable vertices and normals, and colours."""
    vertices = rng.normal(size=(n, 3)).astype(np.float32).astype(np.float64)
    normals = rng.normal(size=(n, 3)).astype(np.float32).astype(np.float64)
    colors = rng.integers(0, 256, size=(n, 3)).astype(np.uint8)
    return vertices, normals, colors


def test_ascii_with_a_quad_is_read_exactly_and_fanned(tmp_path: Path) -> None:
    path = tmp_path / "a.ply"
    path.write_text(
        "ply\nformat ascii 1.0\ncomment hand written\nelement vertex 5\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0 0 0 1 255 0 0\n1 0 0 0 0 1 0 255 0\n1 1 0 0 0 1 0 0 255\n"
        "0 1 0 0 0 1 10 20 30\n0.5 0.5 1.25 0 0 1 1 2 3\n"
        "3 0 1 4\n4 0 1 2 3\n"
    )
    mesh = read_ply(path)
    np.testing.assert_array_equal(mesh.vertices[4], [0.5, 0.5, 1.25])
    np.testing.assert_array_equal(mesh.colors[3], [10, 20, 30])
    assert mesh.colors.dtype == np.uint8 and mesh.vertices.dtype == np.float64
    np.testing.assert_array_equal(mesh.normals, np.tile([0.0, 0.0, 1.0], (5, 1)))
    # the triangle, then the quad as the fan (0 1 2), (0 2 3)
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 4], [0, 1, 2], [0, 2, 3]])


def test_ascii_round_trip_of_generated_data(tmp_path: Path, rng: np.random.Generator) -> None:
    vertices, _, colors = _cloud(rng)
    faces = rng.integers(0, len(vertices), size=(30, 3))
    lines = ["ply", "format ascii 1.0", f"element vertex {len(vertices)}",
             "property double x", "property double y", "property double z",
             "property uchar red", "property uchar green", "property uchar blue",
             f"element face {len(faces)}", "property list uchar int vertex_index", "end_header"]
    lines += [" ".join([*(repr(float(v)) for v in p), *(str(int(c)) for c in col)])
              for p, col in zip(vertices, colors, strict=True)]
    lines += ["3 " + " ".join(str(i) for i in f) for f in faces]
    path = tmp_path / "g.ply"
    path.write_text("\n".join(lines) + "\n")
    mesh = read_ply(path)
    np.testing.assert_array_equal(mesh.vertices, vertices)
    np.testing.assert_array_equal(mesh.colors, colors)
    np.testing.assert_array_equal(mesh.faces, faces)
    assert mesh.normals is None


def test_binary_round_trip_in_scannet_layout(tmp_path: Path, rng: np.random.Generator) -> None:
    vertices, normals, colors = _cloud(rng)
    faces = rng.integers(0, len(vertices), size=(25, 3))
    path = write_ply(tmp_path / "m.ply", vertices, colors=colors, faces=faces)
    mesh = read_ply(path)
    np.testing.assert_array_equal(mesh.vertices, vertices)
    np.testing.assert_array_equal(mesh.colors, colors)
    np.testing.assert_array_equal(mesh.faces, faces)
    assert mesh.normals is None
    data = path.read_bytes()
    header = data[: data.index(b"end_header\n") + len(b"end_header\n")].decode()
    assert header.splitlines()[:2] == ["ply", "format binary_little_endian 1.0"]
    assert [line for line in header.splitlines() if line.startswith("property")] == [
        "property float x", "property float y", "property float z", "property uchar red",
        "property uchar green", "property uchar blue", "property uchar alpha",
        "property list uchar int vertex_indices"]
    # 3 floats + 4 bytes per vertex, 1 byte + 3 ints per face
    assert len(data) == len(header) + 16 * len(vertices) + 13 * len(faces)
    assert [p.name for p in tmp_path.iterdir()] == ["m.ply"]  # no temporary file left


def test_binary_round_trip_with_normals_and_no_faces(tmp_path: Path,
                                                     rng: np.random.Generator) -> None:
    vertices, normals, colors = _cloud(rng)
    mesh = read_ply(write_ply(tmp_path / "p.ply", vertices, colors=colors, normals=normals))
    np.testing.assert_array_equal(mesh.normals, normals)
    np.testing.assert_array_equal(mesh.vertices, vertices)
    assert mesh.faces.shape == (0, 3)


def test_big_endian_with_doubles_and_mixed_polygons(tmp_path: Path,
                                                    rng: np.random.Generator) -> None:
    vertices = rng.normal(size=(6, 3))
    header = ("ply\nformat binary_big_endian 1.0\nelement vertex 6\n"
              "property double x\nproperty double y\nproperty double z\n"
              "element face 2\nproperty list uchar uint vertex_index\nend_header\n")
    body = vertices.astype(">f8").tobytes()
    body += np.uint8(3).tobytes() + np.array([5, 4, 3], ">u4").tobytes()
    body += np.uint8(4).tobytes() + np.array([0, 1, 2, 3], ">u4").tobytes()
    path = tmp_path / "be.ply"
    path.write_bytes(header.encode() + body)
    mesh = read_ply(path)
    np.testing.assert_array_equal(mesh.vertices, vertices)
    np.testing.assert_array_equal(mesh.faces, [[5, 4, 3], [0, 1, 2], [0, 2, 3]])
    assert mesh.colors is None


def test_truncated_binary_names_the_file_and_the_counts(tmp_path: Path,
                                                        rng: np.random.Generator) -> None:
    vertices, _, colors = _cloud(rng, n=1000)
    path = write_ply(tmp_path / "t.ply", vertices, colors=colors)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) - 16 * 588])  # 412 whole vertices left
    with pytest.raises(UserError, match="expected 1000 vertices, file ends after 412") as info:
        read_ply(path)
    assert str(path) in str(info.value)


def test_truncated_faces_and_truncated_ascii(tmp_path: Path, rng: np.random.Generator) -> None:
    vertices, _, colors = _cloud(rng)
    faces = rng.integers(0, len(vertices), size=(10, 3))
    path = write_ply(tmp_path / "f.ply", vertices, colors=colors, faces=faces)
    path.write_bytes(path.read_bytes()[:-20])
    with pytest.raises(UserError, match="truncated PLY: expected 10 faces, file ends after 8"):
        read_ply(path)
    ascii_path = tmp_path / "a.ply"
    ascii_path.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                          "property float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n")
    with pytest.raises(UserError, match="expected 3 vertices, file ends after 2"):
        read_ply(ascii_path)


@pytest.mark.parametrize(("face_header", "message"), [
    ("property int vertex_indices", "'vertex_indices' is not a list"),
    ("property list uchar int corners", "no 'vertex_indices' list property"),
    ("property list float int vertex_indices", "list count must be an integer"),
    ("property list uchar float vertex_indices", "non-integer indices"),
])
def test_wrong_face_property_is_a_user_error(tmp_path: Path, face_header: str,
                                             message: str) -> None:
    path = tmp_path / "w.ply"
    path.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                    "property float y\nproperty float z\nelement face 1\n"
                    f"{face_header}\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    with pytest.raises(UserError, match=message) as info:
        read_ply(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(("text", "message"), [
    ("solid stl\n", "not a PLY file"),
    ("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no 'end_header'"),
    ("ply\nformat ascii 2.0 x\nend_header\n", "unsupported PLY format"),
    ("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
     "end_header\n0 0\n", "lacks z"),
    ("ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n0\n",
     "unknown PLY property type 'quad'"),
    ("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
     "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
     "0 0 0\n3 0 1 2\n", "references vertex 2 but the file has 1 vertices"),
    ("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
     "property float z\nend_header\n0 zero 0\n", "bad number"),
])
def test_malformed_files_are_user_errors(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.ply"
    path.write_text(text)
    with pytest.raises(UserError, match=message):
        read_ply(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(UserError, match="PLY file not found"):
        read_ply(tmp_path / "nope.ply")
