"""The live page's server and panels (see the package docstring for the API)."""

from __future__ import annotations

import json
import re
import threading
from collections.abc import Callable, Mapping, Sequence
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.live.page import render_page

_NAME = re.compile(r"^[a-z][a-z0-9_-]{0,40}$")


class Panel:
    """A box of the page: a ``kind`` the page knows how to draw, a name and a title."""

    kind = "panel"

    def __init__(self, name: str, title: str) -> None:
        if not _NAME.match(name):
            raise ValueError(f"panel name {name!r}: lower-case letters, digits, - and _")
        self.name = name
        self.title = title
        self.version = 0
        self._lock = threading.Lock()
        self._data: object = None

    def _set(self, data: object) -> None:
        with self._lock:
            self._data = data
            self.version += 1

    def state(self) -> dict[str, object]:
        """What ``/state`` says of the panel."""
        with self._lock:
            return {
                "name": self.name,
                "kind": self.kind,
                "title": self.title,
                "version": self.version,
                "data": self._data,
            }


class ImagePanel(Panel):
    """An image, replaced by each update (JPEG or PNG bytes, or a BGR frame)."""

    kind = "image"

    def __init__(self, name: str, title: str) -> None:
        super().__init__(name, title)
        self._image: tuple[bytes, str] | None = None

    def update(self, data: bytes, mime: str = "image/jpeg") -> None:
        """Show ``data`` (encoded ``mime``: image/jpeg or image/png)."""
        if mime not in ("image/jpeg", "image/png"):
            raise ValueError(
                f"image panel {self.name}: expected image/jpeg or image/png, got {mime}"
            )
        with self._lock:
            self._image = (bytes(data), mime)
            self.version += 1
            self._data = {"mime": mime}

    def update_frame(self, frame_bgr: NDArray[np.uint8], quality: int = 80) -> None:
        """Show a BGR frame (encoded as JPEG)."""
        ok, encoded = cv2.imencode(".jpg", frame_bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
        if not ok:
            raise ValueError(f"image panel {self.name}: the frame could not be encoded")
        self.update(encoded.tobytes(), "image/jpeg")

    def image(self) -> tuple[bytes, str] | None:
        """The current image and its type, or None before the first update."""
        with self._lock:
            return self._image


class BarsPanel(Panel):
    """Labelled bars: (label, fraction 0..1, text shown beside it)."""

    kind = "bars"

    def update(self, bars: Sequence[tuple[str, float, str]]) -> None:
        """Show ``bars``."""
        self._set(
            [
                {"label": label, "value": float(min(1.0, max(0.0, value))), "text": text}
                for label, value, text in bars
            ]
        )


class ValuesPanel(Panel):
    """A table of names and values (text)."""

    kind = "values"

    def update(self, values: Mapping[str, object]) -> None:
        """Show ``values`` in their order."""
        self._set([[str(k), str(v)] for k, v in values.items()])


class LinesPanel(Panel):
    """Lines of text (what still fails, what to do next)."""

    kind = "lines"

    def update(self, lines: Sequence[str]) -> None:
        """Show ``lines``."""
        self._set([str(line) for line in lines])


class ButtonsPanel(Panel):
    """Buttons; a press posts its action, which ``on_press(action)`` receives."""

    kind = "buttons"

    def __init__(
        self,
        name: str,
        title: str,
        buttons: Sequence[tuple[str, str]],
        on_press: Callable[[str], None],
    ) -> None:
        super().__init__(name, title)
        for action, _ in buttons:
            if not _NAME.match(action):
                raise ValueError(f"button action {action!r}: lower-case letters, digits, - and _")
        self.actions = {action for action, _ in buttons}
        self.on_press = on_press
        self._set([{"action": a, "label": label} for a, label in buttons])


class LivePage:
    """The page and its server (package docstring).

    Args:
        title: the page's title.
        host: where to listen; 127.0.0.1 (this machine only) unless you mean otherwise.
        port: 0 for any free port (see :attr:`url` once started).
        poll_ms: [ms] how often the page asks for new state.
    """

    def __init__(
        self, title: str, host: str = "127.0.0.1", port: int = 0, poll_ms: int = 250
    ) -> None:
        self.title = title
        self.host = host
        self.port = port
        self.poll_ms = poll_ms
        self._panels: list[Panel] = []
        self._lock = threading.Lock()
        self._server: ThreadingHTTPServer | None = None
        self._thread: threading.Thread | None = None

    # --- panels ---------------------------------------------------------------------

    def add(self, panel: Panel) -> Panel:
        """Add any panel (names are unique)."""
        with self._lock:
            if any(p.name == panel.name for p in self._panels):
                raise ValueError(f"a panel named {panel.name!r} is already on the page")
            self._panels.append(panel)
        return panel

    def image(self, name: str, title: str) -> ImagePanel:
        """Add an image panel."""
        panel = ImagePanel(name, title)
        self.add(panel)
        return panel

    def bars(self, name: str, title: str) -> BarsPanel:
        """Add a bars panel."""
        panel = BarsPanel(name, title)
        self.add(panel)
        return panel

    def values(self, name: str, title: str) -> ValuesPanel:
        """Add a key/value panel."""
        panel = ValuesPanel(name, title)
        self.add(panel)
        return panel

    def lines(self, name: str, title: str) -> LinesPanel:
        """Add a lines panel."""
        panel = LinesPanel(name, title)
        self.add(panel)
        return panel

    def buttons(
        self,
        name: str,
        title: str,
        buttons: Sequence[tuple[str, str]],
        on_press: Callable[[str], None],
    ) -> ButtonsPanel:
        """Add buttons (action, label); ``on_press(action)`` runs in the server thread."""
        panel = ButtonsPanel(name, title, buttons, on_press)
        self.add(panel)
        return panel

    def panels(self) -> list[Panel]:
        """The panels, in page order."""
        with self._lock:
            return list(self._panels)

    def panel(self, name: str) -> Panel | None:
        """The panel of that name, or None."""
        with self._lock:
            return next((p for p in self._panels if p.name == name), None)

    def state(self) -> dict[str, object]:
        """Every panel's state (what ``/state`` serves)."""
        with self._lock:
            panels = list(self._panels)
        return {"title": self.title, "panels": [p.state() for p in panels]}

    # --- server ---------------------------------------------------------------------

    @property
    def url(self) -> str:
        """Where the page is (after :meth:`start`)."""
        return f"http://{self.host}:{self.port}/"

    def start(self) -> str:
        """Serve the page in a daemon thread; returns its URL."""
        if self._server is not None:
            return self.url
        self._server = ThreadingHTTPServer((self.host, self.port), _handler(self))
        self._server.daemon_threads = True
        self.port = int(self._server.server_address[1])
        self._thread = threading.Thread(
            target=self._server.serve_forever, name="live-page", daemon=True
        )
        self._thread.start()
        return self.url

    def close(self) -> None:
        """Stop serving (idempotent)."""
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
            self._server = None
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    def __enter__(self) -> LivePage:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _handler(page: LivePage) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        server_version = "floorbot-live"

        def log_message(self, format: str, *args: Any) -> None:
            pass  # the terminal belongs to the command

        def _send(self, status: int, body: bytes, mime: str) -> None:
            self.send_response(status)
            self.send_header("Content-Type", mime)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def do_GET(self) -> None:
            path = self.path.split("?", 1)[0]
            if path in ("/", "/index.html"):
                html = render_page(page.title, page.poll_ms).encode("utf-8")
                self._send(200, html, "text/html; charset=utf-8")
            elif path == "/state":
                self._send(200, json.dumps(page.state()).encode("utf-8"), "application/json")
            elif path.startswith("/image/"):
                panel = page.panel(path[len("/image/") :])
                image = panel.image() if isinstance(panel, ImagePanel) else None
                if image is None:
                    self._send(404, b"no image yet", "text/plain")
                else:
                    self._send(200, image[0], image[1])
            else:
                self._send(404, b"not found", "text/plain")

        def do_POST(self) -> None:
            path = self.path.split("?", 1)[0]
            match = re.fullmatch(r"/action/([a-z][a-z0-9_-]*)", path)
            if match is None:
                self._send(404, b"not found", "text/plain")
                return
            action = match.group(1)
            for panel in page.panels():
                if isinstance(panel, ButtonsPanel) and action in panel.actions:
                    panel.on_press(action)
                    self._send(200, b"ok", "text/plain")
                    return
            self._send(404, b"no such action", "text/plain")

    return Handler
