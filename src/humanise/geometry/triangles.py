"""Points against triangle meshes: closest points on triangles and signed distances.

``signed_distance`` answers "how deep inside the body is this scene point" without the
nearest-vertex shortcut, which on a coarse mesh calls points centimetres outside a calf
"inside" when the nearest vertex sits on a tilted facet: the closest point on the surface
is searched over the triangles around the nearest vertices, and the sign comes from the
closest triangle's normal (of the equally close ones at an edge or a corner, the one the
point lies most squarely in front of or behind).
"""

from __future__ import annotations

import numpy as np
from jaxtyping import Float, Int
from scipy.spatial import cKDTree


def closest_on_triangles(p: Float[np.ndarray, "N 3"], a: Float[np.ndarray, "N 3"],
                         b: Float[np.ndarray, "N 3"], c: Float[np.ndarray, "N 3"]
                         ) -> Float[np.ndarray, "N 3"]:
    """The closest point to ``p[i]`` on triangle ``(a[i], b[i], c[i])`` (Ericson, Real-Time
    Collision Detection, 5.1.5), vectorised over the rows."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    bp = p - b
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    cp = p - c
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = 1.0 / (va + vb + vc)
        v, w = vb * denom, vc * denom
        out = a + ab * v[:, None] + ac * w[:, None]  # inside the face
        # the edges (each where the point projects onto it), then the corners
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        out = np.where(((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0))[:, None],
                       b + (c - b) * t_bc[:, None], out)
        t_ac = d2 / (d2 - d6)
        out = np.where(((vb <= 0) & (d2 >= 0) & (d6 <= 0))[:, None], a + ac * t_ac[:, None], out)
        t_ab = d1 / (d1 - d3)
        out = np.where(((vc <= 0) & (d1 >= 0) & (d3 <= 0))[:, None], a + ab * t_ab[:, None], out)
    out = np.where(((d6 >= 0) & (d5 <= d6))[:, None], c, out)
    out = np.where(((d3 >= 0) & (d4 <= d3))[:, None], b, out)
    out = np.where(((d1 <= 0) & (d2 <= 0))[:, None], a, out)
    return out


def _dot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", x, y)


def vertex_faces(faces: Int[np.ndarray, "F 3"], num_vertices: int) -> Int[np.ndarray, "V D"]:
    """The faces around each vertex, padded with -1 to the largest count."""
    owner = faces.reshape(-1)
    face = np.repeat(np.arange(len(faces)), 3)
    order = np.argsort(owner, kind="stable")
    owner, face = owner[order], face[order]
    counts = np.bincount(owner, minlength=num_vertices)
    starts = np.r_[0, np.cumsum(counts)[:-1]]
    slot = np.arange(len(owner)) - starts[owner]
    table = np.full((num_vertices, max(int(counts.max(initial=0)), 1)), -1, dtype=np.int64)
    table[owner, slot] = face
    return table


def signed_distance(points: Float[np.ndarray, "N 3"], vertices: Float[np.ndarray, "V 3"],
                    faces: Int[np.ndarray, "F 3"], around: Int[np.ndarray, "V D"] | None = None,
                    k: int = 4, tree: cKDTree | None = None) -> Float[np.ndarray, " N"]:
    """Distance from each point to the mesh surface, negative inside (see the module doc).
    The closest triangle is searched among those around the ``k`` nearest vertices;
    ``around`` is ``vertex_faces(faces, V)`` and ``tree`` a ``cKDTree`` over the vertices
    (pass them when calling often)."""
    if not len(points):
        return np.zeros(0)
    around = vertex_faces(faces, len(vertices)) if around is None else around
    tree = cKDTree(vertices) if tree is None else tree
    _, nearest = tree.query(points, k=min(k, len(vertices)))
    cand = around[np.asarray(nearest).reshape(len(points), -1)].reshape(len(points), -1)
    rows, cols = np.nonzero(cand >= 0)
    tri = vertices[faces[cand[rows, cols]]]  # [M, 3, 3]
    p = points[rows]
    q = closest_on_triangles(p, tri[:, 0], tri[:, 1], tri[:, 2])
    offset = p - q
    dist = np.linalg.norm(offset, axis=-1)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=-1, keepdims=True), 1e-12)
    facing = _dot(offset, normal) / np.maximum(dist, 1e-12)
    # per point: the closest triangles (ties within 1e-7 m), then the most squarely faced
    key = np.round(dist, 7) - 1e-3 * np.abs(facing)
    best = np.full(len(points), np.inf)
    np.minimum.at(best, rows, key)
    pick = np.flatnonzero(key == best[rows])
    chosen = np.empty(len(points), dtype=np.int64)
    chosen[rows[pick]] = pick
    return np.where(facing[chosen] < 0, -dist[chosen], dist[chosen])
