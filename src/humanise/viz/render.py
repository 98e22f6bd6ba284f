"""Offline renders of a motion in a scene: MP4/GIF videos, single PNG frames and strips.

The path is a software rasteriser in numpy (``humanise.viz.raster``): no GPU, no display, no
OpenGL. The static scene is drawn once (points splatted as small squares with a z-buffer,
without the ceiling and whatever stands between the camera and the body: see
``humanise.viz.cutaway``); every frame then draws the body's mesh (Lambert-shaded
triangles) over a copy of it. PNGs are written with Pillow, GIFs with imageio's Pillow
plugin and MP4s (H.264) with the ffmpeg binary that the ``imageio-ffmpeg`` wheel ships.

Views: ``side`` is a perspective camera looking down 25 degrees on the clip, across its
main direction of travel (or at the body's front when it hardly moves), turned by up to a
few steps of 30 degrees towards the open side of the room (``cutaway.open_side``); ``top``
is an orthographic camera looking straight down on the whole room (x to the right, y up).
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

from humanise.body.skeleton import joint_index
from humanise.body.types import BodyModel, LevelOfDetail
from humanise.errors import UserError
from humanise.io_utils import atomic_path
from humanise.motion.types import Motion
from humanise.scene.types import Scene
from humanise.synth import actions
from humanise.viz import colors as palette
from humanise.viz import cutaway
from humanise.viz.camera import Camera, side_view, top_view
from humanise.viz.raster import Framebuffer, draw_mesh, draw_points
from humanise.viz.sources import TimelineStep, step_at

log = logging.getLogger(__name__)

View = Literal["side", "top"]
VIEWS: tuple[str, ...] = ("side", "top")
VIDEO_SUFFIXES = (".mp4", ".gif")
IMAGE_SUFFIXES = (".png",)

SPLAT_SCALE = 2.5  # splat width / point spacing: closes most gaps of random sampling
COVER_FRAMES = 60  # poses that give the body's screen cover for the cut-away
_NECK = joint_index("neck")


@dataclasses.dataclass(frozen=True)
class RenderOptions:
    """How to render.

    Attributes:
        width: image width in pixels.
        height: image height in pixels.
        view: ``side`` (perspective, across the motion) or ``top`` (orthographic, whole room).
        lod: body mesh: ``proxy`` (the backend's low-resolution mesh) or ``full``.
        cut_walls: cut away the ceiling and what stands between the camera and the body
            (``humanise.viz.cutaway``), and look from the open side.
        point_size: splat width of a scene point in metres (default: from the scene's
            sampling density).
        background: RGB of pixels that show nothing.
        body_color: RGB of the body.
        time_label: write the time and frame number in a corner of video frames (this also
            keeps GIF writers from merging identical consecutive frames).
        steps: a multi-step motion's steps (first frame, last frame, text): video frames
            name the step they show, a strip lists them.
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
    steps: tuple[TimelineStep, ...] = ()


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


def _facing(motion: Motion, frame: int) -> np.ndarray:
    """The body's front (horizontal unit vector) at ``frame``: rest front is -y."""
    front = Rotation.from_rotvec(motion.global_orient[frame].astype(np.float64)).apply(
        [0.0, -1.0, 0.0])
    front[2] = 0.0
    norm = np.linalg.norm(front)
    return front / norm if norm > 1e-6 else np.array([0.0, -1.0, 0.0])


def _across(along: np.ndarray) -> np.ndarray:
    return np.array([-along[1], along[0]]) / max(float(np.linalg.norm(along[:2])), 1e-9)


def preferred_direction(motion: Motion,
                        joints: Float[np.ndarray, "T J 3"]) -> tuple[np.ndarray, bool]:
    """The side view's preferred horizontal viewing direction, and whether its opposite is
    as good, as the action's spec asks (``ActionSpec.camera``): at the body's front in the
    anchor pose (sit, stand up), across the body lying in it (lie down), or across the
    main direction of travel (walk, and clips of no known action; at the body's front when
    it hardly moves)."""
    anchor_frame = actions.anchor_frame(motion)
    known = actions.REGISTRY.get(motion.action or "")
    camera = known.camera if known is not None else "across_travel"
    anchor = joints[anchor_frame]
    if camera == "across_body":
        return _across(anchor[_NECK, :2] - anchor[0, :2]), True
    pelvis = joints[:, 0, :2]
    if camera == "front" or np.ptp(pelvis, axis=0).max() < 0.3:
        return -_facing(motion, anchor_frame)[:2], False
    _, _, vt = np.linalg.svd(pelvis - pelvis.mean(0), full_matrices=False)
    return _across(vt[0]), True


class MotionRenderer:
    """Renders one motion in one scene, frame by frame or as a strip of poses.

    The body is posed once for all frames; the scene (with ``weights`` as colours, if given)
    is cut away (``humanise.viz.cutaway``) and drawn once per camera.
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
        # The cut-away needs only the silhouette: the proxy's, with a tenth of the triangles.
        self.proxy = (self.vertices if options.lod == "proxy"
                      else pose(motion, model, "proxy").vertices,
                      np.asarray(model.proxy_faces, dtype=np.int64))
        self.colors = scene_colors(scene, weights)
        self.splat_m = options.point_size if options.point_size is not None else (
            SPLAT_SCALE * point_spacing(scene))
        body_top = float(self.vertices[..., 2].max())
        self.ceiling = cutaway.ceiling(scene, body_top) if options.cut_walls else np.zeros(
            scene.num_points, dtype=bool)
        self.camera = self._camera()
        self.kept = self._kept()
        self._background = self._draw_scene()

    def _camera(self) -> Camera:
        o = self.options
        body = self.vertices.reshape(-1, 3)
        low, high = body.min(0), body.max(0)
        rest = np.asarray(self.scene.points)[~self.ceiling]
        if o.view == "top":
            if len(rest):
                low, high = np.minimum(low, rest.min(0)), np.maximum(high, rest.max(0))
            return top_view(low, high, o.width, o.height)
        pad = np.array([0.4, 0.4, 0.0])
        low = np.minimum(low - pad, [np.inf, np.inf, 0.0])
        high = high + pad + np.array([0.0, 0.0, 0.15])

        def camera_for(direction: np.ndarray) -> Camera:
            return side_view(low, high, direction, o.width, o.height)

        direction, symmetric = preferred_direction(self.motion, self.joints)
        if o.cut_walls and len(rest):
            direction = cutaway.open_side(rest, *self.proxy, direction, symmetric, camera_for)
        return camera_for(direction)

    def _kept(self) -> np.ndarray:
        """``[N]`` bool: the scene points drawn (all of them unless ``cut_walls``)."""
        keep = ~self.ceiling
        if not self.options.cut_walls or not keep.any():
            return keep
        frames = np.unique(np.rint(np.linspace(0, self.num_frames - 1,
                                               min(self.num_frames, COVER_FRAMES))).astype(int))
        index = np.flatnonzero(keep)
        vertices, faces = self.proxy
        near, hiding = cutaway.cut_away(self.camera, self.scene.points[index], vertices[frames],
                                        faces, self.splat_m)
        keep[index[near | hiding]] = False
        return keep

    def _draw_scene(self) -> Framebuffer:
        fb = Framebuffer.blank(self.options.width, self.options.height, self.options.background)
        if self.kept.any():
            keep = self.kept
            normals = None if self.scene.normals is None else self.scene.normals[keep]
            draw_points(fb, self.camera, self.scene.points[keep], self.colors[keep],
                        self.splat_m, normals)
        return fb

    def layers(self, times: Iterable[int], with_scene: bool = True) -> Int[np.ndarray, "H W"]:
        """``[H, W]`` uint8: what each pixel shows (``raster.NOTHING``, ``SCENE`` or
        ``BODY``) with the poses at ``times`` drawn over the scene, or alone."""
        o = self.options
        fb = self._background.copy() if with_scene else Framebuffer.blank(o.width, o.height)
        for t in times:
            draw_mesh(fb, self.camera, self.vertices[t], self.faces, o.body_color)
        return fb.layer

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
            label = f"{t / self.motion.fps:5.2f} s  {t + 1}/{self.num_frames}"
            shown = step_at(self.options.steps, t)
            if shown is not None:
                label += f"  step {shown[0] + 1}: {shown[1].text}"
            image = _label(image, label)
        return image

    def frames(self, progress: bool = False) -> Iterator[np.ndarray]:
        from tqdm import tqdm

        for t in tqdm(range(self.num_frames), desc="rendering", unit="frame",
                      disable=not progress, leave=False):
            yield self.frame(t)

    def strip_times(self, count: int) -> Int[np.ndarray, " K"]:
        """The frames of a strip of ``count`` poses: spread evenly, first and last included."""
        count = max(1, min(count, self.num_frames))
        return np.unique(np.rint(np.linspace(0, self.num_frames - 1, count)).astype(int))

    def strip(self, count: int) -> Int[np.ndarray, "H W 3"]:
        """``count`` poses spread evenly over the clip in one picture (the first and last
        included): earlier poses pale and translucent, later ones in full colour and on top."""
        fb = self._background.copy()
        times = self.strip_times(count)
        pale = tuple(int(0.35 * c + 0.65 * 235) for c in self.options.body_color)
        shades = palette.gradient(pale, self.options.body_color, len(times))  # type: ignore[arg-type]
        alphas = np.linspace(0.45, 1.0, len(times)) if len(times) > 1 else np.ones(1)
        for t, shade, alpha in zip(times, shades, alphas, strict=True):
            fb.depth[:] = self._background.depth  # later poses paint over earlier ones
            draw_mesh(fb, self.camera, self.vertices[t], self.faces, shade, alpha=float(alpha))
        image = fb.image()
        if self.options.steps:
            image = _label(image, "   ".join(f"{n}. {step.text}" for n, step
                                             in enumerate(self.options.steps, 1)))
        return image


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
        t = actions.anchor_frame(motion) if frame is None else frame % motion.num_frames
        write_png(renderer.frame(t), out)
    log.debug("wrote %s", out)
    return out
