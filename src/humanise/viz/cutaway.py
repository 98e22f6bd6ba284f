"""The cut-away: which scene points a view leaves out so that the body is visible.

The rules are geometric, so they work on scans and on meshes whose walls and ceiling are one
object (labels only add the points labelled ceiling):

- **ceiling**: points above ``ceiling_height``, the highest of 2 m, the body's top + 0.1 m
  and the floor + 85% of the scene's height range;
- **near side** (side views): points above the floor band (z > 0.15 m) on the camera's side
  of a vertical clip plane 0.5 m in front of the body's nearest point along the horizontal
  viewing direction: the walls and furniture between the camera and the body;
- **occluders**: points above the floor band nearer to the camera, by more than 5 cm, than
  the body where it is on screen (per pixel, its depth in the pose where it is farthest;
  its silhouette grown by half a splat), e.g. a curtain, or a wall or the back of a chair
  just in front of it.

``open_side`` turns the side camera, by steps of 30 degrees, to where the cut-away costs
least: the share of the points in view that the near side removes, plus the share of the
body that the rest hides (the holes the occluders would leave), plus a cost for turning
away from the preferred direction. The camera looks from the open side.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from jaxtyping import Float, Int
from scipy.ndimage import maximum_filter, minimum_filter

from humanise.scene.labels import NYU40_IDS
from humanise.scene.types import Scene
from humanise.viz.camera import NEAR, Camera
from humanise.viz.raster import nearest, rasterize_triangles, splat_size_px

MIN_CEILING = 2.0  # metres: nothing lower is taken for a ceiling
CEILING_SHARE = 0.85  # of the scene's height range: a ceiling lies above it
FLOOR_BAND = 0.15  # metres: the near-side cut keeps the floor (and low stubs of walls)
NEAR_MARGIN = 0.5  # metres in front of the body: beds and seats reach past it
DEPTH_TOLERANCE = 0.05  # metres: a surface the body touches is no occluder
TURN_COST = 0.02  # per (30 degrees)^2 away from the preferred direction, in cut share
HOLE_COST = 1.0  # hiding all of the body weighs as much as cutting the whole view
SCORE_POINTS = 50_000  # points that score a direction (a seeded subset)
SCORE_POSES = 8  # poses of the clip that score a direction
_CEILING = NYU40_IDS["ceiling"]


def ceiling_height(z: Float[np.ndarray, " N"], body_top: float) -> float:
    """Height above which points count as ceiling (see the module docstring)."""
    if len(z) == 0:
        return np.inf
    low, high = float(z.min()), float(z.max())
    return max(MIN_CEILING, body_top + 0.1, low + CEILING_SHARE * (high - low))


def ceiling(scene: Scene, body_top: float) -> np.ndarray:
    """``[N]`` bool: the scene's ceiling points, by height and by label."""
    points = np.asarray(scene.points)
    cut = points[:, 2] > ceiling_height(points[:, 2], body_top)
    cut |= np.asarray(scene.semantic_ids) == _CEILING
    for obj in scene.objects:
        if obj.label == "ceiling":
            cut[obj.point_indices] = True
    return cut


def horizontal(direction: Float[np.ndarray, " D"]) -> np.ndarray:
    """The horizontal unit vector ``[2]`` along ``direction`` (2-D or 3-D)."""
    d = np.asarray(direction, dtype=np.float64)[:2]
    return d / max(float(np.linalg.norm(d)), 1e-9)


def near_side(points: Float[np.ndarray, "N 3"], direction: Float[np.ndarray, " D"],
              focus: Float[np.ndarray, "M 3"], margin: float = NEAR_MARGIN) -> np.ndarray:
    """``[N]`` bool: points above the floor band on the camera's side of the clip plane
    ``margin`` in front of ``focus`` (the body's vertices) for a camera looking along
    ``direction``."""
    d = horizontal(direction)
    plane = float((np.asarray(focus)[:, :2] @ d).min()) - margin
    points = np.asarray(points)
    return (points[:, :2] @ d < plane) & (points[:, 2] > FLOOR_BAND)


def in_view(camera: Camera, points: Float[np.ndarray, "N 3"]) -> np.ndarray:
    """``[N]`` bool: points that project into the image in front of the camera."""
    proj = camera.project(points)
    inside = ((proj.uv >= 0) & (proj.uv < [camera.width, camera.height])).all(axis=1)
    return inside & (proj.depth > (-np.inf if camera.orthographic else NEAR))


def body_depth(camera: Camera, vertices: Float[np.ndarray, "T V 3"],
               faces: Int[np.ndarray, "F 3"]) -> Float[np.ndarray, "H W"]:
    """Per pixel, the farthest over the frames of the body's nearest depth (-inf where the
    body never is): anything nearer hides the body in some frame."""
    frames, count = vertices.shape[:2]
    proj = camera.project(vertices.reshape(-1, 3))
    all_faces = (np.asarray(faces)[None] + count * np.arange(frames)[:, None, None])
    frags = rasterize_triangles(proj.uv, proj.depth, all_faces.reshape(-1, 3), camera.width,
                                camera.height, perspective=not camera.orthographic)
    pixels = camera.width * camera.height
    frame = frags.face // len(faces)
    front = nearest(frame * pixels + frags.pixel, frags.depth)  # per frame and pixel
    cover = np.full(pixels, -np.inf)
    np.maximum.at(cover, frags.pixel[front], frags.depth[front])
    return cover.reshape(camera.height, camera.width)


def occluders(camera: Camera, points: Float[np.ndarray, "N 3"], size_m: float,
              cover: Float[np.ndarray, "H W"]) -> np.ndarray:
    """``[N]`` bool: points above the floor band whose splat (``size_m`` wide) would hide
    the body somewhere, given its ``cover`` (``body_depth``)."""
    proj = camera.project(points)
    # The floor hides no body standing, sitting or lying on it.
    front = (proj.depth < cover.max() - DEPTH_TOLERANCE) & (points[:, 2] > FLOOR_BAND)
    if not front.any():
        return front
    # A splat reaches half its width from its centre; hole filling and a cover drawn at
    # half resolution (``cut_away``) one pixel more each.
    sizes = splat_size_px(camera, proj.depth[front], size_m)
    grow = int(np.ceil(sizes.max() / 2)) + 2
    grown = maximum_filter(cover, size=2 * grow + 1, mode="nearest")
    u = np.clip(np.floor(proj.uv[front, 0]).astype(np.int64), 0, camera.width - 1)
    v = np.clip(np.floor(proj.uv[front, 1]).astype(np.int64), 0, camera.height - 1)
    cut = np.zeros(len(points), dtype=bool)
    cut[front] = proj.depth[front] < grown[v, u] - DEPTH_TOLERANCE
    return cut


def cut_away(camera: Camera, points: Float[np.ndarray, "N 3"],
             vertices: Float[np.ndarray, "T V 3"], faces: Int[np.ndarray, "F 3"],
             size_m: float) -> tuple[np.ndarray, np.ndarray]:
    """``[N]`` bool masks of what ``camera`` leaves out for the body posed as ``vertices``:
    the near side (side views only) and, of the rest, the occluders (splats ``size_m``
    wide)."""
    near = np.zeros(len(points), dtype=bool)
    if not camera.orthographic:
        near = near_side(points, camera.forward, vertices.reshape(-1, 3))
    # The body's cover at half resolution (a quarter of the fragments), back at full size.
    half = body_depth(_coarse(camera, 2), vertices, faces)
    rows = np.minimum(np.arange(camera.height) // 2, half.shape[0] - 1)
    cols = np.minimum(np.arange(camera.width) // 2, half.shape[1] - 1)
    hiding = np.zeros(len(points), dtype=bool)
    rest = np.flatnonzero(~near)
    hiding[rest] = occluders(camera, points[rest], size_m, half[rows][:, cols])
    return near, hiding


def _coarse(camera: Camera, factor: int = 4) -> Camera:
    """The same view at a ``factor`` times lower resolution (to score views quickly)."""
    return dataclasses.replace(camera, width=max(camera.width // factor, 1),
                               height=max(camera.height // factor, 1),
                               focal=camera.focal / factor)


def _hidden_share(camera: Camera, points: Float[np.ndarray, "N 3"],
                  cover: Float[np.ndarray, "H W"]) -> float:
    """The share of the body's screen cover that ``points`` (all in view) hide, each point
    one pixel, grown by one to close the gaps between them."""
    body = np.isfinite(cover)
    if not body.any():
        return 0.0
    proj = camera.project(points)
    pixel = (np.floor(proj.uv[:, 1]).astype(np.int64) * camera.width
             + np.floor(proj.uv[:, 0]).astype(np.int64))
    scene = np.full(camera.width * camera.height, np.inf)
    np.minimum.at(scene, pixel, proj.depth)
    scene = minimum_filter(scene.reshape(cover.shape), size=3, mode="nearest")
    return float((scene[body] < cover[body] - DEPTH_TOLERANCE).mean())


def _cut_cost(camera: Camera, points: Float[np.ndarray, "N 3"],
              vertices: Float[np.ndarray, "T V 3"], faces: Int[np.ndarray, "F 3"]) -> float:
    """What the cut-away costs a view: the share of the points in view that the near side
    removes, plus ``HOLE_COST`` times the share of the body that the rest (above the floor
    band) hides."""
    camera = _coarse(camera)
    points = points[in_view(camera, points)]
    if not len(points):
        return 0.0
    near = near_side(points, camera.forward, vertices.reshape(-1, 3))
    rest = points[~near & (points[:, 2] > FLOOR_BAND)]
    cover = body_depth(camera, vertices, faces)
    return float(near.mean() + HOLE_COST * _hidden_share(camera, rest, cover))


def _turn(direction: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * direction[0] - s * direction[1], s * direction[0] + c * direction[1]])


def open_side(points: Float[np.ndarray, "N 3"], vertices: Float[np.ndarray, "T V 3"],
              faces: Int[np.ndarray, "F 3"], preferred: Float[np.ndarray, " D"],
              symmetric: bool, camera_for: Callable[[np.ndarray], Camera]) -> np.ndarray:
    """The horizontal viewing direction, among ``preferred`` turned by multiples of 30
    degrees, whose cut-away costs least (``_cut_cost`` of ``camera_for(direction)``, for a
    seeded subset of the points and ``SCORE_POSES`` of the poses), plus ``TURN_COST`` per
    (30 degrees)^2 turned away from ``preferred`` (or from its opposite, when
    ``symmetric``)."""
    base = horizontal(preferred)
    if len(points) > SCORE_POINTS:
        points = points[np.random.default_rng(0).choice(len(points), SCORE_POINTS,
                                                        replace=False)]
    poses = vertices[np.unique(np.linspace(0, len(vertices) - 1, SCORE_POSES).astype(int))]
    best, best_score = base, np.inf
    for step in range(12):
        turned = min(step, 12 - step)
        if symmetric:
            turned = min(turned, abs(6 - step))
        direction = _turn(base, np.radians(30 * step))
        score = _cut_cost(camera_for(direction), points, poses, faces) + TURN_COST * turned ** 2
        if score < best_score - 1e-9:
            best, best_score = direction, score
    return best
