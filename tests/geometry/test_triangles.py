"""Closest points on triangles and signed distances to meshes, against closed forms."""

from __future__ import annotations

import numpy as np
import trimesh

from humanise.geometry.triangles import closest_on_triangles, signed_distance, vertex_faces


def _box_signed_distance(p: np.ndarray, half: np.ndarray) -> np.ndarray:
    q = np.abs(p) - half
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    return np.where((q <= 0).all(axis=-1), q.max(axis=-1), outside)


def test_signed_distance_to_a_box_is_the_closed_form():
    half = np.array([0.3, 0.2, 0.5])
    mesh = trimesh.creation.box(extents=2 * half)
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.8, 0.8, size=(4000, 3))
    got = signed_distance(points, np.asarray(mesh.vertices), np.asarray(mesh.faces), k=8)
    np.testing.assert_allclose(got, _box_signed_distance(points, half), atol=1e-9)


def test_signed_distance_to_a_sphere_mesh_matches_trimesh():
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.4)
    points = np.random.default_rng(1).uniform(-0.6, 0.6, size=(3000, 3))
    got = signed_distance(points, np.asarray(mesh.vertices), np.asarray(mesh.faces))
    np.testing.assert_allclose(got, -trimesh.proximity.signed_distance(mesh, points), atol=1e-9)


def test_closest_point_regions_of_one_triangle():
    a, b, c = np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([0.0, 1, 0])
    cases = {(0.2, 0.2, 0.7): (0.2, 0.2, 0.0), (-1.0, -1.0, 0.0): (0.0, 0.0, 0.0),
             (2.0, -0.5, 0.0): (1.0, 0.0, 0.0), (0.5, -2.0, 1.0): (0.5, 0.0, 0.0),
             (1.0, 1.0, 0.0): (0.5, 0.5, 0.0), (-3.0, 0.5, 0.0): (0.0, 0.5, 0.0),
             (-0.1, 3.0, 0.0): (0.0, 1.0, 0.0)}
    p = np.array(list(cases))
    got = closest_on_triangles(p, *(np.tile(v, (len(p), 1)) for v in (a, b, c)))
    np.testing.assert_allclose(got, np.array(list(cases.values())), atol=1e-12)


def test_vertex_faces_lists_every_face_of_a_vertex_once():
    mesh = trimesh.creation.icosphere(subdivisions=1)
    table = vertex_faces(np.asarray(mesh.faces), len(mesh.vertices))
    for v in range(len(mesh.vertices)):
        listed = sorted(f for f in table[v] if f >= 0)
        assert listed == sorted(np.flatnonzero((mesh.faces == v).any(axis=1)).tolist())
