"""Serve the editor with uvicorn on a socket this process binds (port 0 = a free port, known before serving)."""

from __future__ import annotations

import ipaddress
import logging
import secrets
import socket
import threading
from pathlib import Path

import uvicorn

from roomflow.core.errors import InputError
from roomflow.core.store import open_store
from roomflow.editor.app import STATIC_DIR, EditorApp
from roomflow.editor.cloud_lod import CloudLevels
from roomflow.editor.document import SceneDocument
from roomflow.editor.simulate import Simulator
from roomflow.editor.source import EditorSource

log = logging.getLogger("roomflow.editor")


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def bind_socket(host: str, port: int) -> socket.socket:
    """A listening TCP socket; InputError naming the address when it cannot be bound."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host.strip("[]"), port))
    except OSError as error:
        sock.close()
        raise InputError(f"cannot listen on {host}:{port}: {error.strerror}",
                         hint="pick another --port (0 = any free port)") from None
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


class EditorServer:
    """An editor app on a bound socket; ``url`` carries the token in the fragment."""

    def __init__(self, source: EditorSource, host: str = "127.0.0.1", port: int = 0, token: str | None = None,
                 bus_url: str | None = None, static_dir: Path = STATIC_DIR) -> None:
        self.source = source
        self.token = token or secrets.token_urlsafe(24)
        document = SceneDocument(source.scene_path)
        cloud = CloudLevels(source.cloud_path)
        store = open_store(source.store_url)
        bus_executor = None
        if bus_url:
            from roomflow.core.bus.client import BusExecutor

            bus_executor = BusExecutor(bus_url)
        work_root = (source.run_dir or source.scene_path.parent) / ".editor" / "work"
        self.simulator = Simulator(store, source.cfd, work_root, bus_executor=bus_executor)
        self.app = EditorApp(document, cloud, self.simulator, self.token, static_dir=static_dir)
        self.socket = bind_socket(host, port)
        self.host, self.port = host, self.socket.getsockname()[1]
        self.app.guard.allow_port(self.port, host)
        self._server: uvicorn.Server | None = None
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        shown = "127.0.0.1" if self.host in ("0.0.0.0", "::") or is_loopback(self.host) else self.host
        return f"http://{shown}:{self.port}/#token={self.token}"

    def _config(self) -> uvicorn.Config:
        return uvicorn.Config(self.app, log_level="warning", access_log=False, lifespan="off",
                              server_header=False, date_header=False)

    def serve_forever(self) -> None:
        self._server = uvicorn.Server(self._config())
        self._server.run(sockets=[self.socket])

    def start_in_thread(self) -> "EditorServer":
        """Serve from a daemon thread (tests, benchmarks); returns once the server accepts connections."""
        self._server = uvicorn.Server(self._config())
        self._server.install_signal_handlers = lambda: None  # type: ignore[method-assign]
        self._thread = threading.Thread(target=self._server.run, kwargs={"sockets": [self.socket]},
                                        name="roomflow-editor", daemon=True)
        self._thread.start()
        import time

        deadline = time.monotonic() + 10
        while not self._server.started and time.monotonic() < deadline:
            time.sleep(0.01)
        return self

    def stop(self) -> None:
        if self._server is not None:
            self._server.should_exit = True
        if self._thread is not None:
            self._thread.join(timeout=10)
        self.socket.close()
