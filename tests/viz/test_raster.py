"""The software rasteriser and cameras against closed-form answers and naive loops."""

from __future__ import annotations

import numpy as np
import pytest

from humanise.viz import colors
from humanise.viz.camera import Camera, look_at, side_view, top_view
from humanise.viz.raster import (
    BODY,
    NOTHING,
    SCENE,
    Framebuffer,
    draw_mesh,
    fill_holes,
    nearest,
    rasterize_triangles,
    splat_points,
)


def test_look_at_puts_the_target_in_the_image_centre():
    T = look_at(np.array([3.0, -2.0, 1.5]), np.array([0.5, 0.5, 0.2]))
    camera = Camera(T, 200, 100, focal=150.0)
    proj = camera.project(np.array([[0.5, 0.5, 0.2]]))
    assert proj.uv[0] == pytest.approx([100.0, 50.0])
    assert proj.depth[0] == pytest.approx(np.linalg.norm([2.5, -2.5, 1.3]))
    # A rotation: orthonormal with determinant +1; world up appears towards the image top.
    assert T[:3, :3].T @ T[:3, :3] == pytest.approx(np.eye(3))
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    above = camera.project(np.array([[0.5, 0.5, 1.2]]))
    assert above.uv[0, 1] < 50.0


def test_top_view_maps_x_right_and_y_up():
    camera = top_view(np.array([0.0, 0.0, 0.0]), np.array([4.0, 2.0, 2.5]), 400, 400)
    proj = camera.project(np.array([[2.0, 1.0, 0.0], [3.0, 1.0, 0.0], [2.0, 1.5, 0.0]]))
    assert proj.uv[0] == pytest.approx([200.0, 200.0])
    assert proj.uv[1, 0] > 200 and proj.uv[1, 1] == pytest.approx(200.0)
    assert proj.uv[2, 1] < 200 and proj.uv[2, 0] == pytest.approx(200.0)
    # The whole box fits: 4 m across 400 px with the 5 % margin.
    assert camera.focal == pytest.approx(0.95 * 100.0)


def test_side_view_sees_the_whole_box():
    low, high = np.array([-1.0, -0.5, 0.0]), np.array([1.5, 0.5, 1.8])
    camera = side_view(low, high, np.array([0.0, 1.0]), 320, 240)
    corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1])
                        for z in (low[2], high[2])])
    proj = camera.project(corners)
    assert (proj.depth > 0).all()
    assert (proj.uv >= 0).all() and (proj.uv[:, 0] <= 320).all() and (proj.uv[:, 1] <= 240).all()
    # It fills the frame along one axis at least (the margin is 92 %).
    span = proj.uv.max(0) - proj.uv.min(0)
    assert max(span[0] / 320, span[1] / 240) > 0.85


def test_triangle_coverage_matches_its_area():
    uv = np.array([[10.0, 10.0], [90.0, 12.0], [30.0, 70.0]])
    frags = rasterize_triangles(uv, np.ones(3), np.array([[0, 1, 2]]), 100, 100,
                                perspective=False)
    area = 0.5 * abs((uv[1, 0] - uv[0, 0]) * (uv[2, 1] - uv[0, 1])
                     - (uv[1, 1] - uv[0, 1]) * (uv[2, 0] - uv[0, 0]))
    assert len(frags.pixel) == pytest.approx(area, rel=0.03)
    assert frags.bary.sum(axis=1) == pytest.approx(np.ones(len(frags.pixel)))
    # Every covered pixel centre lies inside the triangle (naive point-in-triangle test).
    px, py = frags.pixel % 100 + 0.5, frags.pixel // 100 + 0.5
    for x, y in zip(px[::50], py[::50], strict=True):
        signs = [np.sign((uv[(k + 1) % 3, 0] - uv[k, 0]) * (y - uv[k, 1])
                         - (uv[(k + 1) % 3, 1] - uv[k, 1]) * (x - uv[k, 0])) for k in range(3)]
        assert len(set(signs) - {0.0}) == 1


def test_perspective_depth_is_interpolated_in_inverse_depth():
    # A plane seen at an angle: depth at a pixel matches the ray-plane intersection.
    camera = Camera(look_at(np.array([0.0, -3.0, 0.0]), np.zeros(3)), 100, 100, focal=80.0)
    verts = np.array([[-2.0, -1.0, -2.0], [2.0, 1.0, -2.0], [0.0, 1.0, 2.0]])
    proj = camera.project(verts)
    frags = rasterize_triangles(proj.uv, proj.depth, np.array([[0, 1, 2]]), 100, 100)
    assert len(frags.pixel) > 100
    # Reconstruct the 3-D point of each fragment from its barycentrics and re-project it.
    points = frags.bary @ verts
    again = camera.project(points)
    u, v = frags.pixel % 100 + 0.5, frags.pixel // 100 + 0.5
    assert again.uv[:, 0] == pytest.approx(u, abs=1e-6)
    assert again.uv[:, 1] == pytest.approx(v, abs=1e-6)
    assert again.depth == pytest.approx(frags.depth)


def test_nearest_fragment_per_pixel_matches_a_loop(rng):
    pixel = rng.integers(0, 50, size=500)
    depth = rng.random(500)
    win = nearest(pixel, depth)
    assert len(win) == len(np.unique(pixel))
    for w in win:
        same = pixel == pixel[w]
        assert depth[w] == depth[same].min()


def test_z_buffer_keeps_the_nearer_primitive():
    fb = Framebuffer.blank(20, 20)
    faces = np.array([[0, 1, 2]])
    square = np.array([[0.0, 0.0], [20.0, 0.0], [0.0, 20.0]])
    for z, color in ((2.0, (255, 0, 0)), (1.0, (0, 0, 255)), (3.0, (0, 255, 0))):
        frags = rasterize_triangles(square, np.full(3, z), faces, 20, 20, perspective=False)
        fb.draw(frags.pixel, frags.depth, np.tile(color, (len(frags.pixel), 1)))
    image = fb.image()
    assert tuple(image[2, 2]) == (0, 0, 255)
    assert tuple(image[19, 19]) == (255, 255, 255)  # outside the triangle: background


def test_point_splats_are_squares_of_the_given_size():
    frags = splat_points(np.array([[10.0, 10.0], [30.5, 5.2]]), np.array([1.0, 1.0]),
                         np.array([4.0, 1.0]), 40, 20)
    assert np.bincount(frags.point).tolist() == [16, 1]
    cols, rows = frags.pixel % 40, frags.pixel // 40
    first = frags.point == 0
    assert sorted(set(cols[first])) == [8, 9, 10, 11] and sorted(set(rows[first])) == [8, 9, 10, 11]
    assert (cols[~first][0], rows[~first][0]) == (30, 5)


def test_fill_holes_closes_single_pixel_gaps_only():
    fb = Framebuffer.blank(5, 5)
    fb.depth[:] = 1.0
    fb.color[:] = 100.0
    fb.depth[2, 2] = np.inf  # a one-pixel gap
    fb.depth[0, :], fb.color[0, :] = np.inf, 255.0  # the border row: open sky
    fill_holes(fb)
    assert np.isfinite(fb.depth[2, 2]) and fb.color[2, 2, 0] == 100.0
    assert fb.layer[2, 2] == SCENE and fb.layer[0, 2] == NOTHING
    assert np.isinf(fb.depth[0, 2])  # 3 covered neighbours of 8 do not make a gap


def test_mesh_covers_its_projection_and_is_lambert_shaded():
    camera = Camera(look_at(np.array([0.0, 0.0, 5.0]), np.zeros(3), up=np.array([0, 1.0, 0])),
                    64, 64, focal=60.0)
    quad = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    fb = Framebuffer.blank(64, 64)
    changed = draw_mesh(fb, camera, quad, faces, (200, 200, 200))
    assert len(changed) == (2 * 60 / 5) ** 2  # a 2 m square at 5 m: 24 x 24 pixels
    assert (fb.layer == BODY).sum() == len(changed) and (fb.layer == NOTHING).any()
    # Facing the camera, lit from the camera's (-0.3, -0.6, -1) direction, ambient 0.35.
    cos = 1 / np.linalg.norm([-0.3, -0.6, -1.0])
    assert fb.image()[32, 32, 0] == pytest.approx(200 * (0.35 + 0.65 * cos), abs=1)
    # Tilting the square away from the light darkens it.
    tilted = quad.copy()
    tilted[:, 2] = tilted[:, 0] * 1.5
    fb2 = Framebuffer.blank(64, 64)
    draw_mesh(fb2, camera, tilted, faces, (200, 200, 200))
    assert fb2.image()[32, 32, 0] < fb.image()[32, 32, 0]


def test_viridis_ends_and_class_palette():
    assert tuple(colors.viridis(np.array([0.0]))[0]) == (68, 1, 84)
    assert tuple(colors.viridis(np.array([1.0]))[0]) == (253, 231, 37)
    w = colors.normalise_weights(np.array([2.0, 4.0, 3.0]))
    assert w.tolist() == [0.0, 1.0, 0.5]
    assert colors.normalise_weights(np.ones(3)).tolist() == [0.5, 0.5, 0.5]
    palette = colors.class_colors(np.array([1, 2, 0, 99]))
    assert tuple(palette[0]) == (174, 199, 232) and tuple(palette[2]) == colors.UNLABELLED_COLOR
    assert tuple(palette[3]) == colors.UNLABELLED_COLOR
