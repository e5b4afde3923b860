"""A running voyage's command socket: ``RUN/.voyage.sock``, for ``usvplan run RUN --command``.

An operator away from the terminal ``usvplan run`` was started on (a service,
a script, another shell) resumes a held fleet or ends the voyage through a
Unix stream socket in the run folder. The protocol is one line each way: the
client sends ``resume``, ``end`` or ``status`` and a newline; the voyage
answers one line, ``ok: ...`` (done or queued) or ``refused: ...`` (and why),
and closes. The socket is mode 0600 and answers only connections of the user
running the voyage (``SO_PEERCRED``), so nobody else can command the fleet.

A socket left behind by a voyage that was killed is found dead (nothing
accepts) and replaced; one that answers means a voyage of the run is still
sailing, and a second one is refused before it sends anything.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import socketserver
import struct
import threading
from collections import deque
from pathlib import Path

from usvplan.errors import InputFileError, ParameterError

LOG = logging.getLogger(__name__)

__all__ = ["COMMANDS", "SOCKET_NAME", "CommandBox", "CommandServer", "send_command"]

SOCKET_NAME = ".voyage.sock"
COMMANDS = ("resume", "end", "status")
_MAX_LINE = 256
_ANSWER_TIMEOUT_S = 2.0


class CommandBox:
    """Between the socket's threads and the voyage loop: the voyage's state and the commands.

    The voyage sets its state (``starting``, ``sailing``, ``held`` with the hold's
    line, ``ending``); :meth:`answer` replies to a command from that state and
    queues what the loop must do, which the loop takes with :meth:`take`.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._state = "starting"
        self._hold = ""
        self._queue: deque[str] = deque()

    def set_state(self, state: str, hold_line: str = "") -> None:
        """The voyage is now ``state`` (``held``: at ``hold_line``)."""
        with self._lock:
            self._state, self._hold = state, hold_line
            if state != "held":
                # a resume meant for a hold that is over must not resume the next one
                self._queue = deque(c for c in self._queue if c != "resume")

    def take(self) -> str | None:
        """The oldest command queued, or None."""
        with self._lock:
            return self._queue.popleft() if self._queue else None

    def answer(self, command: str) -> str:
        """The reply line to ``command`` (queued for the loop when it is to be done)."""
        with self._lock:
            state = self._state
            if command == "status":
                return f"ok: {state}" + (f" at {self._hold}" if state == "held" else "")
            if command not in COMMANDS:
                return f"refused: unknown command {command[:40]!r} (use {', '.join(COMMANDS)})"
            if state in ("starting", "ending"):
                return f"refused: the voyage is {state}; the fleet is not sailing"
            if command == "resume" and state != "held":
                return "refused: the fleet is not held"
            self._queue.append(command)
            if command == "resume":
                return f"ok: resuming the fleet from {self._hold}"
            return "ok: ending the voyage; every vessel goes to LOITER"


def _peer_uid(sock: socket.socket) -> int | None:
    """The user id of the process at the other end (None where the OS does not tell)."""
    if not hasattr(socket, "SO_PEERCRED"):
        return None
    creds = sock.getsockopt(socket.SOL_SOCKET, socket.SO_PEERCRED, struct.calcsize("3i"))
    return int(struct.unpack("3i", creds)[1])


class _Handler(socketserver.StreamRequestHandler):
    timeout = _ANSWER_TIMEOUT_S

    def handle(self) -> None:
        server = self.server
        assert isinstance(server, _Server)
        uid = _peer_uid(self.request)
        try:
            line = self.rfile.readline(_MAX_LINE)
        except OSError:
            return
        if not line:
            return  # a liveness probe (another voyage starting): no command
        if uid is not None and uid != os.getuid():
            reply = "refused: not the voyage's user"
        else:
            reply = server.box.answer(line.decode("utf-8", "replace").strip().lower())
        LOG.info("command %r: %s", line.strip(), reply)
        with contextlib.suppress(OSError):
            self.wfile.write(reply.encode() + b"\n")


class _Server(socketserver.ThreadingMixIn, socketserver.UnixStreamServer):
    daemon_threads = True

    def __init__(self, path: str, box: CommandBox) -> None:
        self.box = box
        self.path = path
        super().__init__(path, _Handler)

    def server_bind(self) -> None:
        super().server_bind()
        os.chmod(self.path, 0o600)


def _answers(path: Path) -> bool:
    """Whether something accepts connections at ``path``."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as probe:
        probe.settimeout(1.0)
        try:
            probe.connect(str(path))
        except OSError:
            return False
    return True


class CommandServer:
    """``RUN/.voyage.sock`` served by a daemon thread; :meth:`open` it, :meth:`close` it."""

    def __init__(self, server: _Server, path: Path) -> None:
        self._server = server
        self.path = path
        self._inode = path.stat().st_ino
        self._thread = threading.Thread(target=server.serve_forever, kwargs={
            "poll_interval": 0.1}, name="voyage-commands", daemon=True)
        self._thread.start()

    @classmethod
    def open(cls, run_dir: Path, box: CommandBox) -> CommandServer | None:
        """Serve ``box`` at ``run_dir/.voyage.sock`` (None, and a warning, where it cannot be).

        Raises
        ------
        ParameterError
            When a voyage of this run is already running (its socket answers).
        """
        path = run_dir / SOCKET_NAME
        if _answers(path):
            raise ParameterError(f"a voyage of {run_dir} is already running (it answers at "
                                 f"{path}); end it first with usvplan run {run_dir} --command end")
        with contextlib.suppress(FileNotFoundError):
            if path.is_socket():
                path.unlink()  # left by a voyage that was killed
        try:
            server = _Server(str(path), box)
        except OSError as exc:
            LOG.warning("no command socket at %s (%s): usvplan run --command cannot reach "
                        "this voyage", path, exc)
            return None
        return cls(server, path)

    def close(self) -> None:
        """Stop answering and remove the socket (if it is still this one)."""
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=2.0)
        with contextlib.suppress(OSError):
            if self.path.stat().st_ino == self._inode:
                self.path.unlink()


def send_command(run_dir: Path, command: str, *, timeout_s: float = 5.0) -> str:
    """Send ``command`` to the voyage running in ``run_dir``; its reply line.

    Raises
    ------
    InputFileError
        ``run_dir`` is not a folder.
    ParameterError
        No voyage of the run is running (nothing was sent).
    """
    if not run_dir.is_dir():
        raise InputFileError(run_dir, "run folder not found")
    path = run_dir / SOCKET_NAME
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(timeout_s)
        try:
            sock.connect(str(path))
        except OSError as exc:
            why = "no socket" if isinstance(exc, FileNotFoundError) else exc.strerror or exc
            raise ParameterError(f"no voyage of {run_dir} is running (nothing answers at "
                                 f"{path}: {why}); nothing was sent") from None
        try:
            sock.sendall(command.encode() + b"\n")
            reply = sock.makefile("rb").readline(_MAX_LINE)
        except OSError as exc:
            raise ParameterError(f"the voyage of {run_dir} did not answer {command!r} "
                                 f"({exc})") from None
    text = reply.decode("utf-8", "replace").strip()
    if not text:
        raise ParameterError(f"the voyage of {run_dir} closed without answering {command!r}")
    return text
