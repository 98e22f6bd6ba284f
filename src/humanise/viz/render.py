"""Offline renders of a motion in a scene: MP4/GIF videos, single PNG frames and strips.

The path is a software rasteriser in numpy (``humanise.viz.raster``): no GPU, no display, no
OpenGL. The static scene is drawn once (points splatted as small squares with a z-buffer,
the walls between the camera and the room cut away, the ceiling dropped); every frame then
draws the body's mesh (Lambert-shaded triangles) over a copy of it. PNGs are written with
Pillow, GIFs with imageio's Pillow plugin and MP4s (H.264) with the ffmpeg binary that the
``imageio-ffmpeg`` wheel ships.

Views: ``side`` is a perspective camera looking down 25 degrees on the clip, across its
main direction of travel (or at the body's front when it hardly moves), from the side away
from the room's centre; ``top`` is an orthographic camera looking straight down on the whole
room (x to the right, y up).
"""

from __future__ import annotations

import dataclasses
import functools
import logging
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Literal

import numpy as np
from jaxtyping import Float, Int
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from humanise.body.types import BodyModel, LevelOfDetail
from humanise.errors import UserError
from humanise.io_utils import atomic_path
from humanise.motion.types import Motion
from humanise.scene.labels import NYU40_IDS
from humanise.scene.types import Scene
from humanise.viz import colors as palette
from humanise.viz.camera import Camera, side_view, top_view
from humanise.viz.raster import Framebuffer, draw_mesh, draw_points

log = logging.getLogger(__name__)

View = Literal["side", "top"]
VIEWS: tuple[str, ...] = ("side", "top")
VIDEO_SUFFIXES = (".mp4", ".gif")
IMAGE_SUFFIXES = (".png",)

SPLAT_SCALE = 2.5  # splat width / point spacing: closes most gaps of random sampling
_WALL = NYU40_IDS["wall"]
_CEILING = NYU40_IDS["ceiling"]
# Classes that hang on walls: cut away with the wall they are on.
_ON_WALLS = {NYU40_IDS[n] for n in ("door", "window", "picture", "blinds", "curtain", "mirror",
                                    "whiteboard", "shower curtain")}


@dataclasses.dataclass(frozen=True)
class RenderOptions:
    """How to render.

    Attributes:
        width: image width in pixels.
        height: image height in pixels.
        view: ``side`` (perspective, across the motion) or ``top`` (orthographic, whole room).
        lod: body mesh: ``proxy`` (the backend's low-resolution mesh) or ``full``.
        cut_walls: drop the ceiling and the walls between the camera and the room.
        point_size: splat width of a scene point in metres (default: from the scene's
            sampling density).
        background: RGB of pixels that show nothing.
        body_color: RGB of the body.
        time_label: write the time and frame number in a corner of video frames (this also
            keeps GIF writers from merging identical consecutive frames).
    """

    width: int = 640
    height: int = 480
    view: View = "side"
    lod: LevelOfDetail = "proxy"
    cut_walls: bool = True
    point_size: float | None = None
    background: tuple[int, int, int] = (255, 255, 255)
    body_color: tuple[int, int, int] = palette.BODY_COLORS[0]
    time_label: bool = True


def parse_size(text: str) -> tuple[int, int]:
    """``"640x480"`` -> ``(640, 480)``; sizes from 16 to 8192 pixels."""
    parts = text.lower().split("x")
    try:
        width, height = (int(p) for p in parts)
    except ValueError:
        raise UserError(f"bad --size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise UserError(f"bad --size {text!r}: width and height must be 16 to 8192 pixels")
    return width, height


def check_output(path: Path, strip: int | None, width: int, height: int) -> str:
    """The kind of output (``video`` or ``image``) for ``path``; ``UserError`` if the
    extension, the strip request or the size does not suit it."""
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES + IMAGE_SUFFIXES:
        raise UserError("unknown output format (expected .mp4, .gif or .png)", path)
    if strip is not None and suffix != ".png":
        raise UserError("--strip writes one picture: give a .png output", path)
    if strip is not None and strip < 1:
        raise UserError(f"--strip needs at least 1 pose, got {strip}", path)
    if suffix == ".mp4" and (width % 2 or height % 2):
        raise UserError(f"H.264 needs an even width and height, got {width}x{height}", path)
    if path.is_dir():
        raise UserError("is a folder, expected a file name", path)
    return "image" if suffix in IMAGE_SUFFIXES else "video"


def scene_colors(scene: Scene, weights: Float[np.ndarray, " N"] | None = None,
                 by_class: bool = False) -> Int[np.ndarray, "N 3"]:
    """The colours to draw the scene's points with: their own, their class's (NYU40
    palette) or, given per-point ``weights``, viridis of the weights rescaled to [0, 1]."""
    if weights is not None:
        if len(weights) != scene.num_points:
            raise ValueError(f"{len(weights)} weights for {scene.num_points} points")
        return palette.viridis(palette.normalise_weights(weights))
    if by_class:
        return palette.class_colors(scene.semantic_ids)
    return np.asarray(scene.colors, dtype=np.uint8)


def point_spacing(scene: Scene) -> float:
    """Typical distance between neighbouring scene points (metres)."""
    density = scene.meta.get("points_per_m2") if isinstance(scene.meta, dict) else None
    if density:
        return float(1.0 / np.sqrt(float(density)))
    if scene.num_points < 2:
        return 0.02
    sample = scene.points[np.random.default_rng(0).choice(
        scene.num_points, size=min(2000, scene.num_points), replace=False)]
    dist, _ = cKDTree(scene.points).query(sample, k=2)
    return float(np.median(dist[:, 1]))


def cut_mask(scene: Scene, forward: Float[np.ndarray, " 3"] | None) -> np.ndarray:
    """Points to keep: all but the ceiling and, for a camera looking along ``forward``
    (None: straight down), the walls on the camera's side of the room and what hangs on them.
    """
    semantic = np.asarray(scene.semantic_ids)
    keep = semantic != _CEILING
    for obj in scene.objects:
        if obj.label == "ceiling":
            keep[obj.point_indices] = False
    if forward is None or scene.num_points == 0:
        return keep
    d = np.asarray(forward, dtype=np.float64)[:2]
    if np.linalg.norm(d) < 1e-6:
        return keep
    d /= np.linalg.norm(d)
    points = np.asarray(scene.points, dtype=np.float64)
    center = (points.min(0) + points.max(0)) / 2
    along = (points[:, :2] - center[:2]) @ d
    reach = max(float(-along.min()), 1e-6)
    walls = [o for o in scene.objects if (o.nyu40 == _WALL or o.label == "wall")
             and len(o.point_indices)]
    cut = np.zeros(scene.num_points, dtype=bool)
    for wall in walls:
        if float(along[wall.point_indices].mean()) < -0.3 * reach:
            cut[wall.point_indices] = True
    loose = (semantic == _WALL) & (np.asarray(scene.instance_ids) == 0)
    cut |= loose & (along < -0.5 * reach)
    if cut.any():
        tree = cKDTree(points[cut])
        for obj in scene.objects:
            if obj.nyu40 in _ON_WALLS and len(obj.point_indices):
                dist, _ = tree.query(np.asarray(obj.center, dtype=np.float64))
                if dist < 0.25:
                    cut[obj.point_indices] = True
    return keep & ~cut


def _facing(motion: Motion, frame: int) -> np.ndarray:
    """The body's front (horizontal unit vector) at ``frame``: rest front is -y."""
    front = Rotation.from_rotvec(motion.global_orient[frame].astype(np.float64)).apply(
        [0.0, -1.0, 0.0])
    front[2] = 0.0
    norm = np.linalg.norm(front)
    return front / norm if norm > 1e-6 else np.array([0.0, -1.0, 0.0])


def view_direction(motion: Motion, joints: Float[np.ndarray, "T J 3"],
                   scene: Scene | None) -> np.ndarray:
    """Horizontal viewing direction of the side view (see the module docstring)."""
    pelvis = joints[:, 0, :2]
    spread = pelvis - pelvis.mean(0)
    if np.ptp(pelvis, axis=0).max() < 0.3:
        return -_facing(motion, motion.anchor_frame)  # look at the body's front
    _, _, vt = np.linalg.svd(spread, full_matrices=False)
    travel = vt[0]
    direction = np.array([-travel[1], travel[0], 0.0])
    if scene is not None and scene.num_points:
        room = (scene.points.min(0) + scene.points.max(0))[:2] / 2
        # The camera sits at -direction from the clip: on the side away from the room centre.
        if float(direction[:2] @ (room - pelvis.mean(0))) < 0:
            direction = -direction
    return direction


class MotionRenderer:
    """Renders one motion in one scene, frame by frame or as a strip of poses.

    The body is posed once for all frames; the scene (with ``weights`` as colours, if given)
    is drawn once per camera.
    """

    def __init__(self, scene: Scene, motion: Motion, model: BodyModel,
                 options: RenderOptions = RenderOptions(),
                 weights: Float[np.ndarray, " N"] | None = None) -> None:
        from humanise.motion.measures import pose

        self.scene, self.motion, self.options = scene, motion, options
        posed = pose(motion, model, options.lod)
        self.vertices = posed.vertices
        self.joints = posed.joints
        self.faces = np.asarray(model.proxy_faces if options.lod == "proxy" else model.faces,
                                dtype=np.int64)
        self.colors = scene_colors(scene, weights)
        self.camera = self._camera()
        self._background = self._draw_scene()

    def _camera(self) -> Camera:
        o = self.options
        body_low = self.vertices.reshape(-1, 3).min(0)
        body_high = self.vertices.reshape(-1, 3).max(0)
        if o.view == "top":
            low, high = body_low, body_high
            if self.scene.num_points:
                kept = self.scene.points[cut_mask(self.scene, None)]
                if len(kept):
                    low, high = np.minimum(low, kept.min(0)), np.maximum(high, kept.max(0))
            return top_view(low, high, o.width, o.height)
        pad = np.array([0.4, 0.4, 0.0])
        low = np.minimum(body_low - pad, [np.inf, np.inf, 0.0])
        high = body_high + pad + np.array([0.0, 0.0, 0.15])
        direction = view_direction(self.motion, self.joints, self.scene)
        return side_view(low, high, direction, o.width, o.height)

    def _draw_scene(self) -> Framebuffer:
        o = self.options
        fb = Framebuffer.blank(o.width, o.height, o.background)
        if self.scene.num_points == 0:
            return fb
        forward = None if o.view == "top" else self.camera.forward
        keep = cut_mask(self.scene, forward) if o.cut_walls else np.ones(
            self.scene.num_points, dtype=bool)
        size = o.point_size if o.point_size is not None else SPLAT_SCALE * point_spacing(self.scene)
        normals = None if self.scene.normals is None else self.scene.normals[keep]
        draw_points(fb, self.camera, self.scene.points[keep], self.colors[keep], size, normals)
        return fb

    @property
    def num_frames(self) -> int:
        return int(self.vertices.shape[0])

    def frame(self, t: int, with_body: bool = True) -> Int[np.ndarray, "H W 3"]:
        """Frame ``t`` as an ``[H, W, 3]`` uint8 image."""
        fb = self._background.copy()
        if with_body:
            draw_mesh(fb, self.camera, self.vertices[t], self.faces, self.options.body_color)
        image = fb.image()
        if self.options.time_label:
            image = _label(image, f"{t / self.motion.fps:5.2f} s  {t + 1}/{self.num_frames}")
        return image

    def frames(self, progress: bool = False) -> Iterator[np.ndarray]:
        from tqdm import tqdm

        for t in tqdm(range(self.num_frames), desc="rendering", unit="frame",
                      disable=not progress, leave=False):
            yield self.frame(t)

    def strip(self, count: int) -> Int[np.ndarray, "H W 3"]:
        """``count`` poses spread evenly over the clip in one picture (the first and last
        included): earlier poses pale and translucent, later ones in full colour."""
        fb = self._background.copy()
        count = max(1, min(count, self.num_frames))
        times = np.unique(np.rint(np.linspace(0, self.num_frames - 1, count)).astype(int))
        pale = tuple(int(0.35 * c + 0.65 * 235) for c in self.options.body_color)
        shades = palette.gradient(pale, self.options.body_color, len(times))  # type: ignore[arg-type]
        alphas = np.linspace(0.45, 1.0, len(times)) if len(times) > 1 else np.ones(1)
        for t, shade, alpha in zip(times, shades, alphas, strict=True):
            draw_mesh(fb, self.camera, self.vertices[t], self.faces, shade, alpha=float(alpha))
        return fb.image()


@functools.lru_cache(maxsize=4)
def _font(size: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


def _label(image: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw

    pil = Image.fromarray(image)
    size = max(10, image.shape[0] // 32)
    ImageDraw.Draw(pil).text((size // 2, size // 2), text, fill=(40, 40, 40), font=_font(size))
    return np.asarray(pil)


def write_png(image: np.ndarray, path: str | Path) -> Path:
    from PIL import Image

    path = Path(path)
    with atomic_path(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG")
    return path


def write_video(frames: Iterable[np.ndarray], path: str | Path, fps: float) -> Path:
    """Write frames as an H.264 MP4 (ffmpeg) or a looping GIF (Pillow), atomically."""
    import imageio.v2 as imageio_v2
    import imageio.v3 as iio

    path = Path(path)
    suffix = path.suffix.lower()
    with atomic_path(path) as tmp:
        if suffix == ".mp4":
            writer = imageio_v2.get_writer(
                str(tmp), format="FFMPEG", mode="I", fps=float(fps), codec="libx264",
                pixelformat="yuv420p", macro_block_size=1, quality=8,
                ffmpeg_log_level="error")
            try:
                for frame in frames:
                    writer.append_data(frame)
            finally:
                writer.close()
        elif suffix == ".gif":
            stack = np.stack(list(frames))
            iio.imwrite(tmp, stack, extension=".gif", duration=1000.0 / fps, loop=0)
        else:
            raise UserError("unknown video format (expected .mp4 or .gif)", path)
    return path


def render_to_file(scene: Scene, motion: Motion, model: BodyModel, out: str | Path,
                   options: RenderOptions = RenderOptions(), *, fps: float | None = None,
                   strip: int | None = None, frame: int | None = None,
                   weights: Float[np.ndarray, " N"] | None = None,
                   progress: bool = False) -> Path:
    """Render to ``out`` (.mp4, .gif or .png). A video has one frame per motion frame at
    ``fps`` (default: the motion's; another rate resamples the motion). A PNG holds
    ``frame`` (default: the clip's anchor frame) or, with ``strip``, that many poses."""
    from humanise.motion.resample import resample

    out = Path(out)
    kind = check_output(out, strip, options.width, options.height)
    if fps is not None and fps <= 0:
        raise UserError(f"--fps must be positive, got {fps}")
    if fps is not None and kind == "video":
        motion = resample(motion, fps)
    if frame is not None and not -motion.num_frames <= frame < motion.num_frames:
        raise UserError(f"--frame {frame} out of range: the clip has {motion.num_frames} "
                        "frames")
    renderer = MotionRenderer(scene, motion, model, options, weights)
    if kind == "video":
        write_video(renderer.frames(progress=progress), out, motion.fps)
    elif strip is not None:
        write_png(renderer.strip(strip), out)
    else:
        renderer.options = dataclasses.replace(options, time_label=False)
        t = motion.anchor_frame if frame is None else frame % motion.num_frames
        write_png(renderer.frame(t), out)
    log.debug("wrote %s", out)
    return out
