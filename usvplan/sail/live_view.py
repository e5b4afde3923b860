"""The live view of ``usvplan run --live [HOST:]PORT``: the voyage over Foxglove's WebSocket.

A :class:`LiveView` is a Foxglove WebSocket server (``foxglove-sdk``, protocol
``foxglove.websocket.v1``) that publishes every message of the voyage log as
it is written: it is the log's tap (:data:`usvplan.sail.voyage_log.Tap`), so
the topics, the schemas (JSON Schema: Foxglove's own ``foxglove.LocationFix``
and ``foxglove.Log``, and the ``usvplan.*`` ones) and the JSON messages are the
voyage MCAP's, and a layout made on a voyage file works live. In the Foxglove
app: *Open connection*, *Foxglove WebSocket*, ``ws://HOST:PORT``; a Map panel
shows ``/voyage/VESSEL/fix`` and ``/voyage/VESSEL/planned``, a Plot panel
``/voyage/VESSEL/schedule.lag_s`` or ``/voyage/fleet.formation_error_m``.

A channel is advertised when its first message is logged; a client gets the
messages logged after it subscribed (nothing is replayed: the MCAP has the
past). The default host is 127.0.0.1 (this machine only); ``0.0.0.0`` serves
every network the laptop is on, without authentication.
"""

from __future__ import annotations

import threading
import types
from typing import Self

import foxglove

from usvplan.errors import ParameterError
from usvplan.sail.voyage_log import voyage_schema_data

__all__ = ["DEFAULT_HOST", "LiveView", "parse_live_address"]

DEFAULT_HOST = "127.0.0.1"


def parse_live_address(text: str) -> tuple[str, int]:
    """``[HOST:]PORT`` as (host, port); PORT 0 asks for a free one.

    Raises
    ------
    ParameterError
        For anything else.
    """
    host, sep, port = text.rpartition(":")
    if not sep:
        host = DEFAULT_HOST
    host = host.strip("[]")
    if not port.isdigit() or not 0 <= int(port) < 65536 or (sep and not host):
        raise ParameterError(f"--live {text!r}: use [HOST:]PORT, e.g. 8765 or 0.0.0.0:8765")
    return host, int(port)


class LiveView:
    """A Foxglove WebSocket server fed with the voyage log's messages (module docstring).

    Raises
    ------
    ParameterError
        When the address cannot be listened on (a port in use, a host not of this machine).
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = 8765, *,
                 name: str = "usvplan run") -> None:
        self.host = host
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(name=name, host=host, port=port,
                                                 context=self._context)
        except (RuntimeError, OSError) as exc:
            raise ParameterError(f"--live {host}:{port}: cannot serve the live view there "
                                 f"({exc})") from None
        self._channels: dict[str, foxglove.Channel] = {}
        self._lock = threading.Lock()
        self._closed = False

    @property
    def port(self) -> int:
        """The port served (the free one chosen for port 0)."""
        return int(self._server.port)

    @property
    def url(self) -> str:
        """``ws://HOST:PORT`` for the Foxglove app."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}"

    def __call__(self, topic: str, schema: str, data: bytes, log_time_ns: int) -> None:
        """Publish one voyage log message (the log's tap)."""
        with self._lock:
            if self._closed:
                return
            channel = self._channels.get(topic)
            if channel is None:
                channel = foxglove.Channel(
                    topic, message_encoding="json", context=self._context,
                    schema=foxglove.Schema(name=schema, encoding="jsonschema",
                                           data=voyage_schema_data(schema)))
                self._channels[topic] = channel
        channel.log(data, log_time=log_time_ns)

    def close(self) -> None:
        """Stop serving (clients are disconnected); twice is fine."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._server.stop()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: types.TracebackType | None) -> None:
        self.close()
