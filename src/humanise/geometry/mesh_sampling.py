"""Triangle meshes: area-weighted surface sampling and vertex normals."""

from __future__ import annotations

import numpy as np
from jaxtyping import Float, Int


def triangle_areas(vertices: Float[np.ndarray, "V 3"],
                   faces: Int[np.ndarray, "F 3"]) -> Float[np.ndarray, " F"]:
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def sample_surface(
    vertices: Float[np.ndarray, "V 3"],
    faces: Int[np.ndarray, "F 3"],
    count: int,
    rng: np.random.Generator,
) -> tuple[Float[np.ndarray, "N 3"], Int[np.ndarray, " N"], Float[np.ndarray, "N 3"]]:
    """``count`` points uniformly distributed over the surface (area-weighted).

    Returns the points, the face each lies on and that face's unit normal.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    areas = triangle_areas(vertices, faces)
    total = areas.sum()
    if count <= 0 or total <= 0:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros((0, 3))
    face_ids = rng.choice(len(faces), size=count, p=areas / total)
    u, v = rng.random(count), rng.random(count)
    flip = u + v > 1  # fold the unit square onto the triangle
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    a, b, c = (vertices[faces[face_ids, i]] for i in range(3))
    points = a + u[:, None] * (b - a) + v[:, None] * (c - a)
    normals = np.cross(b - a, c - a)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    return points, face_ids, normals


def vertex_normals(vertices: Float[np.ndarray, "V 3"],
                   faces: Int[np.ndarray, "F 3"]) -> Float[np.ndarray, "V 3"]:
    """``[V, 3]`` area-weighted unit vertex normals (zero for vertices on no face)."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    face_normals = np.cross(b - a, c - a)  # length = twice the area: the weighting we want
    normals = np.zeros_like(vertices, dtype=np.float64)
    for corner in range(3):
        for axis in range(3):
            normals[:, axis] += np.bincount(faces[:, corner], face_normals[:, axis],
                                            minlength=len(vertices))
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 1e-20)
