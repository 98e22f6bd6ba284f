"""The viewer's export box: download a shown motion as GLB (skinned body, animation and the
scene's points), BVH or, for motions posed on the smplx backend, the AMASS npz layout.
The file goes to the browser tab that clicked (``humanise.export`` writes it)."""

from __future__ import annotations

import re
import tempfile
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from humanise.errors import UserError

if TYPE_CHECKING:
    from humanise.viz.viewer import ViewerApp

FORMATS = {"GLB with the scene": ("gltf", ".glb", True), "GLB": ("gltf", ".glb", False),
           "BVH": ("bvh", ".bvh", False), "SMPL-X (AMASS npz)": ("smplx", ".npz", False)}
"""Menu entry -> (export format, file ending, whether the scene's points go along)."""


class ExportPanel:
    """A motion menu (the tracks shown), a format menu and a Download button."""

    def __init__(self, expanded: bool = False) -> None:
        self.expanded = expanded  # folded by default: the last and least used box
        self._lock = threading.Lock()

    def build(self, app: ViewerApp) -> None:
        self.app = app
        gui = app.gui
        with gui.add_folder("Export", expand_by_default=self.expanded):
            self.motion = gui.add_dropdown("Motion", ("-",), initial_value="-")
            self.format = gui.add_dropdown("Format", tuple(FORMATS), initial_value="GLB")
            self.button = gui.add_button("Download")
            self.status = gui.add_markdown("")
        self.button.on_click(self._clicked)
        app.motions_changed.connect(self._list_motions)

    def _list_motions(self) -> None:
        names = tuple(track.name for track in self.app.tracks) or ("-",)
        self.motion.options = names
        if self.motion.value not in names:
            self.motion.value = names[0]

    def file(self, name: str, entry: str) -> tuple[str, bytes]:
        """The file name and bytes of track ``name`` exported as menu ``entry``."""
        track = next((t for t in self.app.tracks if t.name == name), None)
        if track is None:
            raise UserError("no motion is shown")
        format, suffix, with_scene = FORMATS[entry]
        from humanise.export import check_exportable, export_motion

        check_exportable(track.motion, format)
        stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "motion"
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / f"{stem}{suffix}"
            export_motion(track.motion, self.app.model(track.motion.body_backend), path,
                          format, self.app.scene if with_scene else None)
            return path.name, path.read_bytes()

    def _clicked(self, event: Any) -> None:
        if not self._lock.acquire(blocking=False):
            self.status.content = "an export is already running"
            return
        try:
            filename, content = self.file(str(self.motion.value), str(self.format.value))
        except UserError as error:
            self.status.content = f"**{error}**"
            return
        finally:
            self._lock.release()
        client = getattr(event, "client", None)
        clients = [client] if client is not None else self.app.clients()
        for target in clients:
            target.send_file_download(filename, content, save_immediately=True)
        self.status.content = f"{filename}: {len(content) / 1e6:.1f} MB"
