"""A live page in the browser: panels that a running command updates, served on 127.0.0.1.

opencv-python-headless has no windows, so what a command wants a person to watch (the
camera frame with what was detected, coverage bars, figures, buttons) is served as a small
self-contained web page (no script, font or style from the internet) by a thread of the
command itself, and polled by the page a few times a second. The page works over SSH with
a port forward (``ssh -L 8000:127.0.0.1:8000 robot``); the terminal shows the same figures.

The API, for any command (the calibration wizard, the cleaning session)::

    from floorbot.live import LivePage

    page = LivePage(title="floorbot calibrate")      # port=0: any free port
    frame = page.image("frame", "Camera")             # an image panel
    bars = page.bars("coverage", "Coverage")          # labelled bars 0..1
    figures = page.values("figures", "Parameters")    # a key/value table
    notes = page.lines("todo", "Still missing")       # a list of lines
    page.buttons("actions", "Actions", [("undo", "Undo last view")], on_press)
    page.start(); print(page.url)                     # http://127.0.0.1:PORT/
    frame.update_frame(bgr_image)                     # or frame.update(jpeg_bytes, "image/jpeg")
    bars.update([("X", 0.4, "40 %"), ("Y", 1.0, "full")])
    figures.update({"fx": "320.1 ± 0.4 px"})
    notes.update(["views: 4 of at least 10"])
    ...
    page.close()

Panels appear in the order they were added; any panel can be added before or after
``start``. ``on_press(action)`` runs in the server's thread: it must only queue the work
(set a flag, put in a queue) for the command's own loop. Updates are thread-safe and cheap
(an image is encoded once per update and served as it is); the page asks for ``/state``
(JSON: every panel's data and version) and fetches an image only when its version
changed. Routes: ``/`` the page, ``/state``, ``/image/NAME``, ``POST /action/NAME``.
"""

from floorbot.live.server import (
    BarsPanel,
    ButtonsPanel,
    ImagePanel,
    LinesPanel,
    LivePage,
    Panel,
    ValuesPanel,
)

__all__ = [
    "BarsPanel",
    "ButtonsPanel",
    "ImagePanel",
    "LinesPanel",
    "LivePage",
    "Panel",
    "ValuesPanel",
]
