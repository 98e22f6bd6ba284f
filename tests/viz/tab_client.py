"""A browser tab without the browser: a websocket client of the viser server on loopback,
speaking its subprotocol (``viser-v<version>``), keeping every message the server sends
it. The server cannot tell it from a page (it makes a viser client of it and calls the
viewer's connect callbacks); the tests read what a tab was sent from ``received``: each
message's msgpack part, unpacked from viser's wire format (8 bytes of its size, 8 of its
compressed size, the zstd frame, then raw binary buffers, left out here). As a page does,
it first reports its camera: viser counts a tab as connected from its first camera
message on."""

from __future__ import annotations

import threading

import msgspec
import viser
import zstandard
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect


class TabClient:
    def __init__(self, port: int) -> None:
        self.connection = connect(f"ws://127.0.0.1:{port}/",
                                  subprotocols=[f"viser-v{viser.__version__}"],
                                  max_size=None, open_timeout=10)
        self.connection.send(msgspec.msgpack.encode({
            "type": "ViewerCameraMessage", "wxyz": (1.0, 0.0, 0.0, 0.0),
            "position": (3.0, 3.0, 3.0), "fov": 1.0, "near": 0.01, "far": 100.0,
            "image_height": 480, "image_width": 640, "look_at": (0.0, 0.0, 0.0),
            "up_direction": (0.0, 0.0, 1.0)}))
        self.received: list[bytes] = []
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True, name="test-tab")
        self._reader.start()

    def _read(self) -> None:
        try:
            for message in self.connection:
                data = message if isinstance(message, bytes) else message.encode()
                size = int.from_bytes(data[8:16], "little")
                inner = zstandard.ZstdDecompressor().decompress(data[16:16 + size])
                with self._lock:
                    self.received.append(inner)
        except ConnectionClosed:
            pass

    def saw(self, text: str) -> bool:
        """Whether any message sent to this tab holds ``text`` (UTF-8)."""
        needle = text.encode()
        with self._lock:
            return any(needle in m for m in self.received)

    def close(self) -> None:
        self.connection.close()
        self._reader.join(10)

    def __enter__(self) -> TabClient:
        return self

    def __exit__(self, *_) -> None:
        self.close()
