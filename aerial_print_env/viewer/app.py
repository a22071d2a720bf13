"""Opening a view: a local web server (viser) on a run folder, or a static export of it.

:func:`open_view` checks the port itself first (viser would quietly move to the next free one, and
the printed address would not be the one asked for), starts the server on ``host:port`` and builds
the :class:`~aerial_print_env.viewer.scene.PrintView`. :func:`export_view` plays the time slider
through the print into viser's scene serializer and writes either a self-contained ``.html`` (the
viser client with the recording inlined: opens from the disk in any browser, no server, nothing
fetched) or a ``.viser`` recording (for viser's own player).
"""

from __future__ import annotations

import errno
import socket
from pathlib import Path
from typing import Any

import numpy as np

from .run import RunData, ViewerInputError, load_run


def require_viser() -> Any:
    """The viser module, or a clear error naming the extra that brings it."""
    try:
        import viser
    except ImportError:
        raise ViewerInputError("the viewer needs viser: pip install 'aerial-print-env[viewer]'") from None
    return viser


def check_port(host: str, port: int) -> None:
    """Raise :class:`ViewerInputError` when ``host:port`` cannot be bound (in use, or not allowed)."""
    if port == 0:
        return
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError as exc:
            why = "is already in use (another viewer?)" if exc.errno == errno.EADDRINUSE else f"cannot be used ({exc})"
            raise ViewerInputError(f"port {port} on {host} {why}; pick another with --port") from None


def open_view(run: RunData, host: str = "127.0.0.1", port: int = 8080) -> tuple[Any, Any]:
    """Serve ``run`` on ``host:port``; returns the viser server and the view (call ``server.stop()``)."""
    viser = require_viser()
    from .scene import PrintView

    check_port(host, port)
    server = viser.ViserServer(host=host, port=port, verbose=False)
    try:
        view = PrintView(server, run)
    except BaseException:
        server.stop()
        raise
    return server, view


def address(server: Any) -> str:
    """The http address of a running server."""
    host = server.get_host()
    return f"http://{'[' + host + ']' if ':' in host else host}:{server.get_port()}/"


def export_view(run: RunData, path: str | Path, frames: int = 60, seconds: float = 10.0) -> Path:
    """Write the view of ``run`` to ``path``: ``.html`` (standalone page) or ``.viser`` (recording);
    a fleet print or schedule plays through ``frames`` moments in ``seconds`` of playback."""
    path = Path(path)
    if path.suffix not in (".html", ".viser"):
        raise ViewerInputError(f"--export takes a .html or .viser file, got {path.name!r}")
    viser = require_viser()
    from .scene import PrintView

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        view = PrintView(server, run)
        end = run.end_time
        serializer = server.get_scene_serializer()
        if view.slider is not None and end > 0:
            for t in np.linspace(0.0, end, max(frames, 2)):
                view.set_time(float(t))
                serializer.insert_sleep(seconds / max(frames, 2))
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix == ".html":
            path.write_text(serializer.as_html())
        else:
            path.write_bytes(serializer.serialize())
    finally:
        server.stop()
    return path


def view_folder(folder: str | Path, print_name: str | None = None) -> RunData:
    """:func:`~aerial_print_env.viewer.run.load_run` (kept here so the CLI needs one import)."""
    return load_run(folder, print_name)
