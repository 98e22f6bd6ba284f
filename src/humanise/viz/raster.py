"""A small software rasteriser in numpy: triangles and point splats with a z-buffer.

Everything is vectorised over fragments (candidate pixels of a primitive), so a frame of a
body mesh over a scene costs tens of milliseconds on one CPU core; no GPU, no display and
no OpenGL are involved. A fragment is one (pixel, depth) sample of one primitive; a
``Framebuffer`` keeps, for every pixel, the nearest fragment drawn so far and the layer it
belongs to (``NOTHING``, ``SCENE`` or ``BODY``), so a test can count what shows of the body.

Pixel ``(u, v)`` covers ``[u, u+1) x [v, v+1)``; its centre is sampled. Pixel index
``v * width + u``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from jaxtyping import Float, Int

from humanise.geometry.mesh_sampling import vertex_normals
from humanise.viz.camera import NEAR, Camera

_MAX_FRAGMENTS = 4_000_000  # candidate fragments per batch of primitives (memory bound)
MIN_SPLAT_PX, MAX_SPLAT_PX = 1.0, 12.0  # point splat widths on screen

# Layers: what a pixel of a ``Framebuffer`` shows.
NOTHING, SCENE, BODY = 0, 1, 2


@dataclasses.dataclass(frozen=True)
class TriangleFragments:
    """Fragments of triangles.

    Attributes:
        pixel: ``[K]`` pixel index.
        depth: ``[K]`` camera depth (metres).
        face: ``[K]`` index of the triangle in the ``faces`` given.
        bary: ``[K, 3]`` perspective-correct barycentric weights of the triangle's vertices.
    """

    pixel: Int[np.ndarray, " K"]
    depth: Float[np.ndarray, " K"]
    face: Int[np.ndarray, " K"]
    bary: Float[np.ndarray, "K 3"]


@dataclasses.dataclass(frozen=True)
class PointFragments:
    """Fragments of square point splats: ``pixel [K]``, ``depth [K]``, ``point [K]`` (index
    of the point in the points given)."""

    pixel: Int[np.ndarray, " K"]
    depth: Float[np.ndarray, " K"]
    point: Int[np.ndarray, " K"]


def _ragged(x0: np.ndarray, y0: np.ndarray, w: np.ndarray, h: np.ndarray):
    """All pixels of the rectangles ``[x0, x0+w) x [y0, y0+h)``: (owner, x, y)."""
    counts = w * h
    owner = np.repeat(np.arange(len(counts)), counts)
    starts = np.cumsum(counts) - counts
    local = np.arange(int(counts.sum())) - starts[owner]
    return owner, x0[owner] + local % w[owner], y0[owner] + local // w[owner]


def _batches(counts: np.ndarray, limit: int = _MAX_FRAGMENTS):
    """Consecutive slices of primitives whose candidate counts add up to at most ``limit``
    (a single larger primitive forms a batch of its own)."""
    start, total = 0, 0
    for i, c in enumerate(counts.tolist()):
        if total + c > limit and i > start:
            yield slice(start, i)
            start, total = i, 0
        total += c
    if start < len(counts):
        yield slice(start, len(counts))


def rasterize_triangles(uv: Float[np.ndarray, "V 2"], depth: Float[np.ndarray, " V"],
                        faces: Int[np.ndarray, "F 3"], width: int, height: int,
                        perspective: bool = True) -> TriangleFragments:
    """Every pixel centre covered by a triangle (both windings; edges shared by two
    triangles may give a fragment to each, which the z-buffer resolves)."""
    faces = np.asarray(faces, dtype=np.int64)
    tri_uv, tri_z = uv[faces], depth[faces]  # [F, 3, 2], [F, 3]
    keep = (tri_z > NEAR).all(axis=1) if perspective else np.ones(len(faces), dtype=bool)
    low = np.ceil(tri_uv.min(axis=1) - 0.5).astype(np.int64)
    high = np.floor(tri_uv.max(axis=1) - 0.5).astype(np.int64)
    low = np.maximum(low, 0)
    high = np.minimum(high, [width - 1, height - 1])
    a, b, c = tri_uv[:, 0], tri_uv[:, 1], tri_uv[:, 2]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    keep &= (high >= low).all(axis=1) & (np.abs(area) > 1e-12)
    index = np.flatnonzero(keep)
    size = high[index] - low[index] + 1
    out: list[tuple[np.ndarray, ...]] = []
    for sl in _batches(size[:, 0] * size[:, 1]):
        ids = index[sl]
        owner, px, py = _ragged(low[ids, 0], low[ids, 1], size[sl, 0], size[sl, 1])
        f = ids[owner]
        cx, cy = px + 0.5, py + 0.5
        ta, tb, tc = a[f], b[f], c[f]
        w0 = ((tb[:, 0] - cx) * (tc[:, 1] - cy) - (tb[:, 1] - cy) * (tc[:, 0] - cx)) / area[f]
        w1 = ((tc[:, 0] - cx) * (ta[:, 1] - cy) - (tc[:, 1] - cy) * (ta[:, 0] - cx)) / area[f]
        w2 = 1.0 - w0 - w1
        inside = (w0 >= -1e-9) & (w1 >= -1e-9) & (w2 >= -1e-9)
        f, px, py = f[inside], px[inside], py[inside]
        w = np.stack([w0[inside], w1[inside], w2[inside]], axis=1)
        z = tri_z[f]
        if perspective:  # interpolate 1/z linearly on screen
            wz = w / z
            inv = wz.sum(axis=1)
            frag_depth, bary = 1.0 / inv, wz / inv[:, None]
        else:
            frag_depth, bary = (w * z).sum(axis=1), w
        out.append((py * width + px, frag_depth, f, bary))
    if not out:
        return TriangleFragments(np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64),
                                 np.zeros((0, 3)))
    pixel, frag_depth, face, bary = (np.concatenate(parts) for parts in zip(*out, strict=True))
    return TriangleFragments(pixel, frag_depth, face, bary)


def splat_points(uv: Float[np.ndarray, "N 2"], depth: Float[np.ndarray, " N"],
                 size_px: Float[np.ndarray, " N"], width: int, height: int,
                 perspective: bool = True) -> PointFragments:
    """Each point as a square of ``size_px`` pixels (rounded, at least 1) centred on it."""
    size = np.maximum(np.rint(np.asarray(size_px)), 1).astype(np.int64)
    x0 = np.floor(uv[:, 0] - size / 2.0 + 0.5).astype(np.int64)
    y0 = np.floor(uv[:, 1] - size / 2.0 + 0.5).astype(np.int64)
    x1 = np.minimum(x0 + size, width)
    y1 = np.minimum(y0 + size, height)
    x0, y0 = np.maximum(x0, 0), np.maximum(y0, 0)
    keep = (x1 > x0) & (y1 > y0)
    if perspective:
        keep &= depth > NEAR
    index = np.flatnonzero(keep)
    w, h = x1[index] - x0[index], y1[index] - y0[index]
    pixels, depths, points = [], [], []
    for sl in _batches(w * h):
        owner, px, py = _ragged(x0[index[sl]], y0[index[sl]], w[sl], h[sl])
        p = index[sl][owner]
        pixels.append(py * width + px)
        depths.append(depth[p])
        points.append(p)
    if not pixels:
        return PointFragments(np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64))
    return PointFragments(np.concatenate(pixels), np.concatenate(depths),
                          np.concatenate(points))


def nearest(pixel: Int[np.ndarray, " K"], depth: Float[np.ndarray, " K"]) -> Int[np.ndarray, " P"]:
    """Indices of the nearest fragment of each covered pixel (one per pixel)."""
    if len(pixel) == 0:
        return np.zeros(0, dtype=np.int64)
    order = np.lexsort((depth, pixel))
    sorted_pixels = pixel[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = sorted_pixels[1:] != sorted_pixels[:-1]
    return order[first]


@dataclasses.dataclass
class Framebuffer:
    """An RGB image with a depth and a layer per pixel.

    Attributes:
        color: ``[H, W, 3]`` float RGB in [0, 255].
        depth: ``[H, W]`` camera depth of what each pixel shows (inf where nothing was drawn).
        layer: ``[H, W]`` uint8: ``NOTHING``, ``SCENE`` or ``BODY``.
    """

    color: Float[np.ndarray, "H W 3"]
    depth: Float[np.ndarray, "H W"]
    layer: Int[np.ndarray, "H W"]

    @classmethod
    def blank(cls, width: int, height: int,
              background: tuple[int, int, int] = (255, 255, 255)) -> Framebuffer:
        color = np.empty((height, width, 3), dtype=np.float64)
        color[:] = background
        return cls(color, np.full((height, width), np.inf),
                   np.full((height, width), NOTHING, dtype=np.uint8))

    def copy(self) -> Framebuffer:
        return Framebuffer(self.color.copy(), self.depth.copy(), self.layer.copy())

    @property
    def width(self) -> int:
        return int(self.color.shape[1])

    @property
    def height(self) -> int:
        return int(self.color.shape[0])

    def draw(self, pixel: Int[np.ndarray, " K"], depth: Float[np.ndarray, " K"],
             color: Float[np.ndarray, "K 3"], alpha: float = 1.0,
             layer: int = SCENE) -> Int[np.ndarray, " P"]:
        """Depth-test fragments (nearest per pixel first), blend the visible ones over the
        image with ``alpha`` and write their depth and ``layer``. Returns the pixels that
        changed."""
        win = nearest(pixel, depth)
        pix, z = pixel[win], depth[win]
        flat_depth = self.depth.reshape(-1)
        visible = z < flat_depth[pix]
        pix, z, col = pix[visible], z[visible], np.asarray(color)[win][visible]
        flat_color = self.color.reshape(-1, 3)
        if alpha >= 1.0:
            flat_color[pix] = col
        else:
            flat_color[pix] = (1.0 - alpha) * flat_color[pix] + alpha * col
        flat_depth[pix] = z
        self.layer.reshape(-1)[pix] = layer
        return pix

    def image(self) -> Int[np.ndarray, "H W 3"]:
        return np.clip(np.rint(self.color), 0, 255).astype(np.uint8)


def fill_holes(fb: Framebuffer, min_neighbours: int = 5) -> None:
    """Fill empty pixels that most of their 8 neighbours cover (gaps between splats) with
    their nearest neighbour's colour and depth."""
    depth = np.pad(fb.depth, 1, constant_values=np.inf)
    color = np.pad(fb.color, ((1, 1), (1, 1), (0, 0)))
    h, w = fb.depth.shape
    best_depth = np.full((h, w), np.inf)
    best_color = np.zeros((h, w, 3))
    covered = np.zeros((h, w), dtype=np.int64)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if dx == 0 and dy == 0:
                continue
            d = depth[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
            covered += np.isfinite(d)
            closer = d < best_depth
            best_depth = np.where(closer, d, best_depth)
            best_color[closer] = color[1 + dy:1 + dy + h, 1 + dx:1 + dx + w][closer]
    fill = ~np.isfinite(fb.depth) & (covered >= min_neighbours)
    fb.depth[fill] = best_depth[fill]
    fb.color[fill] = best_color[fill]
    fb.layer[fill] = SCENE


def draw_mesh(fb: Framebuffer, camera: Camera, vertices: Float[np.ndarray, "V 3"],
              faces: Int[np.ndarray, "F 3"], color: tuple[int, int, int] | np.ndarray,
              alpha: float = 1.0, ambient: float = 0.35) -> Int[np.ndarray, " P"]:
    """Draw a Lambert-shaded (two-sided, smooth) mesh with a light near the camera.
    Returns the pixels it changed."""
    faces = np.asarray(faces, dtype=np.int64)
    proj = camera.project(vertices)
    frags = rasterize_triangles(proj.uv, proj.depth, faces, fb.width, fb.height,
                                perspective=not camera.orthographic)
    if len(frags.pixel) == 0:
        return np.zeros(0, dtype=np.int64)
    normals = vertex_normals(np.asarray(vertices, dtype=np.float64), faces)
    n = np.einsum("kj,kjd->kd", frags.bary, normals[faces[frags.face]])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    # Light from above the camera, slightly to its left: camera (-0.3, -0.6, -1) in its frame.
    light = camera.T_world_camera[:3, :3] @ np.array([-0.3, -0.6, -1.0])
    light /= np.linalg.norm(light)
    shade = ambient + (1.0 - ambient) * np.abs(n @ light)
    col = np.asarray(color, dtype=np.float64)[None, :] * shade[:, None]
    return fb.draw(frags.pixel, frags.depth, col, alpha=alpha, layer=BODY)


def splat_size_px(camera: Camera, depth: Float[np.ndarray, " N"],
                  size_m: float) -> Float[np.ndarray, " N"]:
    """On-screen width of splats ``size_m`` wide at ``depth``, clipped to
    ``[MIN_SPLAT_PX, MAX_SPLAT_PX]``."""
    return np.clip(size_m * camera.pixel_scale(depth), MIN_SPLAT_PX, MAX_SPLAT_PX)


def draw_points(fb: Framebuffer, camera: Camera, points: Float[np.ndarray, "N 3"],
                colors: Int[np.ndarray, "N 3"], size_m: float,
                normals: Float[np.ndarray, "N 3"] | None = None) -> None:
    """Draw points as squares ``size_m`` wide (``splat_size_px`` on screen), shaded by
    their normals when given."""
    proj = camera.project(points)
    size_px = splat_size_px(camera, proj.depth, size_m)
    frags = splat_points(proj.uv, proj.depth, size_px, fb.width, fb.height,
                         perspective=not camera.orthographic)
    col = np.asarray(colors, dtype=np.float64)
    if normals is not None:
        light = camera.T_world_camera[:3, :3] @ np.array([-0.3, -0.6, -1.0])
        light /= np.linalg.norm(light)
        col = col * (0.7 + 0.3 * np.abs(np.asarray(normals, dtype=np.float64) @ light))[:, None]
    fb.draw(frags.pixel, frags.depth, col[frags.point])
    fill_holes(fb)
